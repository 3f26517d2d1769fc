"""The curriculum report (``reports/curriculum/``): generations to level per task, for
several seeds, incrementally (each task seeded from the last one's population) and from
scratch; the degenerate panel against each level; a trajectory of an evolved solution.

Usage (from the repository root)::

    nice -n 10 python reports/scripts/curriculum_report.py run    [--seeds 1-8] [--budget G] [--population 30]
    python reports/scripts/curriculum_report.py report            # tables and figures from the runs

``extend TASK G`` continues a copy of each incremental run's TASK stage to G generations;
``elevate TASK G`` runs the TASK stage again from the previous stage's population with the
receptors' elevations under genetic control (``elevated-TASK-sN/``), to the level or G;
``elevate --fields`` with each receptor's acceptance angle genetic as well (``fields-TASK-sN/``);
``regroup TASK G --groups K`` runs the TASK stage again from each to-level run's previous stage's
population with K groups of 4 trials per individual and levels confirmed on 32 fresh trials
(``groupedK-TASK-sN/``), to the level or G; with ``--elevation``, the receptors' elevations
genetic as well (``groupedK-elevated-TASK-sN/``); with ``--eyes``, a test, every robot's eyes
set first to those of ``seeing_rule.py``, still genetic (``groupedK-eyes-TASK-sN/``); with
``--paired``, each swapped trial paired with its partner (``Experiment.paired_swaps``;
``paired-groupedK-...``). ``prestage PRE G0 TASK G`` runs a stage PRE before TASK, from the
population TASK's to-level stage started from (``--eyes``: with the seeing rule's eyes given), then
TASK from PRE's last population (``[paired-]prestage[-eyes]-PRE-sN/``, ``...-TASK-sN/``); PRE may be
several stages, comma-separated, each seeded from the last (``--name fade`` with the faded steps
``triangle-not-square-50,triangle-not-square-75``: ``paired-fade-eyes-...``).
``continue SRC DST TASK G`` copies each seed's run of the regrouped arm SRC (with its
checkpoint) to DST and continues it to G generations, nothing else changed (``DST-TASK-sN/``).
``regroup``, ``continue`` and ``from-champion`` take ``--mutation M``: M expected flipped bits
per genotype in place of the source's (``Experiment.mutation``; the paper's is 1).
``from-champion SRC DST TASK G --seeds S --replicates 1-8`` is a test, not a method: new runs of
TASK whose generation 0 is copies of each seed's saved best of the arm SRC, each replicate its own
run seed (``DST-TASK-sN-rR/``), to the level or G.
``run`` evolves into ``reports/curriculum/runs/`` (two worker processes, each a whole run
on the in-process executor; a run already finished is skipped, one under way resumes);
``report`` writes ``reports/curriculum/report.md`` and its figures.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "reports" / "curriculum"
RUNS = OUT / "runs"
SUCCESSIONS = {
    "gantry": ["approach-target", "follow-target", "triangle-not-square"],
    "paper": ["wander", "approach-mark", "face-moving", "avoid-obstacles", "between-objects", "corridor",
              "doorway", "maze", "return-to-place", "navigate-points", "dynamic-world"],
}
"""The successions run here: the gantry papers' visual tasks, and the paper's eleven (§6.1, in order)."""
VARIANTS = {
    "wander-gantry": ["wander", "approach-target", "follow-target", "triangle-not-square"],
}
"""Successions run as tests of the committed ones, not in the main tables (``run --successions
wander-gantry --name tolevel``): the gantry succession after the paper's first task, so that a
lineage can move and get off walls before it must see."""
BUDGETS = {"gantry": 100, "paper": 40}
"""Generations per stage by default: the visual tasks need more (a pilot of approach-target from
scratch was still climbing at 100 generations); the paper's eleven get 40 each, for machine time."""


def _seeds(spec: str) -> list[int]:
    """The seeds of ``spec``: a range ``a-b``, a single seed, or several of those comma-separated
    (``1,2,4-6``), in the order given."""
    out = []
    for part in spec.split(","):
        lo, _, hi = part.partition("-")
        out += range(int(lo), int(hi or lo) + 1)
    return out


def _one(job) -> str:
    kind, tag, seed, tasks, budget, population, steps, name, level_trials, level_rule = job
    from evolution.config import Experiment
    from evolution.curriculum import Curriculum
    from evolution.executors import LocalExecutor

    scratch = f"scratch-{tasks[0]}-s{seed}" if name == "incremental" else f"{name}-scratch-{tasks[0]}-s{seed}"
    root = RUNS / (f"{name}-{tag}-s{seed}" if kind == "inc" else scratch)
    if (root / "curriculum.json").exists():
        cur = Curriculum.load(root)
        if all(s.done for s in cur.stages):
            return f"{root.name}: done before"
    else:
        base = Experiment(seed=seed, record="none", population=population, steps=steps, trials=4,
                          genetic_receptors=True, pose_grid=False)  # the committed runs predate the pose lattice
        cur = Curriculum.plan(root, tasks, base, budget=budget, level_trials=level_trials, level_rule=level_rule)
    cur.run(LocalExecutor())
    return f"{root.name}: " + ", ".join(f"{s.task} {s.reached_at}" for s in cur.stages)


LEVEL_RULE_HELP = ("how a level's confirmation is judged (evolution.champions.confirm_level): point, as every "
                   "committed arm was; bound, the lower confidence bound with its error spent over the "
                   "tries; or best, that bound tried only on a new best chosen on the level's scale "
                   "(give either --level-trials 128) [point]")
RULE_TAGS = {"bound": "-bound", "best": "-onbest"}
"""A regrouped arm's folder tag by its level rule (``_regroup_one``): one folder per rule."""


def _set_level(ev, task, rec: dict, level_trials: int) -> None:
    """``ev`` judged at ``task``'s level on ``level_trials`` trials by its record's rule (a
    record without one, every arm before 2026-12-24: ``"point"``), its tries counted on from
    the record's refusals (``evolution.champions.confirm_level``)."""
    ev.level, ev.level_trials = task.level, level_trials
    ev.level_rule, ev.level_tries = rec.get("level_rule", "point"), rec.get("unconfirmed", 0)


