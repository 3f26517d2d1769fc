"""Plane geometry shared by the Rerun replay and the figures: outlines of a room and its
objects, the rays of the receptor fields out to the wall, where the touch sensors sit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rig.interface import TOUCH_SENSORS, RobotParams, ray_offsets
from rig.scene import Scene, SceneError, cylinder, scene_from_dict


@dataclass(frozen=True)
class Outline:
    """A closed (or, for walls, thick) outline in the floor plane."""

    label: str
    points: np.ndarray          # (n, 2), first point repeated at the end
    brightness: float
    filled: bool = False        # a mark on the floor


def scene_of(d: dict | None) -> Scene:
    """The scene an episode ran in (its meta's dict), the paper's room when it has none."""
    if not d:
        return cylinder()
    try:
        return scene_from_dict(d, "<episode scene>")
    except SceneError:
        return cylinder()


def _circle(x: float, y: float, r: float, n: int = 96) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, n + 1)
    return np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1)


def _rect(x: float, y: float, w: float, d: float, angle: float = 0.0) -> np.ndarray:
    c = np.array([[-w, -d], [w, -d], [w, d], [-w, d], [-w, -d]]) / 2
    ca, sa = math.cos(angle), math.sin(angle)
    return c @ np.array([[ca, sa], [-sa, ca]]) + (x, y)


def outlines(scene: Scene) -> list[Outline]:
    """The arena wall first, then every object."""
    a = scene.arena
    wall = _circle(0, 0, a.radius) if a.shape == "circle" else _rect(0, 0, a.width, a.depth)
    out = [Outline("wall", wall, scene.wall_brightness)]
    for i, o in enumerate(scene.objects):
        label = f"{o.kind} {i}"
        if o.kind in ("cylinder", "mark"):
            out.append(Outline(label, _circle(o.x, o.y, o.radius, 48), o.brightness, o.kind == "mark"))
        elif o.kind == "box":
            out.append(Outline(label, _rect(o.x, o.y, o.width, o.depth, o.angle), o.brightness))
        else:  # wall segment of some thickness
            length = math.hypot(o.x2 - o.x, o.y2 - o.y)
            ang = math.atan2(o.y2 - o.y, o.x2 - o.x)
            out.append(Outline(label, _rect((o.x + o.x2) / 2, (o.y + o.y2) / 2, length, o.thickness, ang), o.brightness))
    return out


def extent(scene: Scene) -> float:
    """Half the side of a square view holding the whole arena."""
    a = scene.arena
    return a.radius if a.shape == "circle" else max(a.width, a.depth) / 2


def ray_ends(scene: Scene, poses: np.ndarray, directions, acceptance: float, grid: int = 4) -> np.ndarray:
    """(T, k, grid, 2) points where each receptor's azimuth rays from the body centre meet the
    arena wall (objects are not traced: this is a picture of the fields, not the vision)."""
    poses = np.asarray(poses, dtype=float)
    d = np.asarray(directions, dtype=float)
    if d.size == 0:
        return np.zeros((poses.shape[0], 0, grid, 2))
    az = poses[:, 2, None, None] + d[None, :, None] + ray_offsets(acceptance, grid)[None, None, :]
    ux, uy = np.cos(az), np.sin(az)
    px, py = poses[:, 0, None, None], poses[:, 1, None, None]
    a = scene.arena
    if a.shape == "circle":
        b = px * ux + py * uy
        c = px**2 + py**2 - a.radius**2
        s = -b + np.sqrt(np.maximum(b * b - c, 0.0))
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            sx = np.where(ux > 0, (a.width / 2 - px) / ux, np.where(ux < 0, (-a.width / 2 - px) / ux, np.inf))
            sy = np.where(uy > 0, (a.depth / 2 - py) / uy, np.where(uy < 0, (-a.depth / 2 - py) / uy, np.inf))
        s = np.minimum(sx, sy)
    s = np.maximum(s, 0.0)
    return np.stack([px + s * ux, py + s * uy], axis=-1)


# Where each touch sensor sits, as (angle off the heading, distance from the centre in radii).
_TOUCH_PLACES = {
    "front_bumper": (0.0, 1.0),
    "back_bumper": (math.pi, 1.0),
    "front_left_whisker": (RobotParams().whisker_angle, 1.3),
    "front_right_whisker": (-RobotParams().whisker_angle, 1.3),
    "back_left_whisker": (math.pi - RobotParams().whisker_angle, 1.3),
    "back_right_whisker": (-math.pi + RobotParams().whisker_angle, 1.3),
}


def touch_positions(poses: np.ndarray, radius: float) -> np.ndarray:
    """(T, 6, 2) positions of the touch sensors in ``TOUCH_SENSORS`` order."""
    poses = np.asarray(poses, dtype=float)
    ang = np.array([_TOUCH_PLACES[n][0] for n in TOUCH_SENSORS])
    dist = np.array([_TOUCH_PLACES[n][1] for n in TOUCH_SENSORS]) * radius
    a = poses[:, 2, None] + ang[None, :]
    return np.stack([poses[:, 0, None] + dist * np.cos(a), poses[:, 1, None] + dist * np.sin(a)], axis=-1)
