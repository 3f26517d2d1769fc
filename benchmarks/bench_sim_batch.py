"""Cost of one SimRig step for 1 robot and for 1,000 robots, and 100 between (median of repeats).

    /work/venv/bin/python benchmarks/bench_sim_batch.py [--repeats 7] [--steps 200]

Robots drive random motor signals from random start poses in the paper's room with the
paper's two-receptor eyes (4×4 rays each), noise on. Prints µs per step, µs per
robot-step, and how much cheaper per robot the batch is.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from rig.interface import Optics
from rig.scene import cylinder
from sim import SimRig


def step_cost(robots: int, steps: int, repeats: int) -> float:
    """Median seconds per SimRig.step over ``repeats`` runs of ``steps`` steps."""
    rng = np.random.default_rng(0)
    scene = cylinder()
    r = 0.8 * np.sqrt(rng.uniform(0, 1, robots))
    a = rng.uniform(-math.pi, math.pi, robots)
    poses = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, robots)], axis=1)
    motors = rng.uniform(-1, 1, (steps, robots, 2))
    rig = SimRig(robots)
    times = []
    for rep in range(repeats):
        rig.reset(scene, Optics.paired(math.pi / 2, math.pi / 5), poses, seed=rep)
        t0 = time.perf_counter()
        for m in motors:
            rig.step(m)
        times.append((time.perf_counter() - t0) / steps)
    rig.close()
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    one = step_cost(1, args.steps, args.repeats)
    mid = step_cost(100, args.steps, args.repeats)
    many = step_cost(1000, max(args.steps // 10, 5), args.repeats)
    print(f"1 robot:      {one * 1e6:9.1f} us/step   {one * 1e6:8.2f} us/robot-step")
    print(f"100 robots:   {mid * 1e6:9.1f} us/step   {mid * 1e4:8.2f} us/robot-step")
    print(f"1000 robots:  {many * 1e6:9.1f} us/step   {many * 1e3:8.2f} us/robot-step")
    print(f"1000 robots cost {many / one:.1f}x one robot (vs 1000x unbatched); "
          f"{one * 1000 / many:.0f}x cheaper per robot; {1000 / many:,.0f} robot-steps/s")


if __name__ == "__main__":
    main()
