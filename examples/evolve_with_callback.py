"""Run evolution from Python with your own callback: log each generation, stop early on a target.

    python examples/evolve_with_callback.py [--generations 30] [--target 150] [--quick]

``Evolution`` is the generation loop behind ``rig evolve``: ``start`` writes the run
directory and generation 0, each ``step`` evaluates, records, breeds and checkpoints one
generation and returns its ``GenerationReport``. Drive it yourself to decide after each
generation what to do; a run stopped early is resumed with ``Evolution.resume`` (or
``rig evolve --resume RUN``) exactly as if it had not stopped.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution, GenerationReport
from evolution.rundir import RunDir
from rig.scene import load_scene


def on_generation(r: GenerationReport) -> None:
    s = r.summary
    print(f"gen {r.generation:3d}  best {r.best:8.3g}  median {r.median:8.3g}  worst {r.worst:8.3g}  "
          f"best's eyes α {s['acceptance']:.2f} β {s['eccentricity']:.2f}, {s['links']} links  ({r.wall_time:.2f} s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=30)
    ap.add_argument("--target", type=float, default=150.0, help="stop once the best fitness reaches this")
    ap.add_argument("--out", type=Path, default=None, help="run directory (default: a temporary one)")
    ap.add_argument("--quick", action="store_true", help="population 6, 3 generations of 40-step trials")
    a = ap.parse_args()
    small = dict(population=6, generations=3, trials=2, steps=40) if a.quick else dict(generations=a.generations)
    exp = Experiment(fitness="e3", record="best", seed=11, **small)    # E3, sighted, the paper's settings

    out = a.out or Path(tempfile.mkdtemp(prefix="toytown-evolve-")) / "run"
    ev = Evolution(exp, RunDir(out), load_scene(exp.scene))
    ev.start()
    ex = LocalExecutor()
    try:
        while not ev.done:
            report = ev.step(ex)
            on_generation(report)
            if report.best >= a.target:
                print(f"target {a.target} reached in generation {report.generation}: stopping")
                break
    finally:
        ev.close()           # every queued episode file and checkpoint reaches the disk
    print(f"{ev.generation} generations in {out}; best so far {ev.best['fitness']:.4g} "
          f"(generation {ev.best['generation']}); continue with: rig evolve --resume {out}")


if __name__ == "__main__":
    main()
