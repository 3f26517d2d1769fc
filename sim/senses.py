"""The sim as a sense provider for ``rig.swap.SwapRig``: the ray cast and the sim's touch at given poses.

``SimSenses(SimRig(n))`` is reset like the rig (the episode's scene, optics, start and
seed) and then, each step, puts its bodies at the poses another backend's motion gave
and reads there: the receptors of ``sim.vision`` (with the sim's noise and levels, from
its own stream) and the touch of ``sim.touch``/``sim.obstacles``, a strike given by
angle (``struck``, NaN for none) counting for the bumper on its side as in the sim.
The rig is only placed, never driven, so its drive and wall model play no part.
"""

from __future__ import annotations

import numpy as np

from rig.interface import Observation, RigError
from sim.collision import BLOCK, NONE, Impact
from sim.physics import wrap
from sim.rig import SimRig
from sim.touch import touch_sensors


class SimSenses:
    """A ``SimRig`` placed at the poses it is given (module docstring)."""

    def __init__(self, rig: SimRig) -> None:
        self.rig = rig
        self.robots = rig.robots

    def reset(self, scene, optics, poses, *, seed=None) -> Observation:
        return self.rig.reset(scene, optics, poses, seed=seed)

    def sense(self, poses: np.ndarray, struck: np.ndarray) -> Observation:
        r = self.rig
        if r._scene is None:
            raise RigError("SimSenses.sense before reset")
        p = np.array(poses, dtype=float).reshape(r.robots, 3)
        p[:, 2] = wrap(p[:, 2])
        s = np.asarray(struck, dtype=float).reshape(r.robots)
        hit = np.isfinite(s)
        impact = Impact(kind=np.where(hit, BLOCK, NONE).astype(np.int8), normal=np.where(hit, s, 0.0),
                        heading=p[:, 2].copy(), speed=np.zeros(r.robots))
        r._poses = p
        r._steps += 1
        touch = touch_sensors(r._scene.arena, p, r.params, impact)
        if r._obstacles is not None:
            r._obstacles.place(r.time)
            touch = np.maximum(touch, r._obstacles.touch(p))
        return Observation(r._eyes(), touch, r.time)

    def close(self) -> None:
        self.rig.close()
