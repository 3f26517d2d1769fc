"""SimRig: the paper's simulated robot, n of them stepped at once in one room (DESIGN.md).

One step: motor signals → the five wheel rates → a noisy drive (``sim.physics``) →
wall collisions (``sim.collision``) → collisions with the scene's objects, moved to the
step's end time first (``sim.obstacles``, only when the scene has solid objects) →
touch (``sim.touch``) and eyes (``sim.vision``).
All randomness comes from per-robot counter-based streams (``rig.interface.NoiseStreams``)
keyed at ``reset`` by one seed or a seed per robot, drawn in a fixed order every step:
the same seed and motors give bit-identical runs, and a robot's noise does not depend
on which other robots share its batch.
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from rig.interface import (
    NoiseStreams, Observation, Optics, RigBase, RigError, as_motor_array, quantise_motors, robot_keys, stack_optics,
)
from rig.scene import Scene
from sim.collision import NONE, body_clearance, collide
from sim.physics import SimParams, drive, wrap
from sim.obstacles import Obstacles
from sim.touch import touch_sensors
from sim.vision import receptor_values
from sim.world import world_for

log = logging.getLogger(__name__)


class SimRig(RigBase):
    """``robots`` simulated robots in one scene; a ``rig.interface.Rig``.

    ``noise=False`` switches off every source of noise (wheels, heading, reflections,
    receptors) and the receptors' quantisation, for tests. After a step, ``rates``
    (robots, 2) holds the wheel rates applied, ``contact`` (robots,) whether each body
    struck or touched a wall, and ``collision`` (robots,) the kind of strike
    (``sim.collision.NONE``/``REFLECT``/``TO_NORMAL``/``SKID``/``BLOCK``), on a wall or an
    object. ``time`` is the scene time (s) since reset, where moving objects are.
    """

    def __init__(self, robots: int, params: SimParams | None = None, *, noise: bool = True) -> None:
        if isinstance(robots, bool) or not isinstance(robots, (int, np.integer)) or robots < 1:
            raise ValueError(f"robots must be a positive whole number, got {robots!r}")
        self.robots = int(robots)
        self.params = params if params is not None else SimParams()
        self.noise = bool(noise)
        self.rates = np.zeros((self.robots, 2))
        self.contact = np.zeros(self.robots, dtype=bool)
        self.collision = np.zeros(self.robots, dtype=np.int8)
        self._scene: Scene | None = None
        self._poses = np.zeros((self.robots, 3))
        self._rng: NoiseStreams | None = None
        self._obstacles: Obstacles | None = None
        self._steps = 0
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
        touch = touch_sensors(scene.arena, p, self.params)
        if obstacles is not None:
            touch = np.maximum(touch, obstacles.touch(p))
        self.contact = (touch[:, 0] > 0) | (touch[:, 1] > 0)
        return Observation(self._eyes(), touch, 0.0)

    def step(self, motors: np.ndarray) -> Observation:
        self._check_open()
        if self._scene is None:
            raise RigError("SimRig.step before reset")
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
        proposed, forward = drive(before, rates, self.params.robot, wheel, heading)
        poses, impact = collide(self._scene.arena, proposed, forward, self.params, bounce)
        obstacles = self._obstacles
        if obstacles is not None:
            obstacles.place((self._steps + 1) * self.params.robot.control_period)
            poses, impact = obstacles.collide(before, poses, forward, impact, bounce)
        touch = touch_sensors(self._scene.arena, poses, self.params, impact)
        if obstacles is not None:
            touch = np.maximum(touch, obstacles.touch(poses))
        self._poses = poses
        self._steps += 1
        self.rates = rates
        self.collision = impact.kind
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
            time=self.time,
        )
