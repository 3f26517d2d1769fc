"""The experimenter's geometry of a scene, for scoring tasks from poses (never sensors).

Signed 2-D clearances of points from the scene's solid objects and walls, and where
moving objects are at a time. Vectorised over points; each object is one footprint: a
cylinder a disc, a box an oriented rectangle, a wall a segment of its thickness. Marks
are floor paint and have no clearance.
"""

from __future__ import annotations

import math

import numpy as np

from rig.interface import ToytownError
from rig.scene import Scene, SceneObject


class StartPoseError(ToytownError, ValueError):
    """A scene where no robot of the given radius can start (refused before a run begins)."""


def arena_clearance(scene: Scene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance of points from the arena's walls (negative outside)."""
    a = scene.arena
    if a.shape == "circle":
        return a.radius - np.hypot(x, y)
    return np.minimum(a.width / 2 - np.abs(x), a.depth / 2 - np.abs(y))


def object_clearance(o: SceneObject, x: np.ndarray, y: np.ndarray, centre: tuple[float, float] | None = None) -> np.ndarray:
    """Signed distance of points from one object's footprint (negative inside)."""
    cx, cy = centre if centre is not None else (o.x, o.y)
    if o.kind in ("cylinder", "mark"):
        return np.hypot(x - cx, y - cy) - o.radius
    if o.kind == "box":
        c, s = math.cos(o.angle), math.sin(o.angle)
        hw, hd = o.width / 2, o.depth / 2
    else:  # wall: a rectangle along its segment, thickness wide
        dx, dy = o.x2 - o.x, o.y2 - o.y
        length = math.hypot(dx, dy)
        c, s = dx / length, dy / length
        hw, hd = length / 2, o.thickness / 2
        cx, cy = cx + dx / 2, cy + dy / 2
    u = (x - cx) * c + (y - cy) * s
    v = -(x - cx) * s + (y - cy) * c
    qx, qy = np.abs(u) - hw, np.abs(v) - hd
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return outside + np.minimum(np.maximum(qx, qy), 0.0)


def positions(o: SceneObject, times: np.ndarray) -> np.ndarray:
    """(len(times), 2) positions of an object (moving or not) at scene times."""
    return np.array([o.position_at(float(t)) for t in np.asarray(times).reshape(-1)]).reshape(-1, 2)


def solid_clearance(scene: Scene, x: np.ndarray, y: np.ndarray, times: np.ndarray | None = None) -> np.ndarray:
    """Clearance of points from the nearest wall or solid object (objects at ``times``).

    ``x``, ``y`` shaped (..., T) with ``times`` (T,) when objects move.
    """
    clear = arena_clearance(scene, x, y)
    for o in scene.objects:
        if o.kind == "mark":
            continue
        if o.moving and times is not None:
            p = positions(o, times)
            offset = p - np.array([o.x, o.y])
            d = object_clearance(o, x - offset[:, 0], y - offset[:, 1])
        else:
            d = object_clearance(o, x, y)
        clear = np.minimum(clear, d)
    return clear


def random_free_pose(rng: np.random.Generator, scene: Scene, radius: float, region=None, margin: float = 0.02,
                     tries: int = 1000) -> np.ndarray:
    """A pose whose body of ``radius`` stands clear of walls and objects at time 0.

    ``region`` (x0, y0, x1, y1) narrows where the centre may be; the heading is uniform.
    """
    a = scene.arena
    if region is None:
        h = a.radius if a.shape == "circle" else a.width / 2
        k = a.radius if a.shape == "circle" else a.depth / 2
        region = (-h, -k, h, k)
    x0, y0, x1, y1 = region
    for _ in range(tries):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if solid_clearance(scene, np.array([x]), np.array([y]))[0] >= radius + margin:
            return np.array([x, y, rng.uniform(-math.pi, math.pi)])
    raise StartPoseError(f"scene {scene.name}: no free start pose for a robot of radius {radius} in region {region}")


def check_start_room(scene: Scene, radius: float, margin: float = 0.02) -> None:
    """Refuse, in one line, a scene in which a robot of ``radius`` has nowhere to start:
    an arena narrower than the body, or a floor so full that the sampler finds no free spot."""
    a = scene.arena
    if a.inscribed() < radius + margin:
        size = f"radius {a.radius:g} m" if a.shape == "circle" else f"{a.width:g} m x {a.depth:g} m"
        raise StartPoseError(f"scene {scene.name}: the arena ({a.shape}, {size}) has no room for a robot of "
                             f"radius {radius:g} m (it needs at least {2 * (radius + margin):g} m across)")
    if any(o.kind != "mark" for o in scene.objects):
        random_free_pose(np.random.default_rng(0), scene, radius, margin=margin)
