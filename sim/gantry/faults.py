"""Injected faults of the simulated gantry: which are active, and firing them when due.

A mixin of ``sim.gantry.device.GrblDevice`` (``faults``, ``_t``, ``_n_lines`` and the
device's state): a ``sim.gantry.machine.Fault`` fires at a line count or a clock time and
then drops or garbles bytes, stalls the carriage, pulls the cable, answers an error,
slows the answers, or raises a spontaneous alarm.
"""

from __future__ import annotations

import numpy as np

from sim.gantry.machine import Fault


class FaultInjection:
    """Fault bookkeeping (see the module docstring)."""

    def _active(self, kind: str, direction: str | None = None) -> Fault | None:
        for f in self.faults:
            if f.kind == kind and f.fired_at is not None and (direction is None or f.direction == direction):
                return f
        return None

    def _fire(self) -> None:
        for f in self.faults:
            if f.fired_at is not None:
                continue
            due = (f.at_line is None and f.at_time is None) or (f.at_line is not None and self._n_lines >= f.at_line) \
                or (f.at_time is not None and self._t >= f.at_time)
            if not due:
                continue
            f.fired_at = self._t
            self._rng = np.random.default_rng(f.seed)
            if f.kind == "stall":
                self._stalled = True
            elif f.kind == "disconnect":
                self.connected = False
            elif f.kind == "error":
                self._error_next = f.code
            elif f.kind == "slow":
                self._slow = f.delay
            elif f.kind == "alarm" and not self._busy and not self._critical:
                if f.code == 1:
                    self._pins = "X"
                self._alarm_now(f.code)
