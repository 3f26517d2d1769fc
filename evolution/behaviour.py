"""Detectors for the behaviours the paper describes (§5), from one episode's record.

Each takes what the experimenter sees — poses (T+1, 3), and for the vision test the
receptor values (T+1, k) and motor signals (T, 2) — and returns a number and a verdict,
with the thresholds named here so the report can state them:

- ``circling``: tight circles — the path stays within ``TIGHT_RADIUS`` of its centroid
  (radius of gyration) while the heading keeps turning (≥ ``MIN_TURNS`` turns).
- ``one_motor_on_one_off``: the share of steps whose wheel rates are one motor at full
  speed and the other stopped (the paper's E2 winner, "one motor full on and one off").
- ``looping``: looping (elliptical) paths — the heading turns at least ``MIN_TURNS``
  times while the path spreads wider than a tight circle.
- ``reversal``: the direction of travel along the robot's axis changes sign, with at
  least ``REVERSE_RUN`` steps of steady travel on each side (Figure 10's "reversing").
- ``vision_motor_correlation``: the largest |Pearson r| between a visual signal (each
  receptor, their mean, their difference) and a wheel's rate. Constant signals (no
  variance) give 0. Whether that is evidence of vision in use is judged against
  ``vision_motor_null``: the same statistic with the motors shifted circularly against
  the eyes, which keeps each signal's own rhythm (a circling robot's eyes and wheels both
  oscillate) but breaks their alignment in time; vision is "used" when |r| exceeds the
  null's 95th percentile. ``USES_VISION`` is only the old fixed threshold, for comparison.
"""

from __future__ import annotations

import math

import numpy as np

from rig.interface import quantise_motors

TIGHT_RADIUS = 0.15     # m: radius of gyration of a tight circle (1.5 body radii)
MIN_TURNS = 2.0         # full turns of the heading over the episode
REVERSE_RUN = 10        # steps of steady travel each side of a reversal
MOVING = 1e-3           # m per step: slower counts as standing still
USES_VISION = 0.3       # the old fixed |r| threshold (no null baseline), kept for comparison
NULL_SHIFTS = 200       # circular shifts in the vision–motor null
NULL_MIN_SHIFT = 10     # steps: the smallest shift (shorter ones keep the alignment)


def turns(poses: np.ndarray) -> float:
    """Net number of turns of the heading (signed sum of wrapped heading changes)."""
    d = np.diff(np.unwrap(poses[:, 2]))
    return float(abs(d.sum()) / (2 * math.pi))


def gyration(poses: np.ndarray, skip: int = 0) -> float:
    """Radius of gyration of the path (m) after ``skip`` steps of transient."""
    p = poses[skip:, :2]
    return float(np.sqrt(((p - p.mean(axis=0)) ** 2).sum(axis=1).mean()))


def circling(poses: np.ndarray) -> tuple[float, bool]:
    """(radius of gyration, tight circling?) over the second half of the episode."""
    half = len(poses) // 2
    g = gyration(poses, half)
    return g, g < TIGHT_RADIUS and turns(poses[half:]) >= MIN_TURNS / 2


def one_motor_on_one_off(motors: np.ndarray) -> float:
    """Share of steps with one wheel at full speed (either way) and the other stopped."""
    r = np.abs(quantise_motors(motors))
    on_off = ((r[:, 0] == 1.0) & (r[:, 1] == 0.0)) | ((r[:, 0] == 0.0) & (r[:, 1] == 1.0))
    return float(on_off.mean()) if len(r) else 0.0


def looping(poses: np.ndarray) -> tuple[float, bool]:
    """(turns, looping wider than a tight circle?)."""
    t = turns(poses)
    return t, t >= MIN_TURNS and gyration(poses) >= TIGHT_RADIUS


def axial_velocity(poses: np.ndarray) -> np.ndarray:
    """Travel per step along the robot's own axis (+ forward, − backward)."""
    d = np.diff(poses[:, :2], axis=0)
    h = poses[:-1, 2]
    return d[:, 0] * np.cos(h) + d[:, 1] * np.sin(h)


def reversals(poses: np.ndarray) -> int:
    """Changes of travel direction with ``REVERSE_RUN`` steady steps on each side."""
    v = axial_velocity(poses)
    s = np.where(v > MOVING, 1, np.where(v < -MOVING, -1, 0))
    runs: list[tuple[int, int]] = []  # (sign, length) of runs of moving steps
    for x in s:
        if x == 0:
            continue
        if runs and runs[-1][0] == x:
            runs[-1] = (x, runs[-1][1] + 1)
        else:
            runs.append((x, 1))
    steady = [r for r in runs if r[1] >= REVERSE_RUN]
    return sum(1 for a, b in zip(steady, steady[1:]) if a[0] != b[0])


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.std() < 1e-12 or b.std() < 1e-12:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def vision_motor_correlation(eyes: np.ndarray, motors: np.ndarray) -> float:
    """Largest |r| between a visual signal at step t and a wheel rate chosen from it."""
    if eyes.shape[1] == 0 or len(motors) < 3:
        return 0.0
    e = eyes[:-1]  # the eyes the motors of step t were computed from
    signals = [e[:, j] for j in range(e.shape[1])] + [e.mean(axis=1)]
    if e.shape[1] >= 2:
        signals.append(e[:, 0] - e[:, 1])
    rates = quantise_motors(motors)
    return max(abs(_corr(s, rates[:, w])) for s in signals for w in range(2))


def vision_motor_null(eyes: list, motors: list, shifts: int = NULL_SHIFTS, seed: int = 0) -> np.ndarray:
    """The null distribution of the mean over trials of ``vision_motor_correlation``: each
    trial's motors rolled by a random shift (≥ ``NULL_MIN_SHIFT`` steps either way) against
    its eyes, ``shifts`` times. Empty when there are no eyes or the trials are too short."""
    if not eyes or eyes[0].shape[1] == 0:
        return np.zeros(0)
    n = min(len(m) for m in motors)
    if n <= 2 * NULL_MIN_SHIFT:
        return np.zeros(0)
    rng = np.random.default_rng(seed)
    ks = rng.integers(NULL_MIN_SHIFT, n - NULL_MIN_SHIFT + 1, size=(shifts, len(eyes)))
    return np.array([np.mean([vision_motor_correlation(e, np.roll(m, int(k), axis=0))
                              for e, m, k in zip(eyes, motors, row)]) for row in ks])
