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
