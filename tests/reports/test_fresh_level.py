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


def test_a_shape_champion_is_scored_on_the_swaps_asked_for_and_else_on_its_own_runs():
    shape = ROOT / "reports" / "curriculum" / "runs" / "tolevel-wander-gantry-s1" / "04-triangle-not-square" / "best.json"
    own = sight_gain.trial_scores(shape, 8, 11)                      # a run made before pairing: independent
    assert own == sight_gain.trial_scores(shape, 8, 11, "independent")
    paired = sight_gain.trial_scores(shape, 8, 11, "paired")
    assert paired[0::2] == own[0::2] and paired[1::2] != own[1::2]   # only the odd trials change
    with pytest.raises(ValueError, match="paired, independent or None"):
        sight_gain.swaps_flags("both")
