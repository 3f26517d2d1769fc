"""Writing a generation's record off the critical path: its episodes, then its checkpoint.

``write_generation`` is the job, in the order a stop at any moment depends on: the
generation's episode file (``episodes/gen-NNNN.mcap``) is written whole and fsynced, then —
only if it is — the checkpoint that follows it, then the gantry's partial files of that
generation are dropped, then the retention policy is applied. A failure is one
``RecordError`` line naming the file (a full disk), and the checkpoint stays at the last
whole generation.

``Evolution`` runs the job on its writer thread while the next generation is evaluated. On
a generation of at least ``PROCESS_MIN_STEPS`` robot-steps (the default generation has
48,000) the thread hands the work to a ``WriterProcess`` instead: the encoding
(``rig.record.codec``), the metadata JSON, the MCAP writing and its zstd compression are
Python work that would take the GIL from the evaluation; in a process of their own they run
on the otherwise idle core. It gets the episodes in two steps: as soon as their fitness is
known (``WriterProcess.prepare``; it encodes them, ``rig.record.mcap_io.prepare_many``,
while the loop re-evaluates the champions and breeds), then the run info and the checkpoint
(``WriterProcess.run``; it writes the file, then the checkpoint). The thread only sends the
episodes (their metadata pickled, their arrays written to the pipe as they lie: about 2 ms
for 160 episodes x 301 steps, 7 MB) and waits with the GIL released.

Smaller generations (tests, tiny runs) are written in the thread: a process costs about
0.25 s of CPU to start. So are the gantry's: ``Evolution._evaluate_keeping_chunks`` writes
each episode as it ends, in the loop's own thread, and a generation takes minutes, so the
whole file's write does not matter (and its panoramas would be copied to the process).

The writer process is started lazily, when the first large generation is queued, one per
``Evolution``, and stopped by ``Evolution.close`` (it also ends when its pipe closes). It is
its own process group, so a Ctrl-C at the terminal goes to the run only (which waits for
the job under way, then closes the writer); it ignores SIGINT and SIGHUP besides, and dies
with its parent (Linux ``PR_SET_PDEATHSIG``). Its log records (retention's thinning lines)
are sent back with each job's result and logged here, and so is its CPU time
(``WriterProcess.cpu_seconds``), so that what recording costs in work can be counted whole.
The files are the same bit for bit whichever writes them.
"""

from __future__ import annotations

import fcntl
import logging
import math
import os
import pickle
import signal
import subprocess
import sys
import time
import traceback
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

PROCESS_MIN_STEPS = 20_000
"""Robot-steps of a generation's recorded episodes from which the writer process writes them."""

_PIPE_BYTES = 1 << 20  # F_SETPIPE_SZ: a generation's ~7 MB in a few writes, not a hundred
_F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)


def write_generation(root: Path, retain: str, retain_generations: int, path: Path, generation: int,
                     run_info: dict, episodes: list, checkpoint: dict, show=()) -> None:
    """A generation's episodes (those in ``show`` with their per-step Foxglove messages; or
    a ``rig.record.mcap_io.PreparedEpisodes`` of them), then — only if they are all on disk
    — the checkpoint that follows them, then its partial files are dropped and the
    retention policy applied. Failures: ``RecordError``, one line."""
    from evolution.rundir import RunDir
    from rig.record import GenerationWriter, RecordError
    from rig.record.mcap_io import PreparedEpisodes
    from rig.record.retention import Retention

    try:
        with GenerationWriter(path, generation, run_info=run_info) as w:
            if isinstance(episodes, PreparedEpisodes):
                w.write_prepared(episodes)
            else:
                w.write_many(episodes, show=show)
    except OSError as e:  # a full disk: one line; the checkpoint stays at the last whole generation
        raise RecordError(f"{path}: cannot write episodes: {e.strerror or e}") from e
    run = RunDir(root)
    run.write_checkpoint(checkpoint)
    # the whole generation's file replaces its partial files (this attempt's, and those a
    # stopped earlier attempt at the same generation left): it holds their episodes again
    for p in run.episodes.glob(f"gen-{generation:04d}.partial-*.mcap"):
        p.unlink(missing_ok=True)
    Retention(retain, retain_generations).apply(run.episodes, generation)


