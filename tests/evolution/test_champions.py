"""Champions re-evaluated: best.json is the best robot on fresh trials and says what it is; resume stays exact."""

import csv
import json
import re

import pytest
from click.testing import CliRunner

from evolution.config import Experiment, stored_experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.cli import cli
from rig.scene import cylinder

EXP = Experiment(fitness="e3", population=10, generations=4, trials=2, steps=80, seed=11, record="none",
                 reevaluate=3, reevaluate_trials=6)


def evolve(root, exp=EXP, stop_at=None):
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start()
    while not ev.done and (stop_at is None or ev.generation < stop_at):
        ev.step(LocalExecutor())
    ev.close()
    return ev


def test_best_json_states_its_reevaluated_score_and_everything_needed_to_score_it_again(tmp_path):
    ev = evolve(tmp_path / "run")
    info = json.loads(ev.run.best.read_text())["info"]
    assert info["what"] == "best re-evaluated individual"
    s = info["score"]
    assert s["trials"] == 2 * EXP.reevaluate_trials and s["ci95"][0] <= s["mean"] <= s["ci95"][1]
    assert s["worst"] <= s["mean"] and s["fitness"] == "e3"
    assert info["selection"]["reevaluated_trials"] == EXP.reevaluate_trials
    assert info["run_seed"] == 11 and info["scene"] == "cylinder" and 0 <= info["generation"] < 4
    assert info["config"]["experiment"] == EXP.to_dict() and info["config"]["scene"]["name"] == "cylinder"
    with open(ev.run.fitness_csv) as f:
        col = [float(r["reevaluated"]) for r in csv.DictReader(f)]
    assert len(col) == 4 and max(col) == pytest.approx(info["selection"]["reevaluated_mean"], rel=1e-5)


def test_without_reevaluation_the_best_is_the_best_noisy_fitness_and_the_column_is_empty(tmp_path):
    ev = evolve(tmp_path / "run", EXP.replace(reevaluate=0))
    info = json.loads(ev.run.best.read_text())["info"]
    with open(ev.run.fitness_csv) as f:
        rows = list(csv.DictReader(f))
    assert info["score"] is None
    assert info["selection"]["noisy_fitness"] == pytest.approx(max(float(r["best"]) for r in rows), rel=1e-5)
    assert {r["reevaluated"] for r in rows} == {""}


def test_a_resumed_run_reevaluates_and_keeps_the_same_best_as_an_uninterrupted_one(tmp_path):
    whole = evolve(tmp_path / "whole")
    evolve(tmp_path / "part", stop_at=2)
    resumed = Evolution.resume(RunDir(tmp_path / "part"), cylinder())
    while not resumed.done:
        resumed.step(LocalExecutor())
    resumed.close()
    assert whole.run.best.read_text() == resumed.run.best.read_text()
    def rows(path):
        with open(path) as f:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]
    assert rows(whole.run.fitness_csv) == rows(resumed.run.fitness_csv)


def test_a_checkpoint_written_before_these_settings_resumes_with_what_it_ran_with():
    old = {k: v for k, v in EXP.to_dict().items()
           if k not in ("crossover_framing", "wall_response", "distance_point", "reevaluate", "pose_grid")}
    exp = stored_experiment(old, "old checkpoint")
    assert (exp.crossover_framing, exp.wall_response, exp.distance_point, exp.reevaluate, exp.pose_grid) == (
        "bit", "mirror", "centre", 0, False)
    assert stored_experiment(EXP.to_dict(), "new") == EXP and EXP.pose_grid


def test_a_run_made_before_the_pose_lattice_resumes_bit_for_bit_without_it(tmp_path):
    """A run whose stored experiment has no ``pose_grid`` ran on float poses: resumed, its next
    generation is the one it would have made, and its jobs carry no lattice."""
    import numpy as np
    old = EXP.replace(pose_grid=False, generations=3, population=8)
    whole = evolve(tmp_path / "whole", old)
    part = Evolution(old, RunDir(tmp_path / "part"), cylinder())
    part.start()
    part.step(LocalExecutor())
    part.close()
    ck = json.loads(part.run.checkpoint.read_text())
    del ck["experiment"]["pose_grid"]                     # as a checkpoint from before the setting
    part.run.checkpoint.write_text(json.dumps(ck))
    resumed = Evolution.resume(part.run, cylinder())
    assert resumed.exp.pose_grid is False and resumed.make_job(np.zeros((8, EXP.trials), np.int64)).pose_grid is False
    while not resumed.done:
        resumed.step(LocalExecutor())
    resumed.close()
    assert whole.run.population_csv.read_text() == resumed.run.population_csv.read_text()


def test_the_reevaluated_best_scores_within_its_stated_interval_when_rig_run_scores_it_on_new_seeds(tmp_path):
    ev = evolve(tmp_path / "run", EXP.replace(generations=5, population=12))
    stated = json.loads(ev.run.best.read_text())["info"]["score"]
    r = CliRunner().invoke(cli, ["run", str(ev.run.best), "--trials", "32", "--seed", "7"])
    assert r.exit_code == 0, r.output
    mean = float(re.search(r"mean: (\S+)", r.output).group(1))
    assert "80 steps" in r.output and "this mean is inside it" in r.output
    assert stated["ci95"][0] <= mean <= stated["ci95"][1]
