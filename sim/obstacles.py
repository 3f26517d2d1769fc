"""The robot's body against the scene's solid objects: pymunk geometry, the paper's collision rules.

Cylinders, boxes and walls are pymunk shapes (static; a moving object is a kinematic
body placed along its path at the scene time). Each step a vectorised broad phase on the
world's grid (``sim.raycast.near_solids``) picks the few robots whose body comes near an
object, and only they are queried in pymunk: a circle the size of the body gives the
contact normal (from the body into the object) and the depth. A robot that struck an
object gets the rules of ``sim.collision.respond`` with that normal, as at a room wall;
then every body overlapping an object or a wall is pushed out along the contact normal
(and back inside the room) until it is clear, so no robot ends a step inside anything.
A robot that struck a room wall and an object in one step takes the wall's rule, the
object only blocking it.

Touch: a bumper feels an object within ``contact_gap`` of the body on its half (as for
walls), a whisker when its tip lies inside an object.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pymunk

from rig.scene import Arena
from sim.collision import NONE, Impact, project_inside, respond
from sim.physics import SimParams, wrap
from sim.raycast import near_solids
from sim.touch import whisker_bearings
from sim.world import CYLINDER, World

log = logging.getLogger(__name__)

_OBSTACLE = pymunk.ShapeFilter(categories=0b1, mask=0b1)
_EPS = 1e-9           # m, pushed clear beyond the contact so a body never rests inside by rounding
_PASSES = 8           # push-out passes before a body squeezed between objects is put back


def _outline(row: np.ndarray) -> list[tuple[float, float]]:
    """Corners of a box or wall row, relative to its centre."""
    hw, hd, ca, sa = row[3], row[4], row[5], row[6]
    return [(float(px * ca - py * sa), float(px * sa + py * ca))
            for px, py in ((hw, hd), (-hw, hd), (-hw, -hd), (hw, -hd))]


def _shape(body: pymunk.Body, row: np.ndarray, at: tuple[float, float]) -> pymunk.Shape:
    """The pymunk shape of a solid row on ``body``, its centre at ``at`` in the body's frame."""
    if row[11] == CYLINDER:
        shape = pymunk.Circle(body, float(row[2]), at)
    else:
        shape = pymunk.Poly(body, [(at[0] + px, at[1] + py) for px, py in _outline(row)])
    shape.filter = _OBSTACLE
    return shape


