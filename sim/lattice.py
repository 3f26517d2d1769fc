"""The lattice a simulated robot's pose lives on (``SimParams.pose_grid``).

With the grid on (and noise on), every pose the sim reaches is a lattice point: x and y
are whole multiples of ``POSITION_QUANTUM`` (2^-16 m, about 15 µm) and the heading a whole
multiple of ``HEADING_QUANTUM`` (2π / 2^14 rad, about 0.022°) in [-π, π). The real
rig's poses are stepper positions, whole steps of 12.5 µm (80 steps/mm); the sim's are now
of the same kind, and a heading quantum turns a full-speed step by half a position quantum. The quanta are far below the noise that moves a robot (the wheels' 5 % of a 10–20 mm
step, about 0.5–1 mm, and the heading's 0.01 rad a step): rounding adds a variance of
Q²/12 per step, below 1e-3 of the wheel noise's and of the heading noise's. What it buys is the record: a pose on the
lattice is a small whole number of quanta, so an episode's poses are stored exactly in a
few bits a step (``rig.record.codec``), where a float64 pose carries about 43 bits of
noise per coordinate per step.

Rounding never pushes a body into a wall or an object: a snapped body that would sit
deeper in either than the unsnapped one goes to the nearest corner of its lattice cell
that does not, and keeps its unsnapped position in the rare squeeze where no corner is
clear (the record stays exact there too, at a few bytes more).

With noise off (``SimRig(noise=False)``, for tests) there is no lattice, as there is no
receptor quantisation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rig.interface import HEADING_QUANTUM, POSITION_QUANTUM
from rig.scene import Arena
from sim.collision import CIRCLE, body_clearance

HEADING_STEPS = round(2 * math.pi / HEADING_QUANTUM)
"""Headings on the lattice are whole multiples of ``HEADING_QUANTUM`` in [-π, π): 2^14 of them."""


def heading_on_grid(h: np.ndarray) -> np.ndarray:
    """Headings rounded to the lattice, in [-π, π) (π itself is -π)."""
    k = np.rint(np.asarray(h, dtype=float) / HEADING_QUANTUM)
    half = HEADING_STEPS // 2
    k = np.where(k >= half, k - HEADING_STEPS, k)
    k = np.where(k < -half, k + HEADING_STEPS, k)
    return k * HEADING_QUANTUM


def _intrusion(arena: Arena, radius: float, obstacles, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """How deep (m; <= 0 clear) each body at (x, y) is in a wall or an object."""
    p = np.stack([x, y, np.zeros_like(x)], axis=1)
    deep = -body_clearance(arena, p, radius)
    if obstacles is not None:
        near = np.flatnonzero(obstacles.near(x, y, radius + 2 * POSITION_QUANTUM))
        if near.size:
            depth = obstacles.deepest_many(x[near], y[near])[0]
            deep[near] = np.maximum(deep[near], depth)
    return deep


def snap(poses: np.ndarray, arena: Arena, radius: float, obstacles=None) -> np.ndarray:
    """``poses`` (n, 3) on the lattice (a new array), no body deeper in a wall or an object
    than before (module docstring)."""
    q = POSITION_QUANTUM
    out = np.empty_like(poses)
    out[:, :2] = np.rint(poses[:, :2] / q) * q
    out[:, 2] = heading_on_grid(poses[:, 2])
    allowed = np.maximum(_intrusion(arena, radius, obstacles, poses[:, 0], poses[:, 1]), 0.0)
    worse = np.flatnonzero(_intrusion(arena, radius, obstacles, out[:, 0], out[:, 1]) > allowed)
    if worse.size:
        lo = np.floor(poses[worse, :2] / q) * q
        hi = np.ceil(poses[worse, :2] / q) * q
        corners = [(a[:, 0], b[:, 1]) for a in (lo, hi) for b in (lo, hi)]
        depth = np.stack([_intrusion(arena, radius, obstacles, cx, cy) for cx, cy in corners])    # (4, m)
        gap = np.stack([(cx - poses[worse, 0]) ** 2 + (cy - poses[worse, 1]) ** 2 for cx, cy in corners])
        ok = depth <= allowed[worse][None, :]
        pick = np.argmin(np.where(ok, gap, np.inf), axis=0)                 # the nearest clear corner
        for j, i in enumerate(worse):
            if ok[pick[j], j]:
                out[i, 0], out[i, 1] = corners[pick[j]][0][j], corners[pick[j]][1][j]
            else:                                                            # squeezed: stay off the lattice
                out[i, :2] = poses[i, :2]
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _wall_depth(shape, c, x, y, radius):
    if shape == CIRCLE:
        return radius - (c[0] - math.hypot(x, y))
    return radius - min(min(min(c[0] - x, c[1] - y), x + c[0]), y + c[1])


@njit(cache=True, nogil=True, error_model="numpy")
def snap_walls_compiled(shape, c, poses, radius, out):
    """``snap`` for a room without objects (walls only), into ``out``: the compiled step's,
    bit for bit the same (``shape`` and ``c`` from ``sim.collision.arena_constants``)."""
    q = POSITION_QUANTUM
    hq = HEADING_QUANTUM
    half = HEADING_STEPS // 2
    for r in range(poses.shape[0]):
        x = poses[r, 0]
        y = poses[r, 1]
        k = np.rint(poses[r, 2] / hq)
        if k >= half:
            k -= HEADING_STEPS
        if k < -half:
            k += HEADING_STEPS
        out[r, 2] = k * hq
        sx = np.rint(x / q) * q
        sy = np.rint(y / q) * q
        allowed = max(_wall_depth(shape, c, x, y, radius), 0.0)
        if _wall_depth(shape, c, sx, sy, radius) > allowed:
            lx, hx = np.floor(x / q) * q, np.ceil(x / q) * q
            ly, hy = np.floor(y / q) * q, np.ceil(y / q) * q
            best = np.inf
            sx, sy = x, y                                  # squeezed: stay off the lattice
            for j in range(4):
                cx = lx if j < 2 else hx
                cy = ly if j % 2 == 0 else hy
                if _wall_depth(shape, c, cx, cy, radius) <= allowed:
                    gap = (cx - x) ** 2 + (cy - y) ** 2
                    if gap < best:
                        best, sx, sy = gap, cx, cy
        out[r, 0] = sx
        out[r, 1] = sy
