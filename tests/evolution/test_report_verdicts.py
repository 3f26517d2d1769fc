"""The report's verdicts, fed synthetic runs built to hold and to fail each claim, give each verdict."""

import math

import pytest

from evolution.report import FAILED, HELD, PARTLY, UNSURE, ablation, claims, combine, headline, spin_e1
from evolution.reproduce import CONDITIONS, Plan, RunResult, Winner

PLAN = Plan(seeds=8, generations=50)
SEEDS = range(1, 9)


def win(**kw) -> Winner:
    base = dict(generation=0, fitness=1.0, acceptance=1.0, eccentricity=1.0, backward=0.0, circling=0.0,
                looping=0.0, on_off=0.0, reversing=0.0, correlation=0.1, null95=0.2, steps=300)
    base.update(kw)
    return Winner(**base)


def runs(paper_holds: bool) -> list[RunResult]:
    """Eight seeds of every condition whose winners show (or lack) everything the paper claims."""
    h = paper_holds
    out = []
    for s in SEEDS:
        jitter = 0.01 * s
        per = {
            "e1-sighted": (win(), win(), 6.0 + jitter if h else 4.0 + jitter),
            "e1-blind": (win(), win(looping=1.0 if h else 0.0), 4.0 + jitter if h else 6.0 + jitter),
            "e2-sighted": (win(), win(acceptance=3.0 - jitter if h else 0.3 + jitter,
                                      eccentricity=1.2 + jitter if h else 0.1 + jitter,
                                      circling=1.0 if h else 0.0, on_off=0.9 if h else 0.1), 800.0),
            "e3-sighted": (win(circling=1.0 if h else 0.0, correlation=0.1 + jitter if h else 0.6 + jitter,
                               null95=0.2),
                           win(acceptance=1.5 + jitter if h else 0.2 + jitter,
                               eccentricity=0.2 + jitter if h else 2.5 + jitter,
                               correlation=0.6 + jitter if h else 0.1 + jitter, null95=0.2),
                           400.0 + s if h else 100.0 + s),
            "e3-blind": (win(), win(reversing=1.0 if h else 0.0), 100.0 + s if h else 400.0 + s),
        }
        for cond, (early, final, champ) in per.items():
            out.append(RunResult(cond, s, None, best=[champ], median=[champ / 2], early=early, final=final,
                                 champion=champ))
    return out


def by_key(results):
    return {c.key: c for c in claims(results, PLAN)}


def test_runs_built_to_hold_every_claim_give_held_for_each():
    cl = by_key(runs(True))
    assert set(cl) >= {"E1 blind loop", "E1 sighted better", "E2 high α", "E2 high β (as evolved)",
                       "E2 tight on–off circles", "E3 early: circle, no vision", "E3 later: vision used",
                       "E3 optics (as evolved)", "E3 blind reversing", "E3 sighted beat blind"}
    assert {k: c.verdict for k, c in cl.items()} == {k: HELD for k in cl}


def test_runs_built_to_fail_every_claim_give_did_not_hold_for_each():
    cl = by_key(runs(False))
    assert {k: c.verdict for k, c in cl.items()} == {k: FAILED for k in cl}


def test_a_share_or_a_mean_whose_interval_straddles_the_threshold_is_inconclusive_not_held():
    rs = runs(True)
    for r in rs:
        if r.condition == "e1-blind":
            r.final.looping = 1.0 if r.seed <= 5 else 0.0     # 5 of 8: Wilson interval [31%, 86%]
        if r.condition == "e2-sighted":
            r.final.acceptance = math.pi / 2 + (0.8 if r.seed % 2 else -0.8)   # mean on the threshold
    cl = by_key(rs)
    assert cl["E1 blind loop"].verdict == UNSURE
    assert cl["E2 high α"].verdict == UNSURE


def test_a_comparison_in_the_claimed_direction_but_not_significant_is_inconclusive():
    rs = runs(True)
    for r in rs:
        if r.condition in ("e1-sighted", "e1-blind"):
            r.champion = 5.0 + (0.02 if r.condition == "e1-sighted" else 0.0) + (1.0 if r.seed % 2 else -1.0)
    assert by_key(rs)["E1 sighted better"].verdict == UNSURE


def test_beta_from_travel_and_as_evolved_can_disagree_and_each_gets_its_own_verdict():
    rs = runs(True)
    for r in rs:
        if r.condition == "e2-sighted":   # low β, but the robots travel backwards: π − β is high
            r.final.eccentricity, r.final.backward = 0.2, 1.0
    cl = by_key(rs)
    assert cl["E2 high β (as evolved)"].verdict == FAILED
    assert cl["E2 high β (from travel)"].verdict == HELD


def test_vision_counts_only_above_the_winners_own_null_not_a_fixed_threshold():
    rs = runs(True)
    for r in rs:
        if r.condition == "e3-sighted":
            r.final.null95 = 0.9           # |r| of 0.6 is what unaligned signals reach here
    cl = by_key(rs)
    assert cl["E3 later: vision used"].parts[0].verdict == FAILED
    assert cl["E3 later: vision used"].verdict == PARTLY


def test_the_paired_early_late_test_uses_the_pairs():
    rs = runs(True)
    for r in rs:
        if r.condition == "e3-sighted":   # a small rise in every seed, swamped by the spread across seeds
            r.early.correlation = 0.1 * r.seed
            r.final.correlation = 0.1 * r.seed + 0.01
    part = by_key(rs)["E3 later: vision used"].parts[1]
    assert part.verdict == HELD and part.p < 0.01 and "paired" in part.evidence


def test_combining_parts():
    assert combine([HELD, HELD]) == HELD
    assert combine([HELD, FAILED]) == PARTLY
    assert combine([UNSURE, FAILED]) == FAILED
    assert combine([UNSURE, UNSURE]) == UNSURE


def test_the_spin_figure_is_computed_for_the_steps_actually_run_and_the_point_measured():
    assert spin_e1(300)[0] == pytest.approx(2 * spin_e1(150)[0])
    assert spin_e1(300, "axle")[0] < spin_e1(300, "centre")[0]
    rs = runs(True)
    for r in rs:
        if r.condition == "e1-blind":
            r.champion = 0.6         # a spinner's score over 60 steps, half a straight run's
    cl = claims(rs, Plan(seeds=8, generations=50, steps=60))
    assert f"{spin_e1(60)[0]:.2f} m over 60 steps" in next(c for c in cl if c.key == "E1 blind loop").hypothesis
    for r in rs:
        if r.condition == "e1-blind":
            r.champion = 1.19        # nearly a straight run's 1.2 m: the spin is not the explanation
    cl = claims(rs, Plan(seeds=8, generations=50, steps=60))
    assert "straight run scores 1.20 m" in next(c for c in cl if c.key == "E1 blind loop").hypothesis


def test_the_headline_gives_each_comparisons_p_value_and_the_ablation_table_marks_a_reading_dependence():
    assert "E1 sighted better: held (p = " in headline(runs(True), PLAN)
    alt = Plan(seeds=8, generations=50, settings=(("wall_response", "mirror"),))
    ab = ablation([(PLAN, runs(True)), (alt, runs(False))])
    assert ab.settings == ["default", "wall_response=mirror"]
    assert ab.verdicts[("E1 blind loop", "default")] == HELD
    assert ab.verdicts[("E1 blind loop", "wall_response=mirror")] == FAILED
    assert ab.numbers[("E1 blind loopers", "default")] == "8/8"
    assert set(CONDITIONS) <= {k for k, _ in ab.numbers}
