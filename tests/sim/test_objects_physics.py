"""The robot against objects: never inside one, the paper's collision rules with the object's
contact normal, bumpers and whiskers, moving objects, and the broad phase."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, RigError, stack_optics
from rig.scene import Arena, Scene, SceneObject, cylinder
from sim import SimParams, SimRig
from sim.collision import BLOCK, NONE, REFLECT, SKID, TO_NORMAL
from sim.obstacles import Obstacles
from sim.physics import wrap
from sim.reference import ref_clearance
from sim.vision import receptor_values
from sim.world import world_for

SP = SimParams()
R = SP.robot.radius
FB, BB, FL, FR, BL, BR = range(6)


def clearance(scene: Scene, x: float, y: float, t: float = 0.0) -> float:
    """Exact distance from (x, y) to the nearest solid object's footprint (negative inside)."""
    return ref_clearance(scene, x, y, t)


def room_gap(scene: Scene, x: float, y: float) -> float:
    a = scene.arena
    if a.shape == "circle":
        return a.radius - math.hypot(x, y)
    return min(a.width / 2 - abs(x), a.depth / 2 - abs(y))


OBSTACLES = Scene("obstacles", Arena("circle", radius=1.2), 0.5, objects=(
    SceneObject("cylinder", 0.0, 0.0, radius=0.15, brightness=0.2),
    SceneObject("box", 0.65, 0.45, width=0.3, depth=0.12, angle=0.7),
    SceneObject("wall", -0.7, -0.55, x2=0.1, y2=-0.75, thickness=0.02),
    SceneObject("cylinder", -0.55, 0.55, radius=0.04),
    SceneObject("mark", 0.5, -0.3, radius=0.2),
))


def ring_poses(scene: Scene, n: int, rng, r_lo: float, r_hi: float) -> np.ndarray:
    """Random poses on a ring round the centre with the body clear of everything."""
    out = []
    while len(out) < n:
        r, a = rng.uniform(r_lo, r_hi), rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(a), r * math.sin(a)
        if clearance(scene, x, y) > R + 0.005 and room_gap(scene, x, y) > R + 0.005:
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return np.array(out)


# ------------------------------------------------------------------ never inside


@pytest.mark.parametrize("motors", ["forward", "backward", "random"])
def test_robots_driven_at_obstacles_from_every_direction_never_end_inside_one(motors):
    rng = np.random.default_rng({"forward": 0, "backward": 1, "random": 2}[motors])
    n = 120
    poses = ring_poses(OBSTACLES, n, rng, 0.26, 1.05)
    if motors != "random":   # aim each robot's leading end at the central post, give or take
        aim = np.arctan2(-poses[:, 1], -poses[:, 0]) + rng.uniform(-1.2, 1.2, n)
        poses[:, 2] = aim + (math.pi if motors == "backward" else 0.0)
    rig = SimRig(n)
    rig.reset(OBSTACLES, Optics.blind(), poses, seed=3)
    kinds = set()
    for _ in range(60):
        if motors == "random":
            m = rng.uniform(-1, 1, (n, 2))
        else:
            m = np.full((n, 2), 1.0 if motors == "forward" else -1.0) * rng.choice([0.5, 1.0], (n, 1))
        rig.step(m)
        kinds |= set(rig.collision.tolist())
        for x, y, _ in rig.poses():
            assert clearance(OBSTACLES, x, y) >= R - 1e-9
            assert room_gap(OBSTACLES, x, y) >= R - 1e-9
    assert kinds >= {REFLECT, TO_NORMAL, SKID} if motors != "random" else len(kinds) >= 3


def drive(scene: Scene, pose, motors, steps: int, *, noise: bool = False):
    rig = SimRig(1, noise=noise)
    rig.reset(scene, Optics.blind(), np.array([pose], dtype=float), seed=0)
    poses, kinds, touch = [], [], []
    for _ in range(steps):
        touch.append(rig.step(np.array([motors], dtype=float)).touch[0])
        poses.append(rig.poses()[0])
        kinds.append(int(rig.collision[0]))
    return np.array(poses), kinds, np.array(touch)


# ------------------------------------------------------------------ the paper's rules, with the object's normal

FACE = 0.45     # x of the face an object wall and a rectangle room's wall both put before the robot


def wall_object_scene() -> Scene:
    return Scene("slab", Arena("rectangle", width=3.0, depth=3.0), 0.5,
                 objects=(SceneObject("wall", FACE + 0.05, -1.2, x2=FACE + 0.05, y2=1.2, thickness=0.1),))


def room_wall_scene() -> Scene:
    return Scene("room", Arena("rectangle", width=2 * FACE, depth=3.0), 0.5)


