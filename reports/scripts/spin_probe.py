"""What the spin on the spot would be worth to an evolved triangle-not-square champion: the
champion run again on the same trials with its pivots made spins.

The hypothesis it tests (reports/curriculum, "The 200-step shaping from generation 1000"): a
seed reaches the shape level when its lineage finds the spin on the spot. Every confirmed
60-robot champion spins in about half its search, where the others pivot, one wheel stopped
and the other full, turning half as fast. Whether the spin is the cause or goes with it, a
champion that pivots can be asked directly: what does it score when, everything else its
own, each of its pivots is a spin?

A pivot here is a step whose quantised wheel rates (``rig.interface.quantise_motors``) are one
wheel stopped and the other at the full rate; made a spin, the stopped wheel turns at the full
rate the other way, so the robot turns the same way, on the spot, twice as fast (14° a step
against 7°). Nothing else is changed: the network, its noise, the touch and the eyes are the
champion's, and every other step's motors are its own. Two probes (``motor_hook`` of
``evolution.episode.run_batch``, which sees the poses, as only an analysis may):

- ``search``: only before the trial's robot first faces the triangle (its way of travel within
  ``search_time.FACING`` of the bearing to the triangle's front point, as ``search_time.py``
  times it): the search made a spin, the approach and the stop left as they are;
- ``always``: every pivot of the trial, the stop and the holding at the triangle too.

Each is set against the champion unchanged on the same trials (``rig run``'s seeds from
``--seed``, the task's paired swaps, the same noise), so the differences pair: on the level's
scale, the worst of each group of 4 trials, per group (Student-t 95 % and the exact sign-flip
p over the groups), with how many steps the probe changed and the median first facing step.
The unchanged champion's trials are ``rig run``'s own (``rig.commands.run.trial_specs``), so its
figures are ``level_bar.py``'s for the same ``--trials`` and ``--seed``. Over the champions: the
mean of their differences with a bootstrap 95 % interval, how many are higher, and the
sign-flip p over the champions.

Usage (from the repository root)::

    python reports/scripts/spin_probe.py [--trials 512] [--seed 9300] BEST.json [...]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

PROBES = ("search", "always")
GROUP = 4


def pivots_to_spins(motors: np.ndarray, where: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(motor signals, which rows were changed): each row of ``motors`` (n, 2) that quantises to a
    pivot (one wheel stopped, the other at the full rate), and is in ``where`` (n, bool; all rows
    by default), with the stopped wheel set to the full rate opposite to the other's."""
    from rig.interface import quantise_motors

    m = np.array(motors, dtype=float)
    q = quantise_motors(m)
    ok = np.ones(len(m), bool) if where is None else np.asarray(where, bool)
    changed = np.zeros(len(m), bool)
    for stopped, other in ((0, 1), (1, 0)):
        rows = ok & (q[:, stopped] == 0) & (np.abs(q[:, other]) == 1.0)
        m[rows, stopped] = -q[rows, other]
        changed |= rows
    return m, changed


def facing(poses: np.ndarray, goal, reverse: bool) -> np.ndarray:
    """(n,) bool: each pose's way of travel (its heading, turned half round for a robot that drives
    in reverse) lies within ``search_time.FACING`` of the bearing to ``goal``."""
    from search_time import FACING

    p = np.asarray(poses, float)
    bearing = np.arctan2(goal[1] - p[:, 1], goal[0] - p[:, 0])
    way = p[:, 2] + (math.pi if reverse else 0.0)
    return np.abs((bearing - way + math.pi) % (2 * math.pi) - math.pi) < FACING


