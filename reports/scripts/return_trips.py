"""Whether a return-to-place champion leaves its start and comes back to it: the plain measure
beside the score (``evolution.tasks.score_return``), trial by trial.

A trial counts as a trip out and back when the robot's centre went farther than ``LEAVE``
(0.3 m, the score's) from where it started and ended within ``BACK`` (0.35 m, the score's
reach) of it. The champion is run on new trials (``rig run BEST.json --trials N --seed S
--record``, as ``shape_choice.py`` runs them); for each, the share of trips with its Wilson
95 % interval, the median end distance of the trials that left, and on the same poses the
task's score now and the score it had until 2026-12-25 (``old_score``: the excursion times
exp(−d_end²/0.2²), which had no slope), each as the mean trial score.

Usage (from the repository root)::

    python reports/scripts/return_trips.py [--trials 64] [--seed 11] [--pairs] BEST.json [...]

With ``--pairs`` the champions are read as pairs ``A1 B1 A2 B2 ...`` (the same seed of two
arms, B the arm under test) and B is set against A over the pairs: the share of trips as
B − A with its bootstrap 95 % interval, the pairs where B's is the higher, and the exact
sign-flip p (``evolution.stats``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

LEAVE = 0.3
BACK = 0.35


def trip(poses: np.ndarray, leave: float = LEAVE, back: float = BACK) -> tuple[float, float, bool]:
    """(farthest distance from the start, distance from it at the end, whether the trial went
    beyond ``leave`` and ended within ``back``) of one trial's poses (T+1, 3)."""
    p = np.asarray(poses, float)[:, :2]
    d = np.hypot(*(p - p[0]).T)
    far, end = float(d.max()), float(d[-1])
    return far, end, bool(far > leave and end < back)


def old_score(poses: np.ndarray) -> float:
    """The return-to-place score until 2026-12-25, for one trial: clip(d_max − 0.3, 0, 1) ·
    exp(−d_end²/0.2²)."""
    far, end, _ = trip(poses)
    return float(np.clip(far - LEAVE, 0.0, 1.0) * np.exp(-(end**2) / 0.2**2))


def champion_trips(genotype: Path, trials: int = 64, seed: int = 11) -> dict:
    """For ``genotype``, a return-to-place champion, on ``trials`` new trials: the trips out and
    back, the share that left, the median end distance of those, and the mean trial score now
    and by ``old_score``."""
    from shape_choice import recorded_trials

    info = json.loads(Path(genotype).read_text(encoding="utf-8")).get("info") or {}
    task = (info.get("config") or {}).get("experiment", {}).get("task", "").partition("+")[0]
    if task != "return-to-place":
        sys.exit(f"{genotype}: not a return-to-place champion (its task: {task or 'none'})")
    eps = recorded_trials(genotype, trials, seed)
    rows = [trip(e.poses) for e in eps]
    left = [end for far, end, _ in rows if far > LEAVE]
    return {"trips": sum(r[2] for r in rows), "trials": len(rows), "left": len(left),
            "end": float(np.median(left)) if left else float("nan"),
            "score": float(np.mean([e.meta.trial_score for e in eps])),
            "old score": float(np.mean([old_score(e.poses) for e in eps]))}


def line(name: str, r: dict) -> str:
    from evolution.stats import wilson_interval

    lo, hi = wilson_interval(r["trips"], r["trials"])
    return (f"{name}: out and back in {r['trips']} of {r['trials']} [{100 * lo:.0f} %, {100 * hi:.0f} %]; left in "
            f"{r['left']}, ending {r['end']:.2f} m from the start (median of those); mean trial score "
            f"{r['score']:.3f} (the old score {r['old score']:.4f})")


def paired(a: list[dict], b: list[dict]) -> dict:
    """The share of trips, B − A over the pairs: the differences, their mean with its bootstrap
    95 % interval, how many are above zero, and the sign-flip test's two-sided p."""
    from evolution.stats import bootstrap_interval, paired_permutation_test

    if len(a) != len(b) or not a:
        raise ValueError("paired needs as many B champions as A champions, at least one")
    x = [r["trips"] / r["trials"] for r in a]
    y = [r["trips"] / r["trials"] for r in b]
    d = np.subtract(y, x)
    ci = bootstrap_interval(d)
    return {"differences": d.tolist(), "mean": ci.mean, "lo": ci.lo, "hi": ci.hi,
            "higher": int((d > 0).sum()), "p": paired_permutation_test(y, x)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=64)
    ap.add_argument("--seed", type=int, default=11, help="the champions' trials (rig run --seed)")
    ap.add_argument("--pairs", action="store_true",
                    help="read the genotypes as pairs A1 B1 A2 B2 ... and set each B against its A")
    ap.add_argument("genotypes", nargs="+", type=Path)
    a = ap.parse_args(argv)
    if a.pairs and len(a.genotypes) % 2:
        ap.error(f"--pairs needs an even number of genotypes, A1 B1 A2 B2 ... (given {len(a.genotypes)})")
    missing = [str(g) for g in a.genotypes if not g.is_file()]
    if missing:
        ap.error(f"no such genotype file: {', '.join(missing)}")
    results = []
    for g in a.genotypes:
        results.append(champion_trips(g, a.trials, a.seed))
        print(line(str(g), results[-1]))
    if a.pairs:
        r = paired(results[0::2], results[1::2])
        n = len(results) // 2
        print(f"over the {n} pairs, B − A, the share out and back: {100 * r['mean']:+.1f} percentage points "
              f"[{100 * r['lo']:+.1f}, {100 * r['hi']:+.1f}] (bootstrap), higher in {r['higher']} of {n}, "
              f"sign-flip p = {r['p']:.3f}; pair by pair " + " ".join(f"{100 * x:+.0f}" for x in r["differences"]))


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    main()
