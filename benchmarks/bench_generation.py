"""The paper's setting on this machine: robot-steps per second and one default generation.

    /work/venv/bin/python benchmarks/bench_generation.py [--repeats 5] [--steps 300]

The paper's setting: the cylinder room, 40 individuals × 4 trials = 160 robots at once,
two receptors of 4×4 rays, six touch sensors, about 100 network updates per step,
noise on, networks of the typical evolved size (16 units, 30 links; ``bench_network``).
Figures (medians of ``--repeats`` runs):

- the closed loop (``NetworkBatch.step`` + ``SimRig.step``) in robot-steps/s, one core;
- one default generation with ``Evolution.step`` (evaluate, write, breed, checkpoint)
  with recording on (every episode to ``episodes/gen-NNNN.mcap``) and off;
- ``evaluate_job`` of the generation in-process and on the process executor with 1, 2
  and all cores (robot-steps/s and the speed-up over one worker).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from bench_network import typical_networks
from controller import Network, NetworkBatch, NetworkParams
from controller.encoding import N_OUTPUTS, N_TOUCH
from evolution.config import Experiment
from evolution.executors import LocalExecutor, ProcessExecutor
from evolution.genotype import Genotype
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.scene import cylinder
from sim import SimRig

POPULATION, TRIALS = 40, 4
ROBOTS = POPULATION * TRIALS


def encode_network(net: Network) -> str:
    """A format-1 network chromosome that decodes to ``net`` (one gene per link)."""
    n_in = net.n_inputs

    def address(u: int) -> int:
        if u < N_TOUCH:
            return u
        if u < n_in:
            return 10 + (u - N_TOUCH)
        if u < n_in + N_OUTPUTS:
            return 6 + (u - n_in)
        return 16 + net.hidden_ids[u - n_in - N_OUTPUTS]

    genes = [kind + format(address(int(s)), "05b") + format(address(int(d)), "05b")
             for kind, src, dst in (("01", net.normal_src, net.normal_dst), ("11", net.veto_src, net.veto_dst))
             for s, d in zip(src, dst)]
    return "".join(genes)


def typical_population(seed: int = 0, n: int = POPULATION) -> list[Genotype]:
    """``n`` sighted genotypes of the typical evolved size, random eyes (α, β)."""
    rng = np.random.default_rng(seed)
    return [Genotype(encode_network(net), "".join(str(int(b)) for b in rng.integers(0, 2, 8)))
            for net in typical_networks(rng, n)]


def evolution(root: Path, steps: int = 300, record: str = "all", seed: int = 1) -> Evolution:
    """A started run of the default experiment (its population replaced by the typical one)."""
    ev = Evolution(Experiment(steps=steps, record=record, seed=seed), RunDir(root), cylinder())
    ev.start()
    ev.population = typical_population(seed)
    return ev


def default_job(steps: int = 300, record: bool = True, seed: int = 1):
    """The job ``Evolution.make_job`` builds for generation 0 of the default experiment."""
    with tempfile.TemporaryDirectory() as d:
        ev = evolution(Path(d) / "run", steps, "all" if record else "none", seed)
        seeds = ev.rng.integers(0, 2**63 - 1, size=(POPULATION, TRIALS), dtype=np.int64)
        return ev.make_job(seeds)


def loop_rate(steps: int = 300, repeats: int = 5, robots: int = ROBOTS) -> list[float]:
    """Robot-steps/s of the closed loop, network + sim, ``robots`` at once (one per run)."""
    pop = typical_population(0, max(1, robots // TRIALS))
    decoded = [g.decode() for g in pop for _ in range(TRIALS)][:robots]
    nets = [d[0] for d in decoded]
    optics = [d[1] for d in decoded]
    rng = np.random.default_rng(5)
    r = 0.85 * np.sqrt(rng.uniform(0, 1, robots))
    a = rng.uniform(-math.pi, math.pi, robots)
    poses = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, robots)], axis=1)
    rig = SimRig(robots)
    batch = NetworkBatch(nets, NetworkParams())
    rates = []
    for rep in range(repeats + 1):                      # the first run compiles / loads the kernels
        batch.reset(np.arange(robots) + 1000 * rep)
        obs = rig.reset(cylinder(), optics, poses, seed=rep)
        t0 = time.perf_counter()
        for _ in range(steps):
            motors, _ = batch.step(obs.touch, obs.eyes)
            obs = rig.step(motors)
        if rep:
            rates.append(robots * steps / (time.perf_counter() - t0))
    rig.close()
    return rates


def generation_times(steps: int = 300, repeats: int = 5, record: str = "all") -> list[float]:
    """Seconds of ``Evolution.step`` (in-process) for one default generation, per run."""
    times = []
    with tempfile.TemporaryDirectory() as d:
        ev = evolution(Path(d) / "run", steps, record)
        ex = LocalExecutor()
        for rep in range(repeats + 1):
            ev.population = typical_population(0)
            t0 = time.perf_counter()
            ev.step(ex)  # waits for the previous generation's episodes: steady state, writes overlapped
            if rep:
                times.append(time.perf_counter() - t0)
        ev.close()
    return times


def evaluate_times(executor, steps: int = 300, repeats: int = 5, record: bool = True) -> list[float]:
    """Seconds of ``executor.evaluate`` on the default generation's job, per run (after a warm-up)."""
    job = default_job(steps, record)
    executor.evaluate(job)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        executor.evaluate(job)
        times.append(time.perf_counter() - t0)
    return times


def alternate_times(executors, job, repeats: int = 5) -> list[list[float]]:
    """Seconds of each executor's ``evaluate(job)``, the executors taking turns (after a
    warm-up each), so that a change in the machine's load hits them alike."""
    for ex in executors:
        ex.evaluate(job)
    times: list[list[float]] = [[] for _ in executors]
    for _ in range(repeats):
        for ex, out in zip(executors, times):
            t0 = time.perf_counter()
            ex.evaluate(job)
            out.append(time.perf_counter() - t0)
    return times


def process_times(workers: int, steps: int = 300, repeats: int = 5, record: bool = True) -> list[float]:
    ex = ProcessExecutor(workers)
    try:
        return evaluate_times(ex, steps, repeats, record)
    finally:
        ex.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args()
    med = statistics.median
    loop = med(loop_rate(a.steps, a.repeats))
    print(f"closed loop, {ROBOTS} robots, one core: {loop:,.0f} robot-steps/s")
    for record in ("all", "none"):
        print(f"Evolution.step, record={record}: {med(generation_times(a.steps, a.repeats, record)):.3f} s")
    one = med(evaluate_times(LocalExecutor(), a.steps, a.repeats, False))
    print(f"evaluate in-process (record off): {one:.3f} s, {ROBOTS * a.steps / one:,.0f} robot-steps/s")
    job = default_job(a.steps, record=True)
    pools = [ProcessExecutor(w) for w in sorted({1, 2, os.cpu_count() or 1})]
    try:
        times = [med(t) for t in alternate_times(pools, job, a.repeats)]
    finally:
        for ex in pools:
            ex.close()
    for ex, t in zip(pools, times):
        print(f"process executor, {ex.workers} workers: {t:.3f} s ({times[0] / t:.2f}x one worker)")


if __name__ == "__main__":
    main()
