"""Vision: the vectorised ray caster and receptors against a plain scalar reference, and
the brightness trends the paper's room must show."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, stack_optics
from rig.scene import Arena, Scene, cylinder
from sim.reference import ref_ray, ref_receptor
from sim.vision import cast_rays, receptor_values

EYE = 0.15


# ------------------------------------------------------------------ helpers

SCENES = {
    "cylinder": cylinder(),
    "striped circle": Scene("striped", Arena("circle", radius=1.3), 0.6, 0.1, 0.9, 0.7, 7, 0.6),
    "rectangle": Scene("box", Arena("rectangle", width=2.0, depth=1.2), 0.5, 0.2, 1.0, 0.8),
    "striped rectangle": Scene("sbox", Arena("rectangle", width=1.6, depth=2.4), 0.4, 0.0, 0.8, 1.0, 5, 0.5),
}


def random_poses(scene: Scene, n: int, rng: np.random.Generator, margin: float = 0.1) -> np.ndarray:
    a = scene.arena
    if a.shape == "circle":
        r = (a.radius - margin) * np.sqrt(rng.uniform(0, 1, n))
        t = rng.uniform(-math.pi, math.pi, n)
        x, y = r * np.cos(t), r * np.sin(t)
    else:
        x = rng.uniform(-a.width / 2 + margin, a.width / 2 - margin, n)
        y = rng.uniform(-a.depth / 2 + margin, a.depth / 2 - margin, n)
    return np.stack([x, y, rng.uniform(-math.pi, math.pi, n)], axis=1)


def read(scene: Scene, poses, optics, grid: int = 4) -> np.ndarray:
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    acc, dirs, mask = stack_optics(optics, len(poses))
    return receptor_values(scene, poses, acc, dirs, mask, grid, EYE, 0.0, None, None)


# ------------------------------------------------------------------ agreement with the reference


@pytest.mark.parametrize("name", sorted(SCENES))
def test_cast_rays_matches_scalar_reference_ray_by_ray(name):
    scene = SCENES[name]
    rng = np.random.default_rng(1)
    p = random_poses(scene, 300, rng)
    el = rng.uniform(-1.4, 1.4, 300)
    got = cast_rays(scene, p[:, 0], p[:, 1], EYE, p[:, 2], el)
    want = [ref_ray(scene, px, py, EYE, az, e) for (px, py, az), e in zip(p, el)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_cast_rays_broadcasts_one_eye_against_a_grid_of_rays():
    scene = SCENES["striped circle"]
    az, el = np.meshgrid(np.linspace(-3, 3, 7), np.linspace(-1, 1, 5))
    got = cast_rays(scene, 0.2, -0.4, EYE, az, el)
    assert got.shape == az.shape
    want = [[ref_ray(scene, 0.2, -0.4, EYE, a, e) for a, e in zip(ra, re)] for ra, re in zip(az, el)]
    np.testing.assert_allclose(got, want, atol=1e-9)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_receptor_values_match_scalar_reference_at_random_poses_and_optics(name):
    scene = SCENES[name]
    rng = np.random.default_rng(2)
    n, grid = 200, 4
    poses = random_poses(scene, n, rng)
    optics = [Optics((1 + rng.integers(16)) * math.pi / 16, tuple(rng.uniform(-math.pi, math.pi, 2)), grid)
              for _ in range(n)]
    got = read(scene, poses, optics, grid)
    want = [[ref_receptor(scene, p, o.acceptance, d, grid, EYE) for d in o.directions] for p, o in zip(poses, optics)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_receptor_values_match_reference_on_other_ray_grids():
    scene = SCENES["striped rectangle"]
    rng = np.random.default_rng(3)
    for grid in (1, 3, 6):
        poses = random_poses(scene, 20, rng)
        optics = Optics.paired(2.0, 0.4, grid)
        got = read(scene, poses, optics, grid)
        want = [[ref_receptor(scene, p, 2.0, d, grid, EYE) for d in optics.directions] for p in poses]
        np.testing.assert_allclose(got, want, atol=1e-9)


# ------------------------------------------------------------------ the paper's room


def test_brightness_falls_as_the_robot_nears_the_wall_it_faces():
    scene = cylinder()
    xs = np.linspace(-0.6, 0.89, 30)
    poses = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], axis=1)
    v = read(scene, poses, Optics.paired(math.pi / 2, math.pi / 8))
    for col in v.T:
        assert np.all(np.diff(col) <= 1e-12)
        assert col[-1] < col[0] - 0.5


@pytest.mark.parametrize("x", [0.6, 0.0, -0.4])
def test_brightness_rises_with_acceptance_when_facing_the_centre(x):
    scene = cylinder()
    alphas = [(1 + i) * math.pi / 16 for i in range(16)]
    heading = math.pi if x > 0 else 0.0
    v = np.array([read(scene, [(x, 0.0, heading)], Optics(a, (0.0,)))[0, 0] for a in alphas])
    assert np.all(np.diff(v) >= 0)
    assert v[-1] > v[0] + 0.5


def test_both_receptors_read_the_same_facing_the_centre_from_any_point_on_a_diameter():
    scene = cylinder()
    rng = np.random.default_rng(4)
    for _ in range(40):
        psi = rng.uniform(-math.pi, math.pi)             # the diameter's direction
        t = rng.uniform(0.0, 0.88)
        optics = Optics.paired((1 + rng.integers(16)) * math.pi / 16, rng.integers(16) * math.pi / 15)
        pose = (t * math.cos(psi), t * math.sin(psi), psi + math.pi)   # looking at the centre
        left, right = read(scene, [pose], optics)[0]
        assert left == pytest.approx(right, abs=1e-12)


def test_a_receptor_looking_up_sees_the_ceiling_and_down_the_floor():
    scene = Scene("grey", Arena("circle", radius=1.0), 0.5, 0.1, 0.3, 0.9)
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, 1.5) == pytest.approx(0.9)
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, -1.5) == pytest.approx(0.3)
    assert cast_rays(scene, 0.0, 0.0, EYE, 0.0, 0.0) == pytest.approx(0.1)


# ------------------------------------------------------------------ noise, quantisation, mask


def test_noise_and_quantisation_give_levels_in_unit_range():
    scene = cylinder()
    rng = np.random.default_rng(5)
    poses = random_poses(scene, 500, rng)
    acc, dirs, mask = stack_optics(Optics.paired(1.0, 0.5), 500)
    v = receptor_values(scene, poses, acc, dirs, mask, 4, EYE, 0.3, 8, rng)
    assert v.min() >= 0 and v.max() <= 1
    np.testing.assert_allclose(v * 7, np.round(v * 7), atol=1e-12)
    clean = receptor_values(scene, poses, acc, dirs, mask, 4, EYE, 0.0, None, None)
    assert not np.allclose(v, clean)
    assert abs(np.mean(v - clean)) < 0.05


def test_same_generator_state_gives_the_same_noisy_values():
    scene = cylinder()
    poses = random_poses(scene, 50, np.random.default_rng(6))
    acc, dirs, mask = stack_optics(Optics.paired(1.0, 0.5), 50)
    a = receptor_values(scene, poses, acc, dirs, mask, 4, EYE, 0.05, 32, np.random.default_rng(9))
    b = receptor_values(scene, poses, acc, dirs, mask, 4, EYE, 0.05, 32, np.random.default_rng(9))
    assert np.array_equal(a, b)


def test_robots_without_a_receptor_read_zero_in_that_column():
    scene = Scene("bright", Arena("circle", radius=1.0), 0.5, 0.8, 1.0, 1.0)
    optics = [Optics.blind(), Optics(1.0, (0.0,)), Optics(1.0, (0.3, -0.3, 2.0))]
    v = read(scene, np.zeros((3, 3)), optics)
    assert v.shape == (3, 3)
    assert np.all(v[0] == 0) and np.all(v[1, 1:] == 0)
    assert np.all(v[1, :1] > 0) and np.all(v[2] > 0)


def test_blind_robots_give_an_empty_eye_array():
    acc, dirs, mask = stack_optics(Optics.blind(), 4)
    v = receptor_values(cylinder(), np.zeros((4, 3)), acc, dirs, mask, 4, EYE, 0.1, 32, np.random.default_rng(0))
    assert v.shape == (4, 0)

