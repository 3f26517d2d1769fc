"""``reports/scripts/travel.py``: which way a champion drives."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import travel  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"


def test_the_share_counts_the_distance_covered_against_the_heading():
    x = np.linspace(0, 1, 11)
    ahead = np.c_[x, 0 * x, 0 * x]                          # facing +x, moving +x
    assert travel.reverse_share(ahead) == (0.0, 1.0)
    back, total = travel.reverse_share(np.c_[x, 0 * x, 0 * x + math.pi])   # facing −x, moving +x
    assert math.isclose(back, 1.0) and math.isclose(total, 1.0)
    spin = np.c_[0 * x, 0 * x, np.linspace(0, 6, 11)]       # turning on the spot
    assert travel.reverse_share(spin) == (0.0, 0.0)


def test_a_committed_follow_target_champion_with_eyes_behind_drives_in_reverse_and_one_with_eyes_ahead_forwards():
    behind = RUNS / "tolevel-wander-gantry-s1" / "03-follow-target" / "best.json"
    ahead = RUNS / "tolevel-wander-gantry-s6" / "03-follow-target" / "best.json"
    assert travel.travel(behind, trials=2) > 0.9
    assert travel.travel(ahead, trials=2) < 0.1
