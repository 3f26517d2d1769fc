"""The sim-to-rig gap taken apart: a rig whose motion, eyes and touch come from different backends.

``SwapRig(motion, eyes=..., touch=...)`` steps the ``motion`` rig (a ``SimRig`` or a
``GantryRig``: its kinematics, noise and wall model decide the poses), then puts each
sense provider's body at those poses and reads the receptors and/or touch from it:
a ``Senses`` is another backend placed rather than driven (``sim.senses.SimSenses``:
the ray cast and the sim's touch at a given pose; ``GantrySenses`` here: the carriage
moved to the pose, a frame, the panorama's receptors, and the gantry's touch model). A
provider left out means the motion rig's own sense. What each body struck in a step
(``motion.struck``, the angle of the outward normal, NaN for nothing) is passed on, so
a touch model fed foreign motion still feels a strike.

Every provider is reset with the episode's own seed, so a composed episode is as
reproducible as a plain one. A motion rig whose eyes are replaced is reset blind when
``blind_motion`` (the gantry: no frame to grab per step); the sim keeps its eyes, so
its noise streams run exactly as in a plain sim episode. ``own_eyes`` keeps, per step,
the motion rig's own receptors beside the provider's, when both exist, so receptor
agreement is measured along the very path.
"""

from __future__ import annotations

import logging
from typing import Protocol, Sequence

import numpy as np

from rig.interface import Observation, Optics, RigBase, RigError

log = logging.getLogger(__name__)


class Senses(Protocol):
    """A backend that senses at poses it is given (``SwapRig``'s providers)."""

    robots: int

    def reset(self, scene, optics, poses: np.ndarray, *, seed=None) -> Observation: ...
    def sense(self, poses: np.ndarray, struck: np.ndarray) -> Observation: ...
    def close(self) -> None: ...


class GantrySenses:
    """A ``GantryRig`` as a sense provider: ``GantryRig.sense_at`` at every pose given.

    ``eyes`` False: only touch is wanted, so the rig is reset blind and not moved while
    it senses (the gantry's virtual touch is geometry; a touch board needs ``eyes`` or a
    moving carriage, so with a board the carriage always moves).
    """

    robots = 1

    def __init__(self, rig, *, eyes: bool = True) -> None:
        self.rig = rig
        self.eyes = bool(eyes)

    def reset(self, scene, optics, poses, *, seed=None) -> Observation:
        o = optics if self.eyes else Optics.blind()
        return self.rig.reset(scene, o, poses, seed=seed)

    def sense(self, poses: np.ndarray, struck: np.ndarray) -> Observation:
        move = self.eyes or getattr(self.rig, "touch_board", None) is not None
        return self.rig.sense_at(np.asarray(poses)[0], float(np.asarray(struck).reshape(-1)[0]), move=move)

    def close(self) -> None:
        self.rig.close()


class SwapRig(RigBase):
    """Motion from one rig, eyes and/or touch from ``Senses`` placed at its poses (module docstring)."""

    def __init__(self, motion, *, eyes: Senses | None = None, touch: Senses | None = None, blind_motion: bool = False,
                 name: str = "swap") -> None:
        for what, p in (("eyes", eyes), ("touch", touch)):
            if p is not None and p.robots != motion.robots:
                raise ValueError(f"{name}: the {what} provider senses {p.robots} robots, the motion rig drives {motion.robots}")
        self.motion, self.eyes_from, self.touch_from = motion, eyes, touch
        self.robots = motion.robots
        self.blind_motion = bool(blind_motion) and eyes is not None
        self.name = name
        self.own_eyes: list[np.ndarray] = []
        """Per observation, (robots, k) the motion rig's own receptors (only while it sees as well)."""
        self.sensed_eyes: list[np.ndarray] = []
        self._providers = [p for p in dict.fromkeys(x for x in (eyes, touch) if x is not None)]
        self._closed = False

    def reset(self, scene, optics: Optics | Sequence[Optics], poses: np.ndarray, *, seed=None) -> Observation:
        if self._closed:
            raise RigError(f"{self.name}: closed")
        mo = optics
        if self.blind_motion:
            mo = Optics.blind() if isinstance(optics, Optics) else [Optics.blind()] * len(optics)
        own = self.motion.reset(scene, mo, poses, seed=seed)
        p = self.motion.poses()
        sensed = {id(s): s.reset(scene, optics, p, seed=seed) for s in self._providers}
        self.own_eyes, self.sensed_eyes = [], []
        return self._merge(own, sensed)

    def step(self, motors: np.ndarray) -> Observation:
        if self._closed:
            raise RigError(f"{self.name}: closed")
        own = self.motion.step(motors)
        p = self.motion.poses()
        struck = np.asarray(getattr(self.motion, "struck", np.full(self.robots, np.nan)), dtype=float)
        sensed = {id(s): s.sense(p, struck) for s in self._providers}
        return self._merge(own, sensed)

    def poses(self) -> np.ndarray:
        return self.motion.poses()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for part in [self.motion, *self._providers]:
            try:
                part.close()
            except Exception as e:      # close every part whatever one of them does
                log.error("%s: closing %s: %s", self.name, type(part).__name__, e)

    def _merge(self, own: Observation, sensed: dict) -> Observation:
        eyes, touch = own.eyes, own.touch
        if self.eyes_from is not None:
            eyes = sensed[id(self.eyes_from)].eyes
            self.sensed_eyes.append(np.array(eyes, dtype=float))
            if not self.blind_motion and own.eyes.shape == eyes.shape:
                self.own_eyes.append(np.array(own.eyes, dtype=float))
        if self.touch_from is not None:
            touch = sensed[id(self.touch_from)].touch
        return Observation(np.asarray(eyes, dtype=float), np.asarray(touch, dtype=float), own.time)
