"""The pose lattice (``SimParams.pose_grid``, ``sim.lattice``): every pose the sim reaches is a
lattice point, no body is pushed into a wall or an object by the rounding, both backends agree
bit for bit, and noise off means no lattice."""

import math

import numpy as np
import pytest

from evolution.arena import random_free_pose
from rig.interface import HEADING_QUANTUM, POSITION_QUANTUM, Optics, RobotParams
from rig.scene import cylinder, load_scene
from sim import SimParams, SimRig
from sim.collision import body_clearance
from sim.lattice import heading_on_grid, snap

ROBOT = RobotParams()
GRID = SimParams(pose_grid=True)


def on_lattice(poses: np.ndarray) -> np.ndarray:
    """Per pose: x, y and heading are whole multiples of their quanta, bit for bit."""
    xy = poses[..., :2]
    kx = np.rint(xy / POSITION_QUANTUM) * POSITION_QUANTUM
    kh = np.rint(poses[..., 2] / HEADING_QUANTUM) * HEADING_QUANTUM
    return (kx.view(np.uint64) == xy.view(np.uint64)).all(axis=-1) & (kh.view(np.uint64) == poses[..., 2].view(np.uint64))


def _run(scene, backend, params=GRID, noise=True, n=16, steps=200):
    rng = np.random.default_rng(7)
    p0 = np.stack([random_free_pose(np.random.default_rng(s), scene, ROBOT.radius) for s in range(n)])
    rig = SimRig(n, params, backend=backend, noise=noise)
    rig.reset(scene, Optics.paired(0.6, 0.4), p0, seed=list(range(n)))
    poses, kinds, obs_all = [rig.poses()], [], []
    for k in range(steps):
        motors = np.ones((n, 2)) if k % 40 < 25 else rng.uniform(-1, 1, (n, 2))   # into the walls and objects
        obs = rig.step(motors)
        poses.append(rig.poses())
        kinds.append(rig.collision.copy())
        obs_all.append(np.concatenate([obs.eyes.ravel(), obs.touch.ravel()]))
    return rig, np.array(poses), np.array(kinds), np.array(obs_all)


@pytest.mark.parametrize("name", ["cylinder", "box-room", "obstacles", "moving-object", "maze"])
def test_every_pose_is_on_the_lattice_and_the_backends_agree_bit_for_bit(name):
    scene = load_scene(name)
    rig, a, kinds, oa = _run(scene, "numba")
    _, b, _, ob = _run(scene, "numpy")
    assert (kinds != 0).any(), "no robot struck anything: the test would not see the rounding at a wall"
    assert np.array_equal(a, b) and np.array_equal(oa, ob)
    share = on_lattice(a).mean()
    if scene.objects:  # a body squeezed between objects may keep its unsnapped place (sim.lattice)
        assert share > 0.99, share
    else:
        assert share == 1.0
    assert body_clearance(scene.arena, a.reshape(-1, 3), ROBOT.radius).min() >= -1e-9
    obstacles = rig._obstacles
    if obstacles is not None:  # the final poses are clear of the objects where they were at the end
        assert not obstacles.overlaps(a[-1], tolerance=1e-9)


def test_without_the_lattice_or_without_noise_the_sim_is_as_before():
    scene = cylinder()
    _, plain, _, _ = _run(scene, "numba", params=SimParams())
    assert on_lattice(plain[1:]).mean() < 0.01        # float poses: off the lattice almost always
    _, quiet_grid, _, _ = _run(scene, "numba", params=GRID, noise=False)
    _, quiet, _, _ = _run(scene, "numba", params=SimParams(), noise=False)
    assert np.array_equal(quiet_grid, quiet)           # noise off: no lattice either


def test_the_lattice_adds_almost_nothing_to_the_motion_noise():
    """Rounding moves a start pose by at most half a quantum; after a step (from a start
    rounded too, so turned by up to half a heading quantum: 20 mm x 1.9e-4 rad = 3.8 µm) by at
    most 1.5 position quanta (23 µm), against the step's wheel noise of about 1 mm."""
    scene = cylinder()
    _, plain, _, _ = _run(scene, "numpy", params=SimParams(), steps=1)
    _, grid, _, _ = _run(scene, "numpy", steps=1)
    d = np.abs(grid - plain)
    assert d[0, :, :2].max() <= POSITION_QUANTUM / 2 and d[0, :, 2].max() <= HEADING_QUANTUM / 2
    assert d[1, :, :2].max() <= 1.5 * POSITION_QUANTUM and d[1, :, 2].max() <= HEADING_QUANTUM


def test_headings_wrap_onto_the_lattice_in_minus_pi_to_pi():
    h = heading_on_grid(np.array([math.pi, -math.pi, math.pi - 1e-9, 3.0, -3.0, 0.0]))
    assert h[0] == h[1] == h[2] == -math.pi
    assert ((h >= -math.pi) & (h < math.pi)).all()
    k = h / HEADING_QUANTUM
    assert np.array_equal(k, np.rint(k))


def test_a_body_on_the_wall_is_rounded_inward_never_into_it():
    """A body resting exactly on the round wall (as a collision leaves it), where plain rounding
    would put it partly outside: it goes to a clear corner of its cell."""
    scene = cylinder()
    free = scene.arena.radius - ROBOT.radius
    angles = np.linspace(-math.pi, math.pi, 721)[:-1]
    at_wall = np.stack([free * np.cos(angles), free * np.sin(angles), angles], axis=1)
    rounded = at_wall.copy()
    rounded[:, :2] = np.rint(at_wall[:, :2] / POSITION_QUANTUM) * POSITION_QUANTUM
    assert (body_clearance(scene.arena, rounded, ROBOT.radius) < 0).any(), "no case where rounding goes outside"
    got = snap(at_wall, scene.arena, ROBOT.radius)
    assert body_clearance(scene.arena, got, ROBOT.radius).min() >= 0.0
    assert on_lattice(got).all()
    assert np.abs(got[:, :2] - at_wall[:, :2]).max() <= POSITION_QUANTUM
