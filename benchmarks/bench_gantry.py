"""Gantry backend costs: unwarp + receptor sampling of a 640×480 frame, and one controller
step over the mock serial port (median of repeats).

    /work/venv/bin/python benchmarks/bench_gantry.py [--repeats 7] [--frames 200] [--steps 200]

1. A frame of the simulated bench (the cylinder room seen in the conical mirror) is
   unwarped into a 360×90 panorama by ``cv2.remap`` and the paper's two receptors (4×4
   rays each) are sampled from it: ms per frame (target: under 2 ms).
2. ``GantryRig.step`` over ``mockgrbl://`` in simulated time, stepped mode, with and
   without eyes: ms of host time per step (G1, Idle polling, frame, receptors, touch).
   The machine's own travel time is simulated, so this is the software's share only.
"""

from __future__ import annotations

import argparse
import logging
import math
import statistics
import time

import numpy as np

import sim.gantry as sg
from rig.commands.mock_gantry import gantry_rig_factory
from rig.gantry.calibration import calibration_from_table
from rig.gantry.mirror import Retina, Unwarper
from rig.interface import Optics
from rig.scene import cylinder


def unwarp_and_sample(frames: int, repeats: int, size: tuple[int, int]) -> float:
    b = sg.new_bench("bench-unwarp")
    cal = calibration_from_table(sg.bench_calibration_table(b.name))
    frame = sg.SimCamera(b).render(np.array([360.0, 280.0]))
    un = Unwarper(cal.mirror, *size)
    eye = Retina(un, cal.brightness, math.pi / 2, np.array([math.pi / 5, -math.pi / 5]), 4)
    headings = np.random.default_rng(0).uniform(-math.pi, math.pi, frames)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for h in headings:
            eye.brightness(un.unwarp(frame), h)
        times.append((time.perf_counter() - t0) / frames)
    return statistics.median(times)


def controller_step(steps: int, repeats: int, optics: Optics) -> float:
    b = sg.new_bench("bench-step")
    rig = gantry_rig_factory(f"mockgrbl://{b.name}", f"sim://{b.name}")()
    rng = np.random.default_rng(1)
    times = []
    for rep in range(repeats):
        rig.reset(cylinder(), optics, np.array([[0.0, 0.0, rng.uniform(-3, 3)]]), seed=rep)
        motors = rng.uniform(-1, 1, (steps, 1, 2))
        t0 = time.perf_counter()
        for m in motors:
            rig.step(m)
        times.append((time.perf_counter() - t0) / steps)
    rig.close()
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--steps", type=int, default=100)
    a = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)
    for size in ((360, 90), (720, 180)):
        ms = 1e3 * unwarp_and_sample(a.frames, a.repeats, size)
        print(f"unwarp {size[0]}x{size[1]} + 2 receptors x 16 rays, 640x480 frame: {ms:.3f} ms/frame")
    blind = 1e3 * controller_step(a.steps, max(1, a.repeats // 2), Optics.blind())
    sighted = 1e3 * controller_step(a.steps, max(1, a.repeats // 2), Optics.paired(math.pi / 2, math.pi / 5))
    print(f"GantryRig.step over mockgrbl:// (simulated time), blind: {blind:.2f} ms/step")
    print(f"GantryRig.step over mockgrbl:// (simulated time), two eyes, 640x480 frames rendered: {sighted:.2f} ms/step")


if __name__ == "__main__":
    main()
