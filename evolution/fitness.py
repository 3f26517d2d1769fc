"""The paper's evaluation functions (§4) and worst-of-trials scoring (§5).

One convention throughout: higher is fitter. Each function scores one trial from the
experimenter's view of it — the poses after every step and, for E2, the receptor
values the robot saw — never from anything the robot could not have been scored on.

- ``D(t)``: distance travelled on step t, |p(t) − p(t−1)| of the body centre, or of a
  point ``offset`` m ahead of it on the robot's axis (the axle midpoint, for the
  experiment setting ``distance_point = "axle"``: ``DISTANCE_POINTS``).
- ``B(t)``: mean brightness of the robot's photoreceptors at step t.
- ``G(t) = exp(−d²/c)``: d the distance from the floor's centre; c is set so that
  G(2r/3) = 0.01 (``e3_width``), i.e. G ≈ 0 beyond about two thirds of the radius r.

All sums run over the steps of the trial, t = 1..T (the start pose is not scored).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

G_AT_TWO_THIRDS = 0.01
"""The value of G at d = 2r/3: the paper's "G ≈ 0 for d > ~2r/3"."""


DISTANCE_POINTS = ("centre", "axle")
"""Where D(t) is measured: the body's centre, or the midpoint of the wheel axle."""


def step_distances(poses: np.ndarray, offset: float = 0.0) -> np.ndarray:
    """D(t) for t = 1..T from poses (..., T+1, 3): shape (..., T), of the point ``offset``
    m ahead of the centre along the heading (0 = the centre)."""
    p = poses[..., :2]
    if offset:
        h = poses[..., 2]
        p = p + offset * np.stack([np.cos(h), np.sin(h)], axis=-1)
    d = np.diff(p, axis=-2)
    return np.hypot(d[..., 0], d[..., 1])


def e3_width(radius: float) -> float:
    """The constant c of G = exp(−d²/c) with G(2r/3) = 0.01."""
    return (2.0 * radius / 3.0) ** 2 / math.log(1.0 / G_AT_TWO_THIRDS)


def e3_centre_gaussian(poses: np.ndarray, radius: float, centre=(0.0, 0.0)) -> np.ndarray:
    """G(t) for t = 1..T: a Gaussian of the distance from the floor's centre."""
    p = poses[..., 1:, :2]
    d2 = (p[..., 0] - centre[0]) ** 2 + (p[..., 1] - centre[1]) ** 2
    return np.exp(-d2 / e3_width(radius))


def mean_brightness(eyes: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """B(t) for t = 1..T from receptor values (..., T+1, k); masked receptors left out."""
    e = eyes[..., 1:, :]
    if e.shape[-1] == 0:
        raise ValueError("B(t) needs photoreceptors: E2 cannot score a blind robot")
    if mask is None:
        return e.mean(axis=-1)
    m = np.asarray(mask, dtype=float)[..., None, :]
    return (e * m).sum(axis=-1) / np.maximum(m.sum(axis=-1), 1.0)


def e1_distance(poses: np.ndarray, eyes: np.ndarray, radius: float, offset: float = 0.0, **_) -> np.ndarray:
    """E1 = Σ D(t)."""
    return step_distances(poses, offset).sum(axis=-1)


def e2_distance_brightness(poses: np.ndarray, eyes: np.ndarray, radius: float, mask=None, offset: float = 0.0,
                           **_) -> np.ndarray:
    """E2 = (Σ D(t)) · (Σ B(t))."""
    return step_distances(poses, offset).sum(axis=-1) * mean_brightness(eyes, mask).sum(axis=-1)


def e3_distance_centre(poses: np.ndarray, eyes: np.ndarray, radius: float, centre=(0.0, 0.0), offset: float = 0.0,
                       **_) -> np.ndarray:
    """E3 = (Σ D(t)) · (Σ G(t)); G is always of the body centre's distance from the floor's centre."""
    return step_distances(poses, offset).sum(axis=-1) * e3_centre_gaussian(poses, radius, centre).sum(axis=-1)


FITNESS: dict[str, Callable[..., np.ndarray]] = {
    "e1": e1_distance,
    "e2": e2_distance_brightness,
    "e3": e3_distance_centre,
}
"""Evaluation function by name; each takes poses (..., T+1, 3), eyes (..., T+1, k), radius."""

NEEDS_EYES = {"e2"}


def grouped_worst(scores: np.ndarray, trials: int) -> np.ndarray:
    """The mean over consecutive groups of ``trials`` of each group's worst (``worst_of_trials``);
    scores (individuals, groups × trials). One group is the paper's worst of trials."""
    s = np.asarray(scores, dtype=float)
    n, m = s.shape
    if m % trials:
        raise ValueError(f"{m} trial scores do not make groups of {trials}")
    return worst_of_trials(s.reshape(n, m // trials, trials)).mean(axis=-1)


def worst_of_trials(scores: np.ndarray) -> np.ndarray:
    """An individual's fitness: the worst of its trials (§5); scores (individuals, trials).

    NaN (a trial that failed) counts as the worst possible score.
    """
    s = np.asarray(scores, dtype=float)
    return np.where(np.isnan(s).any(axis=-1), -np.inf, np.nanmin(np.where(np.isnan(s), np.inf, s), axis=-1))
