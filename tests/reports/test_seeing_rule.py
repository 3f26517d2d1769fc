"""``reports/scripts/seeing_rule.py``: a vision-only rule on triangle-not-square."""

from __future__ import annotations

import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import seeing_rule  # noqa: E402


def test_the_rules_eyes_are_ones_the_genotype_can_grow():
    from evolution.genotype import decode_optics
    # α field 0; four receptors (count field 3); directions 8, 7, 8, 7; elevations 6, 6, 10, 10
    grown, rule = decode_optics(seeing_rule.GENOTYPE_OPTICS), seeing_rule.optics()
    for a, b in ((grown.directions, rule.directions), (grown.elevations, rule.elevations)):
        assert all(math.isclose(x, y, abs_tol=1e-12) for x, y in zip(a, b)) and len(a) == len(b) == 4
    assert math.isclose(grown.acceptance, rule.acceptance)


def test_the_rule_goes_to_the_triangle_either_way_round_and_the_test_is_what_makes_it():
    seeing = seeing_rule.measure(True, trials=16, seed=9300)
    blind_to_shape = seeing_rule.measure(False, trials=16, seed=9300)
    assert seeing["triangle"][0] >= 14 and seeing["square"] <= 1
    assert blind_to_shape["square"] >= 3                      # approaching whatever it sees, it meets the square
    assert seeing["level"].mean > blind_to_shape["level"].mean + 40


def test_the_rule_is_measured_beside_the_scripted_controller_on_the_same_trials_and_length():
    short = seeing_rule.measure(True, trials=8, seed=9300, steps=60)
    long = seeing_rule.measure(True, trials=8, seed=9300, steps=120)
    assert 0 < short["scripted"] < long["scripted"]              # progress accrues step by step
    assert short["level"].mean < long["level"].mean
    assert seeing_rule.main(["--trials", "8", "--seed", "9300", "--steps", "30", "--independent"]) is None
