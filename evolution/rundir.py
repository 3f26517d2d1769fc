"""The run directory (docs/design.md "Genotype and runs"): what a run leaves on disk.

    RUN/config.toml               the resolved experiment (and the robot/network constants)
    RUN/fitness.csv               a row per generation
    RUN/population.csv            a row per individual per generation (fitness, α, β, size)
    RUN/checkpoint.json           the last whole generation: next population, RNG state, best
    RUN/best.json                 the best genotype so far (a genotype JSON)
    RUN/episodes/gen-NNNN.mcap    every episode of a generation

Every file that a crash could leave half-written is written atomically (a temporary
file in the same directory, fsync, rename, fsync of the directory), CSV rows are appended
and fsynced (a failed append is cut back off), so a run stopped at any moment — Ctrl-C, a
kill, a power cut — keeps the checkpoint of its last whole generation.

One writer at a time: ``lock`` takes ``RUN/rig.lock`` (``evolution.runlock``), and its
holder clears what a killed writer left (temporary files). A directory that never got
past its start (no whole generation, nothing else in it) may be started again with ``--out``.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterable

from evolution import runlock
from evolution.runlock import LOCK_NAME
from rig.interface import ToytownError
from rig.safeio import fsync_dir

log = logging.getLogger(__name__)

FITNESS_HEADER = ["generation", "best", "median", "worst", "mean", "best_individual", "best_acceptance",
                  "best_eccentricity", "best_hidden", "best_links", "wall_time", "best_receptors", "reevaluated"]
POPULATION_HEADER = ["generation", "individual", "fitness", "acceptance", "eccentricity", "hidden", "links",
                     "receptors"]
CHECKPOINT_FORMAT = "toytown-checkpoint/1"
CHECKPOINT_KEYS = {"generation": int, "experiment": dict, "population": list, "rng": dict}

_UMASK = os.umask(0)
os.umask(_UMASK)


class RunError(ToytownError):
    """A run directory that cannot be created, resumed or read."""


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the new, never half."""
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; run files are as readable as any other
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        tmp = None
        fsync_dir(path.parent)  # the rename itself survives a power cut
    except OSError as e:
        raise RunError(f"{path}: cannot write it: {e.strerror or e}") from e
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def _is_temporary(name: str) -> bool:
    """What ``atomic_write`` (``.NAME.XXXX.tmp``) and ``salvage`` (``*.recovered.mcap.tmp``) leave
    behind when killed: never the only copy of anything."""
    return name.endswith(".tmp") and (name.startswith(".") or name.endswith(".recovered.mcap.tmp"))


