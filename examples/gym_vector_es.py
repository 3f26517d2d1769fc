"""A Gymnasium loop: an evolution strategy over linear policies, a whole population per batch.

    python examples/gym_vector_es.py [--population 32] [--iterations 10] [--steps 300] [--quick]

``gymnasium.make_vec("toytown/Cylinder-v0", num_envs=N)`` builds ``ToytownVectorEnv``:
N robots in one ``SimRig`` batch. Each robot runs its own policy (motors = tanh(W·obs + b)),
so one episode of the vector env scores the whole population; each episode's return is its
E3 fitness. A simple cross-entropy method keeps the best quarter and resamples round it;
the same loop fits any ask/tell optimiser (evosax, EvoTorch, CMA-ES).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import evolution.env  # noqa: F401  registers the toytown/... ids


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=32)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="population 8, 2 iterations of 30-step episodes")
    a = ap.parse_args()
    pop, iters, steps = (8, 2, 30) if a.quick else (a.population, a.iterations, a.steps)

    env = gym.make_vec("toytown/Cylinder-v0", num_envs=pop, steps=steps)     # E3, sighted
    dim = env.single_observation_space.shape[0]
    rng = np.random.default_rng(a.seed)
    mean, std = np.zeros((2, dim + 1)), np.ones((2, dim + 1))
    for it in range(iters):
        w = mean + std * rng.standard_normal((pop, 2, dim + 1))                 # ask
        obs, _ = env.reset(seed=a.seed + 1000 * it)
        returns = np.zeros(pop)
        for _ in range(steps):
            motors = np.tanh(np.einsum("nij,nj->ni", w[:, :, :dim], obs) + w[:, :, dim])
            obs, reward, _, truncated, info = env.step(motors.astype(np.float32))
            returns += reward
        elite = w[np.argsort(returns)[-max(2, pop // 4):]]                      # tell
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.05
        print(f"iteration {it}: best return {returns.max():8.3f}  median {np.median(returns):8.3f}  "
              f"(return = E3 fitness: {np.allclose(returns, info['fitness'])})")
    env.close()


if __name__ == "__main__":
    main()
