"""A scene's objects compiled for the simulation: flat arrays and a uniform grid over the arena.

The paper (§6) names the obstacle to cluttered worlds: ray-traced vision costs in
proportion to the number of objects. Here every still object is entered once into the
cells of a uniform grid its bounding box overlaps, so a ray (``sim.raycast``) visits only
the cells along its path and the few objects listed there, and a robot's broad phase
(``sim.obstacles``) only the cells round it. Cells are sized to hold about one object
each, so the cost per ray stays nearly flat as objects are added. Moving objects are
kept out of the grid in a short list placed at the scene time and tested by brute force.

Solid objects become rows of ``SOLID_COLUMNS`` (a cylinder is a circle footprint; a box
and a wall are oriented rectangles, the wall centred on its segment, as long as the
segment and ``thickness`` wide); marks (floor discs) become rows of ``MARK_COLUMNS``.
An object of height 0, or taller than the room, stands to the ceiling.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from rig.scene import Scene, SceneObject

SOLID_COLUMNS = ("cx", "cy", "radius", "half_width", "half_depth", "cos", "sin", "height",
                 "brightness", "stripe_brightness", "stripes", "mode", "reach")
"""Columns of a solid's row; ``mode`` is CYLINDER, BOX or WALL; ``reach`` its farthest point from (cx, cy)."""
MARK_COLUMNS = ("cx", "cy", "radius", "brightness", "order")
"""Columns of a mark's row; where marks overlap, the one of highest ``order`` (later in the scene) shows."""
CYLINDER, BOX, WALL = 0.0, 1.0, 2.0
MAX_CELLS = 128
"""Cells along the grid's longer side at most."""


