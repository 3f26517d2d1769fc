"""The scalar reference step (sim.reference: one robot, one ray at a time) against SimRig:
the same poses, touch and eyes, noise off and with the rig's own noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, robot_keys, stream_normals
from rig.scene import Arena, Scene, cylinder
from sim import SimParams, SimRig
from sim.reference import ref_rate, ref_robot_step

ROOMS = {"cylinder": cylinder(), "rectangle": Scene("box", Arena("rectangle", width=1.4, depth=1.0), 0.4, 0.1, 0.9, 0.8)}


def start(scene: Scene, n: int, rng) -> np.ndarray:
    lim = scene.arena.inscribed() - 0.11
    r = lim * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(t), r * np.sin(t), rng.uniform(-math.pi, math.pi, n)], axis=1)


@pytest.mark.parametrize("room", sorted(ROOMS))
@pytest.mark.parametrize("noise", [False, True])
def test_the_scalar_reference_follows_simrig_robot_by_robot(room, noise):
    scene, params = ROOMS[room], SimParams()
    rng = np.random.default_rng(8)
    n, steps = 12, 60
    optics = Optics.paired(math.pi / 2, math.pi / 5)
    poses = start(scene, n, rng)
    motors = rng.choice([-1.0, -0.5, 0.0, 0.5, 1.0], size=(steps, n, 2))
    motors[:, :4] = 1.0                                   # some drive straight into the walls
    seeds = list(range(n))
    rig = SimRig(n, params, noise=noise)
    rig.reset(scene, optics, poses, seed=seeds)
    keys, counter = robot_keys(seeds, n), 1               # the reset drew the first eye noise
    ref = [tuple(p) for p in poses]
    hits = 0
    for t in range(steps):
        obs = rig.step(motors[t])
        hits += int(np.count_nonzero(rig.collision))
        z = None
        if noise:
            w, h, b, e = (stream_normals(keys, counter + i, c) for i, c in enumerate((2, 1, 1, 2)))
            counter += 4
        for i in range(n):
            if noise:
                z = ((w[i, 0], w[i, 1]), h[i, 0], b[i, 0], e[i])
            ref[i], touch, eyes = ref_robot_step(scene, ref[i], motors[t, i], optics.acceptance, optics.directions,
                                                 4, params, z)
            np.testing.assert_allclose(rig.poses()[i], ref[i], atol=1e-9, err_msg=f"robot {i} step {t}")
            assert obs.touch[i].tolist() == touch, f"robot {i} step {t}"
            np.testing.assert_allclose(obs.eyes[i], eyes, atol=1e-9)
    assert hits > 10


def test_the_reference_rates_are_the_five_of_the_paper():
    assert [ref_rate(s) for s in (-2.0, -0.8, -0.3, -0.1, 0.0, 0.2, 0.25, 0.74, 0.75, float("nan"))] == \
        [-1.0, -1.0, -0.5, 0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 0.0]
