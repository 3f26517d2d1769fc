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


def test_the_short_way_bound_spins_towards_the_side_the_pose_names():
    import numpy as np
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, math.pi]])
    # facing +x, a point up the y axis lies to the left, one down it to the right; facing -x, (0, 2) from (1, 1) is to the right
    assert list(seeing_rule.bearing_side(poses[:2], np.array([0.0, 1.0]))) == [1.0, 1.0]
    assert list(seeing_rule.bearing_side(poses[:2], np.array([0.0, -1.0]))) == [-1.0, -1.0]
    assert list(seeing_rule.bearing_side(poses[2:], np.array([0.0, 2.0]))) == [-1.0]
    dark = np.zeros((3, 4))                                  # nothing seen: every robot spins
    out = seeing_rule.rule(dark, {}, True, turn=np.array([1.0, -1.0, -1.0]))
    assert out.tolist() == [[-1.0, 1.0], [1.0, -1.0], [1.0, -1.0]]
    assert seeing_rule.rule(dark, {}, True).tolist() == [[-1.0, 1.0]] * 3   # without it, to the left


def test_spinning_the_short_way_reaches_the_triangle_sooner_on_the_same_trials():
    left = seeing_rule.measure(True, trials=16, seed=9300, steps=150)
    short = seeing_rule.measure(True, trials=16, seed=9300, steps=150, short_way=True)
    assert short["triangle"][0] >= left["triangle"][0] - 1
    assert short["mean"] > left["mean"] + 5                  # less turning, more progress in the same 150 steps
    assert seeing_rule.main(["--trials", "8", "--seed", "9300", "--steps", "30", "--short-way"]) is None


def test_the_side_eyed_rules_eyes_are_ones_the_genotype_can_grow():
    from evolution.genotype import decode_optics
    # α field 0; six receptors (count field 5); directions 8, 7, 10, 10, 5, 5; elevations 6, 6, 6, 10, 6, 10
    grown, rule = decode_optics(seeing_rule.SIDE_GENOTYPE_OPTICS), seeing_rule.optics(side_eyes=True)
    for a, b in ((grown.directions, rule.directions), (grown.elevations, rule.elevations)):
        assert all(math.isclose(x, y, abs_tol=1e-12) for x, y in zip(a, b)) and len(a) == len(b) == 6
    assert math.isclose(grown.acceptance, rule.acceptance)
    assert math.isclose(math.degrees(rule.directions[2]), 56.25) and rule.elevations[3] > 0 > rule.elevations[2]


def test_the_side_eyed_rule_turns_towards_the_side_pair_that_sees_the_triangle_and_only_then_drives_at_a_shape():
    import numpy as np
    quiet = np.zeros((2, 6))
    seen = quiet.copy()
    seen[0, 2:4] = (0.6, 0.3)          # robot 0: the left pair's lower receptor 0.3 brighter: the triangle, to the left
    seen[1, 4:6] = (0.6, 0.3)          # robot 1: the same on the right
    state: dict = {}
    assert seeing_rule.side_rule(seen, state).tolist() == [[-1.0, 1.0], [1.0, -1.0]]
    square_ahead = np.zeros((1, 6))
    square_ahead[0, :2] = 0.6          # a shape ahead, no side pair ever named the triangle: keep spinning
    assert seeing_rule.side_rule(square_ahead, {}).tolist() == [[-1.0, 1.0]]
    named: dict = {}
    seeing_rule.side_rule(seen[:1], named)
    assert seeing_rule.side_rule(square_ahead, named).tolist() == [[1.0, 1.0]]   # named first: drive at it


def test_the_side_eyed_rule_goes_to_the_triangle_and_the_side_pairs_test_is_what_makes_it():
    seeing = seeing_rule.measure(True, trials=16, seed=9300, side_eyes=True)
    blind_to_shape = seeing_rule.measure(False, trials=16, seed=9300, side_eyes=True)
    assert seeing["triangle"][0] >= 15 and seeing["square"] == 0
    assert blind_to_shape["square"] >= 3
    assert seeing["level"].mean > blind_to_shape["level"].mean + 60
    assert seeing_rule.main(["--trials", "8", "--seed", "9300", "--steps", "30", "--side-eyes"]) is None


def test_the_rule_turns_on_the_spot_or_pivoting_about_the_inner_wheel():
    import numpy as np
    side = np.array([1.0, -1.0])
    assert seeing_rule.turning(side, 1.0).tolist() == [[-1.0, 1.0], [1.0, -1.0]]
    assert seeing_rule.turning(side, 1.0, pivot=True).tolist() == [[0.0, 1.0], [1.0, 0.0]]
    dark = np.zeros((2, 4))                                  # nothing seen: every robot searches
    assert seeing_rule.rule(dark, {}, True, turn=side, pivot=True).tolist() == [[0.0, 1.0], [1.0, 0.0]]
    square = np.zeros((1, 4))
    square[0, :2] = square[0, 2:] = 0.6                      # a shape seen ahead with no triangle test passed
    spun, pivoted = {}, {}
    assert seeing_rule.rule(square, spun, True).tolist() == [[-1.0, 1.0]]
    assert seeing_rule.rule(square, pivoted, True, pivot=True).tolist() == [[0.0, 1.0]]
    # past the square for twice the spin's steps: the same angle at half the turn a step
    assert pivoted["spinning_past"][0] == 2 * spun["spinning_past"][0] == 2 * seeing_rule.SKIP


def test_pivoting_is_set_against_the_same_rule_spinning_and_refused_with_the_short_way():
    import pytest
    assert seeing_rule.main(["--trials", "8", "--seed", "9300", "--steps", "30", "--side-eyes", "--pivot"]) is None
    with pytest.raises(SystemExit) as e:
        seeing_rule.main(["--trials", "8", "--short-way", "--pivot"])
    assert e.value.code == 2