@pytest.mark.parametrize("incidence", [0.0, 0.25, -0.6, 0.9, -1.3])
@pytest.mark.parametrize("motors", [(1.0, 1.0), (0.5, 0.5), (-1.0, -1.0), (0.5, 1.0)])
def test_an_object_wall_acts_on_the_robot_as_the_room_wall_does(incidence, motors):
    back = motors[0] < 0
    pose = (FACE - R - 0.06, 0.0, incidence + (math.pi if back else 0.0))
    p_obj, k_obj, t_obj = drive(wall_object_scene(), pose, motors, 25)
    p_room, k_room, t_room = drive(room_wall_scene(), pose, motors, 25)
    ruled = [[k if k not in (NONE, BLOCK) else NONE for k in ks] for ks in (k_obj, k_room)]
    assert ruled[0] == ruled[1]            # a graze of 1e-12 m may block on one side and not the other
    assert any(k != NONE for k in ruled[0])
    np.testing.assert_allclose(p_obj, p_room, atol=1e-7)
    np.testing.assert_array_equal(t_obj[:, :2], t_room[:, :2])
    np.testing.assert_array_equal(t_obj[:, 2:], t_room[:, 2:])


def test_a_fast_square_hit_on_a_post_reflects_and_a_slow_oblique_one_turns_to_parallel():
    post = Scene("post", Arena("circle", radius=1.0), 0.5, objects=(SceneObject("cylinder", 0.5, 0.0, radius=0.1),))
    poses, kinds, _ = drive(post, (0.2, 0.0, 0.25), (1.0, 1.0), 12)
    assert REFLECT in kinds
    first = kinds.index(REFLECT)
    x, y, after = poses[first]
    normal = math.atan2(0.0 - y, 0.5 - x)                     # the push out keeps the body on this line
    before = poses[first - 1, 2]
    assert 0.1 < abs(wrap(before - normal)) < SP.reflect_angle
    assert wrap(after - normal) == pytest.approx(-wrap(before - normal), abs=1e-9)   # n + δ turns to n − δ
    # slow and oblique: skids round until parallel to the post's surface at the contact
    poses, kinds, _ = drive(post, (0.25, 0.08, -0.9), (0.5, 0.5), 30)
    assert SKID in kinds
    i = len(kinds) - 1 - kinds[::-1].index(SKID)
    x, y, th = poses[i]
    normal = math.atan2(0.0 - y, 0.5 - x)
    assert abs(abs(wrap(th - normal)) - math.pi / 2) < 0.3


# ------------------------------------------------------------------ touch


@pytest.mark.parametrize("kind", ["cylinder", "box", "wall"])
@pytest.mark.parametrize("backward", [False, True])
def test_driving_into_an_object_presses_the_bumper_on_the_leading_end_first(kind, backward):
    obj = {"cylinder": SceneObject("cylinder", 0.5, 0.0, radius=0.1),
           "box": SceneObject("box", 0.5, 0.0, width=0.2, depth=0.3, angle=0.3),
           "wall": SceneObject("wall", 0.45, -0.4, x2=0.45, y2=0.4, thickness=0.02)}[kind]
    scene = Scene("one", Arena("circle", radius=1.0), 0.5, objects=(obj,))
    lead, tail = (BB, FB) if backward else (FB, BB)
    for incidence in (0.0, 0.2, -0.25):
        heading = incidence + (math.pi if backward else 0.0)
        m = (-1.0, -1.0) if backward else (1.0, 1.0)
        _, kinds, touch = drive(scene, (0.0, 0.0, heading), m, 40)
        struck = [i for i, k in enumerate(kinds) if k in (REFLECT, TO_NORMAL, SKID)]
        assert struck and all(touch[i, lead] == 1 for i in struck)
        first_tail = np.flatnonzero(touch[:, tail])
        # the tail may brush a convex object only later, when the body slides past it
        assert first_tail.size == 0 or first_tail[0] > struck[0]


@pytest.mark.parametrize("kind", ["box", "wall"])
def test_front_whiskers_feel_a_flat_face_before_the_bumper_does(kind):
    obj = {"box": SceneObject("box", 0.6, 0.0, width=0.2, depth=0.5),
           "wall": SceneObject("wall", 0.5, -0.4, x2=0.5, y2=0.4, thickness=0.02)}[kind]
    scene = Scene("one", Arena("circle", radius=1.0), 0.5, objects=(obj,))
    _, _, touch = drive(scene, (0.0, 0.0, 0.0), (0.5, 0.5), 40)
    on = [int(np.flatnonzero(touch[:, c])[0]) if touch[:, c].any() else -1 for c in range(6)]
    assert on[FB] > 0 and 0 <= on[FL] < on[FB] and 0 <= on[FR] < on[FB]
    assert on[BL] == on[BR] == on[BB] == -1


