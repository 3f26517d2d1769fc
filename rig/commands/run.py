"""``rig run GENOTYPE``: one genotype's trials, scored in the setting that produced it.

The setting (fitness or task, scene, steps, wall response, D(t) point, robot and
network constants) comes, last one winning, from the defaults, the genotype file's
``info.config`` (``best.json`` carries it, ``evolution.champions``), ``--run RUN``'s
``config.toml`` and stored scene, and the flags ``--fitness``, ``--task``, ``--steps``,
``--scene``. The trials' seeds come from ``--seed`` through their own stream, never
one a run draws. It prints each trial, the worst, and the mean with its Student-t 95 %
interval; for a ``best.json`` it also says whether this mean lies in the stated interval.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

RUN_STREAM = 0x72756E
"""Mixed into ``--seed`` so ``rig run``'s trial seeds never equal those a run with that seed draws."""


def _run_setting(run: Path) -> dict:
    """A run directory's experiment, robot and network tables and its stored scene."""
    from evolution.config import ConfigError

    from rig import safeio

    if not (run / "config.toml").exists():
        raise ConfigError(f"{run}: not a run directory (no config.toml)")
    tables = safeio.load_toml(run / "config.toml", limit=1 << 20, error=ConfigError, what="run config")
    out = {k: tables[k] for k in ("experiment", "robot", "network") if isinstance(tables.get(k), dict)}
    try:
        scene = json.loads((run / "checkpoint.json").read_text(encoding="utf-8")).get("scene")
    except (OSError, ValueError, AttributeError):
        scene = None
    if isinstance(scene, dict):
        out["scene"] = scene
    return out


def trial_specs(exp, task, trials: int, seed: int) -> list:
    """``rig run``'s trials of one genotype: their seeds drawn from ``[seed, RUN_STREAM]``, and a
    swap task's odd trials paired with their even partners where ``exp.paired_swaps`` says so."""
    import numpy as np

    from evolution.episode import EpisodeSpec

    seeds = np.random.default_rng([seed, RUN_STREAM]).integers(0, 2**63 - 1, size=trials)
    specs = [EpisodeSpec(0, t, int(s)) for t, s in enumerate(seeds)]
    return task.pair_trials(specs) if task is not None and exp.paired_swaps else specs


def _resolve(info_config: dict | None, run_config: dict | None, flags: dict):
    """(experiment, robot, network, scene, where-from) of the scoring, from the layers."""
    from controller import NetworkParams
    from evolution.config import ConfigError, Experiment, stored_experiment
    from rig.interface import RobotParams
    from rig.scene import load_scene, scene_from_dict

    exp_d: dict = {}
    robot_d: dict = {}
    net_d: dict = {}
    scene_d = None
    sources = []
    for name, layer in (("the genotype file", info_config), ("--run", run_config)):
        if layer:
            sources.append(name)
            exp_d.update(layer.get("experiment", {}))
            robot_d.update(layer.get("robot", {}))
            net_d.update(layer.get("network", {}))
            scene_d = layer.get("scene", scene_d)
    exp = stored_experiment(exp_d, "the genotype's setting") if exp_d else Experiment()
    changes = {k: v for k, v in flags.items() if v is not None}
    if changes.get("task") is not None or changes.get("scene") is not None:
        scene_d = None
    if "task" in changes and changes["task"] == "none":
        changes["task"] = ""
    if changes.get("fitness") and "task" not in changes:
        changes["task"] = ""  # an explicit evaluation function means the paper's room, not a task
    try:
        exp = exp.replace(**changes)
        robot = RobotParams(**robot_d)
        network = NetworkParams(**net_d)
    except TypeError as e:
        raise ConfigError(f"the genotype's stored setting does not fit this version: {e}") from None
    task = None
    options = {}
    if exp.task:
        from evolution.tasks import get_task
        task = get_task(exp.task)
        scene, options = task.scene, task.backend_options
    elif scene_d is not None:
        scene = scene_from_dict(scene_d, "the genotype's stored scene")
    else:
        scene = load_scene(exp.scene)
    if (flags.get("fitness") or flags.get("task") or flags.get("steps") or flags.get("scene")
            or flags.get("paired_swaps") is not None):
        sources.append("flags")
    return exp, robot, network, scene, task, options, ", ".join(sources) or "the defaults (the file names no setting)"


@click.command("run")
@click.argument("genotype", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--backend", type=click.Choice(["sim", "gantry"]), default="sim", show_default=True)
@click.option("--run", "run_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Score in this run's setting (its config.toml and scene).")
@click.option("--fitness", type=click.Choice(["e1", "e2", "e3"]), default=None,
              help="Evaluation function [the genotype's setting, else e3].")
@click.option("--task", default=None, help="Score on this task of `rig tasks` ('none' = the paper's room).")
@click.option("--trials", type=click.IntRange(min=1), default=16, show_default=True)
@click.option("--steps", type=click.IntRange(min=1), default=None, help="Steps per trial [the setting's, else 300].")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True)
@click.option("--scene", default=None, help="Scene name or TOML file [the setting's, else cylinder].")
@click.option("--record", "record_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the trials to this MCAP file (for rig replay).")
@click.option("--port", default=None, help="Gantry: GRBL port or mockgrbl://NAME.")
@click.option("--camera", default=None, help="Gantry: camera source or sim://NAME.")
@click.option("--calibration", type=click.Path(dir_okay=False, path_type=Path), default=None)
@click.option("--touch-port", default=None)
@click.option("--paired-swaps/--independent-swaps", "paired_swaps", default=None,
              help="A swap task's odd trials: their even partner's start half turned (paired), or drawn on "
                   "their own [the genotype's setting; paired for a genotype without one].")
