"""The six touch sensors: two bumpers and four whiskers (paper §3.2.2; order ``TOUCH_SENSORS``).

- Bumpers are contact sensors round the body's front and back halves. A bumper reads
  1 in a step in which the body struck a wall, or ends within ``contact_gap`` of one,
  at a contact point whose bearing from the heading is within ±90° (front) or beyond
  (back). A strike is judged with the heading the robot had when it struck.
- Whiskers stick out at ±``whisker_angle`` off the forward axis (front-left +, front-right
  −) and off the backward axis (back-left π − angle, back-right −(π − angle)). One reads
  1 when its tip, ``radius + whisker_reach`` from the centre, lies outside the room, so
  a whisker feels a wall within its reach before the body touches it.

Values are floats, 0 or 1. ``touch_compiled`` is ``touch_sensors`` for the room's walls as
a numba kernel (SimRig's compiled step); it agrees with it bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rig.scene import Arena
from sim.collision import CIRCLE, Impact, walls
from sim.physics import SimParams, _wrap, wrap


def whisker_bearings(params: SimParams) -> np.ndarray:
    """Bearings (rad, from the heading) of the four whiskers in ``TOUCH_SENSORS`` order."""
    a = params.robot.whisker_angle
    return np.array([a, -a, math.pi - a, -(math.pi - a)])


def touch_sensors(arena: Arena, poses: np.ndarray, params: SimParams, impact: Impact | None = None) -> np.ndarray:
    """The (n, 6) touch readings of robots at the final ``poses`` of a step."""
    rp = params.robot
    x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
    out = np.zeros((poses.shape[0], 6))

    clear, nx, ny = walls(arena, x, y)                            # (walls, n)
    touching = clear <= rp.radius + params.contact_gap
    ahead = np.abs(wrap(np.arctan2(ny, nx) - th)) <= math.pi / 2
    front = np.any(touching & ahead, axis=0)
    back = np.any(touching & ~ahead, axis=0)
    if impact is not None:
        hit = impact.hit
        struck_ahead = np.abs(wrap(impact.normal - impact.heading)) <= math.pi / 2
        front |= hit & struck_ahead
        back |= hit & ~struck_ahead
    out[:, 0] = front
    out[:, 1] = back

    reach = rp.radius + rp.whisker_reach
    b = th[None, :] + whisker_bearings(params)[:, None]          # (4, n)
    tip_clear, _, _ = walls(arena, x + reach * np.cos(b), y + reach * np.sin(b))
    out[:, 2:] = (tip_clear.min(axis=0) < 0).T
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _tip_outside(shape, c, x, y):
    """Whether a whisker tip at (x, y) lies outside the room (its least clearance < 0)."""
    if shape == CIRCLE:
        return c[0] - math.hypot(x, y) < 0.0
    hw = c[0]
    hd = c[1]
    return min(min(min(hw - x, hd - y), x + hw), y + hd) < 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def touch_compiled(shape, c, poses, angle, rect_angle, kind, normal_angle, heading, out):
    """``touch_sensors`` at the final ``poses`` into ``out`` (n, 6). ``angle`` (n,) is the
    arctan2 of the circle wall's outward normal at each pose; a rectangle's four walls
    have the fixed angles ``rect_angle``. ``kind``,
    ``normal_angle`` and ``heading`` are the step's Impact."""
    half_pi = math.pi / 2
    touching_at = c[9]
    reach = c[10]
    wa = c[11]
    for r in range(poses.shape[0]):
        x = poses[r, 0]
        y = poses[r, 1]
        th = poses[r, 2]
        front = False
        back = False
        if shape == CIRCLE:
            if c[0] - math.hypot(x, y) <= touching_at:
                if abs(_wrap(angle[r] - th)) <= half_pi:
                    front = True
                else:
                    back = True
        else:
            hw = c[0]
            hd = c[1]
            for w in range(4):
                if w == 0:
                    clear = hw - x
                elif w == 1:
                    clear = hd - y
                elif w == 2:
                    clear = x + hw
                else:
                    clear = y + hd
                if clear <= touching_at:
                    if abs(_wrap(rect_angle[w] - th)) <= half_pi:
                        front = True
                    else:
                        back = True
        if kind[r] != 0:
            if abs(_wrap(normal_angle[r] - heading[r])) <= half_pi:
                front = True
            else:
                back = True
        out[r, 0] = 1.0 if front else 0.0
        out[r, 1] = 1.0 if back else 0.0
        for q in range(4):
            if q == 0:
                b = th + wa
            elif q == 1:
                b = th + -wa
            elif q == 2:
                b = th + (math.pi - wa)
            else:
                b = th + -(math.pi - wa)
            out[r, 2 + q] = 1.0 if _tip_outside(shape, c, x + reach * math.cos(b), y + reach * math.sin(b)) else 0.0
