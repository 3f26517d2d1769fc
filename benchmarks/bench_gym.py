"""Env-steps per second of the Gymnasium environments: ``ToytownVectorEnv`` (N robots in one
``SimRig`` batch) against ``gymnasium.vector.SyncVectorEnv`` over N single ``ToytownEnv``.

    /work/venv/bin/python benchmarks/bench_gym.py [--envs 160] [--steps 100] [--repeats 5]

Both run the paper's cylinder under E3 with the paper's two eyes, noise on, random actions
(drawn before the clock starts), episodes of ``steps`` steps; one env-step is one robot's
step. The clock covers ``steps`` calls of ``step`` after a reset (the reset is not timed).
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from evolution.env import make_env, make_vector_env

ENVS = 160
"""Robots at once: one default generation's batch (40 individuals x 4 trials)."""


def _rate(env, n: int, steps: int) -> float:
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    return n * steps / (time.perf_counter() - t0)


def vector_rate(n: int, steps: int, repeats: int) -> list[float]:
    """Env-steps/s of ``ToytownVectorEnv`` with ``n`` robots, one figure per repeat."""
    env = make_vector_env(n, steps=steps)
    try:
        _rate(env, n, 2)  # the kernels compiled or loaded before timing
        return [_rate(env, n, steps) for _ in range(repeats)]
    finally:
        env.close()


def sync_rate(n: int, steps: int, repeats: int) -> list[float]:
    """Env-steps/s of ``SyncVectorEnv`` over ``n`` single envs, one figure per repeat."""
    env = gym.vector.SyncVectorEnv([lambda: make_env(steps=steps) for _ in range(n)])
    try:
        _rate(env, n, 2)
        return [_rate(env, n, steps) for _ in range(repeats)]
    finally:
        env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=ENVS)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    v = statistics.median(vector_rate(a.envs, a.steps, a.repeats))
    s = statistics.median(sync_rate(a.envs, a.steps, a.repeats))
    print(f"{a.envs} envs: ToytownVectorEnv {v:,.0f} env-steps/s, SyncVectorEnv {s:,.0f} env-steps/s, {v / s:.1f}x")


if __name__ == "__main__":
    main()