def _climb(ev, level: float, rec: dict, rec_path: Path, cap: int = 0, watch=None) -> None:
    """Step ``ev`` until it is done, its champion reaches ``level`` on fresh trials (as
    ``evolution.curriculum`` judges) or (``cap`` > 0) it has run ``cap`` generations, keeping
    in ``rec`` (written to ``rec_path`` each generation) the generation that reached it, the
    best fresh fitness and the generations run. ``watch``, if given, is called with ``ev`` after
    each generation (an analysis looking on; it must not change the run)."""
    import json
    import math

    from evolution.executors import LocalExecutor
    from evolution.rundir import atomic_write

    try:
        while not ev.done and rec["reached_at"] is None and not (cap and ev.generation >= cap):
            rep = ev.step(LocalExecutor())
            ev.flush()
            if watch is not None:
                watch(ev)
            if rep.champion_fitness is not None and math.isfinite(rep.champion_fitness):
                rec["best_fresh"] = max(rec["best_fresh"] if rec["best_fresh"] is not None else -math.inf,
                                        rep.champion_fitness)
            if rep.level_fitness >= level:
                rec["reached_at"] = rep.generation
                rec["confirmed"] = rep.level_confirmed
                if rep.level_judged is not None and rep.level_judged != rep.level_confirmed:
                    rec["judged"] = rep.level_judged   # the bound rule's bound that passed
            elif rep.level_confirmed is not None:  # re-evaluated at the level, refused on the level's own trials
                rec["unconfirmed"] = rec.get("unconfirmed", 0) + 1
            rec["generations"] = ev.generation
            atomic_write(rec_path, json.dumps(rec))
    finally:
        ev.close()


def _extend(job) -> str:
    """Continue a copy of one incremental stage's run to ``gens`` generations, stopping when
    its champion reaches the level on fresh trials (as ``evolution.curriculum`` judges);
    ``extended.json`` in the copy records the generation that did (or None), the best
    champion fitness on fresh trials and the generations run."""
    src, task_name, gens, elitism = job
    import json
    import shutil

    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    task = get_task(task_name)
    variant = f"elite{elitism}-" if elitism else ""
    dst = RUNS / f"extended-{variant}{task_name}-s{src.parent.name.rsplit('-s', 1)[1]}"
    if not dst.exists():
        shutil.copytree(src, dst)
    rec_path = dst / "extended.json"
    rec = json.loads(rec_path.read_text()) if rec_path.exists() else {"reached_at": None, "best_fresh": None}
    run = RunDir(dst)
    ev = Evolution.resume(run, task.scene)
    ev = Evolution.resume(run, task.scene, ev.exp.replace(generations=gens, elitism=elitism or ev.exp.elitism),
                          allow_changes=bool(elitism))
    _climb(ev, task.level, rec, rec_path)
    return f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations"


def _continue(job) -> str:
    """Continue a copy of one seed's run of a regrouped arm to ``gens`` generations: ``src`` (a
    folder ``PREFIX-TASK-sN`` with its ``grouped.json`` and its run's checkpoint) is copied to
    ``dst`` once, then resumed with only its budget changed, so the populations carry on as the
    source's would have, generation for generation, and judged by the source's level rule with its
    tries counted on from the source's refusals (``_set_level``); ``grouped.json`` in the copy
    keeps the source's record, ``continued_from`` its folder and generation. A seed whose
    source had reached its level is copied and not run. The arms committed before
    ``...-pop60-onbest-shaped200at0`` have no checkpoints (they were not kept), so a source among
    them is made again by its own ``regroup`` command first, and that from its to-level runs
    made again (``run ... --name tolevel``): both bit-exact, fitness.csv the same in every column
    but the wall time. From that arm on, each run's last checkpoint (about 40 kB) is committed
    with it, so it can be continued as it stands; so are those of the 60-robot arm at 500
    (``...-pop60-onbest``) and at 1000 (``...-pop60-onbest-to1000``), made again so, with
    numpy's AVX-512 loops off (README, "Same seed, same run").

    A 5th item, ``mutation`` > 0, continues the copy with that many expected flipped bits per
    genotype from the source's generation on (``Experiment.mutation``; the record's
    ``mutation``: the bits and the generation it changed at); 0 (or none) changes nothing."""
    import json

    from evolution.loop import Evolution
    from evolution.rundir import atomic_write
    from evolution.tasks import get_task

    src, dst, task_name, gens, *rest = job
    mutation = rest[0] if rest else 0
    run, rec, rec_path, note = _copied(src, dst)
    if note:
        return note
    task = get_task(task_name)
    ev = _resumed(run, task.scene, gens)
    if mutation and ev.exp.mutation != mutation:   # set once, at the copy's first generation
        rec["mutation"] = {"bits": mutation, "from": ev.generation}
        atomic_write(rec_path, json.dumps(rec))
        ev.close()
        ev = Evolution.resume(run, task.scene, ev.exp.replace(mutation=mutation), allow_changes=True)
    _set_level(ev, task, rec, rec["level_trials"])
    _climb(ev, task.level, rec, rec_path)
    return f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations, {rec['unconfirmed']} refused"


def _resumed(run, scene, gens: int):
    """``run`` (an ``evolution.rundir.RunDir``) reopened at its checkpoint, its budget grown to
    ``gens`` if that is more than it was given: a longer budget continues it."""
    from evolution.loop import Evolution
    ev = Evolution.resume(run, scene)
    if gens > ev.exp.generations:
        ev.close()
        ev = Evolution.resume(run, scene, ev.exp.replace(generations=gens))
    return ev


def _copied(src: Path, dst: Path):
    """``src`` (a regrouped seed's folder with its checkpoint) copied to ``dst`` once, its
    ``grouped.json`` given ``continued_from`` (and the source's ``shaped``, if it was shaped,
    moved to ``shaped_before``, so that a copy shaped again runs its own short trials). A source
    as committed keeps its checkpoint but not ``population.csv`` (1 MB a run): the copy's then
    holds the generations from the copy on, their fitness.csv rows all. A source that had reached
    its level and was committed without its checkpoint (the arms before ``...-shaped200at0`` kept
    none) is copied all the same, so that an arm continued from it still counts every seed, and
    is never run. Returns (the copy's run, its record, the record's path, a line to return
    instead of running, or "")."""
    import json
    import shutil

    from evolution.rundir import POPULATION_HEADER, RunDir, atomic_write

    run = RunDir(dst / "run")
    if not run.checkpoint.exists():
        reached = None
        if not RunDir(src / "run").checkpoint.exists():
            if (src / "grouped.json").exists():
                reached = json.loads((src / "grouped.json").read_text()).get("reached_at")
            if reached is None:
                return run, None, None, f"{dst.name}: not continued: {src.name} has no checkpoint (run its regroup command first)"
        if dst.exists():
            shutil.rmtree(dst)   # a copy that did not finish
        shutil.copytree(src, dst, ignore=shutil.ignore_patterns("rig.lock"))
        if reached is None and not run.population_csv.exists():   # a committed run: its checkpoint is kept, its 1 MB population rows are not
            atomic_write(run.population_csv, ",".join(POPULATION_HEADER) + "\n")
        rec = json.loads((dst / "grouped.json").read_text())
        rec["continued_from"] = {"folder": src.name, "generation": rec["generations"]}
        if "shaped" in rec:   # the source's shaping is history; a shaped copy records its own
            rec["shaped_before"] = rec.get("shaped_before", []) + [rec.pop("shaped")]
        (dst / "grouped.json").write_text(json.dumps(rec))
        if reached is not None:   # committed without its checkpoint, having reached its level: copied, never run
            return run, rec, dst / "grouped.json", f"{dst.name}: reached at {reached} (copied, not run)"
    rec_path = dst / "grouped.json"
    return run, json.loads(rec_path.read_text()), rec_path, ""


