"""The tables and figures of ``reports/curriculum/`` from the runs of ``curriculum_report.py run``.

Reads every ``runs/incremental-TAG-sSEED/curriculum.json`` and ``runs/scratch-TASK-sSEED``,
measures each task's degenerate panel and scripted controller (``evolution.panel``), and
writes ``report.md``, ``panel.json``, ``results.json`` and the figures.
"""

from __future__ import annotations

import csv
import functools
import json
import math
from pathlib import Path

import numpy as np

PANEL_SEEDS = range(7000, 7064)        # 64 trials: 16 fitness samples (worst of 4)


def _load(root: Path):
    from evolution.curriculum import Curriculum
    return Curriculum.load(root) if (root / "curriculum.json").exists() else None


def _seed_of(p: Path) -> int:
    return int(p.name.rsplit("-s", 1)[1])


def _entry(st) -> tuple:
    return (st.reached_at, st.best, st.generations, st.done, st.best_fresh, st.budget)


def gather(runs: Path, successions: dict, inc_prefix: str = "incremental", scratch_prefix: str = "scratch",
           first_stages: dict | None = None) -> dict:
    """Per succession and task: per seed, (generations to level or None, best noisy, generations
    run, done, best on fresh trials, budget), incrementally (``INC_PREFIX-TAG-sN``) and from
    scratch (``SCRATCH_PREFIX-TASK-sN``; for a task in ``first_stages``, the first stage of the
    runs ``first_stages[task]-sN``, which start from a random population)."""
    out = {}
    for tag, tasks in successions.items():
        inc = {t: {} for t in tasks}
        for d in sorted(runs.glob(f"{inc_prefix}-{tag}-s*"), key=_seed_of):
            cur = _load(d)
            if cur is None:
                continue
            for st in cur.stages:
                if st.generations:
                    inc[st.task][_seed_of(d)] = _entry(st)
        scratch = {t: {} for t in tasks}
        for t in tasks:
            if first_stages and t in first_stages:
                dirs, stage_of = runs.glob(f"{first_stages[t]}-s*"), t
            else:
                dirs, stage_of = runs.glob(f"{scratch_prefix}-{t}-s*"), None
            for d in sorted(dirs, key=_seed_of):
                cur = _load(d)
                if cur is not None and cur.stages[0].generations and stage_of in (None, cur.stages[0].task):
                    scratch[t][_seed_of(d)] = _entry(cur.stages[0])
        out[tag] = {"incremental": inc, "scratch": scratch}
    return out


SUCCESSION_TABLE = ("Generations to level per seed (the generation whose re-evaluated champion reached the level "
                    "on fresh trials — its worst of 4 averaged over two groups of 4 fresh trials, the level's own "
                    "scale (`evolution.curriculum`); — = not within the budget), incrementally (each task seeded "
                    "with the previous task's last population) and from scratch (a random population). Best = the "
                    "median over seeds of the best champion fitness on fresh trials (and the largest), then the "
                    "same of the best noisy fitness, the luckiest draw of each generation. The first task's "
                    "incremental run starts from a random population, so it is its own scratch run. Shares of "
                    "seeds carry their Wilson 95 % interval; the last column compares the two routes on the same "
                    "seeds: the seeds that reached the level only incrementally vs only from scratch, and the exact "
                    "sign-flip test's two-sided p.")


def succession_table(r: dict, tasks: list[str]) -> list[str]:
    """The rows of one succession's table (``gather``'s entry for it)."""
    from evolution.tasks import TASKS
    lines = ["| task | level | budget | incremental: reached, gens per seed | best (incr.) | "
             "scratch: reached, gens per seed | best (scratch) | incremental vs scratch |",
             "|---|---|---|---|---|---|---|---|"]
    for i, t in enumerate(tasks):
        inc, scr = r['incremental'][t], r['scratch'][t]
        sc, sb, pv = (_cell(scr), _best(scr), _paired(inc, scr)) if i else ("= incremental", "", "")
        lines.append(f"| {t} | {TASKS[t].level:g} | {_budget(inc)} | {_cell(inc)} | "
                     f"{_best(inc)} | {sc} | {sb} | {pv} |")
    return lines


def measure_panel(names) -> dict:
    from evolution.panel import panel
    from evolution.tasks import get_task
    res = {}
    for n in names:
        task = get_task(n)
        r = panel(task, seeds=PANEL_SEEDS, steps=300, trials=4)
        deg = {k: float(v.max()) for k, v in r.items() if k != "scripted"}
        worst = max(deg, key=deg.get)
        res[n] = {"level": task.level, "panel_max": deg[worst], "panel_max_by": worst, "panel": deg,
                  "scripted_median": float(np.median(r["scripted"])), "scripted_min": float(r["scripted"].min()),
                  "fraction": task.level / float(np.median(r["scripted"]))}
    return res


def _cell(entries: dict, budget_note: bool = True) -> str:
    """'k/n reached; generations g1 g2 ...' with '—' for a seed that did not reach the level."""
    if not entries:
        return "not run"
    seeds = sorted(entries)
    gens = [entries[s][0] for s in seeds]
    k = sum(g is not None for g in gens)
    unfinished = sum(1 for s in seeds if entries[s][0] is None and not entries[s][3])
    from evolution.stats import wilson_interval
    lo, hi = wilson_interval(k, len(seeds))
    txt = (f"{k}/{len(seeds)} [{100 * lo:.0f}%, {100 * hi:.0f}%]: "
           + " ".join("—" if g is None else str(g) for g in gens))
    if unfinished:
        txt += f" ({unfinished} still running when stopped)"
    return txt


def _paired(inc: dict, scratch: dict) -> str:
    """Incremental against scratch on the seeds both ran: how many reached the level only one
    way, and the exact sign-flip test's two-sided p over those seeds (``evolution.stats``)."""
    from evolution.stats import paired_permutation_test
    seeds = sorted(set(inc) & set(scratch))
    if not seeds:
        return ""
    a = [inc[s][0] is not None for s in seeds]
    b = [scratch[s][0] is not None for s in seeds]
    only_a = sum(x and not y for x, y in zip(a, b))
    only_b = sum(y and not x for x, y in zip(a, b))
    return f"{only_a} vs {only_b}, p = {paired_permutation_test(a, b):.2g}"


def _best(entries: dict) -> str:
    """The median over seeds of the best fitness on fresh trials (and its largest), then of
    the best noisy fitness, which overstates what the population can do."""
    if not entries:
        return ""
    seeds = sorted(entries)
    b = [entries[s][1] for s in seeds]
    f = [entries[s][4] for s in seeds if entries[s][4] is not None]
    fresh = f"{np.median(f):.3g} (max {max(f):.3g}); " if f else ""
    return fresh + f"noisy {np.median(b):.3g} (max {max(b):.3g})"


def _budget(entries: dict) -> str:
    b = sorted({e[5] for e in entries.values()})
    return "/".join(str(x) for x in b) if b else ""