def robot_steps(episodes) -> int:
    """The robot-steps of a list of episodes (``Episode`` or ``PackedEpisode``)."""
    return sum(int(e.steps) for e in episodes)


# ------------------------------------------------------------------------- the process


_ARRAYS = ("time", "poses", "eyes", "touch", "motors", "outputs")
_IOV = 1024  # buffers a writev takes at most (IOV_MAX on Linux)


def _flatten(episodes) -> tuple[list, list]:
    """Episodes as plain parts (metadata, blobs) and their arrays apart, in order: the
    arrays go through the pipe as they are, with no pickling (numpy's costs microseconds
    an array) and no copy."""
    from rig.record import PackedEpisode

    parts, arrays = [], []
    for e in episodes:
        if isinstance(e, PackedEpisode):
            parts.append((e.meta, e.steps, e.receptors, e.blob, e.images))
            arrays.append(np.ascontiguousarray(e.time))
        else:
            parts.append((e.meta, None, None, None, e.images))
            arrays += [np.ascontiguousarray(getattr(e, name)) for name in _ARRAYS]
    return parts, arrays


def _unflatten(parts: list, arrays: list) -> list:
    from rig.record import Episode, PackedEpisode

    out, it = [], iter(arrays)
    for meta, steps, receptors, blob, images in parts:
        if blob is not None:
            out.append(PackedEpisode(meta, steps, receptors, next(it), blob, images))
        else:
            out.append(Episode(meta, *(next(it) for _ in _ARRAYS), images))
    return out


def _send(conn: Connection, msg, arrays=()) -> None:
    """``msg`` pickled, then the bytes of ``arrays`` (C-contiguous) written as they lie."""
    arrays = list(arrays)
    conn.send_bytes(pickle.dumps((msg, [(a.dtype.str, a.shape) for a in arrays]), protocol=5))
    fd = conn.fileno()
    sizes = [a.nbytes for a in arrays]
    i = 0
    while i < len(arrays):
        n = os.writev(fd, arrays[i:i + _IOV])
        while n:  # a blocking pipe takes all, but a signal may cut a write short
            if n >= sizes[i]:
                n -= sizes[i]
                i += 1
            else:
                arrays[i] = memoryview(arrays[i]).cast("B")[n:]
                sizes[i] -= n
                n = 0
        while i < len(arrays) and sizes[i] == 0:
            i += 1


