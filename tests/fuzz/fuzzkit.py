"""The fuzz suite's harness: malformed inputs through the real CLI, judged the same way.

Every example runs ``rig.cli.main(argv)`` in-process (stdout, stderr and the root logger
captured, as the CLI would print them) and is judged: no traceback, no hang, a refusal
(exit non-zero) where the input is malformed by construction, exactly one line on stderr
when refused, and no change to the bytes of the files it must not touch.

Examples: a few thousand in all by default (CI, about half a minute, derandomised so a run
is repeatable); ``TOYTOWN_FUZZ_EXAMPLES=N`` runs N per input class, freshly random.
``TOYTOWN_FUZZ_REPORT=out.json`` turns on survey mode: problems are counted per input class
instead of failing the first example, a hang is stopped by an alarm after ``HANG_S``, and
the figures (inputs tried, tracebacks, hangs, nonsense accepted, ...) are written to the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import shutil
import signal
import tempfile
import time
import traceback
from collections import defaultdict
from contextlib import redirect_stderr, redirect_stdout
from datetime import timedelta
from pathlib import Path

from hypothesis import HealthCheck, settings

from rig.cli import main

SCALE = int(os.environ.get("TOYTOWN_FUZZ_EXAMPLES", "0") or 0)
REPORT = os.environ.get("TOYTOWN_FUZZ_REPORT", "")
HANG_S = 20.0
"""Seconds after which one example counts as a hang (every refusal here takes milliseconds)."""


def fuzz_settings(ci_examples: int):
    """Hypothesis settings for one input class: ``ci_examples`` in CI, TOYTOWN_FUZZ_EXAMPLES if set."""
    return settings(
        max_examples=SCALE or ci_examples,
        deadline=None if REPORT else timedelta(seconds=HANG_S),  # the deadline is the hang detector
        derandomize=not SCALE,
        database=None,
        suppress_health_check=list(HealthCheck),
        print_blob=True,
    )


class Hang(BaseException):
    """Raised by the alarm in survey mode (a BaseException: no ``except Exception`` swallows it)."""


def snapshot(*roots: Path) -> dict:
    """Path → sha256 (or 'dir') of everything under ``roots``, to prove nothing changed."""
    out = {}
    for root in roots:
        root = Path(root)
        if not root.exists():
            out[str(root)] = None
            continue
        for p in [root, *sorted(root.rglob("*"))] if root.is_dir() else [root]:
            if p.name == "rig.log" and p != root:
                continue  # the run's log: a refusal appends its details there (rig.cli.attach_run_log)
            if p.is_symlink():
                out[str(p)] = "link:" + os.readlink(p)
            elif p.is_dir():
                out[str(p)] = "dir"
            elif p.is_file():
                out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _left(path: Path) -> bool:
    """Whether a run directory that must not appear did: a failed start may leave only its
    log (``rig.log``, which the error line names), and ``--out`` may start it again."""
    if not path.exists():
        return False
    return not path.is_dir() or any(p.name != "rig.log" for p in path.iterdir())


class Judge:
    """Runs one example through the CLI and judges it; counts outcomes per input class."""

    def __init__(self) -> None:
        self.counts: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        self.samples: dict[str, list[str]] = defaultdict(list)

    def call(self, argv: list[str]) -> tuple[int, str, str, str | None, float]:
        # stderr is redirected: the CLI's own log handler (rig.cli) writes to it, at the level a
        # user's terminal would see (warnings only to the run's log once one is attached)
        out, err = io.StringIO(), io.StringIO()
        crash = None
        code = 0
        old = None
        if REPORT:
            def alarm(*_):
                raise Hang()
            old = signal.signal(signal.SIGALRM, alarm)
            signal.setitimer(signal.ITIMER_REAL, HANG_S)
        t0 = time.monotonic()
        try:
            with redirect_stdout(out), redirect_stderr(err):
                try:
                    main([str(a) for a in argv])
                except SystemExit as e:
                    code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        except Hang:
            crash = "hang"
        except Exception:  # noqa: BLE001 — what escapes main is what a user would see as a traceback
            crash = traceback.format_exc()
        finally:
            dt = time.monotonic() - t0
            if REPORT:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, old)
        return code, out.getvalue(), err.getvalue(), crash, dt

    def __call__(self, cls: str, argv: list, *, protect=(), absent=(), may_accept: bool = False,
                 note: object = "") -> tuple[int, str]:
        """Judge ``argv``: ``protect`` paths must keep their bytes, ``absent`` paths must not appear
        (but for a failed start's ``rig.log``);
        unless ``may_accept``, the input is malformed and must be refused."""
        before = snapshot(*protect)
        code, out, err, crash, dt = self.call(argv)
        problems = []
        if crash == "hang" or dt > HANG_S:
            problems.append("hangs")
        elif crash is not None or "Traceback (most recent call last)" in err:
            problems.append("tracebacks")
        if crash is None and code == 0 and not may_accept:
            problems.append("nonsense accepted")
        if crash is None and code != 0:
            lines = [ln for ln in err.splitlines() if ln.strip()]
            if len(lines) != 1:
                problems.append("not one line")
        if snapshot(*protect) != before or any(_left(Path(a)) for a in absent):
            problems.append("files changed")
        c = self.counts[cls]
        c["inputs tried"] += 1
        c["slowest example (ms)"] = max(c["slowest example (ms)"], round(dt * 1000))
        c["refused"] += code != 0 and crash is None
        c["accepted"] += code == 0 and crash is None
        for p in problems:
            c[p] += 1
            if len(self.samples[cls]) < 5:
                self.samples[cls].append(f"{p}: {argv!r:.300} [{note!r:.400}] -> exit {code}; {(crash or err)[-600:]!r}")
        if problems and not REPORT:
            raise AssertionError(f"{cls}: {', '.join(problems)} for {argv!r:.500} [{note!r:.1000}]: exit {code}, "
                                 f"{dt:.2f} s, stderr {err!r:.800}, crash {crash!r:.2000}")
        return code, err


_last_scratch: list[Path] = []


def scratch(base: Path) -> Path:
    """A fresh directory for one example; the previous example's is removed (examples run one at a time)."""
    while _last_scratch:
        shutil.rmtree(_last_scratch.pop(), ignore_errors=True)
    d = Path(tempfile.mkdtemp(dir=base))
    _last_scratch.append(d)
    return d


# ---------------------------------------------------------------------------- writing TOML with anything in it


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a TOML basic string for the text used here
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict) -> str:
    """Top-level scalars, then tables, then arrays of tables (one level, which is all the files need)."""
    lines, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict) and v and all(not isinstance(x, dict) for x in v.values()):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            lines.append(f"{json.dumps(str(k))} = {toml_value(v)}")
    for k, t in tables:
        lines.append(f"\n[{json.dumps(str(k))}]")
        lines.extend(f"{json.dumps(str(a))} = {toml_value(b)}" for a, b in t.items())
    for k, items in arrays:
        for t in items:
            lines.append(f"\n[[{json.dumps(str(k))}]]")
            lines.extend(f"{json.dumps(str(a))} = {toml_value(b)}" for a, b in t.items())
    return "\n".join(lines) + "\n"