def _shaped(job) -> str:
    """``_continue`` with shaped trials first: a copy of one seed's run is continued for
    ``short_gens`` generations on trials of ``short_steps`` steps (the task, its starts, swaps,
    score and selection as they were; only the trials end sooner, so the steps a robot takes
    before it turns to the triangle weigh more against those it spends there), then on the
    task's own trials to ``gens``, judged at the level by the source's rule throughout.

    No champion of the short generations is put to the level: a score on shorter trials is
    not the task's, so the level is withheld (``Evolution.level`` infinite, which keeps the
    source's rule for choosing and keeping the best, on the level's scale, and tries nothing)
    until the task's own trials resume. Before 2026-12-24 (the 100-step arm) ``short_steps``
    was refused unless its trials could not reach the level at all (at most 1.2 a step,
    ``evolution.visual_tasks.score_shapes``), which withheld it the same way. ``short_steps``
    must be fewer than the task's own steps. The run's best is
    challenged on the trials the run is on, as ever: a short-trial champion can displace it
    then, and the first challenge on the task's own trials scores both on those again. The
    record's ``shaped`` holds the steps, the generations they ran over and the task's own
    steps, which the second part resumes with (resumable at any generation, like
    ``continue``). A seed whose source had reached its level is copied and not run.

    A 7th item, ``challenge_trials`` (not None), runs the copy from its first generation with
    that second challenge round (``Experiment.challenge_trials``; the record's
    ``challenge_trials``: the trials and the generation it changed at); None (or no 7th item)
    keeps the source's. Nothing the population is bred from depends on it (the challenge's
    extra trials have a stream of their own, ``champions.CHALLENGE_STREAM``): the copy's
    fitness.csv is the source rule's, row for row, and only the run's best and its tries at the
    level differ."""
    import json
    import math

    from evolution.loop import Evolution
    from evolution.rundir import RunDir, atomic_write
    from evolution.tasks import get_task

    src, dst, task_name, gens, short_steps, short_gens, *rest = job
    challenge = rest[0] if rest else None
    task = get_task(task_name)
    source = RunDir(src / "run")
    if source.checkpoint.exists():
        own = int(source.read_checkpoint()["experiment"]["steps"])
        if not 1 <= short_steps < own:
            raise SystemExit(f"shaped: trials of {short_steps} steps are not shorter than {src.name}'s own ({own})")
    run, rec, rec_path, note = _copied(src, dst)
    if note:
        return note
    if rec["reached_at"] is not None:
        return f"{dst.name}: reached at {rec['reached_at']} (copied, not run)"
    if "shaped" not in rec:
        state = run.read_checkpoint()
        g = int(state["generation"])
        rec["shaped"] = {"steps": short_steps, "from": g, "to": g + short_gens,
                         "task_steps": int(state["experiment"]["steps"])}
        if challenge is not None and int(state["experiment"].get("challenge_trials", 0)) != challenge:
            rec["challenge_trials"] = {"trials": challenge, "from": g}   # set once, at the copy's first generation
        atomic_write(rec_path, json.dumps(rec))
    shaped = rec["shaped"]
    for steps, until, level in ((shaped["steps"], shaped["to"], math.inf), (shaped["task_steps"], gens, task.level)):
        ev = Evolution.resume(run, task.scene)
        if ev.generation >= until or rec["reached_at"] is not None:
            ev.close()
            continue
        exp = ev.exp.replace(steps=steps, generations=until,
                             **({"challenge_trials": rec["challenge_trials"]["trials"]} if "challenge_trials" in rec else {}))
        if exp != ev.exp:
            ev.close()
            ev = Evolution.resume(run, task.scene, exp, allow_changes=True)
        _set_level(ev, task, rec, rec["level_trials"])
        ev.level = level   # withheld (infinite) on the short trials
        _climb(ev, task.level, rec, rec_path)
    return f"{dst.name}: reached at {rec['reached_at']}, {rec['generations']} generations, {rec['unconfirmed']} refused"


STORED_AS_COMMITTED = {"paired_swaps": False, "challenge_trials": 0}
"""What every committed stored stage ran with where today's default differs: their config.toml
has no such keys (``evolution.config.LEGACY_SETTINGS``). A stored stage made again from its seed
(``run ... --name tolevel``: its checkpoints are not committed) is the same generation for
generation, but stores today's defaults (paired trials, a second challenge round of 64), and a
stage run again from it would inherit them; ``_stage_again`` sets these instead."""


def _stage_again(src: Path, task_name: str, dst: Path, record: str, changes: dict, adapt=None, rec0=None,
                 seed_run: Path | None = None, like: str | None = None):
    """The TASK stage of curriculum ``src`` run again in ``dst/run``: resumed if it has begun (to
    ``changes["generations"]`` if that is more than it was given: a longer budget continues
    it), else started with the stored stage's experiment but for ``changes``, generation 0 the
    previous stage's last population (or the last population of the run ``seed_run``, if
    given), through ``adapt``, if given. A task that is not one of ``src``'s stages (a faded
    step, ``evolution.visual_tasks.FADED_TASKS``) takes the experiment of ``src``'s stage
    ``like``, with its own task and scene. Two settings are the committed stored stages', not
    the stored stage's, unless ``changes`` sets them (``STORED_AS_COMMITTED``). Returns the run, the task, its record
    (``dst/record``: ``rec0`` and where it was seeded from, for a new run) and the record's path."""
    import json

    from evolution.curriculum import Curriculum
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    task = get_task(task_name)
    rec_path = dst / record
    run = RunDir(dst / "run")
    if run.checkpoint.exists():   # resumed; a larger ``changes["generations"]`` continues it that far
        return _resumed(run, task.scene, changes.get("generations", 0)), task, json.loads(rec_path.read_text()), rec_path
    cur = Curriculum.load(src)
    names = [st.task for st in cur.stages]
    i = names.index(like or task_name)
    seed_dir = RunDir(seed_run) if seed_run is not None else cur.run_dir(i - 1)
    seed_stage = Evolution.resume(seed_dir, get_task(_run_task(seed_dir)).scene)
    seed_stage.close()
    stored = Evolution.resume(cur.run_dir(i), get_task(names[i]).scene)
    stored.close()
    exp = stored.exp.replace(task=task.name, scene=task.scene_name, **(STORED_AS_COMMITTED | changes))
    ev = Evolution(exp, run, task.scene, backend_options=task.backend_options)
    population = seed_stage.population
    ev.start(population=adapt(population) if adapt else population)
    where = seed_dir.root.name if seed_run is None else f"{seed_dir.root.parent.name}/{seed_dir.root.name}"
    rec = {"reached_at": None, "best_fresh": None, "generations": 0, **(rec0 or {}), "seeded_from": where}
    return ev, task, rec, rec_path


