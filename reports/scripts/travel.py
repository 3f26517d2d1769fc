"""Which way a champion drives: the share of its path covered in reverse, on new trials.

A two-wheeled robot may drive either way round, and an evolved one often drives backwards; its
eyes then look where it is going only if they face its back. ``reverse_share`` takes a trial's
poses (x, y, heading) and returns the share of the distance covered against the heading
(0: always forwards, 1: always in reverse). The champion is run on new trials as
``shape_choice.py`` runs it (``rig run GENOTYPE --trials N --seed S --record``), in its own task.

Usage (from the repository root)::

    python reports/scripts/travel.py [--trials 16] [--seed 11] BEST.json [...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def reverse_share(poses) -> tuple[float, float]:
    """(distance covered against the heading, all distance covered along it) over one trial's
    poses, an (n, 3) array of x, y and heading: each step's displacement projected on the
    heading it started from. Turning on the spot covers none."""
    q = np.asarray(poses, dtype=float)
    d = np.diff(q[:, :2], axis=0)
    along = d[:, 0] * np.cos(q[:-1, 2]) + d[:, 1] * np.sin(q[:-1, 2])
    return float(-along[along < 0].sum()), float(np.abs(along).sum())


def travel(genotype: Path, trials: int = 16, seed: int = 11) -> float:
    """The share of the distance a champion covers in reverse over ``trials`` new trials (nan if it never moves)."""
    from shape_choice import recorded_trials

    back, total = np.sum([reverse_share(e.poses) for e in recorded_trials(genotype, trials, seed)], axis=0)
    return back / total if total > 0 else float("nan")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=16)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("genotypes", nargs="+", type=Path)
    args = ap.parse_args(argv)
    for g in args.genotypes:
        print(f"{g}: {100 * travel(g, args.trials, args.seed):.0f} % of the distance in reverse "
              f"({args.trials} trials from seed {args.seed})")


if __name__ == "__main__":
    main()
