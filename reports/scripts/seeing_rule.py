"""Can sight alone solve triangle-not-square with the robot's own receptors? A hand-written,
vision-only rule (it reads the receptors and nothing else: no pose), run on the sim with the
task's own starts, swaps and noise, with receptors tilted off the horizontal.

The rule's eyes are ones the genotype can grow (format 3, ``--receptor-elevation``): four
receptors of one acceptance angle, 11.25° (the narrowest), at ±11.25° azimuth (the
directions nearest the heading), one of each side tilted 5.625° down (D, their mean) and one
5.625° up (U, their mean): α field 0, direction fields 7 and 8, elevation fields 6 and 10.
Spin on the spot until D sees a shape; a shape whose D − U exceeds 0.10 is the triangle
(its wide base below, its apex above: ``shape_signal.py``), and the robot drives at it,
steering by the two lower receptors' difference with the five wheel rates; any other shape is
the square, and the robot spins past it for a second. It keeps driving while either lower
receptor still sees the shape. Its numbers were chosen on the trials of seeds 9000–9063 (a
grid of 108 with receptors at ±5° and 0°, then 54 eye layouts the genotype can grow); the
figures it reports are on other seeds. Beside it, the same rule and eyes with the triangle
test left out (every shape taken for the triangle): the approach without discrimination, the
score's intermediate step. With level receptors the test could not work at all (D and U
would be the same two receptors): ``shape_signal.py`` shows why a level receptor's reading
cannot settle which shape it sees.

``--short-way`` is a bound, not a vision-only rule: the robot spins towards the side the
triangle lies on, as seen from its pose (the sign of the triangle's bearing from its heading,
each step), instead of always to the left. That is the most that eyes to the sides could
tell it, so what the rule scores with it bounds what such eyes could add to this rule.

``--side-eyes`` is the vision-only rule with eyes to the sides that comes to that bound: six
receptors of 11.25° (the most the genotype allows), a pair ahead at ±11.25° tilted 5.625° down
to steer by, and a pair on each side at ±56.25°, one tilted 5.625° down and one up (format 3's
direction fields 10 and 5, elevation fields 6 and 10). While it spins, a side pair whose lower
receptor sees a shape reading 0.10 more than its upper one has seen the triangle: the robot
turns towards that side, and it drives at a shape ahead only once a side pair has named the
triangle. The side azimuth and tilt were chosen on seeds 9000–9063 (6 layouts: ±33.75°,
±56.25° and ±78.75°, tilted 5.625° or 11.25°); the rule's other numbers are the front rule's.

Usage (from the repository root)::

    python reports/scripts/seeing_rule.py [--trials 64] [--seed 9100] [--steps 300] [--independent]
                                          [--short-way | --side-eyes] [--pivot]

``--pivot`` makes the rule (either rule) turn as the evolved champions search: about the inner
wheel, stopped, the outer one at the rule's rate, half the turn a step of the spin on the spot
(``turning``); everything else is the rule's. It is set against the same rule spinning, on the
same trials (starts, swaps and noise seeds), a paired difference: what the pivot costs a
rule that sees as well as it can, where the evolved champions pivot and first face the
triangle 3 to 6 times later than the rules (``search_time.py``).
"""

from __future__ import annotations

import argparse
import math

AZIMUTH, TILT, ALPHA = 11.25, 5.625, 11.25   # degrees: the genotype's fields 8 (and 7), 6 and 10, 0
TAU, SEEN, TURN_GAP, SPIN, SKIP = 0.10, 0.22, 0.12, 1.0, 10
GENOTYPE_OPTICS = ("0000" + "011" + "1000" "0111" "1000" "0111" "0000" "0000"
                   + "0110" "0110" "1010" "1010" "1000" "1000")
"""The same eyes as a format-3 optics chromosome: α field 0, count field 3 (four receptors),
directions 8, 7, 8, 7 (+11.25°, −11.25°), elevations 6, 6, 10, 10 (−5.625°, +5.625°)."""


