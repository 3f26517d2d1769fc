"""A generation in each task's scene against one in the empty room, measured side by side.

    python benchmarks/bench_clutter.py [--steps 300] [--repeats 3]

Each task's generation (population 40, 4 trials, recording off, the typical evolved
population of ``bench_generation``) is timed in turns with the empty room's (the paper's
cylinder and E3), so both see the same load; the figure is the median ratio of the pairs.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import bench_generation as bg
from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.tasks import TASKS, get_task
from rig.scene import cylinder


def _evolution(root: Path, task: str | None, steps: int) -> Evolution:
    if task is None:
        ev = Evolution(Experiment(steps=steps, record="none", seed=1), RunDir(root), cylinder())
    else:
        t = get_task(task)
        ev = Evolution(Experiment(steps=steps, record="none", seed=1, task=t.name, scene=t.scene_name), RunDir(root),
                       t.scene, backend_options=t.backend_options)
    ev.start()
    return ev


def _time(ev: Evolution, ex) -> float:
    ev.population = bg.typical_population(0)
    t0 = time.perf_counter()
    ev.step(ex)
    return time.perf_counter() - t0


def scene_times(tasks=None, steps: int = 300, repeats: int = 3) -> dict[str, dict]:
    """Per task: its generation times, the empty room's taken in turn with them, and their ratios."""
    out = {}
    ex = LocalExecutor()
    with tempfile.TemporaryDirectory() as d:
        empty = _evolution(Path(d) / "empty", None, steps)
        _time(empty, ex)
        for name in tasks or list(TASKS):
            ev = _evolution(Path(d) / name, name, steps)
            _time(ev, ex)                                   # compiles / warms the scene's kernels
            te, tt = [], []
            for _ in range(repeats):
                te.append(_time(empty, ex))
                tt.append(_time(ev, ex))
            ev.close()
            out[name] = {"scene": get_task(name).scene_name, "empty": te, "task": tt,
                         "ratio": [b / a for a, b in zip(te, tt)]}
        empty.close()
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    for name, r in scene_times(steps=a.steps, repeats=a.repeats).items():
        print(f"{name:18} {r['scene']:17} task {np.median(r['task']):6.3f} s  empty {np.median(r['empty']):6.3f} s  "
              f"ratio {np.median(r['ratio']):5.2f}")


if __name__ == "__main__":
    main()
