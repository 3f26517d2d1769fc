"""``rig transfer GENOTYPE|RUN ...``: a genotype on the sim and on the gantry over the same trials.

Per trial the score on each, gantry − sim, and the step at which the paths part; then the
mean difference with its 95 % CI (paired t). ``--ingredients`` runs the six mixed
configurations too (``evolution.transfer``), and says how much of the gap each of motion,
eyes and touch carries. A RUN directory stands for its champion (``best.json``), scored
under the run's own evaluation function and scene unless flags say otherwise. The gantry
is ``--port``/``--camera`` (default: the simulated gantry ``mockgrbl://transfer`` and
``sim://transfer``, which needs no calibration file).
"""

from __future__ import annotations

import json
from pathlib import Path

import click

INGREDIENT_NOTE = ("motion = drive, motor noise and wall model; eyes = receptors from the camera or the ray cast; "
                   "touch = the gantry's touch model or the sim's")


def open_backends(port: str, camera: str, calibration, touch_port, scene, *, motor_noise: float, mode: str,
                  seed: int, trials: int, robot, wall_response: str = "mirror", pose_grid: bool = False):
    """The connected gantry and a factory ``make(ingredients from the gantry) -> Rig`` (see ``rig.swap``).

    ``calibration``: a file, a ``Calibration``, or None (a simulated bench's known truth)."""
    from rig.commands.mock_gantry import gantry_calibration
    from rig.gantry import open_gantry_rig
    from rig.swap import GantrySenses, SwapRig
    from sim import SimParams, SimRig
    from sim.senses import SimSenses

    from rig.gantry.calibration import Calibration

    cal = calibration if isinstance(calibration, Calibration) else gantry_calibration(port, camera, calibration)
    gantry = open_gantry_rig(port, camera, cal, scene, touch_port=touch_port, mode=mode, motor_noise=motor_noise,
                             params=robot, seed=seed)
    params = SimParams(robot=robot, wall_response=wall_response, pose_grid=pose_grid)

    def make(g: frozenset):
        if not g:
            return SimRig(trials, params)
        if g == {"motion", "eyes", "touch"}:
            return gantry
        on_gantry = "motion" in g
        motion = gantry if on_gantry else SimRig(1, params)
        foreign = {i for i in ("eyes", "touch") if (i in g) != on_gantry}     # sensed by the other backend
        if not foreign:
            return motion
        if on_gantry:
            provider = SimSenses(SimRig(1, params))
        else:
            provider = GantrySenses(gantry, eyes="eyes" in foreign)
        return SwapRig(motion, eyes=provider if "eyes" in foreign else None,
                       touch=provider if "touch" in foreign else None, blind_motion=on_gantry,
                       name=f"swap({', '.join(sorted(g))} from the gantry)")

    return gantry, make


def resolve(path: Path):
    """(genotype file, its run's experiment or None) for a GENOTYPE or a RUN directory."""
    from evolution.genotype import GenotypeError

    if path.is_dir():
        best = path / "best.json"
        if not best.is_file():
            raise GenotypeError(f"{path}: a run directory without best.json (no champion yet)")
        cfg = path / "config.toml"
        if not cfg.is_file():
            return best, None
        from evolution.config import ConfigError, stored_experiment
        from rig import safeio
        table = safeio.load_toml(cfg, limit=1 << 20, error=ConfigError, what="run config").get("experiment")
        return best, stored_experiment(table, str(cfg))  # a run from before a setting existed: what it ran with
    return path, None


def _setting(exp, file: Path) -> tuple[str, str, bool]:
    """The sim's wall response, the D(t) point and the pose lattice the genotype was evolved
    under: from its run's config, else from the config a ``best.json`` carries (``info.config``),
    else the readings of the runs made before these were settings (mirror, centre, no lattice)."""
    from evolution.config import LEGACY_SETTINGS
    if exp is not None:
        return exp.wall_response, exp.distance_point, exp.pose_grid
    import json
    try:
        made = json.loads(file.read_text(encoding="utf-8")).get("info", {}).get("config", {}).get("experiment", {})
    except (AttributeError, ValueError, OSError):
        made = {}
    made = made if isinstance(made, dict) else {}
    return (str(made.get("wall_response", LEGACY_SETTINGS["wall_response"])),
            str(made.get("distance_point", LEGACY_SETTINGS["distance_point"])),
            bool(made.get("pose_grid", LEGACY_SETTINGS["pose_grid"])))


