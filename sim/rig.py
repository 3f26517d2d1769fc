"""SimRig: the paper's simulated robot, n of them stepped at once in one room (docs/design.md).

One step: motor signals → the five wheel rates → a noisy drive (``sim.physics``) →
wall collisions (``sim.collision``) → collisions with the scene's objects, moved to the
step's end time first (``sim.obstacles``, only when the scene has solid objects) →
(with ``SimParams.pose_grid``) the pose onto its lattice (``sim.lattice``) →
touch (``sim.touch``) and eyes (``sim.vision``).
All randomness comes from per-robot counter-based streams (``rig.interface.NoiseStreams``)
keyed at ``reset`` by one seed or a seed per robot, drawn in a fixed order every step:
the same seed and motors give bit-identical runs, and a robot's noise does not depend
on which other robots share its batch.

Two backends give the same results bit for bit: ``backend="numba"`` (the default) steps
scenes without objects or wall stripes, the paper's room among them, through a few
compiled kernels (``CompiledStep``: the drive, walls, touch and eyes of every robot in
a handful of calls, the step's noise drawn ``NOISE_BLOCK`` steps ahead); other scenes,
and ``backend="numpy"``, take the array functions of ``sim.physics``, ``sim.collision``,
``sim.touch`` and ``sim.vision``, which are the reference the kernels are tested against.
"""

from __future__ import annotations

import logging
import math
from typing import Sequence

import numpy as np
from numba import njit

from rig.interface import (
    NoiseStreams, Observation, Optics, RigBase, RigError, as_motor_array, quantise_motors, ray_offsets, robot_keys,
    stack_acceptances, stack_elevations, stack_optics, stream_normals_calls,
)
from rig.scene import Scene
from sim.collision import (CIRCLE, NONE, Impact, arena_constants, body_clearance, collide, respond_compiled,
                           wall_contact_compiled)
from sim.lattice import snap, snap_walls_compiled
from sim.physics import SimParams, drive, drive_compiled, drive_constants, turn_compiled, wrap
from sim.obstacles import Obstacles
from sim.touch import touch_compiled, touch_sensors
from sim.vision import receptor_values
from sim.world import world_for

log = logging.getLogger(__name__)

BACKENDS = ("numba", "numpy")
NOISE_BLOCK = 32
"""Steps whose noise the compiled step draws at once (the same numbers, drawn ahead)."""


