"""Which shape a triangle-not-square champion goes to, trial by trial: the plain measure of
discrimination beside the score (``evolution.visual_tasks.first_shape``). The champion is
run on new trials (``rig run GENOTYPE --trials N --seed S --record``, the seeds
``fresh_level.py`` uses); each trial counts the shape it came to first, apart for the
trials with the shapes in their places (even) and swapped (odd). The share that went to
the triangle carries its Wilson 95 % interval; a robot that does not tell the shapes apart
goes to the triangle in about half its trials either way round.

Usage (from the repository root)::

    python reports/scripts/shape_choice.py [--trials 64] [--seed 11] [--swaps paired|independent] BEST.json [...]
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path


def shape_choices(genotype: Path, trials: int = 64, seed: int = 11, swaps: str | None = None) -> list[str]:
    """The first shape reached in each trial (``first_shape``), in trial order (the trials
    ``swaps``: ``sight_gain.swaps_flags``)."""
    return [shape for shape, _ in shape_trials(genotype, trials, seed, swaps)]


def shape_trials(genotype: Path, trials: int = 64, seed: int = 11, swaps: str | None = None) -> list[tuple]:
    """(first shape reached, trial score) for each trial, in trial order."""
    from sight_gain import swaps_flags
    from evolution.tasks import get_task
    from rig.scene import scene_from_dict

    from evolution.visual_tasks import first_shape

    info = json.loads(Path(genotype).read_text(encoding="utf-8")).get("info") or {}
    config = info.get("config") or {}
    task = config.get("experiment", {}).get("task", "").partition("+")[0]
    if not task.startswith("triangle-not-square"):    # the task, or one of its faded steps
        sys.exit(f"{genotype}: not a triangle-not-square champion")
    scene = scene_from_dict(config["scene"]) if "scene" in config else get_task(task).scene
    return [(first_shape(e.poses, scene), float(e.meta.trial_score))
            for e in recorded_trials(genotype, trials, seed, swaps_flags(swaps))]


def recorded_trials(genotype: Path, trials: int, seed: int, flags=()) -> list:
    """The episodes of ``rig run GENOTYPE --trials N --seed S --record`` (with ``flags``), in trial
    order; exits with rig run's last error line, or if a trial is missing."""
    from rig.record import read_episodes

    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "trials.mcap"
        r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "run", str(genotype),
                            "--trials", str(trials), "--seed", str(seed), "--record", str(rec), *flags],
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"rig run {genotype}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
        episodes = sorted(read_episodes(rec), key=lambda e: e.meta.trial)
    if len(episodes) != trials:
        sys.exit(f"rig run {genotype}: {len(episodes)} episodes recorded, {trials} expected")
    return episodes


def wired_eyes(net) -> list[int]:
    """The eyes of a ``controller.encoding.Network`` (0 .. n_eyes − 1, receptor order) from which a
    path of expressed links, normal or veto, leads to a motor unit (S1..S4): the receptors whose
    readings can move the robot at all. An eye wired only to units that reach no motor is left out."""
    into: dict[int, set[int]] = {}
    for src, dst in ((net.normal_src, net.normal_dst), (net.veto_src, net.veto_dst)):
        for s, d in zip(src.tolist(), dst.tolist()):
            into.setdefault(d, set()).add(s)
    seen, todo = set(net.output_units), list(net.output_units)
    while todo:
        for s in into.get(todo.pop(), ()):
            if s not in seen:
                seen.add(s)
                todo.append(s)
    first = net.n_inputs - net.n_eyes
    return [i for i in range(net.n_eyes) if first + i in seen]


def losses(scores, first, group: int = 4) -> dict:
    """Where a worst of ``group`` loses its score, from trial scores and first shapes in trial
    order: ``wrong``, the groups whose worst trial did not go to the triangle first; ``clean``,
    the groups all of whose trials did, and their worsts' mean (an ``evolution.stats.Interval``,
    None for fewer than two): the fitness the robot would have if it never chose wrong, at its
    own speed."""
    import numpy as np

    from evolution.stats import mean_interval
    x = np.asarray(scores, float).reshape(-1, group)
    right = (np.asarray(first) == "triangle").reshape(-1, group)
    wrong = int((~right[np.arange(len(x)), x.argmin(axis=1)]).sum())
    clean = x[right.all(axis=1)].min(axis=1)
    return {"groups": len(x), "wrong": wrong, "clean": len(clean),
            "clean_worst": mean_interval(clean) if len(clean) >= 2 else None}


def tally(choices: list[str]) -> dict:
    """Counts by arrangement (``placed``: even trials, ``swapped``: odd) and the triangle's share."""
    from evolution.stats import wilson_interval
    out = {"placed": Counter(choices[0::2]), "swapped": Counter(choices[1::2])}
    k, n = sum(c == "triangle" for c in choices), len(choices)
    out["triangle"] = (k, n, wilson_interval(k, n))
    return out


def loss_line(lo: dict) -> str:
    """``losses`` in words."""
    cw = lo["clean_worst"]
    clean = ("" if cw is None else f", their worst {cw.mean:.0f} [{cw.lo:.0f}, {cw.hi:.0f}] on average")
    return (f"of {lo['groups']} groups of 4, {lo['wrong']} had their worst trial go to the square first or to "
            f"neither; {lo['clean']} went to the triangle first in all four{clean}")


def main(argv=None) -> None:
    from sight_gain import genotype_args
    args = genotype_args(__doc__.split("\n\n")[0], argv, 64, 11)
    for g in args.genotypes:
        shapes, scores = zip(*shape_trials(g, args.trials, args.seed, args.swaps))
        t = tally(list(shapes))
        k, n, (lo, hi) = t["triangle"]
        side = "; ".join(f"{w}: triangle {t[w]['triangle']}, square {t[w]['square']}, neither {t[w]['neither']}"
                         for w in ("placed", "swapped"))
        print(f"{g}: to the triangle first in {k} of {n} trials ({k / n:.0%}, Wilson 95 % [{lo:.0%}, {hi:.0%}]); {side}")
        print("  " + loss_line(losses(scores, shapes)))


if __name__ == "__main__":
    main()
