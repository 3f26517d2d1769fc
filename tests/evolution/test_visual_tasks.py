"""The gantry papers' visual tasks: shapes drawn as stated, the swap between trials is the
half-turned start, and a controller that does not look cannot win the triangle task."""

import math

import numpy as np

from evolution.panel import run_policy, steer
from evolution.tasks import get_task
from rig.interface import Optics, RobotParams
from rig.scene import Shape, load_scene
from sim import SimRig
from sim.vision import cast_rays

EYE = 0.15


def test_a_ray_sees_the_triangle_inside_its_outline_and_the_wall_outside_it():
    scene = load_scene("triangle-square")
    tri = next(s for s in scene.shapes if s.kind == "triangle")
    sq = next(s for s in scene.shapes if s.kind == "rectangle")

    def look(target, eye=(0.0, 0.0)):
        dx, dy, dz = target[0] - eye[0], target[1] - eye[1], target[2] - EYE
        return float(cast_rays(scene, eye[0], eye[1], EYE, math.atan2(dy, dx), math.atan2(dz, math.hypot(dx, dy))))

    base = tri.z - tri.height / 2
    assert look((tri.x, 0.0, tri.z)) == 1.0                                        # the middle
    assert look((tri.x, 0.9 * tri.width / 2, base + 0.05 * tri.height)) == 1.0    # near a base corner
    assert look((tri.x, 0.9 * tri.width / 2, base + 0.9 * tri.height)) == 0.0     # beside the apex: the wall
    assert look((sq.x, 0.9 * sq.width / 2, sq.z + 0.45 * sq.height)) == 1.0       # the square's corner is drawn
    assert look((tri.x, 0.0, tri.z + 0.6 * tri.height)) == 0.0                    # above the apex


def test_a_trial_with_the_shapes_swapped_looks_like_the_half_turned_start():
    scene = load_scene("triangle-square")
    tri, sq = scene.shapes
    swapped = scene.__class__(**{**scene.__dict__, "shapes": (
        Shape("triangle", sq.x, sq.y, sq.facing, tri.width, tri.height, tri.z),
        Shape("rectangle", tri.x, tri.y, tri.facing, sq.width, sq.height, sq.z))})
    rng = np.random.default_rng(0)
    p = np.stack([rng.uniform(-0.6, 0.6, 20), rng.uniform(-0.5, 0.5, 20), rng.uniform(-math.pi, math.pi, 20)], axis=1)
    turned = np.stack([-p[:, 0], -p[:, 1], p[:, 2] + math.pi], axis=1)
    optics = Optics(math.pi / 6, (0.4, 0.0, -0.4))
    a = SimRig(20, noise=False).reset(swapped, optics, p).eyes
    b = SimRig(20, noise=False).reset(scene, optics, turned).eyes
    assert np.abs(a - b).max() < 1e-6
    assert np.abs(a - SimRig(20, noise=False).reset(scene, optics, p).eyes).max() > 0.1   # the swap is visible


def test_the_triangle_task_swaps_every_odd_trial_and_keeps_going_to_the_nearer_shape_below_its_level():
    task = get_task("triangle-not-square")
    scene = task.scene
    p = task.start_pose(3, scene, RobotParams())
    assert np.array_equal(task.trial_start(p, 0), p) and np.array_equal(task.trial_start(p, 2), p)
    q = task.trial_start(p, 1)
    assert np.allclose(q[:2], -p[:2]) and abs(math.remainder(q[2] - p[2] - math.pi, 2 * math.pi)) < 1e-12
    # a blind "approach whichever white shape is nearer" controller: its worst trial is its square, so it
    # stays below the level, yet above standing still (the slope evolution climbs; evolution.visual_tasks)
    shapes = np.array([[s.x - 0.2 * math.cos(s.facing + math.pi), s.y] for s in scene.shapes])

    def nearer(p, t, s):
        d = np.hypot(p[:, None, 0] - shapes[None, :, 0], p[:, None, 1] - shapes[None, :, 1])
        return steer(p, shapes[np.argmin(d, axis=1)])
    fit = run_policy(task, nearer, range(64)).reshape(-1, 4).min(axis=1)
    assert (fit < task.level).all() and fit.max() <= 0.3 * task.level
    still = run_policy(task, lambda p, t, s: np.zeros((len(p), 2)), range(64)).reshape(-1, 4).min(axis=1)
    assert np.median(fit) > np.median(still) + 20