@dataclass(frozen=True)
class Grid:
    """A uniform grid of ``nx`` × ``ny`` square cells of side ``cell`` from corner (x0, y0),
    with the solids and the marks of each cell as CSR lists (cell index = ix·ny + iy)."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    solid_start: np.ndarray     # (nx·ny + 1,) int64
    solid_items: np.ndarray     # int64 rows of World.solids
    mark_start: np.ndarray
    mark_items: np.ndarray

    def params(self) -> np.ndarray:
        return np.array([self.x0, self.y0, self.cell, self.nx, self.ny], dtype=float)


def solid_row(o: SceneObject, wall_height: float, x: float | None = None, y: float | None = None) -> np.ndarray:
    """The ``SOLID_COLUMNS`` row of a cylinder, box or wall, its (x, y) optionally moved."""
    dx = (o.x if x is None else x) - o.x
    dy = (o.y if y is None else y) - o.y
    h = wall_height if o.height == 0 or o.height >= wall_height else o.height
    if o.kind == "cylinder":
        cx, cy, r, hw, hd, ang, mode = o.x, o.y, o.radius, 0.0, 0.0, 0.0, CYLINDER
        reach = r
    elif o.kind == "box":
        cx, cy, r, hw, hd, ang, mode = o.x, o.y, 0.0, o.width / 2, o.depth / 2, o.angle, BOX
        reach = math.hypot(hw, hd)
    elif o.kind == "wall":
        cx, cy = (o.x + o.x2) / 2, (o.y + o.y2) / 2
        hw, hd = math.hypot(o.x2 - o.x, o.y2 - o.y) / 2, o.thickness / 2
        r, ang, mode = 0.0, math.atan2(o.y2 - o.y, o.x2 - o.x), WALL
        reach = math.hypot(hw, hd)
    else:
        raise ValueError(f"a {o.kind} is not a solid object")
    return np.array([cx + dx, cy + dy, r, hw, hd, math.cos(ang), math.sin(ang), h, o.brightness,
                     o.stripe_brightness, float(o.stripes), mode, reach])


def mark_row(o: SceneObject, order: int, x: float | None = None, y: float | None = None) -> np.ndarray:
    return np.array([o.x if x is None else x, o.y if y is None else y, o.radius, o.brightness, float(order)])


def solid_bounds(rows: np.ndarray) -> np.ndarray:
    """Axis-aligned bounding boxes (m, 4) x_min, y_min, x_max, y_max of solid rows."""
    rect = rows[:, 11] != CYLINDER
    ex = np.where(rect, np.abs(rows[:, 3] * rows[:, 5]) + np.abs(rows[:, 4] * rows[:, 6]), rows[:, 2])
    ey = np.where(rect, np.abs(rows[:, 3] * rows[:, 6]) + np.abs(rows[:, 4] * rows[:, 5]), rows[:, 2])
    return np.stack([rows[:, 0] - ex, rows[:, 1] - ey, rows[:, 0] + ex, rows[:, 1] + ey], axis=1)


def mark_bounds(rows: np.ndarray) -> np.ndarray:
    r = rows[:, 2]
    return np.stack([rows[:, 0] - r, rows[:, 1] - r, rows[:, 0] + r, rows[:, 1] + r], axis=1)


def _csr(bounds: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Each box entered into every cell it overlaps (clipped to the grid), as CSR arrays."""
    pad = 1e-9
    ix0 = np.clip(np.floor((bounds[:, 0] - pad - x0) / cell), 0, nx - 1).astype(np.int64)
    iy0 = np.clip(np.floor((bounds[:, 1] - pad - y0) / cell), 0, ny - 1).astype(np.int64)
    ix1 = np.clip(np.floor((bounds[:, 2] + pad - x0) / cell), 0, nx - 1).astype(np.int64)
    iy1 = np.clip(np.floor((bounds[:, 3] + pad - y0) / cell), 0, ny - 1).astype(np.int64)
    cells, items = [], []
    for i in range(bounds.shape[0]):            # once per scene, not per step
        gx, gy = np.meshgrid(np.arange(ix0[i], ix1[i] + 1), np.arange(iy0[i], iy1[i] + 1), indexing="ij")
        c = (gx * ny + gy).ravel()
        cells.append(c)
        items.append(np.full(c.size, i, dtype=np.int64))
    if not cells:
        return np.zeros(nx * ny + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    cells_a = np.concatenate(cells)
    items_a = np.concatenate(items)
    order = np.argsort(cells_a, kind="stable")
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    np.add.at(start, cells_a + 1, 1)
    return np.cumsum(start), items_a[order]


class World:
    """A scene's objects as arrays and a grid: what the ray caster and the physics read.

    ``solids`` (m, 13) and ``marks`` (mm, 5) are the still objects, indexed by ``grid``;
    ``at(t)`` gives the moving ones placed at scene time ``t``.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        still_solids, still_marks = [], []
        self._moving: list[tuple[int, SceneObject]] = []          # (order, object)
        for i, o in enumerate(scene.objects):
            if o.moving:
                self._moving.append((i, o))
            elif o.kind == "mark":
                still_marks.append(mark_row(o, i))
            else:
                still_solids.append(solid_row(o, scene.wall_height))
        self.solids = np.array(still_solids, dtype=float).reshape(-1, len(SOLID_COLUMNS))
        self.marks = np.array(still_marks, dtype=float).reshape(-1, len(MARK_COLUMNS))
        self.moving_solid_objects = [o for _, o in self._moving if o.kind != "mark"]
        self.has_solids = self.solids.shape[0] > 0 or bool(self.moving_solid_objects)
        self.grid = self._build_grid()
        self.decals = decal_rows(scene)
        self._t: float | None = None
        self._state: tuple[np.ndarray, np.ndarray] | None = None

    def _build_grid(self) -> Grid:
        a = self.scene.arena
        hx, hy = (a.radius, a.radius) if a.shape == "circle" else (a.width / 2, a.depth / 2)
        pad = 1e-6 * max(hx, hy)
        x0, y0 = -hx - pad, -hy - pad
        w, d = 2 * (hx + pad), 2 * (hy + pad)
        m = max(self.solids.shape[0], self.marks.shape[0], 1)
        cell = max(math.sqrt(w * d / m), max(w, d) / MAX_CELLS)
        cell = min(cell, max(w, d))
        nx, ny = max(1, math.ceil(w / cell)), max(1, math.ceil(d / cell))
        ss, si = _csr(solid_bounds(self.solids), x0, y0, cell, nx, ny)
        ms, mi = _csr(mark_bounds(self.marks), x0, y0, cell, nx, ny)
        return Grid(x0, y0, cell, nx, ny, ss, si, ms, mi)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The moving solids (k, 13) and moving marks (k2, 5) at scene time ``t``."""
        if self._state is not None and self._t == t:
            return self._state
        solids, marks = [], []
        for order, o in self._moving:
            x, y = o.position_at(t)
            if o.kind == "mark":
                marks.append(mark_row(o, order, x, y))
            else:
                solids.append(solid_row(o, self.scene.wall_height, x, y))
        self._state = (np.array(solids, dtype=float).reshape(-1, len(SOLID_COLUMNS)),
                       np.array(marks, dtype=float).reshape(-1, len(MARK_COLUMNS)))
        self._t = t
        return self._state


def decal_rows(scene: Scene) -> np.ndarray:
    """The scene's shapes as ``sim.raycast.DECAL_COLUMNS`` rows (the plane's tangent is
    the facing direction turned a quarter left)."""
    rows = [[sh.x, sh.y, -math.sin(sh.facing), math.cos(sh.facing), sh.z, sh.width / 2, sh.height / 2,
             1.0 if sh.kind == "triangle" else 0.0, sh.brightness] for sh in scene.shapes]
    return np.array(rows, dtype=float).reshape(-1, 9)


_WORLDS: dict[int, tuple[weakref.ref, World]] = {}


def world_for(scene: Scene) -> World:
    """The compiled world of ``scene``, built once per scene object and cached while it lives."""
    key = id(scene)
    hit = _WORLDS.get(key)
    if hit is not None and hit[0]() is scene:
        return hit[1]
    world = World(scene)
    _WORLDS[key] = (weakref.ref(scene, lambda _r, k=key, cache=_WORLDS: cache.pop(k, None)), world)  # safe at exit
    return world
