"""``rig mock-gantry``: serve a simulated GRBL 1.1h gantry on a pseudo-terminal.

Other GRBL tools (a sender, a terminal, ``rig run --backend gantry --port /dev/pts/N``)
talk to it as to a real machine, in real time. The module also holds the small helpers
the gantry commands use to reach the simulated gantry (``mockgrbl://`` and ``sim://``
URLs) without the ``rig`` package importing ``sim`` anywhere else.
"""

from __future__ import annotations

from pathlib import Path

import click


def uses_simulated_gantry(port: str | None, camera: str | None) -> bool:
    return bool((port or "").startswith("mockgrbl://") or (camera or "").startswith("sim://"))


def enable_simulated_gantry() -> None:
    """Import ``sim.gantry`` (registers ``mockgrbl://`` with pyserial) and register the ``sim`` camera."""
    import sim.gantry
    from rig.gantry.camera import register_frame_source

    register_frame_source("sim", sim.gantry.open_sim_camera)


def gantry_calibration(port: str, camera: str, calibration: str | Path | None):
    """The calibration a gantry command should use: the file if given; for a simulated
    bench without one, the bench's known-truth calibration; else the missing-file error."""
    from rig.gantry.calibration import calibration_from_table, load_calibration

    if uses_simulated_gantry(port, camera):
        enable_simulated_gantry()
    if calibration is not None:
        return load_calibration(calibration)
    if port.startswith("mockgrbl://"):
        import sim.gantry

        return calibration_from_table(sim.gantry.bench_calibration_table(port), f"bench {sim.gantry.bench_name(port)}")
    return load_calibration(Path("calibration.toml"))


def gantry_rig_factory(port: str, camera: str, calibration: str | Path | None = None, **options):
    """A zero-argument factory building a connected ``GantryRig`` (for ``rig evolve``/``rig run``).

    ``options`` go to ``rig.gantry.open_gantry_rig`` (touch_port, mode, motor_noise,
    polarity_reversal, params, watchdog_timeout, ...).
    """
    from rig.gantry import open_gantry_rig

    cal = gantry_calibration(port, camera, calibration)

    def make():
        return open_gantry_rig(port, camera, cal, **options)

    return make


@click.command("mock-gantry")
@click.option("--name", default="bench", show_default=True, help="Bench name (the camera sim://NAME in this process sees it).")
@click.option("--speed", default=1.0, show_default=True, type=float, help="Run the machine this many times faster than real time.")
@click.option("--convention", type=click.Choice(["default", "force-origin"]), default="default", show_default=True,
              help="grbl 1.1h's default negative machine space, or a build with HOMING_FORCE_SET_ORIGIN.")
@click.option("--homing-dir-mask", type=click.IntRange(0, 7), default=0, show_default=True,
              help="$23: the axes (bit 0 X, 1 Y, 2 Z) that home to their negative end.")
def command(name: str, speed: float, convention: str = "default", homing_dir_mask: int = 0) -> None:
    """Serve a simulated GRBL 1.1h gantry on a pty and print the pty's path."""
    import time

    import sim.gantry
    from sim.gantry.device import GrblDevice, RealClock
    from sim.gantry.pty import serve_pty

    if not speed > 0:
        raise click.BadParameter("must be positive", param_hint="--speed")
    bench = sim.gantry.bench(f"mockgrbl://{name}?convention={convention}&dir={homing_dir_mask}", time="real")
    device = GrblDevice(bench.config.machine, RealClock(speed), name=name) if speed != 1.0 else bench.device
    server = serve_pty(device)
    click.echo(server.path)
    click.echo(f"mock GRBL 1.1h '{name}' on {server.path} (Ctrl-C to stop)", err=True)
    try:
        while server.alive:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
