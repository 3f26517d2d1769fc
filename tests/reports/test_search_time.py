"""``reports/scripts/search_time.py``: when a robot first faces the triangle, and when it reaches it."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import search_time  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"


def _scene():
    from evolution.tasks import get_task
    return get_task("triangle-not-square").scene


def test_a_robot_that_turns_to_the_triangle_and_drives_at_it_faces_it_then_reaches_it():
    scene = _scene()
    from evolution.visual_tasks import REACH, _front
    goal = _front(scene, "triangle")
    start = goal + np.array([0.0, -1.0])                 # 1 m from the triangle's front point, facing away (−y)
    turn = [(start[0], start[1], -math.pi / 2 + k * math.pi / 10) for k in range(11)]    # half a turn, to face +y
    drive = [(start[0], start[1] + d, math.pi / 2) for d in np.linspace(0.05, 0.9, 18)]
    face, reach = search_time.times(np.array(turn + drive), scene)
    assert 0 < face < 11                                  # within 20° of the bearing before the turn ends
    first_near = 11 + int(np.argmax([1.0 - y < REACH for _, y, _ in [(0, d, 0) for d in np.linspace(0.05, 0.9, 18)]]))
    assert reach == first_near
    backwards = np.array([(x, y, h + math.pi) for x, y, h in turn + drive])   # the same path, driven in reverse
    assert search_time.times(backwards, scene, reverse=True) == (face, reach)
    assert search_time.times(backwards, scene)[0] != face                    # its heading points away
    still = np.array([turn[0]] * 31)
    assert search_time.times(still, scene, steps=30) == (31, 31)             # never: after the trial's end


def test_the_intervals_hold_their_statistic_and_the_difference_has_its_sign():
    rng = np.random.default_rng(3)
    a, b = rng.normal(100, 10, 64), rng.normal(60, 10, 64)
    m, lo, hi = search_time.median_interval(a)
    assert lo <= m <= hi and m == np.median(a)
    q, qlo, qhi = search_time.quantile_interval(a, 0.9)
    assert qlo <= q <= qhi and q > m
    d, dlo, dhi = search_time.median_difference(a, b)
    assert 0 < dlo <= d <= dhi and math.isclose(d, np.median(a) - np.median(b))
    assert search_time.p_text(0.0) == "< 5e-05" and search_time.p_text(0.0524) == "= 0.0524"


def test_a_committed_champion_is_timed_on_new_trials_beside_the_rule():
    best = RUNS / "paired-grouped1-side-eyes-travel-held-triangle-not-square-s5" / "run" / "best.json"
    t, share, wheels, hold = search_time.champion_times(best, trials=4, seed=11)
    assert set(wheels) == set(search_time.KINDS) and math.isclose(sum(wheels.values()), 1.0)
    assert t.shape == (4, 2) and share > 0.9              # this lineage drives in reverse
    assert ((0 <= t) & (t <= 301)).all() and (t[:, 1] <= 300).any()   # steps of the trial, or 301: never
    assert 0.0 < hold[0] <= 1.0
    rule, rule_hold = search_time.rule_times(False, trials=4, seed=9300)
    assert rule.shape == (4, 2) and (rule[:, 1] <= 300).all() and 0.5 < rule_hold[0] <= 1.0
    assert rule_hold[1] <= rule_hold[0] <= rule_hold[2]
    assert "never at it in 0 of 4" in search_time.line("rule", rule)


def test_the_wheel_rates_are_named_by_how_they_turn_the_robot():
    kinds = {(1.0, -1.0): "on the spot", (-0.5, 0.5): "on the spot", (0.0, -1.0): "one wheel", (0.5, 0.0): "one wheel",
             (1.0, 0.5): "arc", (-1.0, 0.5): "arc", (-1.0, -1.0): "straight", (0.0, 0.0): "still"}
    assert {k: search_time.wheel_kind(k) for k in kinds} == kinds

    class Ep:
        motors = np.array([[1.0, -1.0]] * 3 + [[0.0, -0.9]] + [[1.0, 1.0]] * 6)   # signals: -0.9 is full reverse
    shares = search_time.search_wheels([Ep(), Ep()], [4, 0])     # the second faced it at once: no search steps
    assert shares == {"on the spot": 0.75, "one wheel": 0.25, "arc": 0.0, "straight": 0.0, "still": 0.0}


def test_holding_is_the_scores_progress_a_step_after_the_first_reach_and_leaves_out_trials_that_never_reach():
    import evolution.tasks  # noqa: F401
    from evolution.tasks import get_task
    from evolution.visual_tasks import _front

    scene = get_task("triangle-not-square").scene
    goal = _front(scene, "triangle")
    start = goal + np.array([-1.0, 0.0])
    # robot 0 jumps to the point at pose 3 and stays; robot 1 stands still 1 m off and never reaches it
    poses = np.zeros((2, 7, 3))
    poses[0, :3, :2], poses[0, 3:, :2] = start, goal
    poses[1, :, :2] = start
    reach = [search_time.times(p, scene)[1] for p in poses]
    assert reach == [3, 7]
    assert math.isclose(search_time.holding(poses, scene, reach), 1.0)     # four steps at the point, each 1
    poses[0, 5:, :2] = goal + np.array([-0.5, 0.0])                         # half way back for the last two
    assert math.isclose(search_time.holding(poses, scene, reach), (1 + 1 + 0.5 + 0.5) / 4)
    assert math.isnan(search_time.holding(poses[1:], scene, reach[1:]))   # nobody got there
    # the interval resamples the trials that got there: one robot only, so no interval
    value, lo, hi = search_time.holding_interval(poses, scene, reach)
    assert math.isclose(value, 0.75) and math.isnan(lo) and math.isnan(hi)
    twice = np.concatenate([poses[:1], poses[:1], poses[1:]])
    twice[1, 3:, :2] = goal                                                 # a second robot that stays throughout
    value, lo, hi = search_time.holding_interval(twice, scene, reach[:1] * 2 + reach[1:], rounds=200)
    assert math.isclose(value, 7 / 8) and math.isclose(lo, 0.75) and math.isclose(hi, 1.0)


def test_a_pivoting_rule_faces_the_triangle_later_than_the_same_rule_spinning_on_the_same_trials():
    spin, _ = search_time.rule_times(True, trials=16, seed=9300)
    pivot, _ = search_time.rule_times(True, trials=16, seed=9300, pivot=True)
    assert np.median(pivot[:, 0]) > np.median(spin[:, 0]) + 3     # half the turn a step
    assert (pivot[:, 0] >= spin[:, 0]).mean() >= 0.75


def _summary(spin, face, reach, p90):
    return {"on the spot": spin, "first facing": face, "at the triangle": reach, "90th percentile": p90}


def test_paired_search_sets_each_b_against_its_own_a_and_counts_the_pairs_where_b_is_higher():
    a = [_summary(0, 40, 80, 180), _summary(20, 30, 60, 150), _summary(5, 50, 90, 200)]
    b = [_summary(40, 20, 70, 120), _summary(50, 10, 55, 125), _summary(0, 60, 95, 200)]
    res = search_time.paired_search(a, b)
    spin = res["on the spot"]
    assert spin["differences"] == [40, 30, -5] and spin["higher"] == 2
    assert math.isclose(spin["mean"], 65 / 3) and spin["lo"] <= spin["mean"] <= spin["hi"]
    assert spin["p"] == 0.5       # exact: 4 of the 8 sign flips reach |mean| 65/3, ±(40, 30, −5) and ±(40, 30, 5)
    assert res["first facing"]["differences"] == [-20, -20, 10] and res["first facing"]["higher"] == 1
    assert res["90th percentile"]["differences"] == [-60, -25, 0] and res["90th percentile"]["higher"] == 0  # a tie is not higher
    swapped = search_time.paired_search(b, a)["on the spot"]     # the pairing, not the order of the lists
    assert swapped["differences"] == [-40, -30, 5] and swapped["p"] == spin["p"]
    shuffled = search_time.paired_search(a, [b[1], b[0], b[2]])["on the spot"]
    assert shuffled["differences"] != spin["differences"]
    lines = search_time.paired_lines(res, 3)
    assert lines[0].startswith("over the 3 pairs, B − A, on the spot: +21.7 percentage points")
    assert lines[0].endswith("pair by pair +40 +30 -5") and "higher in 2 of 3, sign-flip p = 0.500" in lines[0]


def test_paired_search_refuses_unequal_arms_and_the_script_an_odd_count_of_genotypes(capsys):
    import pytest
    with pytest.raises(ValueError):
        search_time.paired_search([_summary(0, 1, 2, 3)], [])
    with pytest.raises(SystemExit) as e:
        search_time.main(["--pairs", "one.json", "two.json", "three.json"])
    assert e.value.code == 2 and "--pairs needs an even number of genotypes" in capsys.readouterr().err


def test_a_champions_summary_is_its_share_on_the_spot_and_its_step_quantiles():
    t = np.array([[10, 50], [20, 60], [30, 301], [40, 70]])
    s = search_time.summary(t, {"on the spot": 0.25, "one wheel": 0.75})
    assert s == {"on the spot": 25.0, "first facing": 25.0, "at the triangle": 65.0,
                 "90th percentile": float(np.quantile([50, 60, 301, 70], 0.9))}


def test_a_missing_genotype_is_named_in_one_line_before_any_trial_is_run(capsys, monkeypatch, tmp_path):
    import pytest

    def no_trials(*args, **kwargs):
        raise AssertionError("the rules' trials ran before the genotypes were checked")
    monkeypatch.setattr(search_time, "rule_times", no_trials)
    there = tmp_path / "best.json"
    there.write_text("{}")
    with pytest.raises(SystemExit) as e:
        search_time.main([str(there), str(tmp_path / "gone.json")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.strip().splitlines()[-1].endswith(f"no such genotype file: {tmp_path / 'gone.json'}")
