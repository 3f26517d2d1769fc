"""The run directory (DESIGN.md "Genotype and runs"): what a run leaves on disk.

    RUN/config.toml               the resolved experiment (and the robot/network constants)
    RUN/fitness.csv               a row per generation
    RUN/population.csv            a row per individual per generation (fitness, α, β, size)
    RUN/checkpoint.json           the last whole generation: next population, RNG state, best
    RUN/best.json                 the best genotype so far (a genotype JSON)
    RUN/episodes/gen-NNNN.mcap    every episode of a generation

Every file that a crash could leave half-written is written atomically (a temporary
file in the same directory, fsync, rename), so a run stopped at any moment — Ctrl-C, a
kill, a power cut — keeps the checkpoint of its last whole generation.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable

from rig.interface import ToytownError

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
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; run files are as readable as any other
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class RunDir:
    """Paths of a run and the few operations on them."""

    def __init__(self, root: Path):
        self.root = Path(root)

    config = property(lambda s: s.root / "config.toml")
    fitness_csv = property(lambda s: s.root / "fitness.csv")
    population_csv = property(lambda s: s.root / "population.csv")
    checkpoint = property(lambda s: s.root / "checkpoint.json")
    best = property(lambda s: s.root / "best.json")
    episodes = property(lambda s: s.root / "episodes")

    def episode_file(self, generation: int) -> Path:
        return self.episodes / f"gen-{generation:04d}.mcap"

    def create(self) -> None:
        if self.root.exists() and any(self.root.iterdir()):
            raise RunError(f"{self.root}: run directory exists and is not empty (use --resume {self.root} to continue it)")
        try:
            self.episodes.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise RunError(f"{self.root}: cannot create run directory: {e}") from None
        for path, header in ((self.fitness_csv, FITNESS_HEADER), (self.population_csv, POPULATION_HEADER)):
            atomic_write(path, ",".join(header) + "\n")

    def append_rows(self, path: Path, rows: Iterable[Iterable[Any]]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(rows)
        with open(path, "a", encoding="utf-8") as f:
            f.write(buf.getvalue())
            f.flush()
            os.fsync(f.fileno())

    def truncate_from(self, generation: int) -> None:
        """Drop what a crashed generation ≥ ``generation`` left behind (rows, episodes)."""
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
        try:
            d = json.loads(self.checkpoint.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise RunError(f"{self.root}: no checkpoint.json (not a run directory, or it never finished a generation)") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise RunError(f"{self.checkpoint}: unreadable checkpoint: {e}") from None
        if not isinstance(d, dict) or d.get("format") != CHECKPOINT_FORMAT:
            raise RunError(f"{self.checkpoint}: not a toytown checkpoint (format tag {CHECKPOINT_FORMAT!r} expected)")
        for key, kind in CHECKPOINT_KEYS.items():
            if not isinstance(d.get(key), kind) or isinstance(d.get(key), bool):
                raise RunError(f"{self.checkpoint}: damaged checkpoint: '{key}' missing or not a {kind.__name__}")
        return d
