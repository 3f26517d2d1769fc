"""Write your own task and fitness and evolve on it: "patrol the wall" in the paper's room.

    python examples/custom_task.py [--generations 10] [--population 20] [--steps 200] [--quick]

A task is a scene, a distribution of start poses and a fitness computed from the
experimenter's view of a trial: the poses after every step, never the robot's sensors.
Here the fitness rewards distance travelled in a band near the wall without touching it,
the opposite of the paper's E3. Registering the task in ``evolution.tasks.TASKS`` makes it
usable by name, as ``Experiment(task=...)`` needs (in this process: the in-process
executor; for ``--executor process`` or Ray put the registration in a module the workers
import).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.fitness import step_distances
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.tasks import TASKS, Task, get_task


def score_patrol(poses: np.ndarray, scene, *, band: float = 0.25, radius: float = 0.1) -> np.ndarray:
    """Σ_t D(t) over the steps that end within ``band`` of the wall but clear of it; poses (n, T+1, 3)."""
    gap = scene.arena.inscribed() - np.hypot(poses[:, 1:, 0], poses[:, 1:, 1]) - radius
    near = (gap > 0.01) & (gap < band)
    return (step_distances(poses) * near).sum(axis=-1)


TASKS["patrol-wall"] = Task("patrol-wall", "keep moving in a band near the wall without touching it", "cylinder",
                            score_patrol, level=5.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--population", type=int, default=20)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--out", type=Path, default=None, help="run directory (default: a temporary one)")
    ap.add_argument("--quick", action="store_true", help="population 6, 2 generations of 40-step trials")
    a = ap.parse_args()
    pop, gens, steps = (6, 2, 40) if a.quick else (a.population, a.generations, a.steps)

    task = get_task("patrol-wall")
    exp = Experiment(task=task.name, scene=task.scene_name, population=pop, generations=gens, trials=2,
                     steps=steps, seed=3)
    out = a.out or Path(tempfile.mkdtemp(prefix="toytown-patrol-")) / "run"
    ev = Evolution(exp, RunDir(out), task.scene)
    ev.start()
    reports = ev.run_all(LocalExecutor())
    for r in reports:
        print(f"gen {r.generation}: best {r.best:.3f}  median {r.median:.3f}")
    print(f"run in {out}: fitness.csv, best.json, episodes/ ({'reached' if ev.best['fitness'] >= task.level else 'below'}"
          f" the task's level {task.level})")


if __name__ == "__main__":
    main()
