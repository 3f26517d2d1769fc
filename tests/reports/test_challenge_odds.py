"""``reports/scripts/challenge_odds.py``: the share of challenges a challenger wins against the
run's best, under one round of 16 trials and under a second round to 64."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import challenge_odds  # noqa: E402


def _phi(x: float) -> float:
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


def test_a_tie_never_wins_and_a_challenger_better_in_every_group_always_does():
    rng = np.random.default_rng(3)
    a = rng.normal(150, 30, 128)
    assert challenge_odds.win_share(a, a.copy(), 4, 4, 2000, rng) == 0.0      # the best keeps a tie
    assert challenge_odds.win_share(a, a + 1.0, 4, 16, 2000, rng) == 1.0


def test_one_round_on_four_groups_wins_as_often_as_the_normal_model_says():
    """Paired differences of mean −1 and sd 2 a group: the mean of 4 is N(−1, 1), so a
    challenger worse by half a group's spread still wins Φ(−1) = 15.9 % of one-round challenges."""
    rng = np.random.default_rng(11)
    d = rng.normal(-1.0, 2.0, 4000)
    d = (d - d.mean()) / d.std() * 2.0 - 1.0           # exactly mean −1, sd 2 in the sample
    got = challenge_odds.win_share(np.zeros_like(d), d, 4, 4, 40000, np.random.default_rng(1))
    assert got == pytest.approx(_phi(-1.0), abs=0.008)


def test_a_second_round_to_sixteen_groups_wins_less_and_as_the_model_says():
    """Under the two-round rule the challenger must lead on the first 4 groups and on all 16:
    P(N4 > 0 and N16 > 0), here by a Monte Carlo of the normal model itself (not of the script)."""
    rng = np.random.default_rng(12)
    d = rng.normal(-1.0, 2.0, 4000)
    d = (d - d.mean()) / d.std() * 2.0 - 1.0
    zero = np.zeros_like(d)
    one = challenge_odds.win_share(zero, d, 4, 4, 40000, np.random.default_rng(2))
    two = challenge_odds.win_share(zero, d, 4, 16, 40000, np.random.default_rng(2))
    m = np.random.default_rng(99).normal(-1.0, 2.0, (200000, 16))
    want = np.mean((m[:, :4].mean(axis=1) > 0) & (m.mean(axis=1) > 0))
    assert two == pytest.approx(want, abs=0.006)
    assert two < one / 5                                # 16 groups: a half-spread deficit rarely wins


def test_the_share_is_the_same_for_the_same_draw_seed():
    rng = np.random.default_rng(4)
    a, b = rng.normal(150, 30, 64), rng.normal(148, 30, 64)
    first = challenge_odds.win_share(a, b, 4, 16, 3000, np.random.default_rng(7))
    assert challenge_odds.win_share(a, b, 4, 16, 3000, np.random.default_rng(7)) == first


@pytest.mark.parametrize("a, b, first, total", [
    (np.zeros(8), np.zeros(7), 4, 4),         # not the same groups
    (np.zeros(1), np.zeros(1), 1, 1),         # one group: nothing to draw from
    (np.zeros(8), np.zeros(8), 0, 4),         # no first round
    (np.zeros(8), np.zeros(8), 5, 4),         # a first round longer than the whole
])
def test_groups_that_cannot_be_compared_are_refused(a, b, first, total):
    with pytest.raises(ValueError):
        challenge_odds.win_share(a, b, first, total, 10, np.random.default_rng(0))


def test_the_script_refuses_an_odd_number_of_files_and_trials_not_in_groups(script, tmp_path):
    f = tmp_path / "a.json"
    f.write_text("{}")
    r = script("challenge_odds.py", str(f))
    assert r.returncode == 2 and "in pairs" in r.stderr
    r = script("challenge_odds.py", "--trials", "30", str(f), str(f))
    assert r.returncode == 2 and "multiple of 4" in r.stderr
    r = script("challenge_odds.py", str(f), str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "missing.json: no such file" in r.stderr
    r = script("challenge_odds.py", "--resamples", "0", str(f), str(f))
    assert r.returncode == 2 and "at least 100" in r.stderr
