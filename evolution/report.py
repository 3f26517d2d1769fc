"""The reproduction report: each claim of paper §5 beside what the runs show, by rules that cannot flatter.

Every verdict comes from the runs (``evolution.reproduce.analyse``) by a rule stated in
the report, never by hand, and from an interval, never a bare mean against a threshold:

- a mean against a threshold: *held* when its 95 % bootstrap interval (over seeds) lies
  on the claimed side, *did not hold* when it lies wholly on the other, else *inconclusive*;
- a share of seeds showing a behaviour ("most winners …"): the same with the share's
  Wilson 95 % interval against one half;
- a comparison (sighted better than blind; later more than early): *held* when the
  permutation test gives p < 0.05 in the claimed direction, *did not hold* when p < 0.05
  the other way, else *inconclusive* (no difference shown either way); pairs (the same
  seeds early and late) get the paired sign-flip test.

A claim of several parts is *held* when every part held, *did not hold* when no part
held and one failed, *inconclusive* when none held or failed, else *partly held*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evolution import behaviour as bh
from evolution.reproduce import CONDITIONS, Plan, RunResult
from evolution.rundir import atomic_write
from evolution.stats import bootstrap_interval, paired_permutation_test, permutation_test, wilson_interval

HIGH_ACCEPTANCE = math.pi / 2     # α at or above: "high" (the upper half of (0, π])
FAIRLY_HIGH_ACCEPTANCE = 3 * math.pi / 8
HIGH_ECCENTRICITY = math.pi / 4   # β at or above: "high" (the upper half of the paper's [0, π/2])
LOW_ECCENTRICITY = math.pi / 5    # β at or below: "low" (eyes "clearly pointing forward")
MAJORITY = 0.5                    # share of seeds for a behaviour to count as "evolved"
ALPHA = 0.05                      # significance level of the comparisons

HELD, FAILED, UNSURE, PARTLY = "held", "did not hold", "inconclusive", "partly held"
VERDICTS = (HELD, FAILED, UNSURE, PARTLY)


def spin_e1(steps: int, point: str = "centre") -> tuple[float, float]:
    """E1 of the one-wheel spin over ``steps`` steps, and the speed of the point D(t) measures."""
    from rig.interface import RobotParams
    r = RobotParams()
    w = r.full_speed / r.wheel_base
    arm = math.hypot(r.wheel_base / 2, r.axle_offset) if point == "centre" else r.wheel_base / 2
    return w * arm * steps * r.control_period, w * arm


@dataclass
class Part:
    verdict: str
    evidence: str
    p: float | None = None            # the test's p-value, for comparisons


@dataclass
class Claim:
    key: str
    text: str
    parts: list[Part]
    paper: bool = True                # a claim the paper makes (else: this project's own comparison)
    hypothesis: str = ""              # an untested explanation, with its numbers

    @property
    def verdict(self) -> str:
        return combine([p.verdict for p in self.parts])

    @property
    def evidence(self) -> list[str]:
        return [p.evidence for p in self.parts]


def combine(verdicts: list[str]) -> str:
    if all(v == HELD for v in verdicts):
        return HELD
    if not any(v == HELD for v in verdicts):
        return FAILED if any(v == FAILED for v in verdicts) else UNSURE
    return PARTLY


def _iv(xs) -> str:
    iv = bootstrap_interval(xs)
    return f"{iv.mean:.3g} ± {iv.sd:.2g} [{iv.lo:.3g}, {iv.hi:.3g}]"


def at_least(xs, threshold: float, what: str) -> Part:
    iv = bootstrap_interval(xs)
    v = HELD if iv.lo >= threshold else (FAILED if iv.hi < threshold else UNSURE)
    return Part(v, f"{what} {_iv(xs)} (claimed ≥ {threshold:.3f})")


def at_most(xs, threshold: float, what: str) -> Part:
    iv = bootstrap_interval(xs)
    v = HELD if iv.hi <= threshold else (FAILED if iv.lo > threshold else UNSURE)
    return Part(v, f"{what} {_iv(xs)} (claimed ≤ {threshold:.3f})")


def most(flags, what: str, fewest: bool = False) -> Part:
    """Most seeds show it (or, ``fewest``, most do not)."""
    flags = [bool(f) for f in flags]
    k, n = sum(flags), len(flags)
    lo, hi = wilson_interval(k, n)
    if fewest:
        v = HELD if hi < MAJORITY else (FAILED if lo > MAJORITY else UNSURE)
    else:
        v = HELD if lo > MAJORITY else (FAILED if hi < MAJORITY else UNSURE)
    return Part(v, f"{k} of {n} {what} (share {k / n if n else 0:.0%}, 95% interval [{lo:.0%}, {hi:.0%}]; "
                   f"claimed: {'fewer' if fewest else 'more'} than half)")


def better(a, b, name_a: str, name_b: str, what: str, paired: bool = False) -> Part:
    a, b = list(a), list(b)
    p = paired_permutation_test(a, b) if paired else permutation_test(a, b)
    up = np.mean(a) > np.mean(b)
    down = np.mean(a) < np.mean(b)
    v = HELD if up and p < ALPHA else (FAILED if down and p < ALPHA else UNSURE)
    test = "paired sign-flip test over seeds" if paired else "permutation test"
    return Part(v, f"{what}: {name_a} {_iv(a)} vs {name_b} {_iv(b)} (n = {len(a)} and {len(b)}; {test} p = {p:.3g})",
                p)


def straight_e1(steps: int) -> float:
    """E1 of a straight run at full speed for ``steps`` steps (what no collision costs)."""
    from rig.interface import RobotParams
    r = RobotParams()
    return r.full_speed * steps * r.control_period


def _e1_hypothesis(e1b, e1s, plan: Plan, spin: float, speed: float, point: str) -> str:
    scores = f"winners' E1 here: blind {_iv([r.champion for r in e1b])}, sighted {_iv([r.champion for r in e1s])}"
    straight = straight_e1(plan.steps)
    if e1b and np.mean([r.champion for r in e1b]) >= 0.9 * straight:
        return (f"a robot driven straight at full speed loses almost nothing at the walls under this wall response "
                f"(a straight run scores {straight:.2f} m over {plan.steps} steps), so nothing pays for a loop; "
                + scores)
    return (f"a spin with one wheel full on and the other stopped scores {spin:.2f} m over {plan.steps} steps (D(t) at "
            f"the {point} moves at {speed:.3f} m/s) and is found at once; " + scores)


def _by(results: list[RunResult], cond: str) -> list[RunResult]:
    return [r for r in results if r.condition == cond]


def claims(results: list[RunResult], plan: Plan) -> list[Claim]:
    """Every claim of §5 (and this project's own comparisons), each with its verdict."""
    e1s, e1b = _by(results, "e1-sighted"), _by(results, "e1-blind")
    e2s = _by(results, "e2-sighted")
    e3s, e3b = _by(results, "e3-sighted"), _by(results, "e3-blind")
    point = dict(plan.settings).get("distance_point", "centre")
    spin, speed = spin_e1(plan.steps, point)
    score = "re-evaluated mean score of the run's best"
    out = [
        Claim("E1 blind loop", "Under E1, blind robots evolve looping elliptical paths.",
              [most([r.final.looping >= 0.5 for r in e1b], "blind E1 winners loop in at least half their trials")],
              hypothesis=_e1_hypothesis(e1b, e1s, plan, spin, speed, point)),
        Claim("E1 sighted better", "Under E1, sighted robots do better than blind ones.",
              [better([r.champion for r in e1s], [r.champion for r in e1b], "sighted", "blind", score)]),
        Claim("E2 high α", "Under E2, the fit robots have a high acceptance angle.",
              [at_least([r.final.acceptance for r in e2s], HIGH_ACCEPTANCE, "α of the E2 winners (rad)")]),
        Claim("E2 high β (as evolved)", "Under E2, the fit robots have high eccentricity — β as the genotype gives it.",
              [at_least([r.final.eccentricity for r in e2s], HIGH_ECCENTRICITY, "β of the E2 winners (rad)")]),
        Claim("E2 high β (from travel)", "Under E2, high eccentricity — β measured off the direction of travel "
              "(π − β for a robot that mostly moves backwards, the paper's footnote 3).",
              [at_least([r.final.eccentricity_travel for r in e2s], HIGH_ECCENTRICITY,
                        "β of the E2 winners from the direction of travel (rad)")]),
        Claim("E2 tight on–off circles", "Under E2, the fit robots turn in tight circles with one motor full on "
              "and one off.",
              [most([r.final.circling >= 0.5 for r in e2s], f"E2 winners circle tightly (radius of gyration < "
                                                              f"{bh.TIGHT_RADIUS} m) in most trials"),
               at_least([r.final.on_off for r in e2s], 0.5, "share of steps with one motor full on, one off")]),
        Claim("E3 early: circle, no vision", "Under E3, early winners circle, without using vision.",
              [most([r.early.circling >= 0.5 or r.early.looping >= 0.5 for r in e3s],
                    f"early E3 winners (generation {plan.early_generation}) circle or loop"),
               most([r.early.uses_vision for r in e3s], "early E3 winners use vision (|r| above their null's 95th "
                                                         "percentile)", fewest=True)]),
        Claim("E3 later: vision used", "Under E3, later winners use vision (more than the early ones).",
              [most([r.final.uses_vision for r in e3s], "last E3 winners use vision (|r| above their null's 95th "
                                                         "percentile)"),
               better([r.final.correlation for r in e3s], [r.early.correlation for r in e3s], "last", "early",
                      "vision–motor |r| of the same seeds' winners", paired=True)]),
        Claim("E3 optics (as evolved)", "Under E3, the later winners have a fairly high acceptance angle and low "
              "eccentricity — β as the genotype gives it.",
              [at_least([r.final.acceptance for r in e3s], FAIRLY_HIGH_ACCEPTANCE, "α of the last E3 winners (rad)"),
               at_most([r.final.eccentricity for r in e3s], LOW_ECCENTRICITY, "β of the last E3 winners (rad)")]),
        Claim("E3 optics (from travel)", "Under E3, fairly high α and low β — β off the direction of travel.",
              [at_least([r.final.acceptance for r in e3s], FAIRLY_HIGH_ACCEPTANCE, "α of the last E3 winners (rad)"),
               at_most([r.final.eccentricity_travel for r in e3s], LOW_ECCENTRICITY,
                       "β of the last E3 winners from the direction of travel (rad)")]),
        Claim("E3 blind reversing", "Blind robots under E3 learn strategies such as reversing.",
              [most([r.final.reversing >= 0.5 for r in e3b], f"blind E3 winners reverse (≥ {bh.REVERSE_RUN} steady "
                                                              f"steps each side) in at least half their trials")],
              hypothesis=("reversing needs a bumper or whisker to switch a jammed forward drive to a backward one; "
                          f"blind E3 winners that circle tightly: "
                          f"{sum(r.final.circling >= 0.5 for r in e3b)} of {len(e3b)}")),
        Claim("E3 sighted beat blind", "Under E3, sighted robots score higher than blind ones.",
              [better([r.champion for r in e3s], [r.champion for r in e3b], "sighted", "blind", score)],
              paper=False),
    ]
    return out


def _claim_lines(c: Claim) -> list[str]:
    lines = [f"### {c.text}", "", f"**{c.verdict}.**", ""]
    lines += [f"- {p.evidence} → {p.verdict}" for p in c.parts]
    if c.hypothesis:
        lines.append(f"- hypothesis (not tested here): {c.hypothesis}")
    return lines + [""]


def _size_banner(plan: Plan) -> list[str]:
    """A warning when a (non-quick) report is smaller than the full size of ``Plan()``."""
    full = Plan()
    if plan.quick or (plan.seeds >= full.seeds and plan.generations >= full.generations):
        return []
    return [f"> **Smaller than the full size ({full.seeds} seeds × {full.generations} generations): "
            f"{plan.seeds} seeds × {plan.generations} generations, for lack of machine time. With so few seeds a "
            "share of seeds can reach *held* only when nearly every seed shows it, so *inconclusive* here often "
            "means too few seeds, not a contrary result. The full size: the same command without `--seeds` and "
            "`--generations`.**", ""]


def write_report(root: Path, results: list[RunResult], plan: Plan, figures: list[Path], wall_time: float) -> Path:
    """DIR/report.md: the claims, a table per condition, how each thing is measured, the figures."""
    root = Path(root)
    cl = claims(results, plan)
    paper = [c for c in cl if c.paper]
    held = sum(c.verdict == HELD for c in paper)
    lines = ["# Reproducing Cliff, Husbands & Harvey, §5", ""]
    if plan.quick:
        lines += ["> **Smoke test (`--quick`): a tiny population for a few generations. These verdicts test the "
                  "machinery, not the paper.**", ""]
    lines += _size_banner(plan)
    lines += [
        f"{len(CONDITIONS)} conditions × {plan.seeds} seeds, population {plan.population}, {plan.trials} trials × "
        f"{plan.steps} steps, {plan.generations} generations each, setting **{plan.label}**; "
        f"{wall_time / 60:.1f} min of runs on this machine. **{held} of {len(paper)} of the paper's claims held** "
        f"({', '.join(f'{sum(c.verdict == v for c in paper)} {v}' for v in (PARTLY, UNSURE, FAILED))}). "
        "Runs: `runs/` (their configs, fitness CSVs and best genotypes are kept; replay an episode file with "
        "`rig replay runs/<run>/episodes/gen-NNNN.mcap --best`).",
        "",
        "**Notation.** `m ± s [lo, hi]`: the mean over seeds ± the standard deviation over seeds, and the 95 % "
        "percentile-bootstrap interval of the mean. Shares of seeds carry their Wilson 95 % interval. "
        "Verdict rules: the module docstring of `evolution/report.py`, repeated under the table.",
        "",
        "## The paper's claims",
        "",
    ]
    for c in paper:
        lines += _claim_lines(c)
    lines += ["## Comparisons the paper does not make", ""]
    for c in cl:
        if not c.paper:
            lines += _claim_lines(c)
    lines += ["## The runs", "",
              "| condition | best's re-evaluated score | final best (noisy) | final median | α of winner | β of winner "
              "(evolved) | β (from travel) | circles | loops | reverses | vision–motor \\|r\\| | uses vision |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for cond in CONDITIONS:
        rs = _by(results, cond)
        if not rs:
            continue
        lines.append(f"| {cond} | {_iv(r.champion for r in rs)} | {_iv(r.best[-1] for r in rs)} | "
                     f"{_iv(r.median[-1] for r in rs)} | {_iv(r.final.acceptance for r in rs)} | "
                     f"{_iv(r.final.eccentricity for r in rs)} | {_iv(r.final.eccentricity_travel for r in rs)} | "
                     f"{np.mean([r.final.circling >= 0.5 for r in rs]):.0%} | "
                     f"{np.mean([r.final.looping >= 0.5 for r in rs]):.0%} | "
                     f"{np.mean([r.final.reversing >= 0.5 for r in rs]):.0%} | "
                     f"{_iv(r.final.correlation for r in rs)} | {sum(r.final.uses_vision for r in rs)}/{len(rs)} |")
    lines += ["", "## How each thing is measured", "",
              "- **winner**: a generation's best individual by noisy fitness, measured on its recorded trials; it "
              "circles (loops, reverses) when at least half its trials do. Early: generation "
              f"{plan.early_generation} (10 % into the run); last: generation {plan.generations - 1};",
              f"- **tight circle**: radius of gyration over the trial's second half under {bh.TIGHT_RADIUS} m while "
              f"the heading turns at least {bh.MIN_TURNS / 2:g} times; **looping**: at least {bh.MIN_TURNS:g} turns "
              f"and a path wider than a tight circle; **reversal**: travel along the robot's axis changes sign with "
              f"at least {bh.REVERSE_RUN} steady steps each side;",
              "- **vision–motor |r|**: the largest |Pearson r| between a visual signal (either receptor, their mean, "
              "their difference) and a wheel's rate, averaged over the winner's trials. **Uses vision**: that |r| "
              f"exceeds the 95th percentile of its own null, the same statistic with each trial's motors shifted "
              f"circularly against its eyes by a random {bh.NULL_MIN_SHIFT} or more steps ({bh.NULL_SHIFTS} shifts); "
              f"mean null threshold over the last E3 winners: "
              f"{_iv(r.final.null95 for r in _by(results, 'e3-sighted')) if _by(results, 'e3-sighted') else 'n/a'};",
              "- **β**: as evolved (the genotype's eccentricity), and from the direction of travel (π − β for a "
              "winner whose summed travel along its own axis is negative in most trials: forwards and backwards are "
              "dual, the paper's footnote 3). Thresholds: high α ≥ π/2, fairly high α ≥ 3π/8, high β ≥ π/4, "
              "low β ≤ π/5;",
              "- **best's re-evaluated score**: `best.json`'s stated mean trial score, on fresh trials independent of "
              "its selection (`evolution/champions.py`); comparisons of conditions use it;",
              "- **verdicts**: a mean against a threshold holds when its bootstrap interval lies on the claimed side "
              "(fails when wholly on the other, else inconclusive); a share of seeds, the same with its Wilson "
              f"interval against one half; a comparison holds at p < {ALPHA} in the claimed direction (permutation "
              "test; paired sign-flip test for the same seeds early and late), fails when significantly reversed, and "
              "is otherwise inconclusive.",
              "", "## Figures", ""]
    for f in figures:
        rel = f.relative_to(root) if f.is_relative_to(root) else f
        lines += [f"![{f.stem}]({rel.as_posix()})", ""]
    path = root / "report.md"
    atomic_write(path, "\n".join(lines))
    write_analysis_csv(root / "analysis.csv", results)
    return path


def write_analysis_csv(path: Path, results: list[RunResult]) -> None:
    """One row per run: what the verdicts are computed from (so they can be checked without the episodes)."""
    import csv
    import io

    cols = ["generation", "fitness", "acceptance", "eccentricity", "eccentricity_travel", "backward", "circling",
            "looping", "on_off", "reversing", "correlation", "null95", "uses_vision"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["condition", "seed", "champion", "final_best", "final_median"] + [f"early_{c}" for c in cols]
               + [f"final_{c}" for c in cols])
    for r in results:
        row = [r.condition, r.seed, f"{r.champion:.6g}", f"{r.best[-1]:.6g}", f"{r.median[-1]:.6g}"]
        for win in (r.early, r.final):
            row += [f"{getattr(win, c):.6g}" if not isinstance(getattr(win, c), bool) else int(getattr(win, c))
                    for c in cols]
        w.writerow(row)
    atomic_write(path, buf.getvalue())


def headline(results: list[RunResult], plan: Plan) -> str:
    """One line: each claim's verdict, with the p-value of each comparison behind it."""
    def ps(c: Claim) -> str:
        vals = [p.p for p in c.parts if p.p is not None]
        return f" (p = {', '.join(f'{v:.3g}' for v in vals)})" if vals else ""
    return "; ".join(f"{c.key}: {c.verdict}{ps(c)}" for c in claims(results, plan))


@dataclass
class Ablation:
    """Verdicts of every claim under every setting."""

    settings: list[str]
    claims: list[str]
    verdicts: dict = field(default_factory=dict)    # (claim, setting) -> verdict
    numbers: dict = field(default_factory=dict)     # (what, setting) -> text


def ablation(runs: list[tuple[Plan, list[RunResult]]]) -> Ablation:
    ab = Ablation([p.label for p, _ in runs], [])
    for plan, results in runs:
        for c in claims(results, plan):
            if c.key not in ab.claims:
                ab.claims.append(c.key)
            ab.verdicts[(c.key, plan.label)] = c.verdict
        for cond in CONDITIONS:
            rs = _by(results, cond)
            if rs:
                ab.numbers[(cond, plan.label)] = _iv(r.champion for r in rs)
        ab.numbers[("E1 blind loopers", plan.label)] = \
            f"{sum(r.final.looping >= 0.5 for r in _by(results, 'e1-blind'))}/{len(_by(results, 'e1-blind'))}"
        ab.numbers[("E3 blind reversers", plan.label)] = \
            f"{sum(r.final.reversing >= 0.5 for r in _by(results, 'e3-blind'))}/{len(_by(results, 'e3-blind'))}"
    return ab


def _rel(target: Path, start: Path) -> str:
    import os
    return Path(os.path.relpath(Path(target).resolve(), Path(start).resolve())).as_posix()


def write_ablation(root: Path, runs: list[tuple[Plan, list[RunResult]]], choices: list[str],
                   reference: Path | None = None) -> Path:
    """DIR/report.md of an ablation: for each claim, its verdict under each setting."""
    root = Path(root)
    ab = ablation(runs)
    plan = runs[0][0]
    from evolution.config import OPEN_CHOICES, Experiment
    defaults = ", ".join(f"{c}={getattr(Experiment(), c)}" for c in OPEN_CHOICES)
    lines = ["# Which claims depend on which reading: the open choices ablated", ""]
    if plan.quick:
        lines += ["> **Smoke test (`--quick`): these verdicts test the machinery, not the paper.**", ""]
    lines += _size_banner(plan)
    lines += [f"Every condition of the reproduction under each setting: {plan.seeds} seeds × {plan.generations} "
              f"generations, population {plan.population}, {plan.trials} trials × {plan.steps} steps per setting; "
              f"each column changes one choice ({', '.join(choices)}) from the default (the first column). "
              "Verdicts by the rules of the reproduction report"
              + (f" ([{Path(reference).as_posix()}/report.md]({_rel(Path(reference) / 'report.md', root)}), "
                 "the default setting's runs)" if reference else "")
              + f"; each other setting's own report is `<setting>/report.md`. The default: {defaults}.", "",
              "A verdict that differs between two columns is a reading the claim may depend on; with "
              f"{plan.seeds} seeds a change between *inconclusive* and a firm verdict can also be noise, so the last "
              "column names the settings whose verdict differs, not a proven dependence.", "",
              "| claim | " + " | ".join(ab.settings) + " | differs from the default under |",
              "|---|" + "---|" * (len(ab.settings) + 1)]
    for c in ab.claims:
        vs = [ab.verdicts.get((c, s), "") for s in ab.settings]
        changed = [s for s, v in zip(ab.settings[1:], vs[1:]) if v != vs[0]]
        lines.append(f"| {c} | " + " | ".join(vs) + f" | {', '.join(changed) if changed else '—'} |")
    lines += ["", "## Scores and behaviours under each setting", "",
              "Best's re-evaluated score per condition (mean ± sd over seeds [95% bootstrap interval]), and how many "
              "winners show the two behaviours the paper reports and the default runs did not (E1's blind looping, "
              "E3's blind reversing).", "",
              "| | " + " | ".join(ab.settings) + " |", "|---|" + "---|" * len(ab.settings)]
    for what in list(CONDITIONS) + ["E1 blind loopers", "E3 blind reversers"]:
        lines.append(f"| {what} | " + " | ".join(ab.numbers.get((what, s), "") for s in ab.settings) + " |")
    lines += ["", "Scores under `distance_point=axle` measure D(t) at another point and are not comparable with "
              "the other columns' (the verdicts are); the other settings change the robot or the search, not the "
              "score.", ""]
    path = root / "report.md"
    root.mkdir(parents=True, exist_ok=True)
    atomic_write(path, "\n".join(lines))
    import csv
    import io
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["claim"] + ab.settings)
    for c in ab.claims:
        w.writerow([c] + [ab.verdicts.get((c, s), "") for s in ab.settings])
    atomic_write(root / "ablation.csv", buf.getvalue())
    return path
