"""SimRig's compiled step (numba) against its numpy path: the same poses, touch, eyes,
rates and collisions bit for bit, in round and rectangular rooms, noise on and off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, RobotParams
from rig.scene import Arena, Scene, cylinder
from sim import SimParams, SimRig
from sim.rig import NOISE_BLOCK

ROOMS = {
    "cylinder": cylinder(),
    "small grey circle": Scene("small", Arena("circle", radius=0.35), 0.45, 0.3, 0.9, 0.6),
    "rectangle": Scene("box", Arena("rectangle", width=1.5, depth=0.9), 0.4, 0.1, 0.9, 0.8),
}


def optics_mix(n: int) -> list[Optics]:
    """Pairs of every acceptance, single eyes, three eyes and blind robots in one batch."""
    out = []
    for i in range(n):
        if i % 5 == 0:
            out.append(Optics.blind())
        elif i % 5 == 1:
            out.append(Optics((1 + i % 16) * math.pi / 16, (0.3 * i,)))
        elif i % 5 == 2:
            out.append(Optics(math.pi, (0.0, 2.0, -2.5)))
        else:
            out.append(Optics.paired((1 + i % 16) * math.pi / 16, (i % 16) * math.pi / 15))
    return out


def start_poses(scene: Scene, n: int, rng) -> np.ndarray:
    a = scene.arena
    lim = a.inscribed() - 0.101
    r = lim * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(t), r * np.sin(t), rng.uniform(-math.pi, math.pi, n)], axis=1)


def run(backend: str, scene: Scene, optics, poses, motors, *, noise: bool, params: SimParams | None = None):
    rig = SimRig(len(poses), params, noise=noise, backend=backend)
    obs = rig.reset(scene, optics, poses, seed=list(range(50, 50 + len(poses))))
    assert (rig._compiled is not None) == (backend == "numba")
    out = [obs.eyes, obs.touch]
    for m in motors:
        o = rig.step(m)
        out += [o.eyes, o.touch, rig.poses(), rig.rates, rig.contact, rig.collision, np.array([o.time])]
    return out


def motor_sequence(rng, steps: int, n: int) -> np.ndarray:
    """Random signals with runs of full speed (fast wall hits), NaN and out-of-range values."""
    m = rng.uniform(-1.3, 1.3, (steps, n, 2))
    m[::6, : n // 3] = 1.0
    m[3::7, n // 3: n // 2] = -1.0
    m[5, 0, 0] = np.nan
    m[9, 1, 1] = np.inf
    return m


@pytest.mark.parametrize("room", sorted(ROOMS))
@pytest.mark.parametrize("noise", [True, False])
def test_the_compiled_step_equals_the_numpy_step_bit_for_bit(room, noise):
    scene = ROOMS[room]
    rng = np.random.default_rng(3)
    n, steps = 23, NOISE_BLOCK + 40          # crosses a block of drawn-ahead noise
    poses = start_poses(scene, n, rng)
    motors = motor_sequence(rng, steps, n)
    optics = optics_mix(n)
    fast = run("numba", scene, optics, poses, motors, noise=noise)
    slow = run("numpy", scene, optics, poses, motors, noise=noise)
    for t, (a, b) in enumerate(zip(fast, slow)):
        assert a.dtype == b.dtype and a.shape == b.shape, f"item {t}"
        assert a.tobytes() == b.tobytes(), f"item {t} differs"
    kinds = np.concatenate([slow[i] for i in range(7, len(slow), 7)])
    assert len(set(kinds.tolist())) >= 3          # reflections, turns, skids or blocks happened


@pytest.mark.parametrize("optics", [Optics.blind(), Optics.paired(math.pi / 2, math.pi / 5)])
def test_the_compiled_step_keeps_the_noise_order_of_blind_and_sighted_batches(optics):
    # receptor noise off: the eyes draw nothing, so only wheels, heading and bounce advance the streams
    params = SimParams(robot=RobotParams(receptor_noise=0.0))
    rng = np.random.default_rng(4)
    poses = start_poses(cylinder(), 9, rng)
    motors = motor_sequence(rng, 50, 9)
    for p in (None, params):
        fast = run("numba", cylinder(), optics, poses, motors, noise=True, params=p)
        slow = run("numpy", cylinder(), optics, poses, motors, noise=True, params=p)
        assert all(a.tobytes() == b.tobytes() for a, b in zip(fast, slow))


def test_receptor_grids_the_kernels_do_not_cover_take_the_numpy_path_and_striped_rooms_the_compiled_one():
    striped = Scene("striped", Arena("circle", radius=1.0), 0.5, 0.1, 0.9, 0.8, 6, 0.7)
    rig = SimRig(2)
    rig.reset(striped, Optics.paired(1.0, 0.5), np.zeros((2, 3)), seed=1)
    assert rig._compiled is not None and not rig._compiled.plain
    rig.reset(cylinder(), Optics.paired(1.0, 0.5, grid=8), np.zeros((2, 3)), seed=1)
    assert rig._compiled is None
    rig.reset(cylinder(), Optics.paired(1.0, 0.5), np.zeros((2, 3)), seed=1)
    assert rig._compiled is not None


def test_a_bad_backend_or_motor_array_is_refused():
    with pytest.raises(ValueError, match="backend"):
        SimRig(2, backend="cuda")
    rig = SimRig(2)
    rig.reset(cylinder(), Optics.paired(1.0, 0.5), np.zeros((2, 3)), seed=1)
    with pytest.raises(ValueError, match=r"motors must have shape \(2, 2\)"):
        rig.step(np.zeros((3, 2)))
