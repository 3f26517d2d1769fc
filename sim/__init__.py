"""The simulated world: SimRig and the simulated gantry hardware."""
