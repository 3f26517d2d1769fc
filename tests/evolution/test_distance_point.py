"""D(t) at the body centre or at the axle midpoint (the open choice of where "distance travelled" is measured)."""

import numpy as np
import pytest

from evolution.fitness import e1_distance, e3_distance_centre, step_distances
from rig.interface import RobotParams, wheel_kinematics


def spin_on_the_spot(steps: int = 100) -> np.ndarray:
    r = RobotParams()
    poses = [np.array([[0.3, 0.0, 0.0]])]
    for _ in range(steps):
        poses.append(wheel_kinematics(poses[-1], np.array([-r.full_speed]), np.array([r.full_speed]),
                                      r.control_period, r))
    return np.concatenate(poses)[None]


def test_spinning_on_the_spot_travels_at_the_centre_but_not_at_the_axle():
    a = RobotParams().axle_offset
    poses = spin_on_the_spot()
    centre = e1_distance(poses, None, 1.0)[0]
    axle = e1_distance(poses, None, 1.0, offset=a)[0]
    assert axle == pytest.approx(0.0, abs=1e-9)
    assert centre > 0.1


def test_a_straight_run_travels_the_same_at_either_point_and_g_stays_the_body_centres():
    poses = np.zeros((1, 11, 3))
    poses[0, :, 0] = np.linspace(0, 0.2, 11)
    assert step_distances(poses, 0.04).sum() == pytest.approx(step_distances(poses).sum())
    assert e3_distance_centre(poses, None, 1.0, offset=0.04) == pytest.approx(e3_distance_centre(poses, None, 1.0))
