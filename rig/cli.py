"""The ``rig`` command: the click group and its entry point.

Each subcommand lives in ``rig/commands/<name>.py`` as a click command named
``command``; the group imports a command's module only when that command is used (or
``--help`` lists it), and each module imports the heavy packages (``sim``,
``controller``, ``evolution``, ``calibration``) inside its function — DESIGN.md's rule
that ``rig`` reaches the other packages only from the CLI, lazily. Only the CLI prints.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import sys

import click

from rig.interface import ToytownError
from rig.scene import SceneError

USER_ERRORS: tuple[type[BaseException], ...] = (ToytownError, SceneError)

COMMANDS: dict[str, str] = {
    "evolve": "rig.commands.evolve",
    "run": "rig.commands.run",
    "replay": "rig.commands.replay",
    "plot": "rig.commands.plot",
    "calibrate": "rig.commands.calibrate",
    "tasks": "rig.commands.tasks",
    "curriculum": "rig.commands.curriculum",
    "bench": "rig.commands.bench",
    "mock-gantry": "rig.commands.mock_gantry",
    "reproduce": "rig.commands.reproduce",
    "transfer": "rig.commands.transfer",
}
"""Command name → module holding ``command``. A name whose module is absent is not listed."""


class LazyGroup(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(n for n, m in COMMANDS.items() if importlib.util.find_spec(m) is not None)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        mod = COMMANDS.get(name)
        if mod is None or importlib.util.find_spec(mod) is None:
            return None
        return importlib.import_module(mod).command


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("-v", "--verbose", count=True, help="More log output (-v info, -vv debug).")
def cli(verbose: int) -> None:
    """toytown: evolve the controllers and eyes of visually guided robots, in
    simulation (--backend sim) and on the gantry rig (--backend gantry)."""
    level = logging.WARNING - 10 * min(verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")


def main(argv: list[str] | None = None) -> None:
    """Entry point: a user error ends in one line on stderr and a non-zero exit."""
    try:
        rv = cli.main(args=argv, prog_name="rig", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("rig: aborted", err=True)
        sys.exit(130)
    except click.ClickException as e:
        click.echo(f"rig: {e.format_message()}", err=True)
        sys.exit(e.exit_code)
    except USER_ERRORS as e:
        click.echo(f"rig: error: {e}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("rig: interrupted", err=True)
        sys.exit(130)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