def _recv(conn: Connection):
    """What ``_send`` sent: (msg, arrays)."""
    msg, specs = pickle.loads(conn.recv_bytes())
    dtypes = [np.dtype(d) for d, _ in specs]
    sizes = [dt.itemsize * math.prod(shape) for dt, (_, shape) in zip(dtypes, specs)]
    buf = bytearray(sum(sizes))
    view, at, fd = memoryview(buf), 0, conn.fileno()
    while at < len(buf):
        n = os.readv(fd, [view[at:]])
        if n == 0:
            raise EOFError
        at += n
    arrays, at = [], 0
    for dt, (_, shape), n in zip(dtypes, specs, sizes):
        arrays.append(np.frombuffer(buf, dt, n // dt.itemsize, at).reshape(shape))
        at += n
    return msg, arrays


class _Records(logging.Handler):
    """Collects the log records of one job, made plain enough to pickle."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        record.msg, record.args = record.getMessage(), None
        if record.exc_info:
            record.exc_text = logging.Formatter().formatException(record.exc_info)
            record.exc_info = None
        self.records.append(record)


def _portable(e: BaseException) -> BaseException:
    """The exception itself if it survives pickling, else a RuntimeError naming it; with the
    writer process's traceback as a note (the run's log shows it)."""
    note = "in the writer process:\n" + "".join(traceback.format_exception(e)).rstrip()
    try:
        pickle.loads(pickle.dumps(e))
    except Exception:  # noqa: BLE001 - whatever keeps it from pickling
        e = RuntimeError(f"{type(e).__name__}: {e}")
    e.add_note(note)
    return e


def _serve(rfd: int, wfd: int, parent: int) -> None:
    """The writer process's loop: a job in, its result out, until the parent closes the pipe."""
    from evolution.executors import die_with_parent

    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the run's to handle (it waits for the job, then closes us)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    jobs, results = Connection(rfd, writable=False), Connection(wfd, readable=False)
    records = _Records()
    root = logging.getLogger()
    root.addHandler(records)
    root.setLevel(logging.INFO)
    # the heavy imports now, while the first job is on its way
    from rig.record import mcap_io

    mcap_io._foxglove("Log")
    held: tuple | None = None  # (path, what prepare gave: the PreparedEpisodes or its failure)
    while True:
        try:
            (kind, job), arrays = _recv(jobs)
        except EOFError:
            return
        if kind == "prepare":  # no answer: its result waits for the write
            path, parts, show = job
            try:
                held = (path, mcap_io.prepare_many(_unflatten(parts, arrays), show=show))
            except BaseException as e:  # noqa: BLE001 - raised with the write
                held = (path, e)
            continue
        records.records = []
        try:
            if job[6] is None:  # the episodes prepared before
                if held is None or held[0] != job[3]:
                    raise RuntimeError(f"{job[3]}: the writer process holds no episodes prepared for it")
                prepared, held = held[1], None
                if isinstance(prepared, BaseException):
                    raise prepared
                job = (*job[:6], prepared, *job[7:])
            write_generation(*job)
            result = ("ok", None)
        except BaseException as e:  # noqa: BLE001 - every failure goes back to the run
            result = ("error", _portable(e))
        results.send_bytes(pickle.dumps((*result, time.process_time(), records.records)))


class WriterProcess:
    """A process that runs ``write_generation`` jobs one at a time (``run`` waits for each)."""

    def __init__(self) -> None:
        import evolution

        jobs_r, jobs_w = os.pipe()
        res_r, res_w = os.pipe()
        try:
            fcntl.fcntl(jobs_w, _F_SETPIPE_SZ, _PIPE_BYTES)
        except OSError:
            pass  # the default pipe size: only more writes
        here = str(Path(evolution.__file__).resolve().parents[1])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([here, *filter(None, [os.environ.get("PYTHONPATH")])]))
        code = f"from evolution.writer import _serve; _serve({jobs_r}, {res_w}, {os.getpid()})"
        try:
            self.proc = subprocess.Popen([sys.executable, "-c", code], pass_fds=(jobs_r, res_w), env=env,
                                         stdin=subprocess.DEVNULL, process_group=0)
        except BaseException:
            for fd in (jobs_r, jobs_w, res_r, res_w):
                os.close(fd)
            raise
        os.close(jobs_r)
        os.close(res_w)
        self._jobs = Connection(jobs_w, readable=False)
        self._results = Connection(res_r, writable=False)
        self.cpu_seconds = 0.0  # its CPU time (start included) as of its last finished job
        log.debug("writer process %d started", self.proc.pid)

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None and not self._jobs.closed

    def death(self) -> str:
        """How it ended ("killed by SIGKILL", ...), once it has."""
        from evolution.executors import _death

        return _death(self.proc.poll())

    def prepare(self, path: Path, episodes: list, show=()) -> None:
        """Send a generation's episodes ahead of its ``run``, which then passes None for
        them: the process encodes them meanwhile (``rig.record.mcap_io.prepare_many``)."""
        parts, arrays = _flatten(episodes)
        try:
            _send(self._jobs, ("prepare", (path, parts, list(show))), arrays)
        except OSError:
            self._lost(path)

    def run(self, *job) -> None:
        """Run ``write_generation(*job)`` there (``episodes`` None: the ones prepared for its
        path); re-raises its failure here (its log records are logged here first)."""
        try:
            _send(self._jobs, ("write", job))
            status, err, cpu, records = pickle.loads(self._results.recv_bytes())
        except (EOFError, OSError):
            self._lost(job[3])
        self.cpu_seconds = cpu
        for r in records:
            logger = logging.getLogger(r.name)
            if logger.isEnabledFor(r.levelno):
                logger.handle(r)
        if status != "ok":
            raise err

    def _lost(self, path) -> None:
        from rig.record import RecordError

        self.close()
        raise RecordError(f"{path}: cannot write episodes: the writer process (pid {self.pid}) {self.death()}") from None

    def close(self, timeout: float = 10.0) -> None:
        """Let it end (it does once its pipe is closed), killing it if it does not in ``timeout`` s."""
        for c in (self._jobs, self._results):
            if not c.closed:
                c.close()
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