def test_a_whisker_reads_one_exactly_when_its_tip_is_inside_an_object():
    scene = Scene("one", Arena("circle", radius=1.0), 0.5, objects=(SceneObject("box", 0.5, 0.0, width=0.2, depth=0.6),))
    obstacles = Obstacles(world_for(scene), SP)
    reach = R + SP.robot.whisker_reach
    a = SP.robot.whisker_angle
    for gap, want in ((0.001, 0.0), (-0.001, 1.0)):
        x = 0.4 - reach - gap                     # front-left whisker pointing straight at the face x = 0.4
        t = obstacles.touch(np.array([[x, 0.0, -a]]))
        assert t[0, FL] == want and t[0, FR] == 0 and t[0, FB] == 0


def test_a_body_resting_against_an_object_touches_it_with_the_bumper_on_that_side():
    scene = Scene("one", Arena("circle", radius=1.0), 0.5, objects=(SceneObject("cylinder", 0.0, 0.0, radius=0.1),))
    obstacles = Obstacles(world_for(scene), SP)
    d = 0.1 + R + SP.contact_gap / 2
    t = obstacles.touch(np.array([[d, 0.0, math.pi], [d, 0.0, 0.0], [d + 0.01, 0.0, math.pi]]))
    assert t[:, FB].tolist() == [1.0, 0.0, 0.0]
    assert t[:, BB].tolist() == [0.0, 1.0, 0.0]


# ------------------------------------------------------------------ moving objects


def mover_scene() -> Scene:
    box = SceneObject("box", -0.6, 0.0, width=0.1, depth=0.3, brightness=0.0,
                      path=((-0.6, 0.0), (0.6, 0.0)), speed=0.1)
    return Scene("moving", Arena("circle", radius=1.0), 0.5, 1.0, 1.0, 1.0, objects=(box,))


def test_a_moving_object_pushes_a_robot_in_its_way_and_never_overlaps_it():
    scene = mover_scene()
    rig = SimRig(1, noise=False)
    rig.reset(scene, Optics.blind(), np.array([[0.0, 0.0, math.pi / 2]]))
    xs = []
    for _ in range(80):
        rig.step(np.zeros((1, 2)))
        x, y, _ = rig.poses()[0]
        xs.append(x)
        assert clearance(scene, x, y, rig.time) >= R - 1e-9
    box_x = scene.objects[0].position_at(rig.time)[0]
    assert box_x == pytest.approx(0.2)
    assert xs[-1] == pytest.approx(box_x + 0.05 + R, abs=1e-6)     # carried along ahead of its face


def test_eyes_see_the_moving_object_where_it_is_at_the_rig_time():
    scene = mover_scene()
    rig = SimRig(2, noise=False)
    poses = np.array([[0.3, -0.6, math.pi / 2], [0.3, 0.6, -math.pi / 2]])
    first = rig.reset(scene, Optics.paired(0.6, 0.0), poses).eyes
    for _ in range(90):
        obs = rig.step(np.zeros((2, 2)))
    assert rig.time == pytest.approx(9.0)
    acc, dirs, mask = stack_optics(Optics.paired(0.6, 0.0), 2)
    want = receptor_values(scene, rig.poses(), acc, dirs, mask, 4, SP.robot.eye_height, 0.0, None, None, time=9.0)
    np.testing.assert_array_equal(obs.eyes, want)
    assert np.all(first == 1.0) and np.all(obs.eyes < 0.8)       # the box came between them (x = 0.3)


# ------------------------------------------------------------------ broad phase, marks, refusals


def test_the_broad_phase_finds_exactly_the_points_near_an_object():
    scene = OBSTACLES
    obstacles = Obstacles(world_for(scene), SP)
    rng = np.random.default_rng(6)
    p = rng.uniform(-1.1, 1.1, (3000, 2))
    for reach in (0.0, R, 0.15):
        got = obstacles.near(p[:, 0], p[:, 1], reach)
        want = np.array([clearance(scene, x, y) <= reach for x, y in p])
        assert np.array_equal(got, want)
        assert 0 < got.sum() < len(p) // 2


def test_marks_on_the_floor_do_not_stop_the_robot():
    marked = Scene("marked", objects=(SceneObject("mark", 0.3, 0.0, radius=0.3, brightness=0.0),))
    motors = np.random.default_rng(7).uniform(-1, 1, (60, 4, 2))
    start = np.array([[0.3, 0.0, 0.0], [0.0, 0.2, 1.0], [-0.5, 0.1, 2.0], [0.2, -0.5, -1.0]])
    ends = []
    for scene in (cylinder(), marked):
        rig = SimRig(4)
        rig.reset(scene, Optics.blind(), start, seed=4)
        for m in motors:
            rig.step(m)
        ends.append(rig.poses())
        assert rig._obstacles is None
    assert np.array_equal(ends[0], ends[1])


def test_reset_refuses_a_start_pose_inside_an_object():
    rig = SimRig(2)
    with pytest.raises(RigError, match=r"robot 1 .* into the cylinder at \(0\.000, 0\.000\)"):
        rig.reset(OBSTACLES, Optics.blind(), np.array([[0.0, 0.9, 0.0], [0.2, 0.0, 0.0]]))
