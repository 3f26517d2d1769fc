"""``curriculum_figures.arms_glance``: the report's one-row-per-arm table of the shape arms."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import curriculum_figures  # noqa: E402


def test_each_arm_gives_its_rule_the_seeds_that_reached_with_the_shares_interval_and_its_refusals():
    arms = {
        "old": {1: {"reached_at": None, "unconfirmed": 2, "level_trials": 32},      # before the rules: point
                2: {"reached_at": 86, "unconfirmed": 5, "level_trials": 32}},
        "empty": {},                                                                 # not run: no row
        "new": {s: {"reached_at": 1427 if s == 3 else None, "unconfirmed": s, "level_trials": 128,
                    "level_rule": "best"} for s in range(1, 9)},
    }
    lines = curriculum_figures.arms_glance(arms, {"old": 500, "empty": 9, "new": 2000})
    assert lines[1] == "|---|---|---|---|---|---|" and len(lines) == 4
    assert lines[2] == "| `old` | 500 | point (32) | 1 of 2 [9%, 91%] | 2 (86) | 7 |"
    assert lines[3] == "| `new` | 2000 | best (128) | 1 of 8 [2%, 47%] | 3 (1427) | 36 |"


def test_an_arm_none_of_whose_seeds_reached_says_so():
    lines = curriculum_figures.arms_glance({"a": {4: {"reached_at": None}}}, {"a": 100})
    assert lines[2] == "| `a` | 100 | point (32) | 0 of 1 [0%, 79%] | — | 0 |"
