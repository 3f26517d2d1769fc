"""A run with a task says in its config that the task's own score is its fitness."""

from evolution.config import Experiment, dump_toml, load_experiment
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.tasks import get_task


def test_a_task_runs_config_names_the_tasks_fitness_not_e3(tmp_path):
    exp = Experiment(task="approach-mark", scene="dark-mark", population=2, generations=1, trials=1, steps=5)
    assert exp.fitness == "task"
    ev = Evolution(exp, RunDir(tmp_path / "run"), get_task("approach-mark").scene)
    ev.start()
    text = (tmp_path / "run" / "config.toml").read_text()
    assert 'fitness = "task"' in text and 'task = "approach-mark"' in text and '"e3"' not in text
    assert load_experiment(tmp_path / "run" / "config.toml") == exp


def test_an_older_task_config_saying_e3_reads_as_the_task_and_plain_runs_keep_their_e_function(tmp_path):
    p = tmp_path / "old.toml"
    p.write_text(dump_toml({"experiment": {"task": "maze", "fitness": "e3"}}))
    assert load_experiment(p).fitness == "task"
    assert Experiment(fitness="e1").fitness == "e1" and Experiment().fitness == "e3"
