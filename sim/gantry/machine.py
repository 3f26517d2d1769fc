"""The simulated machine's build, settings and geometry, its clocks, and injectable faults.

Geometry follows grbl 1.1h's ``limits.c``: ``$23`` (homing direction mask) picks the end
each axis homes to, and the build option ``HOMING_FORCE_SET_ORIGIN`` (``Z`` in ``$I``'s
``[OPT:]``) picks what homing sets the position to. Machine space is then [−travel, 0]
(the default, either direction) or, with force-origin, [0, travel] on an axis homing to
its negative end and [−travel, 0] on one homing to its positive end
(``system_check_travel_limits``). The *table frame* used here for the carriage's physical
position is [0, travel] on each axis whatever the convention, so a camera or a bench sees
the same table on every machine.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

BANNER = "Grbl 1.1h ['$' for help]"
VERSION = "[VER:1.1h.20190825:]"
RX_BUFFER = 128
PLANNER_BLOCKS = 15
ALARM_DELAY = 0.5
"""s: ``report_alarm_message`` (report.c) waits ``delay_ms(500)`` after every ``ALARM:N`` line."""


class SimClock:
    """Simulated time: ``sleep`` advances it at once. Thread-safe."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)
        self._lock = threading.Lock()

    def now(self) -> float:
        return self._t

    def sleep(self, dt: float) -> None:
        if dt > 0:
            with self._lock:
                self._t += dt

    advance = sleep


class RealClock:
    """Wall-clock time (monotonic), optionally running ``scale`` times faster for the device."""

    def __init__(self, scale: float = 1.0) -> None:
        self.scale = float(scale)
        self._t0 = time.monotonic()

    def now(self) -> float:
        return (time.monotonic() - self._t0) * self.scale

    def sleep(self, dt: float) -> None:
        if dt > 0:
            time.sleep(dt / self.scale)


@dataclass(frozen=True)
class MachineConfig:
    """The simulated machine's build and settings (GRBL ``$`` numbers in comments)."""

    travel: tuple[float, float, float] = (600.0, 600.0, 100.0)        # $130-$132 mm
    steps_per_mm: tuple[float, float, float] = (80.0, 80.0, 400.0)    # $100-$102
    max_rate: tuple[float, float, float] = (6000.0, 6000.0, 1000.0)   # $110-$112 mm/min
    accel: tuple[float, float, float] = (800.0, 800.0, 100.0)         # $120-$122 mm/s^2
    soft_limits: bool = True                                          # $20 (forced off with $22=0, as settings.c does)
    hard_limits: bool = True                                          # $21
    homing: bool = True                                               # $22
    homing_dir_mask: int = 0                                          # $23: bit set = that axis homes to its negative end
    homing_feed: float = 25.0                                         # $24 mm/min
    homing_seek: float = 3000.0                                       # $25 mm/min
    homing_debounce: float = 250.0                                    # $26 ms
    pull_off: float = 1.0                                             # $27 mm
    force_origin: bool = False                                        # build option HOMING_FORCE_SET_ORIGIN ("Z" in [OPT:])
    report_mask: int = 1                                              # $10: 1 MPos, 2 buffer
    start_position: tuple[float, float, float] = (300.0, 300.0, 50.0)  # table frame mm, where the carriage is at power-up
    tick: float = 0.002                                               # s, motion integration step
    true_steps_per_mm: tuple[float, float, float] | None = None       # the motors' real steps per mm (None: = $100-$102)
    limit_switches: tuple[float, float, float] | None = None          # mm from the home switch to the far switch (None: travel + pull-off + 1)
    far_switches: bool = True                                         # a switch at the far end too, on the same pin (one pin per axis)

    def __post_init__(self) -> None:
        if not 0 <= self.homing_dir_mask <= 7:
            raise ValueError(f"homing_dir_mask must be 0..7, got {self.homing_dir_mask}")