def _run_task(run) -> str:
    """The task a run (an ``evolution.rundir.RunDir``) evolved on: its stored experiment's."""
    import json
    return json.loads(run.checkpoint.read_text())["experiment"]["task"]


def _elevate(job) -> str:
    """A new triangle stage for one seed: generation 0 is the seed's follow-target stage's
    last population with every receptor's elevation put under genetic control (each starts
    horizontal, so the robots are unchanged: ``evolution.genotype.with_elevations``) and,
    with ``fields``, each one's acceptance angle (each starts at the shared one:
    ``with_acceptances``); the experiment is the incremental stage's but for those. It runs to the
    level (judged on fresh trials, as ``evolution.curriculum`` does) or ``budget``;
    ``elevated.json`` records the generation that reached it (or None), the best champion
    fitness on fresh trials and the generations run."""
    src, task_name, budget, fields, cap, narrow = job
    prefix = "fields" if fields else f"narrowed{narrow}" if narrow else "elevated"
    dst = RUNS / f"{prefix}-{task_name}-s{src.name.rsplit('-s', 1)[1]}"

    def narrowed(population):  # the test of the acceptance-angle hypothesis: every robot's shared α field set
        from evolution.genotype import FIELD_BITS, Genotype
        field = format(narrow - 1, f"0{FIELD_BITS}b")
        return [Genotype(g.network, field + g.optics[FIELD_BITS:], g.blind, g.framing) for g in population]

    ev, task, rec, rec_path = _stage_again(
        src, task_name, dst, "elevated.json",
        {"receptor_elevation": True, "receptor_acceptance": fields, "generations": budget},
        narrowed if narrow else None)
    _climb(ev, task.level, rec, rec_path, cap)
    return f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations"


def given_eyes(population):
    """A test: every robot given ``seeing_rule.py``'s eyes (format 3), still under genetic control."""
    from evolution.genotype import Genotype
    from seeing_rule import GENOTYPE_OPTICS
    return [Genotype(g.network, GENOTYPE_OPTICS, g.blind, g.framing) for g in population]


def given_side_eyes(population):
    """A test: every robot given the side-eyed rule's six receptors (``seeing_rule.SIDE_GENOTYPE_OPTICS``,
    format 3), still under genetic control; the networks, wired to fewer eyes, meet two or more new inputs."""
    from evolution.genotype import Genotype
    from seeing_rule import SIDE_GENOTYPE_OPTICS
    return [Genotype(g.network, SIDE_GENOTYPE_OPTICS, g.blind, g.framing) for g in population]


def turned_half_round(bits: str) -> str:
    """A genetic-count optics chromosome (format 2, 3 or 4) with every direction field i turned
    to (i + 8) mod 16: each receptor's direction turned by 180° (directions are (i − 7.5)·22.5°,
    ``evolution.genotype.decode_optics``), the rest as it was."""
    from evolution.genotype import FIELD_BITS, GENETIC_COUNT_BITS, MAX_EYES
    start = FIELD_BITS + GENETIC_COUNT_BITS
    dirs = [int(bits[start + FIELD_BITS * j: start + FIELD_BITS * (j + 1)], 2) for j in range(MAX_EYES)]
    turned = "".join(format((i + 8) % 16, f"0{FIELD_BITS}b") for i in dirs)
    return bits[:start] + turned + bits[start + FIELD_BITS * MAX_EYES:]


def given_side_eyes_behind(population):
    """A test: ``given_side_eyes`` with the layout turned half round (``turned_half_round``): the
    pair that looked ahead looks back, for lineages that drive in reverse (``travel.py``)."""
    from evolution.genotype import Genotype
    from seeing_rule import SIDE_GENOTYPE_OPTICS
    behind = turned_half_round(SIDE_GENOTYPE_OPTICS)
    return [Genotype(g.network, behind, g.blind, g.framing) for g in population]


def source_reverse_share(src: Path, task_name: str) -> float:
    """The share of its distance the champion of TASK's previous stage in curriculum ``src``
    (its ``best.json``) drives in reverse on new trials (``travel.travel``: 16 trials from seed 11)."""
    from evolution.curriculum import Curriculum
    from travel import travel

    cur = Curriculum.load(src)
    names = [st.task for st in cur.stages]
    return travel(cur.run_dir(names.index(task_name) - 1).root / "best.json")


def given_side_eyes_facing(reverse: float):
    """A test: the side-eyed layout facing a lineage's way of travel: turned half round
    (``given_side_eyes_behind``) when its champion drives more than half its distance in reverse
    (``reverse``, ``source_reverse_share``), else as the rule has it (``given_side_eyes``)."""
    return given_side_eyes_behind if reverse > 0.5 else given_side_eyes


def random_networks(seed: int):
    """A test: generation 0 of random networks (``evolution.genotype.random_genotype``, the
    stored stages' 30 genes, drawn from a generator seeded by the run's seed) with
    ``seeing_rule.py``'s eyes, as many as the seed population: the shape stage without the
    earlier stages' wiring."""
    def adapt(population):
        import numpy as np

        from evolution.genotype import DEFAULT_GENES, random_genotype
        rng = np.random.default_rng([seed, 16])
        return given_eyes([random_genotype(rng, genes=DEFAULT_GENES, receptor_elevation=True) for _ in population])
    return adapt


def _prestage(job) -> str:
    """Stages PRE (one or more, in order) before TASK, for one seed of a to-level succession:
    the first PRE from the population TASK's stage started from, with the seeing rule's eyes
    given (``eyes``) and elevations genetic, each PRE to its level (confirmed on
    ``level_trials``) or ``pre_budget`` (``{tag}-PRE-sN/``), each from the last one's last
    population; then TASK from the last PRE's, to its level or ``budget`` (``{tag}-TASK-sN/``,
    the ``grouped.json`` record the report reads). Each stage has its stored stage's
    experiment (a faded step, not among the stored stages, TASK's: ``_stage_again``). All
    one worst of 4 a generation, ``paired`` as asked; ``tag`` is ``[paired-]NAME[-eyes]``."""
    src, pres, pre_budget, task_name, budget, level_trials, level_rule, eyes, paired, name = job
    from evolution.curriculum import Curriculum

    seed = src.name.rsplit("-s", 1)[1]
    tag = f"{'paired-' if paired else ''}{name}{'-eyes' if eyes else ''}"
    cur = Curriculum.load(src)
    names = [st.task for st in cur.stages]
    seed_run = cur.run_dir(names.index(task_name) - 1).root
    lines = []
    for k, stage in enumerate([*pres, task_name]):
        dst = RUNS / f"{tag}-{stage}-s{seed}"
        ev, task, rec, rec_path = _stage_again(
            src, stage, dst, "grouped.json",
            {"trial_groups": 1, "generations": budget if stage == task_name else pre_budget,
             "receptor_elevation": True, "paired_swaps": paired},
            given_eyes if eyes and k == 0 else None,
            {"unconfirmed": 0, "confirmed": None, "level_trials": level_trials, "level_rule": level_rule},
            seed_run=seed_run, like=None if stage in names else task_name)
        _set_level(ev, task, rec, level_trials)
        _climb(ev, task.level, rec, rec_path)
        lines.append(f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations, "
                     f"{rec['unconfirmed']} refused")
        seed_run = dst / "run"
    return "; ".join(lines)


