"""The Ray executor against a local Ray that the test starts (and stops) itself."""

import pytest

ray = pytest.importorskip("ray", reason="the Ray executor is an optional extra: pip install -e '.[ray]'")

import csv  # noqa: E402

from evolution.config import Experiment  # noqa: E402
from evolution.executors import LocalExecutor, RayExecutor  # noqa: E402
from evolution.loop import Evolution  # noqa: E402
from evolution.rundir import RunDir  # noqa: E402
from rig.scene import cylinder  # noqa: E402

SMALL = Experiment(fitness="e3", population=8, generations=2, trials=2, steps=40, seed=8, initial_genes=24, record="none")


def evolve_small(root, executor=None):
    ev = Evolution(SMALL, RunDir(root), cylinder())
    ev.start()
    ev.run_all(executor or LocalExecutor())
    return ev


def fitness_scores(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False,
             _node_ip_address="127.0.0.1")
    yield
    ray.shutdown()


def test_the_ray_executor_gives_the_local_executors_fitness(tmp_path, local_ray):
    local = evolve_small(tmp_path / "local")
    ex = RayExecutor(workers=2)
    proc = evolve_small(tmp_path / "ray", executor=ex)
    assert fitness_scores(local.run.fitness_csv) == fitness_scores(proc.run.fitness_csv)
    assert local.run.population_csv.read_text() == proc.run.population_csv.read_text()
    assert local.run.checkpoint.read_text() == proc.run.checkpoint.read_text()