def trajectory_figure(runs: Path, out: Path, tag: str, tasks: list[str], inc_prefix: str = "incremental") -> list[str]:
    """Each task's evolved best (from the incremental run of the seed that reached its level
    first, else the best one) driven for four trials from its task's start poses."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from controller import NetworkParams
    from evolution.episode import EpisodeSpec, run_batch
    from evolution.genotype import load_genotype
    from evolution.tasks import get_task
    from rig.interface import RobotParams
    from sim import SimParams, SimRig

    made = []
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 4.2), squeeze=False)
    for ax, name in zip(axes[0], tasks):
        task = get_task(name)
        scene = task.scene
        best_dir, best_key = None, None
        for d in runs.glob(f"{inc_prefix}-{tag}-s*"):
            cur = _load(d)
            if cur is None:
                continue
            for i, st in enumerate(cur.stages):
                if st.task == name and st.generations and (cur.run_dir(i).best.exists()):
                    key = (st.reached_at is not None, -(st.reached_at or 0), st.best)
                    if best_key is None or key > best_key:
                        best_key, best_dir = key, (cur.run_dir(i).best, _seed_of(d), st, cur.base)
        _draw_scene(ax, scene)
        if best_dir is None:
            ax.set_title(f"{name}: no run")
            continue
        g = load_genotype(best_dir[0])
        specs = [EpisodeSpec(0, t, 900 + t) for t in range(4)]
        base = best_dir[3]  # the run's own collision model and pose lattice, as its evolution scored it
        rig = SimRig(4, SimParams(robot=RobotParams(), wall_response=base.wall_response, pose_grid=base.pose_grid),
                     **task.backend_options)
        res = run_batch(rig, scene, [g], specs, steps=base.steps, fitness="e3", robot=RobotParams(),
                        network=NetworkParams(), record=True, task=task, distance_point=base.distance_point)
        rig.close()
        for e, sc in zip(res.episodes, res.scores):
            ax.plot(e.poses[:, 0], e.poses[:, 1], lw=1)
            ax.plot(e.poses[0, 0], e.poses[0, 1], "k>", ms=5)
        st = best_dir[2]
        ax.set_title(f"{name}\nseed {best_dir[1]}, trials {', '.join(f'{s:.0f}' for s in res.scores)}\n"
                     f"(level {task.level:g}; {'reached at gen ' + str(st.reached_at) if st.reached_at is not None else 'not reached'})",
                     fontsize=8)
        made.append(name)
    fig.tight_layout()
    fig.savefig(out / f"trajectories-{tag}.png", dpi=90)
    plt.close(fig)
    return made


def _draw_scene(ax, scene) -> None:
    import matplotlib.patches as mp
    a = scene.arena
    if a.shape == "circle":
        ax.add_patch(mp.Circle((0, 0), a.radius, fill=False, color="k"))
        h = a.radius
        ax.set_xlim(-h, h)
        ax.set_ylim(-h, h)
    else:
        ax.add_patch(mp.Rectangle((-a.width / 2, -a.depth / 2), a.width, a.depth, fill=False, color="k"))
        ax.set_xlim(-a.width / 2, a.width / 2)
        ax.set_ylim(-a.depth / 2, a.depth / 2)
    for o in scene.objects:
        if o.kind in ("cylinder", "mark"):
            ax.add_patch(mp.Circle((o.x, o.y), o.radius, color=str(0.3 + 0.5 * o.brightness), alpha=0.7))
            for p, q in zip(o.path, o.path[1:] + o.path[:1]):
                ax.plot([p[0], q[0]], [p[1], q[1]], ":", color="grey", lw=0.8)
        elif o.kind == "box":
            ax.add_patch(mp.Rectangle((o.x - o.width / 2, o.y - o.depth / 2), o.width, o.depth,
                                      angle=math.degrees(o.angle), rotation_point="center", color="grey"))
        else:
            ax.plot([o.x, o.x2], [o.y, o.y2], color="grey", lw=3)
    for sh in scene.shapes:
        tx, ty = -math.sin(sh.facing), math.cos(sh.facing)
        ax.plot([sh.x - tx * sh.width / 2, sh.x + tx * sh.width / 2], [sh.y - ty * sh.width / 2, sh.y + ty * sh.width / 2],
                color="orange", lw=5)
        ax.annotate(sh.kind, (sh.x, sh.y), fontsize=7, ha="center", color="darkorange",
                    xytext=(sh.x + 0.25 * math.cos(sh.facing), sh.y + 0.25 * math.sin(sh.facing)))
    ax.set_aspect("equal")
    ax.tick_params(labelsize=6)


def curriculum_figure(runs: Path, out: Path, tag: str, tasks: list[str], inc_prefix: str = "incremental") -> None:
    """Best fitness / level per generation along each seed's incremental run, a mark where
    each stage moved on (filled: reached its level; open: budget spent)."""

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    for d in sorted(runs.glob(f"{inc_prefix}-{tag}-s*"), key=_seed_of):
        cur = _load(d)
        if cur is None:
            continue
        x0, xs, ys = 0, [], []
        for i, st in enumerate(cur.stages):
            f = cur.run_dir(i).fitness_csv if hasattr(cur.run_dir(i), "fitness_csv") else cur.run_dir(i).root / "fitness.csv"
            if not Path(f).exists():
                break
            rows = list(csv.DictReader(Path(f).read_text().splitlines()))
            b = [float(r["best"]) / st.level for r in rows]
            gx = [x0 + int(r["generation"]) for r in rows]
            xs += gx
            ys += b
            if st.done and gx:
                ax.plot(gx[-1], b[-1], "o", ms=6, mfc="none" if st.reached_at is None else None, color="k")
            x0 += len(rows)
        ax.plot(xs, ys, lw=1, label=f"seed {_seed_of(d)}")
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_ylim(-0.5, 2.0)
    ax.set_xlabel("generation along the succession " + " → ".join(tasks))
    ax.set_ylabel("best fitness / task level")
    ax.legend(fontsize=7, ncol=4)
    ax.set_title(f"rig curriculum ({tag}): where each stage moved on (filled: level reached; open: budget spent)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / f"curriculum-{tag}.png", dpi=90)
    plt.close(fig)


def _elevated_bests(runs: Path, task_name: str, prefix: str = "elevated", record: str = "elevated.json") -> list:
    """(seed, record, optics of the best) of each ``PREFIX-TASK-sN`` stage run."""
    from evolution.genotype import load_genotype
    out = []
    for d in sorted(runs.glob(f"{prefix}-{task_name}-s*"), key=_seed_of):
        rec = json.loads((d / record).read_text()) if (d / record).exists() else {}
        if (d / "run" / "best.json").exists():
            out.append((_seed_of(d), rec, load_genotype(d / "run" / "best.json").decode_optics()))
    return out


def receptor_figure(runs: Path, out: Path, task_name: str = "triangle-not-square", elevated: bool = False,
                    prefix: str = "incremental-*", name: str = "", note: str = "",
                    variant: tuple[str, str] | None = None) -> int:
    """The evolved receptors' directions and fields of each seed's best at the shape task,
    drawn on the panorama a robot at the centre facing the triangle sees (sim ray caster);
    with ``elevated``, the bests of the stages whose receptors' elevations were genetic
    (``curriculum_report.py elevate``), each field drawn at its evolved elevation. ``prefix``
    picks the successions (``PREFIX-sN``), ``name`` the file, ``note`` goes in the title;
    ``variant`` (directory prefix, record file) draws the bests of those stage runs instead."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.patches as mp
    import matplotlib.pyplot as plt

    from evolution.genotype import load_genotype
    from evolution.tasks import get_task
    from sim.vision import cast_rays

    scene = get_task(task_name).scene
    az = np.linspace(-1.25 * math.pi, 1.25 * math.pi, 900)
    el = np.linspace(-0.45 * math.pi, 0.45 * math.pi, 200)
    A, E = np.meshgrid(az, el)
    pano = cast_rays(scene, 0.0, 0.0, 0.15, A, E)
    bests = []
    if elevated or variant:
        bests = [(seed, rec.get("reached_at"), o)
                 for seed, rec, o in _elevated_bests(runs, task_name, *(variant or ("elevated", "elevated.json")))]
    else:
        for d in sorted(runs.glob(f"{prefix}-s*"), key=_seed_of):
            cur = _load(d)
            if cur is None:
                continue
            for i, st in enumerate(cur.stages):
                if st.task == task_name and cur.run_dir(i).best.exists():
                    bests.append((_seed_of(d), st.reached_at, load_genotype(cur.run_dir(i).best).decode_optics()))
    if not bests:
        return 0
    fig, ax = plt.subplots(figsize=(11, 3.6))
    ax.imshow(pano, cmap="gray", origin="lower", extent=[-225, 225, -81, 81], aspect="auto", vmin=0, vmax=1)
    colours = plt.cm.tab10.colors
    for j, (seed, reached, o) in enumerate(bests):
        a = math.degrees(o.acceptance)
        for dirn, elev, width in zip(o.directions, o.elevation_array(), o.acceptance_array()):
            c = math.degrees(math.remainder(dirn, 2 * math.pi))
            e, w = math.degrees(elev), math.degrees(width)
            ax.add_patch(mp.Rectangle((c - w / 2, e - w / 2), w, w, fill=False, color=colours[j % 10], lw=1.2))
            ax.plot(c, e, "+", color=colours[j % 10])
        ax.plot([], [], color=colours[j % 10],
                label=f"seed {seed}: {o.count} eyes, α {'≤ ' if o.acceptances else ''}{a:.0f}°"
                      f"{' (reached)' if reached is not None else ''}")
    ax.set_xlim(-225, 225)
    ax.set_ylim(-90, 90)
    ax.set_xlabel("azimuth relative to the heading (°, left +); a robot at the centre faces the triangle (0°), "
                  "the square is behind it (±180°, drawn twice)", fontsize=8)
    ax.set_ylabel("elevation (°)")
    ax.legend(fontsize=6, loc="upper left", ncol=4)
    ax.set_title(f"Evolved receptor fields of each seed's best at {task_name}"
                 f"{', elevations genetic' if elevated else ''}{note}, on the panorama", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / (name or ("receptors-panorama-elevated.png" if elevated else "receptors-panorama.png")), dpi=90)
    plt.close(fig)
    return len(bests)


ARMS = (("elevated", "elevations genetic"), ("fields", "elevations and each receptor's width genetic"),
        ("narrowed2", "elevations genetic, every α set to 22.5° first (a test, run on the wide seeds)"))
"""The shape task's optics variants (``curriculum_report.py elevate [--fields | --narrow 2]``):
directory prefix, what changes."""


def _arm_runs(runs: Path, prefix: str, task_name: str) -> dict:
    """seed → (elevated.json record, generations run) for one arm's runs."""
    out = {}
    for d in sorted(runs.glob(f"{prefix}-{task_name}-s*"), key=_seed_of):
        f = d / "run" / "fitness.csv"
        rec = json.loads((d / "elevated.json").read_text()) if (d / "elevated.json").exists() else {}
        if f.exists():
            out[_seed_of(d)] = (rec, len(list(csv.DictReader(f.read_text().splitlines()))))
    return out


def _level_receptor_stage(runs: Path, task_name: str) -> dict:
    """seed → (generation that reached the level or None, generations run, α of the previous
    stage's best in degrees) for the incremental stage with level receptors, its continuation
    (``extend``) counted in. Where ``runs/regenerated/`` holds a seed's succession run again
    on this machine (the one the variants were seeded from, where it went its own way:
    README, "Same seed, same run"), that one is the seed's pair."""
    out = {}
    for d in sorted(runs.glob("incremental-gantry-s*"), key=_seed_of):
        home = runs / "regenerated" if (runs / "regenerated" / d.name).exists() else runs
        d = home / d.name
        cur = _load(d)
        i = next((i for i, st in enumerate(cur.stages) if st.task == task_name), None) if cur else None
        if i is None or not cur.stages[i].generations:
            continue
        st = cur.stages[i]
        reached, gens = st.reached_at, st.generations
        ext = home / f"extended-{task_name}-s{_seed_of(d)}" / "extended.json"
        if reached is None and ext.exists():
            e = json.loads(ext.read_text())
            reached, gens = e.get("reached_at"), e.get("generations", gens)
        prev = list(csv.DictReader((cur.run_dir(i - 1).root / "fitness.csv").read_text().splitlines()))
        out[_seed_of(d)] = (reached, gens, math.degrees(float(prev[-1]["best_acceptance"])))
    return out