def _in_pool(fn, jobs, workers: int) -> None:
    """Run ``fn`` on each job in ``workers`` spawned processes, printing each result line as it ends."""
    with mp.get_context("spawn").Pool(workers) as pool:
        for line in pool.imap_unordered(fn, jobs):
            print(line, flush=True)


def _source_runs(args) -> list[Path]:
    """The ``--source`` runs (``SOURCE-sN``) of the ``--seeds`` asked for; exits if there are none."""
    seeds = {str(s) for s in _seeds(args.seeds)}
    runs = [d for d in sorted(RUNS.glob(f"{args.source}-s*")) if d.name.rsplit("-s", 1)[1] in seeds]
    if not runs:
        sys.exit(f"no runs {RUNS / args.source}-s* for seeds {args.seeds}")
    return runs


def prestage(args) -> None:
    jobs = [(d, args.pre.split(","), args.pre_generations, args.task, args.generations, args.level_trials,
             args.level_rule, args.eyes, args.paired, args.name) for d in _source_runs(args)]
    _in_pool(_prestage, jobs, args.workers)


GIVEN_EYES = {"front": ("-eyes", given_eyes), "side": ("-side-eyes", given_side_eyes),
              "behind": ("-side-eyes-behind", given_side_eyes_behind),
              "travel": ("-side-eyes-travel", None)}   # chosen per seed: given_side_eyes_facing
"""``regroup``'s eyes: each one's folder tag and the eyes it gives generation 0."""


def _regroup(job) -> str:
    """A new TASK stage for one seed of a to-level succession (``run --name tolevel``): generation 0
    is the seed's previous stage's last population, the experiment the stored stage's but for
    ``trial_groups`` groups of its 4 trials per individual (``Experiment.trial_groups``: the
    fitness the mean of the groups' worsts, the level's own scale with less noise) and a level
    confirmed on ``level_trials`` fresh trials (``evolution.curriculum``). It runs to the level or
    ``budget``; ``grouped.json`` records the generation that reached it (or None), the best
    champion fitness on fresh trials, the refused tries and the generations run. With
    ``elevation`` every receptor's elevation is genetic too (``groupedK-elevated-TASK-sN/``),
    each starting horizontal (``evolution.genotype.with_elevations``), as ``elevate`` does. With
    ``paired`` the trials are paired (``Experiment.paired_swaps``; ``paired-groupedK-...``): the
    stored stages ran before pairing, and their experiment keeps it off unless asked. With
    ``scratch`` (a test) generation 0 is random networks with the seeing rule's eyes
    (``random_networks``; ``groupedK-scratch-eyes-TASK-sN/``), the experiment still the stored stage's.
    ``eyes`` is ``"front"`` (``given_eyes``; ``groupedK-eyes-...``), ``"side"`` (``given_side_eyes``;
    ``groupedK-side-eyes-...``), ``"behind"`` (``given_side_eyes_behind``;
    ``groupedK-side-eyes-behind-...``), ``"travel"`` (each seed's layout facing its way of
    travel, ``given_side_eyes_facing``, the measured reverse share and the layout in the
    record; ``groupedK-side-eyes-travel-...``) or None (``GIVEN_EYES``); ``hold`` is ``"count"``
    (mutation holds the receptor count, ``Experiment.hold_receptor_count``;
    ``...-side-eyes-held-...``, so that given eyes stay),
    ``"optics"`` (it holds the whole optics chromosome, ``Experiment.hold_optics``;
    ``...-side-eyes-fixed-...``: the given eyes exactly, only the networks evolve) or empty.
    ``common`` scores every individual of a generation on the same trials
    (``Experiment.common_trials``; ``...-common-...``); a 13th item, ``rounds`` > 0, decides a
    challenge won in its first round on that many common trials (``Experiment.challenge_trials``;
    ``...-tworound-...``); 0 (or no 13th item) is one round, as every committed stored stage ran.
    It is set, not inherited: a stored stage made again from its seed (its checkpoints are not
    committed; ``run ... --name tolevel``) takes today's default of 64, which would otherwise
    leak into an arm that is meant to start as its committed counterpart did.
    A 14th item, ``population`` > 0, a multiple of the seed stage's, runs the stage with that
    many robots, generation 0 that many copies of each of the seed stage's (``copies``;
    ``...-popN-...``), so the larger population starts from the same lineages.
    A 15th item, ``mutation`` > 0, runs the stage with that many expected flipped bits per
    genotype (``Experiment.mutation``; ``...-mutM-...``); 0 (or no 15th item) keeps the stored
    stage's (1, the paper's "of the order of one bit per genotype", as every committed arm ran).
    ``level_rule`` is how the level's confirmation is judged (``_set_level``); ``"bound"``
    tags the folder ``...-bound-...`` and ``"best"`` ``...-onbest-...`` (``RULE_TAGS``),
    so an arm judged so is a folder of its own."""
    from evolution.rundir import RunDir

    src, task_name, budget, groups, level_trials, level_rule, elevation, eyes, paired, scratch, hold, common, *rest = job
    rounds = rest[0] if rest else 0
    population = rest[1] if len(rest) > 1 else 0
    mutation = rest[2] if len(rest) > 2 else 0
    seed = int(src.name.rsplit('-s', 1)[1])
    eye_tag, adapt = GIVEN_EYES.get(eyes, ("", None))
    tag = ("-scratch-eyes" if scratch else eye_tag or ("-elevated" if elevation else "")
           ) + {"count": "-held", "optics": "-fixed"}.get(hold or "", "") + ("-common" if common else "") \
        + ("-tworound" if rounds else "") + (f"-pop{population}" if population else "") \
        + (f"-mut{mutation:g}" if mutation else "") + RULE_TAGS.get(level_rule, "")
    dst = RUNS / f"{'paired-' if paired else ''}grouped{groups}{tag}-{task_name}-s{seed}"
    rec0 = {"unconfirmed": 0, "confirmed": None, "level_trials": level_trials, "level_rule": level_rule}
    if scratch:
        adapt = random_networks(seed)
    elif eyes == "travel" and not RunDir(dst / "run").checkpoint.exists():   # a resumed run keeps its record's
        share = source_reverse_share(src, task_name)
        adapt = given_side_eyes_facing(share)
        rec0 |= {"reverse_share": share, "layout": "behind" if adapt is given_side_eyes_behind else "side"}
    if population:
        adapt = copies(population, adapt)
    ev, task, rec, rec_path = _stage_again(
        src, task_name, dst, "grouped.json",
        {"trial_groups": groups, "generations": budget, "receptor_elevation": bool(elevation or eyes or scratch),
         "paired_swaps": paired, "hold_receptor_count": hold == "count", "hold_optics": hold == "optics",
         "common_trials": bool(common), "challenge_trials": rounds,
         **({"population": population} if population else {}), **({"mutation": mutation} if mutation else {})},
        adapt, rec0)
    _set_level(ev, task, rec, level_trials)
    _climb(ev, task.level, rec, rec_path)
    return f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations, {rec['unconfirmed']} refused"


