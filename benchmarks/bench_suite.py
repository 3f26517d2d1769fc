"""The figures of ``rig bench``: each a median of repeated runs, with units, as one JSON document.

    /work/venv/bin/python benchmarks/bench_suite.py [--quick] [--json out.json] [--repeats N] [--only a,b]

``run`` measures the figures named in ``FIGURES`` (or the groups picked with ``only``)
and returns the document: machine, git commit, settings, each figure (median, unit, the
runs it is the median of, what it measures), the paper's targets and whether they were
met, and the figures skipped and why. Numbers depend on how busy the machine is; the
document records the load before and after.
"""

from __future__ import annotations

import argparse
import datetime
import json
import logging
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

FORMAT = "toytown-bench/1"
HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Settings:
    """How long each figure runs: ``steps`` per episode of the paper's setting, ``repeats`` runs."""

    repeats: int = 5
    steps: int = 300
    quick: bool = False
    reference_robots: int = 4
    reference_steps: int = 10
    vision_steps: int = 20
    gantry_frames: int = 100
    gantry_steps: int = 50
    ray: bool = True  # the executor group times a local Ray beside the pool (it starts in ~10 s)

    @classmethod
    def make(cls, quick: bool = False, repeats: int | None = None) -> "Settings":
        if quick:
            return cls(repeats=repeats or 3, steps=100, quick=True, reference_robots=2, reference_steps=5,
                       vision_steps=5, gantry_frames=20, gantry_steps=10, ray=False)
        return cls(repeats=repeats or 5)


class Figures:
    """Collects figures as the groups measure them; ``on_figure`` sees each as it comes."""

    def __init__(self, on_figure: Callable[[str, dict], None] | None = None) -> None:
        self.figures: dict[str, dict] = {}
        self.skipped: dict[str, str] = {}
        self.on_figure = on_figure

    def add(self, name: str, runs, unit: str, what: str, **extra) -> float:
        runs = [float(r) for r in runs]
        fig = {"value": statistics.median(runs), "unit": unit, "runs": runs, "what": what, **extra}
        self._put(name, fig)
        return fig["value"]

    def derived(self, name: str, value: float, unit: str, what: str) -> float:
        self._put(name, {"value": float(value), "unit": unit, "what": what})
        return value

    def skip(self, name: str, reason: str) -> None:
        self.skipped[name] = reason
        if self.on_figure:
            self.on_figure(name, {"skipped": reason})

    def _put(self, name: str, fig: dict) -> None:
        self.figures[name] = fig
        if self.on_figure:
            self.on_figure(name, fig)


# ------------------------------------------------------------------ the groups


def sim_figures(f: Figures, s: Settings) -> None:
    """The closed loop on one core; the generation's evaluation in-process and on all cores."""
    import bench_generation as bg

    robots, T = bg.ROBOTS, s.steps
    f.add("sim.loop_1core", bg.loop_rate(T, s.repeats), "robot-steps/s",
          f"NetworkBatch.step + SimRig.step, {robots} robots at once, {T} steps, the paper's setting, one core")
    one = bg.evaluate_times(bg.LocalExecutor(), T, s.repeats, record=False)
    f.add("sim.generation_1core", [robots * T / t for t in one], "robot-steps/s",
          "evaluate_job of one default generation in-process (setup, episodes, fitness), recording off")
    cores = os.cpu_count() or 1
    many = bg.process_times(cores, T, s.repeats, record=False)
    f.add("sim.generation_all_cores", [robots * T / t for t in many], "robot-steps/s",
          f"the same on the process executor with {cores} workers (all cores)", workers=cores)


def reference_figures(f: Figures, s: Settings) -> None:
    """The scalar reference and neat-python's network, against the loop measured in this run."""
    import bench_reference as br

    ref = f.add("reference.robot_steps", br.reference_rate(s.reference_robots, s.reference_steps, s.repeats),
                "robot-steps/s", "controller.reference + sim.reference: one robot, one ray, one unit at a time, noise on")
    loop = f.figures.get("sim.loop_1core")
    if loop:
        f.derived("reference.speedup", loop["value"] / ref, "x", "sim.loop_1core / reference.robot_steps")
    try:
        neat = f.add("peer.neat_python", br.neat_rate(20, s.repeats), "robot-steps/s",
                     "neat-python RecurrentNetwork, network part only: a net of the same size, 100 activations",
                     version=br.neat_version())
    except br.PeerMissing as e:
        f.skip("peer.neat_python", str(e))
        return
    if loop:
        f.derived("peer.speedup", loop["value"] / neat, "x", "sim.loop_1core (whole robot-step) / peer.neat_python")