class SpinHook:
    """``run_batch``'s ``motor_hook`` for one probe: pivots made spins, before each robot first
    faces ``goal`` (``search``) or at every step (``always``); ``changed`` counts the steps it
    changed, ``steps`` those it saw."""

    def __init__(self, probe: str, goal, reverse: bool = False):
        if probe not in PROBES:
            raise ValueError(f"probe must be one of {PROBES}, not {probe!r}")
        self.probe, self.goal, self.reverse = probe, np.asarray(goal, float), reverse
        self.faced: np.ndarray | None = None
        self.changed = 0
        self.steps = 0

    def __call__(self, t: int, motors: np.ndarray, poses: np.ndarray) -> np.ndarray:
        if self.faced is None or t == 0:
            self.faced = np.zeros(len(motors), bool)
        self.faced |= facing(poses, self.goal, self.reverse)
        where = ~self.faced if self.probe == "search" else None
        out, changed = pivots_to_spins(motors, where)
        self.changed += int(changed.sum())
        self.steps += len(motors)
        return out


def setting(genotype: Path):
    """(genotype, experiment, robot, network, scene, task, backend options) as ``rig run`` scores it
    (the file's own setting, no flags)."""
    from evolution.genotype import load_genotype

    from rig.commands.run import _resolve

    g = load_genotype(genotype)
    info = json.loads(genotype.read_text(encoding="utf-8")).get("info")
    cfg = info.get("config") if isinstance(info, dict) and isinstance(info.get("config"), dict) else None
    exp, robot, network, scene, task, options, _ = _resolve(
        cfg, None, {"fitness": None, "task": None, "steps": None, "scene": None, "paired_swaps": None})
    if task is None or not task.name.startswith("triangle-not-square"):
        raise ValueError(f"{genotype}: not a triangle-not-square genotype (its setting: {exp.task or exp.fitness})")
    return g, exp, robot, network, scene, task, options


def trials(genotype: Path, n: int, seed: int, hook=None) -> tuple[np.ndarray, list]:
    """(trial scores (n,), recorded episodes) of ``genotype`` on ``rig run``'s trials
    (``--trials n --seed seed``), its motors passed through ``hook`` where one is given."""
    from evolution.episode import run_batch
    from sim import SimParams, SimRig

    from rig.commands.run import trial_specs

    g, exp, robot, network, scene, task, options = setting(genotype)
    rig = SimRig(n, SimParams(robot=robot, wall_response=exp.wall_response, pose_grid=exp.pose_grid), **options)
    try:
        res = run_batch(rig, scene, [g], trial_specs(exp, task, n, seed), steps=exp.steps, fitness=exp.fitness,
                        robot=robot, network=network, record=True, task=task, link_cost=exp.link_cost,
                        distance_point=exp.distance_point, motor_hook=hook)
    finally:
        rig.close()
    return res.scores, res.episodes


def probe(genotype: Path, n: int = 512, seed: int = 9300) -> dict:
    """The champion unchanged and under each of ``PROBES``, on the same trials: per arm the level's
    scale (the worst of each 4, averaged: ``mean_interval``), the median first facing step and the
    share of steps changed; per probe the paired difference over the groups and its sign-flip p."""
    from search_time import times
    from travel import reverse_share

    from evolution.stats import mean_interval, paired_permutation_test
    from evolution.visual_tasks import _front, first_shape

    if n % GROUP or n < 2 * GROUP:
        raise ValueError(f"trials must be a multiple of {GROUP}, at least {2 * GROUP}")
    scene = setting(genotype)[4]
    goal = _front(scene, "triangle")
    base, eps = trials(genotype, n, seed)
    back, total = np.sum([reverse_share(e.poses) for e in eps], axis=0)
    reverse = bool(total > 0 and back / total > 0.5)

    def arm(scores, episodes, changed=0.0):
        t = np.array([times(e.poses, scene, reverse, len(e.poses) - 1) for e in episodes])
        w = scores.reshape(-1, GROUP).min(axis=1)
        return {"worsts": w, "level": mean_interval(w), "first facing": float(np.median(t[:, 0])),
                "reach": float(np.median(t[:, 1])), "reach90": float(np.quantile(t[:, 1], 0.9)),
                "triangle": sum(first_shape(e.poses, scene) == "triangle" for e in episodes), "changed": changed}

    out = {"reverse": reverse, "unchanged": arm(base, eps)}
    for name in PROBES:
        hook = SpinHook(name, goal, reverse)
        scores, episodes = trials(genotype, n, seed, hook)
        a = arm(scores, episodes, hook.changed / max(hook.steps, 1))
        d = a["worsts"] - out["unchanged"]["worsts"]
        a["difference"] = mean_interval(d)
        a["p"] = paired_permutation_test(a["worsts"], out["unchanged"]["worsts"])
        out[name] = a
    return out