def elevated_section(runs: Path, task_name: str = "triangle-not-square") -> list[str]:
    """The shape task run again from each seed's follow-target population with more of the
    receptors' placement genetic (``ARMS``), beside the same seeds' stage with level
    receptors (its 100 generations, then continued to 1000: ``extend``), and the acceptance
    angle each seed's lineage brought from the earlier stages."""
    from evolution.stats import paired_permutation_test, wilson_interval

    arms = {prefix: _arm_runs(runs, prefix, task_name) for prefix, _ in ARMS}
    if not any(arms.values()):
        return []
    level = _level_receptor_stage(runs, task_name)

    def reached_by(entry, budget):
        return entry is not None and entry <= budget

    out = [f"## `{task_name}`: the receptors placed on the panorama", "",
           "The shape task again, from each seed's own follow-target population (the same generation 0 as the "
           "incremental stage), with more of the receptors' placement under genetic control: their elevations "
           "(genotype format 3: each axis −22.5° to +19.7° in 2.8° steps), and in the second variant each "
           "receptor's own acceptance angle too (format 4). Every receptor starts level and as wide as before, so "
           "generation 0 is the same robots. The experiment is otherwise the incremental stage's; a level counts "
           "as reached as the curriculum judges it (the champion on fresh trials). Beside them, the same seeds' "
           "stage with level receptors: its 100 generations, then its continuation to 1000.", ""]
    budgets = sorted({max((g for _, g in a.values()), default=0) for a in arms.values() if a} | {1000})
    for budget in budgets:
        base = [s for s in sorted(level)]
        b_hits = [reached_by(level[s][0], budget) for s in base]
        line = [f"- **Within {budget} generations**: level receptors {sum(b_hits)} of {len(base)}"]
        for prefix, what in ARMS:
            a = arms[prefix]
            ran = max((g for rec, g in a.values() if rec.get("reached_at") is None), default=budget)
            seeds = [s for s in base if s in a]
            if not seeds or ran < budget:       # an arm is counted only at budgets all its seeds had
                continue
            hits = [reached_by(a[s][0].get("reached_at"), budget) for s in seeds]
            paired = [reached_by(level[s][0], budget) for s in seeds]
            lo, hi = wilson_interval(sum(hits), len(seeds))
            only = sum(x and not y for x, y in zip(hits, paired))
            line.append(f"{what}: {sum(hits)} of {len(seeds)} [Wilson 95 % {100 * lo:.0f}%, {100 * hi:.0f}%] "
                        f"({only} seed{'' if only == 1 else 's'} only with it, "
                        f"{sum(y and not x for x, y in zip(hits, paired))} only without; sign-flip p = "
                        f"{paired_permutation_test(hits, paired):.2g})")
        out.append("; ".join(line) + ".")
    narrow = [s for s in level if level[s][2] <= 60]
    wide = [s for s in level if level[s][2] > 60]

    def any_arm(s):  # the variants every seed had (not the narrowing test)
        return level[s][0] is not None or any(s in arms[p] and arms[p][s][0].get("reached_at") is not None
                                             for p, _ in ARMS if not p.startswith("narrowed"))

    out += ["", f"- **By the acceptance angle the lineage brought** (the follow-target champion's α): of the "
            f"{len(narrow)} seeds whose α was at most 60°, {sum(map(any_arm, narrow))} reached the level in some "
            f"variant; of the {len(wide)} whose α was wider (101° to 169°), {sum(map(any_arm, wide))}. "
            f"{_fisher_line(sum(map(any_arm, narrow)), len(narrow), sum(map(any_arm, wide)), len(wide))} "
            "A hypothesis, not a finding: the 60° split was chosen after seeing these runs, and each seed counts "
            "as reached if any of its variants (not counting the narrowing test) did."]
    for prefix, what in ARMS:
        if prefix.startswith("narrowed") and arms[prefix]:
            a = arms[prefix]
            k = sum(a[s][0].get("reached_at") is not None for s in a)
            out.append(f"- **The test of it** ({what}): {k} of {len(a)} wide seeds reached the level within "
                       f"{max(g for _, g in a.values())} generations.")
    out += ["",
            "| seed | α brought (°) | level receptors: reached at | generations | "
            + " | ".join(f"{what}: reached at | generations | best on fresh trials" for _, what in ARMS) + " |",
            "|---|---|---|---|" + "---|---|---|" * len(ARMS)]
    for s in sorted(level):
        r, g, alpha = level[s]
        cells = [str(s), f"{alpha:.0f}", "—" if r is None else str(r), str(g)]
        for prefix, _ in ARMS:
            if s in arms[prefix]:
                rec, gens = arms[prefix][s]
                fresh = rec.get("best_fresh")
                cells += ["—" if rec.get("reached_at") is None else str(rec["reached_at"]), str(gens),
                          "" if fresh is None else f"{fresh:.3g}"]
            else:
                cells += ["not run", "", ""]
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    return out


def _stage_cell(st) -> list[str]:
    """reached at, generations run, best on fresh trials, for one curriculum stage."""
    if st is None or not st.generations:
        return ["not run", "", ""]
    return ["—" if st.reached_at is None else str(st.reached_at), str(st.generations),
            "" if st.best_fresh is None else f"{st.best_fresh:.3g}"]


def _arm_curricula(runs: Path, prefix: str) -> dict:
    """seed → Curriculum for the runs ``PREFIX-sSEED``."""
    curs = {_seed_of(d): _load(d) for d in sorted(runs.glob(f"{prefix}-s*"), key=_seed_of)}
    return {s: c for s, c in curs.items() if c is not None}


def _reached(cur, task: str, budget: int) -> bool | None:
    """Whether ``cur``'s stage ``task`` reached its level within ``budget`` (None: no such stage)."""
    st = next((st for st in cur.stages if st.task == task), None)
    if st is None or not st.generations:
        return None
    return st.reached_at is not None and st.reached_at < budget


def _paired_line(a: dict, b: dict, what: str) -> str:
    """'x of n here against y of n for WHAT (only here, only there; sign-flip p)' for
    seed → bool dicts on their common seeds."""
    from evolution.stats import paired_permutation_test
    seeds = [s for s in sorted(a) if s in b and a[s] is not None and b[s] is not None]
    if not seeds:
        return ""
    x, y = [a[s] for s in seeds], [b[s] for s in seeds]
    return (f"{sum(x)} of {len(seeds)} against {sum(y)} of {len(seeds)} for {what} "
            f"({sum(p and not q for p, q in zip(x, y))} only here, {sum(q and not p for p, q in zip(x, y))} "
            f"only there; sign-flip p = {paired_permutation_test(x, y):.2g})")


TOLEVEL_ARMS = (("tolevel-gantry", None, "Without `wander`, each stage given longer"),
                ("tolevel-wander-gantry", "tolevel-gantry", "After `wander`, each stage given longer"),
                ("pop40-wander-gantry", "tolevel-wander-gantry",
                 "After `wander`, each stage given longer, population 40 (the paper's)"),
                ("confirmed-wander-gantry", "tolevel-wander-gantry",
                 "After `wander`, each stage given longer, each level confirmed on 32 fresh trials of its own"))
TOLEVEL_NAMES = {"tolevel-gantry": "the same budgets without `wander`",
                 "tolevel-wander-gantry": "the same budgets after `wander` with population 30"}
"""The successions run with a budget per stage (``curriculum_report.py run --budgets ...
--name tolevel``): directory prefix, the arm it is paired with beside the committed
succession, what it changes."""


