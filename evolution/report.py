"""The reproduction report: each claim of paper §5 beside what the runs show.

Every verdict is computed from the runs (``evolution.reproduce.analyse``) by a rule
stated in the report, never written by hand: "held" when the rule is met, "did not
hold" otherwise, "partly" where a claim has several parts and only some are met.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evolution import behaviour as bh
from evolution.reproduce import CONDITIONS, Plan, RunResult, permutation_test
from evolution.rundir import atomic_write

HIGH_ACCEPTANCE = math.pi / 2     # α at or above: "high" (the upper half of (0, π])
HIGH_ECCENTRICITY = math.pi / 4   # β at or above: "high" (the upper half of the paper's [0, π/2])
LOW_ECCENTRICITY = math.pi / 5    # β at or below: "low" (eyes "clearly pointing forward")
MAJORITY = 0.5                    # share of seeds for a behaviour to count as "evolved"


def _spin() -> tuple[float, float]:
    """E1 of the one-wheel spin over 300 steps, and its centre's speed (the robot's constants)."""
    from rig.interface import RobotParams
    r = RobotParams()
    w = r.full_speed / r.wheel_base
    speed = w * math.hypot(r.wheel_base / 2, r.axle_offset)
    return speed * 300 * r.control_period, speed


SPIN_E1, SPIN_SPEED = _spin()


@dataclass
class Claim:
    short: str
    text: str
    verdict: str
    evidence: list[str]
    reason: str = ""


def _ms(xs) -> str:
    xs = np.asarray(list(xs), float)
    return f"{xs.mean():.3g} ± {xs.std(ddof=1) if len(xs) > 1 else 0.0:.2g}"


def _by(results: list[RunResult], cond: str) -> list[RunResult]:
    return [r for r in results if r.condition == cond]


def _final(rs: list[RunResult]) -> list[float]:
    return [r.best[-1] for r in rs]


def _share(rs, f) -> float:
    return float(np.mean([f(r) for r in rs])) if rs else 0.0


def _verdict(parts: list[bool]) -> str:
    return "held" if all(parts) else ("did not hold" if not any(parts) else "partly held")


def _compare(a_rs, b_rs, name_a, name_b) -> tuple[bool, str]:
    a, b = _final(a_rs), _final(b_rs)
    p = permutation_test(a, b)
    better = np.mean(a) > np.mean(b)
    return better and p < 0.05, (f"final best fitness {name_a} {_ms(a)} vs {name_b} {_ms(b)} "
                                 f"(n = {len(a)} and {len(b)} seeds; permutation test p = {p:.3g})")


def _e3_reason(parts: list[bool], acc, ecc, few: str) -> str:
    why = []
    if not parts[0]:
        why.append("the early winners already varied their motors with what they saw")
    if not parts[1]:
        why.append("the paper's vision-using winners appeared after its early generations, and more may be needed here")
    if not parts[2]:
        why.append(f"the winners' optics spread widely across seeds (α {_ms(acc)}, β {_ms(ecc)}): several "
                   "different eyes serve the same visually guided circling, and β's genetic range reaches π")
    return "; ".join(why) + f"; {few}, with this project's own robot, room and unit constants"


def claims(results: list[RunResult], plan: Plan) -> list[Claim]:
    out = []
    few = f"{plan.generations} generations × {plan.seeds} seeds"
    e1s, e1b = _by(results, "e1-sighted"), _by(results, "e1-blind")
    e2s = _by(results, "e2-sighted")
    e3s, e3b = _by(results, "e3-sighted"), _by(results, "e3-blind")

    loop = _share(e1b, lambda r: r.final.looping >= 0.5)
    ok_cmp, cmp_text = _compare(e1s, e1b, "sighted", "blind")
    parts = [loop > MAJORITY, ok_cmp]
    out.append(Claim(
        "E1: blind loop, sighted better",
        "Under E1, blind robots evolve looping elliptical paths, and sighted robots do better.",
        _verdict(parts),
        [f"{loop:.0%} of blind E1 winners loop (≥ {bh.MIN_TURNS:g} turns, path wider than a tight circle) "
         f"in at least half their trials", cmp_text],
        "" if all(parts) else (
            f"a tight spin with one wheel full on and the other stopped already scores {SPIN_E1:.2f} m "
            f"(the centre circles the stopped wheel at {SPIN_SPEED:.3f} m/s) and is found at once; looping wider "
            "needs a wheel at half speed, which these saturating units give only from a graded input — in practice "
            f"a photoreceptor — so blind robots loop only through touch; {few} here"),
    ))

    acc = [r.final.acceptance for r in e2s]
    ecc = [r.final.eccentricity_travel for r in e2s]
    circ = _share(e2s, lambda r: r.final.circling >= 0.5)
    onoff = [r.final.on_off for r in e2s]
    parts = [np.mean(acc) >= HIGH_ACCEPTANCE, np.mean(ecc) >= HIGH_ECCENTRICITY, circ > MAJORITY,
             np.mean(onoff) >= 0.5]
    out.append(Claim(
        "E2: high α and β, tight on–off circles",
        "Under E2, the fit robots have high acceptance angle and high eccentricity, and turn in tight circles "
        "with one motor full on and one off.",
        _verdict(parts),
        [f"α of the winners {_ms(acc)} rad (high: ≥ {HIGH_ACCEPTANCE:.3f})",
         f"β of the winners, from the direction of travel, {_ms(ecc)} rad (high: ≥ {HIGH_ECCENTRICITY:.3f})",
         f"{circ:.0%} of winners circle tightly (radius of gyration < {bh.TIGHT_RADIUS} m) in most trials",
         f"share of steps with one motor full on and one off: {_ms(onoff)}"],
    ))

    early_c = [r.early.correlation for r in e3s]
    late_c = [r.final.correlation for r in e3s]
    early_circ = _share(e3s, lambda r: r.early.circling >= 0.5 or r.early.looping >= 0.5)
    acc3 = [r.final.acceptance for r in e3s]
    ecc3 = [r.final.eccentricity_travel for r in e3s]
    p_corr = permutation_test(late_c, early_c)
    parts = [early_circ > MAJORITY and np.mean(early_c) < bh.USES_VISION, np.mean(late_c) >= bh.USES_VISION,
             np.mean(acc3) >= 3 * math.pi / 8 and np.mean(ecc3) <= LOW_ECCENTRICITY]
    out.append(Claim(
        "E3: vision comes to be used",
        "Under E3, early winners circle without using vision, later winners use vision to stay off the walls, "
        "with fairly high acceptance angle and low eccentricity.",
        _verdict(parts),
        [f"early winners (generation ≈ {max(1, round(0.1 * plan.generations)) - 1}): {early_circ:.0%} circle or loop; "
         f"vision–motor |r| {_ms(early_c)}",
         f"last winners: vision–motor |r| {_ms(late_c)} (clear use: ≥ {bh.USES_VISION}); later vs early p = {p_corr:.3g}",
         f"α {_ms(acc3)} rad (fairly high: ≥ {3 * math.pi / 8:.3f}), β from the direction of travel {_ms(ecc3)} rad "
         f"(low: ≤ {LOW_ECCENTRICITY:.3f})"],
        "" if all(parts) else _e3_reason(parts, acc3, ecc3, few),
    ))

    rev = _share(e3b, lambda r: r.final.reversing >= 0.5)
    out.append(Claim(
        "E3 blind: reversing",
        "Blind robots under E3 learn strategies such as reversing.",
        _verdict([rev > MAJORITY]),
        [f"{rev:.0%} of blind E3 winners reverse (a change of travel direction with ≥ {bh.REVERSE_RUN} steady steps "
         f"each side) in at least half their trials"],
        "" if rev > MAJORITY else ("reversing needs a bumper to veto a jammed forward loop and start a backward one; "
                                   f"no run found that circuit in {few}, where circling near the start pays first"),
    ))

    ok1, t1 = _compare(e1s, e1b, "E1 sighted", "E1 blind")
    ok3, t3 = _compare(e3s, e3b, "E3 sighted", "E3 blind")
    out.append(Claim("sighted beat blind", "Sighted robots beat blind ones where both were run (E1, E3).", _verdict([ok1, ok3]), [t1, t3]))
    return out


def write_report(root: Path, results: list[RunResult], plan: Plan, figures: list[Path], wall_time: float) -> Path:
    """DIR/report.md with the claims, a table per condition and the figures."""
    root = Path(root)
    cl = claims(results, plan)
    held = sum(c.verdict == "held" for c in cl)
    lines = [
        "# Reproducing Cliff, Husbands & Harvey, §5",
        "",
        f"{len(CONDITIONS)} conditions × {plan.seeds} seeds, population {plan.population}, {plan.trials} trials × "
        f"{plan.steps} steps, {plan.generations} generations each; {wall_time / 60:.1f} min on this machine. "
        f"**{held} of {len(cl)} claims held.** The runs are in `runs/` (replay any with "
        "`rig replay runs/<run>/episodes/gen-NNNN.mcap --best`).",
        "",
        "## The claims",
        "",
    ]
    for c in cl:
        lines += [f"### {c.text}", "", f"**{c.verdict}.**", ""] + [f"- {e}" for e in c.evidence]
        if c.reason:
            lines += [f"- likely reason: {c.reason}"]
        lines.append("")
    lines += ["## The runs", "",
              "| condition | final best | final median | α of winner | β of winner (from travel) | circles | loops | reverses | vision–motor r |",
              "|---|---|---|---|---|---|---|---|---|"]
    for cond in CONDITIONS:
        rs = _by(results, cond)
        lines.append(f"| {cond} | {_ms(_final(rs))} | {_ms(r.median[-1] for r in rs)} | "
                     f"{_ms(r.final.acceptance for r in rs)} | {_ms(r.final.eccentricity_travel for r in rs)} | "
                     f"{_share(rs, lambda r: r.final.circling):.0%} | {_share(rs, lambda r: r.final.looping):.0%} | "
                     f"{_share(rs, lambda r: r.final.reversing):.0%} | {_ms(r.final.correlation for r in rs)} |")
    lines += ["", "## How the behaviours are detected", "",
              f"- **tight circle**: the path's radius of gyration over the trial's second half is under "
              f"{bh.TIGHT_RADIUS} m while the heading turns at least {bh.MIN_TURNS / 2:g} times;",
              f"- **looping (ellipse)**: the heading turns at least {bh.MIN_TURNS:g} times and the path spreads "
              f"wider than a tight circle;",
              f"- **reversal**: travel along the robot's axis changes sign, with at least {bh.REVERSE_RUN} steps of "
              f"steady travel on each side;",
              f"- **vision–motor correlation**: the largest |Pearson r| between a visual signal (either receptor, "
              f"their mean or difference) and a wheel's rate; ≥ {bh.USES_VISION} counts as clear use of vision;",
              "- each is measured on every recorded trial of a generation's best individual; a winner 'circles' "
              "(etc.) when at least half its trials do. Definitions and tests: `evolution/behaviour.py`, "
              "`tests/evolution/test_behaviour.py`.",
              "- **β from the direction of travel**: a winner that mostly travels backwards (its summed travel along its "
              "own axis is negative in most trials) has its eccentricity counted as π − β, since forwards and "
              "backwards are dual in this room (the paper's footnote 3); α, β thresholds: high α ≥ π/2, fairly "
              "high α ≥ 3π/8, high β ≥ π/4, low β ≤ π/5;",
              "- significance: a two-sided permutation test on the difference of means across seeds.",
              "", "## Figures", ""]
    for f in figures:
        rel = f.relative_to(root) if f.is_relative_to(root) else f
        lines += [f"![{f.stem}]({rel.as_posix()})", ""]
    path = root / "report.md"
    atomic_write(path, "\n".join(lines))
    return path


def headline(results: list[RunResult], plan: Plan) -> str:
    cl = claims(results, plan)
    return "; ".join(f"{c.short}: {c.verdict}" for c in cl)
