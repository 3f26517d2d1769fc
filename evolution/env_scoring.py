"""Per-step rewards whose sum is a trial's fitness: the paper's E1/E2/E3 or a task's score.

The Gymnasium environments (``evolution.env``) pay a reward every step so that an
episode's return equals the score the evolution loop gives the same trial
(``evolution.episode.run_batch``), to rounding:

- E1 = Σ D(t): the reward of step t is D(t).
- E2 = Σ D · Σ B and E3 = Σ D · Σ G: the reward of step t is the growth of the product,
  S_D(t)·S_X(t) − S_D(t−1)·S_X(t−1), with S the running sums; the rewards telescope.
- a task: the reward of step t is score(poses up to t) − score(poses up to t − 1),
  with the score of the start alone taken as 0; also telescoping. A task's score is
  recomputed over the whole prefix each step (its cost grows with the episode).

``final`` is the score as ``run_batch`` computes it from the whole trial (exact).
"""

from __future__ import annotations

import numpy as np

from evolution.fitness import FITNESS, NEEDS_EYES, e3_width
from rig.scene import Scene

class EpisodeScorer:
    """Scores ``n`` trials step by step; ``fitness`` is "e1".."e3", or pass a ``task``."""

    def __init__(self, n: int, scene: Scene, mask: np.ndarray, *, fitness: str = "e3", task=None) -> None:
        if task is None and fitness not in FITNESS:
            raise ValueError(f"unknown fitness {fitness!r} (choose from {', '.join(FITNESS)} or give a task)")
        if task is None and fitness in NEEDS_EYES and not mask.any():
            raise ValueError("E2 scores the photoreceptors' brightness: it cannot score a blind robot")
        self.n, self.scene, self.mask, self.fitness, self.task = n, scene, np.asarray(mask, bool), fitness, task
        self.radius = scene.arena.inscribed()
        self.c = e3_width(self.radius)

    def reset(self, poses: np.ndarray, eyes: np.ndarray) -> None:
        """Begin the trials at the start poses (n, 3) and first receptor values (n, k)."""
        self.poses = [np.array(poses, dtype=float)]
        self.eyes = [np.array(eyes, dtype=float)]
        self.sum_d = np.zeros(self.n)
        self.sum_x = np.zeros(self.n)
        self.score = np.zeros(self.n)

    def step(self, poses: np.ndarray, eyes: np.ndarray) -> np.ndarray:
        """Add one step's poses and receptor values; returns the step's rewards (n,)."""
        p = np.array(poses, dtype=float)
        prev = self.poses[-1]
        self.poses.append(p)
        self.eyes.append(np.array(eyes, dtype=float))
        if self.task is not None:
            new = np.asarray(self.task.score(self.history_poses(), self.history_eyes(), self.scene, self.mask), float)
        else:
            d = np.hypot(p[:, 0] - prev[:, 0], p[:, 1] - prev[:, 1])
            self.sum_d = self.sum_d + d
            if self.fitness == "e1":
                new = self.sum_d
            else:
                if self.fitness == "e2":
                    m = self.mask.astype(float)   # B(t) as evolution.fitness.mean_brightness takes it
                    x = (self.eyes[-1] * m).sum(axis=-1) / np.maximum(m.sum(axis=-1), 1.0)
                else:
                    x = np.exp(-(p[:, 0] ** 2 + p[:, 1] ** 2) / self.c)
                self.sum_x = self.sum_x + x
                new = self.sum_d * self.sum_x
        reward, self.score = new - self.score, new
        return reward

    def history_poses(self) -> np.ndarray:
        return np.stack(self.poses, axis=1)

    def history_eyes(self) -> np.ndarray:
        return np.stack(self.eyes, axis=1)

    def final(self) -> np.ndarray:
        """The trials' scores as the evolution loop computes them from the whole trials."""
        poses, eyes = self.history_poses(), self.history_eyes()
        if self.task is not None:
            return np.asarray(self.task.score(poses, eyes, self.scene, self.mask), dtype=float)
        return np.asarray(FITNESS[self.fitness](poses, eyes, self.radius, mask=self.mask), dtype=float)