def tolevel_section(runs: Path, gains: bool = True, out_dir: Path | None = None) -> list[str]:
    """The gantry succession run again with a longer budget per stage, and once more after
    the paper's first task (``TOLEVEL_ARMS``): each stage given time to reach its level, so a
    lineage that moves on has (in more seeds) learnt what the stage teaches. Beside each, on
    the same seeds, the committed succession (100 generations a stage; the shape stage
    continued to 1000) and the arm it is paired with; and each follow-target champion's gain
    from sight (``sight_gain``, paired by trial)."""
    from evolution.stats import wilson_interval

    arms = {p: _arm_curricula(runs, p) for p, _, _ in TOLEVEL_ARMS}
    if not any(arms.values()):
        return []
    out = ["## Succession `gantry` with each stage given time to reach its level", "",
           "The committed succession's experiment and seeds, with a budget per stage long enough for a stage "
           "to reach its level before the lineage moves on (`rig curriculum --budget A,F,T`; the report script's "
           "`run --successions gantry --scratch '' --budgets 400,200,1000 --name tolevel`), and the same after "
           "the paper's first task, `wander` (`--successions wander-gantry --budgets 40,400,200,1000`), so that "
           "a lineage can move and keep off the walls before it must see, and that once more with the paper's "
           "population of 40 rather than 30 (`--successions wander-gantry --budgets 40,400,200,1000 --population 40 "
           "--name pop40`), and once more with each level confirmed before a stage moves on: a champion whose "
           "re-evaluated fitness reaches the level is scored on 32 fresh trials drawn for that alone, and the stage "
           "reaches its level only if that score does too (`--level-trials 32 --name confirmed`; "
           "`evolution.curriculum`). A stage still moves on at its level. "
           "Without `wander`, a seed's first 100 generations are its committed approach-target stage's, run "
           "again on this machine. Each comparison pairs the same seeds.", ""]
    wander = arms.get("tolevel-wander-gantry")
    if wander:
        tasks = [st.task for st in next(iter(wander.values())).stages]
        r = gather(runs, {"wander-gantry": tasks}, inc_prefix="tolevel", scratch_prefix="tolevel-scratch",
                   first_stages={"approach-target": "tolevel-gantry"})["wander-gantry"]
        missing = [t for t in tasks[2:] if not r["scratch"][t]]
        how = ("(`run --successions wander-gantry --no-incremental --scratch follow-target,triangle-not-square "
               "--budgets 40,400,200,1000 --name tolevel`)")
        out += ["**After `wander`, incrementally and from scratch.** " + SUCCESSION_TABLE
                + " From scratch, `approach-target` is the first stage of the runs without `wander` (a random "
                "population, 400 generations). "
                + (f"The other tasks' scratch runs at these budgets {how} were not made for this report, for "
                   "machine time; at 100 generations from scratch, `follow-target` reached its level in 2 of 8 "
                   "seeds and `triangle-not-square` in 0 of 8 (the committed table above)." if missing else
                   f"The other tasks' scratch runs have the same budgets as their incremental stages {how}."), ""]
        out += succession_table(r, tasks) + [""]
        if out_dir is not None:
            try:
                curriculum_figure(runs, out_dir, "wander-gantry", tasks, inc_prefix="tolevel")
                trajectory_figure(runs, out_dir, "wander-gantry", tasks, inc_prefix="tolevel")
                receptor_figure(runs, out_dir, prefix="tolevel-wander-gantry", name="receptors-panorama-wander.png",
                                note=" (after wander, each stage to its level)")
                out += ["![curriculum wander-gantry](curriculum-wander-gantry.png)", "",
                        "![trajectories wander-gantry](trajectories-wander-gantry.png)", "",
                        "![receptors after wander](receptors-panorama-wander.png)", ""]
            except Exception as e:                               # a figure must not lose the tables
                out += [f"(figures failed: {e})", ""]
    level = _level_receptor_stage(runs, "triangle-not-square")
    for prefix, against, what in TOLEVEL_ARMS:
        curs = arms[prefix]
        if not curs:
            continue
        first = next(iter(curs.values()))
        tasks, budgets = [st.task for st in first.stages], [st.budget for st in first.stages]
        out.append(f"**{what}** (budgets " + ", ".join(f"{t} {b}" for t, b in zip(tasks, budgets)) + "):")
        for i, t in enumerate(tasks):
            here = max(c.stages[i].budget for c in curs.values())
            hit = {s: _reached(c, t, here) for s, c in curs.items()}
            k, n = sum(bool(v) for v in hit.values()), len(hit)
            lo, hi = wilson_interval(k, n)
            running = sum(1 for c in curs.values() if not c.stages[i].done)
            line = (f"- `{t}`: {k} of {n} reached the level within {here} generations "
                    f"[Wilson 95 % {100 * lo:.0f}%, {100 * hi:.0f}%]" + (f" ({running} still running)" if running else ""))
            pairs = []
            if t == "triangle-not-square":                  # the committed stage, continued to 1000
                common = min(here, 1000)
                pairs.append(_paired_line({s: _reached(c, t, common) for s, c in curs.items()},
                                          {s: r is not None and r < common for s, (r, _, _) in level.items()},
                                          f"the committed succession, within {common}"))
            if against and arms.get(against):
                other_arm = arms[against]
                there = max((c.stages[j].budget for c in other_arm.values() for j, st in enumerate(c.stages)
                             if st.task == t), default=0)
                if there:
                    common = min(here, there)
                    pairs.append(_paired_line({s: _reached(c, t, common) for s, c in curs.items()},
                                              {s: _reached(c, t, common) for s, c in other_arm.items()},
                                              f"{TOLEVEL_NAMES[against]}, within {common}"))
            pairs = [p for p in pairs if p]
            out.append(line + ("; " + "; ".join(pairs) if pairs else "") + ".")
        gain, alpha = {}, {}
        if "follow-target" in tasks:
            i = tasks.index("follow-target")
            for s, c in curs.items():
                if c.stages[i].done and c.run_dir(i).best.exists():
                    alpha[s] = _alpha_brought(c.run_dir(i).root)
                    if gains:
                        gain[s] = sight_gain(c.run_dir(i).best)["gain"]
        again, choice = {}, {}
        if gains and "triangle-not-square" in tasks:
            i = tasks.index("triangle-not-square")
            for s, c in curs.items():
                if c.stages[i].done and c.run_dir(i).best.exists():
                    again[s] = fresh_level(c.run_dir(i).best)
                    choice[s] = shape_choice(c.run_dir(i).best)
        out += _hypothesis_lines(curs, alpha, gain)
        out += _again_line(curs, again)
        out += _confirmation_line(curs, tasks)
        out += ["", "| seed | " + " | ".join(f"{t}: reached at | generations | best on fresh trials" for t in tasks)
                + " | α brought (°) | follow-target champion's gain from sight [95 %] "
                "| shape champion on 64 new trials [95 %] | to the triangle first [Wilson 95 %] |",
                "|---|" + "---|---|---|" * len(tasks) + "---|---|---|---|"]
        for s in sorted(curs):
            cells = [str(s)] + [c for st in curs[s].stages for c in _stage_cell(st)]
            g, a = gain.get(s), again.get(s)
            cells.append("" if s not in alpha else f"{alpha[s]:.0f}")
            cells.append("" if g is None else f"{g.mean:+.0f} [{g.lo:+.0f}, {g.hi:+.0f}]")
            cells.append("" if a is None else f"{a.mean:.0f} [{a.lo:.0f}, {a.hi:.0f}]")
            cells.append("" if s not in choice else _choice_cell(choice[s]))
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    out += ["The gain from sight: the follow-target champion's mean score on follow-target over 32 trials "
            "(`--seed 5`), minus the same genotype's made blind on the same starts; paired Student-t 95 % "
            "interval (`reports/scripts/sight_gain.py`). The shape champion on 64 new trials: the stage's saved "
            "best (`best.json`: the champion of the generation that reached the level, or the best re-evaluated "
            "one) on 64 trials of `rig run`'s own seeds (`--seed 11`), the worst of each group of 4 averaged over "
            "the 16 groups, the level's own scale, with its Student-t 95 % interval "
            "(`reports/scripts/fresh_level.py`). To the triangle first: of the same 64 trials, those in which the "
            "robot came within 0.3 m of the triangle's front point before the square's "
            "(`reports/scripts/shape_choice.py`); a robot blind to the difference scores about half. Without confirmation the curriculum judges each generation's "
            "re-evaluated champion on 8 fresh trials (2 groups of 4), the best of 3 on those same trials, so over "
            "hundreds of generations the first estimate at or above the level is the luckiest of many: a stage "
            "that reached its level that way has shown that estimate, not a champion of that fitness.", ""]
    return out


def _again_line(curs: dict, again: dict, task: str = "triangle-not-square") -> list[str]:
    """How the shape champions score on 64 new trials against the curriculum's judgment."""
    if not again:
        return []
    level = next(st.level for st in curs[next(iter(again))].stages if st.task == task)
    hit = {s: _reached(curs[s], task, 10 ** 9) for s in again}
    reached = [s for s in sorted(again) if hit[s]]
    above = [s for s in sorted(again) if again[s].mean >= level]
    clear = [s for s in sorted(again) if again[s].lo >= level]
    top = max(again.values(), key=lambda iv: iv.mean)
    return [f"- *The shape champions on 64 new trials* (independent of every choice the run made): "
            f"{len(above)} of {len(again)} score at or above the level of {level:.0f} "
            f"({len(clear)} with the whole 95 % interval above it; the highest {top.mean:.0f} "
            f"[{top.lo:.0f}, {top.hi:.0f}]), against {len(reached)} of {len(again)} that the curriculum judged "
            f"to have reached it."]


def _confirmation_line(curs: dict, tasks: list[str]) -> list[str]:
    """For an arm whose levels were confirmed: per task, the tries its level's own trials refused."""
    trials = {st.level_trials for c in curs.values() for st in c.stages}
    if trials == {0}:
        return []
    parts = []
    for i, t in enumerate(tasks):
        refused = sum(c.stages[i].unconfirmed for c in curs.values())
        tried = [s for s, c in curs.items() if c.stages[i].unconfirmed or c.stages[i].confirmed is not None]
        parts.append(f"`{t}` {refused} refused in {len(tried)} seed{'' if len(tried) == 1 else 's'}")
    return [f"- *Confirmation* (levels confirmed on {', '.join(map(str, sorted(trials)))} trials of their own): "
            "the generations whose re-evaluated champion reached the level and whose own trials did not, "
            + "; ".join(parts) + "."]


CONFIRMED_PAPER = "confirmed-paper"
"""The paper succession run again with each level judged by the ``best`` rule on 128 trials of
its own (``curriculum_report.py run --successions paper --name confirmed --level-rule best
--level-trials 128 --scratch ''``): ``confirmed_paper_section``."""


def confirmed_paper_section(runs: Path, prefix: str = CONFIRMED_PAPER, base: str = "incremental-paper") -> list[str]:
    """The paper succession with each level judged as a plan made now judges it, beside the
    committed succession (judged on the champion's 8 re-evaluation trials, every generation),
    seed for seed: per task, the seeds that reached the level, the tries refused, and the
    best fitness on fresh trials."""
    from evolution.stats import wilson_interval

    curs, committed = _arm_curricula(runs, prefix), _arm_curricula(runs, base)
    if not curs:
        return []
    first = next(iter(curs.values()))
    tasks = [st.task for st in first.stages]
    trials = sorted({st.level_trials for c in curs.values() for st in c.stages})
    rules = sorted({st.level_rule for c in curs.values() for st in c.stages})
    out = ["## Succession `paper` with each level judged on trials of its own", "",
           "The committed succession's experiment, seeds and budgets (40 generations a stage), with one change: a "
           f"stage reaches its level only when a new best, chosen and kept on the level's scale, passes the `{rules[0]}` "
           f"rule on {', '.join(map(str, trials))} fresh trials drawn for that alone: the lower confidence bound of its "
           "fitness, its error spent over the stage's tries (`evolution.champions.confirm_level`; "
           "`python reports/scripts/curriculum_report.py run --successions paper --name confirmed --level-rule best "
           "--level-trials 128 --scratch ''`). The committed succession moved on when a generation's champion "
           "reached the level on its 8 re-evaluation trials, tried every generation: a champion below the level "
           "passes such a try by luck, the more often the more generations it is tried. Each comparison pairs the "
           "same seeds; a stage of either arm starts from its own previous stage's population, so after the first "
           "stage whose reach differs the two arms' populations differ.", ""]
    for i, t in enumerate(tasks):
        here = max(c.stages[i].budget for c in curs.values())
        hit = {s: _reached(c, t, here) for s, c in curs.items()}
        k, n = sum(bool(v) for v in hit.values()), len(hit)
        lo, hi = wilson_interval(k, n)
        refused = sum(c.stages[i].unconfirmed for c in curs.values())
        fresh = [c.stages[i].best_fresh for c in curs.values() if c.stages[i].best_fresh is not None]
        line = (f"- `{t}`: {k} of {n} reached the level within {here} generations [Wilson 95 % {100 * lo:.0f}%, "
                f"{100 * hi:.0f}%], {refused} tr{'y' if refused == 1 else 'ies'} refused"
                + (f"; best on fresh trials, median {np.median(fresh):.3g}" if fresh else ""))
        pair = _paired_line(hit, {s: _reached(c, t, here) for s, c in committed.items()},
                            "the committed succession, judged on 8 re-evaluation trials")
        out.append(line + ("; " + pair if pair else "") + ".")
    out += ["", "| seed | " + " | ".join(f"{t}: reached at | generations | best on fresh trials" for t in tasks) + " |",
            "|---|" + "---|---|---|" * len(tasks)]
    for s in sorted(curs):
        out.append("| " + " | ".join([str(s)] + [c for st in curs[s].stages for c in _stage_cell(st)]) + " |")
    return out + [""]


