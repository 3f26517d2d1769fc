"""``rig curriculum``: incremental evolution over a succession of tasks."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click

from evolution.champions import LEVEL_RULES


@click.command("curriculum")
@click.option("--tasks", "task_list", default=None, help="Comma-separated task names (see `rig tasks`).")
@click.option("--levels", default=None, help="Comma-separated fitness levels, one per task [each task's own].")
@click.option("--budget", default="30", show_default=True,
              help="Generation budget per task: one number for every task, or comma-separated, one per task.")
@click.option("--backend", type=click.Choice(["sim", "gantry"]), default="sim", show_default=True)
@click.option("--blind/--sighted", default=False)
@click.option("--population", type=click.IntRange(min=2), default=40, show_default=True)
@click.option("--trials", type=click.IntRange(min=1), default=4, show_default=True)
@click.option("--trial-groups", type=click.IntRange(min=1), default=None,
              help="Groups of --trials per individual, fitness the mean of their worsts [1 = the paper].")
@click.option("--steps", type=click.IntRange(min=1), default=300, show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True)
@click.option("--record", type=click.Choice(["all", "best", "none"]), default="best", show_default=True)
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None)
@click.option("--resume", type=click.Path(file_okay=False, path_type=Path), default=None)
@click.option("--executor", type=click.Choice(["local", "process", "ray"]), default="local", show_default=True)
@click.option("--workers", type=click.IntRange(min=1), default=None)
@click.option("--ray-address", default=None)
@click.option("--port", default=None, help="Gantry: GRBL port or mockgrbl://NAME.")
@click.option("--camera", default=None, help="Gantry: camera source or sim://NAME.")
@click.option("--calibration", type=click.Path(dir_okay=False, path_type=Path), default=None)
@click.option("--touch-port", default=None)
@click.option("--genetic-receptors", is_flag=True, default=False,
              help="Put the receptor count and directions under genetic control (1-6 eyes).")
@click.option("--receptor-elevation", is_flag=True, default=False,
              help="With --genetic-receptors: each receptor's elevation too, anywhere on the panorama.")
@click.option("--receptor-acceptance", is_flag=True, default=False,
              help="With --receptor-elevation: each receptor's own acceptance angle too.")
@click.option("--link-cost", type=click.FloatRange(min=0.0), default=0.0, show_default=True,
              help="Fitness cost per network link.")
@click.option("--level-trials", type=click.IntRange(min=0), default=None,
              help="Fresh trials a level is confirmed on before a task moves on, drawn for that alone "
                   "(0: judged on the champions' re-evaluation alone) [128].")
@click.option("--level-rule", type=click.Choice(list(LEVEL_RULES)), default=None,
              help="How the confirmation is judged: bound, its lower confidence bound at an error spent over the "
                   "stage's tries (5 % in all); best, the same bound, tried only on a new best chosen on the "
                   "level's scale (the default); or point, the fitness itself, as plans before 2026-12-24 [best].")
def command(task_list, levels, budget, backend, blind, population, trials, trial_groups, steps, seed, record, out, resume, executor,
            workers, ray_address, port, camera, calibration, touch_port, genetic_receptors, receptor_elevation,
            receptor_acceptance, link_cost, level_trials, level_rule):
    """Evolve task after task, each task's population seeded from the last one's."""
    from evolution.curriculum import Curriculum
    from evolution.rundir import RunDir
    from rig.cli import attach_run_log
    from rig.commands.evolve import default_run_dir

    root_dir = RunDir(resume if resume is not None else out or default_run_dir("curriculum", blind))
    if resume is not None:
        Curriculum.load(resume)  # not a curriculum: refused before anything is written into it
        if level_trials is not None:
            raise click.UsageError("--level-trials is part of the plan: a resumed curriculum keeps its own")
        if level_rule is not None:
            raise click.UsageError("--level-rule is part of the plan: a resumed curriculum keeps its own")
        if trial_groups is not None:
            raise click.UsageError("--trial-groups is part of the plan: a resumed curriculum keeps its own")
    elif task_list:
        from evolution.tasks import get_task
        for t in task_list.split(","):  # an unknown task: refused before anything is written
            if t.strip():
                get_task(t.strip())
        _levels(levels)  # so are bad levels and budgets, and a level rule without the trials it needs
        _budgets(budget, len([t for t in task_list.split(",") if t.strip()]))
        from evolution.curriculum import LEVEL_RULE, LEVEL_TRIALS, check_level_rule
        check_level_rule(level_rule or LEVEL_RULE, LEVEL_TRIALS if level_trials is None else level_trials, trials,
                         click.BadParameter)
    root_dir.lock()  # one writer: a second rig on this curriculum (or --out on it) is refused, naming the first
    try:
        if resume is None and any(p.name != "rig.lock" for p in root_dir.root.iterdir()):
            raise click.UsageError(f"{root_dir.root}: exists and is not empty (use --resume {root_dir.root})")
        attach_run_log(root_dir.root / "rig.log")
        _curriculum(root_dir.root, resume, task_list, levels, budget, backend, blind, population, trials, steps,
                    seed, record, executor, workers, ray_address, port, camera, calibration, touch_port,
                    genetic_receptors, receptor_elevation, receptor_acceptance, link_cost, level_trials,
                    trial_groups=trial_groups, level_rule=level_rule)
    finally:
        root_dir.unlock()
        if resume is None and root_dir.root.is_dir() and not any(root_dir.root.iterdir()):
            root_dir.root.rmdir()


def _levels(text: str | None) -> list[float] | None:
    """``--levels``: finite numbers, comma-separated (None: each task's own)."""
    try:
        lv = [float(x) for x in text.split(",")] if text else None
    except ValueError:
        raise click.BadParameter(f"--levels must be numbers, got {text!r}") from None
    if lv is not None and not all(math.isfinite(x) for x in lv):
        raise click.BadParameter(f"--levels must be finite numbers, got {text!r}")
    return lv


def _budgets(text: str, n: int) -> list[int]:
    """``--budget``: one whole number for all ``n`` tasks, or ``n`` of them comma-separated."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        b = [int(p) for p in parts]
    except ValueError:
        raise click.BadParameter(f"--budget must be whole numbers of generations, got {text!r}") from None
    if any(x < 1 for x in b):
        raise click.BadParameter(f"--budget must be at least 1 generation, got {text!r}")
    if len(b) == 1:
        return b * n
    if len(b) != n:
        raise click.BadParameter(f"--budget gives {len(b)} budgets for {n} tasks (one, or one per task)")
    return b


def _curriculum(root, resume, task_list, levels, budget, backend, blind, population, trials, steps, seed, record,
                executor, workers, ray_address, port, camera, calibration, touch_port, genetic_receptors,
                receptor_elevation, receptor_acceptance, link_cost, level_trials=None, trial_groups=1, level_rule=None):
    from evolution.config import Experiment
    from evolution.curriculum import LEVEL_RULE, LEVEL_TRIALS, Curriculum
    from evolution.executors import make_executor

    from rig.commands.evolve import _open_gantry

    if resume is not None:
        cur = Curriculum.load(resume)
    else:
        if not task_list:
            raise click.UsageError("give --tasks a,b,c (see `rig tasks`) or --resume DIR")
        tasks = [t.strip() for t in task_list.split(",") if t.strip()]
        lv = _levels(levels)
        bud = _budgets(budget, len(tasks))
        base = Experiment(backend=backend, blind=blind, population=population, trials=trials,
                          trial_groups=trial_groups or 1, steps=steps,
                          seed=seed, record=record, genetic_receptors=genetic_receptors,
                          receptor_elevation=receptor_elevation, receptor_acceptance=receptor_acceptance,
                          link_cost=link_cost)
        from evolution.resources import check_experiment_fits
        check_experiment_fits(base)  # before the directory is made
        cur = Curriculum.plan(root, tasks, base, budget=bud, levels=lv,
                              level_trials=LEVEL_TRIALS if level_trials is None else level_trials,
                              level_rule=level_rule or LEVEL_RULE)
    if cur.base.backend == "gantry" and executor != "local":
        raise click.UsageError("the gantry drives one robot: use --executor local")
    from evolution.resources import check_experiment_fits, check_workers_fit
    check_experiment_fits(cur.base)
    check_workers_fit(executor, workers, local=ray_address is None)
    rig = None
    if cur.base.backend == "gantry":
        from evolution.tasks import get_task
        rig = _open_gantry(port, camera, calibration, touch_port, get_task(cur.stages[0].task).scene, cur.base.seed)
    ex = make_executor(executor, workers=workers, address=ray_address, rig=rig)
    click.echo(f"curriculum {cur.root}: " + " -> ".join(f"{s.task} (level {s.level:g}, <= {s.budget} gens)"
                                                       for s in cur.stages))

    def gen(i, rep):
        fresh = "" if rep.champion_fitness is None else f"  champion on fresh trials {rep.champion_fitness:9.4g}"
        if rep.level_confirmed is not None:
            fresh += f"  on the level's own trials {rep.level_confirmed:9.4g}"
            if rep.level_judged is not None and rep.level_judged != rep.level_confirmed:
                fresh += f" (lower bound {rep.level_judged:.4g})"
        click.echo(f"[{cur.stages[i].task}] gen {rep.generation:4d}  best {rep.best:9.4g}  median {rep.median:9.4g}  "
                   f"worst {rep.worst:9.4g}{fresh}  ({rep.wall_time:.2f} s)")

    def stage(i, st):
        click.echo(f"[{st.task}] moved on after generation {st.generations - 1}: {'; '.join(st.stop_reasons())}")

    try:
        cur.run(ex, gen, stage)
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM / SIGHUP (rig.cli.Interrupted)
        how = f"stopped by {e.signal_name}" if getattr(e, "signal_name", None) else "interrupted"
        try:
            click.echo(f"\n{how}; continue with: rig curriculum --resume {cur.root}", err=True)
        except OSError:
            pass
        sys.exit(getattr(e, "exit_code", 130))
    finally:
        ex.close()
        if rig is not None:
            rig.close()
    click.echo(f"done: {cur.root}/curriculum.json records where each task moved on")
