"""GRBL 1.1's replies: its error and alarm codes, the exceptions they raise, and status reports.

``parse_status`` reads ``<State|MPos:...|...>`` exactly (every field interface.md lists);
``tolerant`` also keeps the well-formed extra fields of derivatives such as grblHAL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rig.interface import RigError

ERROR_CODES = {
    1: "expected command letter", 2: "bad number format", 3: "invalid $ statement", 4: "negative value",
    5: "homing not enabled", 6: "step pulse too short", 7: "EEPROM read fail", 8: "not idle",
    9: "G-code locked out during alarm or jog", 10: "soft limits need homing", 11: "line overflow",
    12: "step rate too high", 13: "safety door open", 14: "startup line too long",
    15: "jog target exceeds machine travel", 16: "invalid jog command", 17: "laser mode needs PWM",
    20: "unsupported G-code command", 21: "modal group violation", 22: "feed rate undefined",
    23: "command needs an integer", 24: "two commands need the same axis", 25: "repeated word",
    26: "no axis words", 27: "line number out of range", 28: "missing P or L value", 29: "no G59.x",
    30: "G53 needs G0 or G1", 31: "axis words not used", 32: "G2/G3 need a plane axis",
    33: "invalid motion target", 34: "arc radius error", 35: "G2/G3 need offsets", 36: "unused words",
    37: "G43.1 needs one axis", 38: "tool number too large",
}
ALARM_CODES = {
    0: "homing required", 1: "hard limit", 2: "soft limit", 3: "abort during cycle", 4: "probe fail",
    5: "probe fail", 6: "homing fail: reset", 7: "homing fail: safety door", 8: "homing fail: pull-off",
    9: "homing fail: no limit switch", 10: "homing fail: dual axis",
}


class GrblError(RigError):
    """GRBL answered a line with ``error:N``."""

    def __init__(self, code: int, line: str, port: str) -> None:
        self.code, self.line = code, line
        super().__init__(f"{port}: GRBL error:{code} ({ERROR_CODES.get(code, 'unknown error')}) in reply to {line!r}")


ALARM_HINTS = {
    1: "a limit switch tripped; reset, then with $21=0 and $X move the carriage off it, set $21=1 and home ($H)",
    2: "a target outside GRBL's machine space; check the coordinate convention ($23, force-origin) and the calibration",
    8: "a limit switch stayed pressed after the pull-off: the carriage may sit on a far limit switch (one pin per axis); "
       "move it off (or $21=0, $X, jog off, $21=1) and home again",
    9: "homing found no limit switch within 1.5 x $130-$132: check the switches, $23 and $130-$132",
}
CRITICAL_ALARMS = (1, 2)
"""ALARM:1/2 lock the firmware until a reset, which it hears only after ``[MSG:Reset to continue]`` (protocol.c)."""


class GrblAlarm(RigError):
    """GRBL raised ``ALARM:N``: motion has stopped and the machine needs a reset."""

    def __init__(self, code: int | None, port: str) -> None:
        self.code = code
        self.name = ALARM_CODES.get(code, "unknown alarm") if code is not None else "alarm state"
        tag = f"ALARM:{code} {self.name}" if code is not None else "Alarm state"
        hint = ALARM_HINTS.get(code)
        super().__init__(f"{port}: {tag}" + (f" ({hint})" if hint else ""))


class GrblTimeout(RigError):
    """A reply or a motion did not come before its deadline."""


class GrblPortError(RigError):
    """The serial port failed (unplugged, closed, I/O error)."""


class GrblProtocolError(RigError):
    """A reply that is not GRBL 1.1 (garbled bytes, an unexpected reset)."""


# ---------------------------------------------------------------------------- status


@dataclass(frozen=True)
class GrblStatus:
    """One status report ``<State|MPos:...|...>``, every field GRBL 1.1 may send."""

    state: str
    substate: int | None = None
    mpos: tuple[float, ...] | None = None
    wpos: tuple[float, ...] | None = None
    wco: tuple[float, ...] | None = None
    planner_free: int | None = None       # Bf: planner blocks available
    rx_free: int | None = None            # Bf: receive-buffer bytes available
    line: int | None = None               # Ln
    feed: float | None = None             # F or FS
    spindle: float | None = None          # FS
    pins: str = ""                        # Pn
    overrides: tuple[int, int, int] | None = None   # Ov: feed, rapid, spindle %
    accessories: str = ""                 # A
    raw: str = ""
    extra: tuple[tuple[str, str], ...] = ()   # fields of GRBL derivatives (grblHAL's WCS, H, MPG, ...), kept as text

    @property
    def idle(self) -> bool:
        return self.state == "Idle"

    def position(self, wco: tuple[float, ...] | None = None) -> tuple[float, ...]:
        """Machine position: MPos, or WPos + WCO (this report's or the last one seen)."""
        if self.mpos is not None:
            return self.mpos
        off = self.wco or wco or (0.0,) * len(self.wpos or ())
        return tuple(w + o for w, o in zip(self.wpos or (), off))


STATES = ("Idle", "Run", "Hold", "Jog", "Alarm", "Door", "Check", "Home", "Sleep")
DERIVATIVE_STATES = ("Tool",)
"""grblHAL's extra state (a tool change); a derivative's report is otherwise GRBL 1.1's."""


def parse_status(text: str, tolerant: bool = False) -> GrblStatus:
    """Parse ``<Idle|MPos:1.000,2.000,0.000|FS:0,0|...>``; raises ValueError on anything else.

    ``tolerant`` (a GRBL derivative such as grblHAL): well-formed fields this client does
    not know (``Key:value``, the key letters only) are kept in ``extra``, and more than
    three axes are accepted; what the client relies on (state, position) is still checked."""
    if not (text.startswith("<") and text.endswith(">")):
        raise ValueError(f"not a status report: {text!r}")
    parts = text[1:-1].split("|")
    state, _, sub = parts[0].partition(":")
    if state not in STATES and not (tolerant and state in DERIVATIVE_STATES):
        raise ValueError(f"unknown state {parts[0]!r} in {text!r}")
    if sub and not sub.isdigit():
        raise ValueError(f"bad substate {parts[0]!r} in {text!r}")
    kw: dict = {"state": state, "substate": int(sub) if sub else None, "raw": text}
    extra: list[tuple[str, str]] = []

    def nums(v: str) -> tuple[float, ...]:
        out = tuple(float(x) for x in v.split(","))
        if not all(math.isfinite(x) for x in out):  # float() takes "nan" and "inf": a garbled report
            raise ValueError(f"non-finite position {v!r}")
        return out

    for p in parts[1:]:
        key, sep, val = p.partition(":")
        if not sep:
            raise ValueError(f"bad field {p!r} in {text!r}")
        if key == "MPos":
            kw["mpos"] = nums(val)
        elif key == "WPos":
            kw["wpos"] = nums(val)
        elif key == "WCO":
            kw["wco"] = nums(val)
        elif key == "Bf":
            b, r = val.split(",")
            kw["planner_free"], kw["rx_free"] = int(b), int(r)
        elif key == "Ln":
            kw["line"] = int(val)
        elif key == "F":
            kw["feed"] = float(val)
        elif key == "FS":
            f, s = val.split(",")
            kw["feed"], kw["spindle"] = float(f), float(s)
        elif key == "Pn":
            kw["pins"] = val
        elif key == "Ov":
            o = tuple(int(x) for x in val.split(","))
            if len(o) != 3:
                raise ValueError(f"bad Ov field in {text!r}")
            kw["overrides"] = o
        elif key == "A":
            kw["accessories"] = val
        elif tolerant and key.isalpha() and key[:1].isupper():
            extra.append((key, val))
        else:
            raise ValueError(f"unknown field {key!r} in {text!r}")
    if "mpos" not in kw and "wpos" not in kw:
        raise ValueError(f"no MPos or WPos in {text!r}")
    pos = kw.get("mpos") or kw.get("wpos")
    if len(pos) < 2 or (not tolerant and len(pos) > 3):
        raise ValueError(f"a position of {len(pos)} axes in {text!r}")
    return GrblStatus(**kw, extra=tuple(extra))