def copies(population: int, adapt=None):
    """An ``adapt`` for ``_stage_again``: ``adapt`` (if given) on the seed population, then
    ``population // len`` copies of the result, in order (the robots of a seed population of
    30 twice each for 60). A population that is not a multiple of the seed's is refused."""
    def grow(seed_population: list) -> list:
        got = adapt(seed_population) if adapt else list(seed_population)
        if population % len(got):
            raise ValueError(f"a population of {population} is not a multiple of the seed population's {len(got)}")
        return [g for g in got for _ in range(population // len(got))]
    return grow


def _seed_population_size(src: Path, task_name: str) -> int:
    """How many robots the stage before ``task_name`` in curriculum ``src`` ended with."""
    import tomllib

    from evolution.curriculum import Curriculum
    cur = Curriculum.load(src)
    i = [st.task for st in cur.stages].index(task_name)
    return int(tomllib.loads(cur.run_dir(i - 1).config.read_text())["experiment"]["population"])


def regroup(args) -> None:
    if args.population:
        for d in _source_runs(args):
            n = _seed_population_size(d, args.task)
            if args.population % n:
                sys.exit(f"--population {args.population} is not a multiple of {d.name}'s seed population of {n}")
    eyes = ("travel" if args.side_eyes_facing_travel else "behind" if args.side_eyes_behind
            else "side" if args.side_eyes else "front" if args.eyes else None)
    jobs = [(d, args.task, args.generations, args.groups, args.level_trials, args.level_rule, args.elevation, eyes,
             args.paired, args.random_networks, "optics" if args.hold_optics else "count" if args.hold_count else "",
             args.common_trials, args.challenge_trials, args.population, args.mutation)
            for d in _source_runs(args)]
    _in_pool(_regroup, jobs, args.workers)


def _arm_runs(args) -> list[Path]:
    """The seeds' folders ``SRC-TASK-sN`` of the arm ``args.src`` for ``args.seeds``; exits if there are none."""
    seeds = {str(s) for s in _seeds(args.seeds)}
    srcs = [d for d in sorted(RUNS.glob(f"{args.src}-{args.task}-s*")) if d.name.rsplit("-s", 1)[1] in seeds]
    if not srcs:
        sys.exit(f"no runs {RUNS / args.src}-{args.task}-s* for seeds {args.seeds}")
    return srcs


def continue_arm(args) -> None:
    """``continue`` (``_continue``) or ``shaped`` (``_shaped``) for each seed of the arm SRC."""
    if getattr(args, "challenge_trials", None) is not None and args.challenge_trials < 0:
        sys.exit(f"shaped: --challenge-trials must be >= 0 (0: one round), got {args.challenge_trials}")
    srcs = _arm_runs(args)
    if args.dst == args.src:
        sys.exit(f"{args.what}: DST must differ from SRC (the source arm stays as it stood)")
    jobs = [(d, RUNS / f"{args.dst}-{args.task}-s{d.name.rsplit('-s', 1)[1]}", args.task, args.generations)
            for d in srcs]
    if args.what == "shaped":
        _in_pool(_shaped, [j + (args.steps, args.short_generations, args.challenge_trials) for j in jobs],
                 args.workers)
    else:
        _in_pool(_continue, [j + (args.mutation,) for j in jobs], args.workers)


def elevate(args) -> None:
    jobs = [(d, args.task, args.generations, args.fields, args.cap, args.narrow)
            for d in sorted(RUNS.glob("incremental-gantry-s*"))
            if d.name.rsplit("-s", 1)[1] in {str(s) for s in _seeds(args.seeds)}]
    _in_pool(_elevate, jobs, args.workers)


def extend(args) -> None:
    from evolution.curriculum import Curriculum

    jobs = []
    seeds = {str(s) for s in _seeds(args.seeds)} if args.seeds else None
    for d in sorted(RUNS.glob("incremental-*-s*")):
        if seeds is not None and d.name.rsplit("-s", 1)[1] not in seeds:
            continue
        cur = Curriculum.load(d)
        for i, st in enumerate(cur.stages):
            if st.task == args.task and st.done and st.reached_at is None:  # only the stages that did not reach it
                jobs.append((cur.run_dir(i).root, args.task, args.generations, args.elitism))
    _in_pool(_extend, jobs, args.workers)


def clone_seed(seed: int, replicate: int) -> int:
    """The run seed of ``from-champion``'s replicate ``replicate`` from source seed ``seed``: apart
    from every seed a committed arm ran (1 to 8)."""
    return 1000 * seed + replicate


def _from_champion(job, watch=None) -> str:
    """One replicate of ``from-champion``: a new run of TASK whose generation 0 is the population's
    worth of copies of ``src``'s saved best (``src/run/best.json``), in that best's own stored
    setting but for the run seed (``clone_seed``) and the budget ``gens``, judged by ``src``'s
    level rule on ``src``'s level trials, its tries counted from 0 (a new run). A test of what
    evolution does from one champion, not a method: it starts from a single genotype, with none of
    the population's variety. ``grouped.json`` records the source and the replicate. A run under
    way resumes; one that reached its level or its budget is not run again. ``watch``: as
    ``_climb``'s. A 6th item, ``mutation`` > 0, sets the expected flipped bits per genotype
    (``Experiment.mutation``, recorded as ``mutation``); 0 (or none) keeps the best's stored setting."""
    import json

    from evolution.config import stored_experiment
    from evolution.genotype import load_genotype
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    src, dst, task_name, gens, replicate, *rest = job
    mutation = rest[0] if rest else 0
    task = get_task(task_name)
    run = RunDir(dst / "run")
    rec_path = dst / "grouped.json"
    if run.checkpoint.exists():
        rec = json.loads(rec_path.read_text())
        if rec["reached_at"] is not None:
            return f"{dst.name}: reached before, at {rec['reached_at']}"
        ev = _resumed(run, task.scene, gens)
    else:
        best_path = src / "run" / "best.json"
        source = json.loads((src / "grouped.json").read_text())
        info = json.loads(best_path.read_text())["info"]
        g = load_genotype(best_path)
        seed = clone_seed(int(src.name.rsplit("-s", 1)[1]), replicate)
        exp = stored_experiment(info["config"]["experiment"], str(best_path)).replace(
            seed=seed, generations=gens, record="none", **({"mutation": mutation} if mutation else {}))
        if exp.task != task.name:
            raise ValueError(f"{best_path}: a {exp.task} champion, not {task.name}")
        dst.mkdir(parents=True, exist_ok=True)
        ev = Evolution(exp, run, task.scene, backend_options=task.backend_options)
        ev.start(population=[g] * exp.population)
        rec = {"reached_at": None, "best_fresh": None, "generations": 0, "unconfirmed": 0, "confirmed": None,
               "level_trials": source["level_trials"], "level_rule": source["level_rule"],
               "from_champion": {"folder": src.name, "generation": info["generation"],
                                 "individual": info["individual"]},
               "replicate": replicate, "run_seed": seed, **({"mutation": mutation} if mutation else {})}
        rec_path.write_text(json.dumps(rec))
    _set_level(ev, task, rec, rec["level_trials"])
    _climb(ev, task.level, rec, rec_path, watch=watch)
    return f"{dst.name}: reached at {rec['reached_at']}, {ev.generation} generations, {rec['unconfirmed']} refused"


def from_champion(args) -> None:
    """``from-champion``: ``--replicates`` runs from each ``--seeds`` source's saved best (``_from_champion``)."""
    srcs = _arm_runs(args)
    missing = [d.name for d in srcs if not (d / "run" / "best.json").is_file() or not (d / "grouped.json").is_file()]
    if missing:
        sys.exit(f"from-champion: no run/best.json or grouped.json in {', '.join(missing)}")
    jobs = [(d, RUNS / f"{args.dst}-{args.task}-s{d.name.rsplit('-s', 1)[1]}-r{r}", args.task, args.generations, r,
             args.mutation) for d in srcs for r in _seeds(args.replicates)]
    _in_pool(_from_champion, jobs, args.workers)


def run(args) -> None:
    seeds = _seeds(args.seeds)
    jobs = []
    scratch = [t for t in args.scratch.split(",") if t]
    known = {**SUCCESSIONS, **VARIANTS}
    for tag in args.successions.split(","):
        if tag not in known:
            sys.exit(f"unknown succession {tag!r}: one of {', '.join(known)}")
        budget = args.budget or BUDGETS.get(tag, BUDGETS["gantry"])
        if args.budgets:
            budget = [int(b) for b in args.budgets.split(",")]
            if len(budget) != len(known[tag]):
                sys.exit(f"--budgets gives {len(budget)} budgets for the {len(known[tag])} tasks of {tag}")
        if not args.no_incremental:
            jobs += [("inc", tag, s, known[tag], budget, args.population, args.steps, args.name, args.level_trials,
                      args.level_rule) for s in seeds]
        # a succession's first stage starts from a random population: its scratch run is that stage
        per_task = budget if isinstance(budget, list) else [budget] * len(known[tag])
        jobs += [("scratch", tag, s, [t], per_task[i], args.population, args.steps, args.name, args.level_trials,
                  args.level_rule)
                 for i, t in enumerate(known[tag]) if i and t in scratch for s in seeds]
    # the longest first, so no long run is left alone at the end
    jobs.sort(key=lambda j: -(sum(j[4]) if isinstance(j[4], list) else len(j[3]) * j[4]))
    RUNS.mkdir(parents=True, exist_ok=True)
    _in_pool(_one, jobs, args.workers)


def main(argv=None) -> None:
    from evolution.champions import LEVEL_RULES
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run")
    r.add_argument("--seeds", default="1-8")
    r.add_argument("--budget", type=int, default=0, help="generations per stage [BUDGETS of the succession]")
    r.add_argument("--budgets", default="",
                   help="comma-separated generation budgets, one per task of the succession [--budget for each]")
    r.add_argument("--name", default="incremental",
                   help="the incremental runs' directory prefix (NAME-SUCCESSION-sN) [incremental]")
    r.add_argument("--no-incremental", action="store_true",
                   help="only the scratch runs (NAME-scratch-TASK-sN when --name is given)")
    r.add_argument("--population", type=int, default=30)
    r.add_argument("--level-trials", type=int, default=0,
                   help="fresh trials a level is confirmed on (evolution.curriculum; 0, as every committed run "
                        "but the confirmed arm was judged: on the re-evaluation alone) [0]")
    r.add_argument("--level-rule", choices=LEVEL_RULES, default="point", help=LEVEL_RULE_HELP)
    r.add_argument("--steps", type=int, default=300)
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--successions", default="gantry,paper", help="which SUCCESSIONS (or VARIANTS) to run, in order")
    r.add_argument("--scratch", default=",".join(t for v in SUCCESSIONS.values() for t in v),
                   help="tasks also evolved from scratch")
    e = sub.add_parser("extend", help="continue each incremental run's TASK stage (a copy) to GENERATIONS")
    e.add_argument("task")
    e.add_argument("generations", type=int)
    e.add_argument("--workers", type=int, default=2)
    e.add_argument("--seeds", default="", help="only these seeds (a-b) [all]")
    e.add_argument("--elitism", type=int, default=0,
                   help="continue with this many elites (not in the paper; a separate copy, extended-eliteK-...)")
    v = sub.add_parser("elevate", help="the TASK stage again from the previous stage's population, with every "
                                       "receptor's elevation under genetic control, to GENERATIONS")
    v.add_argument("task")
    v.add_argument("generations", type=int)
    v.add_argument("--seeds", default="1-8")
    v.add_argument("--workers", type=int, default=2)
    v.add_argument("--fields", action="store_true",
                   help="each receptor's acceptance angle genetic too (fields-TASK-sN/, genotype format 4)")
    v.add_argument("--narrow", type=int, default=0, choices=range(0, 17), metavar="N",
                   help="set every robot's shared acceptance angle to N·π/16 first (narrowedN-TASK-sN/): "
                        "a test, not a method [off]")
    v.add_argument("--cap", type=int, default=0,
                   help="stop each run at this many generations (resumable to GENERATIONS later) [no cap]")
    g = sub.add_parser("regroup", help="the TASK stage again from each to-level run's previous stage's population, "
                                       "with GROUPS groups of 4 trials per individual and confirmed levels")
    g.add_argument("task")
    g.add_argument("generations", type=int)
    g.add_argument("--groups", type=int, default=4)
    g.add_argument("--level-trials", type=int, default=32)
    g.add_argument("--level-rule", choices=LEVEL_RULES, default="point", help=LEVEL_RULE_HELP)
    g.add_argument("--elevation", action="store_true",
                   help="each receptor's elevation under genetic control too (each starts horizontal)")
    g.add_argument("--eyes", action="store_true",
                   help="a test: every robot given the eyes of seeing_rule.py (elevations genetic) before the stage")
    g.add_argument("--side-eyes", action="store_true",
                   help="a test: every robot given the side-eyed rule's six receptors (seeing_rule.py --side-eyes; "
                        "elevations genetic) before the stage (groupedK-side-eyes-...)")
    g.add_argument("--side-eyes-behind", action="store_true",
                   help="a test: --side-eyes with the layout turned half round, for lineages that drive in reverse "
                        "(travel.py; groupedK-side-eyes-behind-...)")
    g.add_argument("--side-eyes-facing-travel", action="store_true",
                   help="a test: --side-eyes turned half round for each seed whose previous stage's champion drives "
                        "more than half its distance in reverse (travel.py), as given otherwise; the share and the "
                        "layout in grouped.json (groupedK-side-eyes-travel-...)")
    g.add_argument("--hold-count", action="store_true",
                   help="a test: mutation leaves the receptor count (Experiment.hold_receptor_count), so given eyes "
                        "stay (...-held-...)")
    g.add_argument("--hold-optics", action="store_true",
                   help="a test: mutation leaves the whole optics chromosome (Experiment.hold_optics), so the given "
                        "eyes stay exactly and only the networks evolve (...-fixed-...)")
    g.add_argument("--challenge-trials", type=int, default=0,
                   help="a champion that wins a challenge's first round decided on this many common trials "
                        "(Experiment.challenge_trials; ...-tworound-...); 0: one round, as every committed stored stage ran, "
                        "whatever a stored stage made again says")
    g.add_argument("--common-trials", action="store_true",
                   help="every individual of a generation on the same trials (Experiment.common_trials, common "
                        "random numbers; ...-common-...)")
    g.add_argument("--population", type=int, default=0,
                   help="robots a generation, a multiple of the seed population's, generation 0 that many copies of "
                        "each seed robot (...-popN-...); 0: the stored stage's [0]")
    g.add_argument("--mutation", type=float, default=0,
                   help="expected flipped bits per genotype (Experiment.mutation; ...-mutM-...); 0: the stored "
                        "stage's, 1 [0]")
    g.add_argument("--paired", action="store_true",
                   help="a swap task's trials paired (Experiment.paired_swaps: the odd trial its partner's start "
                        "half turned; paired-groupedK-...); the stored stage ran without")
    g.add_argument("--random-networks", action="store_true",
                   help="a test: generation 0 random networks with the eyes of seeing_rule.py, not the previous "
                        "stage's population (groupedK-scratch-eyes-...)")
    g.add_argument("--source", default="tolevel-wander-gantry", help="the runs whose stages seed it [%(default)s]")
    g.add_argument("--seeds", default="1-8")
    g.add_argument("--workers", type=int, default=2)
    q = sub.add_parser("prestage", help="stages PRE (comma-separated, in order) before TASK, the first from the "
                                        "population TASK's to-level stage started from, then TASK from the last "
                                        "one's; confirmed levels, one worst of 4")
    q.add_argument("pre")
    q.add_argument("pre_generations", type=int)
    q.add_argument("task")
    q.add_argument("generations", type=int)
    q.add_argument("--level-trials", type=int, default=32)
    q.add_argument("--level-rule", choices=LEVEL_RULES, default="point", help=LEVEL_RULE_HELP)
    q.add_argument("--eyes", action="store_true",
                   help="every robot given the eyes of seeing_rule.py (elevations genetic) before PRE")
    q.add_argument("--paired", action="store_true", help="a swap task's trials paired (Experiment.paired_swaps)")
    q.add_argument("--name", default="prestage",
                   help="the runs' directory prefix ([paired-]NAME[-eyes]-STAGE-sN) [%(default)s]")
    q.add_argument("--source", default="tolevel-wander-gantry", help="the runs whose stages seed it [%(default)s]")
    q.add_argument("--seeds", default="1-8")
    q.add_argument("--workers", type=int, default=2)
    for name, text in (("continue", "copy each seed's run of the regrouped arm SRC (SRC-TASK-sN, with its "
                                     "checkpoint) to DST-TASK-sN and continue it to GENERATIONS, nothing else changed"),
                       ("shaped", "continue as `continue` does, but the first SHORT_GENERATIONS generations on "
                                  "trials of STEPS steps (a shaping: the search weighs more), then to GENERATIONS "
                                  "on the task's own")):
        c = sub.add_parser(name, help=text)
        c.add_argument("src")
        c.add_argument("dst")
        c.add_argument("task")
        c.add_argument("generations", type=int)
        if name == "shaped":
            c.add_argument("--steps", type=int, default=100)
            c.add_argument("--short-generations", type=int, default=250)
            c.add_argument("--challenge-trials", type=int, default=None,
                           help="from the copy's first generation on, a challenge's second round to this many "
                                "trials (Experiment.challenge_trials; 0: one round); default: as the source ran")
        else:
            c.add_argument("--mutation", type=float, default=0,
                           help="from the copy's first generation on, this many expected flipped bits per genotype "
                                "(Experiment.mutation); 0: as the source ran [0]")
        c.add_argument("--seeds", default="1-8")
        c.add_argument("--workers", type=int, default=2)
    f = sub.add_parser("from-champion", help="a test: REPLICATES new runs of TASK from each seed's saved best of "
                                             "the arm SRC, generation 0 copies of it (DST-TASK-sN-rR), to GENERATIONS")
    f.add_argument("src")
    f.add_argument("dst")
    f.add_argument("task")
    f.add_argument("generations", type=int)
    f.add_argument("--seeds", default="1-8")
    f.add_argument("--replicates", default="1-8", help="the replicates (a-b), each its own run seed (clone_seed)")
    f.add_argument("--mutation", type=float, default=0,
                   help="expected flipped bits per genotype (Experiment.mutation); 0: the best's stored setting [0]")
    f.add_argument("--workers", type=int, default=2)
    sub.add_parser("report")
    args = p.parse_args(argv)
    from evolution.config import MAX_MUTATION
    if not 0 <= getattr(args, "mutation", 0) <= MAX_MUTATION:   # Experiment's bounds, refused before any run starts
        sys.exit(f"{args.what}: --mutation must be from 0 to {MAX_MUTATION:g} expected flipped bits per genotype, "
                 f"got {args.mutation:g}")
    if args.what == "run":
        run(args)
    elif args.what == "extend":
        extend(args)
    elif args.what == "elevate":
        elevate(args)
    elif args.what == "regroup":
        regroup(args)
    elif args.what == "prestage":
        prestage(args)
    elif args.what in ("continue", "shaped"):
        continue_arm(args)
    elif args.what == "from-champion":
        from_champion(args)
    else:
        from curriculum_figures import report
        report(OUT, RUNS, SUCCESSIONS)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    main()
