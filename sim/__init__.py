"""The simulated world: SimRig and the simulated gantry hardware.

``SimRig`` drives n simulated robots in one scene (the paper's robot, §3.2); its
constants are one ``SimParams``. ``cast_rays`` and ``receptor_values`` are the ray
caster and photoreceptor sampling that SimRig (and the simulated gantry camera) use.
"""

from sim.physics import SimParams
from sim.rig import SimRig
from sim.vision import cast_rays, receptor_values

__all__ = ["SimParams", "SimRig", "cast_rays", "receptor_values"]
