"""Touch for the gantry robot: a touch board on its own serial port, or virtual touch.

Sensor meanings are the sim's (``sim.touch``, order ``TOUCH_SENSORS``): a bumper reads 1
when the body touches a wall (clearance ≤ radius + ``contact_gap``) or struck one this
step, at a point whose bearing from the heading is within ±90° (front) or beyond
(back); a whisker at ±``whisker_angle`` off the forward (backward) axis reads 1 when
its tip, ``radius + whisker_reach`` from the centre, lies outside the room.

``virtual_touch`` computes that from the scene's known geometry: the arena's walls and,
when given, the footprints of its solid objects (``rig.gantry.obstacles``, moving ones
placed at the scene time), as ``sim.obstacles`` does: a bumper feels an object within
``contact_gap`` of the body on its half (the bearing of the nearest point of the
object), a whisker when its tip lies inside an object.

The touch board line protocol (ASCII, ``\\n``-terminated, 115200 baud by default):

- host ``?`` → board ``T v0 v1 ... vN-1``: the raw reading (0–1023) of every channel;
- host ``I`` → board ``ID <name> <version>``;
- the board answers anything it cannot do with ``E <message>``.

Its sensors sit at fixed bearings round the mirror, which never turns; the calibration's
``[[touch.channels]]`` give each channel's machine-frame angle, kind (bumper or whisker),
threshold and polarity, and ``TouchBoard.read`` turns them into the six sensors by the
virtual heading: a pressed bumper channel counts for the front bumper if it lies
within ±90° of the heading, else the back; each whisker takes the whisker channel
nearest its bearing. Sensors a board does not provide (no whisker channels) fall back
to virtual touch.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from rig.gantry.calibration import TouchCalibration
from rig.gantry.obstacles import Footprints, arena_contact
from rig.interface import RigError, RobotParams
from rig.scene import Arena

log = logging.getLogger(__name__)

CONTACT_GAP = 0.002
"""m: a body this close to a wall touches it (the sim's ``SimParams.contact_gap``)."""


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def whisker_bearings(params: RobotParams) -> np.ndarray:
    a = params.whisker_angle
    return np.array([a, -a, math.pi - a, -(math.pi - a)])


def walls(arena: Arena, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clearance of (x, y) from each wall (negative outside) and the walls' outward normals."""
    return arena_contact(arena, np.stack(np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float)), axis=-1))


def body_clearance(arena: Arena, xy: np.ndarray, radius: float) -> np.ndarray:
    """Gap (m) between a body of ``radius`` at ``xy`` (..., 2) and the nearest wall."""
    clear, _, _ = walls(arena, xy[..., 0], xy[..., 1])
    return clear.min(axis=0) - radius


def virtual_touch(arena: Arena, pose: np.ndarray, params: RobotParams, struck_normal: float | None = None, *,
                  objects: Footprints | None = None, time: float = 0.0) -> np.ndarray:
    """The six touch readings of a body at ``pose`` (x, y, heading); ``struck_normal`` is the
    angle of the direction from the body to what it was stopped at this step (a wall's
    outward normal), if any; ``objects`` the scene's solid footprints, placed at ``time``."""
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    out = np.zeros(6)
    clear, nx, ny = walls(arena, np.array([x]), np.array([y]))
    touching = clear[:, 0] <= params.radius + CONTACT_GAP
    ahead = np.abs(_wrap(np.arctan2(ny[:, 0], nx[:, 0]) - th)) <= math.pi / 2
    out[0] = np.any(touching & ahead)
    out[1] = np.any(touching & ~ahead)
    has_objects = objects is not None and len(objects) > 0
    if has_objects:
        d, onx, ony = objects.contact(np.array([x, y]), time)
        near = d <= params.radius + CONTACT_GAP
        o_ahead = np.abs(_wrap(np.arctan2(-ony, -onx) - th)) <= math.pi / 2    # towards the object
        out[0] = max(out[0], float(np.any(near & o_ahead)))
        out[1] = max(out[1], float(np.any(near & ~o_ahead)))
    if struck_normal is not None:
        front = abs(float(_wrap(struck_normal - th))) <= math.pi / 2
        out[0 if front else 1] = 1.0
    reach = params.radius + params.whisker_reach
    b = th + whisker_bearings(params)
    tips = np.stack([x + reach * np.cos(b), y + reach * np.sin(b)], axis=-1)     # (4, 2)
    tip, _, _ = walls(arena, tips[:, 0], tips[:, 1])
    felt = tip.min(axis=0) < 0
    if has_objects:
        felt |= objects.clearance(tips, time) < 0
    out[2:] = felt
    return out


