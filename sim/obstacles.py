"""The robot's body against the scene's solid objects: exact contacts, the paper's collision rules.

Cylinders, boxes and walls are footprints (a circle, an oriented rectangle) of the
world's rows (``sim.world``); moving ones are placed along their paths at the scene time.
Each step a vectorised broad phase on the world's grid (``sim.raycast.near_solids``)
picks the few robots whose body comes near an object, and the compiled
``sim.contact.deepest_contacts`` gives their deepest overlap: the contact normal (from
the body into the object) and the depth. A robot that struck an object gets the rules
of ``sim.collision.respond`` with that normal, as at a room wall; then every body
overlapping an object or a wall is pushed out along the contact normal (and back
inside the room) until it is clear, so no robot ends a step inside anything. A robot
that struck a room wall and an object in one step takes the wall's rule, the object
only blocking it.

Touch: a bumper feels an object within ``contact_gap`` of the body on its half (as for
walls), a whisker when its tip lies inside an object (``sim.contact.object_touch``).
"""

from __future__ import annotations

import logging

import numpy as np

from rig.scene import Arena
from sim.collision import NONE, Impact, project_inside, respond
from sim.physics import SimParams
from sim.contact import deepest_contacts, object_touch
from sim.raycast import near_solids
from sim.touch import whisker_bearings
from sim.world import World

log = logging.getLogger(__name__)

_EPS = 1e-9           # m, pushed clear beyond the contact so a body never rests inside by rounding
_PASSES = 8           # push-out passes before a body squeezed between objects is put back


class Obstacles:
    """The solid objects of ``world`` for robots with ``params``: contacts, collisions, touch."""

    def __init__(self, world: World, params: SimParams) -> None:
        self.world = world
        self.params = params
        self.arena: Arena = world.scene.arena
        still = [o for o in world.scene.objects if o.kind != "mark" and not o.moving]
        self.labels = ([f"{o.kind} at ({o.x:.3f}, {o.y:.3f})" for o in still]
                       + [f"moving {o.kind}" for o in world.moving_solid_objects])
        self.time = 0.0

    # ------------------------------------------------------------------ the world at a time

    def place(self, t: float) -> None:
        """Move the moving objects to where their paths have them at scene time ``t``."""
        self.time = t

    def near(self, x: np.ndarray, y: np.ndarray, reach: float) -> np.ndarray:
        """Boolean mask of the points (x, y) within ``reach`` of some object (the broad phase)."""
        g = self.world.grid
        moving, _ = self.world.at(self.time)
        out = np.zeros(np.shape(x), dtype=bool)
        near_solids(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float), float(reach),
                    self.world.solids, g.params(), g.solid_start, g.solid_items, moving, out)
        return out

    def deepest_many(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per body at (x, y): depth (m; 0 clear), unit normal (nx, ny) into the object and
        the object's index into ``labels`` (-1 none) of its deepest overlap."""
        x = np.ascontiguousarray(x, dtype=float).reshape(-1)
        y = np.ascontiguousarray(y, dtype=float).reshape(-1)
        n = x.shape[0]
        depth, nx, ny = np.empty(n), np.empty(n), np.empty(n)
        which = np.empty(n, dtype=np.int64)
        g = self.world.grid
        moving, _ = self.world.at(self.time)
        deepest_contacts(x, y, float(self.params.robot.radius), self.world.solids, g.params(), g.solid_start,
                         g.solid_items, moving, depth, nx, ny, which)
        return depth, nx, ny, which

    def deepest(self, x: float, y: float) -> tuple[float, float, float, str | None]:
        """Depth (m; <= 0 clear), unit normal into the object and the object (its label)
        of the body's deepest overlap at (x, y)."""
        d, nx, ny, w = self.deepest_many(np.array([x]), np.array([y]))
        return float(d[0]), float(nx[0]), float(ny[0]), (self.labels[int(w[0])] if w[0] >= 0 else None)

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
        found = np.stack(self.deepest_many(out[cand, 0], out[cand, 1])[:3], axis=1)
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
            depth, nx, ny, _ = self.deepest_many(out[idx, 0], out[idx, 1])
            hit = depth > 0
            if not hit.any():
                return
            idx = idx[hit]
            out[idx, 0] -= (depth[hit] + _EPS) * nx[hit]
            out[idx, 1] -= (depth[hit] + _EPS) * ny[hit]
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
        reach = rp.radius + rp.whisker_reach
        feel = rp.radius + self.params.contact_gap
        x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
        sel = np.flatnonzero(self.near(x, y, max(reach, feel)))
        if sel.size == 0:
            return out
        xs, ys, ts = x[sel], y[sel], th[sel]
        a = ts[:, None] + np.asarray(whisker_bearings(self.params))[None, :]
        tips = np.ascontiguousarray(np.stack([xs[:, None] + reach * np.cos(a), ys[:, None] + reach * np.sin(a)], axis=2))
        g = self.world.grid
        moving, _ = self.world.at(self.time)
        got = np.zeros((sel.size, 6))
        object_touch(np.ascontiguousarray(xs), np.ascontiguousarray(ys), np.cos(ts), np.sin(ts), float(feel),
                     float(max(reach, feel)), tips, self.world.solids, g.params(), g.solid_start, g.solid_items,
                     moving, got)
        out[sel] = got
        return out

    def overlaps(self, poses: np.ndarray, tolerance: float = 1e-9) -> list[tuple[int, float, str]]:
        """(robot, depth, object) for every body in ``poses`` overlapping an object."""
        r = self.params.robot.radius
        bad = []
        for i in np.flatnonzero(self.near(poses[:, 0], poses[:, 1], r)):
            depth, _, _, label = self.deepest(poses[i, 0], poses[i, 1])
            if depth > tolerance:
                bad.append((int(i), depth, label or "an object"))
        return bad

