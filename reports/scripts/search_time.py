"""Where a triangle-not-square robot loses its time: finding the triangle, or driving to it.

For each new trial, two times in steps (0.1 s): when the robot first faces the triangle (its way
of travel, the heading or, for a robot that drives in reverse, the heading turned half round,
within ``FACING`` of the bearing to the triangle's front point, the point the score measures
progress to) and when it first reaches it (its centre within ``REACH``, 0.3 m, of that point,
as ``visual_tasks.first_shape`` counts a shape reached). A trial that never faces or never
reaches the triangle counts as ``steps + 1`` (after its end), and is counted apart. The
score sums progress step by step and a fitness is the worst of four trials, so a robot's slow
trials, the upper tail of its reach times, are what cost it the level.

The champions (``rig run BEST.json --trials N --seed S --record``, as ``shape_choice.py`` runs
them) are compared with ``seeing_rule.py``'s two hand-written vision-only rules (the rule with
its eyes ahead, and the side-eyed rule) on trials of their own seeds, so unpaired: for each, the
median and 90th percentile of the reach times and the median facing time, with percentile-
bootstrap 95 % intervals, and against the front rule the difference of the medians (bootstrap
95 %) and the Mann–Whitney p (``evolution.stats.rank_test``). For each champion, too, how it
used its wheels before it first faced the triangle (``search_wheels``): the rules search by
spinning on the spot at the full rate, both wheels full and opposite (14° a step), which no
other use of the five rates turns as fast.

Usage (from the repository root)::

    python reports/scripts/search_time.py [--trials 64] [--seed 11] [--rule-seed 9100] [--pivot] [--pairs] BEST.json [...]

With ``--pairs`` the champions are read as pairs ``A1 B1 A2 B2 ...`` (the same seed of two arms,
B the arm under test) and, after their lines, ``paired_search`` sets B against A over the pairs:
the share of the search spent on the spot, the median facing and reach steps and the reach's
90th percentile, each as the mean B − A with its bootstrap 95 % interval, the number of pairs
where B's is the higher, and the exact sign-flip p (``evolution.stats``).

Beside the times, how well each stays at the triangle once there (``holding``: the score's
progress a step after the first reach), and with ``--pivot`` the side-eyed rule turning about
its inner wheel, as the champions search (``seeing_rule.turning``): it separates what a slower
turn costs in finding the triangle from what it costs once there.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

FACING = math.radians(20.0)


def times(poses, scene, reverse: bool = False, steps: int | None = None) -> tuple[int, int]:
    """(first step facing the triangle, first step at it) of one trial's poses (T + 1, 3), each
    ``steps + 1`` (by default T + 1) where it never happens; ``reverse``: the robot drives
    backwards, so it faces its way of travel with its back."""
    import evolution.tasks  # noqa: F401  (before visual_tasks, which registers with it)
    from evolution.visual_tasks import REACH, _front

    p = np.asarray(poses, float)
    end = len(p) if steps is None else steps + 1
    goal = _front(scene, "triangle")
    at = np.flatnonzero(np.hypot(*(p[:, :2] - goal).T) < REACH)
    bearing = np.arctan2(goal[1] - p[:, 1], goal[0] - p[:, 0])
    way = p[:, 2] + (math.pi if reverse else 0.0)
    off = np.abs((bearing - way + math.pi) % (2 * math.pi) - math.pi)
    face = np.flatnonzero(off < FACING)
    return (int(face[0]) if face.size else end), (int(at[0]) if at.size else end)


def holding(poses, scene, reach) -> float:
    """The score's progress a step (``evolution.tasks.progress_steps``: 1 − d/d(0), clipped to [0, 1],
    d the centre's distance from the triangle's front point) over the steps after each trial
    first reached the triangle (``reach``, from ``times``), trials that never did left out:
    how well a robot stays at the triangle once there. poses (trials, T + 1, 3)."""
    from evolution.tasks import progress_steps  # before visual_tasks, which registers with it
    from evolution.visual_tasks import _front

    p = np.asarray(poses, float)
    prog = progress_steps(p, _front(scene, "triangle"))
    # step t of prog is the pose after step t + 1; a robot at it from pose r on scores from prog[r - 1]
    after = [prog[i, max(int(r) - 1, 0):] for i, r in enumerate(reach) if r < p.shape[1]]
    total = sum(len(a) for a in after)
    return float(sum(a.sum() for a in after) / total) if total else float("nan")


def holding_interval(poses, scene, reach, rounds: int = 4000, seed: int = 0) -> tuple[float, float, float]:
    """(``holding``, percentile-bootstrap 95 % interval), the trials that reached the triangle
    resampled with replacement (each keeps its own steps after its reach)."""
    p = np.asarray(poses, float)
    reach = np.asarray(reach)
    hit = np.flatnonzero(reach < p.shape[1])
    value = holding(p, scene, reach)
    if hit.size < 2:
        return value, float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    draws = [holding(p[k], scene, reach[k]) for k in (hit[rng.integers(0, hit.size, hit.size)] for _ in range(rounds))]
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return value, float(lo), float(hi)


def median_interval(xs, rounds: int = 4000, seed: int = 0) -> tuple[float, float, float]:
    """(median, percentile-bootstrap 95 % interval) of ``xs``."""
    return quantile_interval(xs, 0.5, rounds, seed)


def quantile_interval(xs, q: float, rounds: int = 4000, seed: int = 0) -> tuple[float, float, float]:
    """(the ``q`` quantile, percentile-bootstrap 95 % interval) of ``xs``."""
    x = np.asarray(list(xs), float)
    rng = np.random.default_rng(seed)
    qs = np.quantile(x[rng.integers(0, len(x), size=(rounds, len(x)))], q, axis=1)
    lo, hi = np.quantile(qs, [0.025, 0.975])
    return float(np.quantile(x, q)), float(lo), float(hi)


def median_difference(a, b, rounds: int = 4000, seed: int = 0) -> tuple[float, float, float]:
    """(median of ``a`` − median of ``b``, percentile-bootstrap 95 % interval), unpaired."""
    a, b = np.asarray(list(a), float), np.asarray(list(b), float)
    rng = np.random.default_rng(seed)
    d = (np.median(a[rng.integers(0, len(a), size=(rounds, len(a)))], axis=1)
         - np.median(b[rng.integers(0, len(b), size=(rounds, len(b)))], axis=1))
    lo, hi = np.quantile(d, [0.025, 0.975])
    return float(np.median(a) - np.median(b)), float(lo), float(hi)


KINDS = ("on the spot", "one wheel", "arc", "straight", "still")


def wheel_kind(rates) -> str:
    """How a pair of wheel rates (the five, ``rig.interface.quantise_motors``) moves the robot:
    "on the spot" (equal and opposite: the fastest turn), "one wheel" (one stopped: a pivot
    about it, half that rate), "arc" (both turning one way, unequal), "straight" or "still"."""
    left, right = float(rates[0]), float(rates[1])
    if left == right:
        return "still" if left == 0 else "straight"
    if left == -right:
        return "on the spot"
    return "one wheel" if left == 0 or right == 0 else "arc"


def search_wheels(episodes, facing) -> dict:
    """The share of the steps before each trial first faced the triangle (``facing``, per
    episode) spent in each ``KINDS`` of wheel use."""
    from rig.interface import quantise_motors

    counts = dict.fromkeys(KINDS, 0)
    for e, f in zip(episodes, facing):
        for pair in quantise_motors(np.asarray(e.motors, float)[:int(f)]):
            counts[wheel_kind(pair)] += 1
    total = sum(counts.values())
    return {k: (v / total if total else float("nan")) for k, v in counts.items()}


def rule_times(side_eyes: bool, trials: int = 64, seed: int = 9100, steps: int = 300,
               pivot: bool = False) -> tuple[np.ndarray, tuple[float, float, float]]:
    """(trials, 2) facing and reach steps of a ``seeing_rule.py`` rule on seeds seed .. seed + trials − 1
    (``pivot``: turning about the inner wheel, ``seeing_rule.turning``), and its ``holding_interval``."""
    from seeing_rule import trajectories

    task, poses = trajectories(True, range(seed, seed + trials), steps, side_eyes=side_eyes, pivot=pivot)
    t = np.array([times(p, task.scene, steps=steps) for p in poses])
    return t, holding_interval(poses, task.scene, t[:, 1])


def champion_times(genotype: Path, trials: int = 64, seed: int = 11) -> tuple[np.ndarray, float, dict, tuple]:
    """(trials, 2) facing and reach steps of a champion on new trials, the share of its
    distance covered in reverse (``travel.reverse_share``), which says which way it faces,
    how it used its wheels while it searched (``search_wheels``), and its ``holding_interval``."""
    from shape_choice import recorded_trials
    from travel import reverse_share

    from evolution.tasks import get_task
    scene = get_task("triangle-not-square").scene
    eps = recorded_trials(genotype, trials, seed)
    back, total = np.sum([reverse_share(e.poses) for e in eps], axis=0)
    share = back / total if total > 0 else 0.0
    steps = len(eps[0].poses) - 1
    t = np.array([times(e.poses, scene, share > 0.5, steps) for e in eps])
    return t, float(share), search_wheels(eps, t[:, 0]), holding_interval(np.stack([e.poses for e in eps]), scene, t[:, 1])


PAIRED = ("on the spot", "first facing", "at the triangle", "90th percentile")
"""``paired_search``'s measures: the percentage of the steps before first facing the triangle
spent spinning on the spot, the median first facing step, the median and 90th-percentile reach step."""


def summary(t: np.ndarray, wheels: dict) -> dict:
    """One champion's ``PAIRED`` measures from its ``champion_times``."""
    return {"on the spot": 100.0 * wheels["on the spot"], "first facing": float(np.median(t[:, 0])),
            "at the triangle": float(np.median(t[:, 1])), "90th percentile": float(np.quantile(t[:, 1], 0.9))}


