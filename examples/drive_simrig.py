"""Drive the simulated robot with a controller of your own: a Braitenberg vehicle on SimRig.

    python examples/drive_simrig.py [--robots 16] [--steps 300] [--quick]

Every robot turns towards its brighter eye (away from the dark wall) and backs off when
a bumper touches; all robots are stepped at once in one batch. The script prints how far
they went and their E3 score, the paper's fitness, computed from the experimenter's view
(``rig.poses()``), never from the robots' own sensors.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from evolution.fitness import e3_distance_centre
from rig.interface import Optics
from rig.scene import load_scene
from sim import SimRig


def braitenberg(eyes: np.ndarray, touch: np.ndarray) -> np.ndarray:
    """Motor signals (n, 2) in [-1, 1] from each robot's two eyes (left, right) and touch."""
    left_eye, right_eye = eyes[:, 0], eyes[:, 1]
    turn = np.clip(4.0 * (left_eye - right_eye), -1, 1)     # brighter on the left: turn left
    motors = np.stack([1.0 - np.maximum(turn, 0), 1.0 + np.minimum(turn, 0)], axis=1)
    bumped = touch[:, 0] > 0                                  # front bumper: reverse, turning
    motors[bumped] = [-1.0, -0.5]
    return motors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="4 robots, 40 steps")
    a = ap.parse_args()
    robots, steps = (4, 40) if a.quick else (a.robots, a.steps)

    scene = load_scene("cylinder")                           # the paper's room: radius 1 m, black wall
    optics = Optics.paired(math.pi / 2, math.pi / 5)         # α = 1.571, β = 0.628 (paper Figure 3)
    rng = np.random.default_rng(a.seed)
    r = 0.7 * np.sqrt(rng.random(robots))
    phi = rng.uniform(-math.pi, math.pi, robots)
    starts = np.stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(-math.pi, math.pi, robots)], axis=1)

    with SimRig(robots) as rig:
        obs = rig.reset(scene, optics, starts, seed=a.seed)
        path = [rig.poses()]
        for _ in range(steps):
            obs = rig.step(braitenberg(obs.eyes, obs.touch))
            path.append(rig.poses())
    poses = np.stack(path, axis=1)                            # (robots, steps + 1, 3)
    travelled = np.hypot(*np.diff(poses[..., :2], axis=1).transpose(2, 0, 1)).sum(axis=1)
    e3 = e3_distance_centre(poses, None, scene.arena.inscribed())
    print(f"{robots} robots, {steps} steps ({steps * rig.params.robot.control_period:.0f} s): "
          f"distance {travelled.mean():.2f} m on average, E3 {e3.mean():.1f} (worst {e3.min():.1f})")


if __name__ == "__main__":
    main()