class SimRig(RigBase):
    """``robots`` simulated robots in one scene; a ``rig.interface.Rig``.

    ``noise=False`` switches off every source of noise (wheels, heading, reflections,
    receptors), the receptors' quantisation and the pose lattice, for tests. After a step, ``rates``
    (robots, 2) holds the wheel rates applied, ``contact`` (robots,) whether each body
    struck or touched a wall, and ``collision`` (robots,) the kind of strike
    (``sim.collision.NONE``/``REFLECT``/``TO_NORMAL``/``SKID``/``BLOCK``), on a wall or an
    object. ``time`` is the scene time (s) since reset, where moving objects are.
    ``backend`` "numba" (default) or "numpy" picks the implementation of a step; both
    give the same results bit for bit (module docstring). ``wheel_scale`` (robots, 2),
    if set, multiplies each wheel's speed (``sim.robust``'s per-trial variation); after a
    step ``struck`` (robots,) holds the angle of the outward normal of what each body
    struck, NaN if nothing (for ``rig.swap``, which feeds it to another touch model).
    """

    def __init__(self, robots: int, params: SimParams | None = None, *, noise: bool = True,
                 backend: str = "numba") -> None:
        if isinstance(robots, bool) or not isinstance(robots, (int, np.integer)) or robots < 1:
            raise ValueError(f"robots must be a positive whole number, got {robots!r}")
        if backend not in BACKENDS:
            raise ValueError(f"unknown sim backend {backend!r}; choose one of {', '.join(BACKENDS)}")
        self.backend = backend
        self._compiled: CompiledStep | None = None
        self.robots = int(robots)
        self.params = params if params is not None else SimParams()
        self.noise = bool(noise)
        self.rates = np.zeros((self.robots, 2))
        self.contact = np.zeros(self.robots, dtype=bool)
        self.collision = np.zeros(self.robots, dtype=np.int8)
        self.wheel_scale: np.ndarray | None = None
        self.struck = np.full(self.robots, np.nan)
        self._scene: Scene | None = None
        self._poses = np.zeros((self.robots, 3))
        self._rng: NoiseStreams | None = None
        self._obstacles: Obstacles | None = None
        self._steps = 0
        self._lattice = False
        self._closed = False

    # ------------------------------------------------------------------ the protocol

    def reset(
        self, scene: Scene, optics: Optics | Sequence[Optics], poses: np.ndarray, *, seed=None
    ) -> Observation:
        self._check_open()
        if not isinstance(scene, Scene):
            raise RigError(f"SimRig.reset needs a rig.scene.Scene, got {type(scene).__name__}")
        rp = self.params.robot
        if rp.eye_height >= scene.wall_height:
            raise RigError(f"scene {scene.name}: the eyes ({rp.eye_height} m) must be below the ceiling ({scene.wall_height} m)")
        if scene.arena.inscribed() <= rp.radius:
            raise RigError(f"scene {scene.name}: the arena is too small for a robot of radius {rp.radius} m")
        per_robot = [optics] * self.robots if isinstance(optics, Optics) else list(optics)
        if not all(isinstance(o, Optics) for o in per_robot):
            raise RigError("SimRig.reset: optics must be an Optics or a sequence of one Optics per robot")
        try:
            self._acc, self._dirs, self._mask = stack_optics(per_robot, self.robots)
            self._elev = stack_elevations(per_robot, self.robots)
            self._accs = stack_acceptances(per_robot, self.robots)
        except ValueError as e:
            raise RigError(f"SimRig.reset: {e}") from None
        self._grid = per_robot[0].grid
        p = np.array(poses, dtype=float, copy=True)
        if p.shape != (self.robots, 3):
            raise RigError(f"SimRig.reset: poses must have shape ({self.robots}, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise RigError("SimRig.reset: poses must be finite")
        gap = body_clearance(scene.arena, p, rp.radius)
        bad = np.flatnonzero(gap < -1e-9)
        if bad.size:
            i = int(bad[0])
            raise RigError(
                f"SimRig.reset: start pose of robot {i} ({p[i, 0]:.3f}, {p[i, 1]:.3f}) puts its body "
                f"{-gap[i]:.3f} m into a wall of scene {scene.name} ({bad.size} robot(s) outside)"
            )
        world = world_for(scene) if scene.objects else None
        obstacles = Obstacles(world, self.params) if world is not None and world.has_solids else None
        if obstacles is not None:
            bad = obstacles.overlaps(p)
            if bad:
                i, depth, what = bad[0]
                raise RigError(
                    f"SimRig.reset: start pose of robot {i} ({p[i, 0]:.3f}, {p[i, 1]:.3f}) puts its body "
                    f"{depth:.3f} m into the {what} of scene {scene.name} ({len(bad)} robot(s) inside objects)"
                )
        p[:, 2] = wrap(p[:, 2])
        self._lattice = self.params.pose_grid and self.noise
        if self._lattice:
            p = snap(p, scene.arena, rp.radius, obstacles)
        self._scene = scene
        self._obstacles = obstacles
        self._poses = p
        try:
            self._rng = NoiseStreams(robot_keys(seed, self.robots))
        except (TypeError, ValueError) as e:
            raise RigError(f"SimRig.reset: bad seed: {e}") from None
        self._steps = 0
        self.rates = np.zeros((self.robots, 2))
        self.contact = np.zeros(self.robots, dtype=bool)
        self.collision = np.zeros(self.robots, dtype=np.int8)
        self.struck = np.full(self.robots, np.nan)
        touch = touch_sensors(scene.arena, p, self.params)
        if obstacles is not None:
            touch = np.maximum(touch, obstacles.touch(p))
        self.contact = (touch[:, 0] > 0) | (touch[:, 1] > 0)
        eyes = self._eyes()
        self._compiled = (CompiledStep(self, scene) if self.backend == "numba" and CompiledStep.handles(scene, self._grid)
                          else None)
        return Observation(eyes, touch, 0.0)

    def step(self, motors: np.ndarray) -> Observation:
        self._check_open()
        if self._scene is None:
            raise RigError("SimRig.step before reset")
        if self._compiled is not None:
            return self._compiled.step(motors)
        n = self.robots
        rates = quantise_motors(as_motor_array(motors, n))
        rng = self._rng
        if self.noise:
            wheel = rng.standard_normal((n, 2))
            heading = rng.standard_normal(n)
            bounce = rng.standard_normal(n)
        else:
            wheel = heading = bounce = None
        before = self._poses
        proposed, forward = drive(before, rates, self.params.robot, wheel, heading, self.wheel_scale)
        poses, impact = collide(self._scene.arena, proposed, forward, self.params, bounce)
        obstacles = self._obstacles
        if obstacles is not None:
            obstacles.place((self._steps + 1) * self.params.robot.control_period)
            poses, impact = obstacles.collide(before, poses, forward, impact, bounce)
        if self._lattice:
            poses = snap(poses, self._scene.arena, self.params.robot.radius, obstacles)
        touch = touch_sensors(self._scene.arena, poses, self.params, impact)
        if obstacles is not None:
            touch = np.maximum(touch, obstacles.touch(poses))
        self._poses = poses
        self._steps += 1
        self.rates = rates
        self.collision = impact.kind
        self.struck = np.where(impact.kind != NONE, impact.normal, np.nan)
        self.contact = (impact.kind != NONE) | (touch[:, 0] > 0) | (touch[:, 1] > 0)
        return Observation(self._eyes(), touch, self._steps * self.params.robot.control_period)

    def poses(self) -> np.ndarray:
        return self._poses.copy()

    @property
    def time(self) -> float:
        """Scene time (s) since reset: steps × control period; moving objects are placed at it."""
        return self._steps * self.params.robot.control_period

    def close(self) -> None:
        if not self._closed:
            log.debug("SimRig closed after %d steps", self._steps)
        self._closed = True

    # ------------------------------------------------------------------ internals

    def _check_open(self) -> None:
        if self._closed:
            raise RigError("SimRig is closed")

    def _eyes(self) -> np.ndarray:
        rp = self.params.robot
        return receptor_values(
            self._scene, self._poses, self._acc, self._dirs, self._mask, self._grid, rp.eye_height,
            rp.receptor_noise if self.noise else 0.0,
            rp.brightness_levels if self.noise else None,
            self._rng,
            time=self.time, elevations=self._elev, acceptances=self._accs,
        )


# ------------------------------------------------------------------ the compiled step


class CompiledStep:
    """SimRig.step for a scene without objects or wall stripes, in a few numba kernels.

    Per step: ``drive_compiled`` → numpy ``arctan2`` (the heading) → ``turn_compiled`` →
    ``wall_contact_compiled`` → (if any body struck a wall) numpy ``arctan2`` (the
    normals) and ``respond_compiled`` → numpy ``arctan2`` (the normals at the final
    poses, round room) → ``touch_compiled`` → ``plain_room_eyes``. numpy computes every
    ``arctan2`` (numba's can differ in the last bit) and the step's normals, drawn with
    ``stream_normals_calls`` for ``NOISE_BLOCK`` steps at once in the order SimRig's
    numpy path draws them (wheels, heading, bounce, then the eyes when they have noise).
    """

    def __init__(self, rig: SimRig, scene: Scene) -> None:
        self.rig = rig
        p = rig.params
        rp = p.robot
        self.shape, self.walls = arena_constants(scene.arena, p)
        self.drive = drive_constants(rp)
        self.rect_angle = np.arctan2(np.array([0.0, 1.0, 0.0, -1.0]), np.array([1.0, 0.0, -1.0, 0.0]))
        n, k = rig._dirs.shape
        a = scene.arena
        self.eye = np.array([a.radius if a.shape == "circle" else a.width / 2, 0.0 if a.shape == "circle" else a.depth / 2,
                             rp.eye_height, scene.wall_height, scene.ceiling_brightness, scene.floor_brightness,
                             scene.wall_brightness, a.radius * a.radius if a.shape == "circle" else 0.0])
        self.off = np.ascontiguousarray(ray_offsets(np.asarray(rig._acc, dtype=float), rig._grid))
        self.tan_el = np.tan(self.off)
        self.noisy = rig.noise
        self.noise_std = rp.receptor_noise if rig.noise else 0.0
        self.levels = rp.brightness_levels if rig.noise else 0
        self.k = k
        self.eye_draw = k > 0 and self.noise_std > 0
        self.calls = 3 + int(self.eye_draw)            # noise-stream calls per step
        self.block_first = 0
        self.block_steps = 0
        self.zeros = np.zeros((n, max(k, 2)))
        self.zeros1 = np.zeros(n)
        self.plain = (not scene.objects and not scene.shapes and scene.wall_stripes <= 0
                      and rig._elev is None and rig._accs is None)   # tilted or own-width eyes: numpy's eyes
        self.obstacles = rig._obstacles
        self.ones = np.ones((n, 2))

    @staticmethod
    def handles(scene: Scene, grid: int) -> bool:
        """Whether the kernels cover the scene: fewer than 8 rays a side. A scene with
        objects or striped walls takes the compiled drive, walls and touch, the objects'
        compiled contacts (``sim.obstacles``) and ``sim.vision``'s eyes, noise added here."""
        return grid < 8

    def _noise(self, s: int):
        """Step ``s``'s normals (wheels (n, 2), heading (n,), bounce (n,), eyes (n, k))."""
        if not self.noisy:
            z = self.zeros
            return z, self.zeros1, self.zeros1, z
        if not self.block_first <= s < self.block_first + self.block_steps:
            streams = self.rig._rng
            counters = streams.counter + np.arange(NOISE_BLOCK * self.calls)
            z = stream_normals_calls(streams.keys, counters, max(self.k, 2) if self.eye_draw else 2)
            z = z.reshape(z.shape[0], NOISE_BLOCK, self.calls, z.shape[2]).transpose(1, 2, 0, 3)
            self.wheel = np.ascontiguousarray(z[:, 0, :, :2])
            self.heading = np.ascontiguousarray(z[:, 1, :, 0])
            self.bounce = np.ascontiguousarray(z[:, 2, :, 0])
            self.eyes = np.ascontiguousarray(z[:, 3, :, :self.k]) if self.eye_draw else None
            self.block_first, self.block_steps = s, NOISE_BLOCK
        i = s - self.block_first
        self.rig._rng.counter += self.calls
        return self.wheel[i], self.heading[i], self.bounce[i], (self.eyes[i] if self.eye_draw else self.zeros)

    def step(self, motors) -> Observation:
        rig = self.rig
        n = rig.robots
        m = np.asarray(motors, dtype=float)
        if m.shape != (n, 2):
            raise ValueError(f"motors must have shape ({n}, 2), got {m.shape}")
        wheel, heading_z, bounce_z, eyes_z = self._noise(rig._steps)
        rates = np.empty((n, 2))
        poses = np.empty((n, 3))
        sin_cos = np.empty((2, n))
        forward = np.empty(n)
        scale = self.ones if rig.wheel_scale is None else rig.wheel_scale
        drive_compiled(rig._poses, m, wheel, self.noisy, self.drive, rates, poses, sin_cos, forward, scale)
        poses[:, 2] = np.arctan2(sin_cos[0], sin_cos[1])
        if self.noisy:
            heading = poses[:, 2].copy()
            turn_compiled(heading, rates, heading_z, self.drive[5])
            poses[:, 2] = heading
        pen = np.empty(n)
        normal = np.empty((2, n))
        kind = np.zeros(n, dtype=np.int8)
        if wall_contact_compiled(self.shape, self.walls, poses, pen, normal):
            angle = np.arctan2(normal[1], normal[0])
            struck_heading = np.empty(n)
            speed = np.empty(n)
            respond_compiled(self.shape, self.walls, poses, pen, normal, angle, forward, bounce_z, self.noisy, kind,
                             struck_heading, speed)
        else:
            angle = struck_heading = speed = forward      # not read: no robot struck
        if self.obstacles is not None:
            poses, kind, angle, struck_heading = self._objects(poses, pen, normal, kind, angle, struck_heading, speed,
                                                               forward, bounce_z)
        if rig._lattice:
            if self.obstacles is None:
                snapped = np.empty_like(poses)
                snap_walls_compiled(self.shape, self.walls, poses, rig.params.robot.radius, snapped)
                poses = snapped
            else:
                poses = snap(poses, rig._scene.arena, rig.params.robot.radius, self.obstacles)
            if self.shape == CIRCLE:  # the wall normals where the bodies now are
                wall_contact_compiled(self.shape, self.walls, poses, np.empty(n), normal)
        wall_angle = np.arctan2(normal[1], normal[0]) if self.shape == CIRCLE else self.rect_angle
        touch = np.empty((n, 6))
        touch_compiled(self.shape, self.walls, poses, wall_angle, self.rect_angle, kind, angle, struck_heading, touch)
        if self.obstacles is not None:
            touch = np.maximum(touch, self.obstacles.touch(poses))
        if self.plain or not self.k:
            eyes = np.empty((n, self.k))
            if self.k:
                plain_room_eyes(self.shape, self.eye, poses, rig._dirs, self.off, self.tan_el, rig._mask, eyes_z,
                                self.noise_std, self.levels, eyes)
        else:
            eyes = self._scene_eyes(poses, eyes_z)
        rig._poses = poses
        rig._steps += 1
        rig.rates = rates
        rig.collision = kind
        rig.struck = np.where(kind != NONE, angle, np.nan)
        rig.contact = (kind != NONE) | (touch[:, 0] > 0) | (touch[:, 1] > 0)
        return Observation(eyes, touch, rig._steps * rig.params.robot.control_period)


    def _objects(self, poses, pen, normal, kind, angle, struck_heading, speed, forward, bounce_z):
        """The objects' contacts after the walls', as SimRig's numpy step has them: the
        Impact so far in, the final poses and the Impact's kind, normal angle and heading
        out; a circle's wall normals recomputed where the bodies ended."""
        rig = self.rig
        n = rig.robots
        if (pen > 0.0).any():
            impact = Impact(kind, angle, struck_heading, speed)
        else:
            impact = Impact(kind, np.zeros(n), poses[:, 2].copy(), np.zeros(n))
        self.obstacles.place((rig._steps + 1) * rig.params.robot.control_period)
        poses, impact = self.obstacles.collide(rig._poses, poses, forward, impact, bounce_z if self.noisy else None)
        if self.shape == CIRCLE:
            wall_contact_compiled(self.shape, self.walls, poses, np.empty(n), normal)
        return poses, impact.kind, impact.normal, impact.heading

    def _scene_eyes(self, poses, eyes_z):
        """``sim.vision.receptor_values`` through the scene, its noise from the step's block."""
        rig = self.rig
        rp = rig.params.robot
        v = receptor_values(rig._scene, poses, rig._acc, rig._dirs, rig._mask, rig._grid, rp.eye_height, 0.0, None,
                            None, time=(rig._steps + 1) * rp.control_period, elevations=rig._elev,
                            acceptances=rig._accs)
        if self.noise_std > 0:
            v += self.noise_std * eyes_z
            np.clip(v, 0.0, 1.0, out=v)
        if self.levels:
            q = self.levels - 1
            v = np.round(v * q) / q
        v[~np.asarray(rig._mask, dtype=bool)] = 0.0
        return v


@njit(cache=True, nogil=True, error_model="numpy")
def plain_room_eyes(shape, c, poses, dirs, off, tan_el, mask, noise, noise_std, levels, out):
    """``sim.vision.receptor_values`` in a room without objects or stripes, into ``out`` (n, k).

    ``c`` = (radius or half width, half depth, eye height, wall height, ceiling, floor and
    wall brightness, radius²); ``off`` (n, g) the ray offsets and ``tan_el`` their tangents
    (numpy's ``tan``); ``noise`` (n, k) standard normals, used when ``noise_std`` > 0;
    ``levels`` 0 for no quantisation. Each receptor sums its azimuth columns in order,
    as numpy's sum does for fewer than 8.
    """
    eye, height, ceil_b, floor_b, wall_b, rr = c[2], c[3], c[4], c[5], c[6], c[7]
    n, k = dirs.shape
    g = off.shape[1]
    q = levels - 1
    for r in range(n):
        x = poses[r, 0]
        y = poses[r, 1]
        th = poses[r, 2]
        for e in range(k):
            total = 0.0
            for i in range(g):
                az = (th + dirs[r, e]) + off[r, i]
                ux = math.cos(az)
                uy = math.sin(az)
                if shape == CIRCLE:
                    b = x * ux + y * uy
                    d = b * b - (x * x + y * y - rr)
                    s = math.sqrt(d if d > 0.0 else 0.0) - b
                else:
                    hw = c[0]
                    hd = c[1]
                    sx = (hw - x) / ux if ux > 0.0 else ((-hw - x) / ux if ux < 0.0 else np.inf)
                    sy = (hd - y) / uy if uy > 0.0 else ((-hd - y) / uy if uy < 0.0 else np.inf)
                    s = sx if sx <= sy else sy
                nc = 0
                nf = 0
                for j in range(g):
                    z = eye + s * tan_el[r, j]
                    if z > height:
                        nc += 1
                    elif z < 0.0:
                        nf += 1
                col = nc * ceil_b + nf * floor_b + (g - nc - nf) * wall_b
                total = col if i == 0 else total + col
            v = total / (g * g)
            if noise_std > 0.0:
                v = v + noise_std * noise[r, e]
                v = v if v > 0.0 else 0.0
                v = v if v < 1.0 else 1.0
            if levels:
                v = np.rint(v * q) / q
            out[r, e] = v if mask[r, e] else 0.0
