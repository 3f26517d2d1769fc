"""``reports/scripts/budget.py``: an arm's reach rate from its records, and the count it projects."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import budget  # noqa: E402


@pytest.mark.parametrize("k, lo, hi", [(0, 0.0, 3.6889), (1, 0.02532, 5.5716), (3, 0.6187, 8.7673),
                                       (10, 4.7954, 18.3904)])
def test_the_poisson_interval_is_garwoods_exact_one(k, lo, hi):
    """Against the tabulated χ²/2 values (e.g. 3 events: χ²(0.025; 6)/2, χ²(0.975; 8)/2)."""
    got = budget.poisson_interval(k)
    assert got == pytest.approx((lo, hi), abs=2e-4)


def test_the_poisson_interval_covers_its_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(5)
    for mu in (0.7, 3.0, 12.0):
        ks = rng.poisson(mu, 4000)
        cover = np.mean([lo <= mu <= hi for lo, hi in map(budget.poisson_interval, ks)])
        assert 0.94 <= cover <= 0.995      # exact intervals are conservative, never below 95 % by much


def test_the_count_distribution_is_the_sure_seeds_plus_a_sum_of_bernoullis():
    dist = budget.count_distribution(2, [0.5, 0.25])
    assert dist == pytest.approx([0, 0, 0.375, 0.5, 0.125])
    rng = np.random.default_rng(1)
    probs = [0.1, 0.6, 0.3, 0.9]
    sim = np.bincount(1 + (rng.random((20000, 4)) < probs).sum(axis=1), minlength=6) / 20000
    assert budget.count_distribution(1, probs) == pytest.approx(sim, abs=0.01)


def test_exposure_counts_each_seed_from_the_start_to_its_reach_or_its_end():
    recs = {1: {"reached_at": 1427, "generations": 1428}, 2: {"reached_at": None, "generations": 2500},
            3: {"reached_at": 600, "generations": 601}, 4: {"reached_at": None, "generations": 900}}
    e = budget.exposure(recs, 1000)
    assert (e["events"], e["before"], e["at_risk"]) == (1, 1, 427 + 1500)
    assert e["open"] == {2: 2500, 4: 900}
    assert (e["early_events"], e["early_risk"]) == (1, 1000 + 1000 + 600 + 900)


def _arm(runs: Path, prefix: str, recs: dict) -> None:
    for s, r in recs.items():
        d = runs / f"{prefix}-s{s}"
        d.mkdir(parents=True)
        (d / "grouped.json").write_text(json.dumps(r))


def test_the_script_prints_the_rate_its_check_and_the_projection(tmp_path, script):
    recs = {s: {"reached_at": None, "generations": 2000} for s in range(1, 9)}
    recs[3] = {"reached_at": 1500, "generations": 1501}
    recs[5] = {"reached_at": 1200, "generations": 1201}
    _arm(tmp_path, "arm-t", recs)
    _arm(tmp_path, "other-t", {1: {"reached_at": 10, "generations": 11}})   # another arm: not read
    out = script("budget.py", "arm-t", "--from", "1000", "--at", "2000,6000", "--runs", str(tmp_path))
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "arm-t: 8 seeds, 2 reached the level (0 before generation 1000)"
    at_risk = 500 + 200 + 6 * 1000
    lo, hi = budget.poisson_interval(2)
    assert f"2 reaches over {at_risk} seed-generations at risk: {2e4 / at_risk:.2f} per 10,000" in lines[1]
    assert f"[exact 95 % {1e4 * lo / at_risk:.2f}, {1e4 * hi / at_risk:.2f}]" in lines[1]
    assert lines[2].startswith("earlier: 0 reaches over 8000 seed-generations before 1000")
    assert f"p = {(at_risk / (at_risk + 8000)) ** 2:.3g}" in lines[2]
    # by 2000, where every open seed already stands, the count is the seeds reached: 2, for sure
    assert lines[3].startswith("by generation 2000: expected 2.0 of 8 reached [2.0, 2.0]; P(at least 6) = 0.00")
    lam = 2 / at_risk
    q = 1 - math.exp(-lam * 4000)
    want = sum(math.comb(6, i) * q ** i * (1 - q) ** (6 - i) for i in range(4, 7))
    assert f"expected {2 + 6 * q:.1f} of 8" in lines[4] and f"P(at least 6) = {want:.2f}" in lines[4]


@pytest.mark.parametrize("args, message", [(["nope-t"], "no runs"), (["arm-t", "--at", "x"], "--at takes"),
                                           (["arm-t", "--from", "-1"], "must not be negative")])
def test_bad_input_gets_one_line_and_a_non_zero_exit(tmp_path, script, args, message):
    _arm(tmp_path, "arm-t", {1: {"reached_at": None, "generations": 10}})
    out = script("budget.py", *args, "--runs", str(tmp_path))
    assert out.returncode != 0 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_a_broken_record_is_named_in_one_line(tmp_path, script):
    _arm(tmp_path, "arm-t", {1: {"reached_at": None, "generations": 10}})
    (tmp_path / "arm-t-s2").mkdir()
    (tmp_path / "arm-t-s2" / "grouped.json").write_text("{not json")
    out = script("budget.py", "arm-t", "--runs", str(tmp_path))
    assert out.returncode != 0 and "arm-t-s2" in out.stderr and len(out.stderr.strip().splitlines()) == 1
