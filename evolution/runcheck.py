"""Checks of what a run directory holds, before a resume trusts it.

A checkpoint is read back from disk, where anything may have happened to it; every field
is checked for type and range here, by a table of small checkers (a new field adds a row),
so that a damaged file ends in one line naming the file and the field — never in a
traceback, and never in lost data: a ``generation`` of -1 would make the resume drop every
CSV row, a NaN best fitness would stop ``best.json`` from ever being updated again. The
CSVs must agree with the checkpoint (no rows beyond its generation) and the run's files
must be files.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

from rig import safeio

MAX_CHECKPOINT_BYTES = 256 << 20
MAX_CSV_BYTES = 2 << 30
_U128 = 2**128 - 1


def _err(path: Path) -> Callable[[str], Exception]:
    from evolution.rundir import RunError
    return RunError


def _rng(v: Any, where: str, error) -> None:
    """A PCG64 bit-generator state as numpy writes it."""
    if not isinstance(v, dict):
        raise error(f"{where} must be an object, got {type(v).__name__}")
    if v.get("bit_generator") != "PCG64":
        raise error(f"{where}.bit_generator must be \"PCG64\", got {safeio._short(v.get('bit_generator'))}")
    extra = sorted(set(v) - {"bit_generator", "state", "has_uint32", "uinteger"})
    if extra:
        raise error(f"{where}: unknown key(s) {', '.join(map(str, extra))}")
    st = v.get("state")
    if not isinstance(st, dict) or set(st) != {"state", "inc"}:
        raise error(f"{where}.state must be an object with 'state' and 'inc'")
    for k in ("state", "inc"):
        safeio.integer(st[k], f"{where}.state.{k}", lo=0, hi=_U128, error=error)
    safeio.integer(v.get("has_uint32"), f"{where}.has_uint32", lo=0, hi=1, error=error)
    safeio.integer(v.get("uinteger"), f"{where}.uinteger", lo=0, hi=2**32 - 1, error=error)


def _population(v: Any, where: str, error, size: int) -> None:
    if not isinstance(v, list):
        raise error(f"{where} must be a list, got {type(v).__name__}")
    if len(v) != size:
        raise error(f"{where} holds {len(v)} individuals, the experiment says {size}")
    for i, g in enumerate(v):
        if not isinstance(g, str):
            raise error(f"{where}[{i}] must be a genotype (JSON text), got {type(g).__name__} {safeio._short(g)}")


def _best(v: Any, where: str, error, generation: int, size: int) -> None:
    if v is None:
        return
    if not isinstance(v, dict):
        raise error(f"{where} must be an object or null, got {type(v).__name__} {safeio._short(v)}")
    missing = sorted({"fitness", "generation", "individual", "genotype"} - set(v))
    if missing:
        raise error(f"{where}: missing key(s) {', '.join(missing)}")
    f = v["fitness"]
    # -inf is a real best (every trial of the generation failed); NaN or +inf is damage
    if isinstance(f, bool) or not isinstance(f, (int, float)) or math.isnan(f) or f == math.inf:
        raise error(f"{where}.fitness must be a number (or -Infinity), got {safeio._short(f)}")
    safeio.integer(v["generation"], f"{where}.generation", lo=0, hi=max(generation - 1, 0), error=error)
    safeio.integer(v["individual"], f"{where}.individual", lo=0, hi=size - 1, error=error)
    if not isinstance(v["genotype"], str):
        raise error(f"{where}.genotype must be a genotype (JSON text), got {type(v['genotype']).__name__}")


def check_checkpoint(d: Any, path: Path) -> dict:
    """The parsed checkpoint if every field is sound; else RunError naming ``path`` and the field."""
    from evolution.config import experiment_from_dict
    from evolution.genotype import genotype_from_json

    error = _err(path)
    src = str(path)
    if not isinstance(d, dict):
        raise error(f"{src}: a checkpoint must be a JSON object, got {type(d).__name__}")
    for key in ("generation", "experiment", "population", "rng"):
        if key not in d:
            raise error(f"{src}: damaged checkpoint: '{key}' missing")
    exp = experiment_from_dict(d["experiment"], f"{src} experiment")
    gen = safeio.integer(d["generation"], f"{src}: generation", lo=0, hi=exp.generations, error=error)
    _population(d["population"], f"{src}: population", error, exp.population)
    _rng(d["rng"], f"{src}: bad RNG state: rng", error)
    _best(d.get("best"), f"{src}: best", error, gen, exp.population)
    if d.get("best") is not None:
        genotype_from_json(d["best"]["genotype"], f"{src} best.genotype")
    if "scene" in d and not isinstance(d["scene"], dict):
        raise error(f"{src}: 'scene' must be a table, got {type(d['scene']).__name__}")
    return d


def read_checkpoint_json(path: Path) -> Any:
    """The checkpoint's JSON, read with bounds (size, nesting; a directory or device refused)."""
    return safeio.load_json(path, limit=MAX_CHECKPOINT_BYTES, error=_err(path), what="checkpoint file")


RUN_FILES = ("config.toml", "checkpoint.json", "best.json", "fitness.csv", "population.csv")


def check_run_files(root: Path) -> None:
    """Each of a run's files, where present, must be a regular file (episodes/ a directory)."""
    error = _err(root)
    for name in RUN_FILES:
        p = Path(root) / name
        if p.is_symlink() or (p.exists() and not p.is_file()):
            raise error(f"{p}: is {'a directory' if p.is_dir() else 'not a regular file'}; "
                        f"the run writes this file, so move it away first")
    ep = Path(root) / "episodes"
    if ep.exists() and not ep.is_dir():
        raise error(f"{ep}: must be a directory")


def check_rows(path: Path, generation: int) -> None:
    """A CSV of a run (first column the generation) read with bounds: every row's generation
    a whole number, none beyond ``generation`` (the checkpoint's: its crashed generation may
    have written rows; a later one cannot have), so truncating to it drops no finished row."""
    error = _err(path)
    if not Path(path).exists():
        return
    text = safeio.read_text(path, limit=MAX_CSV_BYTES, error=error, what="CSV file")
    lines = text.splitlines()
    if not lines or not lines[0].startswith("generation,"):
        raise error(f"{path}: not a toytown CSV (its header must start with 'generation')")
    last = -1
    for i, ln in enumerate(lines[1:], start=2):
        if not ln.strip():
            continue
        head = ln.split(",", 1)[0]
        if not head.isdigit() or len(head) > 18:
            raise error(f"{path}: line {i}: generation {safeio._short(head)} is not a whole number")
        last = max(last, int(head))
    if last > generation:
        raise error(f"{path}: holds rows of generation {last}, but {Path(path).parent / 'checkpoint.json'} is at "
                    f"generation {generation}: "
                    f"the checkpoint is older than the rows (damaged or replaced); resuming would drop "
                    f"{last - generation} finished generation(s), so it is refused")
