"""Touch: bumpers on contact (front or back half), whiskers feeling a wall before the body does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import TOUCH_SENSORS, Optics
from rig.scene import Arena, Scene, cylinder
from sim import SimParams, SimRig
from sim.touch import touch_sensors

SP = SimParams()
R = SP.robot.radius
ROOM = cylinder()
FB, BB, FL, FR, BL, BR = range(6)


def approach(psi: float, incidence: float, motors, steps: int, scene: Scene = ROOM, start_gap: float = 0.3,
             backward: bool = False):
    """Touch readings, step by step, of a robot set off toward the room wall at ``psi``."""
    d = scene.arena.radius - R - start_gap
    heading = psi + incidence + (math.pi if backward else 0.0)
    rig = SimRig(1, noise=False)
    rig.reset(scene, Optics.blind(), np.array([[d * math.cos(psi), d * math.sin(psi), heading]]))
    return np.array([rig.step(np.array([motors], dtype=float)).touch[0] for _ in range(steps)])


def first(track: np.ndarray, col: int) -> int:
    on = np.flatnonzero(track[:, col] > 0)
    return int(on[0]) if on.size else -1


def test_touch_columns_follow_the_interface_order():
    assert TOUCH_SENSORS[FB] == "front_bumper" and TOUCH_SENSORS[BR] == "back_right_whisker"


def test_nothing_is_touched_in_the_middle_of_the_room():
    poses = np.array([[0.0, 0.0, a] for a in np.linspace(-3, 3, 13)])
    assert np.all(touch_sensors(ROOM.arena, poses, SP) == 0)


@pytest.mark.parametrize("psi", np.linspace(-math.pi, math.pi, 9)[:-1])
@pytest.mark.parametrize("incidence", [0.0, 0.4, -0.7])
def test_driving_forward_into_the_wall_presses_the_front_bumper_only(psi, incidence):
    track = approach(psi, incidence, [1.0, 1.0], 40)
    hit = first(track, FB)
    assert hit >= 0
    assert np.all(track[:, BB] == 0)
    assert set(np.unique(track)) <= {0.0, 1.0}


@pytest.mark.parametrize("psi", np.linspace(-math.pi, math.pi, 9)[:-1])
@pytest.mark.parametrize("incidence", [0.0, 0.4, -0.7])
def test_driving_backward_into_the_wall_presses_the_back_bumper_only(psi, incidence):
    track = approach(psi, incidence, [-1.0, -1.0], 40, backward=True)
    assert first(track, BB) >= 0
    assert np.all(track[:, FB] == 0)


@pytest.mark.parametrize("psi", [0.0, 1.3, -2.9])
def test_front_whiskers_fire_before_the_front_bumper_on_a_square_approach(psi):
    track = approach(psi, 0.0, [0.5, 0.5], 60)
    bump = first(track, FB)
    assert bump > 0
    assert 0 <= first(track, FL) < bump and 0 <= first(track, FR) < bump
    assert np.all(track[:, [BL, BR]] == 0)


@pytest.mark.parametrize("psi", [0.5, -1.7])
def test_back_whiskers_fire_before_the_back_bumper_when_reversing(psi):
    track = approach(psi, 0.0, [-0.5, -0.5], 60, backward=True)
    bump = first(track, BB)
    assert bump > 0
    assert 0 <= first(track, BL) < bump and 0 <= first(track, BR) < bump
    assert np.all(track[:, [FL, FR]] == 0)


def test_the_whisker_on_the_side_of_the_wall_fires_first():
    # wall ahead and to the left (the robot's axis is turned clockwise off the normal)
    track = approach(0.0, -0.6, [0.5, 0.5], 60)
    assert 0 <= first(track, FL) < first(track, FB)
    assert first(track, FR) < 0 or first(track, FL) < first(track, FR)
    mirrored = approach(0.0, 0.6, [0.5, 0.5], 60)
    assert 0 <= first(mirrored, FR) < first(mirrored, FB)


def test_a_whisker_reads_one_exactly_when_its_tip_is_beyond_the_wall():
    reach = R + SP.robot.whisker_reach
    a = SP.robot.whisker_angle
    # front-left whisker pointing straight at the +x wall: its tip is at x + reach
    for gap, want in ((0.001, 0.0), (-0.001, 1.0)):
        x = ROOM.arena.radius - reach - gap
        t = touch_sensors(ROOM.arena, np.array([[x, 0.0, -a]]), SP)
        assert t[0, FL] == want
        assert t[0, FR] == 0


def test_a_body_resting_against_a_rectangle_wall_touches_it_with_the_right_bumper():
    box = Scene("box", Arena("rectangle", width=1.0, depth=1.0), 0.5)
    poses = np.array([[0.5 - R, 0.0, 0.0], [0.5 - R, 0.0, math.pi], [0.0, 0.0, 0.0]])
    t = touch_sensors(box.arena, poses, SP)
    assert t[:, FB].tolist() == [1.0, 0.0, 0.0]
    assert t[:, BB].tolist() == [0.0, 1.0, 0.0]


def test_a_robot_in_a_rectangle_corner_touches_both_walls():
    box = Scene("box", Arena("rectangle", width=1.0, depth=1.0), 0.5)
    # heading +x in the (+x, +y) corner: the +x wall ahead, the +y wall on the left side
    t = touch_sensors(box.arena, np.array([[0.5 - R, 0.5 - R, 0.0]]), SP)
    assert t[0, FB] == 1 and t[0, FL] == 1
