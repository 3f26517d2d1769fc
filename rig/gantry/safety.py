"""What keeps the gantry safe whatever the controller does: soft limits and a watchdog.

``SoftLimits.clip`` is the last check before any target is written to the port: the
target actually sent is returned (LeRobot's ``ensure_safe_goal_position``), and a clip
is logged. ``Watchdog`` runs a thread that calls its ``on_expire`` once if the
controller stops calling ``step()`` for longer than ``timeout`` seconds (wall-clock:
it guards against a hung controller, not a slow machine). ``arm(grace)`` allows a longer
first wait (the first step after a reset, when a cold run compiles its kernels).
``absorb_interrupts`` holds off Ctrl-C while a stop sequence runs, so a second Ctrl-C
cannot cut it short (a reset mid-deceleration is ALARM:3 and loses the position).
"""

from __future__ import annotations

import logging
import math
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

import numpy as np

from rig.gantry.calibration import GantryCalibration

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SoftLimits:
    """The box (mm, machine X and Y) no target may leave."""

    lo: tuple[float, float]
    hi: tuple[float, float]

    @classmethod
    def from_calibration(cls, gantry: GantryCalibration) -> "SoftLimits":
        return cls(tuple(gantry.soft_min), tuple(gantry.soft_max))

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> bool:
        x, y = float(xy[0]), float(xy[1])
        return (math.isfinite(x) and math.isfinite(y) and self.lo[0] - tol <= x <= self.hi[0] + tol
                and self.lo[1] - tol <= y <= self.hi[1] + tol)

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance (mm) from points (..., 2) to the nearest side; negative outside."""
        xy = np.asarray(xy, dtype=float)
        return np.minimum.reduce([xy[..., 0] - self.lo[0], self.hi[0] - xy[..., 0], xy[..., 1] - self.lo[1], self.hi[1] - xy[..., 1]])

    def clip(self, xy: np.ndarray, fallback: np.ndarray | None = None) -> tuple[np.ndarray, bool]:
        """(the target to send, whether it had to be changed). A non-finite target becomes
        ``fallback`` (the last target sent) or the box's centre."""
        xy = np.asarray(xy, dtype=float)
        if not np.all(np.isfinite(xy)):
            safe = np.asarray(fallback if fallback is not None else [(self.lo[0] + self.hi[0]) / 2, (self.lo[1] + self.hi[1]) / 2], dtype=float)
            log.warning("non-finite gantry target %s replaced by %s", xy, safe)
            return self.clip(safe)[0], True
        out = np.array([min(max(xy[0], self.lo[0]), self.hi[0]), min(max(xy[1], self.lo[1]), self.hi[1])])
        changed = bool(np.any(out != xy[:2]))
        if changed:
            log.warning("gantry target (%.3f, %.3f) outside the soft limits, clipped to (%.3f, %.3f)", xy[0], xy[1], out[0], out[1])
        return out, changed


class Watchdog:
    """Calls ``on_expire(message)`` once if not kicked for ``timeout`` s while armed."""

    def __init__(self, timeout: float, on_expire: Callable[[str], None], name: str = "gantry") -> None:
        self.timeout = float(timeout)
        self.on_expire = on_expire
        self.name = name
        self.expired: str | None = None
        self._armed = False
        self._last = time.monotonic()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name=f"watchdog-{name}", daemon=True)
        if self.timeout > 0:
            self._thread.start()

    def arm(self, grace: float | None = None) -> None:
        """Start (or restart) the count: the controller must call again within ``timeout``
        (or, this once, within ``grace`` s if that is longer)."""
        with self._lock:
            self._last = time.monotonic() + max(0.0, (grace or 0.0) - self.timeout)
            self._armed = True

    def disarm(self) -> None:
        with self._lock:
            self._armed = False

    def stop(self) -> None:
        self.disarm()
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)

    def _run(self) -> None:
        period = min(0.05, self.timeout / 4)
        while not self._stop.wait(period):
            with self._lock:
                late = self._armed and time.monotonic() - self._last > self.timeout
                if late:
                    self._armed = False
            if late:
                self.expired = f"watchdog: the controller did not call step() for {self.timeout:g} s"
                log.info("%s: %s; stopping the gantry", self.name, self.expired)
                try:
                    self.on_expire(self.expired)
                except Exception as e:  # the stop itself failed: nothing more a thread can do
                    log.error("%s: watchdog stop failed: %s", self.name, e)


@contextmanager
def absorb_interrupts(what: str = "stopping the gantry"):
    """Within the block, Ctrl-C (SIGINT) is logged and ignored (main thread only; elsewhere a no-op).
    Yields a list that holds one entry per Ctrl-C absorbed."""
    caught: list[float] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum, frame):
        caught.append(time.monotonic())
        log.warning("Ctrl-C while %s: ignored until it has finished", what)

    try:
        old = signal.signal(signal.SIGINT, handler)
    except (ValueError, OSError):       # no signals here (an embedded interpreter)
        yield caught
        return
    try:
        yield caught
    finally:
        signal.signal(signal.SIGINT, old)
