"""Evolution that crosses the reality gap: a wider, per-trial-varied sim (Jakobi's minimal simulations).

Jakobi's recipe for controllers that transfer: make the simulation *less* reliable in
every respect the real rig is uncertain about, so that only strategies that do not lean
on those details score. ``RobustSimRig`` is a ``SimRig`` whose every trial draws, from
that trial's own seed, its own

- receptor calibration: each receptor's value becomes clip(gain·v + offset) on the
  robot's brightness levels (after the sim's noise and quantisation), gain ~
  U(1 − ``receptor_gain``, 1 + ``receptor_gain``), offset ~ U(±``receptor_offset``);
- wheel speed scale: each wheel's speed × U(1 ± ``wheel_scale``) (left and right drawn
  apart, so a trial may drift);
- collision response, one of ``RESPONSES`` with equal chance: the paper's rules
  (``paper``), a dead wall that neither reflects nor turns the body (``slide``: the
  overshoot is removed and the heading kept — the nearest the sim's rules come to the
  gantry, whose body stops), or a lively one (``bounce``: full restitution, half-speed
  hits reflect, turns twice as fast);

on top of every noise (wheels, heading, receptors, reflections) × ``noise_scale``.

``strength`` scales every width at once (0 = the plain sim, 1 = ``RobustSpec``'s
documented widths, 2 = twice as wide; the noise factor is 1 + strength·(noise_scale − 1)).
The variation is drawn from the per-robot reset seed only, so an episode's outcome does
not depend on its batch: resume and the executors stay bit-exact. Robots are grouped by
collision response, one ``SimRig`` per group (each robot's noise is its own stream, so
splitting a batch changes nothing); the wheel scale goes through ``SimRig.wheel_scale``
into both the numba and the numpy drive in the same order, and the receptor calibration
is applied here to the eyes either backend returns, so the twins stay identical.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from rig.interface import Observation, Optics, RigBase, RigError, robot_keys, stack_optics
from rig.scene import Scene
from sim.physics import SimParams
from sim.rig import SimRig

RESPONSES = ("paper", "slide", "bounce")
"""The collision responses a trial may draw (module docstring)."""

VARIATION_STREAM = 5
"""Second entropy word of the variation's generator, after the trial's robot seed."""


@dataclass(frozen=True)
class RobustSpec:
    """The widths of the robust setting at strength 1 (module docstring)."""

    noise_scale: float = 2.0         # every noise s.d. × this
    receptor_offset: float = 0.05    # half-width of each receptor's offset
    receptor_gain: float = 0.15      # half-width of each receptor's gain about 1
    wheel_scale: float = 0.10        # half-width of each wheel's speed scale about 1

    def __post_init__(self) -> None:
        if not self.noise_scale >= 1.0:
            raise ValueError(f"RobustSpec.noise_scale must be >= 1, got {self.noise_scale!r}")
        for name in ("receptor_offset", "receptor_gain", "wheel_scale"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(f"RobustSpec.{name} must be in [0, 1), got {getattr(self, name)!r}")

    def at(self, strength: float) -> "RobustSpec":
        """These widths scaled by ``strength`` (0 = none; the noise factor 1 + s·(scale − 1))."""
        if not 0.0 <= strength <= 5.0:
            raise ValueError(f"robust strength must be in [0, 5], got {strength!r}")
        return RobustSpec(1.0 + strength * (self.noise_scale - 1.0), min(self.receptor_offset * strength, 0.99),
                          min(self.receptor_gain * strength, 0.99), min(self.wheel_scale * strength, 0.99))


@dataclass(frozen=True)
class Variation:
    """One trial's draw: receptor gains and offsets (k,), wheel scales (2,), response index."""

    gains: np.ndarray
    offsets: np.ndarray
    wheels: np.ndarray
    response: int


