import tomllib

import pytest

from evolution.config import ConfigError, Experiment, dump_toml, experiment_from_dict, load_experiment


def test_defaults_are_the_papers_settings():
    e = Experiment()
    assert (e.population, e.crossover, e.mutation, e.selection_pressure, e.trials, e.fitness, e.blind, e.elitism) == \
        (40, 1.0, 1.0, 2.0, 4, "e3", False, 0)


def test_config_round_trips_through_toml(tmp_path):
    e = Experiment(fitness="e1", blind=True, seed=9, generations=3)
    p = tmp_path / "c.toml"
    p.write_text(dump_toml({"experiment": e.to_dict()}))
    assert load_experiment(p) == e
    assert tomllib.loads(p.read_text())["experiment"]["blind"] is True


@pytest.mark.parametrize("table, message", [
    ({"popsize": 3}, "unknown experiment key"),
    ({"population": "40"}, "'population' must be int"),
    ({"population": 1}, "population must be at least 2"),
    ({"fitness": "e9"}, "fitness must be one of"),
    ({"fitness": "e2", "blind": True}, "cannot evolve blind"),
    ({"crossover": 1.5}, "crossover probability"),
])
def test_bad_experiment_tables_are_refused_with_the_reason(table, message):
    with pytest.raises(ConfigError, match=message):
        experiment_from_dict(table, "x.toml")


def test_missing_and_malformed_config_files_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_experiment(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[experiment\n")
    with pytest.raises(ConfigError, match="bad.toml: not valid TOML"):
        load_experiment(bad)
    empty = tmp_path / "empty.toml"
    empty.write_text("x = 1\n")
    with pytest.raises(ConfigError, match=r"missing the \[experiment\] table"):
        load_experiment(empty)
