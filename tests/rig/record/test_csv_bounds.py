"""A run's CSVs and config, damaged or replaced, end `rig plot` in one line."""

import os

import pytest

from inprocess import rig  # noqa: E402  (tests/inprocess.py)

HEADER = "generation,best,median,worst,mean\n"


@pytest.mark.parametrize("make, message", [
    (lambda p: os.symlink("/dev/zero", p), "not a regular file"),
    (lambda p: p.mkdir(), "is a directory"),
    (lambda p: p.write_text(HEADER + "0," + "9" * 200_000 + ",1,1,1\n"), "not a readable CSV"),
    (lambda p: p.write_text("generation,mean\n0,1\n"), "no column(s) best"),
])
def test_a_damaged_fitness_csv_ends_plot_in_one_line(tmp_path, make, message):
    run = tmp_path / "run"
    run.mkdir()
    make(run / "fitness.csv")
    code, out, err = rig("plot", run, "--out", tmp_path / "figs")
    assert code == 1 and len(err.strip().splitlines()) == 1 and message in err, err


def test_a_config_nested_thousands_deep_ends_plot_in_one_line(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "fitness.csv").write_text(HEADER + "0,1,1,1,1\n")
    (run / "config.toml").write_text("x = " + "[" * 5000 + "]" * 5000)
    code, out, err = rig("plot", run, "--out", tmp_path / "figs")
    assert code == 1 and "nested" in err and len(err.strip().splitlines()) == 1, err
