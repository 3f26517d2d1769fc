"""Bounded reading of the files a user hands toytown, and small field checkers.

Every loader (scene, genotype, config, checkpoint, CSVs, calibration, episode file) reads
through here so that a hostile or damaged input costs a bounded amount of memory and time
and ends in one line naming the file and the field:

- ``read_bytes`` / ``read_text`` accept only a regular file (not a directory, FIFO or
  ``/dev/zero``) no larger than the loader's limit, and read at most limit + 1 bytes;
- ``parse_json`` / ``parse_toml`` refuse nesting deeper than ``max_depth`` (the parsers'
  own recursion would otherwise end in a RecursionError traceback);
- ``decompressed_bound`` compares a compressed block's declared size with a bound before
  anything is decompressed (a 33 KB file must not make us allocate a gigabyte);
- ``number`` / ``integer`` / ``text`` check one field's type, finiteness and range.

The caller passes ``error``, a callable from message to the exception its CLI reports in
one line (``SceneError``, ``ConfigError``, ...). This module imports nothing of the
project, so every package may use it.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import tomllib
from pathlib import Path
from typing import Any, Callable

ErrorFactory = Callable[[str], Exception]

KiB, MiB, GiB = 1 << 10, 1 << 20, 1 << 30
MAX_DEPTH = 32
"""Nesting of tables/arrays/objects deeper than this is refused (toytown's files use < 8)."""


def _size(n: int) -> str:
    for unit, k in (("GiB", GiB), ("MiB", MiB), ("KiB", KiB)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{n} bytes"


def read_bytes(path: str | os.PathLike, *, limit: int, error: ErrorFactory = ValueError, what: str = "file") -> bytes:
    """The bytes of a regular file no larger than ``limit``; anything else raises ``error``."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{p}: no such {what}") from None
    except OSError as e:
        raise error(f"{p}: cannot read the {what} ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{p}: not a regular file (a device, pipe or socket), so not a {what}")
    if st.st_size > limit:
        raise error(f"{p}: {_size(st.st_size)}, more than the {_size(limit)} a {what} may be")
    try:
        with open(p, "rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise error(f"{p}: cannot read the {what} ({e.strerror or e})") from None
    if len(data) > limit:  # grew while we looked
        raise error(f"{p}: more than the {_size(limit)} a {what} may be")
    return data


def read_text(path: str | os.PathLike, *, limit: int, error: ErrorFactory = ValueError, what: str = "file") -> str:
    """``read_bytes`` decoded as UTF-8."""
    data = read_bytes(path, limit=limit, error=error, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not a UTF-8 text {what} (byte {e.start})") from None


def depth(obj: Any) -> int:
    """Nesting depth of dicts and lists (a scalar is 0), without recursion."""
    best, stack = 0, [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, dict):
            items = o.values()
        elif isinstance(o, (list, tuple)):
            items = o
        else:
            continue
        best = max(best, d)
        stack.extend((v, d + 1) for v in items if isinstance(v, (dict, list, tuple)))
    return best


def check_depth(obj: Any, source: str, *, max_depth: int = MAX_DEPTH, error: ErrorFactory = ValueError) -> Any:
    if depth(obj) > max_depth:
        raise error(f"{source}: nested more than {max_depth} levels deep")
    return obj


def parse_json(text: str | bytes, source: str, *, error: ErrorFactory = ValueError, max_depth: int = MAX_DEPTH) -> Any:
    """JSON with nesting at most ``max_depth``; a syntax error names the line and column."""
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{source}: not valid JSON ({e.msg} at line {e.lineno} column {e.colno})") from None
    except RecursionError:
        raise error(f"{source}: nested more than {max_depth} levels deep") from None
    except UnicodeDecodeError:
        raise error(f"{source}: not UTF-8 JSON") from None
    return check_depth(d, source, max_depth=max_depth, error=error)


_TOML_STRINGS = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*')
_KEY_DOT = re.compile(r"\.(?!\d)|(?<!\d)\.")


def _toml_key_depth(text: str) -> int:
    """The most dots of dotted keys on one line (strings and comments left out): tomllib
    takes time quadratic in a dotted key's length, so a key thousands deep must be refused
    before it is parsed."""
    bare = _TOML_STRINGS.sub('""', text)
    return max((len(_KEY_DOT.findall(line)) for line in bare.splitlines() if "." in line), default=0)


def parse_toml(text: str, source: str, *, error: ErrorFactory = ValueError, max_depth: int = MAX_DEPTH) -> dict:
    """TOML with nesting at most ``max_depth``."""
    if _toml_key_depth(text) > max_depth:
        raise error(f"{source}: nested more than {max_depth} levels deep (a dotted key)")
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{source}: not valid TOML: {e}") from None
    except RecursionError:
        raise error(f"{source}: nested more than {max_depth} levels deep") from None
    return check_depth(d, source, max_depth=max_depth, error=error)


def load_json(path: str | os.PathLike, *, limit: int, error: ErrorFactory = ValueError, what: str = "JSON file",
              max_depth: int = MAX_DEPTH) -> Any:
    return parse_json(read_text(path, limit=limit, error=error, what=what), str(path), error=error, max_depth=max_depth)


def load_toml(path: str | os.PathLike, *, limit: int, error: ErrorFactory = ValueError, what: str = "TOML file",
              max_depth: int = MAX_DEPTH) -> dict:
    return parse_toml(read_text(path, limit=limit, error=error, what=what), str(path), error=error, max_depth=max_depth)


def decompressed_bound(declared: int, compressed: int, *, limit: int, ratio: float, source: str,
                       error: ErrorFactory = ValueError) -> int:
    """Check a compressed block's declared size before decompressing it: at most ``limit``
    bytes and at most ``ratio`` times its compressed size (plus 64 KiB for tiny blocks)."""
    if isinstance(declared, bool) or not isinstance(declared, int) or declared < 0:
        raise error(f"{source}: declared uncompressed size {declared!r} is not a size")
    if declared > limit:
        raise error(f"{source}: declares {_size(declared)} uncompressed, more than the {_size(limit)} allowed")
    if declared > ratio * compressed + 64 * KiB:
        raise error(f"{source}: declares {_size(declared)} uncompressed from {_size(compressed)} "
                    f"(over {ratio:g}:1, not what a real compressor writes)")
    return declared


# ---------------------------------------------------------------------------- field checkers


def number(v: Any, where: str, *, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False,
           error: ErrorFactory = ValueError) -> float:
    """A finite int or float in [lo, hi] (or (lo, hi] with ``lo_open``), as float."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise error(f"{where} must be a number, got {type(v).__name__} {_short(v)}")
    try:
        f = float(v)
    except OverflowError:
        raise error(f"{where} is too large, got {_short(v)}") from None
    if not math.isfinite(f):
        raise error(f"{where} must be finite, got {v!r}")
    if f < lo or f > hi or (lo_open and f <= lo):
        raise error(f"{where} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}], got {v!r}")
    return f


def integer(v: Any, where: str, *, lo: int = -(2**63), hi: int = 2**63 - 1, error: ErrorFactory = ValueError) -> int:
    """A whole number (not a bool) in [lo, hi]."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise error(f"{where} must be a whole number, got {type(v).__name__} {_short(v)}")
    if v < lo or v > hi:
        raise error(f"{where} must be in [{lo}, {hi}], got {_short(v)}")
    return v


def text(v: Any, where: str, *, max_len: int = 1000, error: ErrorFactory = ValueError) -> str:
    if not isinstance(v, str):
        raise error(f"{where} must be a string, got {type(v).__name__} {_short(v)}")
    if len(v) > max_len:
        raise error(f"{where} is {len(v)} characters long, more than {max_len}")
    return v


def _short(v: Any, n: int = 40) -> str:
    try:
        r = repr(v)
    except ValueError:  # an int too long to print
        return f"<{type(v).__name__}>"
    return r if len(r) <= n else r[: n - 3] + "..."


def fsync_dir(path: str | os.PathLike) -> None:
    """Make a directory's entries (a rename, a new file) durable."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
