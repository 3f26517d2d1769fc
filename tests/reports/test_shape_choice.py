"""``reports/scripts/shape_choice.py``: which shape a champion goes to, on new trials."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import shape_choice  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"


def test_the_tally_splits_the_arrangements_and_gives_the_triangles_share_an_interval():
    t = shape_choice.tally(["triangle", "square", "triangle", "triangle", "neither", "square"])
    assert t["placed"] == {"triangle": 2, "neither": 1} and t["swapped"] == {"square": 2, "triangle": 1}
    k, n, (lo, hi) = t["triangle"]
    assert (k, n) == (3, 6) and lo < 0.5 < hi


def test_a_champion_that_tells_the_shapes_apart_goes_to_the_triangle_either_way_round():
    good = shape_choice.tally(shape_choice.shape_choices(
        RUNS / "pop40-wander-gantry-s6" / "04-triangle-not-square" / "best.json", 16, 11))
    assert good["placed"]["triangle"] >= 7 and good["swapped"]["triangle"] >= 6   # of 8 each
    poor = shape_choice.tally(shape_choice.shape_choices(
        RUNS / "tolevel-wander-gantry-s1" / "04-triangle-not-square" / "best.json", 16, 11))
    assert poor["triangle"][0] <= 9                                                # about half, or fewer


def test_only_a_shape_champion_is_taken():
    with pytest.raises(SystemExit, match="not a triangle-not-square champion"):
        shape_choice.shape_choices(RUNS / "incremental-gantry-s4" / "02-follow-target" / "best.json", 4, 11)


def test_losses_name_the_groups_lost_to_a_wrong_choice_and_score_the_groups_chosen_right():
    scores = [200, 40, 210, 190,    # worst (40) went to the square: lost to a wrong choice
              180, 150, 220, 200,   # all to the triangle: worst 150, lost to speed
              30, 100, 90, 120,     # worst (30) to the triangle, slow; one square trial beside it
              170, 160, 210, 190]   # all to the triangle: worst 160
    first = ["triangle", "square", "triangle", "triangle",
             "triangle"] * 1 + ["triangle"] * 3 + ["triangle", "square", "triangle", "triangle"] + ["triangle"] * 4
    lo = shape_choice.losses(scores, first)
    assert (lo["groups"], lo["wrong"], lo["clean"]) == (4, 1, 2)
    assert lo["clean_worst"].mean == pytest.approx(155.0) and lo["clean_worst"].n == 2
    none = shape_choice.losses(scores, ["square"] * 16)
    assert (none["wrong"], none["clean"], none["clean_worst"]) == (4, 0, None)
    assert "4 had their worst trial go to the square first" in shape_choice.loss_line(none)


def test_wired_eyes_are_those_with_a_path_of_links_to_a_motor_unit():
    from controller.encoding import Network

    # units: touch 0..5, eyes 6..9 (four), outputs 10..13, hidden 14, 15
    net = Network.build(4, normal=[(6, 14), (14, 10), (8, 15), (15, 15)], veto=[(9, 14)], hidden=2)
    assert shape_choice.wired_eyes(net) == [0, 3]      # eye 0 by a normal path, eye 3 by a veto link
    net = Network.build(4, normal=[(6, 14), (8, 15), (15, 15)], veto=[(9, 14)], hidden=2)
    assert shape_choice.wired_eyes(net) == []          # H0 and H1 reach no motor: nothing moves the robot
    assert shape_choice.wired_eyes(Network.build(2, normal=[(7, 9)])) == [1]   # eye 1 straight into S2, eye 0 unlinked
