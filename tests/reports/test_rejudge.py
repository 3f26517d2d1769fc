"""``reports/scripts/rejudge.py``: committed reaches of a confirmed level, judged again by the bound rule."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import rejudge  # noqa: E402
import sight_gain  # noqa: E402

ARM = ROOT / "reports" / "curriculum" / "runs"
CONFIRMED = ARM / "paired-grouped1-side-eyes-travel-held-at1000-triangle-not-square-s5" / "run" / "best.json"
OTHER = ARM / "paired-grouped1-side-eyes-travel-held-at1000-triangle-not-square-s1" / "run" / "best.json"


def _reach(runs: Path, name: str, best: Path, refused: int, reached=517) -> None:
    (runs / name / "run").mkdir(parents=True)
    shutil.copy(best, runs / name / "run" / "best.json")
    (runs / name / "grouped.json").write_text(json.dumps(
        {"reached_at": reached, "unconfirmed": refused, "confirmed": 177.9, "level_trials": 32}))


def test_each_confirmed_reach_is_scored_once_and_judged_at_the_try_that_passed(tmp_path, capsys):
    from evolution.champions import level_bound
    _reach(tmp_path, "a-s5", CONFIRMED, 33)
    _reach(tmp_path, "b-s5", CONFIRMED, 0)                       # the same champion, judged at its own try
    _reach(tmp_path, "c-s1", OTHER, 4)                           # its best.json is another champion
    _reach(tmp_path, "d-s2", OTHER, 4, reached=None)             # not reached: not listed
    assert [r["name"] for r in rejudge.reaches(tmp_path)] == ["a-s5", "b-s5", "c-s1"]
    rejudge.main(["--runs", str(tmp_path), "--trials", "8", "--seed", "3"])
    rows = capsys.readouterr().out.splitlines()
    worsts = np.asarray(sight_gain.trial_scores(CONFIRMED, 8, 3), float).reshape(2, 4).min(axis=1)
    for name, k in (("a-s5", 34), ("b-s5", 1)):
        row = next(r for r in rows if r.startswith(f"| {name}"))
        bound, alpha = level_bound(worsts, k)
        assert f"| {bound:.1f} ({alpha:.2g}) |" in row
        assert row.endswith("| holds |" if bound >= 175 else "| refused |")
    assert "(the champion above)" in next(r for r in rows if r.startswith("| b-s5"))
    assert next(r for r in rows if r.startswith("| c-s1")).endswith("best.json is not the confirmed champion |")
    assert rows[-1].endswith("champions hold by the bound rule (8 new trials, seed 3).")
    assert " of 1 champions" in rows[-1]


def test_trials_that_do_not_make_two_groups_of_four_are_refused(tmp_path):
    with pytest.raises(SystemExit):
        rejudge.main(["--runs", str(tmp_path), "--trials", "6"])