def test_first_shape_names_the_shape_whose_front_a_path_reaches_first():
    from evolution.tasks import get_task
    from evolution.visual_tasks import _front, first_shape
    scene = get_task("triangle-not-square").scene
    tri, sq = _front(scene, "triangle"), _front(scene, "rectangle")

    def path(*points):  # straight legs through the points, 50 poses each
        legs = [np.linspace(a, b, 50) for a, b in zip(points[:-1], points[1:])]
        xy = np.concatenate(legs)
        return np.column_stack([xy, np.zeros(len(xy))])

    centre = np.zeros(2)
    assert first_shape(path(centre, tri), scene) == "triangle"
    assert first_shape(path(centre, sq), scene) == "square"
    assert first_shape(path(centre, sq, tri), scene) == "square"   # the first one reached counts
    assert first_shape(path(centre, tri, sq), scene) == "triangle"
    assert first_shape(path(centre, np.array([0.0, 0.5])), scene) == "neither"


def test_paired_trials_give_each_odd_trial_its_partners_seed_and_leave_other_tasks_alone():
    from evolution.episode import EpisodeSpec
    task = get_task("triangle-not-square")
    specs = [(0, 0, 10), (0, 1, 11), (0, 2, 12), (0, 3, 13), (1, 0, 20), (1, 1, 21), (2, 3, 33)]
    assert task.pair_trials(specs) == [(0, 0, 10), (0, 1, 10), (0, 2, 12), (0, 3, 12), (1, 0, 20), (1, 1, 20),
                                       (2, 3, 33)]   # an odd trial without its partner keeps its own seed
    objs = task.pair_trials([EpisodeSpec(*s) for s in specs[:2]])
    assert objs == [EpisodeSpec(0, 0, 10), EpisodeSpec(0, 1, 10)]
    assert get_task("approach-target").pair_trials(specs) == specs
    # the pair: one start and its half turn, under the same noise
    poses, noise = task.trial_starts([5, 6, 7, 8], task.scene, RobotParams())
    assert noise == [5, 5, 7, 7]
    assert np.allclose(poses[1, :2], -poses[0, :2]) and np.allclose(poses[3, :2], -poses[2, :2])
    poses, noise = task.trial_starts([5, 6, 7, 8], task.scene, RobotParams(), paired=False)
    assert noise == [5, 6, 7, 8] and not np.allclose(poses[1, :2], -poses[0, :2])


def test_a_controller_that_does_not_look_meets_the_square_in_every_pair():
    """Driving in an arc whatever it sees: paired, it never reaches the same shape first in
    both trials of a pair; drawn on their own, the trials let it (the luck selection climbed on)."""
    from evolution.panel import ROBOT
    from evolution.visual_tasks import first_shape
    task = get_task("triangle-not-square")
    scene, seeds = task.scene, list(range(500, 564))
    same = {}
    for paired in (True, False):
        p0, noise = task.trial_starts(seeds, scene, ROBOT, paired)
        rig = SimRig(len(seeds))
        rig.reset(scene, Optics.blind(), p0, seed=noise)
        traj = [rig.poses()]
        for _ in range(300):
            rig.step(np.tile([1.0, 0.97], (len(seeds), 1)))
            traj.append(rig.poses())
        first = [first_shape(p, scene) for p in np.stack(traj, axis=1)]
        pairs = list(zip(first[0::2], first[1::2]))
        same[paired] = sum(a == b != "neither" for a, b in pairs)
        if paired:
            assert sum(a != "neither" and b != "neither" for a, b in pairs) >= 5   # it does reach shapes
    assert same[True] == 0 and same[False] >= 1


def test_a_run_pairs_a_swap_tasks_trials_and_a_run_made_before_pairing_does_not(tmp_path):
    from evolution.config import Experiment, stored_experiment
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    task = get_task("triangle-not-square")
    exp = Experiment(task=task.name, population=3, trials=4, trial_groups=2, record="none", genetic_receptors=True)
    seeds = np.arange(24, dtype=np.int64).reshape(3, 8)
    for paired in (True, False):
        ev = Evolution(exp.replace(paired_swaps=paired), RunDir(tmp_path / str(paired)), task.scene)
        ev.start()
        got = {(i, t): s for i, t, s in ev.make_job(seeds).specs}
        from evolution.champions import _job   # the re-evaluations' and confirmations' jobs too
        again = _job(ev, [(2, t, 100 + t) for t in range(4)]).specs
        ev.close()
        assert all(got[(i, t)] == seeds[i, t - 1 if paired and t % 2 else t] for i in range(3) for t in range(8))
        assert [s for _, _, s in again] == ([100, 100, 102, 102] if paired else [100, 101, 102, 103])
    old = {k: v for k, v in exp.to_dict().items() if k != "paired_swaps"}
    assert exp.paired_swaps and not stored_experiment(old, "old run").paired_swaps
