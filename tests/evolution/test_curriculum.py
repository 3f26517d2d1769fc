"""The curriculum: stopping rules, seeding each task from the last, the record, resume."""

import csv
import json

import pytest

from controller import NetworkParams

from evolution.config import Experiment
from evolution.curriculum import Curriculum
from evolution.executors import LocalExecutor
from evolution.episode import genotype_summary
from evolution.genotype import genotype_from_json
from evolution.rundir import RunError

BASE = Experiment(population=6, trials=1, steps=30, seed=4, record="none")


def test_each_task_stops_at_its_level_or_budget_and_the_record_says_which_and_when(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "face-moving"], BASE, budget=3, levels=[-1.0, 1e9])
    stages = cur.run(LocalExecutor())
    assert stages[0].reached_at == 0 and stages[0].generations == 1   # the level is met at once
    assert stages[1].reached_at is None and stages[1].generations == 3  # the level is out of reach
    assert "reached level" in stages[0].stop_reasons()[0]
    assert "budget 3 spent" in stages[1].stop_reasons()[0]
    record = json.loads((tmp_path / "c" / "curriculum.json").read_text())
    assert [s["task"] for s in record["stages"]] == ["wander", "face-moving"]
    assert record["stages"][0]["reached_at"] == 0 and record["stages"][1]["done"]


def test_a_tasks_first_population_is_the_last_population_of_the_task_before(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "approach-mark"], BASE, budget=2)
    cur.run(LocalExecutor())
    handed_on = json.loads(cur.run_dir(0).checkpoint.read_text())["population"]
    rows = [r for r in csv.DictReader((cur.run_dir(1).root / "population.csv").read_text().splitlines())
            if r["generation"] == "0"]
    expected = [genotype_summary(genotype_from_json(g), NetworkParams()) for g in handed_on]
    assert [(int(r["links"]), int(r["hidden"]), float(r["acceptance"])) for r in rows] == \
        [(e["links"], e["hidden"], pytest.approx(e["acceptance"], rel=1e-5)) for e in expected]


def test_a_stopped_curriculum_resumes_at_the_task_under_way(tmp_path):
    cur = Curriculum.plan(tmp_path / "c", ["wander", "face-moving"], BASE, budget=2, levels=[-1.0, 1e9])
    ex = LocalExecutor()

    def stop_in_second_task(i, report):
        if i == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cur.run(ex, on_generation=stop_in_second_task)
    again = Curriculum.load(tmp_path / "c")
    assert again.stages[0].done and not again.stages[1].done
    stages = again.run(ex)
    assert stages[1].generations == 2 and stages[1].done


def test_unknown_tasks_and_a_used_directory_are_refused_before_anything_runs(tmp_path):
    from evolution.tasks import TaskError
    with pytest.raises(TaskError, match="unknown task"):
        Curriculum.plan(tmp_path / "c", ["wander", "fly"], BASE, budget=2)
    assert not (tmp_path / "c").exists()
    (tmp_path / "u").mkdir()
    (tmp_path / "u" / "x").write_text("keep")
    with pytest.raises(RunError, match="not empty"):
        Curriculum.plan(tmp_path / "u", ["wander"], BASE, budget=2)