SIDE_AZIMUTH = 56.25                       # degrees: the genotype's direction fields 10 (and 5)
SIDE_GENOTYPE_OPTICS = ("0000" + "101" + "1000" "0111" "1010" "1010" "0101" "0101"
                        + "0110" "0110" "0110" "1010" "0110" "1010")
"""The side-eyed rule's eyes as a format-3 optics chromosome: α field 0, count field 5 (six
receptors), directions 8, 7 (±11.25°), 10, 10 (+56.25°), 5, 5 (−56.25°), elevations 6, 6
(both ahead −5.625°), 6, 10 and 6, 10 (each side's pair: −5.625°, +5.625°)."""


def optics(side_eyes: bool = False):
    """The rule's eyes (``GENOTYPE_OPTICS``), or with ``side_eyes`` the side-eyed rule's
    (``SIDE_GENOTYPE_OPTICS``)."""
    from rig.interface import Optics
    r = math.radians
    if side_eyes:
        az, side = r(AZIMUTH), r(SIDE_AZIMUTH)
        return Optics(r(ALPHA), (az, -az, side, side, -side, -side), 6,
                      tuple(r(e) for e in (-TILT, -TILT, -TILT, TILT, -TILT, TILT)))
    el = (r(-TILT), r(-TILT), r(TILT), r(TILT))
    return Optics(r(ALPHA), (r(AZIMUTH), r(-AZIMUTH), r(AZIMUTH), r(-AZIMUTH)), 4, el)


def turning(side, rate: float, pivot: bool = False):
    """Motor signals (n, 2) that turn each robot to its ``side`` (n: +1 left, -1 right) at
    ``rate``: on the spot (both wheels, opposite), or with ``pivot`` about the inner wheel,
    stopped (the outer wheel at ``rate``: half the turn a step, as the evolved champions
    search; ``search_time.py``)."""
    import numpy as np
    side = np.asarray(side, float)
    if pivot:
        return np.stack([np.where(side < 0, rate, 0.0), np.where(side > 0, rate, 0.0)], axis=1)
    return np.stack([-rate * side, rate * side], axis=1)


def rule(eyes, state: dict, discriminate: bool = True, turn=None, pivot: bool = False):
    """Motor signals (n, 2) from the four receptors' readings (n, 4: left and right below, left
    and right above) and a per-run ``state``; it spins to the left, or to the side ``turn``
    (n: +1 left, -1 right) names; with ``pivot`` it turns about the inner wheel instead
    (``turning``), searching and passing the square alike, for twice the steps past the square
    (the same angle at half the turn a step)."""
    import numpy as np
    L, R, U = eyes[:, 0], eyes[:, 1], (eyes[:, 2] + eyes[:, 3]) / 2
    D = (L + R) / 2
    n = len(D)
    on = state.setdefault("on_triangle", np.zeros(n, bool))
    away = state.setdefault("spinning_past", np.zeros(n, int))
    lost = state.setdefault("lost_for", np.zeros(n, int))
    seen = D > SEEN
    triangle = seen & (D - U > TAU) if discriminate else seen
    square = seen & ~triangle & ~on
    on |= triangle & (away == 0)
    away[:] = np.where(square & (away == 0), 2 * SKIP if pivot else SKIP, np.maximum(away - 1, 0))   # the same angle past it
    lost[:] = np.where(np.maximum(L, R) > TURN_GAP, 0, lost + 1)
    on &= lost < 10
    side = np.ones(n) if turn is None else np.where(np.asarray(turn) < 0, -1.0, 1.0)
    out = turning(side, SPIN, pivot)
    out[away > 0] = turning(side, 1.0, pivot)[away > 0]
    drive = np.tile([1.0, 1.0], (n, 1))
    drive[L - R > TURN_GAP] = (0.5, 1.0)
    drive[R - L > TURN_GAP] = (1.0, 0.5)
    drive[L - R > 3 * TURN_GAP] = (0.0, 1.0)
    drive[R - L > 3 * TURN_GAP] = (1.0, 0.0)
    out[on] = drive[on]
    return out


