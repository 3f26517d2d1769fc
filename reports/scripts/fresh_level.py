"""A champion's fitness on many new trials, on its level's own scale: the worst of each
group of 4 consecutive trials (the experiment's worst-of-trials; with a ``swap`` task two
of each four have the shapes' places swapped), averaged over the groups, with its Student-t
95 % interval (``rig run GENOTYPE --trials N --seed S``, N a multiple of 4).

Why: a curriculum stage reaches its level when a generation's re-evaluated champion's
fitness on 8 fresh trials (2 groups of 4) reaches it. Over hundreds of generations, with
the top 3 re-evaluated in each, the largest of those estimates is the luckiest of many, so
the generation that "reached" the level may hold a champion whose fitness is well below
it. This re-evaluation is independent of every choice the run made: new trial seeds
(``rig run``'s own stream), drawn once.

Usage (from the repository root)::

    python reports/scripts/fresh_level.py [--trials 64] [--seed 11] [--swaps paired|independent] BEST.json [...]
"""

from __future__ import annotations

from pathlib import Path

from sight_gain import genotype_args, trial_scores

GROUP = 4


def fresh_level(genotype: Path, trials: int = 64, seed: int = 11, swaps: str | None = None):
    """The mean over groups of 4 trials of each group's worst (an ``evolution.stats.Interval``)."""
    import numpy as np

    from evolution.stats import mean_interval
    if trials % GROUP or trials < 2 * GROUP:
        raise ValueError(f"trials must be a multiple of {GROUP}, at least {2 * GROUP}")
    x = np.asarray(trial_scores(genotype, trials, seed, swaps), float)
    return mean_interval(x.reshape(-1, GROUP).min(axis=1))


def main(argv=None) -> None:
    args = genotype_args(__doc__.split("\n\n")[0], argv, 64, 11)
    for g in args.genotypes:
        iv = fresh_level(g, args.trials, args.seed, args.swaps)
        print(f"{g}: worst of {GROUP}, mean over {iv.n} groups {iv.mean:.1f} [{iv.lo:.1f}, {iv.hi:.1f}] "
              f"({args.trials} trials, seed {args.seed})")


if __name__ == "__main__":
    main()