def generation_figures(f: Figures, s: Settings) -> None:
    """Wall time of one default generation (Evolution.step), recording on and off."""
    import bench_generation as bg

    on = f.add("generation.record_on", bg.generation_times(s.steps, s.repeats, "all"), "s",
               f"Evolution.step: 40 x 4 trials x {s.steps} steps, every episode written to episodes/gen-NNNN.mcap")
    off = f.add("generation.record_off", bg.generation_times(s.steps, s.repeats, "none"), "s",
                "Evolution.step with record = none")
    f.derived("generation.recording_cost", 100.0 * (on / off - 1.0), "%", "record_on / record_off - 1")


def executor_figures(f: Figures, s: Settings) -> None:
    """The process executor on 2 workers against 1 on a default generation (recording on),
    and Ray on 2 workers beside them, timed in alternation, 2·repeats + 1 times each, so
    that all see the same background load and a busy moment of the shared machine moves
    the medians little; the load other processes put on the machine is reported with them."""
    import bench_generation as bg

    job = bg.default_job(s.steps, record=True)
    busy0, own0, t0 = busy_seconds(), own_seconds(), time.perf_counter()
    one, two = bg.ProcessExecutor(1), bg.ProcessExecutor(2)
    # a local Ray beside the pool, in the same alternation: the same load for all three
    ray2, why = _local_ray(2) if s.ray else (None, "not asked for (--quick)")
    try:
        t1, t2, *tr = bg.alternate_times([one, two] + ([ray2] if ray2 else []), job, 2 * s.repeats + 1)
    finally:
        one.close()
        two.close()
        if ray2 is not None:
            ray2.close()
            ray2.ray.shutdown()
    others = others_busy(busy0, own0, t0)
    a = f.add("executor.process_1", t1, "s", "ProcessExecutor(1).evaluate of one default generation (record all)",
              others_busy_cores=others)
    b = f.add("executor.process_2", t2, "s", "ProcessExecutor(2).evaluate of the same job, timed in alternation",
              others_busy_cores=others)
    f.derived("executor.speedup_2", a / b, "x", "executor.process_1 / executor.process_2 (medians)")
    f.derived("executor.speedup_2_best", min(t1) / min(t2), "x",
              "fastest run of 1 worker / fastest of 2: the least disturbed runs (not the target's figure)")
    if tr:
        r = f.add("executor.ray_2", tr[0], "s", "RayExecutor(2) on a local Ray (loopback only), the same job, timed in "
                  "alternation with the pool", others_busy_cores=others)
        f.derived("executor.ray_speedup_2", a / r, "x",
                  "executor.process_1 / executor.ray_2 (medians): Ray's 2-core speed-up over one pool worker")
    else:
        f.skip("executor.ray_2", why)


