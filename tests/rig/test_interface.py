"""The shared Rig types: the motor quantisation rule, optics ray grids, kinematics, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import (
    MOTOR_RATES, Optics, RigError, RobotParams, ToytownError, as_motor_array, quantise_motors,
    ray_offsets, stack_optics, wheel_kinematics,
)


@pytest.mark.parametrize(
    "signal,rate",
    [(0.0, 0.0), (0.24, 0.0), (-0.24, 0.0), (0.25, 0.5), (-0.25, -0.5), (0.5, 0.5), (0.74, 0.5),
     (0.75, 1.0), (-0.75, -1.0), (1.0, 1.0), (-1.0, -1.0), (3.0, 1.0), (-7.0, -1.0), (float("nan"), 0.0),
     (-0.0, 0.0)],
)
def test_quantise_motors_maps_a_signal_to_the_nearest_of_five_rates_ties_to_the_faster(signal, rate):
    got = quantise_motors(np.array([signal]))[0]
    assert got == rate
    assert got in MOTOR_RATES


def test_quantise_motors_keeps_shape_and_sign():
    s = np.array([[0.3, -0.8], [-0.1, 0.9]])
    np.testing.assert_array_equal(quantise_motors(s), [[0.5, -1.0], [0.0, 1.0]])


def test_as_motor_array_checks_shape_and_clips():
    np.testing.assert_array_equal(as_motor_array([[2.0, np.nan]], 1), [[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        as_motor_array(np.zeros((2, 3)), 2)


def test_ray_offsets_follow_the_design_spacing():
    np.testing.assert_allclose(ray_offsets(1.0, 4), [-0.375, -0.125, 0.125, 0.375])
    np.testing.assert_allclose(ray_offsets(np.array([1.0, 2.0]), 2), [[-0.25, 0.25], [-0.5, 0.5]])


def test_ray_angles_cover_each_receptor_square_round_its_direction():
    o = Optics.paired(math.pi / 2, 0.6)
    az, el = o.ray_angles()
    assert az.shape == el.shape == (2, 16)
    np.testing.assert_allclose(az.mean(axis=1), [0.6, -0.6])
    np.testing.assert_allclose(el.mean(axis=1), [0.0, 0.0], atol=1e-15)
    assert np.ptp(az[0]) == pytest.approx(0.75 * math.pi / 2)


def test_optics_refuse_impossible_angles_and_grids():
    with pytest.raises(ValueError):
        Optics(0.0, (0.1,))
    with pytest.raises(ValueError):
        Optics(4.0, (0.1,))
    with pytest.raises(ValueError):
        Optics(1.0, (0.1,), grid=0)
    assert Optics.blind().count == 0 and Optics.paired(1.0, 0.3).eccentricity == 0.3


def test_stack_optics_masks_the_columns_a_robot_lacks():
    acc, dirs, mask = stack_optics([Optics.blind(), Optics(1.0, (0.2, -0.2, 1.0))], 2)
    assert dirs.shape == mask.shape == (2, 3)
    assert mask.tolist() == [[False] * 3, [True] * 3]
    np.testing.assert_array_equal(acc, [math.pi / 2, 1.0])
    with pytest.raises(ValueError, match="expected 3"):
        stack_optics([Optics.blind()] * 2, 3)
    with pytest.raises(ValueError, match="share a ray grid"):
        stack_optics([Optics(1.0, (0.0,), 4), Optics(1.0, (0.0,), 3)], 2)


def test_wheel_kinematics_drives_straight_and_turns_about_the_axle_midpoint():
    p = RobotParams()
    start = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    out = wheel_kinematics(start, np.array([0.2, -0.2]), np.array([0.2, 0.2]), 0.1, p)
    np.testing.assert_allclose(out[0], [0.02, 0.0, 0.0], atol=1e-15)
    assert out[1, 2] == pytest.approx(0.4 / p.wheel_base * 0.1)
    axle = np.array([p.axle_offset, 0.0])
    after = out[1, :2] + p.axle_offset * np.array([math.cos(out[1, 2]), math.sin(out[1, 2])])
    np.testing.assert_allclose(after, axle, atol=1e-15)


def test_robot_params_refuse_impossible_bodies():
    with pytest.raises(ValueError):
        RobotParams(radius=0.0)
    with pytest.raises(ValueError):
        RobotParams(wheel_base=0.3)
    with pytest.raises(ValueError):
        RobotParams(brightness_levels=1)


def test_rig_error_is_a_user_error():
    assert issubclass(RigError, ToytownError)
