"""Where a generation's episodes are evaluated: in-process, a process pool, or Ray.

All three run the same ``evaluate_job`` on the same per-episode seeds, so they give
identical fitness; they differ only in how the episodes are split. The in-process
executor runs the whole generation as one batch; the pool and Ray split it into one
contiguous share per worker. A job carries only plain data (genotype JSON, seeds, the
scene table, constants), so it can cross a process or machine boundary.

A share is a pure function of its job, so a lost worker costs time, never a result: the
pool re-runs the shares a dead worker took down (``ProcessExecutor.retries`` times, then
stops in one line), Ray re-runs a lost task on another worker or node (``max_retries``).
Pool workers die with their parent (Linux ``PR_SET_PDEATHSIG``); a local Ray started
here listens on loopback only (``evolution.ray_local``).
"""

from __future__ import annotations

import ctypes
import dataclasses
import logging
import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from typing import Any, Callable

import numpy as np

from rig.interface import RobotParams, ToytownError

log = logging.getLogger(__name__)


class ExecutorError(ToytownError):
    """An executor that cannot start (no Ray installed, no cluster at the address)."""


@dataclass(frozen=True)
class Job:
    """A share of one generation's episodes, as plain data."""

    genotypes: tuple[str, ...]            # genotype JSON, indexed by individual
    specs: tuple[tuple[int, int, int], ...]  # (individual, trial, seed)
    scene: dict[str, Any]
    steps: int
    fitness: str
    generation: int
    record: bool
    link_cost: float = 0.0
    robot: dict[str, Any] = field(default_factory=dict)
    network: dict[str, Any] = field(default_factory=dict)
    backend_options: dict[str, Any] = field(default_factory=dict)
    task: str = ""                         # a named task (evolution.tasks); "" = the paper's room
    pack: bool = False                     # ship recorded episodes encoded (rig.record.PackedEpisode)
    robust: float = 0.0                    # strength of the robust sim (sim.robust); 0 = the plain sim
    wall_response: str = "mirror"          # sim.SimParams.wall_response (the open choice of §3.2.2)
    distance_point: str = "centre"         # where D(t) is measured (evolution.fitness.DISTANCE_POINTS)
    pose_grid: bool = False                # sim.SimParams.pose_grid (the poses' lattice, sim.lattice)


def evaluate_job(job: Job, rig=None, progress=None, on_chunk=None):
    """Run a job's episodes (on ``rig`` if given, else a fresh SimRig for them all)."""
    from controller import NetworkParams
    from evolution.episode import EpisodeSpec, run_batch
    from evolution.genotype import genotype_from_json
    from rig.scene import scene_from_dict

    scene = scene_from_dict(job.scene, "<job scene>")
    task = None
    if job.task:
        from evolution.tasks import get_task
        task = get_task(job.task)
    robot = RobotParams(**job.robot)
    network = NetworkParams(**job.network)
    genotypes = [genotype_from_json(g, f"<genotype {i}>") for i, g in enumerate(job.genotypes)]
    specs = [EpisodeSpec(*s) for s in job.specs]
    own = rig is None
    if own and job.robust:
        from sim import SimParams
        from sim.robust import RobustSimRig
        rig = RobustSimRig(len(specs), SimParams(robot=robot, wall_response=job.wall_response, pose_grid=job.pose_grid),
                           strength=job.robust, **job.backend_options)
    elif own:
        from sim import SimParams, SimRig
        rig = SimRig(len(specs), SimParams(robot=robot, wall_response=job.wall_response, pose_grid=job.pose_grid),
                     **job.backend_options)
    try:
        res = run_batch(rig, scene, genotypes, specs, steps=job.steps, fitness=job.fitness, robot=robot,
                        network=network, generation=job.generation, record=job.record, link_cost=job.link_cost,
                        progress=progress, task=task, on_chunk=on_chunk, distance_point=job.distance_point)
    finally:
        if own:
            rig.close()
    if job.pack and res.episodes:  # encoded where evaluated: under a third of the bytes to ship, none to encode here
        from rig.record import pack_episodes

        return res.scores, pack_episodes(res.episodes)
    return res.scores, res.episodes


def split_job(job: Job, parts: int) -> list[Job]:
    """Contiguous shares of a job's episodes, as even as they come."""
    chunks = [c for c in np.array_split(np.arange(len(job.specs)), parts) if len(c)]
    return [dataclasses.replace(job, specs=tuple(job.specs[i] for i in c)) for c in chunks]


def _merge(results) -> tuple[np.ndarray, list | None]:
    scores = np.concatenate([r[0] for r in results])
    eps = None if results[0][1] is None else [e for r in results for e in r[1]]
    return scores, eps


def _gather(handles, get, progress):
    out = []
    for i, h in enumerate(handles):
        out.append(get(h))
        if progress is not None:
            progress((i + 1) / len(handles))
    return out


class LocalExecutor:
    """The whole generation as one batch in this process (or on the given rig)."""

    name = "local"

    def __init__(self, rig=None):
        self.rig = rig

    @property
    def streams_chunks(self) -> bool:
        """True on a rig that runs a generation in many chunks (the gantry): episodes can
        be kept as each chunk ends."""
        return self.rig is not None

    def evaluate(self, job: Job, progress=None, on_chunk=None):
        return evaluate_job(job, self.rig, progress, on_chunk)

    def close(self) -> None:
        pass


PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(parent_pid: int | None = None) -> bool:
    """Ask Linux to SIGKILL this process when its parent ends (even by ``kill -9``), and end
    now if the parent is already gone; False where the system cannot (not Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)  # the parent ended before the request was made
    return True


def _warm(parent_pid: int | None = None) -> None:
    die_with_parent(parent_pid)
    # Ctrl-C (and a closing terminal) is the parent's to handle: a worker interrupted while it
    # holds the pool's result-queue lock would leave the others (and the parent's shutdown)
    # waiting forever; the parent stops its workers itself
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    # compile (or load from cache) the kernels once per worker
    import controller  # noqa: F401
    import sim  # noqa: F401


def _death(code: int | None) -> str:
    if code is None:
        return "stopped"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}" + (" (out of memory?)" if -code == signal.SIGKILL else "")
    return f"exited with status {code}"


class ProcessExecutor:
    """A pool of worker processes on this machine, one share of the generation each.

    A worker that dies (killed, out of memory) breaks the whole pool; the shares not yet
    returned are re-run on a fresh pool, at most ``retries`` times per generation, and then
    the run stops with one line. Shares are deterministic, so the result is the same."""

    name = "process"

    def __init__(self, workers: int | None = None, retries: int = 2):
        self.workers = workers or os.cpu_count() or 1
        self.retries = retries
        self.pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"), initializer=_warm,
                                   initargs=(os.getpid(),))

    def evaluate(self, job: Job, progress=None):
        shares = split_job(job, self.workers)
        results: list = [None] * len(shares)
        for attempt in range(self.retries + 1):
            futures = {i: self.pool.submit(evaluate_job, sh) for i, sh in enumerate(shares) if results[i] is None}
            procs = self._workers()  # now, before a break empties the pool's own list
            try:
                for i, f in futures.items():
                    results[i] = f.result()
                    if progress is not None:
                        progress(sum(r is not None for r in results) / len(shares))
                return _merge(results)
            except BrokenProcessPool:
                for i, f in futures.items():  # shares finished before the break are kept
                    if results[i] is None and f.done() and not f.cancelled() and f.exception() is None:
                        results[i] = f.result()
                deaths = self._restart(procs)
                what = f"a worker process {deaths}" if deaths else "the process pool broke"
                left = sum(r is None for r in results)
                if attempt == self.retries:
                    raise ExecutorError(f"{what} while evaluating generation {job.generation}, "
                                        f"{self.retries + 1} times; stopped (the checkpoint of the last whole "
                                        "generation is kept)") from None
                log.warning("%s during generation %d; re-running its %d unfinished share(s) on a new pool",
                            what, job.generation, left)
        raise AssertionError("unreachable")

    def _workers(self) -> list:
        return list((getattr(self.pool, "_processes", None) or {}).values())

    def _restart(self, procs: list) -> str:
        """Replace a broken pool; says how the first of its workers died (the pool itself
        terminates the others once one is gone, and the rest are killed here)."""
        procs = procs + [p for p in self._workers() if p not in procs]
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:  # the survivors get SIGTERM, as the pool gives them: told apart from the dead
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(5)  # (another thread may be reaping it: only a join sees its exit code for sure)
            if p.exitcode is None:
                p.kill()
                p.join(5)
            # the pool's own thread joins its workers too: when it reaps one first, this side's wait
            # finds no child and reads no exit code until that thread has stored it on the shared
            # handle, a moment later (on a loaded machine, later than the joins above)
            deadline = time.monotonic() + 1.0
            while p.exitcode is None and time.monotonic() < deadline:
                time.sleep(0.01)
        log.debug("broken pool's workers: %s", [(p.pid, p.exitcode) for p in procs])
        dead = [f"(pid {p.pid}) {_death(p.exitcode)}" for p in procs if p.exitcode not in (None, 0, -signal.SIGTERM)]
        self.pool = self._new_pool()
        return dead[0] if dead else ""

    def close(self) -> None:
        """Stop the workers; after an interrupt the ones still busy are killed, not awaited."""
        busy = sys.exc_info()[0] is not None
        workers = self._workers()
        self.pool.shutdown(wait=not busy, cancel_futures=True)
        if busy:
            for p in workers:
                p.kill()


class RayExecutor:
    """Ray tasks over a cluster (``address``) or a local Ray; one share per worker.

    A local Ray (no address) listens on loopback only and has no dashboard; an address is
    checked first, so an unreachable one fails in one line within ``ray_local.CONNECT_TIMEOUT_S``."""

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None):
        from evolution import ray_local
        self.ray = ray_local.connect(address, workers)
        # a task lost with its worker process or node is re-run elsewhere (it is pure)
        self.remote = self.ray.remote(max_retries=3, retry_exceptions=False)(evaluate_job)
        self.workers = workers or max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def evaluate(self, job: Job, progress=None):
        refs = [self.remote.remote(j) for j in split_job(job, self.workers)]
        try:
            return _merge(_gather(refs, self.ray.get, progress))
        except self.ray.exceptions.RayError as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ExecutorError(f"Ray could not evaluate generation {job.generation}: {first}") from e

    def close(self) -> None:
        pass


EXECUTORS: dict[str, Callable[..., Any]] = {
    "local": lambda workers=None, address=None, rig=None: LocalExecutor(rig),
    "process": lambda workers=None, address=None, rig=None: ProcessExecutor(workers),
    "ray": lambda workers=None, address=None, rig=None: RayExecutor(workers, address),
}


def make_executor(name: str, *, workers: int | None = None, address: str | None = None, rig=None):
    if name not in EXECUTORS:
        raise ExecutorError(f"unknown executor {name!r} (choose from {', '.join(EXECUTORS)})")
    if rig is not None and name != "local":
        raise ExecutorError(f"the {name} executor runs only on the sim; the gantry drives one robot here (use --executor local)")
    return EXECUTORS[name](workers=workers, address=address, rig=rig)
