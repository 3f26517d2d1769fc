"""Limit switches and the homing cycle of the simulated gantry (grbl 1.1h ``limits.c``).

Each axis has one limit pin shared by its home switch and, optionally, its far switch
(typical boards wire both ends of an axis to one input). Positions here are the table
frame of ``sim.gantry.machine`` (mm, [0, travel] is machine space). The homing cycle
(``limits_go_home``): seek the home switch at ``$25`` (ALARM:9 if it does not trip within
1.5 × the largest ``$13x``), pull off ``$27`` (ALARM:8 if the pin is still active: the
carriage sat on the far switch, or deeper in the home switch than the pull-off), locate
at ``$24``, pull off again; then the position is set by the convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.gantry.machine import MachineConfig, far_switch, home_switch, homes_negative

SEARCH_SCALAR = 1.5      # HOMING_AXIS_SEARCH_SCALAR


def switches(c: MachineConfig) -> tuple[tuple[float, float | None, bool], ...]:
    """Per axis (home switch, far switch or None, homes to its negative end) in the table frame."""
    return tuple((home_switch(c, i), far_switch(c, i), bool(c.homing_dir_mask >> i & 1)) for i in range(3))


def engaged(c: MachineConfig, settings: dict, phys: np.ndarray, sw=None) -> str:
    """The axes whose limit pin is active at table-frame position ``phys`` ("XY", ...)."""
    out = ""
    for i, (h, f, neg) in enumerate(sw or switches(c)):
        on = phys[i] <= h if neg else phys[i] >= h
        if f is not None:
            on = on or (phys[i] >= f if neg else phys[i] <= f)
        if on:
            out += "XYZ"[i]
    return out


@dataclass(frozen=True)
class HomingOutcome:
    duration: float              # s until the cycle ends (or fails)
    alarm: int | None            # None: homed; 8 pull-off failed; 9 switch not found
    phys: np.ndarray             # table-frame position where the carriage ends


def home_cycle(c: MachineConfig, settings: dict, phys: np.ndarray) -> HomingOutcome:
    """The whole $H cycle, all axes at once, from ``phys``."""
    seek, feed = settings[25] / 60.0, settings[24] / 60.0
    pull, debounce = float(settings[27]), settings[26] / 1000.0
    search = SEARCH_SCALAR * max(settings[130 + i] for i in range(3))
    out = np.asarray(phys, float).copy()
    times = []
    for i in range(3):
        d = -1.0 if homes_negative(settings, i) else 1.0          # $23: the direction it seeks in
        built = -1.0 if c.homing_dir_mask >> i & 1 else 1.0
        h = home_switch(c, i) if d == built else far_switch(c, i)   # a wrong $23 seeks the far switch (same pin)
        if h is None:
            out[i] += d * search
            return HomingOutcome(search / seek, 9, out)
        on_pin = "XYZ"[i] in engaged(c, settings, out)
        gap = 0.0 if on_pin else max(0.0, (h - out[i]) * d)
        if gap > search:
            out[i] += d * search
            return HomingOutcome(search / seek, 9, out)
        stop = out[i] + d * gap
        backed = stop - d * pull
        probe = out.copy()
        probe[i] = backed
        if "XYZ"[i] in engaged(c, settings, probe):
            out[i] = backed
            return HomingOutcome(gap / seek + debounce + pull / seek, 8, out)
        out[i] = h - d * pull
        times.append(gap / seek + pull / seek + pull / feed + pull / seek + 4 * debounce)
    return HomingOutcome(max(times), None, out)