@functools.lru_cache(maxsize=None)   # the to-level champions are scored in two sections: once is enough
def fresh_level(path, swaps=None, trials: int = 64):
    from fresh_level import fresh_level as level
    return level(path, trials=trials, swaps=swaps)


def _alpha_brought(run_root: Path) -> float:
    """The acceptance angle (degrees) of a stage's last best: what its lineage takes on."""
    rows = list(csv.DictReader((run_root / "fitness.csv").read_text().splitlines()))
    return math.degrees(float(rows[-1]["best_acceptance"]))


def _hypothesis_lines(curs: dict, alpha: dict, gain: dict, task: str = "triangle-not-square") -> list[str]:
    """The two candidates the committed succession left (``elevated_section``: the stuck seeds
    brought a field wider than 60°; their lineages barely used their eyes), stated before these
    runs and so tested on them: Fisher's exact test of reaching ``task``'s level by α ≤ 60°
    against wider, and the exact Mann–Whitney test (``evolution.stats.rank_test``)
    of the follow-target champions' gains from sight, seeds that reached against seeds that
    did not."""
    from evolution.stats import rank_test
    hit = {s: _reached(c, task, 10 ** 9) for s, c in curs.items()}
    hit = {s: h for s, h in hit.items() if h is not None and all(st.done for st in curs[s].stages)}
    out = []
    seeds = [s for s in sorted(hit) if s in alpha]
    if seeds:
        narrow = [s for s in seeds if alpha[s] <= 60]
        wide = [s for s in seeds if alpha[s] > 60]
        kn, kw = sum(hit[s] for s in narrow), sum(hit[s] for s in wide)
        out.append(f"- *The field the lineage brought* (a test of the committed succession's hypothesis, "
                   f"its 60° split fixed before these runs): of {len(narrow)} seeds with α ≤ 60°, {kn} reached "
                   f"the `{task}` level; of {len(wide)} with α wider, {kw}. "
                   + _fisher_line(kn, len(narrow), kw, len(wide)))
    seeds = [s for s in sorted(hit) if s in gain]
    yes, no = [gain[s].mean for s in seeds if hit[s]], [gain[s].mean for s in seeds if not hit[s]]
    if yes and no:
        p = rank_test(yes, no)
        out.append(f"- *The use of sight the lineage brought* (the same, for the other candidate): the "
                   f"follow-target champions' gains from sight were {', '.join(f'{v:+.0f}' for v in sorted(yes))} "
                   f"in the {len(yes)} seeds that reached the `{task}` level and "
                   f"{', '.join(f'{v:+.0f}' for v in sorted(no))} in the {len(no)} that did not (exact "
                   f"Mann–Whitney, two-sided: p = {p:.2g}).")
    return out


def sight_gain(path):
    from sight_gain import sight_gain as gain
    return gain(path)


def _fisher_line(k1: int, n1: int, k2: int, n2: int) -> str:
    """Fisher's exact test (two-sided) of k1/n1 against k2/n2, as a sentence."""
    from math import comb
    total, hits = n1 + n2, k1 + k2

    def prob(k):
        return comb(n1, k) * comb(n2, hits - k) / comb(total, hits)

    ks = range(max(0, hits - n2), min(n1, hits) + 1)
    p0 = prob(k1)
    p = sum(prob(k) for k in ks if prob(k) <= p0 + 1e-12)
    return f"Fisher's exact test, two-sided: p = {p:.2g}."


EXTENDED_TRIALS = 128
"""New trials each extended stage's saved best is scored on (``extended_section``)."""


def extended_section(runs: Path, again: bool = True) -> list[str]:
    """The incremental stages that did not reach their level, continued for longer
    (``curriculum_report.py extend``), judged on fresh trials as the curriculum judges; beside
    each (``again``), the run's saved best scored on ``EXTENDED_TRIALS`` new trials on the
    level's scale (``fresh_level.py``), the plain check of a reach judged on 8 trials a try."""
    from evolution.tasks import get_task

    by_task: dict = {}
    for d in sorted(runs.glob("extended-*-s*"), key=_seed_of):
        task = d.name[len("extended-"):].rsplit("-s", 1)[0]
        variant, _, rest = task.partition("-")
        if variant.startswith("elite") and rest:
            task = f"{rest} (with {variant[5:]} elite, not in the paper)"
        rows = list(csv.DictReader((d / "fitness.csv").read_text().splitlines()))
        rec = json.loads((d / "extended.json").read_text()) if (d / "extended.json").exists() else {}
        if rows:
            by_task.setdefault(task, []).append((_seed_of(d), rows, rec, d))
    out = []
    for task, runs_ in by_task.items():
        level = get_task(task.split(" ")[0]).level
        scored = {seed: _extended_again(d) for seed, _, _, d in runs_} if again else {}
        out += [f"## `{task.split(' ')[0]}` continued to {max(len(r) for _, r, _, _ in runs_)} generations"
                + task.partition(" ")[2].replace("(", ", ").replace(")", ""), "",
                "Each seed's incremental stage that had not reached the level within its budget, continued (a copy) "
                "until its champion reached the level on fresh trials: the generation that did (— none), the best "
                "champion fitness on fresh trials, the best noisy fitness, and the population's median fitness "
                "over its last 5 generations"
                + (f"; and the run's saved best (`best.json`, kept by the run's challenge rule) on {EXTENDED_TRIALS} "
                   "new trials, the mean of its groups' worsts with its Student-t 95 % interval "
                   f"(`python reports/scripts/fresh_level.py --trials {EXTENDED_TRIALS} BEST.json`), against the "
                   f"level of {level:g}." if again else "."), ""]
        if scored:
            reached = [seed for seed, _, rec, _ in runs_ if rec.get("reached_at") is not None]
            above = [seed for seed, a in scored.items() if a is not None and a.lo >= level]
            mean_above = [seed for seed, a in scored.items() if a is not None and a.mean >= level]
            out += [f"Reached as the curriculum judges: {len(reached)} of {len(runs_)}. On the new trials, the saved "
                    f"best's mean at or above the level in {len(mean_above)} of {len(runs_)}, its interval wholly "
                    f"above it in {len(above)} of {len(runs_)}.", ""]
        out += ["| seed | generations | reached (fresh trials) | best on fresh trials | best noisy | median of the last 5 "
                "generations' medians |" + (f" saved best on {EXTENDED_TRIALS} new trials [95 %] |" if again else ""),
                "|---|---|---|---|---|---|" + ("---|" if again else "")]
        for seed, rows, rec, _ in runs_:
            best = [float(r["best"]) for r in rows]
            reached = rec.get("reached_at")
            fresh = rec.get("best_fresh")
            med = float(np.median([float(r["median"]) for r in rows[-5:]]))
            a = scored.get(seed)
            tail = ("" if not again else " " + ("" if a is None else f"{a.mean:.3g} [{a.lo:.3g}, {a.hi:.3g}]") + " |")
            out.append(f"| {seed} | {len(rows)} | {'—' if reached is None else reached} | "
                       f"{'' if fresh is None else f'{fresh:.3g}'} | {max(best):.3g} | {med:.3g} |" + tail)
        out.append("")
    return out


def _extended_again(run_root: Path):
    """An extended stage's saved best on ``EXTENDED_TRIALS`` new trials (an Interval), or None
    without one."""
    best = run_root / "best.json"
    return fresh_level(best, trials=EXTENDED_TRIALS) if best.exists() else None


