"""``rig evolve``: the project's main job (SAGA on the sim or the gantry)."""

from __future__ import annotations

import datetime as _dt
import sys
from pathlib import Path

import click

OPTION_FIELDS = ("backend", "fitness", "blind", "population", "generations", "trials", "trial_groups", "steps", "seed", "record",
                 "elitism", "scene", "task", "link_cost", "genetic_receptors", "crossover_framing", "wall_response",
                 "distance_point", "initial_genes", "reevaluate", "reevaluate_trials", "pose_grid", "receptor_elevation",
                 "receptor_acceptance", "hold_receptor_count", "hold_optics", "common_trials",
                 "challenge_trials")


def default_run_dir(fitness: str, blind: bool) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{stamp}-{fitness}-{'blind' if blind else 'sighted'}"
    p, n = base, 1
    while p.exists():
        n += 1
        p = base.with_name(f"{base.name}-{n}")
    return p


@click.command("evolve")
@click.option("--backend", type=click.Choice(["sim", "gantry"]), default=None, help="Where robots are evaluated [sim].")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="An experiment TOML ([experiment] table); flags override it.")
@click.option("--fitness", type=click.Choice(["e1", "e2", "e3"]), default=None, help="Evaluation function [e3].")
@click.option("--blind/--sighted", default=None, help="Evolve robots without photoreceptors [sighted].")
@click.option("--population", type=click.IntRange(min=2), default=None, help="Individuals per generation [40].")
@click.option("--generations", type=click.IntRange(min=1), default=None, help="Generations to run [50].")
@click.option("--trials", type=click.IntRange(min=1), default=None, help="Trials per individual, scored by the worst [4].")
@click.option("--trial-groups", type=click.IntRange(min=1), default=None,
              help="Groups of --trials per individual, fitness the mean of their worsts [1 = the paper].")
@click.option("--steps", type=click.IntRange(min=1), default=None, help="Time steps per trial [300 = 30 s].")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed of the whole run [1].")
@click.option("--elitism", type=click.IntRange(min=0), default=None, help="Best individuals kept unchanged [0, not in the paper].")
@click.option("--scene", default=None, help="Scene name or TOML file [cylinder].")
@click.option("--task", default=None, help="A task of `rig tasks` (sets scene, starts and fitness).")
@click.option("--link-cost", type=click.FloatRange(min=0), default=None, help="Fitness cost per network link [0].")
@click.option("--genetic-receptors", is_flag=True, default=None,
              help="Put the receptor count and directions under genetic control (1-6 eyes).")
@click.option("--receptor-elevation", is_flag=True, default=None,
              help="With --genetic-receptors: each receptor's elevation too, anywhere on the panorama (format 3).")
@click.option("--receptor-acceptance", is_flag=True, default=None,
              help="With --receptor-elevation: each receptor's own acceptance angle too (format 4).")
@click.option("--hold-receptor-count", is_flag=True, default=None,
              help="With --genetic-receptors: mutation leaves the receptor count as it is; directions still evolve.")
@click.option("--hold-optics", is_flag=True, default=None,
              help="A test: mutation leaves the optics chromosome as it is; only the networks evolve.")
@click.option("--common-trials", is_flag=True, default=None,
              help="Every individual of a generation on the same trials (common random numbers; not in the paper).")
@click.option("--robust", type=click.FloatRange(min=0, max=5), default=None,
              help="Evolve in a widened sim whose uncertain parameters vary per trial (sim.robust): strength [0 = off].")
@click.option("--crossover-framing", type=click.Choice(["gene", "bit"]), default=None,
              help="Network crossover cuts at gene boundaries or at any bit [gene].")
@click.option("--wall-response", type=click.Choice(["reflect", "mirror"]), default=None,
              help="A fast near-normal wall hit reflects the motion or mirrors the heading [reflect].")
@click.option("--distance-point", type=click.Choice(["centre", "axle"]), default=None,
              help="Where D(t) is measured: the body centre or the axle midpoint [centre].")
@click.option("--initial-genes", type=click.IntRange(min=1), default=None, help="Genes per generation-0 network [30].")
@click.option("--reevaluate", type=click.IntRange(min=0), default=None,
              help="Champions re-evaluated on fresh trials per generation (0 = none) [3].")
@click.option("--reevaluate-trials", type=click.IntRange(min=2), default=None, help="Fresh trials per champion [8].")
@click.option("--challenge-trials", type=click.IntRange(min=0), default=None,
              help="Common trials a champion that beats the best on the first 2 x --reevaluate-trials is decided "
                   "on, in a second round (0 = the first round alone) [64].")
@click.option("--pose-grid/--no-pose-grid", default=None,
              help="The sim's poses on a 15 um / 0.022 deg lattice, exact in a few bytes a step (sim.lattice) [on].")
