"""The ``rig`` command: the click group and its entry point.

Each subcommand lives in ``rig/commands/<name>.py`` as a click command named
``command``; the group imports a command's module only when that command is used (or
``--help`` lists it), and each module imports the heavy packages (``sim``,
``controller``, ``evolution``, ``calibration``) inside its function — docs/design.md's rule
that ``rig`` reaches the other packages only from the CLI, lazily. Only the CLI prints.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import signal
import sys
import tempfile
import traceback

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
    "devices": "rig.commands.devices",
    "transfer": "rig.commands.transfer",
}
"""Command name → module holding ``command``. A name whose module is absent is not listed."""


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP, handled as Ctrl-C is (the checkpoint kept, one line, a non-zero exit)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signal_name = signal.Signals(signum).name
        self.exit_code = 128 + signum


def _interrupt(signum, frame) -> None:
    raise Interrupted(signum)


class _RunLog(logging.FileHandler):
    """The run's log file (RUN/rig.log): every record from INFO up, and the traceback of a
    failure; counts the warnings. A log that cannot be written (a full disk) goes quiet."""

    def __init__(self, path) -> None:
        super().__init__(path, encoding="utf-8")
        self.setLevel(logging.INFO)
        self.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        self.warnings = 0

    def emit(self, record: logging.LogRecord) -> None:
        if record.levelno >= logging.WARNING:
            self.warnings += 1
        try:
            super().emit(record)
        except Exception:
            self.handleError(record)

    def handleError(self, record: logging.LogRecord) -> None:
        self.setLevel(logging.CRITICAL + 1)


_STATE: dict = {"stderr": None, "verbose": 0, "log": None, "notes": []}


def attach_run_log(path) -> None:
    """Send the log to ``path`` (a run's rig.log) from now on; without -v, warnings go only
    there, so that a failure ends in one line on stderr (which names the file)."""
    detach_run_log()
    try:
        handler = _RunLog(path)
    except OSError:  # no log then (a full disk, a read-only directory): errors stay one line all the same
        return
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(min(root.level or logging.WARNING, logging.INFO))
    if _STATE["stderr"] is not None and _STATE["verbose"] == 0:
        _STATE["stderr"].setLevel(logging.CRITICAL + 1)
    _STATE["log"] = handler


def detach_run_log() -> None:
    handler = _STATE.get("log")
    if handler is not None:
        logging.getLogger().removeHandler(handler)
        handler.close()
        _STATE["log"] = None
        if _STATE["stderr"] is not None:
            _STATE["stderr"].setLevel(logging.WARNING - 10 * min(_STATE["verbose"], 2))


def run_log_summary() -> str:
    """'' or ' (3 warnings in RUN/rig.log)', for a command's last line."""
    h = _STATE.get("log")
    if h is None or not h.warnings:
        return ""
    return f" ({h.warnings} warning{'s' * (h.warnings != 1)} in {h.baseFilename})"


def add_error_note(text: str) -> None:
    """A clause the one-line error message ends with (e.g. what was cleaned up)."""
    _STATE["notes"].append(text)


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
@click.version_option(package_name="toytown", prog_name="rig", message="%(prog)s (toytown) %(version)s")
def cli(verbose: int) -> None:
    """toytown: evolve the controllers and eyes of visually guided robots, in
    simulation (--backend sim) and on the gantry rig (--backend gantry)."""
    level = logging.WARNING - 10 * min(verbose, 2)
    root = logging.getLogger()
    if _STATE["stderr"] is None:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        root.addHandler(handler)
        _STATE["stderr"] = handler
    _STATE["stderr"].stream = sys.stderr  # (not setStream: the old one may be closed)
    _STATE["stderr"].setLevel(level)
    _STATE["verbose"] = verbose
    root.setLevel(level)


def main(argv: list[str] | None = None) -> None:
    """Entry point: a user error ends in one line on stderr and a non-zero exit; its details
    (traceback, warnings) go to the run's log file, which the line names. SIGTERM and SIGHUP
    stop a command as Ctrl-C does."""
    previous = {}
    for s in (signal.SIGTERM, signal.SIGHUP):
        try:
            previous[s] = signal.signal(s, _interrupt)
        except (ValueError, OSError):  # not the main thread
            pass
    try:
        code = _run(argv)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _STATE["notes"] = []
        detach_run_log()
    sys.exit(code)


def _say(line: str) -> None:
    try:
        click.echo(line, err=True)
    except OSError:  # the terminal is gone (SIGHUP)
        pass


def _details(exc: BaseException) -> str:
    """Log the traceback to the run log (or, with none, a file in the temp directory); returns
    ' (details in FILE)'."""
    text = "".join(traceback.format_exception(exc))
    h = _STATE.get("log")
    if h is not None:
        logging.getLogger("rig").error("%s", text.rstrip())
        return f" (details in {h.baseFilename})" if h.level <= logging.ERROR else ""
    try:
        fd, path = tempfile.mkstemp(prefix="rig-error-", suffix=".log")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return f" (traceback in {path})"
    except OSError:
        return ""


def _run(argv) -> int:
    try:
        rv = cli.main(args=argv, prog_name="rig", standalone_mode=False)
    except click.exceptions.Abort:
        _say("rig: aborted")
        return 130
    except click.ClickException as e:
        _say(f"rig: {e.format_message()}")
        return e.exit_code
    except USER_ERRORS as e:
        notes = "".join(_STATE["notes"])
        _say(f"rig: error: {e}{notes}{_details(e) if _STATE.get('log') else ''}")
        return 1
    except Interrupted as e:
        _say(f"rig: stopped by {e.signal_name}")
        return e.exit_code
    except KeyboardInterrupt:
        _say("rig: interrupted")
        return 130
    except OSError as e:  # the machine refused: a full disk, a read-only directory, a busy port
        where = f"{e.filename}: " if e.filename else ""
        _say(f"rig: error: {where}{e.strerror or e}{''.join(_STATE['notes'])}{_details(e)}")
        return 1
    except Exception as e:  # a bug: one line here, the traceback in the log
        _say(f"rig: internal error: {type(e).__name__}: {e}{''.join(_STATE['notes'])}{_details(e)}")
        return 2
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    main()