GROUPED_ARMS = (
    ("grouped4", "four groups of 4 trials a generation", 500, "regroup triangle-not-square 500 --groups 4", None,
     None),
    ("grouped4-elevated", "four groups of 4 trials a generation, the receptors' elevations genetic", 500,
     "regroup triangle-not-square 500 --groups 4 --elevation", None, None),
    ("grouped1-eyes", "a test: every robot given the seeing rule's eyes first (still genetic), one worst of 4 "
     "a generation", 1000, "regroup triangle-not-square 1000 --groups 1 --eyes", None, None),
    ("paired-grouped1-elevated", "the trials paired (each swapped trial its partner's start, half turned), the "
     "receptors' elevations genetic, one worst of 4 a generation", 1000,
     "regroup triangle-not-square 1000 --groups 1 --elevation --paired", "paired", None),
    ("paired-grouped1-eyes", "a test: the trials paired, every robot given the seeing rule's eyes first (still "
     "genetic), one worst of 4 a generation", 1000, "regroup triangle-not-square 1000 --groups 1 --eyes --paired",
     "paired", "grouped1-eyes"),
    ("paired-grouped2-elevated", "the trials paired, the receptors' elevations genetic, two groups of 4 trials a "
     "generation (the mean of their worsts)", 1000, "regroup triangle-not-square 1000 --groups 2 --elevation --paired",
     "paired", "paired-grouped1-elevated"),
    ("paired-grouped2-eyes", "a test: the trials paired, every robot given the seeing rule's eyes first (still "
     "genetic), two groups of 4 trials a generation (the mean of their worsts)", 1000,
     "regroup triangle-not-square 1000 --groups 2 --eyes --paired", "paired", "paired-grouped1-eyes"),
    ("paired-grouped1-scratch-eyes", "a test: the trials paired, generation 0 random networks given the seeing "
     "rule's eyes (still genetic), one worst of 4 a generation", 1000,
     "regroup triangle-not-square 1000 --groups 1 --random-networks --paired", "paired", "paired-grouped1-eyes"),
    ("paired-prestage-eyes", "a test: the trials paired, every robot given the seeing rule's eyes (still genetic) "
     "and evolved on approach-target first (to its level, confirmed, or 200 generations), one worst of 4 a "
     "generation", 1000, "prestage approach-target 200 triangle-not-square 1000 --eyes --paired", "paired",
     "paired-grouped1-eyes"),
    ("paired-fade-eyes", "a test: the trials paired, every robot given the seeing rule's eyes (still genetic) and "
     "evolved first on two faded steps, the square drawn at brightness 0.5, then 0.75 (each to its level, "
     "confirmed, or 150 generations), one worst of 4 a generation", 1000,
     "prestage triangle-not-square-50,triangle-not-square-75 150 triangle-not-square 1000 --name fade --eyes --paired",
     "paired", "paired-grouped1-eyes"),
    ("paired-grouped1-side-eyes", "a test: the trials paired, every robot given the side-eyed rule's six receptors "
     "first (a pair ahead, a pair on each side; still genetic), one worst of 4 a generation", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes --paired", "paired", "paired-grouped1-eyes"),
    ("paired-grouped1-side-eyes-held", "a test: the side-eyes arm with the receptor count held by mutation "
     "(`Experiment.hold_receptor_count`): every robot keeps the six receptors, their directions still genetic", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes --hold-count --paired", "paired",
     "paired-grouped1-side-eyes"),
    ("paired-grouped1-side-eyes-fixed", "a test: the side-eyes arm with the whole optics held by mutation "
     "(`Experiment.hold_optics`): every robot keeps the side-eyed rule's six receptors exactly, only the networks "
     "evolve", 1000, "regroup triangle-not-square 1000 --groups 1 --side-eyes --hold-optics --paired", "paired",
     "paired-grouped1-side-eyes"),
    ("paired-grouped1-side-eyes-behind-fixed", "a test: the fixed side eyes turned half round, for the lineages that "
     "drive in reverse (`travel.py`; run on those seeds only): the pair that looked ahead looks where they go, only the "
     "networks evolve", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-behind --hold-optics --paired", "paired",
     "paired-grouped1-side-eyes-fixed"),
    ("paired-grouped1-side-eyes-travel-held-at1000", "a test: the held side eyes facing each lineage's way of "
     "travel (turned half round for a lineage whose follow-target champion drives in reverse, `travel.py`; as given "
     "for the others, where the arm is the held arm again, generation for generation), the count held, the "
     "directions still genetic; the runs as they stood at generation 1000 (their records, champions and fitness "
     "rows copied then, before they were continued)", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --hold-count --paired", "paired",
     "paired-grouped1-side-eyes-held"),
    ("paired-grouped1-side-eyes-travel-held", "a test: the same runs continued to 2000 generations, the seeds that "
     "had not reached the level", 2000,
     "regroup triangle-not-square 2000 --groups 1 --side-eyes-facing-travel --hold-count --paired", "paired",
     "paired-grouped1-side-eyes-travel-held-at1000"),
    ("paired-grouped1-side-eyes-travel", "a test: the side eyes facing each lineage's way of travel as in the held "
     "arm, but the receptor count genetic too (nothing held)", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --paired", "paired",
     "paired-grouped1-side-eyes-travel-held-at1000"),
    ("paired-grouped1-side-eyes-travel-held-bound", "the held travel-facing arm judged as a plan made now judges "
     "it: the level confirmed by the bound rule on 128 trials (`champions.confirm_level`), the run's best kept by "
     "challenges on common trials (`evolution.champions`); the populations are the held arm's, generation for "
     "generation, until a stage stops", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --hold-count --paired --level-rule bound "
     "--level-trials 128", "paired", "paired-grouped1-side-eyes-travel-held-at1000"),
    ("paired-grouped1-side-eyes-travel-held-onbest", "the held travel-facing arm judged by the best rule: the run's "
     "best chosen, challenged and kept on the level's scale (worst of 4), and only a new best at the level put to "
     "it, judged by the bound on 128 trials (`champions.confirm_level`); the populations are the held arm's, "
     "generation for generation, until a stage stops", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --hold-count --paired --level-rule best "
     "--level-trials 128", "paired", "paired-grouped1-side-eyes-travel-held-bound"),
    ("paired-grouped1-side-eyes-travel-held-common-onbest", "the best-rule arm with every individual of a generation "
     "scored on the same trials (`Experiment.common_trials`: the generation's starts, swaps and noise drawn once, "
     "common random numbers), so that rank selection compares robots on the same starts", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --hold-count --paired --level-rule best "
     "--level-trials 128 --common-trials", "paired", "paired-grouped1-side-eyes-travel-held-onbest"),
    ("paired-grouped1-side-eyes-travel-held-common-onbest-to2000", "the common-trials arm's runs continued from "
     "generation 1000 to 2000, nothing else changed (a copy of each run, `curriculum_report.py continue`; the level's "
     "tries counted on from the copy's refusals)", 2000,
     "continue paired-grouped1-side-eyes-travel-held-common-onbest "
     "paired-grouped1-side-eyes-travel-held-common-onbest-to2000 triangle-not-square 2000", "paired",
     "paired-grouped1-side-eyes-travel-held-common-onbest"),
    ("paired-grouped1-side-eyes-travel-held-common-mut2-onbest", "the common-trials arm with two bits flipped per "
     "genotype on average in place of one (`Experiment.mutation`; still of the paper's \"order of one bit per "
     "genotype\"), so that each site of a genotype is tried twice as often; the populations are the common-trials "
     "arm's at generation 0", 1000,
     "regroup triangle-not-square 1000 --groups 1 --side-eyes-facing-travel --hold-count --paired --level-rule best "
     "--level-trials 128 --common-trials --mutation 2", "paired", "paired-grouped1-side-eyes-travel-held-common-onbest"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest", "the common-trials arm with 60 robots a generation "
     "for 500 generations in place of 30 for 1000, the same number of evaluations; generation 0 each follow-target "
     "robot twice (`regroup --population 60`)", 500,
     "regroup triangle-not-square 500 --groups 1 --side-eyes-facing-travel --hold-count --paired --level-rule best "
     "--level-trials 128 --common-trials --population 60", "paired", "paired-grouped1-side-eyes-travel-held-common-onbest"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000", "the 60-robot arm's runs continued from "
     "generation 500 to 1000, nothing else changed (`curriculum_report.py continue`): the same number of evaluations "
     "as the 30-robot arm continued to 2000, which it is set against", 1000,
     "continue paired-grouped1-side-eyes-travel-held-common-pop60-onbest "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000 triangle-not-square 1000", "paired",
     "paired-grouped1-side-eyes-travel-held-common-onbest-to2000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500", "the 60-robot arm's runs continued again, "
     "from generation 1000 to 1500, nothing else changed; three seeds were still climbing at 1000 (`plateau.py`)", 1500,
     "continue paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500 triangle-not-square 1500", "paired",
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to2000", "the 60-robot arm's runs continued once "
     "more, from generation 1500 to 2000, nothing else changed (seeds 7 and 8 first, as a probe)", 2000,
     "continue paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to2000 triangle-not-square 2000", "paired",
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped100", "the same 500 generations from 1500, "
     "but the first 250 of them on trials of 100 steps, not 300, so that the steps before a robot turns to the "
     "triangle weigh three times as much against those it spends there (`curriculum_report.py shaped`); set "
     "against the arm continued on the task's own trials", 2000,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped100 triangle-not-square 2000 --steps 100 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to2000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200", "the shaped arm again with its first 250 "
     "generations on trials of 200 steps, not 100, long enough that nearly every trial of the bests reaches the "
     "triangle before it ends (the level withheld on them); set against the arm continued on the task's own trials",
     2000,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200 triangle-not-square 2000 --steps 200 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to2000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x2", "a probe: the 200-step arm's runs "
     "shaped a second time, from generation 2000 (250 generations on 200 steps, then 250 on 300, to 2500); no arm "
     "continued on 300 steps to 2500 is there to set it against, so beside the arm it continues it shows what 500 "
     "generations more did, shaping and all", 2500,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x2 triangle-not-square 2500 --steps 200 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at0", "the 200-step shaping from the stage's "
     "start: the 60-robot arm's own generation 0 (on 300 steps, as its), generations 1 to 249 on trials of 200 steps "
     "(the level withheld), 250 to 499 on 300; set against the 60-robot arm at 500, from the same generation 0 "
     "(`regroup ... 1` first, to make it again)", 500,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at0 triangle-not-square 500 --steps 200 "
     "--short-generations 249", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at0x2", "the runs shaped from the start "
     "shaped again from generation 500 (250 generations on 200 steps, then 250 on 300), to 1000; set against the "
     "60-robot arm continued on 300 steps to 1000, from the same generation 0", 1000,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at0 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at0x2 triangle-not-square 1000 --steps 200 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at500", "the 200-step shaping from "
     "generation 500 of the 60-robot arm (500 to 749 on 200 steps, the level withheld, then 750 to 999 on 300), to "
     "1000; set against the 60-robot arm continued on 300 steps to 1000, from the same generation 500", 1000,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at500 triangle-not-square 1000 --steps 200 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at1000", "the 200-step shaping from "
     "generation 1000 of the 60-robot arm (1000 to 1249 on 200 steps, the level withheld, then 1250 to 1499 on "
     "300), to 1500; set against the 60-robot arm continued on 300 steps to 1500, from the same generation 1000", 1500,
     "shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200at1000 triangle-not-square 1500 --steps 200 "
     "--short-generations 250", "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500"),
    ("paired-grouped1-side-eyes-travel-held-common-pop60-onbest-mut2at1000", "the 60-robot arm's runs continued from "
     "generation 1000 to 1500 with two bits flipped per genotype on average in place of one (`continue --mutation 2`); "
     "set against the same runs continued at one bit, from the same generation 1000", 1500,
     "continue paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1000 "
     "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-mut2at1000 triangle-not-square 1500 --mutation 2",
     "paired", "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500")) + tuple(
    (f"paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x{k}",
     f"the 200-step arm's runs shaped a {('third', 'fourth', 'fifth', 'sixth', 'seventh')[k - 3]} time, from "
     f"generation {1500 + 500 * (k - 1)} (250 generations on 200 steps, then 250 on 300, to {1500 + 500 * k}): one "
     "round of the plan fixed before any round past 2500 ran (commit 7edd412), rounds of this shaping to generation "
     "5000, counted there however the count stands; the seeds that had not reached the level made again from the "
     "60-robot arm's checkpoints at 1000 first (fitness.csv the same as committed), the others copied", 1500 + 500 * k,
     f"shaped paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x{k - 1} "
     f"paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x{k} triangle-not-square {1500 + 500 * k} "
     "--steps 200 --short-generations 250", "paired",
     f"paired-grouped1-side-eyes-travel-held-common-pop60-onbest-shaped200x{k - 1}") for k in range(3, 8))
"""The shape stage run again from each to-level seed's follow-target population, levels confirmed
on 32 trials by the point rule (the arms from ``paired-grouped1-side-eyes-travel-held-bound`` on: on 128 by the bound and best rules; ``curriculum_report.py regroup ...``, ``continue ...`` or ``shaped ...``): prefix, what changes, budget, the command,
the new trials' swaps (``Experiment.paired_swaps``; None: the run's own setting), and the arm it
differs from in one thing only, seed for seed (or None). A paired arm's champions, and the
champions they are compared with, are scored on paired trials."""
GROUPED_BASE = "tolevel-wander-gantry"
"""The runs whose shape stage each grouped run is paired with: the same seed's, from the same population."""


@functools.lru_cache(maxsize=None)
def shape_choice(path, swaps=None):
    from shape_choice import losses, shape_trials, tally
    shapes, scores = zip(*shape_trials(path, swaps=swaps))
    return {**tally(list(shapes)), "losses": losses(scores, shapes)}


def _loss_cell(t) -> str:
    lo = t["losses"]
    cw = lo["clean_worst"]
    return (f"{lo['wrong']} of {lo['groups']}; {lo['clean']}"
            + ("" if cw is None else f", {cw.mean:.0f} [{cw.lo:.0f}, {cw.hi:.0f}]"))


def _wired_cell(net, optics) -> str:
    """How many of a champion's receptors reach a motor unit (``shape_choice.wired_eyes``), and their directions."""
    from shape_choice import wired_eyes
    w = wired_eyes(net)
    return f"{len(w)} of {net.n_eyes}" + (": " + ", ".join(f"{math.degrees(optics.directions[i]):+.0f}" for i in w)
                                          if w else "")


def _choice_cell(t) -> str:
    k, n, (lo, hi) = t["triangle"]
    return f"{k}/{n} [{100 * lo:.0f}%, {100 * hi:.0f}%]"


def _base_shape_champions(runs: Path, task: str = "triangle-not-square") -> dict:
    """seed → best.json of the paired to-level run's shape stage."""
    out = {}
    for s, c in _arm_curricula(runs, GROUPED_BASE).items():
        i = next((i for i, st in enumerate(c.stages) if st.task == task), None)
        if i is not None and c.run_dir(i).best.exists():
            out[s] = c.run_dir(i).best
    return out


def _against_line(runs: Path, task: str, against: str, other_recs: dict, recs: dict, again: dict, choice: dict,
                  swaps) -> str:
    """One arm against the arm it differs from in one thing, on the seeds both ran: reached
    (confirmed), the champions on the same new trials and their triangle-first counts, with
    exact sign-flip tests over the seeds."""
    from evolution.stats import paired_permutation_test
    other = {s: b for s in other_recs if (b := runs / f"{against}-{task}-s{s}" / "run" / "best.json").exists()}
    common = sorted(set(again) & set(other))
    if not common:
        return f"- Against `{against}`: no seed run by both."
    lv = {s: fresh_level(other[s], swaps) for s in common}
    ch = {s: shape_choice(other[s], swaps) for s in common}
    hit = sum(recs[s].get("reached_at") is not None for s in common)
    hit_o = sum(other_recs[s].get("reached_at") is not None for s in common)
    d = [again[s].mean - lv[s].mean for s in common]
    p = paired_permutation_test([again[s].mean for s in common], [lv[s].mean for s in common])
    kt, ko = [choice[s]["triangle"][0] for s in common], [ch[s]["triangle"][0] for s in common]
    p2 = paired_permutation_test(kt, ko)
    return (f"- Against `{against}-{task}-sN/` (the one change, seed for seed; {len(common)} seeds): reached "
            f"{hit} against {hit_o}; the champions on the same 64 new trials differ by {np.mean(d):+.0f} on average "
            f"(sign-flip p = {p:.2g}); to the triangle first {sum(kt)} against {sum(ko)} of {64 * len(common)} "
            f"(p = {p2:.2g}).")


def arms_glance(arms: dict, budgets: dict) -> list[str]:
    """One row per arm (``arms``: prefix → {seed: its ``grouped.json``}, in ``GROUPED_ARMS``'s
    order; ``budgets``: prefix → generations): the level's rule and trials, the seeds that
    reached it, confirmed, with the share's Wilson 95 % interval, and the tries it refused, so the
    arms can be read against one another before each one's own paragraph and table."""
    from evolution.stats import wilson_interval

    out = ["| arm (`runs/ARM-triangle-not-square-sN/`) | budget | level judged by (trials) | reached, confirmed "
           "[Wilson 95 %] | seeds that reached (generation) | tries refused |", "|---|---|---|---|---|---|"]
    for prefix, recs in arms.items():
        if not recs:
            continue
        rules = sorted({(r.get("level_rule", "point"), r.get("level_trials", 32)) for r in recs.values()})
        hit = {s: r["reached_at"] for s, r in sorted(recs.items()) if r.get("reached_at") is not None}
        lo, hi = wilson_interval(len(hit), len(recs))
        out.append(f"| `{prefix}` | {budgets[prefix]} | " + ", ".join(f"{rule} ({n})" for rule, n in rules)
                   + f" | {len(hit)} of {len(recs)} [{100 * lo:.0f}%, {100 * hi:.0f}%] | "
                   + (", ".join(f"{s} ({g})" for s, g in hit.items()) or "—")
                   + f" | {sum(r.get('unconfirmed', 0) for r in recs.values())} |")
    return out


def grouped_section(runs: Path, task: str = "triangle-not-square", out_dir: Path | None = None) -> list[str]:
    """The shape stage with four groups of trials a generation and confirmed levels (``GROUPED_ARMS``),
    each seed beside its to-level run's shape stage from the same population: reached (confirmed),
    the champion on 64 new trials, and the share of those trials it went to the triangle first."""
    from evolution.genotype import load_genotype
    from evolution.stats import paired_permutation_test, wilson_interval
    from evolution.tasks import get_task

    arms = {prefix: {seed: rec for seed, rec, _ in _elevated_bests(runs, task, prefix, "grouped.json")}
            for prefix, *_ in GROUPED_ARMS}
    if not any(arms.values()):
        return []
    level = get_task(task).level
    base = _base_shape_champions(runs, task)
    out = ["## `triangle-not-square` again: less noise, tilted eyes, paired trials, and what sight alone can do", "",
           "Three measures beside the score, all on trials no run chose: where each shape champion goes first "
           "(`reports/scripts/shape_choice.py`: of 64 new trials, those in which it came within 0.3 m of the "
           "triangle's front point before the square's), what one receptor reads facing each shape "
           "(`reports/scripts/shape_signal.py`, the table at the end of this section), and what a hand-written, "
           "vision-only rule scores with eyes the genotype can grow (`reports/scripts/seeing_rule.py`, below). "
           "Where the score is lost (`shape_choice.losses`): of the 16 groups of 4 of those trials, how many had "
           "their worst trial go to the square first (or to neither shape), and how many went to the triangle "
           "first in all four, with those groups' worst on average: what the champion would score if it never "
           "chose wrong, at its own speed.", "",
           "Each arm runs the shape stage again from each to-level seed's follow-target population (after "
           "`wander`, population 30; `python reports/scripts/curriculum_report.py COMMAND`; the random-networks arm "
           "from new networks instead), each level confirmed "
           "on 32 fresh trials of its own, to the level or its budget, and is paired seed by seed with that "
           "seed's to-level shape stage (one worst of 4 a generation, 1000 generations, judged unconfirmed), "
           "whose champions are scored the same way. `Experiment.trial_groups` G scores each individual on G "
           "groups of 4 trials and takes the mean of the groups' worsts: the level's own scale, with less noise, "
           "at G times the cost. The first three arms ran on independent trials, as every earlier run did: each "
           "trial's start drawn on its own and the odd ones half turned, so a robot blind to the shapes reached "
           "the triangle in all four trials of a worst-of-four about one time in sixteen. The paired arms "
           "(`Experiment.paired_swaps`) start each odd trial from its even partner's pose, half turned, under the "
           "same noise: one start with the shapes swapped, which such a robot meets once at the square. A paired "
           "arm's champions, and the to-level champions beside them, are scored on paired new trials; the other "
           "arms' on independent ones.", "",
           "**Every arm at a glance** (each arm's paragraph and table follow, in this order; a continued arm's "
           "tries are counted from its source's generation 0, and a seed that had reached its level is copied):",
           ""] + arms_glance(arms, {prefix: budget for prefix, _, budget, *_ in GROUPED_ARMS}) + [""]
    from seeing_rule import measure
    for paired in (False, True):
        for seed in (9100, 9200):
            for disc in (True, False):
                m = measure(disc, 64, seed, paired)
                lv, (k, n, (lo, hi)) = m["level"], m["triangle"]
                cw = m["losses"]["clean_worst"]
                out.append(f"- The seeing rule{'' if disc else ' without its triangle test'}, 64 "
                           f"{'paired' if paired else 'independent'} trials from seed {seed}: fitness {lv.mean:.0f} "
                           f"[{lv.lo:.0f}, {lv.hi:.0f}] against the level of {level:.0f}; to the triangle first in "
                           f"{k} of {n} [Wilson {100 * lo:.0f}%, {100 * hi:.0f}%], the square in {m['square']}"
                           + ("." if cw is None else f"; the {m['losses']['clean']} groups of 4 that went to the "
                              f"triangle first in every trial: worst {cw.mean:.0f} [{cw.lo:.0f}, {cw.hi:.0f}]."))
    for seed in (9100, 9200):
        m = measure(True, 64, seed, True, side_eyes=True)
        lv, (k, n, _) = m["level"], m["triangle"]
        out.append(f"- The side-eyed rule (`seeing_rule.py --side-eyes`: a pair of receptors ahead, a pair on each side "
                   f"at ±56.25°), 64 paired trials from seed {seed}: fitness {lv.mean:.0f} [{lv.lo:.0f}, {lv.hi:.0f}] "
                   f"against the level of {level:.0f}; to the triangle first in {k} of {n}, the square in {m['square']}.")
    out.append("")
    for prefix, what, budget, command, swaps, against in GROUPED_ARMS:
        recs = arms[prefix]
        if not recs:
            continue
        base_level = {s: fresh_level(b, swaps) for s, b in base.items()}
        base_choice = {s: shape_choice(b, swaps) for s, b in base.items()}
        champs = {s: runs / f"{prefix}-{task}-s{s}" / "run" / "best.json" for s in recs}
        champs = {s: b for s, b in champs.items() if b.exists()}
        again = {s: fresh_level(b, swaps) for s, b in champs.items()}
        choice = {s: shape_choice(b, swaps) for s, b in champs.items()}
        reached = [s for s in sorted(recs) if recs[s].get("reached_at") is not None]
        k, n = len(reached), len(recs)
        lo, hi = wilson_interval(k, n)
        running = [s for s in sorted(recs) if recs[s].get("reached_at") is None
                   and recs[s].get("generations", 0) < budget]
        out.append(f"**{what[0].upper() + what[1:]}** (`{command}`; `{prefix}-{task}-sN/`):")
        for pre in command.split()[1].split(",") if command.startswith("prestage ") else ():
            pre_recs = {s: json.loads(p.read_text()) for s in sorted(recs)
                        if (p := runs / f"{prefix}-{pre}-s{s}" / "grouped.json").exists()}
            hit = {s: r["reached_at"] for s, r in pre_recs.items() if r.get("reached_at") is not None}
            out.append(f"- The `{pre}` stage before it reached its level, confirmed, in {len(hit)} of {len(pre_recs)} "
                       f"seeds (" + (", ".join(f"seed {s} at generation {g}" for s, g in hit.items()) or "none")
                       + f"; `{prefix}-{pre}-sN/`); the others moved on at its budget.")
        out.append(f"- Reached the level, confirmed, in **{k} of {n}** seeds within {budget} generations "
                   f"[Wilson 95 % {100 * lo:.0f}%, {100 * hi:.0f}%]"
                   + (f" ({len(running)} stopped short of the budget, for machine time: seed{'' if len(running) == 1 else 's'} "
                      + ", ".join(map(str, running)) + ", at " + ", ".join(str(recs[s].get("generations")) for s in running)
                      + " generations)" if running else "")
                   + f"; the confirmation refused {sum(r.get('unconfirmed', 0) for r in recs.values())} tries.")
        common = sorted(set(again) & set(base_level))
        if common:
            d = [again[s].mean - base_level[s].mean for s in common]
            p = paired_permutation_test([again[s].mean for s in common], [base_level[s].mean for s in common])
            above = sum(again[s].mean >= level for s in again)
            out.append(f"- On 64 new trials, {above} of {len(again)} champions score at or above the level of "
                       f"{level:.0f}; against the same seeds' to-level champions the mean difference is "
                       f"{np.mean(d):+.0f} (exact sign-flip test over the {len(common)} seeds, two-sided p = {p:.2g}).")
            kt = {s: choice[s]["triangle"][0] for s in common}
            kb = {s: base_choice[s]["triangle"][0] for s in common}
            p2 = paired_permutation_test([kt[s] for s in common], [kb[s] for s in common])
            out.append(f"- To the triangle first: {sum(kt.values())} of {64 * len(common)} new trials, against "
                       f"{sum(kb.values())} for the to-level champions (per seed, sign-flip p = {p2:.2g}).")
        if against and arms.get(against):
            out.append(_against_line(runs, task, against, arms[against], recs, again, choice, swaps))
        out += ["", "| seed | reached at (confirmed) | on the level's own trials | refused | generations "
                "| best on fresh trials | α (°) | elevations (°) | receptors wired to the motors: directions (°) "
                "| champion on 64 new trials [95 %] "
                "| to the triangle first [Wilson 95 %] | groups whose worst went wrong; groups all right, their worst [95 %] "
                "| to-level champion on 64 new trials | its triangle first |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for s in sorted(recs):
            r = recs[s]
            net, o = load_genotype(champs[s]).decode() if s in champs else (None, None)
            cells = [str(s), "—" if r.get("reached_at") is None else str(r["reached_at"]),
                     "" if r.get("confirmed") is None else f"{r['confirmed']:.0f}", str(r.get("unconfirmed", 0)),
                     str(r.get("generations", "")), "" if r.get("best_fresh") is None else f"{r['best_fresh']:.0f}",
                     "" if o is None else f"{math.degrees(o.acceptance):.0f}",
                     "" if o is None else ", ".join(f"{math.degrees(e):+.0f}" for e in o.elevation_array()),
                     "" if o is None else _wired_cell(net, o),
                     "" if s not in again else f"{again[s].mean:.0f} [{again[s].lo:.0f}, {again[s].hi:.0f}]",
                     "" if s not in choice else _choice_cell(choice[s]),
                     "" if s not in choice else _loss_cell(choice[s]),
                     "" if s not in base_level else f"{base_level[s].mean:.0f} [{base_level[s].lo:.0f}, {base_level[s].hi:.0f}]",
                     "" if s not in base_choice else _choice_cell(base_choice[s])]
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
        if out_dir is not None and prefix != "grouped4":
            try:
                if receptor_figure(runs, out_dir, task, variant=(prefix, "grouped.json"),
                                   name=f"receptors-panorama-{prefix}.png", note=f" ({prefix})"):
                    out += [f"![receptors, {what}](receptors-panorama-{prefix}.png)", ""]
            except Exception as e:                               # a figure must not lose the tables
                out += [f"(figure failed: {e})", ""]
    from shape_signal import DISTANCES, readings
    out += ["**What one receptor reads** facing each shape from the room's long axis, 4 × 4 rays, noise off "
            "(`python reports/scripts/shape_signal.py`): triangle, square.", "",
            "| α | elevation | " + " | ".join(f"{d} m" for d in DISTANCES) + " |", "|---|---|" + "---|" * len(DISTANCES)]
    for alpha in (11.25, 22.5, 45.0):
        for el in (-8.0, 0.0, 8.0):
            out.append(f"| {alpha:g}° | {el:+g}° | " + " | ".join(f"{t:.2f}, {q:.2f}" for t, q in readings(alpha, el)) + " |")
    out += ["", "Level (0°), the sign of triangle minus square changes with distance at every width; tilted 8° down, "
            "the triangle's wide base reads brighter wherever they differ, tilted up its apex reads darker.", ""]
    return out


def report(out: Path, runs: Path, successions: dict) -> None:
    from evolution.tasks import TASKS

    out.mkdir(parents=True, exist_ok=True)
    results = gather(runs, successions)
    panel_path = out / "panel.json"
    pan = measure_panel(list(TASKS))
    panel_path.write_text(json.dumps(pan, indent=1) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    lines = ["# The succession of tasks, climbed: the curriculum report", "",
             "Regenerate: `nice -n 10 python reports/scripts/curriculum_report.py run` (the evolution runs), then "
             "`python reports/scripts/curriculum_report.py report` (this file, `panel.json`, `results.json`, the figures).",
             "", "## Scores that mean the task", "",
             f"Each task's degenerate panel and scripted controller, as fitness (worst of 4 trials, 300 steps), "
             f"over {len(PANEL_SEEDS)} start seeds ({len(PANEL_SEEDS) // 4} fitness samples each): the panel's "
             "column is the largest fitness any degenerate controller reached (and which one); the scripted "
             "column the median (and the smallest) of the scripted controller's; the level's fraction is "
             "level / scripted median.", "",
             "| task | level | panel max (by) | scripted median (min) | level / scripted |", "|---|---|---|---|---|"]
    for n, p in pan.items():
        lines.append(f"| {n} | {p['level']:g} | {p['panel_max']:.3g} ({p['panel_max_by']}) | "
                     f"{p['scripted_median']:.3g} ({p['scripted_min']:.3g}) | {p['fraction']:.2f} |")
    lines += ["", "Full panel per task: `panel.json`.", ""]
    for tag, tasks in successions.items():
        r = results[tag]
        lines += [f"## Succession `{tag}`: " + " → ".join(tasks), "", SUCCESSION_TABLE, ""]
        lines += succession_table(r, tasks)
        lines += [""]
        try:
            curriculum_figure(runs, out, tag, tasks)
            lines += [f"![curriculum {tag}](curriculum-{tag}.png)", ""]
            made = trajectory_figure(runs, out, tag, tasks)
            if made:
                lines += [f"![trajectories {tag}](trajectories-{tag}.png)", ""]
        except Exception as e:                                   # a figure must not lose the tables
            lines += [f"(figures failed: {e})", ""]
    lines += extended_section(runs)
    lines += confirmed_paper_section(runs)
    lines += elevated_section(runs)
    lines += tolevel_section(runs, out_dir=out)
    lines += grouped_section(runs, out_dir=out)
    n = receptor_figure(runs, out)
    if n:
        lines += ["## Evolved receptors on the panorama", "", "![receptors](receptors-panorama.png)", ""]
    if receptor_figure(runs, out, elevated=True):
        lines += ["With the elevations genetic, each field drawn at its evolved elevation:", "",
                  "![receptors, elevations genetic](receptors-panorama-elevated.png)", ""]
    notes = Path(__file__).with_name("curriculum_notes.md")
    if notes.exists():                                  # the reading of these runs, written by hand
        lines += [notes.read_text(encoding="utf-8")]
    (out / "report.md").write_text("\n".join(lines) + "\n")