def paired_search(a: list[dict], b: list[dict]) -> dict:
    """For each ``PAIRED`` measure over pairs of ``summary``s (``a[i]`` and ``b[i]`` the same
    seed): the differences b − a, their mean with its bootstrap 95 % interval, how many are
    above zero, and the sign-flip test's two-sided p."""
    from evolution.stats import bootstrap_interval, paired_permutation_test

    if len(a) != len(b) or not a:
        raise ValueError("paired_search needs as many B champions as A champions, at least one")
    out = {}
    for k in PAIRED:
        x, y = [s[k] for s in a], [s[k] for s in b]
        d = np.subtract(y, x)
        ci = bootstrap_interval(d)
        out[k] = {"differences": d.tolist(), "mean": ci.mean, "lo": ci.lo, "hi": ci.hi,
                  "higher": int((d > 0).sum()), "p": paired_permutation_test(y, x)}
    return out


def paired_lines(res: dict, n: int) -> list[str]:
    unit = {"on the spot": "percentage points"}
    return [f"over the {n} pairs, B − A, {k}: {r['mean']:+.1f} {unit.get(k, 'steps')} [{r['lo']:+.1f}, {r['hi']:+.1f}] "
            f"(bootstrap), higher in {r['higher']} of {n}, sign-flip p = {r['p']:.3f}; pair by pair "
            + " ".join(f"{x:+.0f}" for x in r["differences"]) for k, r in res.items()]


