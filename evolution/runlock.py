"""One writer per run directory: an advisory lock on ``RUN/rig.lock``.

``flock`` on the lock file is the authority: the kernel drops it when its holder ends
in any way (exit, crash, ``kill -9``), so a lock left by a dead process is never in the
way — the next writer takes it and says whose it replaced. The file's text (JSON: pid,
host, command, since) only names the holder for a refused writer's message. The holder
removes the file when it lets go; an acquirer checks that the file it locked is still
the one on the path, so a lock released (and unlinked) between its open and its flock
is never mistaken for a held one. Within one process the lock of a run is shared
(``hold``/``let_go`` count), since the guarantee is between processes. ``flock`` works on local file systems and on NFS v4
(Linux emulates it there with byte-range locks); on a file system without locks the
run refuses to start, naming the error.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import logging
import os
import socket
import sys
from pathlib import Path

from rig.interface import ToytownError

log = logging.getLogger(__name__)

LOCK_NAME = "rig.lock"


class RunLocked(ToytownError):
    """The run directory is being written by another process."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_holder(fd: int) -> dict:
    try:
        raw = os.pread(fd, 4096, 0)
        d = json.loads(raw.decode("utf-8")) if raw.strip() else {}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return {}
    return d if isinstance(d, dict) else {}


def describe_holder(d: dict, *, note_ended: bool = True) -> str:
    """'pid 123 on host, since 15:02:11 UTC: rig evolve --resume RUN' (what is known of it)."""
    if not d.get("pid"):
        return "a process that has not named itself yet"
    host = d.get("host", "?")
    s = f"pid {d['pid']} on {host}"
    if d.get("since"):
        s += f", since {d['since']}"
    if d.get("command"):
        s += f": {d['command']}"
    if note_ended and host == socket.gethostname() and isinstance(d["pid"], int) and not _alive(d["pid"]):
        s += f" (pid {d['pid']} has ended here: a process it started still holds the lock)"
    return s


class RunLock:
    """An exclusive, non-blocking lock on a directory; ``acquire`` refuses in one line."""

    def __init__(self, root: Path, command: str | None = None):
        self.root = Path(root)
        self.path = self.root / LOCK_NAME
        self.command = command if command is not None else "rig " + " ".join(sys.argv[1:])
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> dict:
        """Take the lock (the directory must exist); returns the record a dead holder left, or {}."""
        if self._fd is not None:
            return {}
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as e:
                raise RunLocked(f"{self.root}: cannot create its lock file {LOCK_NAME}: {e.strerror or e}") from e
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise RunLocked(f"{self.root}: in use by another rig ({describe_holder(holder)}); a run has one "
                                "writer at a time: wait for it to end, or stop it") from None
            except OSError as e:
                os.close(fd)
                raise RunLocked(f"{self.root}: cannot lock it ({e.strerror or e}); is it on a file system "
                                "without locks?") from e
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # its holder released and removed it meanwhile: lock the new one
        stale = _read_holder(fd)
        record = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                  "since": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")}
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
        except OSError as e:  # a full disk: the flock holds all the same, only the record is missing
            log.warning("%s: could not write the lock record (%s)", self.path, e.strerror or e)
        self._fd = fd
        if stale.get("pid"):
            log.info("%s: took over the lock of %s, which ended without releasing it", self.root,
                     describe_holder(stale, note_ended=False))
        return stale

    def release(self) -> None:
        """Remove the lock file and let go (idempotent)."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            if os.path.samestat(os.fstat(fd), os.stat(self.path)):
                self.path.unlink()
        except OSError:
            pass
        finally:
            os.close(fd)

    def __enter__(self) -> "RunLock":
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


_HELD: dict[str, list] = {}  # realpath of a run -> [its RunLock, holds]: one lock per run per process


def hold(root: Path, command: str | None = None) -> bool:
    """Take (or, in this process, share) the lock of ``root``; True when newly taken."""
    key = os.path.realpath(root)
    if key in _HELD:
        _HELD[key][1] += 1
        return False
    lock = RunLock(root, command)
    lock.acquire()
    _HELD[key] = [lock, 1]
    return True


def let_go(root: Path) -> None:
    """Undo one ``hold``; the last one releases the lock."""
    key = os.path.realpath(root)
    entry = _HELD.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] <= 0:
        del _HELD[key]
        entry[0].release()