def _steps(a: dict, n: int) -> str:
    return (f"first facing at step {a['first facing']:.0f}, at the triangle by {a['reach']:.0f} (medians) and by "
            f"{a['reach90']:.0f} (90th percentile); to the triangle first in {a['triangle']} of {n}")


def lines(name: str, res: dict, level: float) -> list[str]:
    from search_time import p_text

    u = res["unchanged"]
    n = GROUP * len(u["worsts"])
    out = [f"{name}{' (drives in reverse)' if res['reverse'] else ''}: unchanged {u['level'].mean:.1f} "
           f"[{u['level'].lo:.1f}, {u['level'].hi:.1f}] on the level's scale ({level:g}); {_steps(u, n)}"]
    for k in PROBES:
        a = res[k]
        d = a["difference"]
        out.append(f"  pivots made spins, {k}: {a['level'].mean:.1f} [{a['level'].lo:.1f}, {a['level'].hi:.1f}]; "
                   f"against unchanged {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] a group (Student t, {d.n} groups), "
                   f"sign-flip p {p_text(a['p'])}; {_steps(a, n)}; {100 * a['changed']:.1f} % of steps changed")
    return out


def over(results: list[dict], level: float) -> list[str]:
    """The lines over the champions: per probe, the mean difference on the level's scale with a
    bootstrap 95 % interval, how many are higher, the sign-flip p, and how many reach the level."""
    from evolution.stats import bootstrap_interval, paired_permutation_test

    n = len(results)
    base = [r["unchanged"]["level"].mean for r in results]
    out = [f"over the {n} champions, unchanged: {sum(b >= level for b in base)} of {n} at or above {level:g}"]
    for k in PROBES:
        x = [r[k]["level"].mean for r in results]
        ci = bootstrap_interval(np.subtract(x, base)) if n > 1 else None
        spread = f" [{ci.lo:+.1f}, {ci.hi:+.1f}] (bootstrap)" if ci else ""
        out.append(f"  {k}: {np.mean(np.subtract(x, base)):+.1f}{spread} on the level's scale, higher in "
                   f"{sum(a > b for a, b in zip(x, base))} of {n}, sign-flip p = {paired_permutation_test(x, base):.3f}; "
                   f"{sum(a >= level for a in x)} of {n} at or above {level:g}")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=512)
    ap.add_argument("--seed", type=int, default=9300, help="rig run's --seed for the trials")
    ap.add_argument("genotypes", nargs="+", type=Path)
    a = ap.parse_args(argv)
    if a.trials % GROUP or a.trials < 2 * GROUP:
        ap.error(f"--trials must be a multiple of {GROUP}, at least {2 * GROUP} (given {a.trials})")
    missing = [str(g) for g in a.genotypes if not g.is_file()]
    if missing:
        ap.error(f"no such genotype file: {', '.join(missing)}")
    import evolution.tasks
    from evolution.config import ConfigError
    from evolution.genotype import GenotypeError

    level = evolution.tasks.get_task("triangle-not-square").level
    results = []
    for g in a.genotypes:
        try:
            r = probe(g, a.trials, a.seed)
        except (ValueError, ConfigError, GenotypeError) as e:
            sys.exit(f"spin_probe.py: {e}")
        results.append(r)
        print("\n".join(lines(str(g), r, level)), flush=True)
    print("\n".join(over(results, level)))


if __name__ == "__main__":
    main()
