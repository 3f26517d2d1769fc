"""The touch mapping: which board channel is which sensor round the mirror, and its threshold.

The user presses each sensor of a layout in turn (``rig calibrate touch`` prompts); here
are the pure parts: rest levels from readings with nothing pressed, the one channel a
press moved (``find_press``), and the ``[[touch.channels]]`` from the presses (threshold
half-way between rest and pressed, ``invert`` where pressing lowers the reading).
``wait_for_press`` / ``wait_for_release`` poll a board (any ``read() -> array``) on a
clock until a press holds steady or all channels are back at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from rig.gantry.calibration import CalibrationError, TouchCalibration, TouchChannel

STEP = "touch"


@dataclass(frozen=True)
class Sensor:
    """A sensor's place on the body: its kind and machine-frame bearing (rad) round the mirror."""

    kind: str
    angle: float

    def __post_init__(self) -> None:
        if self.kind not in ("bumper", "whisker"):
            raise ValueError(f"sensor kind must be bumper or whisker, got {self.kind!r}")

    def describe(self) -> str:
        return f"the {self.kind} at {math.degrees(self.angle) % 360:.0f} deg"


DEFAULT_LAYOUT = "bumper@0,bumper@90,bumper@180,bumper@270,whisker@40,whisker@-40,whisker@140,whisker@-140"


def parse_layout(text: str) -> tuple[Sensor, ...]:
    """``"bumper@0,whisker@40,..."`` (bearings in degrees) → sensors; errors name the bad item."""
    out = []
    for item in (t.strip() for t in text.split(",")):
        kind, sep, deg = item.partition("@")
        try:
            if not sep:
                raise ValueError
            out.append(Sensor(kind.strip(), math.radians(float(deg))))
        except ValueError:
            raise CalibrationError(f"touch layout item {item!r}: expected KIND@DEGREES with KIND bumper or whisker", STEP) from None
    if not out:
        raise CalibrationError("the touch layout is empty", STEP)
    return tuple(out)


@dataclass(frozen=True)
class Press:
    channel: int
    rest: float        # the channel's reading with nothing pressed
    pressed: float     # its reading while pressed


def rest_levels(readings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation of each channel over readings (n, channels) with nothing pressed."""
    r = np.asarray(readings, dtype=float)
    if r.ndim != 2 or r.shape[0] < 2 or r.shape[1] < 1:
        raise CalibrationError(f"need at least two readings of the board at rest, got shape {r.shape}", STEP)
    return r.mean(axis=0), r.std(axis=0)


def moved(reading: np.ndarray, rest: np.ndarray, noise: np.ndarray, min_delta: float) -> np.ndarray:
    """Channels whose reading left its rest level: by ``min_delta`` and by six times its noise."""
    delta = np.abs(np.asarray(reading, float) - rest)
    return np.flatnonzero(delta >= np.maximum(min_delta, 6.0 * noise))


def find_press(readings: np.ndarray, rest: np.ndarray, noise: np.ndarray, min_delta: float = 50.0) -> Press | None:
    """The one channel that readings (m, channels) taken during a press moved, or None if none did."""
    r = np.asarray(readings, dtype=float)
    level = np.median(r, axis=0)
    chans = moved(level, rest, noise, min_delta)
    if chans.size == 0:
        return None
    if chans.size > 1:
        raise CalibrationError(f"channels {', '.join(map(str, chans))} changed together: press one sensor at a time", STEP)
    c = int(chans[0])
    return Press(c, float(rest[c]), float(level[c]))


def _poll(read: Callable[[], np.ndarray], clock, timeout: float, poll: float, done):
    deadline = clock.now() + timeout
    while True:
        v = np.asarray(read(), dtype=float)
        out = done(v)
        if out is not None:
            return out
        if clock.now() >= deadline:
            return None
        clock.sleep(poll)


def wait_for_press(read: Callable[[], np.ndarray], clock, rest: np.ndarray, noise: np.ndarray, *, timeout: float = 30.0,
                   settle: int = 5, poll: float = 0.02, min_delta: float = 50.0) -> Press:
    """Poll until one channel has stayed pressed for ``settle`` readings; the press (median level)."""
    held: list[np.ndarray] = []

    def done(v):
        if v.shape != rest.shape:
            raise CalibrationError(f"the board gave {v.size} channels, {rest.size} at rest", STEP)
        chans = moved(v, rest, noise, min_delta)
        if chans.size == 1 and (not held or moved(held[-1], rest, noise, min_delta).tolist() == chans.tolist()):
            held.append(v)
        else:
            held.clear()
        return find_press(np.array(held), rest, noise, min_delta) if len(held) >= settle else None

    p = _poll(read, clock, timeout, poll, done)
    if p is None:
        raise CalibrationError(f"no press seen on any channel within {timeout:g} s", STEP)
    return p


def wait_for_release(read: Callable[[], np.ndarray], clock, rest: np.ndarray, noise: np.ndarray, *, timeout: float = 30.0,
                     poll: float = 0.02, min_delta: float = 50.0) -> None:
    """Poll until every channel is back at rest."""
    if _poll(read, clock, timeout, poll, lambda v: True if moved(v, rest, noise, min_delta).size == 0 else None) is None:
        raise CalibrationError(f"a sensor still reads pressed after {timeout:g} s: release it", STEP)


def touch_calibration(layout: Sequence[Sensor], presses: Sequence[Press]) -> TouchCalibration:
    """The ``[touch]`` section: sensor i of ``layout`` is the channel of ``presses[i]``."""
    if len(layout) != len(presses):
        raise CalibrationError(f"{len(presses)} presses for {len(layout)} sensors", STEP)
    seen: dict[int, int] = {}
    for i, p in enumerate(presses):
        if p.channel in seen:
            raise CalibrationError(f"{layout[i].describe()} and {layout[seen[p.channel]].describe()} both moved channel "
                                   f"{p.channel}; press each sensor once, in the order asked", STEP)
        seen[p.channel] = i
    chans = tuple(TouchChannel(channel=p.channel, angle=float(s.angle), kind=s.kind,
                               threshold=int(round((p.rest + p.pressed) / 2)), invert=bool(p.pressed < p.rest))
                  for s, p in zip(layout, presses))
    return TouchCalibration(chans)
