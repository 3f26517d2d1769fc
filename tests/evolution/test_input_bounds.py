"""Genotype and config files, and CLI numbers, checked against the machine and the round trip."""

import json

import pytest

from evolution.config import ConfigError, Experiment, load_experiment
from evolution.genotype import GenotypeError, load_genotype

MAX_NETWORK_BITS = 12 * 100_000
from inprocess import rig  # noqa: E402  (tests/inprocess.py)


def one_line(err):
    lines = err.strip().splitlines()
    return len(lines) == 1 and "Traceback" not in err


GOOD = {"format": "toytown-genotype/1", "network": "0" * 24, "optics": "01010101", "blind": False}


@pytest.mark.parametrize("text, message", [
    (json.dumps({**GOOD, "network": "01" * (MAX_NETWORK_BITS // 2 + 1)}), "more than"),
    (json.dumps({**GOOD, "info": json.loads("[" * 40 + "]" * 40)}), "nested"),
    ("[" * 100000 + "]" * 100000, "nested"),
    (json.dumps({**GOOD, "network": None}), "network"),
])
def test_hostile_genotype_files_are_refused_in_one_line(tmp_path, text, message):
    p = tmp_path / "g.json"
    p.write_text(text)
    with pytest.raises(GenotypeError, match=message):
        load_genotype(p)


@pytest.mark.parametrize("path, message", [("/dev/zero", "not a regular file"), (".", "is a directory")])
def test_a_device_or_directory_is_not_a_genotype(path, message):
    code, out, err = rig("run", path)
    assert code != 0 and one_line(err) and message in err, err


@pytest.mark.parametrize("value", ["inf", "nan", "-inf", "1e999"])
def test_link_cost_that_cannot_round_trip_is_refused_at_once(tmp_path, value):
    code, out, err = rig("evolve", "--link-cost", value, "--generations", "1", "--out", tmp_path / "run")
    assert code != 0 and one_line(err) and ("link_cost" in err or "link-cost" in err), err
    assert not (tmp_path / "run").exists()


def test_every_float_field_must_be_finite():
    for field in ("crossover", "mutation", "selection_pressure", "link_cost"):
        with pytest.raises(ConfigError, match="finite|must be"):
            Experiment(**{field: float("nan")})
    with pytest.raises(ConfigError, match="64-bit"):
        Experiment(generations=2**70)


def test_a_link_cost_run_resumes(tmp_path):
    run = tmp_path / "run"
    code, _, err = rig("evolve", "--link-cost", "0.5", "--population", "4", "--trials", "1", "--steps", "3",
                       "--generations", "1", "--out", run, "--quiet", "--record", "none")
    assert code == 0, err
    code, _, err = rig("evolve", "--resume", run, "--generations", "2", "--quiet")
    assert code == 0, err


@pytest.mark.parametrize("text, message", [
    ("[experiment]\npopulation = " + "9" * 500 + "\n", "64-bit"),
    ("[experiment]\nlink_cost = " + "9" * 500 + "\n", "too large"),
    ("[experiment]\nmutation = 1e300\n", "mutation"),
    ("experiment = " + "[" * 3000 + "]" * 3000 + "\n", "nested"),
    ("[experiment]\nseed = -1\n", "seed"),
])
def test_config_files_that_cannot_round_trip_are_refused(tmp_path, text, message):
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_experiment(p)
