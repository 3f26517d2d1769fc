"""Cost of recording a default generation: the RecordingRig wrapper and the MCAP file.

    /work/venv/bin/python benchmarks/bench_record.py [--robots 160] [--steps 300] [--repeats 5]

- wrapper: µs per batched step that ``RecordingRig`` adds (around a rig that costs nothing),
  and the cost of ``episodes()`` stacking the buffers;
- file: ms to write the generation's episodes to one MCAP (synthetic episodes of the default
  size: 2 receptors, 300 steps), with and without per-step transforms for its best episode,
  the file's size, and ms to read it back;
- sim: the same generation on ``SimRig`` without and with the wrapper and the file, and the
  overhead in per cent (the budget is 15 %).

Medians over ``--repeats``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from rig.interface import Observation, Optics, RigBase
from rig.record.episode import EpisodeMeta, RecordingRig, synthetic_episode
from rig.record.mcap_io import GenerationWriter, read_episodes
from rig.scene import cylinder


class NullRig(RigBase):
    """A rig whose steps cost nothing: returns the same small arrays every time."""

    def __init__(self, robots: int) -> None:
        self.robots = robots
        self._obs = Observation(np.zeros((robots, 2)), np.zeros((robots, 6)), 0.0)
        self._poses = np.zeros((robots, 3))

    def reset(self, scene, optics, poses, *, seed=None) -> Observation:
        return self._obs

    def step(self, motors) -> Observation:
        return self._obs

    def poses(self) -> np.ndarray:
        return self._poses

    def close(self) -> None:
        pass


def metas(robots: int, generation: int = 1) -> list[EpisodeMeta]:
    scene = cylinder().to_dict()
    net = {"units": [{"index": i, "role": "hidden", "name": f"H{i}"} for i in range(16)],
           "links": [{"src": i, "dst": (3 * i) % 16, "type": "normal"} for i in range(30)]}
    return [EpisodeMeta(f"g{generation:04d}-i{i // 4:03d}-t{i % 4}", generation, i // 4, i % 4, i,
                        '{"format": "toytown.genotype/1", "network": "' + "01" * 200 + '", "optics": "01011010"}',
                        1.2, (0.4, -0.4), net, scene, fitness=float(i)) for i in range(robots)]


def drive(rig, robots: int, steps: int, record: bool) -> float:
    motors = np.zeros((robots, 2))
    outputs = np.zeros((robots, 4))
    if record:
        rig.begin(metas(robots))
    t0 = time.perf_counter()
    rig.reset(cylinder(), Optics.paired(math.pi / 2, math.pi / 5), poses(robots), seed=1)
    for _ in range(steps):
        if record:
            rig.note_activity(outputs)
        rig.step(motors)
    return time.perf_counter() - t0


def poses(robots: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    r = 0.6 * np.sqrt(rng.uniform(0, 1, robots))
    a = rng.uniform(-math.pi, math.pi, robots)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, robots)], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, default=160)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    n, T, R = a.robots, a.steps, a.repeats

    bare = statistics.median(drive(NullRig(n), n, T, False) for _ in range(R))
    wrapped, stack = [], []
    for _ in range(R):
        rig = RecordingRig(NullRig(n))
        wrapped.append(drive(rig, n, T, True))
        t0 = time.perf_counter()
        rig.episodes()
        stack.append(time.perf_counter() - t0)
    per_step = (statistics.median(wrapped) - bare) / T
    print(f"wrapper: {per_step * 1e6:.1f} us per step of {n} robots (incl. note_activity), "
          f"{per_step * T * 1e3:.2f} ms per generation; episodes() {statistics.median(stack) * 1e3:.2f} ms")

    rng = np.random.default_rng(1)
    eps = [synthetic_episode(m, T, rng) for m in metas(n)]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "gen-0001.mcap"
        for label, best_transforms, with_poses in (("", False, True),
                                                   (" + best episode's per-step transforms", True, True),
                                                   (" without PosesInFrame", False, False)):
            times = []
            for _ in range(R):
                t0 = time.perf_counter()
                with GenerationWriter(path, 1, poses=with_poses) as w:
                    for i, ep in enumerate(eps):
                        w.write(ep, transforms=best_transforms and i == 0)
                times.append(time.perf_counter() - t0)
            write = statistics.median(times)
            print(f"file: write {len(eps)} episodes x {T} steps{label}: {write * 1e3:.1f} ms, "
                  f"{path.stat().st_size / 1e6:.2f} MB")
        t0 = time.perf_counter()
        back = list(read_episodes(path))
        print(f"file: read back {len(back)} episodes: {(time.perf_counter() - t0) * 1e3:.1f} ms")

        try:
            from sim import SimRig
        except ImportError:
            print("sim: not available")
            return
        sim_bare = statistics.median(drive(SimRig(n), n, T, False) for _ in range(R))
        full = []
        for _ in range(R):
            rig = RecordingRig(SimRig(n))
            t = drive(rig, n, T, True)
            t0 = time.perf_counter()
            got = rig.episodes()
            with GenerationWriter(path, 1) as w:
                for ep in got:
                    w.write(ep)
            full.append(t + time.perf_counter() - t0)
        sim_full = statistics.median(full)
        print(f"sim: generation of {n} robots x {T} steps {sim_bare * 1e3:.0f} ms bare, {sim_full * 1e3:.0f} ms "
              f"recorded to MCAP: +{(sim_full / sim_bare - 1) * 100:.1f} %")
        with_controller(n, T, R, path)


def with_controller(n: int, T: int, R: int, path: Path) -> None:
    """A whole generation as the evolution loop runs it: sim + networks (+ recording)."""
    try:
        from controller import NetworkBatch, NetworkParams
        from controller.encoding import decode_network, random_network_bits
        from sim import SimRig
    except ImportError as e:
        print(f"sim + controller: not available ({e})")
        return
    rng = np.random.default_rng(2)
    nets = [decode_network(random_network_bits(rng, 12), 2) for _ in range(n)]

    def generation(record: bool) -> float:
        batch = NetworkBatch(nets, NetworkParams())
        batch.reset(np.random.default_rng(3))
        rig = RecordingRig(SimRig(n)) if record else SimRig(n)
        if record:
            rig.begin(metas(n))
        t0 = time.perf_counter()
        obs = rig.reset(cylinder(), Optics.paired(math.pi / 2, math.pi / 5), poses(n), seed=1)
        for _ in range(T):
            motors, outputs = batch.step(obs.touch, obs.eyes)
            if record:
                rig.note_activity(outputs)
            obs = rig.step(motors)
        if record:
            with GenerationWriter(path, 1) as w:
                for ep in rig.episodes():
                    w.write(ep)
        return time.perf_counter() - t0

    generation(False)  # compile
    bare = statistics.median(generation(False) for _ in range(R))
    rec = statistics.median(generation(True) for _ in range(R))
    print(f"sim + controller: generation {bare * 1e3:.0f} ms bare, {rec * 1e3:.0f} ms recorded to MCAP: "
          f"+{(rec / bare - 1) * 100:.1f} %")


if __name__ == "__main__":
    main()


# ------------------------------------------------------------------ the figures of ``rig bench``

BEFORE = {
    # measured on commit 86e09b1 (format 1: float64 EpisodeSeries + a PosesInFrame per episode, LZ4 chunks)
    # on this 2-core VM: `rig evolve --out R` (the default run) and `python benchmarks/bench_suite.py --only generation`
    "bytes_per_robot_step": 79.2,     # 190,162,619 B / (50 x 160 x 300) robot-steps
    "default_run_mb": 190.2,
    "recording_cost": 27.5,           # % (the issue: 26 %, and 10.8-14.8 % in other runs)
    # % CPU, blocks of 3 generations on / off as in alternate_generation_times, 4 runs under load
    # (19.4, 33.3, 19.4, 19.9; median): the format-1 recorder's work, about 55 ms a generation
    "recording_cpu_cost": 19.6,
}


def alternate_generation_times(steps: int, repeats: int, block: int = 3,
                               cpu: dict | None = None) -> tuple[list[float], list[float]]:
    """Seconds per generation of ``Evolution.step`` recording every episode and recording
    none: blocks of ``block`` generations each, the two taking turns (after a warm-up block
    each) so both see the same load; a block's time ends when its last episode is on disk,
    so the writer's work is all counted in the recording block, none in the other.
    ``cpu``, if given, gets the CPU seconds per generation ("on", "off") of this process
    and of the run's writer process (``Evolution.writer_cpu``; "writer" its share of "on"):
    the recording's cost in work, which other processes' load does not change."""
    import bench_generation as bg
    from evolution.executors import LocalExecutor

    on, off = [], []
    with tempfile.TemporaryDirectory() as d:
        evs = [bg.evolution(Path(d) / "on", steps, "all"), bg.evolution(Path(d) / "off", steps, "none")]
        ex = LocalExecutor()
        try:
            for rep in range(repeats + 1):
                for ev, out, key in zip(evs, (on, off), ("on", "off")):
                    t0, c0, w0 = time.perf_counter(), time.process_time(), ev.writer_cpu
                    for _ in range(block):
                        ev.population = bg.typical_population(0)
                        ev.step(ex)
                    ev.flush()
                    if rep:
                        out.append((time.perf_counter() - t0) / block)
                        if cpu is not None:
                            w = ev.writer_cpu - w0
                            cpu.setdefault(key, []).append((time.process_time() - c0 + w) / block)
                            if key == "on":
                                cpu.setdefault("writer", []).append(w / block)
        finally:
            for ev in evs:
                ev.close()
    return on, off


def generation_bytes(steps: int = 300) -> tuple[int, int]:
    """Bytes of one default generation's file (typical evolved networks) and its robot-steps."""
    import bench_generation as bg
    from evolution.executors import LocalExecutor

    with tempfile.TemporaryDirectory() as d:
        ev = bg.evolution(Path(d) / "run", steps, "all")
        ev.step(LocalExecutor())
        ev.close()
        size = ev.run.episode_file(0).stat().st_size
    return size, bg.ROBOTS * steps


def default_run_bytes() -> tuple[int, int, float]:
    """The real default run (``rig evolve``: 50 generations, every episode): bytes of
    ``episodes/``, robot-steps, seconds."""
    from evolution.config import Experiment
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir

    exp = Experiment()
    with tempfile.TemporaryDirectory() as d:
        ev = Evolution(exp, RunDir(Path(d) / "run"), cylinder())
        ev.start()
        t0 = time.perf_counter()
        ev.run_all(LocalExecutor())
        wall = time.perf_counter() - t0
        size = sum(f.stat().st_size for f in ev.run.episodes.glob("gen-*.mcap"))
    return size, exp.generations * exp.population * exp.trials * exp.steps, wall
