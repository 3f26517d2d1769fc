"""The gantry in worlds with objects: footprints, the wall model stopping the virtual body at
objects (still and moving), virtual touch on objects, the camera seeing them as the sim
does, and whole runs of a task on the simulated gantry."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import sim.gantry as sg
from evolution.arena import object_clearance
from rig.check import check_rig
from rig.gantry.obstacles import Footprints
from rig.interface import Optics, RigError, RobotParams
from rig.scene import Arena, Scene, SceneObject, load_scene
from sim.rig import SimRig

FORWARD, HALF_FORWARD = np.array([[1.0, 1.0]]), np.array([[0.5, 0.5]])

POST = SceneObject("cylinder", x=0.3, y=0.2, radius=0.08, brightness=0.1)
BOX = SceneObject("box", x=-0.35, y=0.1, width=0.3, depth=0.12, angle=0.5, brightness=0.2)
WALL = SceneObject("wall", x=0.0, y=-0.45, x2=0.4, y2=-0.2, thickness=0.03, brightness=0.3)
ROOM = Scene("three-objects", Arena("circle", 1.0), objects=(POST, BOX, WALL, SceneObject("mark", x=0.0, y=0.5, radius=0.1)))


def _gap(o: SceneObject, xy, centre=None) -> float:
    """Body clearance from ``o`` by the experimenter's geometry (evolution.arena), an independent oracle."""
    return float(object_clearance(o, np.array([xy[0]]), np.array([xy[1]]), centre)[0]) - RobotParams().radius