def side_rule(eyes, state: dict, discriminate: bool = True, pivot: bool = False):
    """Motor signals (n, 2) of the side-eyed rule from its six receptors' readings (n, 6: ahead
    left and right, then each side's lower and upper one, left side first): ``rule`` with the
    turn and the triangle test given by the side pairs (without ``discriminate``, every shape a
    side pair sees is taken for the triangle)."""
    import numpy as np
    n = len(eyes)
    L, R = eyes[:, 0], eyes[:, 1]
    named_left = (eyes[:, 2] > SEEN) & ((eyes[:, 2] - eyes[:, 3] > TAU) | (not discriminate))
    named_right = (eyes[:, 4] > SEEN) & ((eyes[:, 4] - eyes[:, 5] > TAU) | (not discriminate))
    side = state.setdefault("side", np.ones(n))
    named = state.setdefault("named", np.zeros(n, bool))
    searching = ~state.get("on_triangle", np.zeros(n, bool))
    side[:] = np.where(searching & named_left, 1.0, np.where(searching & named_right, -1.0, side))
    named |= named_left | named_right
    # the pair ahead has no upper receptors: its triangle test passes once a side pair has named the triangle
    D = (L + R) / 2
    U = np.where(named | (not discriminate), D - 1.0, D)
    return rule(np.stack([L, R, U, U], axis=1), state, True, side, pivot)


def bearing_side(poses, point):
    """+1 where ``point`` lies to the left of each pose's heading (poses (n, 3)), -1 to the right."""
    import numpy as np
    d = np.arctan2(point[1] - poses[:, 1], point[0] - poses[:, 0]) - poses[:, 2]
    return np.where(np.sin(d) < 0, -1.0, 1.0)


def run(discriminate: bool, seeds, steps: int = 300, paired: bool = True, short_way: bool = False,
        side_eyes: bool = False, pivot: bool = False):
    """(trial scores, first shape reached per trial) of the rule on triangle-not-square, one
    trial per seed, trial k of each four swapped as the task swaps it (k odd) and, ``paired``,
    paired as a run pairs it (``Task.trial_starts``); ``short_way``, spinning towards the
    triangle's side as the pose gives it (the bound in the module's docstring); ``side_eyes``,
    the side-eyed rule; ``pivot``, turning about the inner wheel (``turning``)."""
    import numpy as np

    from evolution.visual_tasks import first_shape

    task, poses = trajectories(discriminate, seeds, steps, paired, short_way, side_eyes, pivot)
    scene = task.scene
    scores = np.asarray(task.score(poses, np.zeros((len(poses), steps + 1, 0)), scene), float)
    return scores, [first_shape(p, scene) for p in poses]


def trajectories(discriminate: bool, seeds, steps: int = 300, paired: bool = True, short_way: bool = False,
                 side_eyes: bool = False, pivot: bool = False):
    """(the task, the poses (trials, steps + 1, 3)) of the rule's trials as ``run`` runs them."""
    import numpy as np

    import evolution.tasks  # noqa: F401  (the visual tasks register with it)
    from evolution.panel import ROBOT
    from evolution.tasks import get_task
    from evolution.visual_tasks import goal_points
    from sim import SimRig

    task = get_task("triangle-not-square")
    scene, seeds = task.scene, list(seeds)
    rig = SimRig(len(seeds))
    start, noise = task.trial_starts(seeds, scene, ROBOT, paired)
    obs = rig.reset(scene, optics(side_eyes), start, seed=noise)
    state: dict = {}
    traj = [rig.poses()]
    goal = goal_points(task, scene, seeds, 0.0)      # the triangle's front point, where the score measures progress to
    for _ in range(steps):
        turn = bearing_side(traj[-1], goal) if short_way else None
        obs = rig.step(side_rule(obs.eyes, state, discriminate, pivot) if side_eyes
                       else rule(obs.eyes, state, discriminate, turn, pivot))
        traj.append(rig.poses())
    rig.close()
    return task, np.stack(traj, axis=1)


