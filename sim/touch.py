"""The six touch sensors: two bumpers and four whiskers (paper §3.2.2; order ``TOUCH_SENSORS``).

- Bumpers are contact sensors round the body's front and back halves. A bumper reads
  1 in a step in which the body struck a wall, or ends within ``contact_gap`` of one,
  at a contact point whose bearing from the heading is within ±90° (front) or beyond
  (back). A strike is judged with the heading the robot had when it struck.
- Whiskers stick out at ±``whisker_angle`` off the forward axis (front-left +, front-right
  −) and off the backward axis (back-left π − angle, back-right −(π − angle)). One reads
  1 when its tip, ``radius + whisker_reach`` from the centre, lies outside the room, so
  a whisker feels a wall within its reach before the body touches it.

Values are floats, 0 or 1.
"""

from __future__ import annotations

import math

import numpy as np

from rig.scene import Arena
from sim.collision import Impact, walls
from sim.physics import SimParams, wrap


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
