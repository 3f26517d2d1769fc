"""Receptors tilted up or down (``Optics.elevations``, genotype format 3): the vectorised
ray caster against the scalar reference, both SimRig backends bit for bit, horizontal
elevations the same robot as none, and what a tilt shows of the triangle and the square."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, stack_acceptances, stack_elevations, stack_optics
from rig.scene import Arena, Scene, cylinder, load_scene
from sim import SimRig
from sim.reference import ref_receptor
from sim.vision import cast_rays, receptor_values

EYE = 0.15
SCENES = {
    "cylinder": cylinder(),
    "striped rectangle": Scene("sbox", Arena("rectangle", width=1.6, depth=2.4), 0.4, 0.0, 0.8, 1.0, 5, 0.5),
    "triangle-square": load_scene("triangle-square"),
}


def tilted(rng, n: int) -> list[Optics]:
    return [Optics((1 + rng.integers(16)) * math.pi / 16, tuple(rng.uniform(-math.pi, math.pi, 3)),
                   elevations=tuple(rng.uniform(-0.7, 0.7, 3))) for _ in range(n)]


def poses_in(scene: Scene, n: int, rng) -> np.ndarray:
    lim = scene.arena.inscribed() - 0.15
    r = lim * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(t), r * np.sin(t), rng.uniform(-math.pi, math.pi, n)], axis=1)


def read(scene, poses, optics, grid=4):
    acc, dirs, mask = stack_optics(optics, len(poses))
    return receptor_values(scene, poses, acc, dirs, mask, grid, EYE, 0.0, None, None,
                           elevations=stack_elevations(optics, len(poses)),
                           acceptances=stack_acceptances(optics, len(poses)))


def check_against_rays(scene, poses, optics, got):
    """Against the scalar reference where it models the scene (no shapes drawn), and
    everywhere against Optics.ray_angles cast ray by ray (cast_rays, itself checked
    against a scalar reference with shapes in test_objects_vision)."""
    if not scene.shapes:
        want = [[ref_receptor(scene, p, a, d, 4, EYE, e)
                 for d, e, a in zip(o.directions, o.elevation_array(), o.acceptance_array())]
                for p, o in zip(poses, optics)]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    rays = []
    for p, o in zip(poses, optics):
        az, el = o.ray_angles()
        rays.append(cast_rays(scene, p[0], p[1], EYE, p[2] + az, el).mean(axis=1))
    np.testing.assert_allclose(got, rays, rtol=0, atol=1e-9)


def eyes_on_both_backends(scene, optics, poses, motors, noise):
    out = {}
    for backend in ("numba", "numpy"):
        rig = SimRig(len(poses), noise=noise, backend=backend)
        seq = [rig.reset(scene, optics, poses, seed=list(range(len(poses)))).eyes]
        seq += [rig.step(m).eyes for m in motors]
        out[backend] = np.stack(seq)
    return out


def test_horizontal_elevations_are_no_elevations():
    o = Optics(0.5, (0.3, -0.3), elevations=(0.0, 0.0))
    assert o == Optics(0.5, (0.3, -0.3)) and o.elevations == ()
    assert stack_elevations([o, Optics.blind()], 2) is None
    with pytest.raises(ValueError, match="elevations for"):
        Optics(0.5, (0.3, -0.3), elevations=(0.1,))
    with pytest.raises(ValueError, match="must lie in"):
        Optics(0.5, (0.3,), elevations=(math.pi / 4,))


@pytest.mark.parametrize("name", ["cylinder", "striped rectangle", "triangle-square"])
@pytest.mark.parametrize("noise", [True, False])
def test_both_backends_agree_bit_for_bit_with_tilted_receptors(name, noise):
    scene = SCENES[name]
    rng = np.random.default_rng(6)
    n = 12
    poses = poses_in(scene, n, rng)
    optics = tilted(rng, n)
    optics[0] = Optics.blind()
    optics[1] = Optics(1.0, (0.2, -0.2))                 # a horizontal pair beside the tilted eyes
    motors = rng.uniform(-1.2, 1.2, (40, n, 2))
    out = eyes_on_both_backends(scene, optics, poses, motors, noise)
    assert out["numba"].tobytes() == out["numpy"].tobytes()
    assert out["numpy"][:, 2:].std() > 0.01          # the eyes see something that changes


def test_a_lowered_receptor_tells_the_triangle_from_the_square_where_a_level_one_cannot():
    # facing each shape from the same distance, a narrow receptor at eye level sees the
    # square brighter (the triangle is narrow at mid-height); tilted 8.4 deg down it sees
    # the triangle's wide base brighter, the square's bottom edge being higher
    scene = SCENES["triangle-square"]
    d = 1.0
    facing_triangle = np.array([[1.0 - d, 0.0, 0.0]])
    facing_square = np.array([[-1.0 + d, 0.0, math.pi]])
    for elev, triangle_brighter in ((0.0, False), (-3 * math.pi / 64, True)):
        o = Optics(math.pi / 16, (0.0,), elevations=(elev,))
        t, s = read(scene, facing_triangle, o)[0, 0], read(scene, facing_square, o)[0, 0]
        assert (t > s + 0.1) if triangle_brighter else (s > t + 0.1), (elev, t, s)


# ------------------------------------------------------------------ each receptor its own width (format 4)

def own_widths(rng, n: int) -> list[Optics]:
    return [Optics(1.0, tuple(rng.uniform(-math.pi, math.pi, 3)), elevations=tuple(rng.uniform(-0.4, 0.4, 3)),
                   acceptances=tuple((1 + rng.integers(16, size=3)) * math.pi / 16)) for _ in range(n)]


VARIANTS = {
    # optics with the feature, and the same optics without it
    "tilted": (lambda rng, n: tilted(rng, n), lambda o: Optics(o.acceptance, o.directions)),
    "own widths": (lambda rng, n: own_widths(rng, n),
                   lambda o: Optics(o.acceptance, o.directions, elevations=o.elevations)),
}


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_receptors_match_their_rays_cast_one_by_one(name, variant):
    make, without = VARIANTS[variant]
    scene = SCENES[name]
    rng = np.random.default_rng(5)
    poses = poses_in(scene, 60, rng)
    optics = make(rng, 60)
    got = read(scene, poses, optics)
    check_against_rays(scene, poses, optics, got)
    plain = read(scene, poses, [without(o) for o in optics])
    assert np.abs(got - plain).mean() > 0.02          # the feature changed what the receptors see


def test_equal_widths_are_the_shared_width_and_both_backends_agree_with_own_widths():
    o = Optics(1.0, (0.3, -0.3), acceptances=(0.7, 0.7))
    assert o == Optics(0.7, (0.3, -0.3)) and o.acceptances == ()
    assert Optics(1.0, (0.3, -0.3), acceptances=(0.2, 0.9)).acceptance == 0.9
    with pytest.raises(ValueError, match="acceptance angles"):
        Optics(1.0, (0.3,), acceptances=(0.0,))
    scene = SCENES["triangle-square"]
    rng = np.random.default_rng(10)
    n = 10
    poses = poses_in(scene, n, rng)
    optics = own_widths(rng, n)
    optics[0] = Optics(0.5, (0.1,))
    motors = rng.uniform(-1.2, 1.2, (30, n, 2))
    out = eyes_on_both_backends(scene, optics, poses, motors, True)
    assert out["numba"].tobytes() == out["numpy"].tobytes()
