"""``reports/scripts/plateau.py``: the trend of each run's re-evaluated champion, read from its records."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import plateau  # noqa: E402

HEADER = ("generation,best,median,worst,mean,best_individual,best_acceptance,best_eccentricity,best_hidden,"
          "best_links,wall_time,best_receptors,reevaluated\n")


def _run(runs: Path, name: str, scores) -> None:
    d = runs / name / "run"
    d.mkdir(parents=True)
    rows = "".join(f"{g},1,1,0,1,0,1,1,2,3,0.1,2,{'' if np.isnan(v) else v}\n" for g, v in enumerate(scores))
    (d / "fitness.csv").write_text(HEADER + rows)


def test_the_slope_is_the_least_squares_line_through_the_scores():
    g = np.arange(200.0)
    slope, se = plateau.trend(g, 3.0 + 0.05 * g)
    assert slope == pytest.approx(0.05) and se == pytest.approx(0.0, abs=1e-9)
    noisy = 0.02 * g + np.random.default_rng(1).normal(0, 1, 200)
    slope, se = plateau.trend(g, noisy)
    assert abs(slope - 0.02) < 3 * se and 0 < se < 0.01


def test_each_seed_gets_its_slope_per_100_generations_and_a_short_run_is_named_stopped(tmp_path, capsys):
    _run(tmp_path, "arm-s1", [100 + 0.1 * g for g in range(1000)])        # +10 per 100 generations
    _run(tmp_path, "arm-s2", [150.0] * 1000)                                # flat
    _run(tmp_path, "arm-s10", [float("nan")] * 10 + [120.0] * 540)          # reached its level at 549
    _run(tmp_path, "other-s1", [0.0] * 1000)                                # another arm: not read
    plateau.main(["arm", "--runs", str(tmp_path)])
    lines = capsys.readouterr().out.splitlines()
    rows = {ln.split()[0]: ln for ln in lines[2:]}
    assert list(rows) == ["1", "2", "10"]                                   # seed order, not string order
    assert "+10.0 [+10.0, +10.0]" in rows["1"] and rows["1"].split()[-2:] == ["155", "195"]
    assert "+0.0 [+0.0, +0.0]" in rows["2"]
    assert "stopped before generation 600" in rows["10"]


def test_no_runs_or_a_record_without_the_column_is_one_error_line(tmp_path):
    with pytest.raises(SystemExit, match="error: no runs"):
        plateau.main(["arm", "--runs", str(tmp_path)])
    (tmp_path / "arm-s1" / "run").mkdir(parents=True)
    (tmp_path / "arm-s1" / "run" / "fitness.csv").write_text("generation,best\n0,1\n")
    with pytest.raises(SystemExit, match="error: .*fitness.csv"):
        plateau.main(["arm", "--runs", str(tmp_path)])
