"""The floor plan of a scene's solid objects, for the gantry's virtual body and touch.

The gantry's robot body is virtual: the real objects on the toytown table never touch the
mirror, so the rig must know where they stand to stop the body and to feel them. Each
solid object is one footprint on the floor, as the sim has it (``sim.world``): a
cylinder a disc; a box an oriented rectangle (``width`` along its ``angle``, ``depth``
across); a wall a thick segment, the rectangle centred on its segment, as long as the
segment and ``thickness`` wide (square ends). Marks are floor paint: no footprint.
A moving object's footprint is placed at ``SceneObject.position_at(t)``.

``Footprints.contact`` gives, for points (..., 2), the signed distance to every
footprint (negative inside) and the unit outward normal there (from the object towards
the point); a body of radius r at a point is clear of an object when that distance is
at least r. Everything is vectorised over points and objects with numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rig.scene import Arena, Scene, SceneObject

DISC, RECT = 0, 1


@dataclass(frozen=True)
class Footprints:
    """The solid objects of a scene as arrays: ``kind`` (m,) DISC or RECT, ``centre`` (m, 2)
    where a still object stands (a moving one at time 0 of its own (x, y)), ``half``
    (m, 2) the rectangle's half length and half width (a disc's radius in column 0),
    ``axis`` (m, 2) the rectangle's long-axis direction (cos, sin), ``objects`` the
    scene objects in the same order."""

    kind: np.ndarray
    centre: np.ndarray
    half: np.ndarray
    axis: np.ndarray
    objects: tuple[SceneObject, ...]

    @classmethod
    def of(cls, scene: Scene) -> "Footprints":
        kind, centre, half, axis, objs = [], [], [], [], []
        for o in scene.objects:
            if o.kind == "mark":
                continue
            if o.kind == "cylinder":
                kind.append(DISC)
                centre.append((o.x, o.y))
                half.append((o.radius, 0.0))
                axis.append((1.0, 0.0))
            elif o.kind == "box":
                kind.append(RECT)
                centre.append((o.x, o.y))
                half.append((o.width / 2, o.depth / 2))
                axis.append((math.cos(o.angle), math.sin(o.angle)))
            else:   # wall: the rectangle along its segment
                dx, dy = o.x2 - o.x, o.y2 - o.y
                length = math.hypot(dx, dy)
                kind.append(RECT)
                centre.append((o.x + dx / 2, o.y + dy / 2))
                half.append((length / 2, o.thickness / 2))
                axis.append((dx / length, dy / length))
            objs.append(o)
        return cls(np.array(kind, dtype=np.int64), np.array(centre, dtype=float).reshape(-1, 2),
                   np.array(half, dtype=float).reshape(-1, 2), np.array(axis, dtype=float).reshape(-1, 2), tuple(objs))

    def __len__(self) -> int:
        return len(self.objects)

    @property
    def moving(self) -> bool:
        return any(o.moving for o in self.objects)

    def centres_at(self, t: float) -> np.ndarray:
        """(m, 2) footprint centres at scene time ``t`` (moving objects on their paths)."""
        c = self.centre.copy()
        for i, o in enumerate(self.objects):
            if o.moving:
                x, y = o.position_at(t)
                c[i] += (x - o.x, y - o.y)
        return c

    def contact(self, xy: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (m, ...) of points ``xy`` (..., 2) from each footprint at time
        ``t`` (negative inside), and the unit outward normal's x and y (m, ...)."""
        xy = np.asarray(xy, dtype=float)
        shape = (len(self),) + xy.shape[:-1]
        if not len(self):
            return np.full(shape, np.inf), np.zeros(shape), np.zeros(shape)
        pts = xy.reshape(1, -1, 2)
        c = self.centres_at(t)[:, None, :]
        ax, ay = self.axis[:, 0:1], self.axis[:, 1:2]
        dx, dy = pts[..., 0] - c[..., 0], pts[..., 1] - c[..., 1]          # (m, P)
        # discs
        rho = np.hypot(dx, dy)
        safe = np.where(rho > 0, rho, 1.0)
        d_disc = rho - self.half[:, 0:1]
        nx_disc, ny_disc = np.where(rho > 0, dx / safe, 1.0), np.where(rho > 0, dy / safe, 0.0)
        # oriented rectangles, in their own frame (u along the axis, v across)
        u, v = dx * ax + dy * ay, -dx * ay + dy * ax
        qu, qv = np.abs(u) - self.half[:, 0:1], np.abs(v) - self.half[:, 1:2]
        ou, ov = np.maximum(qu, 0.0), np.maximum(qv, 0.0)
        outside = np.hypot(ou, ov)
        d_rect = outside + np.minimum(np.maximum(qu, qv), 0.0)
        su, sv = np.where(u >= 0, 1.0, -1.0), np.where(v >= 0, 1.0, -1.0)
        out_safe = np.where(outside > 0, outside, 1.0)
        along_u = qu >= qv                                                  # inside: the nearer face
        nu = np.where(outside > 0, su * ou / out_safe, np.where(along_u, su, 0.0))
        nv = np.where(outside > 0, sv * ov / out_safe, np.where(along_u, 0.0, sv))
        nx_rect, ny_rect = nu * ax - nv * ay, nu * ay + nv * ax
        disc = (self.kind == DISC)[:, None]
        d = np.where(disc, d_disc, d_rect)
        nx = np.where(disc, nx_disc, nx_rect)
        ny = np.where(disc, ny_disc, ny_rect)
        return d.reshape(shape), nx.reshape(shape), ny.reshape(shape)

    def clearance(self, xy: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Distance (...) of points from the nearest footprint at time ``t`` (inf with none)."""
        d, _, _ = self.contact(xy, t)
        return d.min(axis=0) if len(self) else d.reshape(np.shape(xy)[:-1])

    def label(self, i: int) -> str:
        o = self.objects[i]
        return f"{'moving ' if o.moving else ''}{o.kind} at ({o.x:.3f}, {o.y:.3f})"


def arena_contact(arena: Arena, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clearance (w, ...) of points ``xy`` (..., 2) from each of the room's walls (negative
    outside) and the walls' outward normals (pointing from the room into the wall)."""
    xy = np.asarray(xy, dtype=float)
    x, y = xy[..., 0], xy[..., 1]
    if arena.shape == "circle":
        rho = np.hypot(x, y)
        safe = np.where(rho > 0, rho, 1.0)
        return (arena.radius - rho)[None], np.where(rho > 0, x / safe, 1.0)[None], np.where(rho > 0, y / safe, 0.0)[None]
    hw, hd = arena.width / 2, arena.depth / 2
    one, zero = np.ones_like(x), np.zeros_like(x)
    return np.stack([hw - x, hd - y, x + hw, y + hd]), np.stack([one, zero, -one, zero]), np.stack([zero, one, zero, -one])


def nearest_contact(arena: Arena, objects: Footprints | None, xy: np.ndarray, t: float = 0.0
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For points ``xy`` (..., 2): the distance to the nearest solid thing (a room wall or
    an object's footprint at ``t``), the unit direction (x, y) from the point towards it,
    and which it is (-1 a room wall, else the object's index in ``objects``)."""
    wall, wnx, wny = arena_contact(arena, xy)
    iw = np.argmin(wall, axis=0)
    d = np.take_along_axis(wall, iw[None], 0)[0]
    tx = np.take_along_axis(wnx, iw[None], 0)[0]
    ty = np.take_along_axis(wny, iw[None], 0)[0]
    which = np.full(d.shape, -1, dtype=np.int64)
    if objects is not None and len(objects):
        od, onx, ony = objects.contact(xy, t)
        io = np.argmin(od, axis=0)
        dob = np.take_along_axis(od, io[None], 0)[0]
        nearer = dob < d
        d = np.where(nearer, dob, d)
        tx = np.where(nearer, -np.take_along_axis(onx, io[None], 0)[0], tx)   # towards the object: against its normal
        ty = np.where(nearer, -np.take_along_axis(ony, io[None], 0)[0], ty)
        which = np.where(nearer, io, which)
    return d, tx, ty, which
