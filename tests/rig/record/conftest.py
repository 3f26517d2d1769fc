"""Synthetic episodes and a tiny fake Rig for the recording tests (no sim needed)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rig.interface import Observation, Optics, RigBase, RobotParams, as_motor_array, wheel_kinematics
from rig.record.episode import EpisodeMeta, synthetic_episode
from rig.scene import cylinder

NETWORK = {
    "units": [{"index": i, "role": "input", "name": n} for i, n in enumerate(
        ["front_bumper", "back_bumper", "fl_whisker", "fr_whisker", "bl_whisker", "br_whisker", "eye_left", "eye_right"])]
    + [{"index": 8 + i, "role": "output", "name": f"S{i + 1}"} for i in range(4)]
    + [{"index": 12, "role": "hidden", "name": "h0"}],
    "links": [{"src": 6, "dst": 8, "type": "normal"}, {"src": 7, "dst": 10, "type": "normal"},
              {"src": 12, "dst": 9, "type": "veto"}, {"src": 10, "dst": 10, "type": "normal"},
              {"src": 0, "dst": 12, "type": "normal"}],
}


def make_meta(generation: int, individual: int, trial: int, *, blind: bool = False, fitness: float = float("nan")) -> EpisodeMeta:
    return EpisodeMeta(
        episode_id=f"g{generation:04d}-i{individual:03d}-t{trial}", generation=generation, individual=individual,
        trial=trial, seed=1000 * individual + trial, genotype=json.dumps({"format": "toytown.genotype/1", "i": individual}),
        acceptance=0.0 if blind else 1.2, directions=() if blind else (0.4, -0.4), network=NETWORK,
        scene=cylinder().to_dict(), fitness=fitness, trial_score=fitness,
    )


def make_generation(generation: int, population: int, trials: int, steps: int, seed: int = 0, blind: bool = False):
    rng = np.random.default_rng(seed + generation)
    return [
        synthetic_episode(make_meta(generation, i, t, blind=blind, fitness=float(rng.random())), steps, rng)
        for i in range(population) for t in range(trials)
    ]


@pytest.fixture
def generation():
    return make_generation(3, population=5, trials=2, steps=40)


class FakeRig(RigBase):
    """Noise-free differential drive in an open plane; eyes report the heading's cosine."""

    def __init__(self, robots: int) -> None:
        self.robots = robots
        self.closed = 0
        self.params = RobotParams()

    def reset(self, scene, optics, poses, *, seed=None) -> Observation:
        self._p = np.array(poses, dtype=float)
        self._t = 0
        self._k = max(o.count for o in ([optics] if isinstance(optics, Optics) else optics))
        return self._obs()

    def _obs(self) -> Observation:
        eyes = np.cos(self._p[:, 2:3] + np.arange(self._k)) * 0.5 + 0.5
        touch = np.zeros((self.robots, 6))
        touch[:, 0] = self._p[:, 0] > 0.5
        return Observation(eyes, touch, self._t * self.params.control_period)

    def step(self, motors) -> Observation:
        m = as_motor_array(motors, self.robots) * self.params.full_speed
        self._p = wheel_kinematics(self._p, m[:, 0], m[:, 1], self.params.control_period, self.params)
        self._t += 1
        return self._obs()

    def poses(self) -> np.ndarray:
        return self._p.copy()

    def close(self) -> None:
        self.closed += 1


def make_run(root, name: str = "run-e3", *, blind: bool = False, generations: int = 5, population: int = 4,
             trials: int = 2, steps: int = 60, record=(0, 4)):
    """A run directory as the evolution loop leaves it, from synthetic episodes."""
    from rig.record.mcap_io import GenerationWriter

    run = root / name
    (run / "episodes").mkdir(parents=True)
    (run / "config.toml").write_text(
        f'[experiment]\nfitness = "e3"\nblind = {str(blind).lower()}\nseed = 7\npopulation = {population}\n'
        f'generations = {generations}\ntrials = {trials}\nsteps = {steps}\ntask = "cylinder"\n')
    rng = np.random.default_rng(3 if blind else 4)
    fit = ["generation,best,median,worst,mean,best_individual,best_acceptance,best_eccentricity,best_hidden,best_links,wall_time"]
    pop = ["generation,individual,fitness,acceptance,eccentricity,hidden,links"]
    for g in range(generations):
        f = np.sort(rng.random(population) * (1 + g))[::-1]
        fit.append(f"{g},{f[0]},{np.median(f)},{f[-1]},{f.mean()},0,1.2,0.4,1,5,0.5")
        for i in range(population):
            a, b = (0.0, 0.0) if blind else (rng.integers(0, 16) * np.pi / 16 + np.pi / 16, rng.integers(0, 16) * np.pi / 15)
            pop.append(f"{g},{i},{f[i]},{a},{b},1,5")
    (run / "fitness.csv").write_text("\n".join(fit) + "\n")
    (run / "population.csv").write_text("\n".join(pop) + "\n")
    (run / "best.json").write_text("{}")
    for g in record:
        with GenerationWriter(run / "episodes" / f"gen-{g:04d}.mcap", g) as w:
            for ep in make_generation(g, population, trials, steps, blind=blind):
                w.write(ep)
    return run