@click.option("--record", type=click.Choice(["all", "best", "none"]), default=None, help="Episodes written to MCAP [all].")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None, help="New run directory.")
@click.option("--resume", type=click.Path(file_okay=False, path_type=Path), default=None, help="Continue this run.")
@click.option("--allow-config-change", is_flag=True, help="With --resume: accept flags that differ from the run's config.")
@click.option("--executor", type=click.Choice(["local", "process", "ray"]), default="local", show_default=True,
              help="In-process batch, a process pool on this machine, or Ray.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Workers for process/ray [all cores].")
@click.option("--ray-address", default=None, help="Ray cluster address (default: start a local Ray).")
@click.option("--rerun", "rerun_mode", type=click.Choice(["spawn", "serve"]), default=None, is_flag=False,
              flag_value="spawn", help="Stream each generation's best episode to the Rerun viewer.")
@click.option("--port", default=None, help="Gantry: GRBL serial port or pyserial URL (mockgrbl://NAME for the mock).")
@click.option("--camera", default=None, help="Gantry: camera index, file, URL, or sim://NAME.")
@click.option("--calibration", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Gantry: calibration TOML from `rig calibrate`.")
@click.option("--touch-port", default=None, help="Gantry: touch board serial port (default: virtual touch).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def command(config_file, resume, out, allow_config_change, executor, workers, ray_address, rerun_mode, port, camera,
            calibration, touch_port, quiet, **flags):
    """Evolve networks and eyes with SAGA (the paper's E3 sighted experiment by default)."""
    from evolution.config import Experiment, load_experiment
    from evolution.executors import make_executor
    from evolution.rundir import RunDir
    from rig.scene import load_scene

    flags = {k: v for k, v in flags.items() if v is not None}
    if "task" in flags and "fitness" in flags:
        raise click.UsageError("--task scores by the task's own fitness; drop --fitness (see `rig tasks`)")
    if resume is not None and out is not None:
        raise click.UsageError("give either --out (a new run) or --resume (an existing run), not both")
    if resume is not None:
        run = RunDir(resume)
        run.read_checkpoint()  # not a run: refused before anything is written into it
        _lock(run)  # one writer: a second rig on this run stops here, naming the first
    else:
        base = load_experiment(config_file) if config_file else Experiment()
        exp = base.replace(**flags)
        run = RunDir(out or default_run_dir(exp.task or exp.fitness, exp.blind))
        run.check_can_create()
    made = resume is None and not run.root.exists()
    try:
        requested = None
        if resume is not None:
            state = run.read_checkpoint()
            from evolution.config import stored_experiment
            stored = stored_experiment(state["experiment"], str(run.checkpoint))
            base = load_experiment(config_file) if config_file else stored
            requested = base.replace(**flags) if flags or config_file else None
            exp = requested or stored
        scene, task_opts = _scene_for(exp, load_scene)
        if exp.task and resume is None:
            exp = exp.replace(scene=scene.name)  # the resolved config names the scene the task runs in
        if exp.backend == "gantry" and executor != "local":
            raise click.UsageError(f"--executor {executor} runs only on the sim; the gantry drives one robot "
                                   "(use --executor local)")
        if not exp.task:  # a bare --scene: refuse a room with no place to start before anything is written
            from evolution.arena import check_start_room
            from rig.interface import RobotParams
            check_start_room(scene, RobotParams().radius)
        from evolution.resources import check_experiment_fits, check_workers_fit
        check_experiment_fits(exp)  # refused at once, with the estimate, rather than swapping later
        check_workers_fit(executor, workers, local=ray_address is None)
        if resume is None:
            _lock(run)
        try:
            _evolve(run, exp, resume, requested, allow_config_change, executor, workers, ray_address, rerun_mode,
                    port, camera, calibration, touch_port, quiet, scene, task_opts, make_executor)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException:
            if resume is None and run.discard_start():
                from rig.cli import add_error_note
                add_error_note(f"; the start was undone (--out {run.root} starts it again)")
            raise
    finally:
        run.unlock()
        if made and run.root.is_dir() and not any(run.root.iterdir()):
            run.root.rmdir()


def _lock(run) -> None:
    """Take the run's lock and send the log to RUN/rig.log."""
    from rig.cli import attach_run_log
    run.lock()
    attach_run_log(run.root / "rig.log")


def _evolve(run, exp, resume, requested, allow_config_change, executor, workers, ray_address, rerun_mode, port,
            camera, calibration, touch_port, quiet, scene, task_opts, make_executor):
    from evolution.loop import Evolution
    from rig.cli import run_log_summary

    streamer = _streamer(rerun_mode)  # before anything is written: a viewer that cannot start stops here
    rig = None
    if exp.backend == "gantry":
        rig = _open_gantry(port, camera, calibration, touch_port, scene, exp.seed)
    try:
        ex = make_executor(executor, workers=workers, address=ray_address, rig=rig)
        if resume is not None:
            ev = Evolution.resume(run, scene, requested, allow_changes=allow_config_change, backend_options=task_opts)
            click.echo(f"resuming {run.root} at generation {ev.generation} of {ev.exp.generations}")
        else:
            ev = Evolution(exp, run, scene, backend_options=task_opts)
            ev.start()
            what = f"task {exp.task} (scene {exp.scene})" if exp.task else exp.fitness.upper()
            click.echo(f"run {run.root}: {what} {'blind' if exp.blind else 'sighted'}, "
                       f"population {exp.population}, "
                       f"{exp.trials if exp.trial_groups == 1 else f'{exp.trial_groups} groups of {exp.trials}'} "
                       f"trials{' (common to each generation)' if exp.common_trials else ''} x {exp.steps} steps, "
                       f"{exp.generations} generations, seed {exp.seed}, backend {exp.backend}, executor {ex.name}")
        from rig.commands.progress import GenerationProgress
        shown = GenerationProgress(ev.generation, ev.exp.generations, quiet=quiet)
        try:
            while not ev.done:
                rep = _one_generation(ev, ex, shown)
                s = rep.summary
                shown.end(f"gen {rep.generation:4d} ({rep.generation + 1}/{ev.exp.generations})  best {rep.best:9.4g}  median {rep.median:9.4g}  "
                          f"worst {rep.worst:9.4g}  | best: alpha {s['acceptance']:.3f} beta {s['eccentricity']:.3f} "
                          f"{'' if s['receptors'] == 2 else str(s['receptors']) + ' eyes '}"
                          f"hidden {s['hidden']} links {s['links']}  ({rep.wall_time:.2f} s{{left}})")
                if streamer is not None and rep.best_episode is not None:
                    streamer.log_best(rep.best_episode, rep.generation)
        except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM / SIGHUP (rig.cli.Interrupted)
            shown.clear()
            how = f"stopped by {e.signal_name}" if getattr(e, "signal_name", None) else "interrupted"
            try:
                click.echo(f"\n{how}: generation {ev.generation} was not finished; the checkpoint of the last whole "
                           f"generation is kept. Continue with: rig evolve --resume {run.root}", err=True)
            except OSError:
                pass  # no terminal any more (SIGHUP)
            sys.exit(getattr(e, "exit_code", 130))
        finally:
            ev.close()  # the queued episode files and checkpoint reach the disk on every way out
            ex.close()
            if streamer is not None:
                streamer.close()
    finally:
        if rig is not None:
            rig.close()
    last = run.episode_file(ev.generation - 1) if ev.generation else None
    replay = (f", `rig replay {last} --best` replays" if last is not None and last.exists()
              else "; no episodes recorded (--record none), so none to replay" if ev.exp.record == "none" else "")
    click.echo(f"done: {ev.generation} generations in {run.root}  (fitness.csv, best.json"
               f"{', episodes/' if ev.exp.record != 'none' else ''}; `rig plot {run.root}` draws the figures{replay})"
               f"{run_log_summary()}")


def _one_generation(ev, ex, shown):
    """One generation, its progress drawn in place on a terminal (``rig.commands.progress``)."""
    shown.begin(ev.generation)
    return ev.step(ex, shown.tick if shown.live else None)


def _scene_for(exp, load_scene):
    """The scene (and backend options) of the experiment: a task's, or a scene file's."""
    if exp.task:
        from evolution.tasks import get_task
        task = get_task(exp.task)
        return task.scene, task.backend_options
    return load_scene(exp.scene), {}


def _open_gantry(port, camera, calibration, touch_port, scene, seed):
    missing = [what for what, v in (("--port (GRBL serial port or mockgrbl://NAME)", port),
                                    ("--camera (device index, file, URL or sim://NAME)", camera)) if not v]
    if missing:
        raise click.UsageError(f"--backend gantry needs {' and '.join(missing)}; `rig devices` lists ports and cameras")
    from rig.gantry import open_gantry_rig
    if port.startswith("mockgrbl://") or str(camera).startswith("sim://"):
        import sim.gantry  # noqa: F401  registers mockgrbl:// and sim:// (the simulated gantry)
    return open_gantry_rig(port, camera, calibration, scene, touch_port=touch_port, seed=seed)


def _streamer(mode):
    if mode is None:
        return None
    from rig.interface import ToytownError
    from rig.record import LiveStreamer
    from rig.record.rerun_log import server_url
    try:
        streamer = LiveStreamer(spawn=mode == "spawn", serve=mode == "serve")
    except ToytownError as e:
        why = str(e).split("; use --save", 1)[0]  # the replay command's remedy is not evolve's
        raise click.UsageError(f"--rerun {mode}: {why}; use `--rerun serve` (serves on 127.0.0.1 for a viewer to "
                               "connect) or replay the episodes afterwards with `rig replay`") from None
    if mode == "serve":
        click.echo(f"streaming each generation's best episode: open a viewer with `rerun {server_url()}`")
    return streamer