def default_settings(c: MachineConfig) -> dict[int, float]:
    """``$$`` at power-up for ``c`` (the EEPROM's contents)."""
    return {
        0: 10, 1: 25, 2: 0, 3: 0, 4: 0, 5: 0, 6: 0, 10: c.report_mask, 11: 0.010, 12: 0.002, 13: 0,
        20: int(c.soft_limits and c.homing), 21: int(c.hard_limits), 22: int(c.homing), 23: c.homing_dir_mask,
        24: c.homing_feed, 25: c.homing_seek, 26: c.homing_debounce, 27: c.pull_off, 30: 1000, 31: 0, 32: 0,
        **{100 + i: c.steps_per_mm[i] for i in range(3)}, **{110 + i: c.max_rate[i] for i in range(3)},
        **{120 + i: c.accel[i] for i in range(3)}, **{130 + i: c.travel[i] for i in range(3)},
    }


INT_SETTINGS = {0, 1, 2, 3, 4, 5, 6, 10, 13, 20, 21, 22, 23, 26, 30, 31, 32}


def format_setting(key: int, v: float) -> str:
    return str(int(v)) if key in INT_SETTINGS else f"{float(v):.3f}"


def build_options(c: MachineConfig) -> str:
    """``$I``'s option line: ``[OPT:V,15,128]``, with ``Z`` when built with force-origin (report.c)."""
    return f"[OPT:V{'Z' if c.force_origin else ''},15,128]"


def homes_negative(settings: dict[int, float], axis: int) -> bool:
    return bool(int(settings[23]) >> axis & 1)


def space_low(c: MachineConfig, settings: dict[int, float], axis: int) -> float:
    """The low end of machine space on ``axis``: 0 (force-origin, homing to −) or −travel."""
    if c.force_origin and homes_negative(settings, axis):
        return 0.0
    return -float(settings[130 + axis])


def homed_position(c: MachineConfig, settings: dict[int, float], axis: int) -> float:
    """MPos that homing sets after its pull-off (limits.c, end of ``limits_go_home``)."""
    if c.force_origin:
        return 0.0
    if homes_negative(settings, axis):
        return -float(settings[130 + axis]) + float(settings[27])
    return -float(settings[27])


def home_switch(c: MachineConfig, axis: int) -> float:
    """Table-frame position (mm) where the home switch trips, as the machine is built (its
    power-up settings): one pull-off beyond the homed position."""
    d = default_settings(c)
    t = homed_position(c, d, axis) - space_low(c, d, axis)
    return t - c.pull_off if homes_negative(d, axis) else t + c.pull_off


def far_switch(c: MachineConfig, axis: int) -> float | None:
    """Table-frame position of the far-end switch (same pin as the home switch), or None."""
    if not c.far_switches:
        return None
    home = home_switch(c, axis)
    span = c.limit_switches[axis] if c.limit_switches is not None else c.travel[axis] + c.pull_off + 1.0
    return home + span if c.homing_dir_mask >> axis & 1 else home - span


@dataclass
class Fault:
    """A fault to inject: ``kind`` in drop, garble, stall, disconnect, error, slow, alarm.

    It fires when the device has received ``at_line`` lines or at clock time ``at_time``
    (whichever is given; neither = at once). ``direction`` ("out" device→host, "in")
    and ``probability`` (per line out, per byte in) apply to drop and garble; ``code``
    to error and alarm; ``delay`` (s) to slow.
    """

    kind: str
    at_line: int | None = None
    at_time: float | None = None
    direction: str = "out"
    probability: float = 1.0
    code: int = 1
    delay: float = 1.0
    seed: int = 0
    fired_at: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("drop", "garble", "stall", "disconnect", "error", "slow", "alarm"):
            raise ValueError(f"unknown fault kind {self.kind!r}")
        if self.direction not in ("in", "out"):
            raise ValueError(f"fault direction must be 'in' or 'out', got {self.direction!r}")


class DeviceDisconnected(OSError):
    """The simulated USB cable was pulled."""