def line(name: str, t: np.ndarray, steps: int = 300) -> str:
    face, reach = t[:, 0], t[:, 1]
    m, q, f = median_interval(reach), quantile_interval(reach, 0.9), median_interval(face)
    never = int((reach > steps).sum())
    return (f"{name}: at the triangle by step {m[0]:.0f} [{m[1]:.0f}, {m[2]:.0f}] (median), "
            f"{q[0]:.0f} [{q[1]:.0f}, {q[2]:.0f}] (90th percentile), facing it first at {f[0]:.0f} "
            f"[{f[1]:.0f}, {f[2]:.0f}] (median); never at it in {never} of {len(t)}")


def hold_text(hold: tuple[float, float, float]) -> str:
    return f"; once there, progress {hold[0]:.2f} [{hold[1]:.2f}, {hold[2]:.2f}] a step"


def p_text(p: float, rounds: int = 20000) -> str:
    """A permutation p-value as printed: ``< 1/rounds`` where no permutation reached the observed one."""
    return f"< {1 / rounds:.1g}" if p <= 0 else f"= {p:.3g}"


def main(argv=None) -> None:
    from evolution.stats import rank_test

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=64)
    ap.add_argument("--seed", type=int, default=11, help="the champions' trials (rig run --seed)")
    ap.add_argument("--rule-seed", type=int, default=9100, help="the rules' first trial seed")
    ap.add_argument("--pivot", action="store_true",
                    help="the side-eyed rule turning about the inner wheel too (seeing_rule.py --pivot)")
    ap.add_argument("--pairs", action="store_true",
                    help="read the genotypes as pairs A1 B1 A2 B2 ... and set each B against its A (paired_search)")
    ap.add_argument("genotypes", nargs="*", type=Path)
    a = ap.parse_args(argv)
    if a.pairs and (not a.genotypes or len(a.genotypes) % 2):
        ap.error(f"--pairs needs an even number of genotypes, A1 B1 A2 B2 ... (given {len(a.genotypes)})")
    missing = [str(g) for g in a.genotypes if not g.is_file()]
    if missing:   # before the rules' trials are run, not after
        ap.error(f"no such genotype file: {', '.join(missing)}")
    front, hold = rule_times(False, a.trials, a.rule_seed)
    print(line("the rule, eyes ahead", front) + hold_text(hold))
    for pivot in (False, True) if a.pivot else (False,):
        side, hold = rule_times(True, a.trials, a.rule_seed, pivot=pivot)
        print(line("the side-eyed rule" + (", pivoting" if pivot else ""), side) + hold_text(hold))
    summaries = []
    for g in a.genotypes:
        t, share, wheels, hold = champion_times(g, a.trials, a.seed)
        summaries.append(summary(t, wheels))
        d = median_difference(t[:, 1], front[:, 1])
        print(line(f"{g} ({100 * share:.0f} % in reverse)", t) + hold_text(hold))
        print("  its wheels before it first faced the triangle: "
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in wheels.items()))
        print(f"  reach against the rule with eyes ahead: {d[0]:+.0f} steps [{d[1]:+.0f}, {d[2]:+.0f}] (median, "
              f"bootstrap 95 %), Mann-Whitney p {p_text(rank_test(t[:, 1], front[:, 1]))}")
    if a.pairs:
        print("\n".join(paired_lines(paired_search(summaries[0::2], summaries[1::2]), len(summaries) // 2)))


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    main()
