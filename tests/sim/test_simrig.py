"""SimRig as a Rig: conformance, determinism, refusals, batching without cross-talk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.check import check_rig
from rig.interface import Optics, Rig, RigError, quantise_motors, stack_optics
from rig.scene import Arena, Scene, cylinder
from sim import SimParams, SimRig
from sim.vision import receptor_values

ROOM = cylinder()
PAIR = Optics.paired(math.pi / 2, math.pi / 5)


def poses_for(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r = 0.8 * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(-math.pi, math.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, n)], axis=1)


def episode(rig: SimRig, seed: int, motors: np.ndarray, optics=PAIR, scene=ROOM):
    obs = [rig.reset(scene, optics, poses_for(rig.robots), seed=seed)]
    obs += [rig.step(m) for m in motors]
    return obs, rig.poses()


@pytest.mark.parametrize("robots,noise", [(1, True), (7, True), (3, False)])
def test_simrig_passes_check_rig(robots, noise):
    rig = SimRig(robots, noise=noise)
    assert isinstance(rig, Rig)
    done = check_rig(rig)
    assert "determinism" in done and "close idempotent" in done


def test_simrig_passes_check_rig_in_a_rectangular_striped_room():
    scene = Scene("box", Arena("rectangle", width=1.5, depth=2.0), 0.4, 0.1, 0.9, 0.8, 6, 0.7)
    assert "blind optics" in check_rig(SimRig(4), scene, steps=30, seed=5)


def test_same_seed_gives_bit_identical_observations_and_poses():
    motors = np.random.default_rng(1).uniform(-1, 1, (60, 20, 2))
    a, pa = episode(SimRig(20), 11, motors)
    b, pb = episode(SimRig(20), 11, motors)
    for oa, ob in zip(a, b):
        assert np.array_equal(oa.eyes, ob.eyes) and np.array_equal(oa.touch, ob.touch) and oa.time == ob.time
    assert np.array_equal(pa, pb)
    c, pc = episode(SimRig(20), 12, motors)
    assert not np.array_equal(pa, pc)


def test_robots_in_a_noiseless_batch_move_as_they_would_alone():
    motors = np.random.default_rng(2).uniform(-1, 1, (80, 5, 2))
    _, together = episode(SimRig(5, noise=False), 0, motors)
    start = poses_for(5)
    for i in range(5):
        rig = SimRig(1, noise=False)
        rig.reset(ROOM, PAIR, start[i:i + 1])
        for m in motors:
            rig.step(m[i:i + 1])
        np.testing.assert_allclose(rig.poses()[0], together[i], atol=1e-12)


def test_noiseless_eyes_are_the_unquantised_mean_of_the_rays():
    rig = SimRig(6, noise=False)
    obs = rig.reset(ROOM, PAIR, poses_for(6))
    obs = rig.step(np.full((6, 2), 0.5))
    acc, dirs, mask = stack_optics(PAIR, 6)
    want = receptor_values(ROOM, rig.poses(), acc, dirs, mask, 4, SimParams().robot.eye_height, 0.0, None, None)
    np.testing.assert_array_equal(obs.eyes, want)


def test_noisy_eyes_take_the_configured_number_of_levels():
    rig = SimRig(50)
    obs = rig.reset(ROOM, PAIR, poses_for(50))
    q = SimParams().robot.brightness_levels - 1
    np.testing.assert_allclose(obs.eyes * q, np.round(obs.eyes * q), atol=1e-9)


def test_step_records_the_quantised_rates_and_the_time():
    rig = SimRig(3)
    rig.reset(ROOM, PAIR, poses_for(3), seed=0)
    m = np.array([[0.9, -0.3], [0.1, 0.74], [-1.0, 2.0]])
    obs = rig.step(m)
    np.testing.assert_array_equal(rig.rates, quantise_motors(m))
    obs = rig.step(m)
    assert obs.time == pytest.approx(2 * SimParams().robot.control_period)


def test_contact_flag_is_set_when_a_robot_strikes_the_wall():
    rig = SimRig(2, noise=False)
    rig.reset(ROOM, Optics.blind(), np.array([[0.895, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    rig.step(np.ones((2, 2)))
    assert rig.contact.tolist() == [True, False]


def test_reset_refuses_a_start_pose_inside_a_wall():
    rig = SimRig(2)
    with pytest.raises(RigError, match="robot 1"):
        rig.reset(ROOM, PAIR, np.array([[0.0, 0.0, 0.0], [0.95, 0.0, 0.0]]))


def test_reset_refuses_eyes_above_the_ceiling_and_bad_pose_arrays():
    low = Scene("low", Arena("circle", radius=1.0), 0.1)
    with pytest.raises(RigError, match="ceiling"):
        SimRig(1).reset(low, PAIR, np.zeros((1, 3)))
    with pytest.raises(RigError, match="shape"):
        SimRig(2).reset(ROOM, PAIR, np.zeros((3, 3)))
    with pytest.raises(RigError, match="finite"):
        SimRig(1).reset(ROOM, PAIR, np.array([[np.nan, 0.0, 0.0]]))
    with pytest.raises(RigError, match="optics"):
        SimRig(2).reset(ROOM, [PAIR], np.zeros((2, 3)))


def test_step_refuses_bad_motors_and_a_rig_not_reset_or_closed():
    rig = SimRig(2)
    with pytest.raises(RigError, match="before reset"):
        rig.step(np.zeros((2, 2)))
    rig.reset(ROOM, PAIR, np.zeros((2, 3)))
    with pytest.raises(ValueError):
        rig.step(np.zeros((2, 3)))
    with rig:
        pass
    rig.close()
    with pytest.raises(RigError, match="closed"):
        rig.step(np.zeros((2, 2)))


def test_robots_must_be_a_positive_count():
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError):
            SimRig(bad)


def test_poses_returns_a_copy():
    rig = SimRig(1)
    rig.reset(ROOM, PAIR, np.zeros((1, 3)))
    rig.poses()[:] = 5.0
    assert np.all(rig.poses() == 0.0)