class TouchBoard:
    """The touch board on ``transport`` (pyserial-like), read with a deadline on ``clock``."""

    def __init__(self, transport, calibration: TouchCalibration, clock, *, port: str = "touch", timeout: float = 0.5) -> None:
        self.transport, self.cal, self.clock, self.port, self.timeout = transport, calibration, clock, port, timeout
        self._rx = bytearray()
        chans = calibration.channels
        self._bumpers = [c for c in chans if c.kind == "bumper"]
        self._whiskers = [c for c in chans if c.kind == "whisker"]
        self.has_whiskers = bool(self._whiskers)
        self.has_bumpers = bool(self._bumpers)

    def _ask(self, what: bytes, prefix: str) -> str:
        try:
            self.transport.write(what + b"\n")
            deadline = self.clock.now() + self.timeout
            while True:
                n = self.transport.in_waiting
                if n:
                    self._rx += self.transport.read(n)
                i = self._rx.find(b"\n")
                if i >= 0:
                    line = bytes(self._rx[:i]).decode("ascii", errors="replace").strip()
                    del self._rx[: i + 1]
                    if line.startswith("E "):
                        raise RigError(f"touch board {self.port}: {line[2:]}")
                    if line.startswith(prefix):
                        return line
                    raise RigError(f"touch board {self.port}: unexpected reply {line!r}")
                if self.clock.now() >= deadline:
                    raise RigError(f"touch board {self.port}: no reply to {what.decode()!r} within {self.timeout:g} s")
                self.clock.sleep(0.001)
        except RigError:
            raise
        except Exception as e:
            raise RigError(f"touch board {self.port}: lost the port: {e}") from None

    def identify(self) -> str:
        return self._ask(b"I", "ID ")[3:]

    def raw(self) -> np.ndarray:
        """The raw reading of every channel."""
        line = self._ask(b"?", "T")
        try:
            return np.array([int(v) for v in line[1:].split()], dtype=float)
        except ValueError:
            raise RigError(f"touch board {self.port}: garbled reading {line!r}") from None

    def read(self, heading: float, params: RobotParams) -> np.ndarray:
        """The six sensors for a robot whose virtual heading is ``heading`` (machine frame);
        NaN where the board has no channel for a sensor (the caller fills those in)."""
        raw = self.raw()
        need = max((c.channel for c in self.cal.channels), default=-1)
        if raw.size <= need:
            raise RigError(f"touch board {self.port}: {raw.size} channels, the calibration uses channel {need}")
        out = np.full(6, np.nan)

        def pressed(c) -> bool:
            return bool((raw[c.channel] >= c.threshold) != c.invert)

        if self._bumpers:
            out[0] = out[1] = 0.0
            for c in self._bumpers:
                if pressed(c):
                    out[0 if abs(float(_wrap(c.angle - heading))) <= math.pi / 2 else 1] = 1.0
        if self._whiskers:
            angles = np.array([c.angle for c in self._whiskers])
            half = math.pi / len(self._whiskers)
            for i, w in enumerate(whisker_bearings(params)):
                d = np.abs(_wrap(angles - heading - w))
                j = int(np.argmin(d))
                out[2 + i] = float(pressed(self._whiskers[j])) if d[j] <= half else 0.0
        return out

    def close(self) -> None:
        try:
            self.transport.close()
        except Exception as e:
            log.debug("touch board %s: closing: %s", self.port, e)
