"""The ``$`` system commands of the simulated grbl 1.1h (system.c ``system_execute_line``),
homing (``$H``) among them, and the setting store (settings.c). A mixin of
``sim.gantry.device.GrblDevice``: each command checks the state the firmware checks
(``$$`` refused in a cycle or hold, storing a setting or ``$#`` only when Idle or Alarm,
``$J=`` only when Idle or Jog) and answers with its bytes.
"""

from __future__ import annotations

import math

import numpy as np

from sim.gantry.homing import engaged, home_cycle
from sim.gantry.machine import VERSION, build_options, default_settings, format_setting, homed_position

HELP = "[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]"
UNLOCK = "[MSG:'$H'|'$X' to unlock]"


class SystemCommands:
    """``$`` commands and the homing cycle (see the module docstring)."""

    # ------------------------------------------------------------------ homing

    def _start_homing(self) -> None:
        out = home_cycle(self.config, self.settings, self._physical())
        self._state = "Home"
        self._homing = out
        self._after(out.duration, "homed")

    def _homing_done(self) -> None:
        out = self._homing
        self._homing = None
        scale = self._scale()
        if out.alarm is not None:
            self._offset = out.phys - self._pos * scale
            self._pins = engaged(self.config, self.settings, out.phys)
            self._alarm_now(out.alarm, then="homing")
            return
        self._pos = np.array([homed_position(self.config, self.settings, i) for i in range(3)])
        self._offset = out.phys - self._pos * scale
        self._pins = engaged(self.config, self.settings, out.phys)
        self._homed = True
        self._alarm = None
        if self._status_pending:                   # mc_homing_cycle runs the realtime check before its ok
            self._status_pending = False
            self._emit(self._status())
        self._state = "Idle"
        self._emit("ok")

    def _system(self, s: str) -> list[str]:
        """system.c ``system_execute_line``."""
        state = self._state_text()
        moving = state.startswith(("Run", "Hold"))
        if s == "$":
            return [HELP, "ok"]
        if s.startswith("$J"):
            if state not in ("Idle", "Jog"):
                return ["error:8"]
            if not s.startswith("$J="):
                return ["error:3"]
            return self._gcode(s[3:], jog=True)
        if s[1] in "$GCX":
            if len(s) != 2:
                return ["error:3"]
            if s == "$$":
                if moving:
                    return ["error:8"]
                return [f"${k}={format_setting(k, v)}" for k, v in sorted(self.settings.items())] + ["ok"]
            if s == "$G":
                return [self.gc.modes(), "ok"]
            if s == "$C":
                if self._state == "Check":
                    self._state = "Idle"
                    out = ["[MSG:Disabled]", "ok"]
                    for line in out:
                        self._emit(line)
                    self._do_reset()
                    return []
                if state != "Idle":
                    return ["error:8"]
                self._state = "Check"
                return ["[MSG:Enabled]", "ok"]
            if s == "$X":
                if self._state == "Alarm":
                    self._state = "Idle"
                    self._alarm = None
                    return ["[MSG:Caution: Unlocked]", "ok"]
                return ["ok"]
        if state not in ("Idle", "Alarm"):
            return ["error:8"]
        if s == "$#":
            return self.gc.parameters() + ["ok"]
        if s == "$H":
            if not self.settings[22]:
                return ["error:5"]
            self._start_homing()
            return []
        if s.startswith("$H"):
            return ["error:3"]
        if s == "$SLP":
            self._state = "Sleep"
            self.planner.clear()
            return ["ok", "[MSG:Sleeping]"]
        if s == "$I":
            return [VERSION, build_options(self.config), "ok"]
        if s.startswith("$RST="):
            what = s[5:]
            if what not in ("$", "#", "*"):
                return ["error:3"]
            if what in ("$", "*"):
                self.settings.update(default_settings(self.config))
            if what in ("#", "*"):
                self.gc.coord_data = [np.zeros(3) for _ in self.gc.coord_data]
                self.gc.g28, self.gc.g30 = np.zeros(3), np.zeros(3)
            self._emit("[MSG:Restoring defaults]", "ok")
            self._do_reset()
            return []
        if s == "$N":
            return [f"$N{i}={line}" for i, line in enumerate(self.startup_lines)] + ["ok"]
        if s.startswith("$N") and len(s) > 3 and s[2].isdigit() and s[3] == "=":
            if state != "Idle":
                return ["error:8"]
            n = int(s[2])
            if n >= len(self.startup_lines):
                return ["error:3"]
            self.startup_lines[n] = s[4:]
            return ["ok"]
        return self._store_setting(s)

    def _store_setting(self, s: str) -> list[str]:
        """settings.c ``settings_store_global_setting``."""
        key, sep, val = s[1:].partition("=")
        if not key.isdigit():
            return ["error:2"] if not sep else ["error:3"]
        if not sep:
            return ["error:3"]
        try:
            v = float(val)
        except ValueError:
            return ["error:2"]
        if not math.isfinite(v):
            return ["error:2"]
        k = int(key)
        if v < 0:
            return ["error:4"]
        if k not in self.settings:
            return ["error:3"]
        if k == 20 and v and not self.settings[22]:
            return ["error:10"]                    # soft limits need homing
        if 100 <= k <= 102:
            if v <= 0:
                return ["error:4"]
            i = k - 100                            # GRBL keeps the step count: MPos rescales, the carriage stays
            self._pos[i] *= self.settings[k] / v
        if k == 22 and not v:
            self.settings[20] = 0                  # disabling homing forces soft limits off
        self.settings[k] = float(int(v)) if k in (0, 1, 2, 3, 4, 5, 6, 10, 13, 20, 21, 22, 23, 30, 31, 32) else v
        return ["ok"]