def _local_ray(workers: int):
    """A RayExecutor on a fresh local Ray, or (None, why not)."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return None, "Ray is not installed (pip install -e '.[ray]')"
    from evolution.executors import RayExecutor
    from rig.interface import ToytownError
    try:
        return RayExecutor(workers), ""
    except ToytownError as e:
        return None, str(e)


def vision_figures(f: Figures, s: Settings) -> None:
    """Vision cost against the number of objects (``bench_vision_objects``)."""
    try:
        import bench_vision_objects as bv
    except ImportError as e:
        f.skip("vision.objects", f"benchmarks/bench_vision_objects.py cannot be imported ({e})")
        return
    if not hasattr(bv, "vision_cost"):
        f.skip("vision.objects", "benchmarks/bench_vision_objects.py has no vision_cost function")
        return
    cost = {}
    for n in (10, 100, 1000):
        runs = [bv.vision_cost(n, 160, s.vision_steps, 1) * 1e6 for _ in range(s.repeats)]
        cost[n] = f.add(f"vision.objects_{n}", runs, "us/robot-step",
                        f"receptor_values, 160 robots x 2 receptors x 16 rays among {n} objects")
    f.derived("vision.objects_1000_over_10", cost[1000] / cost[10], "x", "vision.objects_1000 / vision.objects_10")


def gantry_figures(f: Figures, s: Settings) -> None:
    """The gantry path (``bench_gantry``): unwarp + receptors of a frame, controller step latency."""
    try:
        import bench_gantry as bgt
    except ImportError as e:
        f.skip("gantry", f"benchmarks/bench_gantry.py cannot be imported ({e})")
        return
    missing = [n for n in ("unwarp_and_sample", "controller_step") if not hasattr(bgt, n)]
    if missing:
        f.skip("gantry", f"benchmarks/bench_gantry.py lacks {', '.join(missing)}")
        return
    import math

    from rig.interface import Optics

    logging.getLogger("rig.gantry").setLevel(logging.ERROR)
    f.add("gantry.unwarp_sample", [bgt.unwarp_and_sample(s.gantry_frames, 1, (360, 90)) * 1e3 for _ in range(s.repeats)],
          "ms/frame", "a 640x480 frame unwarped to a 360x90 panorama, 2 receptors x 16 rays sampled")
    f.add("gantry.controller_step", [bgt.controller_step(s.gantry_steps, 1, Optics.paired(math.pi / 2, math.pi / 5)) * 1e3
                                     for _ in range(max(1, s.repeats // 2))],
          "ms/step", "GantryRig.step over mockgrbl:// in simulated time, two eyes (host time per step)")


def gym_figures(f: Figures, s: Settings) -> None:
    """The Gymnasium environments (``bench_gym``): ToytownVectorEnv's one SimRig batch against
    SyncVectorEnv over as many single envs, side by side, in env-steps/s."""
    try:
        import bench_gym as bgy
    except ImportError as e:
        f.skip("gym", f"the Gymnasium environments need gymnasium: pip install -e '.[gym]' ({e})")
        return
    n, steps = bgy.ENVS, min(s.steps, 100)
    v = f.add("gym.vector_env", bgy.vector_rate(n, steps, s.repeats), "env-steps/s",
              f"ToytownVectorEnv: {n} robots in one SimRig batch, {steps}-step episodes, random actions")
    y = f.add("gym.sync_vector_env", bgy.sync_rate(n, steps, s.repeats), "env-steps/s",
              f"gymnasium.vector.SyncVectorEnv over {n} single ToytownEnv, the same episodes")
    f.derived("gym.vector_over_sync", v / y, "x", "gym.vector_env / gym.sync_vector_env")


def record_figures(f: Figures, s: Settings) -> None:
    """Recording (issue 18): bytes per robot-step, the default run's size, and the cost of
    recording a default generation (on and off timed in alternation), each beside the figure
    of the format-1 recorder before it (``bench_record.BEFORE``, measured on commit 86e09b1)."""
    import bench_record as brec

    def bf(key: str) -> dict:  # "before" figures were measured on the default 300-step generation
        return {} if s.steps != Settings().steps else {"before": brec.BEFORE[key]}

    size, robot_steps = brec.generation_bytes(s.steps)
    f.add("record.bytes_per_robot_step", [size / robot_steps], "B",
          f"episodes/gen-0000.mcap of one default generation ({size} B) / its robot-steps",
          **bf("bytes_per_robot_step"))
    cpu: dict = {}
    on, off = brec.alternate_generation_times(s.steps, s.repeats, cpu=cpu)
    a = f.add("record.generation_on", on, "s", "Evolution.step per generation, every episode recorded: blocks of 3 "
              "generations to the last episode on disk, in alternation with off")
    b = f.add("record.generation_off", off, "s", "Evolution.step per generation, record = none, in alternation with on")
    paired = [100.0 * (x / y - 1.0) for x, y in zip(on, off)]
    f.add("record.recording_cost", paired, "%", "median over the alternating pairs of blocks of on / off - 1 "
          "(each pair saw the same load)", **bf("recording_cost"),
          ratio_of_medians=100.0 * (a / b - 1.0))
    c_on, c_off = statistics.median(cpu["on"]), statistics.median(cpu["off"])
    f.add("record.recording_cpu_cost", [100.0 * (c_on / c_off - 1.0)], "%",
          "CPU seconds per generation of this process (evaluation + writer thread) and of the run's writer "
          "process, on / off - 1: the recording's work, whatever the machine's load", **bf("recording_cpu_cost"),
          cpu_ms=round((c_on - c_off) * 1e3, 1), writer_process_cpu_ms=round(statistics.median(cpu["writer"]) * 1e3, 1))
    if s.quick or s.steps != Settings().steps:
        f.skip("record.default_run_mb", "the default run (50 generations of 300 steps) runs only at the default settings")
        return
    total, steps, wall = brec.default_run_bytes()
    f.add("record.default_run_mb", [total / 1e6], "MB",
          f"episodes/ of the default run (rig evolve: 50 generations, every episode; {wall:.1f} s)",
          **bf("default_run_mb"), bytes_per_robot_step=total / steps)


def clutter_figures(f: Figures, s: Settings) -> None:
    """A generation in each task's scene against one in the empty room, timed in turns."""
    import bench_clutter as bc

    worst = 0.0
    for name, r in bc.scene_times(steps=s.steps, repeats=max(1, s.repeats // 2)).items():
        worst = max(worst, f.add(f"clutter.{name}", r["ratio"], "x empty room",
                                 f"Evolution.step in scene {r['scene']} (task {name}) / the empty cylinder's, "
                                 f"taken in turns, recording off", task_s=r["task"], empty_s=r["empty"]))
    f.derived("clutter.worst", worst, "x empty room", "the largest of the clutter ratios")


GROUPS: dict[str, Callable[[Figures, Settings], None]] = {
    "sim": sim_figures, "reference": reference_figures, "generation": generation_figures,
    "executor": executor_figures, "vision": vision_figures, "gantry": gantry_figures,
    "gym": gym_figures,
    "record": record_figures,
    "clutter": clutter_figures,
}
"""Figure groups in the order they run (``reference`` divides by ``sim``'s loop rate)."""

TARGETS = (
    ("sim.loop_1core", ">=", 75_000, "robot-steps/s on one core in the paper's setting", False),
    ("generation.record_off", "<", 1.0, "one default generation well under a second (s)", True),
    ("peer.speedup", ">=", 70, "x neat-python's network alone", False),
    ("reference.speedup", ">=", 60, "x the scalar reference", False),
    ("executor.speedup_2", ">=", 1.7, "process executor, 2 cores over 1, on a default generation", True),
    ("record.bytes_per_robot_step", "<=", 8.0, "bytes per robot-step recorded (issue 18: <= 8)", True),
    ("record.default_run_mb", "<=", 20.0, "MB the default run writes with every episode (issue 18: <= 20)", True),
    ("record.recording_cost", "<=", 5.0, "% a default generation costs more recorded (issue 18: <= 5)", True),
    ("clutter.worst", "<", 2.0, "a generation in any task's scene over one in the empty room", True),
)
"""(figure, op, value, what, judged only on the default 300-step generation)."""


def targets(figures: dict, settings: Settings) -> list[dict]:
    out = []
    for name, op, want, what, default_only in TARGETS:
        if default_only and settings.steps != Settings().steps:
            continue
        if name in figures:
            v = figures[name]["value"]
            out.append({"figure": name, "target": f"{op} {want}", "what": what, "value": v,
                        "met": bool(v >= want if op == ">=" else v <= want if op == "<=" else v < want)})
    return out


# ------------------------------------------------------------------ the document


def git_info(root: Path) -> dict:
    def git(*args: str) -> str | None:
        try:
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": git("rev-parse", "HEAD"), "dirty": None if status is None else bool(status)}


def machine_info() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import numpy

    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
            "numpy": numpy.__version__, "numba": numba.__version__}


def load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def busy_seconds() -> float | None:
    """CPU seconds all processes of the machine have used since boot (Linux), or None."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
        user, nice, system, _idle, _iowait, irq, softirq = (int(x) for x in fields[:7])
        return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError):
        return None


def others_busy(busy0: float | None, own0: float, t0: float) -> float | None:
    """Cores other processes kept busy on average since (busy0, own0, t0) were taken."""
    busy1, wall = busy_seconds(), time.perf_counter() - t0
    if busy0 is None or busy1 is None or wall <= 0:
        return None
    return round(max(0.0, (busy1 - busy0) - (own_seconds() - own0)) / wall, 2)


def own_seconds() -> float:
    """CPU seconds this process and its finished children (the executors' workers) have used."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def run(settings: Settings, only: list[str] | None = None,
        on_figure: Callable[[str, dict], None] | None = None) -> dict:
    """Measure the figure groups ``only`` (all of ``GROUPS`` by default) and return the document."""
    names = list(GROUPS) if not only else only
    unknown = [n for n in names if n not in GROUPS]
    if unknown:
        raise ValueError(f"unknown figure group(s) {', '.join(unknown)} (choose from {', '.join(GROUPS)})")
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    f = Figures(on_figure)
    started, load_before = datetime.datetime.now(datetime.timezone.utc), load()
    busy0, own0, t0 = busy_seconds(), own_seconds(), time.perf_counter()
    for name in GROUPS:                         # in dependency order, whatever order was asked
        if name in names:
            GROUPS[name](f, settings)
    wall, others = time.perf_counter() - t0, others_busy(busy0, own0, t0)
    return {
        "format": FORMAT, "created": started.isoformat(timespec="seconds"),
        "seconds": round(wall, 1), "git": git_info(HERE.parent), "machine": machine_info(),
        "load": {"before": load_before, "after": load(), "others_busy_cores": others},
        "settings": asdict(settings), "groups": names,
        "figures": f.figures, "skipped": f.skipped, "targets": targets(f.figures, settings),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int)
    ap.add_argument("--only", help=f"comma-separated groups of {', '.join(GROUPS)}")
    ap.add_argument("--json")
    a = ap.parse_args()
    doc = run(Settings.make(a.quick, a.repeats), a.only.split(",") if a.only else None,
              lambda name, fig: print(name, fig.get("value", fig.get("skipped")), fig.get("unit", "")))
    if a.json:
        Path(a.json).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
