"""The behaviour detectors on hand-made trajectories."""

import math

import numpy as np

from evolution.behaviour import (circling, looping, one_motor_on_one_off, reversals, turns,
                                 vision_motor_correlation)


def circle_path(radius, steps=300, laps=6.0, centre=(0.0, 0.0)):
    a = np.linspace(0, 2 * math.pi * laps, steps + 1)
    x = centre[0] + radius * np.cos(a)
    y = centre[1] + radius * np.sin(a)
    return np.stack([x, y, a + math.pi / 2], axis=1)


def ellipse_path(a=0.6, b=0.3, steps=300, laps=3.0):
    t = np.linspace(0, 2 * math.pi * laps, steps + 1)
    x, y = a * np.cos(t), b * np.sin(t)
    h = np.arctan2(b * np.cos(t), -a * np.sin(t))
    return np.stack([x, y, h], axis=1)


def straight_then_back(steps=100):
    fwd = [(0.01 * i, 0.0, 0.0) for i in range(steps // 2)]
    x0 = fwd[-1][0]
    back = [(x0 - 0.01 * i, 0.0, 0.0) for i in range(1, steps // 2 + 1)]  # reversing: same heading
    return np.array(fwd + back)


def test_a_tight_circle_is_circling_and_not_looping():
    p = circle_path(0.08)
    g, tight = circling(p)
    assert tight and g < 0.1
    assert not looping(p)[1]
    assert turns(p) > 5


def test_an_ellipse_across_the_room_loops_and_is_not_a_tight_circle():
    p = ellipse_path()
    assert looping(p)[1]
    assert not circling(p)[1]


def test_a_straight_run_neither_circles_nor_loops():
    p = np.array([(0.01 * i, 0.0, 0.0) for i in range(200)])
    assert not circling(p)[1] and not looping(p)[1]
    assert reversals(p) == 0


def test_reversing_is_counted_once_and_turning_round_is_not_reversing():
    assert reversals(straight_then_back()) == 1
    # drive out, spin round on the spot, drive back forwards: no reversal of travel
    out = [(0.01 * i, 0.0, 0.0) for i in range(40)]
    spin = [(0.39, 0.0, math.pi * k / 10) for k in range(11)]
    home = [(0.39 - 0.01 * i, 0.0, math.pi) for i in range(1, 40)]
    assert reversals(np.array(out + spin + home)) == 0


def test_one_motor_full_on_and_one_off_is_measured_on_the_wheel_rates():
    m = np.zeros((100, 2))
    m[:70] = [1.0, 0.1]
    m[70:] = [0.6, 0.6]
    assert one_motor_on_one_off(m) == 0.7


def test_vision_motor_correlation_is_high_when_motors_follow_the_eyes_and_zero_when_constant():
    rng = np.random.default_rng(0)
    eyes = rng.random((201, 2))
    follow = np.where(eyes[:-1, :1] > 0.5, 1.0, 0.0) * np.array([[1.0, 0.0]]) + np.array([[0.0, 1.0]])
    assert vision_motor_correlation(eyes, follow) > 0.8
    constant = np.tile([1.0, 0.0], (200, 1))
    assert vision_motor_correlation(eyes, constant) == 0.0
    noise = rng.uniform(-1, 1, (200, 2))
    assert vision_motor_correlation(eyes, noise) < 0.3
