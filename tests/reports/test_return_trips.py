"""``reports/scripts/return_trips.py``: whether a return-to-place champion goes out and comes back."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import return_trips  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"
BEST = RUNS / "incremental-paper-s1" / "09-return-to-place" / "best.json"


def _line(xs) -> np.ndarray:
    return np.stack([np.asarray(xs, float), np.zeros(len(xs)), np.zeros(len(xs))], axis=1) + [0.2, -0.1, 0.0]


def test_a_trip_counts_only_leaving_beyond_the_score_s_distance_and_ending_within_its_reach():
    far, end, back = return_trips.trip(_line([0.0, 0.5, 0.9, 0.5, 0.1]))
    assert math.isclose(far, 0.9) and math.isclose(end, 0.1) and back
    assert not return_trips.trip(_line([0.0, 0.25, 0.0]))[2]          # never beyond 0.3 m
    assert not return_trips.trip(_line([0.0, 0.9, 0.4]))[2]           # came back only to 0.4 m
    assert return_trips.trip(_line([0.0, 0.9, 0.34]))[2]
    # the old score: the excursion beyond 0.3 m times exp(-d_end²/0.2²)
    assert math.isclose(return_trips.old_score(_line([0.0, 0.9, 0.2])), 0.6 * math.exp(-1.0))
    assert return_trips.old_score(_line([0.0, 0.2, 0.0])) == 0.0


def test_pairs_are_set_b_against_a_with_the_sign_of_the_difference():
    a = [{"trips": k, "trials": 10} for k in (1, 2, 3, 4)]
    b = [{"trips": k, "trials": 10} for k in (5, 6, 7, 3)]
    r = return_trips.paired(a, b)
    assert np.allclose(r["differences"], [0.4, 0.4, 0.4, -0.1]) and r["higher"] == 3
    assert r["lo"] <= r["mean"] <= r["hi"] and math.isclose(r["mean"], 0.275)
    assert 0.0 < r["p"] <= 1.0
    with pytest.raises(ValueError):
        return_trips.paired(a, b[:3])


def test_a_committed_champion_is_run_on_new_trials_and_a_wrong_one_refused_in_a_line(script):
    r = script("return_trips.py", "--trials", "4", str(BEST.relative_to(ROOT)))
    assert r.returncode == 0, r.stderr
    assert "out and back in" in r.stdout and "of 4 [" in r.stdout and "the old score" in r.stdout
    maze = RUNS / "incremental-paper-s1" / "08-maze" / "best.json"
    r = script("return_trips.py", "--trials", "4", str(maze.relative_to(ROOT)))
    assert r.returncode != 0 and r.stderr.strip().splitlines()[-1].endswith("not a return-to-place champion (its task: maze)")
    r = script("return_trips.py", "--pairs", str(BEST.relative_to(ROOT)))
    assert r.returncode != 0 and "--pairs needs an even number" in r.stderr