def draw_variation(seed: int, receptors: int, spec: RobustSpec) -> Variation:
    """The variation of the trial whose robot seed is ``seed`` (from its own generator)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), VARIATION_STREAM]))
    gains = 1.0 + spec.receptor_gain * rng.uniform(-1.0, 1.0, 6)[:receptors]
    offsets = spec.receptor_offset * rng.uniform(-1.0, 1.0, 6)[:receptors]
    wheels = 1.0 + spec.wheel_scale * rng.uniform(-1.0, 1.0, 2)
    response = int(rng.integers(len(RESPONSES))) if spec.wheel_scale or spec.receptor_gain or spec.receptor_offset else 0
    return Variation(gains, offsets, wheels, response)


def widened(params: SimParams, spec: RobustSpec, response: str) -> SimParams:
    """``params`` with every noise × ``spec.noise_scale`` and the collision ``response``."""
    k = spec.noise_scale
    rp = params.robot
    robot = dataclasses.replace(rp, wheel_noise=rp.wheel_noise * k, heading_noise=rp.heading_noise * k,
                                receptor_noise=rp.receptor_noise * k)
    p = dataclasses.replace(params, robot=robot, reflect_noise=params.reflect_noise * k)
    if response == "slide":
        return dataclasses.replace(p, fast_speed=math.inf, turn_rate=0.0, restitution=0.0)
    if response == "bounce":
        return dataclasses.replace(p, restitution=1.0, fast_speed=0.5 * rp.full_speed * 0.75,
                                   turn_rate=2.0 * p.turn_rate)
    if response != "paper":
        raise ValueError(f"unknown collision response {response!r}; choose one of {', '.join(RESPONSES)}")
    return p


class RobustSimRig(RigBase):
    """``robots`` simulated robots under the robust setting of ``strength``; a ``rig.interface.Rig``."""

    def __init__(self, robots: int, params: SimParams | None = None, *, strength: float = 1.0,
                 spec: RobustSpec | None = None, backend: str = "numba", noise: bool = True) -> None:
        if isinstance(robots, bool) or not isinstance(robots, (int, np.integer)) or robots < 1:
            raise ValueError(f"robots must be a positive whole number, got {robots!r}")
        self.robots = int(robots)
        self.params = params if params is not None else SimParams()
        self.spec = (spec or RobustSpec()).at(strength)
        self.strength = float(strength)
        self.backend = backend
        self.noise = bool(noise)
        self._groups: list[tuple[np.ndarray, SimRig]] = []
        self._gains = np.ones((self.robots, 0))
        self._offsets = np.zeros((self.robots, 0))
        self._mask = np.zeros((self.robots, 0), dtype=bool)
        self._levels = self.params.robot.brightness_levels
        self.variations: list[Variation] = []
        self._closed = False
        SimRig(1, self.params, backend=backend)   # refuses a bad backend now, not at the first reset

    def reset(self, scene: Scene, optics: Optics | Sequence[Optics], poses: np.ndarray, *, seed=None) -> Observation:
        if self._closed:
            raise RigError("RobustSimRig is closed")
        per_robot = [optics] * self.robots if isinstance(optics, Optics) else list(optics)
        try:
            _, _, mask = stack_optics(per_robot, self.robots)
            # one seed per robot (what the episode runner passes) is used as it is; one seed
            # or None is first turned into one per robot
            seeds = (np.asarray(seed).astype(np.uint64).reshape(-1) if np.ndim(seed) > 0
                     else robot_keys(seed, self.robots))
            robot_keys(seeds, self.robots)
        except (TypeError, ValueError) as e:
            raise RigError(f"RobustSimRig.reset: {e}") from None
        p = np.asarray(poses, dtype=float)
        if p.shape != (self.robots, 3):
            raise RigError(f"RobustSimRig.reset: poses must have shape ({self.robots}, 3), got {p.shape}")
        k = mask.shape[1]
        self.variations = [draw_variation(int(s), k, self.spec) for s in seeds]
        self._gains = np.array([v.gains for v in self.variations]).reshape(self.robots, k)
        self._offsets = np.array([v.offsets for v in self.variations]).reshape(self.robots, k)
        self._mask = mask
        response = np.array([v.response for v in self.variations])
        for _, rig in self._groups:
            rig.close()
        self._groups = []
        for g, name in enumerate(RESPONSES):
            idx = np.flatnonzero(response == g)
            if idx.size == 0:
                continue
            rig = SimRig(int(idx.size), widened(self.params, self.spec, name), backend=self.backend, noise=self.noise)
            rig.wheel_scale = np.ascontiguousarray([self.variations[i].wheels for i in idx], dtype=float)
            self._groups.append((idx, rig))
        # each group gets its robots' own seeds: a SimRig keys one seed per robot elementwise,
        # so every robot has the noise stream it would have in any other batch
        parts = [(idx, rig.reset(scene, [per_robot[i] for i in idx], p[idx], seed=seeds[idx]))
                 for idx, rig in self._groups]
        return self._merge(parts)

    def step(self, motors: np.ndarray) -> Observation:
        if self._closed:
            raise RigError("RobustSimRig is closed")
        if not self._groups:
            raise RigError("RobustSimRig.step before reset")
        m = np.asarray(motors, dtype=float)
        if m.shape != (self.robots, 2):
            raise RigError(f"RobustSimRig.step: motors must have shape ({self.robots}, 2), got {m.shape}")
        return self._merge([(idx, rig.step(m[idx])) for idx, rig in self._groups])

    def poses(self) -> np.ndarray:
        out = np.zeros((self.robots, 3))
        for idx, rig in self._groups:
            out[idx] = rig.poses()
        return out

    def close(self) -> None:
        for _, rig in self._groups:
            rig.close()
        self._closed = True

    def _merge(self, parts) -> Observation:
        k = self._mask.shape[1]
        eyes = np.zeros((self.robots, k))
        touch = np.zeros((self.robots, 6))
        t = 0.0
        for idx, obs in parts:
            eyes[idx] = obs.eyes
            touch[idx] = obs.touch
            t = obs.time
        if k:
            q = self._levels - 1
            v = np.clip(self._gains * eyes + self._offsets, 0.0, 1.0)
            eyes = np.where(self._mask, np.rint(v * q) / q if self.noise else v, 0.0)
        return Observation(eyes, touch, t)
