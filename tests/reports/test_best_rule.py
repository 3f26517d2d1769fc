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
    best_rule.main(["--trials", "4", str(one), str(again), str(one), str(two)])
    out = capsys.readouterr().out
    assert "same generations" in out and "THE RUNS BRED DIFFERENTLY" in out and "sign-flip p" in out


def test_runs_not_in_pairs_or_not_runs_are_one_line_and_exit(tmp_path):
    with pytest.raises(SystemExit, match="in pairs"):
        best_rule.main([str(tmp_path)])
    with pytest.raises(SystemExit, match="not a run directory"):
        best_rule.main([str(tmp_path), str(tmp_path)])
