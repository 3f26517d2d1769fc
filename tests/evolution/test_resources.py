"""CLI numbers the machine cannot hold are refused at once, with the estimate, before anything is written."""

import time

import pytest

from evolution.config import ConfigError, Experiment
from evolution.genotype import MAX_NETWORK_BITS
from evolution.resources import check_experiment_fits, check_run_fits, run_memory
from inprocess import rig  # noqa: E402  (tests/inprocess.py)


@pytest.mark.parametrize("args", [
    ["--population", str(10**12)],
    ["--steps", str(10**11)],
    ["--trials", str(10**10)],
    ["--executor", "process", "--workers", "100000"],
])
def test_a_run_the_machine_cannot_hold_is_refused_at_once_with_the_estimate(tmp_path, args):
    t0 = time.monotonic()
    code, out, err = rig("evolve", *args, "--out", tmp_path / "run")
    assert code == 1
    assert len(err.strip().splitlines()) == 1 and "needs about" in err and "available" in err, err
    assert not (tmp_path / "run").exists()
    assert time.monotonic() - t0 < 30  # a hang detector, not a speed test: it used to grow for minutes


def test_huge_initial_genes_in_a_config_are_refused(tmp_path):
    (tmp_path / "c.toml").write_text("[experiment]\ninitial_genes = 90000\npopulation = 100000\n")
    code, out, err = rig("evolve", "--config", tmp_path / "c.toml", "--out", tmp_path / "run")
    assert code == 1 and "needs about" in err and not (tmp_path / "run").exists()


def test_rig_run_checks_trials_and_steps(tmp_path):
    g = tmp_path / "g.json"
    g.write_text('{"format": "toytown-genotype/1", "network": "000000000000", "optics": "00000000", "blind": false}')
    code, out, err = rig("run", g, "--steps", str(10**12))
    assert code == 1 and "needs about" in err


def test_the_paper_setting_fits_with_room_to_spare():
    assert run_memory(40, 4, 300, 30) < 512 << 20
    assert check_experiment_fits(Experiment(), available=1 << 30) > 0
    with pytest.raises(ConfigError, match="needs about"):
        check_run_fits(40, 4, 300, 30, available=100 << 20)


def test_initial_genes_beyond_what_a_genotype_file_holds_cannot_be_configured():
    assert MAX_NETWORK_BITS // 12 == 100_000
    with pytest.raises(ConfigError, match="initial_genes"):
        Experiment(initial_genes=100_001)
