"""Every committed reach of a confirmed level, judged again by the bound rule on new trials.

The committed runs confirmed their levels by the ``point`` rule (``evolution.champions.
confirm_level``): a champion passed when its fitness on the level's own trials reached the
level, however many tries the stage had been refused before. This script finds every stage
in the runs folder that reached a confirmed level (a ``grouped.json`` record, or a stage of a
``curriculum.json`` with ``level_trials``), scores the champion its ``best.json`` names as the
confirmed one on ``--trials`` new trials (``rig run``'s own seeds, groups of 4, the level's
scale), and judges it as the ``bound`` rule would have judged the try that passed (try
k = refusals + 1: the one-sided lower bound at α_k = 5 % · 6/(π²k²)). A ``best.json`` that is not
the confirmed champion (runs made before the stage saved it) is named, not scored. Files
with the same champion (an arm's snapshot copies) are scored once.

What it is not: the bound rule run from the start. Under it the earlier tries would have been
judged by a lower bar than the k-th, and the stage would have gone on past a refused try,
so this says whether each reach would have stood, not what the arm would have reached.

Usage (from the repository root)::

    python reports/scripts/rejudge.py [--trials 128] [--seed 13] [--runs reports/curriculum/runs]
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

from fresh_level import GROUP
from sight_gain import trial_scores

RUNS = Path(__file__).resolve().parents[1] / "curriculum" / "runs"


def reaches(runs: Path) -> list[dict]:
    """Each confirmed reach: {"name", "best" (its best.json), "level", "refused", "confirmed"}."""
    from evolution.tasks import get_task
    out = []
    for rec in sorted(runs.glob("*/grouped.json")):
        d = json.loads(rec.read_text(encoding="utf-8"))
        if d.get("reached_at") is not None and d.get("level_trials") and d.get("confirmed") is not None:
            best = rec.parent / "run" / "best.json"
            task = json.loads(best.read_text(encoding="utf-8"))["info"]["task"]
            out.append({"name": rec.parent.name, "best": best, "level": get_task(task).level,
                        "refused": int(d.get("unconfirmed", 0)), "confirmed": d["confirmed"]})
    for plan in sorted(runs.glob("*/curriculum.json")):
        d = json.loads(plan.read_text(encoding="utf-8"))
        for i, st in enumerate(d["stages"]):
            if st.get("level_trials") and st.get("reached_at") is not None and st.get("confirmed") is not None:
                out.append({"name": f"{plan.parent.name}/{i + 1:02d}-{st['task']}",
                            "best": plan.parent / f"{i + 1:02d}-{st['task']}" / "best.json", "level": st["level"],
                            "refused": int(st.get("unconfirmed", 0)), "confirmed": st["confirmed"]})
    return out


def judge(reach: dict, worsts) -> dict:
    """``reach`` with its champion's new-trial fitness (an ``Interval`` over the groups'
    ``worsts``), the bound rule's value at its try, and the verdict."""
    from evolution.champions import level_bound
    from evolution.stats import mean_interval
    k = reach["refused"] + 1
    bound, alpha = level_bound(worsts, k)
    return {**reach, "fitness": mean_interval(worsts), "try": k, "alpha": alpha, "bound": bound,
            "verdict": "holds" if bound >= reach["level"] else "refused"}


def main(argv=None) -> None:
    import numpy as np
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=128)
    p.add_argument("--seed", type=int, default=13)
    p.add_argument("--runs", type=Path, default=RUNS)
    a = p.parse_args(argv)
    if a.trials % GROUP or a.trials < 2 * GROUP:
        p.error(f"--trials must be a multiple of {GROUP}, at least {2 * GROUP}")
    scored: dict[str, np.ndarray] = {}   # a champion's groups' worsts, by its file's hash
    print(f"| stage | level | refused before | confirmed on its trials | {a.trials} new trials [95 %] "
          f"| bound at its try (α) | bound rule |")
    print("|---|---|---|---|---|---|---|")
    held = judged = 0
    for r in reaches(a.runs):
        info = json.loads(r["best"].read_text(encoding="utf-8"))["info"]
        if "level_confirmed" not in info.get("selection", {}):
            print(f"| {r['name']} | {r['level']:g} | {r['refused']} | {r['confirmed']:.1f} | | "
                  f"| best.json is not the confirmed champion |")
            continue
        key = hashlib.sha256(r["best"].read_bytes()).hexdigest()
        same = key in scored
        if not same:
            scored[key] = np.asarray(trial_scores(r["best"], a.trials, a.seed), float).reshape(-1, GROUP).min(axis=1)
        j = judge(r, scored[key])
        if not same:
            judged += 1
            held += j["verdict"] == "holds"
        f = j["fitness"]
        print(f"| {r['name']}{' (the champion above)' if same else ''} | {r['level']:g} | {r['refused']} "
              f"| {r['confirmed']:.1f} | {f.mean:.1f} [{f.lo:.1f}, {f.hi:.1f}] | {j['bound']:.1f} "
              f"({j['alpha']:.2g}) | {j['verdict']} |")
    print(f"\n{held} of {judged} champions hold by the bound rule ({a.trials} new trials, seed {a.seed}).")


if __name__ == "__main__":
    main()
