"""``rig run GENOTYPE``: one genotype's trials on a backend, each trial's score and the worst."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("run")
@click.argument("genotype", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--backend", type=click.Choice(["sim", "gantry"]), default="sim", show_default=True)
@click.option("--fitness", type=click.Choice(["e1", "e2", "e3"]), default="e3", show_default=True)
@click.option("--trials", type=click.IntRange(min=1), default=4, show_default=True)
@click.option("--steps", type=click.IntRange(min=1), default=300, show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True)
@click.option("--scene", default="cylinder", show_default=True, help="Scene name or TOML file.")
@click.option("--record", "record_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the trials to this MCAP file (for rig replay).")
@click.option("--port", default=None, help="Gantry: GRBL port or mockgrbl://NAME.")
@click.option("--camera", default=None, help="Gantry: camera source or sim://NAME.")
@click.option("--calibration", type=click.Path(dir_okay=False, path_type=Path), default=None)
@click.option("--touch-port", default=None)
def command(genotype, backend, fitness, trials, steps, seed, scene, record_path, port, camera, calibration, touch_port):
    """Run one GENOTYPE (JSON) for --trials trials from random starts and print the scores."""
    import numpy as np

    from controller import NetworkParams
    from evolution.config import Experiment
    from evolution.episode import EpisodeSpec, run_batch
    from evolution.fitness import worst_of_trials
    from evolution.genotype import load_genotype
    from rig.interface import RobotParams
    from rig.scene import load_scene

    from rig.commands.evolve import _open_gantry

    if record_path is not None:  # before the trials run: a path that cannot be written stops here
        try:
            record_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            blocker = next((p for p in record_path.parents if p.exists() and not p.is_dir()), None)
            why = f"{blocker} is a file, not a directory" if blocker else e.strerror or str(e)
            raise click.BadParameter(f"{record_path}: cannot make its directory ({why})",
                                     param_hint="--record") from None
    g = load_genotype(genotype)
    if record_path is not None:  # before the trials run: a place that cannot hold the file ends here, in one line
        try:
            record_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise click.UsageError(f"--record {record_path}: cannot make its directory ({e.strerror or e})") from None
    from evolution.resources import check_run_fits
    check_run_fits(1, trials, steps, len(g.network) // 12 + 1)
    Experiment(fitness=fitness, blind=g.blind)  # refuses E2 for a blind genotype, in one line
    sc = load_scene(scene)
    from evolution.arena import check_start_room
    check_start_room(sc, RobotParams().radius)
    robot, network = RobotParams(), NetworkParams()
    seeds = np.random.default_rng(seed).integers(0, 2**63 - 1, size=trials)
    specs = [EpisodeSpec(0, t, int(s)) for t, s in enumerate(seeds)]
    if backend == "gantry":
        rig = _open_gantry(port, camera, calibration, touch_port, sc, seed)
    else:
        from sim import SimParams, SimRig
        rig = SimRig(trials, SimParams(robot=robot))
    try:
        res = run_batch(rig, sc, [g], specs, steps=steps, fitness=fitness, robot=robot, network=network,
                        record=record_path is not None)
    finally:
        rig.close()
    net, optics = g.decode(network)
    click.echo(f"{genotype}: {'blind' if g.blind else f'alpha {optics.acceptance:.3f} beta {optics.eccentricity:.3f}'}, "
               f"{net.n_hidden} hidden units, {net.n_links} links; {fitness.upper()} over {trials} trials of {steps} steps")
    for t, s in enumerate(res.scores):
        click.echo(f"  trial {t}: {s:.6g}")
    click.echo(f"  worst: {float(worst_of_trials(res.scores[None, :])[0]):.6g}")
    if record_path is not None:
        from rig.record import GenerationWriter
        with GenerationWriter(record_path, 0) as w:
            for e in res.episodes:
                e.meta.fitness = float(worst_of_trials(res.scores[None, :])[0])
                w.write(e, show=True)  # a few episodes: each with its per-step Foxglove messages
        click.echo(f"  recorded to {record_path}")
