"""Cost of the robots' vision per robot-step among 0, 10, 100 and 1,000 objects (median of repeats).

    /work/venv/bin/python benchmarks/bench_vision_objects.py [--repeats 9] [--steps 20] [--robots 160]

The paper (§6) found ray-traced vision costs in proportion to the number of objects.
Here: the paper's optics (two receptors, 4×4 rays each) on 160 robots at random free
poses in the paper's room holding random small cylinders and boxes (2–4 cm across, a
third of them shorter than the eyes); ``receptor_values`` with noise on, as SimRig
calls it each step. Prints µs per robot-step and the ratio of 1,000 objects to 10.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from rig.interface import Optics, RobotParams, stack_optics
from rig.scene import Scene, SceneObject, cylinder
from sim.vision import receptor_values
from sim.world import world_for

COUNTS = (0, 10, 100, 1000)


def random_objects(n: int, rng: np.random.Generator, radius: float = 0.95) -> tuple[SceneObject, ...]:
    """``n`` small cylinders and boxes scattered uniformly over a disc of ``radius``."""
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(-math.pi, math.pi, n)
    objs = []
    for i in range(n):
        x, y = float(r[i] * math.cos(a[i])), float(r[i] * math.sin(a[i]))
        height = float(rng.choice([0.0, 0.3, 0.1]))
        bright = float(rng.uniform(0, 0.8))
        if i % 2:
            objs.append(SceneObject("cylinder", x, y, radius=float(rng.uniform(0.01, 0.02)), height=height, brightness=bright))
        else:
            objs.append(SceneObject("box", x, y, width=float(rng.uniform(0.02, 0.04)), depth=float(rng.uniform(0.02, 0.04)),
                                    angle=float(rng.uniform(-3, 3)), height=height, brightness=bright))
    return tuple(objs)


def scene_with(n: int, seed: int = 0) -> Scene:
    room = cylinder()
    return Scene(f"clutter-{n}", room.arena, room.wall_height, room.wall_brightness, room.floor_brightness,
                 room.ceiling_brightness, objects=random_objects(n, np.random.default_rng(seed)))


def free_poses(scene: Scene, robots: int, rng: np.random.Generator, gap: float = 0.03) -> np.ndarray:
    """Random eye positions at least ``gap`` from every object's footprint centre reach."""
    w = world_for(scene)
    out = np.zeros((0, 3))
    while len(out) < robots:
        r = 0.85 * np.sqrt(rng.uniform(0, 1, robots))
        a = rng.uniform(-math.pi, math.pi, robots)
        p = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, robots)], axis=1)
        if w.solids.shape[0]:
            d = np.hypot(p[:, None, 0] - w.solids[None, :, 0], p[:, None, 1] - w.solids[None, :, 1]) - w.solids[None, :, 12]
            p = p[d.min(axis=1) > gap]
        out = np.concatenate([out, p])
    return out[:robots]


def vision_cost(n_objects: int, robots: int, steps: int, repeats: int) -> float:
    """Median seconds per robot-step of ``receptor_values`` over ``repeats`` runs."""
    rng = np.random.default_rng(1)
    scene = scene_with(n_objects)
    rp = RobotParams()
    acc, dirs, mask = stack_optics(Optics.paired(math.pi / 2, math.pi / 5), robots)
    pose_sets = [free_poses(scene, robots, rng) for _ in range(steps)]
    receptor_values(scene, pose_sets[0], acc, dirs, mask, 4, rp.eye_height, rp.receptor_noise,
                    rp.brightness_levels, rng)                     # compile and build the grid outside the timing
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for p in pose_sets:
            receptor_values(scene, p, acc, dirs, mask, 4, rp.eye_height, rp.receptor_noise, rp.brightness_levels, rng)
        times.append((time.perf_counter() - t0) / (steps * robots))
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--robots", type=int, default=160)
    args = ap.parse_args()
    cost = {n: vision_cost(n, args.robots, args.steps, args.repeats) for n in COUNTS}
    print(f"vision, {args.robots} robots x 2 receptors x 16 rays, median of {args.repeats}")
    for n in COUNTS:
        print(f"{n:5d} objects: {cost[n] * 1e6:8.2f} us/robot-step")
    print(f"1000 objects / 10 objects: {cost[1000] / cost[10]:.2f}x")


if __name__ == "__main__":
    main()
