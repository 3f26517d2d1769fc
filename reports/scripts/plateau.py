"""Is an arm still climbing? The trend of each run's re-evaluated champion over its last generations.

    python reports/scripts/plateau.py paired-grouped1-eyes-triangle-not-square [--from 500]

For each run ``reports/curriculum/runs/PREFIX-sN/run/fitness.csv`` it fits a straight line
(ordinary least squares) to the ``reevaluated`` column from generation ``--from`` on and prints
its slope in points per 100 generations with a 95 % interval (normal quantile; at least 100
generations are asked for), and the column's mean over the first and the last 100 of those
generations. The column is the generation's champion's mean trial score on 8 fresh trials, the
best of the 3 re-evaluated (``evolution.loop``): the scale of one trial, not the worst of four,
and a selected maximum, so its level is biased upwards; its slope is the trend. The interval
takes successive generations as independent, which they are not (a champion's lineage
persists), so it is too narrow: read it as a bound on the size of a trend, not as a test. A run
that stopped (at its level, or for time) before ``--from + 100`` generations is listed as such.
This reads the runs' own records and nothing else: it is the measured answer to "would more
generations help" for an arm already run, without running them.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

RUNS = Path(__file__).resolve().parent.parent / "curriculum" / "runs"


def trend(generation: np.ndarray, score: np.ndarray) -> tuple[float, float]:
    """The least-squares slope of ``score`` on ``generation`` and its standard error."""
    g = generation - generation.mean()
    slope = float((g * (score - score.mean())).sum() / (g * g).sum())
    resid = score - score.mean() - slope * g
    se = float(np.sqrt((resid @ resid) / (len(score) - 2) / (g * g).sum()))
    return slope, se


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("prefix", help="the runs' directory prefix under reports/curriculum/runs (PREFIX-sN)")
    p.add_argument("--from", dest="start", type=int, default=500, help="first generation of the fit [500]")
    p.add_argument("--runs", type=Path, default=RUNS, help="where the runs are [reports/curriculum/runs]")
    a = p.parse_args(argv)
    dirs = sorted(a.runs.glob(f"{a.prefix}-s*"), key=lambda d: int(d.name.rsplit("-s", 1)[1]))
    if not dirs:
        sys.exit(f"error: no runs {a.runs / a.prefix}-s*")
    print(f"{a.prefix}: the re-evaluated champion's mean trial score from generation {a.start} on")
    print("seed  generations  slope per 100 gen [95 %]  first 100  last 100")
    for d in dirs:
        path = d / "run" / "fitness.csv"
        try:
            with path.open(encoding="utf-8") as fh:
                reader = csv.DictReader(fh)
                rows = list(reader)
            if "reevaluated" not in (reader.fieldnames or ()):
                raise KeyError("no reevaluated column (a run without re-evaluation)")
            g = np.array([int(r["generation"]) for r in rows])
            f = np.array([float(r["reevaluated"]) if r["reevaluated"] else np.nan for r in rows])
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"error: {path}: {e}")
        keep = (g >= a.start) & np.isfinite(f)
        seed = d.name.rsplit("-s", 1)[1]
        if keep.sum() < 100:
            print(f"{seed:>4}  {len(rows):>11}  (stopped before generation {a.start + 100})")
            continue
        slope, se = trend(g[keep].astype(float), f[keep])
        print(f"{seed:>4}  {len(rows):>11}  {100 * slope:+6.1f} [{100 * (slope - 1.96 * se):+.1f}, "
              f"{100 * (slope + 1.96 * se):+.1f}]  {f[keep][:100].mean():9.0f}  {f[keep][-100:].mean():8.0f}")


if __name__ == "__main__":
    main()
