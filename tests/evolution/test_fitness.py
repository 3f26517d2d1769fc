import math

import numpy as np
import pytest

from evolution.fitness import (e1_distance, e2_distance_brightness, e3_centre_gaussian, e3_distance_centre, e3_width,
                               worst_of_trials)


def square_path():
    # start at the centre, then four steps of a 0.3 m square: each step 0.3 m
    xy = [(0, 0), (0.3, 0), (0.3, 0.3), (0, 0.3), (0, 0)]
    return np.array([[x, y, 0.0] for x, y in xy])


def test_e1_is_the_sum_of_step_distances():
    assert e1_distance(square_path(), np.zeros((5, 2)), 1.0) == pytest.approx(1.2)


def test_e1_of_a_robot_that_stays_put_is_zero():
    p = np.tile([0.2, -0.1, 1.0], (10, 1))
    assert e1_distance(p, np.zeros((10, 2)), 1.0) == 0.0


def test_e2_multiplies_distance_by_summed_mean_brightness_of_the_steps():
    eyes = np.array([[9, 9], [0.2, 0.4], [1.0, 0.0], [0.5, 0.5], [0.0, 0.0]])  # start row not scored
    # Σ B over t=1..4 = 0.3 + 0.5 + 0.5 + 0 = 1.3
    assert e2_distance_brightness(square_path(), eyes, 1.0) == pytest.approx(1.2 * 1.3)


def test_e2_refuses_a_blind_robot():
    with pytest.raises(ValueError, match="blind"):
        e2_distance_brightness(square_path(), np.zeros((5, 0)), 1.0)


def test_e3_gaussian_is_one_at_the_centre_and_one_hundredth_at_two_thirds_radius():
    r = 1.5
    p = np.array([[0, 0, 0], [0, 0, 0], [2 * r / 3, 0, 0], [0, -2 * r / 3, 0]])
    g = e3_centre_gaussian(p, r)
    assert g == pytest.approx([1.0, 0.01, 0.01])
    assert e3_width(r) == pytest.approx((2 * r / 3) ** 2 / math.log(100))


def test_e3_multiplies_distance_by_summed_gaussian_by_hand():
    r = 1.0
    c = (2 / 3) ** 2 / math.log(100)
    g = [math.exp(-(0.3 ** 2) / c), math.exp(-(0.18) / c), math.exp(-(0.3 ** 2) / c), 1.0]
    assert e3_distance_centre(square_path(), None, r) == pytest.approx(1.2 * sum(g))


def test_fitness_functions_batch_over_leading_axes():
    p = np.stack([square_path(), square_path() * [2, 2, 1]])
    assert e1_distance(p, None, 1.0) == pytest.approx([1.2, 2.4])


def test_worst_of_trials_is_the_minimum_and_nan_is_worst():
    s = np.array([[3.0, 1.0, 2.0, 5.0], [4.0, np.nan, 9.0, 9.0], [7.0, 7.0, 7.0, 7.5]])
    w = worst_of_trials(s)
    assert w[0] == 1.0 and w[2] == 7.0
    assert w[1] == -np.inf


def test_grouped_worst_is_the_mean_of_each_groups_worst_and_one_group_is_the_worst_of_trials():
    from evolution.fitness import grouped_worst
    s = np.array([[3.0, 1.0, 2.0, 5.0, 9.0, 8.0], [4.0, 6.0, 9.0, 9.0, np.nan, 9.0]])
    assert grouped_worst(s, 3).tolist() == [(1.0 + 5.0) / 2, -np.inf]  # a failed trial still counts as the worst
    assert grouped_worst(s, 2).tolist()[0] == (1.0 + 2.0 + 8.0) / 3
    one = np.random.default_rng(3).normal(size=(5, 4))
    assert np.array_equal(grouped_worst(one, 4), worst_of_trials(one))  # the paper's fitness, bit for bit
    with pytest.raises(ValueError, match="groups of 4"):
        grouped_worst(s, 4)
