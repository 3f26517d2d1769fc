"""How often a challenge unseats a better best: two BEST.json files, the run's best (the
incumbent) and a challenger, scored on the same new trials, and the share of challenges the
challenger would win under a run's challenge rule (``evolution.champions.challenge``).

A challenge is decided on the level's scale (``fresh_fitness``: the mean over groups of 4
trials of each group's worst) on common trials. Under ``challenge_trials = 0`` (plans made
before 2026-12-24) it is one round of ``2 × reevaluate_trials`` trials (16: 4 groups); under
``challenge_trials = 64`` (a plan made now) a challenger that wins that round is scored with
the best on 48 more, and the challenge is decided on all 64 (16 groups). The script scores
both files on ``--trials`` trials (``rig run``'s seeds from ``--seed``: the same starts for
both), then draws groups with replacement, the same groups for both (``--resamples`` draws,
``--draw-seed``), and judges each draw as the rule does. It prints, per pair, the paired
difference of the group worsts (challenger − incumbent, mean and 95 % t interval over the
groups) and the share of draws the challenger wins under each rule. A share is the chance of
one challenge; a best challenged many times is lost far more often.

Usage (from the repository root)::

    python reports/scripts/challenge_odds.py [--trials 512] [--seed 9300] INCUMBENT.json CHALLENGER.json [...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fresh_level import GROUP  # the worst-of group


def win_share(incumbent, challenger, first: int, total: int, resamples: int, rng) -> float:
    """The share of challenges the challenger wins: each draws ``total`` groups with replacement
    (the same for both), the first ``first`` of them a first round; a challenger ahead on the
    first round is judged on all ``total`` (``total == first``: one round)."""
    a = np.asarray(incumbent, float)
    b = np.asarray(challenger, float)
    if a.shape != b.shape or a.ndim != 1 or len(a) < 2:
        raise ValueError("incumbent and challenger need the same groups, at least 2")
    if not 0 < first <= total:
        raise ValueError(f"need 0 < first <= total, got {first}, {total}")
    idx = rng.integers(0, len(a), size=(resamples, total))
    ra, rb = a[idx], b[idx]
    won_first = rb[:, :first].mean(axis=1) > ra[:, :first].mean(axis=1)
    won_all = rb.mean(axis=1) > ra.mean(axis=1)
    return float(np.mean(won_first & won_all))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="+", type=Path, help="pairs: INCUMBENT.json CHALLENGER.json ...")
    p.add_argument("--trials", type=int, default=512)
    p.add_argument("--seed", type=int, default=9300)
    p.add_argument("--resamples", type=int, default=20000)
    p.add_argument("--draw-seed", type=int, default=1)
    a = p.parse_args(argv)
    if len(a.files) % 2:
        p.error("give the files in pairs: INCUMBENT.json CHALLENGER.json")
    if a.trials < 2 * GROUP or a.trials % GROUP:
        p.error(f"--trials must be a multiple of {GROUP}, at least {2 * GROUP}")
    if a.resamples < 100:
        p.error("--resamples must be at least 100")
    for f in a.files:
        if not f.is_file():
            p.error(f"{f}: no such file")
    from evolution.stats import mean_interval
    from level_bar import best_worsts

    rng = np.random.default_rng(a.draw_seed)
    for inc, cha in zip(a.files[::2], a.files[1::2]):
        wi, wc = best_worsts(inc, a.trials, a.seed), best_worsts(cha, a.trials, a.seed)
        d = mean_interval(list(wc - wi))
        one = win_share(wi, wc, 4, 4, a.resamples, rng)
        two = win_share(wi, wc, 4, 16, a.resamples, rng)
        print(f"{inc} ({wi.mean():.1f}) against {cha} ({wc.mean():.1f}), {len(wi)} common groups: "
              f"challenger - incumbent {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}]; the challenger wins "
              f"{100 * one:.1f} % of challenges on 16 trials (challenge_trials 0), "
              f"{100 * two:.1f} % on 16 then 64 (challenge_trials 64)")


if __name__ == "__main__":
    main()
