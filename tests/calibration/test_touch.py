"""The touch mapping from presses: pure functions over board readings, and over the simulated board."""

from __future__ import annotations

import math

import numpy as np
import pytest
import serial

from calibration.touch import (
    DEFAULT_LAYOUT, Press, Sensor, find_press, parse_layout, rest_levels, touch_calibration, wait_for_press,
    wait_for_release,
)
from rig.gantry.calibration import CalibrationError, TouchCalibration
from rig.gantry.touch import TouchBoard
from rig.interface import RobotParams
from sim.gantry.touchboard import TouchBoardConfig, mock_touch_board

REST = np.array([[40, 900, 35], [42, 898, 37], [39, 903, 36], [41, 899, 34]], float)


def test_a_press_is_the_one_channel_that_left_its_rest_level_either_way():
    rest, noise = rest_levels(REST)
    assert find_press(REST + 3, rest, noise) is None                           # noise is not a press
    p = find_press(np.array([[40, 120, 36], [41, 118, 35]]), rest, noise)
    assert p.channel == 1 and p.pressed < p.rest                               # pressing lowers this one
    with pytest.raises(CalibrationError, match="channels 0, 2 changed together"):
        find_press(np.array([[800, 900, 800]] * 2), rest, noise)


def test_the_mapping_puts_each_sensor_on_its_channel_with_a_threshold_half_way():
    layout = parse_layout("bumper@0,whisker@-40")
    cal = touch_calibration(layout, [Press(2, 40.0, 880.0), Press(0, 900.0, 100.0)])
    a, b = cal.channels
    assert (a.channel, a.kind, a.angle, a.threshold, a.invert) == (2, "bumper", 0.0, 460, False)
    assert (b.channel, b.kind, b.invert, b.threshold) == (0, "whisker", True, 500) and b.angle == pytest.approx(math.radians(-40))
    with pytest.raises(CalibrationError, match="both moved channel 2"):
        touch_calibration(layout, [Press(2, 40.0, 880.0), Press(2, 40.0, 880.0)])


@pytest.mark.parametrize("text", ["bumper", "antenna@10", "bumper@north", ""])
def test_a_bad_layout_is_refused_naming_the_item(text):
    with pytest.raises(CalibrationError, match="touch layout|empty"):
        parse_layout(text)


def test_the_simulated_finger_is_recovered_and_the_board_then_reads_the_sensors():
    cfg = TouchBoardConfig()
    board_sim = mock_touch_board("touch-test", cfg)
    port = serial.serial_for_url("mocktouch://touch-test", timeout=0)
    clock = port.clock
    board = TouchBoard(port, TouchCalibration(), clock)
    rest, noise = rest_levels(np.array([board.raw() for _ in range(8)]))
    layout = parse_layout(DEFAULT_LAYOUT)
    presses = []
    for _ in layout:
        presses.append(wait_for_press(board.raw, clock, rest, noise, timeout=5.0))
        wait_for_release(board.raw, clock, rest, noise, timeout=5.0)
    cal = touch_calibration(layout, presses)
    assert tuple(c.channel for c in cal.channels) == cfg.wiring
    assert [c.invert for c in cal.channels] == [cfg.pressed[c] < cfg.rest[c] for c in cfg.wiring]
    # the calibrated board: press the bumper at 90 degrees; heading +y puts it in front
    board_sim.press(cfg.wiring[1])
    calibrated = TouchBoard(port, cal, clock)
    assert list(calibrated.read(math.pi / 2, RobotParams())[:2]) == [1.0, 0.0]
    assert list(calibrated.read(-math.pi / 2, RobotParams())[:2]) == [0.0, 1.0]
    board_sim.release()
    with pytest.raises(CalibrationError, match="no press seen"):
        wait_for_press(board.raw, clock, rest, noise, timeout=0.2)


def test_a_sensor_description_names_its_kind_and_bearing():
    assert Sensor("whisker", math.radians(-40)).describe() == "the whisker at 320 deg"
