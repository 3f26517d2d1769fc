"""Kinematics of the simulated robot: the five wheel rates, straight runs and turns on the spot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics, RobotParams
from rig.scene import cylinder
from sim import SimParams, SimRig
from sim.physics import drive, wrap

P = RobotParams()
DT = P.control_period


def run(motors, poses, steps: int, *, noise: bool, seed: int = 0) -> tuple[SimRig, list[np.ndarray]]:
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    rig = SimRig(len(poses), noise=noise)
    rig.reset(cylinder(), Optics.blind(), poses, seed=seed)
    track = [rig.poses()]
    m = np.broadcast_to(np.asarray(motors, dtype=float), (len(poses), 2))
    for _ in range(steps):
        rig.step(m)
        track.append(rig.poses())
    return rig, track


def test_full_speed_on_both_wheels_covers_speed_times_time_in_a_straight_line():
    steps = 40
    _, track = run([1.0, 1.0], [(-0.8, 0.1, 0.0)], steps, noise=False)
    end = track[-1][0]
    assert end[0] == pytest.approx(-0.8 + P.full_speed * DT * steps, abs=1e-12)
    assert end[1] == pytest.approx(0.1, abs=1e-12)
    assert end[2] == pytest.approx(0.0, abs=1e-12)


def test_full_speed_with_noise_stays_near_speed_times_time_and_straight():
    steps, n = 40, 50
    start = np.tile([-0.8, 0.0, 0.0], (n, 1))
    _, track = run([1.0, 1.0], start, steps, noise=True, seed=3)
    d = track[-1][:, :2] - start[:, :2]
    dist = np.hypot(d[:, 0], d[:, 1])
    want = P.full_speed * DT * steps
    assert np.all(np.abs(dist - want) < 0.05 * want)
    assert abs(np.mean(dist) - want) < 0.01 * want
    assert np.all(np.abs(d[:, 1]) < 0.15)
    assert not np.allclose(dist, want, atol=1e-6)        # the noise is really there


def test_half_rate_signals_drive_at_half_speed():
    _, track = run([0.5, 0.6], [(0.0, 0.0, math.pi / 2)], 10, noise=False)
    assert track[-1][0, 1] == pytest.approx(0.5 * P.full_speed * DT * 10, abs=1e-12)


def test_opposite_wheels_turn_on_the_spot_about_the_axle():
    steps = 8
    start = (0.1, -0.2, 0.3)
    _, track = run([-1.0, 1.0], [start], steps, noise=False)
    w = 2 * P.full_speed / P.wheel_base                  # rad/s, counter-clockwise
    axle = np.array(start[:2]) + P.axle_offset * np.array([math.cos(start[2]), math.sin(start[2])])
    for i, p in enumerate(track):
        assert wrap(p[0, 2] - start[2] - w * DT * i) == pytest.approx(0.0, abs=1e-9)
        assert np.hypot(*(p[0, :2] - axle)) == pytest.approx(P.axle_offset, abs=1e-12)
        assert np.hypot(*(p[0, :2] - start[:2])) <= 2 * P.axle_offset + 1e-12


def test_reversed_opposite_wheels_turn_clockwise():
    _, track = run([1.0, -1.0], [(0.0, 0.0, 0.0)], 1, noise=False)
    assert track[-1][0, 2] == pytest.approx(-2 * P.full_speed / P.wheel_base * DT, abs=1e-12)


def test_one_wheel_stopped_pivots_round_the_stopped_wheel():
    # left wheel still, right at full: the robot turns CCW about its left wheel
    start = np.array([[0.0, 0.0, 0.0]])
    out, _ = drive(start, np.array([[0.0, 1.0]]), P)
    left_wheel = np.array([P.axle_offset, P.wheel_base / 2])
    c, th = out[0, :2], out[0, 2]
    wheel_after = c + P.axle_offset * np.array([math.cos(th), math.sin(th)]) \
        + P.wheel_base / 2 * np.array([-math.sin(th), math.cos(th)])
    np.testing.assert_allclose(wheel_after, left_wheel, atol=1e-12)


def test_a_stopped_robot_does_not_move_even_with_noise():
    rng = np.random.default_rng(0)
    start = np.array([[0.2, 0.3, 1.0], [0.0, 0.0, -2.0]])
    out, forward = drive(start, np.zeros((2, 2)), P, rng.standard_normal((2, 2)), rng.standard_normal(2))
    np.testing.assert_array_equal(out, start)
    np.testing.assert_array_equal(forward, 0.0)


def test_wheel_noise_scales_with_its_parameter():
    rng = np.random.default_rng(1)
    n = 2000
    start = np.zeros((n, 3))
    wheel, heading = rng.standard_normal((n, 2)), rng.standard_normal(n)
    spread = []
    for noise in (0.02, 0.08):
        p = RobotParams(wheel_noise=noise, heading_noise=0.0)
        out, _ = drive(start, np.ones((n, 2)), p, wheel, heading)
        spread.append(np.std(out[:, 0]))
    assert spread[1] == pytest.approx(4 * spread[0], rel=0.02)


def test_sim_params_reject_bad_constants():
    with pytest.raises(ValueError):
        SimParams(restitution=1.5)
    with pytest.raises(ValueError):
        SimParams(fast_speed=-1.0)
    with pytest.raises(ValueError):
        SimParams(normal_angle=2.0)
    assert SimParams().max_turn == pytest.approx(SimParams().turn_rate * P.control_period)