def _outline(o: SceneObject, n: int = 4000) -> np.ndarray:
    """Dense points on an object's boundary."""
    if o.kind == "cylinder":
        a = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return np.stack([o.x + o.radius * np.cos(a), o.y + o.radius * np.sin(a)], axis=1)
    if o.kind == "box":
        c, hw, hd, ang = (o.x, o.y), o.width / 2, o.depth / 2, o.angle
    else:
        c = ((o.x + o.x2) / 2, (o.y + o.y2) / 2)
        hw, hd, ang = math.hypot(o.x2 - o.x, o.y2 - o.y) / 2, o.thickness / 2, math.atan2(o.y2 - o.y, o.x2 - o.x)
    s = np.linspace(-1, 1, n // 4)
    local = np.concatenate([np.stack([hw * s, np.full_like(s, hd)], 1), np.stack([hw * s, np.full_like(s, -hd)], 1),
                            np.stack([np.full_like(s, hw), hd * s], 1), np.stack([np.full_like(s, -hw), hd * s], 1)])
    ca, sa = math.cos(ang), math.sin(ang)
    return np.stack([c[0] + ca * local[:, 0] - sa * local[:, 1], c[1] + sa * local[:, 0] + ca * local[:, 1]], axis=1)


def test_footprint_distances_and_normals_match_the_outline_of_each_object():
    fp = Footprints.of(ROOM)
    assert len(fp) == 3                                       # the mark is floor paint
    pts = np.random.default_rng(2).uniform(-0.7, 0.7, (400, 2))
    d, nx, ny = fp.contact(pts)
    for i, o in enumerate((POST, BOX, WALL)):
        edge = _outline(o)
        dist = np.min(np.hypot(pts[:, None, 0] - edge[None, :, 0], pts[:, None, 1] - edge[None, :, 1]), axis=1)
        inside = object_clearance(o, pts[:, 0], pts[:, 1]) < 0
        assert np.allclose(np.abs(d[i]), dist, atol=2e-3)
        assert np.array_equal(d[i] < 0, inside)
        foot = pts - d[i][:, None] * np.stack([nx[i], ny[i]], axis=1)   # back along the normal: onto the boundary
        assert np.abs(object_clearance(o, foot[:, 0], foot[:, 1])).max() < 1e-9
        assert np.allclose(np.hypot(nx[i], ny[i]), 1.0)


@pytest.fixture
def bench_rig(make_bench, open_rig):
    def make(config=None, **kw):
        b = make_bench(config)
        return b, open_rig(b, **kw)
    return make


def _approaches(o: SceneObject, count: int, start_gap: float = 0.08):
    """Start poses round ``o``, ``start_gap`` clear of it, each facing its centre."""
    cx, cy = ((o.x + o.x2) / 2, (o.y + o.y2) / 2) if o.kind == "wall" else (o.x, o.y)
    for a in np.linspace(-math.pi, math.pi, count, endpoint=False):
        u = np.array([math.cos(a), math.sin(a)])
        lo, hi = 0.0, 1.0                                     # find the distance at start_gap from the object
        for _ in range(40):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if _gap(o, (cx + mid * u[0], cy + mid * u[1])) > start_gap else (mid, hi)
        yield np.array([[cx + hi * u[0], cy + hi * u[1], a + math.pi]])


@pytest.mark.parametrize("obj", [POST, BOX, WALL], ids=lambda o: o.kind)
def test_a_body_driven_at_an_object_from_every_side_stops_clear_of_it_and_bumps(bench_rig, obj):
    _, rig = bench_rig()
    for start in _approaches(obj, 12):
        rig.reset(ROOM, Optics.blind(), start, seed=0)
        bumped = False
        for _ in range(8):
            obs = rig.step(FORWARD)
            gap = _gap(obj, rig.poses()[0, :2])
            assert gap >= -1e-9, f"the body ended a step {-gap:.2e} m inside the {obj.kind} from {start}"
            bumped |= obs.touch[0, 0] == 1.0
        assert bumped and obs.touch[0, 0] == 1.0 and obs.touch[0, 1] == 0.0
        assert gap < 1e-6                                     # stopped at it, not short of it
        assert all(r.sent == pytest.approx(rig.cal.arena.to_machine(np.array(r.pose[:2])).tolist(), abs=1e-6) for r in rig.log)


def test_backing_into_an_object_fires_the_back_bumper(bench_rig):
    _, rig = bench_rig()
    start = next(_approaches(POST, 1))
    start[0, 2] += math.pi                                    # facing away
    rig.reset(ROOM, Optics.blind(), start, seed=0)
    for _ in range(8):
        obs = rig.step(-FORWARD)
    assert obs.touch[0, 1] == 1.0 and obs.touch[0, 0] == 0.0
    assert _gap(POST, rig.poses()[0, :2]) == pytest.approx(0.0, abs=1e-6)


def test_whiskers_feel_a_flat_face_before_the_bumper_touches_it(bench_rig):
    _, rig = bench_rig()
    face = SceneObject("box", x=0.4, y=0.0, width=0.2, depth=0.5, brightness=0.2)
    rig.reset(Scene("face", Arena("circle", 1.0), objects=(face,)), Optics.blind(), np.array([[-0.2, 0.0, 0.0]]), seed=0)
    whisker = bumper = None
    for i in range(60):
        obs = rig.step(HALF_FORWARD)
        if whisker is None and obs.touch[0, 2] == 1.0 and obs.touch[0, 3] == 1.0:
            whisker = i
        if bumper is None and obs.touch[0, 0] == 1.0:
            bumper = i
    assert whisker is not None and bumper is not None and whisker < bumper
    assert rig.poses()[0, 0] == pytest.approx(0.3 - rig.params.radius, abs=1e-6)


MOVER = SceneObject("cylinder", x=0.5, y=0.0, radius=0.05, brightness=0.0,
                    path=((0.5, 0.0), (0.0, 0.5), (-0.5, 0.0), (0.0, -0.5)), speed=0.05)
MOVING = Scene("mover", Arena("circle", 1.0), wall_brightness=0.8, objects=(MOVER,))


def test_a_moving_object_blocks_the_body_and_pushes_it_without_overlap(bench_rig):
    _, rig = bench_rig()
    dt = rig.params.control_period
    u = np.array([-1.0, 1.0]) / math.sqrt(2)                  # the post's first leg
    start = np.array([0.5, 0.0]) + 0.3 * u
    rig.reset(MOVING, Optics.blind(), np.array([[*start, math.atan2(-u[1], -u[0])]]), seed=0)
    gaps, bumps = [], 0
    for k in range(1, 61):
        obs = rig.step(FORWARD if k < 20 else np.zeros((1, 2)))   # drive at it, then stand in its way
        gaps.append(_gap(MOVER, rig.poses()[0, :2], MOVER.position_at(k * dt)))
        bumps += obs.touch[0, 0] == 1.0
    assert min(gaps) >= -1e-9
    assert bumps > 30                                         # in contact most of the time: it keeps coming
    along = (rig.poses()[0, :2] - start) @ u
    assert along > 0.05                                       # pushed along the post's path


def test_a_start_pose_inside_an_object_is_refused_naming_it(bench_rig):
    _, rig = bench_rig()
    with pytest.raises(RigError, match=r"into the cylinder at \(0\.300, 0\.200\)"):
        rig.reset(ROOM, Optics.blind(), np.array([[0.32, 0.2, 0.0]]))


def _clear_check_rig_seed(scene: Scene) -> int:
    """A seed whose check_rig start pose (its formula) stands clear of the scene's objects."""
    fp = Footprints.of(scene)
    for seed in range(100):
        rng = np.random.default_rng(seed)
        r = 0.5 * scene.arena.inscribed() * np.sqrt(rng.uniform(0.0, 1.0, 1))
        a = rng.uniform(-math.pi, math.pi, 1)
        if fp.clearance(np.array([r[0] * math.cos(a[0]), r[0] * math.sin(a[0])])) > RobotParams().radius + 0.05:
            return seed
    raise AssertionError("no clear seed")


def test_check_rig_passes_on_the_gantry_in_the_obstacles_scene(bench_rig):
    scene = load_scene("obstacles")
    _, rig = bench_rig()
    assert "determinism" in check_rig(rig, scene, steps=25, seed=_clear_check_rig_seed(scene))


def _near_objects(scene: Scene, count: int, seed: int = 3) -> np.ndarray:
    """Poses 0.02-0.25 m clear of some object, facing it (within ±0.6 rad)."""
    fp = Footprints.of(scene)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        xy = rng.uniform(-0.9, 0.9, 2)
        d, nx, ny = fp.contact(xy)
        i = int(np.argmin(d))
        gap = float(d[i]) - RobotParams().radius
        if 0.02 < gap < 0.25 and np.hypot(*xy) < scene.arena.inscribed() - 0.15:
            out.append([*xy, math.atan2(-ny[i], -nx[i]) + rng.uniform(-0.6, 0.6)])
    return np.array(out)


def test_the_simulated_cameras_receptors_agree_with_the_sim_near_objects(make_bench, open_rig):
    scene = replace(load_scene("obstacles"), wall_brightness=0.8)        # light walls: the dark objects stand out
    optics = Optics.paired(math.pi / 4, math.pi / 5)
    gantry = open_rig(make_bench(sg.BenchConfig()), params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    poses = _near_objects(scene, 12)
    g = np.array([gantry.reset(scene, optics, p[None]).eyes[0] for p in poses])
    s = np.array([sim.reset(scene, optics, p[None]).eyes[0] for p in poses])
    diff = np.abs(g - s)
    assert diff.mean() < 0.05 and diff.max() < 0.25
    bare = np.array([sim.reset(Scene("bare", scene.arena), optics, p[None]).eyes[0] for p in poses])
    assert np.abs(s - bare).mean() > 0.1                     # the objects are in view: the agreement is about them


def test_the_simulated_camera_sees_a_moving_object_where_the_episode_time_has_it(make_bench, open_rig):
    # a still robot watching the post go by: the gantry's frames follow the sim's scene time
    optics = Optics(math.pi / 4, (0.0,))
    gantry = open_rig(make_bench(sg.BenchConfig()), params=RobotParams(receptor_noise=0.0))
    sim = SimRig(1, noise=False)
    pose = np.array([[0.0, 0.0, math.pi / 4]])               # looking at the post's first leg, 0.35 m away
    g = [gantry.reset(MOVING, optics, pose).eyes[0, 0]]
    s = [sim.reset(MOVING, optics, pose).eyes[0, 0]]
    for _ in range(100):
        g.append(gantry.step(np.zeros((1, 2))).eyes[0, 0])
        s.append(sim.step(np.zeros((1, 2))).eyes[0, 0])
    g, s = np.array(g), np.array(s)
    assert np.abs(g - s).mean() < 0.05 and np.abs(g - s).max() < 0.2
    assert s.max() - s.min() > 0.3                           # the post crossed the receptor's field


def test_rig_evolve_runs_a_task_on_the_simulated_gantry_and_records_it(tmp_path):
    out = tmp_path / "run"
    rig = Path(sys.executable).with_name("rig")
    cmd = [str(rig), "evolve", "--backend", "gantry", "--task", "approach-mark", "--port", "mockgrbl://bench",
           "--camera", "sim://bench", "--population", "4", "--trials", "1", "--steps", "20", "--generations", "1",
           "--out", str(out), "--quiet"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    rows = (out / "fitness.csv").read_text().splitlines()
    assert len(rows) == 2 and (out / "best.json").exists()
    assert (out / "episodes" / "gen-0000.mcap").stat().st_size > 1000
