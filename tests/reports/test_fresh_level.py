"""``reports/scripts/fresh_level.py``: a champion on new trials, on its level's scale."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import fresh_level  # noqa: E402
import sight_gain  # noqa: E402

BEST = ROOT / "reports" / "curriculum" / "runs" / "incremental-gantry-s4" / "02-follow-target" / "best.json"


def test_the_level_estimate_is_the_mean_of_each_group_of_four_trials_worst():
    scores = sight_gain.trial_scores(BEST, 8, 11)
    iv = fresh_level.fresh_level(BEST, trials=8, seed=11)
    assert iv.n == 2
    assert iv.mean == pytest.approx((min(scores[:4]) + min(scores[4:])) / 2)
    assert iv.mean <= sum(scores) / 8          # a worst is never above the mean of its group


def test_the_trials_must_make_whole_groups():
    with pytest.raises(ValueError, match="multiple of 4"):
        fresh_level.fresh_level(BEST, trials=10)
    with pytest.raises(ValueError, match="at least 8"):
        fresh_level.fresh_level(BEST, trials=4)
