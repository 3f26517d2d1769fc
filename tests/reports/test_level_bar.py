"""``reports/scripts/level_bar.py``: how far above the level the bound rule asks a mean to lie,
and how often a controller's tries would pass."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import evolution.tasks  # noqa: E402,F401  (first: the visual tasks register with it)
import level_bar  # noqa: E402
from evolution.champions import level_bound  # noqa: E402


def _worsts(mean: float, sd: float, n: int = 32) -> np.ndarray:
    """``n`` values with exactly this mean and (ddof 1) standard deviation."""
    z = np.linspace(-1.0, 1.0, n)
    z = (z - z.mean()) / z.std(ddof=1)
    return mean + sd * z


@pytest.mark.parametrize("k", [1, 5, 25])
def test_a_mean_at_the_margin_above_the_level_is_judged_exactly_at_the_level(k):
    sd = 30.0
    m = level_bar.margin(sd, k)
    assert level_bound(_worsts(175.0 + m, sd), k)[0] == pytest.approx(175.0, abs=1e-6)
    assert level_bound(_worsts(175.0 + m - 0.5, sd), k)[0] < 175.0 < level_bound(_worsts(175.0 + m + 0.5, sd), k)[0]


def test_the_margin_grows_with_the_tries_and_the_spread_and_shrinks_with_more_groups():
    assert level_bar.margin(30.0, 1) < level_bar.margin(30.0, 5) < level_bar.margin(30.0, 25)
    assert level_bar.margin(40.0, 1) == pytest.approx(level_bar.margin(30.0, 1) * 4 / 3)
    assert level_bar.margin(30.0, 1, groups=128) < level_bar.margin(30.0, 1)
    # try 1 spends alpha = 0.05 * 6 / pi^2 = 0.0304: t(0.9696; 31) is about 1.94
    assert level_bar.margin(math.sqrt(32), 1) == pytest.approx(1.94, abs=0.02)


def test_a_controller_far_above_the_level_passes_every_draw_one_far_below_none_and_draws_repeat_by_seed():
    hi, lo = _worsts(260.0, 20.0, 64), _worsts(120.0, 20.0, 64)
    assert level_bar.pass_share(hi, 25, 300, np.random.default_rng(0)) == 1.0
    assert level_bar.pass_share(lo, 1, 300, np.random.default_rng(0)) == 0.0
    mid = _worsts(180.0, 35.0, 64)
    a = level_bar.pass_share(mid, 1, 500, np.random.default_rng(4))
    assert a == level_bar.pass_share(mid, 1, 500, np.random.default_rng(4)) and 0.0 < a < 1.0
    assert level_bar.pass_share(mid, 25, 500, np.random.default_rng(4)) < a   # a later try asks more


def test_the_bar_of_a_controller_gives_each_try_and_the_chance_of_a_pass_within_many():
    b = level_bar.bar(_worsts(185.0, 30.0, 64), resamples=400, draw_seed=2)
    assert b["level"].mean == pytest.approx(185.0) and b["sd"] == pytest.approx(30.0)
    assert list(b["tries"]) == [1, 5, 25]
    assert all(t["mu50"] == pytest.approx(175.0 + t["margin"]) for t in b["tries"].values())
    assert b["tries"][1]["share"] <= b["within"][25] <= b["within"][100] <= 1.0
    assert "try 1: +" in level_bar.line("x", b) and "within 100" in level_bar.line("x", b)


@pytest.mark.parametrize("argv, message", [(["--rules", "--trials", "30"], "multiple of 4"),
                                           (["--rules", "--resamples", "10"], "at least 100"),
                                           ([], "give BEST.json"),
                                           (["no/such/best.json"], "no such file")])
def test_bad_arguments_get_one_line_and_a_non_zero_exit(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        level_bar.main(argv)
    assert e.value.code != 0 and message in capsys.readouterr().err


def test_each_champion_is_set_against_the_side_eyed_rule_unpaired(tmp_path, monkeypatch, capsys):
    best = tmp_path / "best.json"
    best.write_text("{}")
    monkeypatch.setattr(level_bar, "rule_worsts", lambda side, trials, seed: _worsts(190.0 if side else 170.0, 30.0))
    monkeypatch.setattr(level_bar, "best_worsts", lambda path, trials, seed: _worsts(176.0, 20.0))
    level_bar.main(["--rules", "--trials", "128", "--resamples", "200", str(best)])
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("the rule with its eyes ahead: 170.0") and out[1].startswith("the side-eyed rule: 190.0")
    assert out[2].startswith(f"{best}: 176.0") and "minus the side-eyed rule -14.0 [" in out[2]
    level_bar.main(["--trials", "128", "--resamples", "200", str(best)])      # no rules: nothing to set against
    assert "side-eyed" not in capsys.readouterr().out