def command(genotype, backend, run_dir, fitness, task, trials, steps, seed, scene, record_path, port, camera,
            calibration, touch_port, paired_swaps):
    """Run one GENOTYPE (JSON) for --trials trials from random starts and print the scores."""
    from evolution.episode import run_batch
    from evolution.fitness import worst_of_trials
    from evolution.genotype import load_genotype
    from evolution.stats import mean_interval

    from rig.commands.evolve import _open_gantry

    if record_path is not None:  # before the trials run: a path that cannot be written stops here
        try:
            record_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            blocker = next((p for p in record_path.parents if p.exists() and not p.is_dir()), None)
            why = f"{blocker} is a file, not a directory" if blocker else e.strerror or str(e)
            raise click.BadParameter(f"{record_path}: cannot make its directory ({why})",
                                     param_hint="--record") from None
    g = load_genotype(genotype)  # refuses a malformed file in one line before anything else
    info = json.loads(genotype.read_text(encoding="utf-8")).get("info")
    info = info if isinstance(info, dict) else {}
    cfg = info.get("config") if isinstance(info.get("config"), dict) else None
    exp, robot, network, sc, tk, options, source = _resolve(
        cfg, _run_setting(run_dir) if run_dir else None,
        {"fitness": fitness, "task": task, "steps": steps, "scene": scene, "paired_swaps": paired_swaps})
    exp.replace(blind=g.blind)  # refuses E2 for a blind genotype, in one line
    from evolution.resources import check_run_fits
    check_run_fits(1, trials, exp.steps, len(g.network) // 12 + 1)
    if not exp.task:
        from evolution.arena import check_start_room
        check_start_room(sc, robot.radius)
    specs = trial_specs(exp, tk, trials, seed)
    if backend == "gantry":
        rig = _open_gantry(port, camera, calibration, touch_port, sc, seed)
    else:
        from sim import SimParams, SimRig
        rig = SimRig(trials, SimParams(robot=robot, wall_response=exp.wall_response, pose_grid=exp.pose_grid), **options)
    try:
        res = run_batch(rig, sc, [g], specs, steps=exp.steps, fitness=exp.fitness, robot=robot, network=network,
                        record=record_path is not None, task=tk, link_cost=exp.link_cost,
                        distance_point=exp.distance_point)
    finally:
        rig.close()
    net, optics = g.decode(network)
    what = f"task {exp.task}" if exp.task else exp.fitness.upper()
    click.echo(f"{genotype}: {'blind' if g.blind else f'alpha {optics.acceptance:.3f} beta {optics.eccentricity:.3f}'}, "
               f"{net.n_hidden} hidden units, {net.n_links} links; {what} over {trials} trials of {exp.steps} steps")
    swaps = f", swaps {'paired' if exp.paired_swaps else 'independent'}" if tk is not None and tk.swap else ""
    click.echo(f"  setting from {source}: scene {sc.name}, wall response {exp.wall_response}, "
               f"D(t) at the {exp.distance_point}{swaps}")
    for t, s in enumerate(res.scores):
        click.echo(f"  trial {t}: {s:.6g}")
    worst = float(worst_of_trials(res.scores[None, :])[0])
    click.echo(f"  worst: {worst:.6g}")
    if trials >= 2:
        iv = mean_interval(res.scores)
        click.echo(f"  mean: {iv.mean:.6g}  95% CI [{iv.lo:.6g}, {iv.hi:.6g}] (Student t, {iv.n} trials; sd {iv.sd:.4g})")
        stated = info.get("score") if isinstance(info.get("score"), dict) else None
        from evolution.config import LEGACY_SETTINGS
        made = (cfg or {}).get("experiment", {})
        same = (made.get("task", "") == exp.task and made.get("fitness") == exp.fitness
                and made.get("steps") == exp.steps and made.get("wall_response") == exp.wall_response
                and made.get("pose_grid", LEGACY_SETTINGS["pose_grid"]) == exp.pose_grid
                and made.get("distance_point") == exp.distance_point
                and made.get("paired_swaps", LEGACY_SETTINGS["paired_swaps"]) == exp.paired_swaps)
        if stated and same and "ci95" in stated:
            lo, hi = stated["ci95"]
            inside = lo <= iv.mean <= hi
            click.echo(f"  stated in the file: mean {stated['mean']:.6g} [{lo:.6g}, {hi:.6g}] over {stated['trials']} "
                       f"trials; this mean is {'inside' if inside else 'OUTSIDE'} it")
            if isinstance(stated.get("sd"), (int, float)) and isinstance(stated.get("trials"), int) \
                    and stated["trials"] >= 2:
                from evolution.stats import Interval, welch_difference
                d = welch_difference(iv, Interval(stated["mean"], lo, hi, float(stated["sd"]), stated["trials"]))
                click.echo(f"  this mean minus the stated one: {d.mean:+.4g} [{d.lo:+.4g}, {d.hi:+.4g}] "
                           f"(Welch 95 %, {d.n} df): {'consistent' if d.lo <= 0 <= d.hi else 'they DIFFER'}")
    if record_path is not None:
        from rig.record import GenerationWriter
        with GenerationWriter(record_path, 0) as w:
            for e in res.episodes:
                e.meta.fitness = worst
                w.write(e, show=True)  # a few episodes: each with its per-step Foxglove messages
        click.echo(f"  recorded to {record_path}")