def measure(discriminate: bool = True, trials: int = 64, seed: int = 9100, paired: bool = True,
            steps: int = 300, short_way: bool = False, side_eyes: bool = False, pivot: bool = False) -> dict:
    """The rule's fitness on the level's scale (worst of each 4, their mean, Student-t 95 %),
    the share of trials it went to the triangle first (Wilson 95 %) and the pose-aware scripted
    controller's median fitness on the same trials (``evolution.scripted``: what the level is
    0.7 of at 300 steps)."""
    import numpy as np

    from evolution.panel import run_policy, worst_of
    from evolution.scripted import scripted
    from evolution.stats import mean_interval, wilson_interval
    from evolution.tasks import get_task
    if trials % 4 or trials < 8:
        raise ValueError("trials must be a multiple of 4, at least 8")
    seeds = range(seed, seed + trials)
    scores, first = run(discriminate, seeds, steps, paired, short_way, side_eyes, pivot)
    k = first.count("triangle")
    task = get_task("triangle-not-square")
    best = float(np.median(worst_of(run_policy(task, scripted(task), seeds, steps, paired=paired), 4)))
    from shape_choice import losses
    worsts = scores.reshape(-1, 4).min(axis=1)
    return {"level": mean_interval(worsts), "worsts": worsts, "mean": float(scores.mean()),
            "triangle": (k, trials, wilson_interval(k, trials)), "square": first.count("square"), "scripted": best,
            "losses": losses(scores, first)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=64)
    ap.add_argument("--seed", type=int, default=9100)
    ap.add_argument("--steps", type=int, default=300, help="steps per trial (the task's runs: 300)")
    ap.add_argument("--independent", action="store_true", help="the swapped trials unpaired, as runs before pairing")
    ap.add_argument("--short-way", action="store_true",
                    help="spin towards the triangle's side as the pose gives it (a bound on what eyes to the sides could add)")
    ap.add_argument("--side-eyes", action="store_true", help="the vision-only rule with a receptor pair on each side")
    ap.add_argument("--pivot", action="store_true",
                    help="turn about the inner wheel, as the evolved champions search, and set the rule against "
                         "itself spinning on the spot, on the same trials")
    a = ap.parse_args(argv)
    if a.short_way and a.side_eyes:
        ap.error("--short-way and --side-eyes are two different rules: give one")
    if a.pivot and a.short_way:
        ap.error("--pivot is a change to a vision-only rule; --short-way is a bound, not one: give one")
    from shape_choice import loss_line

    from evolution.stats import mean_interval, paired_permutation_test
    # the pose names the triangle's side, so without the triangle test --short-way is not a rule that does not discriminate
    for discriminate in (True,) if a.short_way else (True, False):
        m = measure(discriminate, a.trials, a.seed, not a.independent, a.steps, a.short_way, a.side_eyes, a.pivot)
        lv, (k, n, (lo, hi)) = m["level"], m["triangle"]
        name = "the rule, spinning the short way" if a.short_way else "the side-eyed rule" if a.side_eyes else "the rule"
        name += ", pivoting" if a.pivot else ""
        name += "" if discriminate else " without the triangle test"
        if discriminate:
            kept = m
        print(f"{name}: fitness {lv.mean:.0f} [{lv.lo:.0f}, {lv.hi:.0f}] "
              f"(worst of 4, mean over {lv.n}; {lv.mean / m['scripted']:.2f} of the scripted controller's median "
              f"{m['scripted']:.0f}), mean trial score {m['mean']:.0f}; to the triangle first in "
              f"{k} of {n} [{100 * lo:.0f}%, {100 * hi:.0f}%], the square in {m['square']}")
        print("  " + loss_line(m["losses"]))
    if a.pivot:
        base = measure(True, a.trials, a.seed, not a.independent, a.steps, side_eyes=a.side_eyes)["worsts"]
        against = "the same rule spinning on the spot"
    elif a.short_way or a.side_eyes:
        base = measure(True, a.trials, a.seed, not a.independent, a.steps)["worsts"]
        against = "the rule with its eyes ahead, spinning left"
    else:
        return
    d = mean_interval(kept["worsts"] - base)
    print(f"against {against}, on the same trials: {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] "
          f"a group (Student-t 95 %), paired sign-flip p = {paired_permutation_test(kept['worsts'], base):.3f}")


if __name__ == "__main__":
    main()
