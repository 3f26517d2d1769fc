"""Two rules for keeping a run's best, on the same runs: the best each kept, scored on new trials.

A run's ``best.json`` is the best champion it re-evaluated (``evolution.champions``). The
rule that picks it does not touch the populations, so two runs of one seed made under two
rules breed the same generations (this script checks that their ``fitness.csv`` rows agree,
wall time aside) and differ only in which champion they kept. For each pair ``A B`` of run
directories (A under the first rule, B under the second) both bests are scored on the same
``--trials`` new trials (``rig run --trials N --seed S``: one start and one noise for both),
and the script prints, per pair, each best's generation, its stated mean and its mean on the
new trials; then, over the pairs, how far each rule's stated mean lies above its new-trial
mean (the winner's curse a rule lets through) and the paired difference of the new-trial
means, B − A, with its bootstrap 95 % interval and the sign-flip test's p, and the same
difference on a level's scale (``--group G``: the mean over consecutive groups of G new
trials of each group's worst, the experiment's worst-of-trials; 4 by default). A run that
stopped early (a stage that reached its level) is compared with its pair over the
generations both ran.

Usage (from the repository root)::

    python reports/scripts/best_rule.py [--trials 200] [--seed 11] OLD-s1 NEW-s1 [OLD-s2 NEW-s2 ...]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from sight_gain import trial_scores


def same_generations(a: Path, b: Path) -> bool:
    """Whether two runs' ``fitness.csv`` agree row for row over the generations both ran, but
    for the wall time and the champion's re-evaluated mean (``reevaluated``: a rule that picks
    the champion on another scale picks another)."""
    def rows(run):
        with open(run / "fitness.csv", newline="") as f:
            return [{k: v for k, v in r.items() if k not in ("wall_time", "reevaluated")}
                    for r in csv.DictReader(f)]
    ra, rb = rows(a), rows(b)
    n = min(len(ra), len(rb))
    return n > 0 and ra[:n] == rb[:n]


def kept(run: Path, trials: int, seed: int, group: int = 4) -> dict:
    """A run's best: its generation, stated mean, mean on ``trials`` new trials and its
    fitness there on a level's scale (the mean of each ``group`` consecutive trials' worst)."""
    import numpy as np

    from evolution.champions import fresh_fitness
    info = json.loads((run / "best.json").read_text(encoding="utf-8"))["info"]
    s = trial_scores(run / "best.json", trials, seed)
    return {"generation": info["generation"], "stated": info["score"]["mean"],
            "new": float(np.mean(s)), "new_fitness": fresh_fitness(s, group)}


def _name(run: Path) -> str:
    """A run's folder name (its parent's too, for a ``…/NAME/run`` folder)."""
    return f"{run.parent.name}/{run.name}" if run.name == "run" else run.name


def compare(pairs: list[tuple[Path, Path]], trials: int = 200, seed: int = 11, group: int = 4) -> dict:
    """Per pair the two bests (``kept``) and whether the runs bred alike; over the pairs the
    rules' gaps (stated − new, each an ``Interval``) and the paired difference B − A."""
    import numpy as np

    from evolution.stats import bootstrap_interval, mean_interval, paired_permutation_test
    rows = [{"a": kept(a, trials, seed, group), "b": kept(b, trials, seed, group), "same": same_generations(a, b),
             "names": (_name(a), _name(b))} for a, b in pairs]
    new_a = np.array([r["a"]["new"] for r in rows])
    new_b = np.array([r["b"]["new"] for r in rows])
    out = {"rows": rows}
    if len(rows) >= 2:
        out["gap_a"] = mean_interval([r["a"]["stated"] - r["a"]["new"] for r in rows])
        out["gap_b"] = mean_interval([r["b"]["stated"] - r["b"]["new"] for r in rows])
        out["difference"] = bootstrap_interval(new_b - new_a)
        out["p"] = paired_permutation_test(new_b, new_a)
        fit_a = np.array([r["a"]["new_fitness"] for r in rows])
        fit_b = np.array([r["b"]["new_fitness"] for r in rows])
        out["difference_fitness"] = bootstrap_interval(fit_b - fit_a)
        out["p_fitness"] = paired_permutation_test(fit_b, fit_a)
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="pairs of run directories: A1 B1 A2 B2 ...")
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--seed", type=int, default=11)
    p.add_argument("--group", type=int, default=4, help="trials per worst on the level's scale [4]")
    a = p.parse_args(argv)
    if a.group < 1 or a.trials < a.group:
        sys.exit(f"best_rule.py: --trials ({a.trials}) must hold at least one --group ({a.group}) of trials")
    if len(a.runs) % 2:
        sys.exit("best_rule.py: give the runs in pairs (A1 B1 A2 B2 ...)")
    for r in a.runs:
        if not (r / "best.json").is_file() or not (r / "fitness.csv").is_file():
            sys.exit(f"best_rule.py: {r}: not a run directory with a best.json and a fitness.csv")
    res = compare(list(zip(a.runs[::2], a.runs[1::2])), a.trials, a.seed, a.group)
    for r in res["rows"]:
        print(f"{r['names'][0]} / {r['names'][1]}: A gen {r['a']['generation']} stated {r['a']['stated']:.1f} "
              f"new {r['a']['new']:.1f} (worst of {a.group}: {r['a']['new_fitness']:.1f}); "
              f"B gen {r['b']['generation']} stated {r['b']['stated']:.1f} new {r['b']['new']:.1f} "
              f"(worst of {a.group}: {r['b']['new_fitness']:.1f}); "
              f"{'same generations' if r['same'] else 'THE RUNS BRED DIFFERENTLY'}")
    if "p" in res:
        ga, gb, d = res["gap_a"], res["gap_b"], res["difference"]
        print(f"stated − new: A {ga.text()}, B {gb.text()} (Student t over {ga.n} runs)")
        print(f"new-trial mean, B − A: {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] (bootstrap), "
              f"sign-flip p = {res['p']:.3f} ({a.trials} new trials, seed {a.seed})")
        d = res["difference_fitness"]
        print(f"new-trial fitness (mean worst of {a.group}), B − A: {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] "
              f"(bootstrap), sign-flip p = {res['p_fitness']:.3f}")


if __name__ == "__main__":
    main()
