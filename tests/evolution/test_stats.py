"""evolution.stats: the intervals the reports and `rig run` state."""

from __future__ import annotations

import numpy as np
import pytest

from evolution.stats import Interval, mean_interval, rank_test, welch_difference


def test_the_welch_interval_of_a_difference_matches_the_formula():
    a = Interval(10.0, 0.0, 0.0, 3.0, 10)
    b = Interval(7.0, 0.0, 0.0, 6.0, 20)
    d = welch_difference(a, b)
    va, vb = 9 / 10, 36 / 20
    df = (va + vb) ** 2 / (va ** 2 / 9 + vb ** 2 / 19)          # 27.9 → 27
    assert d.n == int(df) == 27
    assert np.isclose(d.sd, np.sqrt(va + vb))
    assert np.isclose(d.hi - d.mean, 2.052 * np.sqrt(va + vb)) and d.mean == 3.0


def test_two_samples_of_one_distribution_agree_about_95_percent_of_the_time_and_shifted_ones_do_not():
    rng = np.random.default_rng(1)
    same = shifted = inside = 0
    runs = 2000
    for _ in range(runs):
        # bimodal trial scores, as a robot's are (many near 0, many high): 16 stated, 32 fresh
        def draw(n, p):
            return np.where(rng.random(n) < p, rng.normal(400, 60, n), rng.uniform(0, 20, n))
        stated, fresh = mean_interval(draw(16, 0.6)), mean_interval(draw(32, 0.6))
        d = welch_difference(fresh, stated)
        same += d.lo <= 0 <= d.hi
        inside += stated.contains(fresh.mean)
        far = welch_difference(mean_interval(draw(32, 0.95)), stated)
        shifted += far.lo <= 0 <= far.hi
    assert 0.93 <= same / runs <= 0.97, same / runs
    assert shifted / runs < 0.4                    # a mean 137 higher (z about 2.6) is usually told apart
    # the other check, "the fresh mean inside the stated interval", is the weaker one
    assert inside / runs < same / runs


def test_the_rank_test_is_exact_and_ignores_the_scale():
    # 4 against 4, every value of one group above every value of the other: 2 of the C(8,4) = 70
    # splits are as extreme, whatever the values
    assert rank_test([10, 11, 12, 13], [1, 2, 3, 4]) == pytest.approx(2 / 70)
    assert rank_test([1000, 11, 12, 13], [1, 2, 3, 4]) == pytest.approx(2 / 70)
    # an outlier that keeps its rank leaves p as it was (a test of the raw means would move: 0.34 to 1)
    assert rank_test([-50, 5, 6, 7], [1, 2, 3, 4]) == pytest.approx(rank_test([0, 5, 6, 7], [1, 2, 3, 4]))
    # the same values in both groups: no evidence at all; ties share their mean rank
    assert rank_test([5, 5, 7], [5, 5, 7]) == pytest.approx(1.0)
    assert rank_test([1, 2, 3], [3, 4, 5]) > rank_test([1, 2, 3], [4, 5, 6])


def test_t_upper_gives_the_tabulated_and_textbook_quantiles_and_inverts_its_tail():
    from evolution.stats import _T975, t_tail, t_upper
    assert all(abs(t_upper(0.025, df) - t) < 1e-3 for df, t in _T975.items())
    assert abs(t_upper(0.25, 1) - 1.0) < 1e-8                     # Cauchy: tan(π/4)
    assert abs(t_upper(0.001, 7) - 4.785) < 1e-3 and abs(t_upper(0.001, 30) - 3.385) < 1e-3
    assert abs(t_upper(0.0005, 30) - 3.646) < 1e-3 and abs(t_upper(0.05, 2) - 2.920) < 1e-3
    for df in (1, 2, 7, 31, 127):
        for a in (0.3, 1e-3, 1e-6, 1e-9):
            assert t_tail(t_upper(a, df), df) == pytest.approx(a, rel=1e-5)
    assert t_tail(0.0, 5) == pytest.approx(0.5)
    for bad in ((0.0, 5), (0.6, 5), (0.01, 0), (0.01, 2.5)):
        with pytest.raises(ValueError):
            t_upper(*bad)