@click.command("transfer")
@click.argument("genotypes", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("--fitness", type=click.Choice(["e1", "e2", "e3"]), default=None, help="Evaluation function [the run's, or e3].")
@click.option("--scene", default=None, help="Scene name or TOML file [the run's, or cylinder].")
@click.option("--trials", type=click.IntRange(min=2), default=8, show_default=True)
@click.option("--steps", type=click.IntRange(min=1), default=300, show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True, help="Seed of the trials (both backends run the same ones).")
@click.option("--distance", type=click.FloatRange(min=0, min_open=True), default=0.05, show_default=True,
              help="m apart at which two paths count as parted.")
@click.option("--ingredients", is_flag=True, help="Also run the mixed configurations: the gap per ingredient.")
@click.option("--port", default="mockgrbl://transfer", show_default=True, help="Gantry: GRBL port or mockgrbl://NAME.")
@click.option("--camera", default="sim://transfer", show_default=True, help="Gantry: camera source or sim://NAME.")
@click.option("--calibration", type=click.Path(dir_okay=False, path_type=Path), default=None)
@click.option("--touch-port", default=None)
@click.option("--motor-noise", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Gantry: relative s.d. added to each wheel speed (as rig run; the sim's wheel noise is 0.05).")
@click.option("--mode", type=click.Choice(["stepped", "continuous"]), default="stepped", show_default=True)
@click.option("--json", "json_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write every figure to this JSON file.")
def command(genotypes, fitness, scene, trials, steps, seed, distance, ingredients, port, camera, calibration, touch_port,
            motor_noise, mode, json_path):
    """Evaluate each GENOTYPE (JSON) or RUN's champion on the sim and the gantry with the same trials."""
    from controller import NetworkParams
    from evolution.config import Experiment
    from evolution.genotype import load_genotype
    from evolution.transfer import INGREDIENTS, decompose, trial_specs, transfer
    from rig.interface import RobotParams
    from rig.scene import load_scene

    robot, network = RobotParams(), NetworkParams()
    items = []
    for p in genotypes:
        file, exp = resolve(p)
        g = load_genotype(file)
        fit = fitness or (exp.fitness if exp else "e3")
        Experiment(fitness=fit, blind=g.blind)            # refuses E2 for a blind genotype, in one line
        if exp is not None and exp.task and scene is None:
            raise click.UsageError(f"{p}: a task run ({exp.task}); give --scene to transfer it")
        setting = _setting(exp, file)
        items.append((p, file, g, fit, load_scene(scene or (exp.scene if exp else "cylinder")), setting))
    specs = trial_specs(trials, seed)
    out = []
    gantry = None
    try:
        for p, file, g, fit, sc, (wall_response, distance_point, pose_grid) in items:
            if gantry is not None:
                gantry.close()
            gantry, make = open_backends(port, camera, calibration, touch_port, sc, motor_noise=motor_noise, mode=mode,
                                         seed=seed, trials=trials, robot=robot, wall_response=wall_response,
                                         pose_grid=pose_grid)
            kw = dict(steps=steps, fitness=fit, robot=robot, network=network, distance_point=distance_point)
            tr = transfer(make, g, sc, specs, distance=distance, **kw)
            _print_transfer(p, g, network, fit, trials, steps, seed, port, camera, tr)
            rec = {"genotype": str(file), "fitness": fit, "scene": sc.name, "trials": trials, "steps": steps,
                   "seed": seed, "port": port, "camera": camera, "motor_noise": motor_noise, "distance": distance,
                   "sim": tr.sim.scores.tolist(), "gantry": tr.gantry.scores.tolist(), "parting": tr.parting.tolist(),
                   "gap": _paired_dict(tr.gap)}
            if ingredients:
                d = decompose(make, g, sc, specs, known={frozenset(): tr.sim, frozenset(INGREDIENTS): tr.gantry}, **kw)
                _print_decomposition(d)
                rec["ingredients"] = {i: {"share": _paired_dict(d.share(i)), "into_sim": _paired_dict(d.into_sim(i)),
                                          "out_of_gantry": _paired_dict(d.out_of_gantry(i))} for i in INGREDIENTS}
                rec["configurations"] = {r.name: r.scores.tolist() for r in d.runs.values()}
            out.append(rec)
    finally:
        if gantry is not None:
            gantry.close()
    if json_path is not None:
        from evolution.rundir import atomic_write
        json_path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(json_path, json.dumps(out, indent=1) + "\n")
        click.echo(f"written {json_path}")


def _paired_dict(p) -> dict:
    return {"n": p.n, "mean_a": p.mean_a, "mean_b": p.mean_b, "diff": p.diff, "half_width": p.half_width}


def _print_transfer(path, g, network, fit, trials, steps, seed, port, camera, tr) -> None:
    net, optics = g.decode(network)
    eyes = "blind" if g.blind else f"alpha {optics.acceptance:.3f} beta {optics.eccentricity:.3f}"
    click.echo(f"{path}: {eyes}, {net.n_links} links; {fit.upper()}, {trials} trials x {steps} steps, seed {seed}; "
               f"sim vs gantry {port} + {camera}")
    click.echo(f"  {'trial':>5}  {'sim':>10}  {'gantry':>10}  {'gantry-sim':>10}  parted at step")
    for t in range(trials):
        p = int(tr.parting[t])
        click.echo(f"  {t:5d}  {tr.sim.scores[t]:10.5g}  {tr.gantry.scores[t]:10.5g}  "
                   f"{tr.gantry.scores[t] - tr.sim.scores[t]:10.4g}  {p if p >= 0 else 'never'}")
    gap = tr.gap
    click.echo(f"  mean: sim {gap.mean_a:.5g}, gantry {gap.mean_b:.5g}; gantry - sim {gap.text()} (paired t)")
    click.echo(f"  worst: sim {tr.sim.worst:.5g}, gantry {tr.gantry.worst:.5g}; {tr.parting_summary()}")
    click.echo(f"  ({tr.sim.seconds:.1f} s on the sim, {tr.gantry.seconds:.1f} s on the gantry)")


def _print_decomposition(d) -> None:
    from evolution.transfer import INGREDIENTS, config_name

    click.echo(f"  the gap taken apart ({INGREDIENT_NOTE}):")
    for c, r in d.runs.items():
        if 0 < len(c) < 3:
            click.echo(f"    {config_name(c):28s} mean {r.scores.mean():9.5g}  ({r.seconds:.1f} s)")
    total = d.gap.diff
    click.echo(f"    {'ingredient':10s} {'share of the gap (Shapley, 95% CI)':40s} {'% of gap':>8s}  "
               f"{'swapped into the sim':28s} swapped out of the gantry")
    for i in INGREDIENTS:
        s = d.share(i)
        pct = f"{100 * s.diff / total:7.0f}%" if total else "     n/a"
        click.echo(f"    {i:10s} {s.text(3):40s} {pct:>8s}  {d.into_sim(i).text(3):28s} {d.out_of_gantry(i).text(3)}")
