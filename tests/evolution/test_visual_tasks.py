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
