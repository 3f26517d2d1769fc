"""``reports/scripts/sight_gain.py``: sighted against the same genotype blind, paired by trial."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import sight_gain  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"


def test_a_champion_whose_eyes_reach_no_motor_gains_nothing_from_sight():
    # seed 1's follow-target champion: its only eye link ends at a hidden unit with no output
    # (the paired differences are a few hundredths of a point, against a spread of ~48 between trials)
    r = sight_gain.sight_gain(RUNS / "incremental-gantry-s1" / "02-follow-target" / "best.json", trials=6, seed=5)
    assert r["gain"].contains(0.0) and abs(r["gain"].mean) < 1.0 and r["gain"].sd < 1.0
    assert r["sighted"].sd > 20 and r["blind"].mean > 0


def test_a_champion_that_steers_by_sight_loses_most_of_its_score_blind():
    r = sight_gain.sight_gain(RUNS / "incremental-gantry-s4" / "02-follow-target" / "best.json", trials=6, seed=5)
    assert r["gain"].lo > 20 and r["sighted"].mean > 150   # 191 sighted, 78 blind over 32 trials
    assert abs(r["gain"].mean - (r["sighted"].mean - r["blind"].mean)) < 1e-9   # paired: same trials, same count


def test_the_trials_are_read_from_rig_runs_own_lines():
    scores = sight_gain.trial_scores(RUNS / "incremental-gantry-s4" / "02-follow-target" / "best.json", 3, 5)
    assert len(scores) == 3 and all(s > 0 for s in scores)