class Obstacles:
    """The solid objects of ``world`` for robots with ``params``: contacts, collisions, touch."""

    def __init__(self, world: World, params: SimParams) -> None:
        self.world = world
        self.params = params
        self.arena: Arena = world.scene.arena
        self.space = pymunk.Space()
        self.labels: dict[pymunk.Shape, str] = {}
        still = [o for o in world.scene.objects if o.kind != "mark" and not o.moving]
        for row, o in zip(world.solids, still):
            shape = _shape(self.space.static_body, row, (float(row[0]), float(row[1])))
            self.space.add(shape)
            self.labels[shape] = f"{o.kind} at ({o.x:.3f}, {o.y:.3f})"
        self.movers: list[pymunk.Body] = []
        moving, _ = world.at(0.0)
        for row, o in zip(moving, world.moving_solid_objects):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = (float(row[0]), float(row[1]))
            shape = _shape(body, row, (0.0, 0.0))
            self.space.add(body, shape)
            self.movers.append(body)
            self.labels[shape] = f"moving {o.kind}"
        r = params.robot.radius
        self._bodies = (pymunk.Body(body_type=pymunk.Body.KINEMATIC), pymunk.Body(body_type=pymunk.Body.KINEMATIC))
        self._probe = pymunk.Circle(self._bodies[0], r)                 # shapes hold their body weakly
        self._feeler = pymunk.Circle(self._bodies[1], r + params.contact_gap)
        self.time = 0.0

    # ------------------------------------------------------------------ the world at a time

    def place(self, t: float) -> None:
        """Move the moving objects to where their paths have them at scene time ``t``."""
        self.time = t
        moving, _ = self.world.at(t)
        for body, row in zip(self.movers, moving):
            body.position = (float(row[0]), float(row[1]))
            self.space.reindex_shapes_for_body(body)

    def near(self, x: np.ndarray, y: np.ndarray, reach: float) -> np.ndarray:
        """Boolean mask of the points (x, y) within ``reach`` of some object (the broad phase)."""
        g = self.world.grid
        moving, _ = self.world.at(self.time)
        out = np.zeros(np.shape(x), dtype=bool)
        near_solids(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float), float(reach),
                    self.world.solids, g.params(), g.solid_start, g.solid_items, moving, out)
        return out

    def deepest(self, x: float, y: float, probe: pymunk.Circle | None = None) -> tuple[float, float, float, pymunk.Shape | None]:
        """Depth (m; <= 0 clear), unit normal into the object and the object of the body's
        deepest overlap at (x, y)."""
        probe = self._probe if probe is None else probe
        probe.body.position = (x, y)
        probe.cache_bb()
        best = (0.0, 1.0, 0.0, None)
        for q in self.space.shape_query(probe):
            cps = q.contact_point_set
            if not cps.points:
                continue
            depth = -min(p.distance for p in cps.points)
            if depth > best[0]:
                best = (depth, cps.normal.x, cps.normal.y, q.shape)
        return best

    # ------------------------------------------------------------------ one step

    def collide(
        self, before: np.ndarray, poses: np.ndarray, forward: np.ndarray, impact: Impact,
        reflect_noise: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Impact]:
        """Resolve the robots' contacts with objects after the room walls have been resolved.

        ``before`` (n, 3) are the poses at the start of the step (all clear), ``poses`` those
        ``sim.collision.collide`` gave, ``forward`` and ``reflect_noise`` as there, ``impact``
        its result. Returns the final poses (clear of every object and wall) and the Impact
        with the strikes on objects entered.
        """
        r = self.params.robot.radius
        out = np.array(poses, dtype=float, copy=True)
        cand = np.flatnonzero(self.near(out[:, 0], out[:, 1], r))
        if cand.size == 0:
            return out, impact
        found = np.array([self.deepest(out[i, 0], out[i, 1])[:3] for i in cand]).reshape(-1, 3)
        struck = found[:, 0] > 0
        if not struck.any():
            return out, impact
        hit_idx = cand[struck]
        first = struck & (impact.kind[cand] == NONE)               # a wall strike this step keeps its rule
        sel = cand[first]
        if sel.size:
            sub = out[sel]
            noise = None if reflect_noise is None else reflect_noise[sel]
            got = respond(sub, found[first, 0], found[first, 1], found[first, 2], forward[sel], self.params, noise)
            out[sel] = sub
            impact = Impact(*(np.array(a, copy=True) for a in (impact.kind, impact.normal, impact.heading, impact.speed)))
            impact.kind[sel] = got.kind
            impact.normal[sel] = got.normal
            impact.heading[sel] = got.heading
            impact.speed[sel] = got.speed
        self.separate(out, hit_idx, before)
        return out, impact

    def separate(self, out: np.ndarray, idx: np.ndarray, fallback: np.ndarray) -> None:
        """Push the bodies ``idx`` of ``out`` clear of every object and room wall, in place; a
        body still squeezed in after the passes goes back to its ``fallback`` position."""
        r = self.params.robot.radius
        idx = np.asarray(idx)
        for _ in range(_PASSES):
            moved = []
            for i in idx:
                depth, nx, ny, _ = self.deepest(out[i, 0], out[i, 1])
                if depth > 0:
                    out[i, 0] -= (depth + _EPS) * nx
                    out[i, 1] -= (depth + _EPS) * ny
                    moved.append(i)
            if not moved:
                return
            idx = np.array(moved)
            sub = out[idx]
            project_inside(self.arena, sub, r)
            out[idx] = sub
        for i in idx:
            if self.deepest(out[i, 0], out[i, 1])[0] > 0:
                log.debug("robot %d squeezed between objects: back to where it started the step", i)
                out[i, :2] = fallback[i, :2]
                depth, nx, ny, _ = self.deepest(out[i, 0], out[i, 1])
                if depth > 0:                                   # a moving object came onto it: yield to it
                    out[i, 0] -= (depth + _EPS) * nx
                    out[i, 1] -= (depth + _EPS) * ny

    def touch(self, poses: np.ndarray) -> np.ndarray:
        """The (n, 6) touch readings objects give at the final ``poses`` (strikes are in the
        Impact, read by ``sim.touch.touch_sensors``)."""
        rp = self.params.robot
        n = poses.shape[0]
        out = np.zeros((n, 6))
        x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
        for i in np.flatnonzero(self.near(x, y, rp.radius + self.params.contact_gap)):
            self._feeler.body.position = (x[i], y[i])
            self._feeler.cache_bb()
            for q in self.space.shape_query(self._feeler):
                nrm = q.contact_point_set.normal
                if q.contact_point_set.points:
                    ahead = abs(wrap(math.atan2(nrm.y, nrm.x) - th[i])) <= math.pi / 2
                    out[i, 0 if ahead else 1] = 1.0
        reach = rp.radius + rp.whisker_reach
        bearings = whisker_bearings(self.params)
        for i in np.flatnonzero(self.near(x, y, reach)):
            for w, b in enumerate(bearings):
                tip = (x[i] + reach * math.cos(th[i] + b), y[i] + reach * math.sin(th[i] + b))
                if any(q.distance < 0 for q in self.space.point_query(tip, 0.0, _OBSTACLE)):
                    out[i, 2 + w] = 1.0
        return out

    def overlaps(self, poses: np.ndarray, tolerance: float = 1e-9) -> list[tuple[int, float, str]]:
        """(robot, depth, object) for every body in ``poses`` overlapping an object."""
        r = self.params.robot.radius
        bad = []
        for i in np.flatnonzero(self.near(poses[:, 0], poses[:, 1], r)):
            depth, _, _, shape = self.deepest(poses[i, 0], poses[i, 1])
            if depth > tolerance:
                bad.append((int(i), depth, self.labels.get(shape, "an object")))
        return bad