class RunDir:
    """Paths of a run and the few operations on them."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self._holds = 0  # this object's share of the run's lock (``lock``/``unlock``)

    config = property(lambda s: s.root / "config.toml")
    fitness_csv = property(lambda s: s.root / "fitness.csv")
    population_csv = property(lambda s: s.root / "population.csv")
    checkpoint = property(lambda s: s.root / "checkpoint.json")
    best = property(lambda s: s.root / "best.json")
    episodes = property(lambda s: s.root / "episodes")

    def episode_file(self, generation: int) -> Path:
        return self.episodes / f"gen-{generation:04d}.mcap"

    def create(self) -> None:
        """Make a new run's directory and CSV headers: in a new or empty directory, or one
        whose start never got past generation 0 (``start_leftovers``), whose files it replaces."""
        leftovers = self.check_can_create()
        if leftovers:
            for p in leftovers:
                shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
            log.info("%s: replaced the files of a start that never finished generation 0", self.root)
        try:
            made = not self.root.exists()
            self.episodes.mkdir(parents=True, exist_ok=True)
            fsync_dir(self.root)
            if made:
                fsync_dir(self.root.parent)
        except OSError as e:
            raise RunError(f"{self.root}: cannot create run directory: {e.strerror or e}") from e
        for path, header in ((self.fitness_csv, FITNESS_HEADER), (self.population_csv, POPULATION_HEADER)):
            atomic_write(path, ",".join(header) + "\n")

    def check_can_create(self) -> list[Path]:
        """Refuse (RunError) a directory ``create`` would refuse; else the files it would replace."""
        if not self.root.exists():
            return []
        if not self.root.is_dir():
            raise RunError(f"{self.root}: exists and is not a directory")
        if not any(p.name != LOCK_NAME for p in self.root.iterdir()):
            return []
        leftovers = self.start_leftovers()
        if leftovers is None:
            if self.checkpoint.exists():
                raise RunError(f"{self.root}: run directory exists and is not empty: it holds a run "
                               f"(use --resume {self.root} to continue it)")
            raise RunError(f"{self.root}: run directory exists and is not empty (it holds files of its own)")
        return leftovers

    START_FILES = ("config.toml", "fitness.csv", "population.csv", "checkpoint.json", "best.json", "episodes",
                   "rig.log")

    def start_leftovers(self) -> list[Path] | None:
        """The files of a start that never finished a generation (killed, or a full disk,
        before its first whole generation), or None if the directory holds anything more:
        a checkpoint past generation 0, another file, a finished episode of the gantry."""
        if not self.root.is_dir():
            return None
        out = []
        for p in self.root.iterdir():
            if p.name == LOCK_NAME or _is_temporary(p.name):
                continue
            if p.name not in self.START_FILES:
                return None
            if p.name == "episodes":
                if not p.is_dir() or any(".partial-" in q.name for q in p.iterdir()):
                    return None  # the gantry's finished episodes of generation 0 are data
            if p.name == "checkpoint.json":
                try:
                    if int(json.loads(p.read_text(encoding="utf-8")).get("generation", 0)) > 0:
                        return None
                except (OSError, ValueError, AttributeError, TypeError):
                    pass  # unreadable: a start cut while writing it
            if p.name != "rig.log":
                out.append(p)
        return out

    def discard_start(self) -> bool:
        """After a start that failed before its first whole generation: remove its files
        (the log stays, naming why), so that the same ``--out`` starts afresh. True if any."""
        leftovers = self.start_leftovers()
        if not leftovers:
            return False
        for p in leftovers:
            shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
        return True

    # ------------------------------------------------------------ one writer at a time

    def lock(self, command: str | None = None) -> None:
        """Take the run's lock (creating the directory), or refuse naming its holder; then
        remove the temporary files a killed writer left. Each ``lock`` wants an ``unlock``."""
        try:
            made = not self.root.exists()
            self.root.mkdir(parents=True, exist_ok=True)
            if made:
                fsync_dir(self.root.parent)
        except OSError as e:
            raise RunError(f"{self.root}: cannot create run directory: {e.strerror or e}") from e
        if runlock.hold(self.root, command):
            self.clean_stale()
        self._holds += 1

    def unlock(self) -> None:
        if self._holds > 0:
            self._holds -= 1
            runlock.let_go(self.root)

    def clean_stale(self) -> list[Path]:
        """Remove temporary files a killed writer left in the run (never a file with data)."""
        gone = []
        for d in (self.root, self.episodes):
            if not d.is_dir():
                continue
            for p in d.iterdir():
                if _is_temporary(p.name) and p.is_file():
                    p.unlink(missing_ok=True)
                    gone.append(p)
        if gone:
            log.info("%s: removed %d temporary file(s) a stopped writer left: %s", self.root, len(gone),
                     ", ".join(p.name for p in gone))
        return gone

    def append_rows(self, path: Path, rows: Iterable[Iterable[Any]]) -> None:
        """Append CSV rows and fsync them; a failed append (a full disk) is cut back off."""
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(rows)
        data = buf.getvalue().encode("utf-8")
        try:
            fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CLOEXEC)
            try:
                size = os.fstat(fd).st_size
                try:
                    view = memoryview(data)
                    while view:
                        view = view[os.write(fd, view):]
                    os.fsync(fd)
                except OSError:
                    os.ftruncate(fd, size)  # no half row left for a resume to misread
                    raise
            finally:
                os.close(fd)
        except OSError as e:
            raise RunError(f"{path}: cannot append to it: {e.strerror or e}") from e

    def truncate_from(self, generation: int) -> None:
        """Drop what a crashed generation ≥ ``generation`` left behind (rows, episodes)."""
        from evolution.runcheck import check_rows
        for path in (self.fitness_csv, self.population_csv):
            check_rows(path, generation)  # refuses, before anything is dropped, rows the checkpoint cannot explain
        for path in (self.fitness_csv, self.population_csv):
            try:
                lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
                keep = [lines[0]] + [ln for ln in lines[1:] if ln.strip() and int(ln.split(",", 1)[0]) < generation]
            except (OSError, UnicodeDecodeError, IndexError, ValueError) as e:
                raise RunError(f"{path}: cannot resume from it (damaged or missing: {e})") from None
            atomic_write(path, "".join(keep))
        for f in self.episodes.glob("gen-*.mcap"):
            try:
                g = int(f.stem.split("-")[1])
            except (IndexError, ValueError):
                continue
            if g >= generation:
                f.unlink()

    def write_checkpoint(self, state: dict[str, Any]) -> None:
        atomic_write(self.checkpoint, json.dumps({"format": CHECKPOINT_FORMAT, **state}, indent=1))

    def read_checkpoint(self) -> dict[str, Any]:
        from evolution.runcheck import check_checkpoint, check_run_files, read_checkpoint_json
        if not self.checkpoint.exists() and not self.checkpoint.is_symlink():
            if self.start_leftovers():
                raise RunError(f"{self.root}: no checkpoint.json: its start never finished; start it again with "
                               f"--out {self.root}")
            raise RunError(f"{self.root}: no checkpoint.json (not a run directory, or it never finished a generation)")
        check_run_files(self.root)
        d = read_checkpoint_json(self.checkpoint)
        if not isinstance(d, dict) or d.get("format") != CHECKPOINT_FORMAT:
            raise RunError(f"{self.checkpoint}: not a toytown checkpoint (format tag {CHECKPOINT_FORMAT!r} expected)")
        for key, kind in CHECKPOINT_KEYS.items():
            if not isinstance(d.get(key), kind) or isinstance(d.get(key), bool):
                raise RunError(f"{self.checkpoint}: damaged checkpoint: '{key}' missing or not a {kind.__name__}")
        return check_checkpoint(d, self.checkpoint)
