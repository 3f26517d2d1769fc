"""What a run will ask of the machine, estimated before it starts, and refused if it cannot fit.

A generation is one batch: every (individual, trial) episode runs at once on the sim, and
each keeps its poses, receptors, touch, motors and output activity for every step, for
scoring and recording. Measured on this 2-core machine (``/usr/bin/time -v rig evolve
--generations 1``): 180 MB for the default 40 x 4 x 300, 330 MB for ten times the
episodes or ten times the steps — about 350 bytes per episode-step over the interpreter's
and libraries' 180 MB. The estimate uses 400 bytes, 200 MiB, and ~120 bytes per network
gene per individual (its bits as text in the population, the job, the checkpoint, plus
decoding), and a process-pool or local-Ray worker costs ~170 MiB (its own interpreter,
numpy and numba). A run whose estimate exceeds the memory available now is refused at
once with the estimate, instead of growing until the machine swaps.
"""

from __future__ import annotations

import os

from evolution.config import ConfigError

BASE_BYTES = 200 << 20
EPISODE_STEP_BYTES = 400
GENE_BYTES = 120
WORKER_BYTES = 170 << 20


def available_memory() -> int:
    """Bytes of memory available now (Linux MemAvailable; else the physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def human(n: float) -> str:
    for unit in ("EiB", "PiB", "TiB", "GiB", "MiB", "KiB"):
        k = 1 << {"EiB": 60, "PiB": 50, "TiB": 40, "GiB": 30, "MiB": 20, "KiB": 10}[unit]
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{int(n)} bytes"


def run_memory(population: int, trials: int, steps: int, genes: int) -> int:
    """Estimated peak bytes of one generation (see the module docstring)."""
    return BASE_BYTES + population * trials * (steps + 1) * EPISODE_STEP_BYTES + population * genes * GENE_BYTES


def check_run_fits(population: int, trials: int, steps: int, genes: int, *, available: int | None = None) -> int:
    """Raise ConfigError (one line, with the estimate) if a generation cannot fit in memory."""
    need = run_memory(population, trials, steps, genes)
    have = available_memory() if available is None else available
    if need > have:
        raise ConfigError(
            f"population {population} x {trials} trials x {steps} steps (generation 0 with {genes} genes each) "
            f"needs about {human(need)} of memory for one generation; this machine has {human(have)} available "
            f"(lower --population, --trials, --steps or initial_genes)")
    return need


def check_experiment_fits(exp, *, available: int | None = None) -> int:
    return check_run_fits(exp.population, exp.trials_per_individual, exp.steps, exp.initial_genes, available=available)


def check_workers_fit(executor: str, workers: int | None, *, local: bool = True, available: int | None = None) -> None:
    """Raise ConfigError if ``workers`` processes on this machine cannot fit in its memory."""
    if workers is None or executor == "local" or not local:
        return
    have = available_memory() if available is None else available
    need = BASE_BYTES + workers * WORKER_BYTES
    if need > have:
        raise ConfigError(f"--workers {workers} ({executor} executor) needs about {human(need)} of memory "
                          f"(~{human(WORKER_BYTES)} a worker); this machine has {human(have)} available "
                          f"(it has {os.cpu_count()} cores)")
