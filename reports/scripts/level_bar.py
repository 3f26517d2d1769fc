"""What the shape level asks of a controller when the bound rule judges it: how far above 175
a controller's mean must lie for its tries to pass, and how often a given controller would
pass, from its own trials.

A stage judged by ``bound`` or ``best`` (``evolution.champions.confirm_level``) passes its
k-th try only when mean − t(1 − α_k; g − 1)·sd/√g ≥ level over the g = 32 groups of the
level's 128 trials, α_k = ``level_alpha(k)``. For a controller whose groups' worsts have
standard deviation σ, the mean of 32 groups must then clear the level by t·σ/√32: a
controller whose true mean lies that far above the level passes a try about half the time.
The script scores each controller on ``--trials`` trials (groups of 4, the task's paired
swaps), takes its σ, and gives for tries 1, 5 and 25:

- the margin t·σ/√32 and the mean μ₅₀ = level + margin;
- the share of tries it would pass, estimated by drawing 32 of its groups with replacement
  (``--resamples`` times, ``--draw-seed``) and judging each draw as the rule judges;
- the chance that at least one of its first 25 and 100 tries passes, if every try were an
  independent draw of the same controller (a bound on what a champion that stays put gets).

The hand-written seeing rules (``seeing_rule.py``: the rule with its eyes ahead, the
side-eyed rule) run on the seeds from ``--seed``; a BEST.json runs on ``rig run``'s own
seeds from ``--seed`` (``sight_gain.trial_scores``), paired swaps unless it says otherwise. With
``--rules``, each BEST.json's mean is set against the side-eyed rule's, a Welch difference:
the rule's trials are not the champion's, so the comparison is unpaired.

Usage (from the repository root)::

    python reports/scripts/level_bar.py [--trials 512] [--seed 9300] [--resamples 4000] [--rules] [BEST.json ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import evolution.tasks  # first: the visual tasks register with it
from evolution.curriculum import LEVEL_TRIALS  # a new plan's level trials
from fresh_level import GROUP  # the worst-of group

LEVEL = evolution.tasks.get_task("triangle-not-square").level
TRIES = (1, 5, 25)
WITHIN = (25, 100)


def margin(sd: float, k: int, groups: int = LEVEL_TRIALS // GROUP) -> float:
    """t(1 − α_k; groups − 1)·sd/√groups: how far the mean of ``groups`` groups must clear the
    level for the bound to pass on the k-th try."""
    from evolution.champions import level_alpha
    from evolution.stats import t_upper
    return t_upper(level_alpha(k), groups - 1) * sd / math.sqrt(groups)


def pass_share(worsts, k: int, resamples: int, rng, level: float = LEVEL,
               groups: int = LEVEL_TRIALS // GROUP) -> float:
    """The share of ``resamples`` draws of ``groups`` of the ``worsts`` (with replacement) whose
    bound at try ``k`` (``evolution.champions.level_bound``) reaches ``level``."""
    import numpy as np

    from evolution.champions import level_bound
    w = np.asarray(worsts, float)
    draws = w[rng.integers(0, len(w), size=(resamples, groups))]
    return float(np.mean([level_bound(d, k)[0] >= level for d in draws]))


def bar(worsts, resamples: int = 4000, draw_seed: int = 1) -> dict:
    """For a controller's groups' worsts: its mean interval, σ, and per try k in ``TRIES`` the
    margin, μ₅₀ and the pass share; with the chance of a pass within 25 and 100 tries (each try
    k's share estimated as ``pass_share``, tries independent)."""
    import numpy as np

    from evolution.stats import mean_interval
    rng = np.random.default_rng(draw_seed)
    w = np.asarray(worsts, float)
    sd = float(w.std(ddof=1))
    tries = {k: {"margin": (m := margin(sd, k)), "mu50": LEVEL + m, "share": pass_share(w, k, resamples, rng)}
             for k in TRIES}
    # the shares at every try up to the last, from a thinner draw where not above (they fall slowly with k)
    shares = [tries[k]["share"] if k in tries else pass_share(w, k, max(resamples // 10, 200), rng)
              for k in range(1, WITHIN[-1] + 1)]
    miss = np.cumprod(1.0 - np.asarray(shares))
    within = {n: float(1.0 - miss[n - 1]) for n in WITHIN}
    return {"level": mean_interval(w), "sd": sd, "tries": tries, "within": within}


def rule_worsts(side_eyes: bool, trials: int, seed: int):
    """The seeing rule's (``side_eyes``: the side-eyed rule's) groups' worsts on ``trials`` paired trials."""
    from seeing_rule import run
    scores, _ = run(True, range(seed, seed + trials), side_eyes=side_eyes)
    return scores.reshape(-1, GROUP).min(axis=1)


def best_worsts(path: Path, trials: int, seed: int):
    """A BEST.json's groups' worsts on ``trials`` new trials (``rig run``'s seeds from ``seed``)."""
    import numpy as np

    from sight_gain import trial_scores
    scores = np.asarray(trial_scores(path, trials, seed), float)
    return scores.reshape(-1, GROUP).min(axis=1)


def line(name: str, b: dict) -> str:
    lv = b["level"]
    cells = "; ".join(f"try {k}: +{t['margin']:.1f} (μ50 {t['mu50']:.1f}), passes {100 * t['share']:.0f} %"
                      for k, t in b["tries"].items())
    return (f"{name}: {lv.mean:.1f} [{lv.lo:.1f}, {lv.hi:.1f}] over {lv.n} groups, sd {b['sd']:.1f}; {cells}; "
            f"a pass within 25 tries {100 * b['within'][25]:.0f} %, within 100 {100 * b['within'][100]:.0f} %")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("best", nargs="*", type=Path, help="BEST.json files to judge")
    ap.add_argument("--trials", type=int, default=512)
    ap.add_argument("--seed", type=int, default=9300)
    ap.add_argument("--resamples", type=int, default=4000)
    ap.add_argument("--draw-seed", type=int, default=1, help="the resampling's generator seed")
    ap.add_argument("--rules", action="store_true", help="the two hand-written seeing rules too")
    a = ap.parse_args(argv)
    if a.trials % GROUP or a.trials < 2 * GROUP:
        ap.error(f"--trials must be a multiple of {GROUP}, at least {2 * GROUP}")
    if a.resamples < 100:
        ap.error("--resamples must be at least 100")
    if not a.best and not a.rules:
        ap.error("give BEST.json files, --rules, or both")
    for p in a.best:
        if not p.is_file():
            ap.error(f"{p}: no such file")
    from evolution.stats import welch_difference
    side_level = None
    if a.rules:
        for name, side in (("the rule with its eyes ahead", False), ("the side-eyed rule", True)):
            b = bar(rule_worsts(side, a.trials, a.seed), a.resamples, a.draw_seed)
            print(line(name, b), flush=True)
            side_level = b["level"] if side else side_level
    for p in a.best:
        b = bar(best_worsts(p, a.trials, a.seed), a.resamples, a.draw_seed)
        extra = ""
        if side_level is not None:   # the rule's trials are not the champion's: unpaired
            d = welch_difference(b["level"], side_level)
            extra = f"; minus the side-eyed rule {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] (Welch, unpaired)"
        print(line(str(p), b) + extra, flush=True)


if __name__ == "__main__":
    import sys
    sys.path.insert(0, str(Path(__file__).parent))
    main()
