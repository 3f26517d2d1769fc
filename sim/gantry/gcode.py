"""The G-code subset of grbl 1.1h the simulated gantry parses, with its modal state and offsets.

Lines arrive as the firmware's protocol loop leaves them (spaces and comments removed,
upper case). ``GcodeState.parse`` returns either an error code (the firmware's
``error:N``, gcode.c's checks) or a ``Action`` saying what to do: a motion to a
machine-coordinate target, a dwell, an offset change (which waits for the planner to
empty first, as ``FORCE_BUFFER_SYNC_DURING_WCO_CHANGE`` and the EEPROM write of G10 do),
or nothing. Work offsets: G54–G59 (``G10 L2``/``L20``, kept in EEPROM), G92/G92.1
(cleared on reset, gcode.h: "Non-persistent. Cleared upon reset and boot"); G53 moves in
machine coordinates for one block. WCO = the selected G5x + G92.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

COORD_NAMES = (54, 55, 56, 57, 58, 59)


@dataclass
class Action:
    kind: str                          # move | dwell | sync | none
    target: np.ndarray | None = None   # machine mm (move)
    rapid: bool = False
    feed: float = 0.0                  # mm/s (move), inf for rapid
    seconds: float = 0.0               # dwell


@dataclass
class GcodeState:
    """Modal state (gc_state.modal) and the coordinate data."""

    motion: int = 0
    distance: int = 90
    units: int = 21
    feed: float = 0.0                  # mm/s
    coord: int = 0                     # index into COORD_NAMES
    coord_data: list = field(default_factory=lambda: [np.zeros(3) for _ in COORD_NAMES])
    g28: np.ndarray = field(default_factory=lambda: np.zeros(3))
    g30: np.ndarray = field(default_factory=lambda: np.zeros(3))
    g92: np.ndarray = field(default_factory=lambda: np.zeros(3))
    line_number: int | None = None

    def reset(self) -> None:
        """``gc_init`` on a soft reset: modes to defaults, G92 cleared, G54 selected; EEPROM data kept."""
        self.motion, self.distance, self.units, self.coord, self.feed = 0, 90, 21, 0, 0.0
        self.g92 = np.zeros(3)
        self.line_number = None

    def wco(self) -> np.ndarray:
        return self.coord_data[self.coord] + self.g92

    def modes(self) -> str:
        """``$G``: ``[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]``."""
        f = self.feed * 60 * (1 / 25.4 if self.units == 20 else 1)
        return f"[GC:G{self.motion} G{COORD_NAMES[self.coord]} G17 G{self.units} G{self.distance} G94 M5 M9 T0 F{f:g} S0]"

    def parameters(self) -> list[str]:
        """``$#`` (report.c ``report_ngc_parameters``)."""
        out = [f"[G{n}:{_xyz(v)}]" for n, v in zip(COORD_NAMES, self.coord_data)]
        out += [f"[G28:{_xyz(self.g28)}]", f"[G30:{_xyz(self.g30)}]", f"[G92:{_xyz(self.g92)}]", "[TLO:0.000]",
                "[PRB:0.000,0.000,0.000:0]"]
        return out

    def parse(self, s: str, position: np.ndarray, jog: bool = False):
        """Parse one block at planner ``position`` (machine mm): an int error code or an ``Action``."""
        words = _words(s)
        if isinstance(words, int):
            return words
        motion = None
        distance, units = self.distance, self.units
        feed = g53 = None
        g10 = g92 = None
        dwell = False
        axes: dict[str, float] = {}
        p = l_word = None
        coord = None
        seen: set[str] = set()
        for letter, value in words:
            if letter != "G":
                if letter in seen:
                    return 25                       # repeated word
                seen.add(letter)
            if letter == "G":
                g = round(value, 1)
                if g in (0.0, 1.0):
                    if jog:
                        return 16
                    motion = int(g)
                elif g == 4.0:
                    dwell = True
                elif g == 10.0:
                    g10 = True
                elif g == 53.0:
                    g53 = True
                elif g in (54.0, 55.0, 56.0, 57.0, 58.0, 59.0):
                    coord = int(g) - 54
                elif g == 92.0:
                    g92 = "set"
                elif g == 92.1:
                    g92 = "clear"
                elif g in (90.0, 91.0):
                    distance = int(g)
                elif g in (20.0, 21.0):
                    units = int(g)
                elif g in (17.0, 94.0):
                    pass
                else:
                    return 20
            elif letter in "XYZ":
                axes[letter] = value
            elif letter == "F":
                feed = value
            elif letter == "P":
                p = value
            elif letter == "L":
                l_word = value
            elif letter == "N":
                self.line_number = int(value)
            else:
                return 20
        k = 25.4 if units == 20 else 1.0
        if jog:
            if feed is None:
                return 22
            if not axes:
                return 16
            if dwell or g10 or g92 or coord is not None:
                return 16
        if sum(bool(x) for x in (dwell, g10, g92)) > 1:
            return 21                               # modal group 0 violation
        if not jog:
            self.distance, self.units = distance, units
            if feed is not None:
                self.feed = feed * k / 60.0
            if coord is not None:
                self.coord = coord
        if dwell:
            if p is None:
                return 28
            if p < 0:
                return 4
            return Action("dwell", seconds=p)
        if g10:
            if p is None or l_word is None:
                return 28
            if l_word not in (2.0, 20.0) or not 0 <= p <= 6 or p != int(p):
                return 29 if p is not None and p > 6 else 20
            n = int(p) - 1 if p else self.coord
            data = self.coord_data[n].copy()
            for i, a in enumerate("XYZ"):
                if a in axes:
                    data[i] = axes[a] * k if l_word == 2.0 else position[i] - self.g92[i] - axes[a] * k
            self.coord_data[n] = data
            return Action("sync")
        if g92 == "set":
            if not axes:
                return 26
            for i, a in enumerate("XYZ"):
                if a in axes:
                    self.g92[i] = position[i] - self.coord_data[self.coord][i] - axes[a] * k
            return Action("sync")
        if g92 == "clear":
            self.g92 = np.zeros(3)
            return Action("sync")
        if not axes:
            return Action("none")
        if motion is None:
            motion = 1 if jog else self.motion
        if g53 and motion not in (0, 1):
            return 30
        if not jog:
            self.motion = motion
        target = position.copy()
        wco = np.zeros(3) if g53 else self.wco()
        for i, a in enumerate("XYZ"):
            if a in axes:
                v = axes[a] * k
                target[i] = position[i] + v if distance == 91 and not g53 else v + wco[i]
        if jog:
            f = feed * k / 60.0
        elif motion == 0:
            f = math.inf
        else:
            f = self.feed
            if not f > 0:
                return 22
        return Action("move", target=target, rapid=motion == 0 and not jog, feed=f)


def strip(raw: str) -> str:
    """What protocol.c keeps of a line: no spaces or control characters, no comments, upper case."""
    out, paren = [], False
    for ch in raw:
        if paren:
            paren = ch != ")"
            continue
        if ch <= " " or ch == "/":
            continue
        if ch == "(":
            paren = True
        elif ch == ";":
            break
        else:
            out.append(ch.upper())
    return "".join(out)


def _words(s: str):
    """G-code words as (letter, value) pairs, or an error code on bad syntax."""
    out = []
    i = 0
    while i < len(s):
        letter = s[i]
        if not letter.isalpha():
            return 1
        j = i + 1
        while j < len(s) and (s[j].isdigit() or s[j] in ".-+"):
            j += 1
        try:
            value = float(s[i + 1: j])
        except ValueError:
            return 2
        if not math.isfinite(value):
            return 2
        out.append((letter, value))
        i = j
    return out


def _xyz(v) -> str:
    return ",".join(f"{float(x):.3f}" for x in v)
