"""``report.md`` of the transfer report from its ``data.json`` (``transfer_report.py`` calls it).

    python reports/scripts/transfer_markdown.py reports/transfer/data.json   # rewrite report.md only
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from evolution.reproduce import permutation_test
from evolution.transfer import INGREDIENTS, Decomposition, Evaluation, configurations, config_name, paired


def _camera(o) -> str:
    return "640×480 (full-size)" if o.get("camera", "full") == "full" else o["camera"].replace("x", "×")


def _ci(p, digits=3) -> str:
    lo, hi = p.ci
    return f"{p.diff:+.{digits}g} [{lo:+.{digits}g}, {hi:+.{digits}g}]"


def _decomposition(rows) -> Decomposition:
    runs = {}
    for c in configurations():
        s = np.concatenate([r["configurations"][config_name(c)] for r in rows])
        runs[c] = Evaluation(config_name(c), s, np.zeros((s.size, 1, 3)), 0.0)
    return Decomposition(runs)


def _summary(data: dict) -> list[str]:
    """The findings in a few sentences, each with its statistic (computed, so a rerun keeps them true)."""
    W, C = data["winners"], data["champions"]
    rel = np.array([(np.mean(r["gantry"]) - np.mean(r["sim"])) / np.mean(r["sim"]) for r in W])
    r = paired(np.zeros(rel.size), rel)
    sig = sum(paired(x["sim"], x["gantry"]).excludes_zero for x in W)
    L = ["## Summary", "",
         f"- **Transfer**: the simulated gantry scores the reproduction's E3 winners "
         f"{100 * r.diff:+.1f} %" + (f" [{100 * r.ci[0]:+.1f}, {100 * r.ci[1]:+.1f}]" if rel.size > 1 else "")
         + f" relative to the sim (mean over {rel.size} winner(s), t interval over winners); lower for {int((rel < 0).sum())} of {rel.size}, and the "
         f"per-winner paired interval excludes zero for {sig} of them."]
    d = _decomposition(W)
    parts = []
    for i in INGREDIENTS:
        s = d.share(i)
        parts.append(f"{i} {100 * s.diff / d.gap.diff:.0f} % ({_ci(s, 3)})" if d.gap.diff else f"{i} {_ci(s, 3)}")
    L.append(f"- **The gap taken apart** (gap {_ci(d.gap, 3)} on {d.gap.n} pooled trials; shares with their paired "
             f"95 % CI): " + "; ".join(parts) + ".")
    by = {c: np.array([(np.mean(x["gantry"]) - np.mean(x["sim"])) / np.mean(x["sim"]) for x in C if x["condition"] == c])
          for c in ("plain", "robust")}
    g = {c: np.array([np.mean(x["gantry"]) for x in C if x["condition"] == c]) for c in ("plain", "robust")}
    if by["plain"].size > 1 and by["robust"].size > 1:
        p1 = permutation_test(list(by["robust"]), list(by["plain"]))
        p2 = permutation_test(list(g["robust"]), list(g["plain"]))
        L.append(f"- **Robust vs plain evolution** ({by['plain'].size} seeds each): relative transfer "
                 f"{100 * by['plain'].mean():+.1f} % (plain) against {100 * by['robust'].mean():+.1f} % (robust), "
                 f"permutation p = {p1:.3g}; mean gantry score {g['plain'].mean():.1f} against {g['robust'].mean():.1f}, "
                 f"p = {p2:.3g}.")
    return L + [""]


def write_report(data: dict, path: Path) -> None:
    o = data["options"]
    W, C = data["winners"], data["champions"]
    L = ["# Sim to rig, measured: transfer of evolved E3 robots to the simulated gantry", "",
         f"Made by `{data['command']}` ({data['wall_seconds'] / 60:.1f} min wall; "
         f"{data['cpu_seconds_transfer'] / 60:.1f} CPU-min of transfer runs, plus the evolution runs). "
         f"Every number below is in [data.json](data.json). The gantry is the simulated one "
         f"(`mockgrbl://` + `sim://`: the default bench with its known-truth calibration, stepped moves, no motor "
         f"noise, virtual touch, and a {_camera(o)} camera), the sim the default `SimRig`; E3, {o['steps']} steps of 0.1 s per trial, the "
         f"trials of `rig transfer --seed 1` (trial t has the same start pose and noise seeds on both).", "",
         "**±/CI**: the 95 % Student-t interval of a mean of paired differences (gantry − sim, per trial; "
         "negative = the rig scores less). **Size**: the CPU budget was about 25 CPU-minutes on a machine "
         "loaded 6-9× over its 2 cores; one gantry episode of 300 steps costs about 5 CPU-s with the default "
         "bench's 640×480 camera (most of it rendering the frame) and about 1.4 CPU-s at 160×120 (the tests' "
         "bench: the same mirror, a sixteenth of the pixels), hence the camera size, "
         f"{o['trials']} trials per winner, {o['ingredient_trials']} of them for the ingredients, "
         f"{o['champion_trials']} per champion, {o['seeds']} seeds × {o['generations']} generations per setting. "
         "Run it larger with `python reports/scripts/transfer_report.py --trials 16 --ingredient-trials 8 "
         "--champion-trials 8 --seeds 8 --generations 200 --camera full` (about 15× the CPU).", ""]
    L += _summary(data)

    # 1. the winners
    L += ["## 1. The reproduction's E3 winners on both backends", "",
          f"{o['trials']} paired trials per winner (the trials of `rig transfer reports/transfer/winners/e3-sighted-seedN/best.json "
          f"--trials {o['trials']}`, which on a bench with the same camera gives the same figures). Paths part = the first step at which the two bodies' "
          f"centres are more than 0.05 m apart (median over the trials that part).", "",
          "| seed | α | β | sim mean | gantry mean | gantry − sim [95% CI] | relative | sim worst | gantry worst | paths part at step |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    rel = []
    for r in W:
        p = paired(r["sim"], r["gantry"])
        part = np.array(r["parting"])
        parted = part[part >= 0]
        ps = f"{np.median(parted):.0f} ({(part < 0).sum()} never)" if parted.size else "never"
        rel.append(p.diff / p.mean_a if p.mean_a else float("nan"))
        L.append(f"| {r['label'].split('seed')[-1]} | {r['alpha']:.3f} | {r['beta']:.3f} | {p.mean_a:.1f} | "
                 f"{p.mean_b:.1f} | {_ci(p, 3)} | {100 * rel[-1]:+.0f} % | {min(r['sim']):.1f} | {min(r['gantry']):.1f} | {ps} |")
    per_seed = paired(np.array([np.mean(r["sim"]) for r in W]), np.array([np.mean(r["gantry"]) for r in W]))
    rel_ci = paired(np.zeros(len(rel)), np.array(rel))
    worse = sum(np.mean(r["gantry"]) < np.mean(r["sim"]) for r in W)
    L += ["", f"Over the {len(W)} winners (one mean per winner): gantry − sim = {_ci(per_seed, 3)}; relative "
          f"{100 * rel_ci.diff:+.1f} % [{100 * rel_ci.ci[0]:+.1f}, {100 * rel_ci.ci[1]:+.1f}]; the gantry mean is lower "
          f"for {worse} of {len(W)} winners.", ""]

    # 2. the ingredients
    d = _decomposition(W)
    gap = d.gap
    L += ["## 2. The gap taken apart", "",
          f"All 2³ combinations of three ingredients, each from the sim or the gantry, on the first "
          f"{o['ingredient_trials']} trials of every winner ({gap.n} paired trials pooled): **motion** (the drive, "
          f"its noise and the wall model: the sim's 5 % wheel and 0.01 rad heading noise and its bounce/skid rules, "
          f"or the gantry's noiseless stepped moves whose body stops at walls), **eyes** (receptors from the ray "
          f"cast, or from the camera's unwarped panorama with the carriage moved to the pose), **touch** (the sim's "
          f"touch sensors, or the gantry's virtual touch model, at the same poses). Built by composition "
          f"(`rig.swap.SwapRig`: motion from one rig, the senses from the other placed at its poses). "
          f"An ingredient's share is its Shapley value (the mean change its swap makes over every order of "
          f"swapping the three), per trial, so the shares add up to the whole gap; beside it the single swaps.", "",
          f"Whole gap on these trials: {_ci(gap, 3)} (sim {gap.mean_a:.1f}, gantry {gap.mean_b:.1f}).", "",
          "| ingredient | share of the gap [95% CI] | % of the gap | only it from the gantry, vs the sim | only it from the sim, gantry vs that |",
          "|---|---|---|---|---|"]
    for i in INGREDIENTS:
        s = d.share(i)
        pct = f"{100 * s.diff / gap.diff:.0f} %" if gap.diff else "n/a"
        L.append(f"| {i} | {_ci(s, 3)} | {pct} | {_ci(d.into_sim(i), 3)} | {_ci(d.out_of_gantry(i), 3)} |")
    L += ["", "Mean score of each configuration (pooled trials):", "",
          "| configuration | mean |", "|---|---|"]
    for c in configurations():
        L.append(f"| {config_name(c)} | {d.runs[c].scores.mean():.1f} |")
    rd = [r["receptor_diff"] for r in W if "receptor_diff" in r]
    if rd:
        n = sum(x["n"] for x in rd)
        mean = sum(x["mean"] * x["n"] for x in rd) / n
        mabs = sum(x["mean_abs"] * x["n"] for x in rd) / n
        L += ["", f"Receptors along the sim's own paths (configuration sim+gantry-eyes, {n} receptor readings): "
              f"camera − ray cast = {mean:+.4f} on average, mean absolute difference {mabs:.4f} (both include "
              f"each backend's receptor noise, s.d. 0.02, and the 32 levels)."]
    L += ["", "Per winner, each ingredient's share (mean over its trials):", "",
          "| seed | gap | motion | eyes | touch |", "|---|---|---|---|---|"]
    for r in W:
        dr = _decomposition([r])
        L.append(f"| {r['label'].split('seed')[-1]} | {dr.gap.diff:+.1f} | "
                 + " | ".join(f"{dr.shapley(i).mean():+.1f}" for i in INGREDIENTS) + " |")

    # 3. robust vs plain
    L += ["", "## 3. Evolution that crosses it: the robust setting against the plain sim", "",
          f"E3 sighted, population 40, 4 trials, {o['generations']} generations, seeds 1–{o['seeds']}, with "
          f"`robust = 0` (the plain sim) and `robust = 1` (`sim.robust`: every noise ×2; per trial, from its seed, "
          f"receptor gains U(0.85, 1.15) and offsets U(±0.05), wheel speed scales U(0.9, 1.1) each, and a collision "
          f"response drawn from the paper's rules, a dead wall, and a lively one). Each champion (`best.json`) is "
          f"then run on the plain sim and the gantry over {o['champion_trials']} paired trials. The runs' CSVs, "
          f"configs and champions are in [runs/](runs/).", "",
          "| seed | setting | evolved best | sim mean | gantry mean | gantry − sim [95% CI] | relative |",
          "|---|---|---|---|---|---|---|"]
    by = {"plain": [], "robust": []}
    for r in C:
        p = paired(r["sim"], r["gantry"])
        by[r["condition"]].append((p.mean_a, p.mean_b, p.diff / p.mean_a if p.mean_a else float("nan")))
        L.append(f"| {r['seed']} | {r['condition']} | {r['evolved_best']:.1f} | {p.mean_a:.1f} | {p.mean_b:.1f} | "
                 f"{_ci(p, 3)} | {100 * by[r['condition']][-1][2]:+.0f} % |")
    L += ["", "| | plain | robust | robust − plain | permutation p |", "|---|---|---|---|---|"]
    for j, what in ((0, "sim mean"), (1, "gantry mean"), (2, "relative transfer (gantry − sim)/sim")):
        a = np.array([x[j] for x in by["plain"]])
        b = np.array([x[j] for x in by["robust"]])
        if not (a.size and b.size):
            continue
        f = (lambda v: f"{100 * v:+.1f} %") if j == 2 else (lambda v: f"{v:.1f}")
        sd = lambda v: np.std(v, ddof=1) if v.size > 1 else float("nan")   # noqa: E731
        pval = permutation_test(list(b), list(a)) if a.size > 1 and b.size > 1 else float("nan")
        L.append(f"| {what} (mean ± s.d. over seeds) | {f(a.mean())} ± {f(sd(a)).lstrip('+')} | {f(b.mean())} ± "
                 f"{f(sd(b)).lstrip('+')} | {f(b.mean() - a.mean())} | {pval:.3g} |")
    L += ["", "The permutation test is two-sided, on the difference of the means over seeds (exact for these counts).", ""]
    L += _cross_check(path.parent / "full-camera" / "data.json")
    L += ["## Caveats", "",
          "- A champion is the best-ever individual of its run (`best.json`), picked on its worst of four noisy "
          "trials among thousands of evaluations, so its re-evaluated score is often far below its evolved best "
          "(the winner's curse): compare the columns *evolved best* and *sim mean* above. The transfer figures "
          "compare the same genotype on both backends, so they are not biased by it; the absolute scores are.",
          "- The gantry here is simulated: its camera renders the same scene model as the ray cast, so the eyes "
          "ingredient measures the optics (conical mirror, unwarp, the camera's resolution and noise), not real "
          "light; a real rig adds lighting, lens and mechanical error on top.",
          "- The simulated gantry has no touch board: its touch is the virtual model, which implements the sim's "
          "rules; " + ("on every trial here swapping it changed nothing." if not np.any(d.shapley("touch"))
                       else "the touch share above is what their differences (strike bookkeeping) cost."), ""]
    path.write_text("\n".join(L) + "\n")


def _cross_check(p: Path) -> list[str]:
    """A smaller run at the default bench's full camera size, if it was made (``--camera full``)."""
    if not p.is_file():
        return []
    data = json.loads(p.read_text())
    L = ["## Cross-check at the full camera size", "",
         f"`{data['command']}` ([full-camera/](full-camera/)): the same trials at 640×480.", "",
         "| winner | sim mean | gantry mean | gantry − sim [95% CI] | eyes share | motion share | camera − ray cast |",
         "|---|---|---|---|---|---|---|"]
    for r in data["winners"]:
        p_ = paired(r["sim"], r["gantry"])
        d = _decomposition([r]) if r.get("configurations") else None
        rd = r.get("receptor_diff")
        L.append(f"| {r['label']} | {p_.mean_a:.1f} | {p_.mean_b:.1f} | {_ci(p_, 3)} | "
                 + (f"{_ci(d.share('eyes'), 3)} | {_ci(d.share('motion'), 3)}" if d else "– | –")
                 + (f" | {rd['mean']:+.4f} (mean abs {rd['mean_abs']:.4f}) |" if rd else " | – |"))
    return L + [""]


if __name__ == "__main__":
    p = Path(sys.argv[1])
    write_report(json.loads(p.read_text()), p.with_name("report.md"))
