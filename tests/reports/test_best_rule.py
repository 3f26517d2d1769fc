"""``reports/scripts/best_rule.py``: two runs of one seed under two rules for the best, compared on new trials."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import best_rule  # noqa: E402
import sight_gain  # noqa: E402


def _run(root: Path, seed: int) -> Path:
    from evolution.config import Experiment
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import cylinder

    ev = Evolution(Experiment(population=4, generations=2, trials=1, steps=20, seed=seed, record="none",
                              reevaluate=2, reevaluate_trials=2), RunDir(root), cylinder())
    ev.start()
    ev.run_all(LocalExecutor())
    return root


def test_pairs_are_scored_on_the_same_new_trials_and_runs_that_bred_apart_are_named(tmp_path, capsys):
    one, two = _run(tmp_path / "one", 1), _run(tmp_path / "two", 2)
    again = tmp_path / "again"
    shutil.copytree(one, again)
    res = best_rule.compare([(one, again), (one, two)], trials=4, seed=3)
    same, apart = res["rows"]
    assert same["same"] and not apart["same"]                    # seed 2 breeds other generations than seed 1
    assert same["a"] == same["b"] and same["a"]["new"] == pytest.approx(
        np.mean(sight_gain.trial_scores(one / "best.json", 4, 3)))
    assert apart["b"]["new"] == pytest.approx(np.mean(sight_gain.trial_scores(two / "best.json", 4, 3)))
    assert res["difference"].mean == pytest.approx((apart["b"]["new"] - apart["a"]["new"]) / 2)
    assert res["gap_a"].n == 2 and 0 <= res["p"] <= 1
    s = sight_gain.trial_scores(two / "best.json", 4, 3)
    assert apart["b"]["new_fitness"] == pytest.approx(min(s))      # one group of 4
    res2 = best_rule.compare([(one, again), (one, two)], trials=4, seed=3, group=2)
    assert res2["rows"][1]["b"]["new_fitness"] == pytest.approx((min(s[:2]) + min(s[2:])) / 2)
    assert res2["difference_fitness"].mean == pytest.approx(
        (res2["rows"][1]["b"]["new_fitness"] - res2["rows"][1]["a"]["new_fitness"]) / 2)
    best_rule.main(["--trials", "4", str(one), str(again), str(one), str(two)])
    out = capsys.readouterr().out
    assert "same generations" in out and "THE RUNS BRED DIFFERENTLY" in out and "sign-flip p" in out
    assert "worst of 4" in out


def test_a_run_that_stopped_early_is_compared_over_the_generations_both_ran(tmp_path):
    import csv
    one = _run(tmp_path / "one", 1)
    short = tmp_path / "short"
    shutil.copytree(one, short)
    lines = (short / "fitness.csv").read_text().splitlines()
    (short / "fitness.csv").write_text("\n".join(lines[:-1]) + "\n")       # one generation fewer
    assert best_rule.same_generations(one, short)
    rows = list(csv.reader(lines))
    rows[1][1] = "12345"                                          # the first generation's best changed
    (short / "fitness.csv").write_text("\n".join(",".join(r) for r in rows[:-1]) + "\n")
    assert not best_rule.same_generations(one, short)


def test_runs_not_in_pairs_or_not_runs_are_one_line_and_exit(tmp_path):
    with pytest.raises(SystemExit, match="in pairs"):
        best_rule.main([str(tmp_path)])
    with pytest.raises(SystemExit, match="not a run directory"):
        best_rule.main([str(tmp_path), str(tmp_path)])
