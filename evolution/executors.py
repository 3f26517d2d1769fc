"""Where a generation's episodes are evaluated: in-process, a process pool, or Ray.

All three run the same ``evaluate_job`` on the same per-episode seeds, so they give
identical fitness; they differ only in how the episodes are split. The in-process
executor runs the whole generation as one batch; the pool and Ray split it into one
contiguous share per worker. A job carries only plain data (genotype JSON, seeds, the
scene table, constants), so it can cross a process or machine boundary.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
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
    wall_response: str = "mirror"          # sim.SimParams.wall_response (the open choice of §3.2.2)
    distance_point: str = "centre"         # where D(t) is measured (evolution.fitness.DISTANCE_POINTS)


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
    if own:
        from sim import SimParams, SimRig
        rig = SimRig(len(specs), SimParams(robot=robot, wall_response=job.wall_response), **job.backend_options)
    try:
        res = run_batch(rig, scene, genotypes, specs, steps=job.steps, fitness=job.fitness, robot=robot,
                        network=network, generation=job.generation, record=job.record, link_cost=job.link_cost,
                        progress=progress, task=task, on_chunk=on_chunk, distance_point=job.distance_point)
    finally:
        if own:
            rig.close()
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


def _warm() -> None:
    # Ctrl-C is the parent's to handle: a worker interrupted while it holds the pool's
    # result-queue lock would leave the others (and the parent's shutdown) waiting forever
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # compile (or load from cache) the kernels once per worker
    import controller  # noqa: F401
    import sim  # noqa: F401


class ProcessExecutor:
    """A pool of worker processes on this machine, one share of the generation each."""

    name = "process"

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        self.pool = ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"), initializer=_warm)

    def evaluate(self, job: Job, progress=None):
        futures = [self.pool.submit(evaluate_job, j) for j in split_job(job, self.workers)]
        return _merge(_gather(futures, lambda f: f.result(), progress))

    def close(self) -> None:
        """Stop the workers; after an interrupt the ones still busy are terminated, not awaited."""
        busy = sys.exc_info()[0] is not None
        workers = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=not busy, cancel_futures=True)
        if busy:
            for p in workers:
                p.terminate()


class RayExecutor:
    """Ray tasks over a cluster (``address``) or a local Ray; one share per worker."""

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None):
        try:
            import ray
        except ImportError:
            raise ExecutorError("the ray executor needs Ray: pip install -e '.[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            try:
                if address:
                    ray.init(address=address, log_to_driver=False)
                else:
                    # a local Ray listens on loopback only (its GCS, raylet and object store)
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                             _node_ip_address="127.0.0.1")
            except (ConnectionError, RuntimeError, ValueError) as e:
                raise ExecutorError(f"cannot start or reach Ray{' at ' + address if address else ''}: {e}") from None
        self.workers = workers or int(ray.cluster_resources().get("CPU", 1))
        self.remote = ray.remote(evaluate_job)

    def evaluate(self, job: Job, progress=None):
        refs = [self.remote.remote(j) for j in split_job(job, self.workers)]
        return _merge(_gather(refs, self.ray.get, progress))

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
