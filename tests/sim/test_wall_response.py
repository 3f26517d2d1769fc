"""The two readings of the paper's "noisy reflection": mirror keeps the robot facing the wall, reflect sends it off."""

import math

import numpy as np
import pytest

from rig.interface import Optics
from rig.scene import cylinder
from sim import SimParams, SimRig
from sim.collision import REFLECT
from sim.physics import wrap
from sim.reference import ref_collide

ROOM = cylinder()


def hits_into_wall(response: str, backend: str = "numba", n: int = 40, steps: int = 100):
    """Robots at full speed toward the wall at up to 35° incidence: steps each spends striking it, final poses."""
    rng = np.random.default_rng(0)
    r, ph = rng.uniform(0.5, 0.85, n), rng.uniform(-math.pi, math.pi, n)
    poses = np.stack([r * np.cos(ph), r * np.sin(ph), ph + rng.uniform(-0.6, 0.6, n)], axis=1)
    rig = SimRig(n, SimParams(wall_response=response), backend=backend)
    rig.reset(ROOM, [Optics.paired(1.0, 0.5)] * n, poses, seed=np.arange(n, dtype=np.uint64))
    hits = np.zeros(n)
    for _ in range(steps):
        rig.step(np.ones((n, 2)))
        hits += rig.collision != 0
    return hits, rig.poses()


@pytest.mark.parametrize("backward", [False, True])
def test_reflect_turns_the_leading_end_away_from_the_wall_and_mirror_keeps_it_facing_the_wall(backward):
    d = ROOM.arena.radius - SimParams().robot.radius - 0.005
    incidence = 0.2
    start = (d, 0.0, incidence + (math.pi if backward else 0.0))
    f = -0.2 if backward else 0.2
    after = np.array([[start[0] + 0.02, 0.0, start[2]]])
    for response, away in (("mirror", False), ("reflect", True)):
        p = SimParams(wall_response=response)
        pose, kind, normal, _ = ref_collide(ROOM.arena, after[0], f, p)
        assert kind == REFLECT
        lead = pose[2] + (math.pi if backward else 0.0)
        assert (math.cos(wrap(lead - normal)) < 0) == away
        expected = -incidence + (math.pi if response == "reflect" else 0.0)
        assert wrap(lead - normal - expected) == pytest.approx(0.0, abs=1e-9)


def test_driven_full_speed_at_the_wall_a_mirrored_robot_strikes_it_nearly_every_step_a_reflected_one_rarely():
    mirror, _ = hits_into_wall("mirror")
    reflect, _ = hits_into_wall("reflect")
    assert mirror.mean() > 60 and reflect.mean() < 10


def test_the_reflect_response_is_bit_identical_on_the_compiled_and_numpy_paths():
    a = hits_into_wall("reflect", "numba", steps=40)
    b = hits_into_wall("reflect", "numpy", steps=40)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_an_unknown_wall_response_is_refused():
    with pytest.raises(ValueError, match="wall_response"):
        SimParams(wall_response="bounce")
