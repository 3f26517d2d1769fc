"""A simulated GRBL 1.1h gantry: the firmware's serial protocol and the carriage's motion.

The device is driven through its wire only: ``receive(bytes)`` is what the host writes,
``transmit()`` what it reads back. Everything is computed lazily from a clock, so the
same machine runs in simulated time (``SimClock``: a host's ``sleep`` advances time
instantly, thousands of moves take a second) or in real time (``RealClock``, behind
a pseudo-terminal).

What it models (enough for the real client to run unchanged):

- realtime bytes ``?`` (status report), ``!`` feed hold, ``~`` cycle start, 0x18 soft
  reset, 0x85 jog cancel, picked out of the stream as the firmware does;
- a 128-byte receive buffer (overflowing bytes are lost and counted in ``overflows``)
  and a 15-block planner; ``ok`` is sent when a line's block is planned;
- G0/G1 (G90/G91, G20/G21, F), G4 dwell, ``$J=`` jogs, ``$$``, ``$N=V``, ``$X``, ``$H``,
  ``$I``, ``$G``, ``$#``; unknown words give the firmware's ``error:N``;
- motion along each block at its feed (capped by ``$110``–``$112``) with acceleration
  (``$120``–``$122``) and look-ahead junction speeds, integrated every ``tick`` seconds;
- machine space is [0, travel] per axis (GRBL built with HOMING_FORCE_SET_ORIGIN):
  a G0/G1 target outside it with ``$20=1`` raises ALARM:2, a jog outside it is refused
  with error:15, and crossing the travel with soft limits off trips the hard limit
  switch (ALARM:1, position lost). Alarms 1 and 2 are critical: only ``?`` and reset
  are answered until a reset; optionally (``MachineConfig.limit_switches``) the far
  switches sit at their own physical positions and trip whatever ``$20`` says, and
  (``true_steps_per_mm``) the motors need other steps per mm than ``$100``-``$102``
  claim, so the carriage travels ``$10x / true`` mm per commanded mm;
- faults (``Fault``) triggered at a line count or a time: dropped or garbled bytes (either
  direction), a stall (the carriage stops advancing while the firmware still reports
  Run), a disconnect (the port raises; the machine finishes its queue), an error reply,
  slow answers, and a spontaneous alarm.

Every byte received is kept in ``received``; ``lines`` and ``realtime`` hold what was
received with the simulated time, so tests can assert on what the host actually sent.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

BANNER = "Grbl 1.1h ['$' for help]"
RX_BUFFER = 128
PLANNER_BLOCKS = 15
RT_STATUS, RT_HOLD, RT_START, RT_RESET, RT_JOG_CANCEL = ord("?"), ord("!"), ord("~"), 0x18, 0x85
_REALTIME = {RT_STATUS, RT_HOLD, RT_START, RT_RESET, RT_JOG_CANCEL} | set(range(0x84, 0xA6))


# ---------------------------------------------------------------------------- clocks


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


# ---------------------------------------------------------------------------- config


@dataclass(frozen=True)
class MachineConfig:
    """The simulated machine's build and settings (GRBL ``$`` numbers in comments)."""

    travel: tuple[float, float, float] = (600.0, 600.0, 100.0)        # $130-$132 mm
    steps_per_mm: tuple[float, float, float] = (80.0, 80.0, 400.0)    # $100-$102
    max_rate: tuple[float, float, float] = (6000.0, 6000.0, 1000.0)   # $110-$112 mm/min
    accel: tuple[float, float, float] = (800.0, 800.0, 100.0)         # $120-$122 mm/s^2
    soft_limits: bool = True                                          # $20
    hard_limits: bool = True                                          # $21
    homing: bool = True                                               # $22
    homing_seek: float = 3000.0                                       # $25 mm/min
    report_mask: int = 1                                              # $10: 1 MPos, 2 buffer
    start_position: tuple[float, float, float] = (0.0, 0.0, 0.0)      # physical, at power-up
    tick: float = 0.002                                               # s, motion integration step
    true_steps_per_mm: tuple[float, float, float] | None = None       # the motors' real steps per mm (None: = $100-$102)
    limit_switches: tuple[float, float, float] | None = None          # mm, physical far-end switches (None: travel + 1)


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


@dataclass
class _Block:
    kind: str                 # line | jog | dwell
    target: np.ndarray
    feed: float = 0.0         # mm/s, capped
    accel: float = 1.0        # mm/s^2 along the path
    unit: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    duration: float = 0.0     # dwell
    line: int | None = None


# ---------------------------------------------------------------------------- the device


class GrblDevice:
    """One simulated GRBL 1.1h machine (see the module docstring). Thread-safe."""

    def __init__(self, config: MachineConfig | None = None, clock=None, name: str = "mock") -> None:
        self.config = config or MachineConfig()
        self.clock = clock or SimClock()
        self.name = name
        self._lock = threading.RLock()
        c = self.config
        self.settings: dict[int, float] = {
            0: 10, 1: 25, 2: 0, 3: 0, 4: 0, 5: 0, 6: 0, 10: c.report_mask, 11: 0.010, 12: 0.002, 13: 0,
            20: int(c.soft_limits), 21: int(c.hard_limits), 22: int(c.homing), 23: 0, 24: 25.0, 25: c.homing_seek,
            26: 250, 27: 1.0, 30: 1000, 31: 0, 32: 0,
            **{100 + i: c.steps_per_mm[i] for i in range(3)}, **{110 + i: c.max_rate[i] for i in range(3)},
            **{120 + i: c.accel[i] for i in range(3)}, **{130 + i: c.travel[i] for i in range(3)},
        }
        self.received = bytearray()
        self.lines: list[tuple[float, str]] = []
        self.realtime: list[tuple[float, int]] = []
        self.overflows = 0
        self.faults: list[Fault] = []
        self.connected = True
        self._out: deque[tuple[float, bytes]] = deque()
        self._pos = np.zeros(3)                      # machine position (MPos)
        self._offset = np.asarray(c.start_position, float) - self._pos   # physical − MPos
        self._v = 0.0
        self._queue: deque[_Block] = deque()
        self._exit: list[float] = []
        self._rx = bytearray()
        self._hold = False
        self._alarm: int | None = None
        self._critical = False
        self._homing_until: float | None = None
        self._homed = False
        self._modal = {"motion": 0, "distance": 90, "units": 21, "feed": 0.0}
        self._line_no: int | None = None
        self._reports = 0
        self._pins = ""
        self._stalled = False
        self._slow = 0.0
        self._drop: Fault | None = None
        self._garble: Fault | None = None
        self._error_next: int | None = None
        self._jog_cancel = False
        self._rng = np.random.default_rng(0)
        self._t = self.clock.now()
        self._n_lines = 0
        if c.homing:
            self._alarm = 0     # homing required: alarm state without an alarm code
        self._emit("", BANNER)
        if c.homing:
            self._emit("[MSG:'$H'|'$X' to unlock]")

    # ------------------------------------------------------------------ the wire

    def receive(self, data: bytes) -> None:
        """Bytes the host wrote."""
        with self._lock:
            if not self.connected:
                raise DeviceDisconnected(f"mock GRBL {self.name}: device disconnected")
            self._update()
            f = self._active("drop", "in")
            g = self._active("garble", "in")
            for b in bytes(data):
                if f is not None and self._rng.random() < f.probability:
                    continue
                if g is not None and self._rng.random() < g.probability:
                    b = int(self._rng.integers(0x21, 0x7F))
                self.received.append(b)
                if b in _REALTIME:
                    self.realtime.append((self._t, b))
                    self._realtime(b)
                elif self._critical:
                    continue
                elif len(self._rx) >= RX_BUFFER:
                    self.overflows += 1
                else:
                    self._rx.append(b)
            self._process()

    def transmit(self) -> bytes:
        """Bytes ready for the host to read now."""
        with self._lock:
            if not self.connected:
                raise DeviceDisconnected(f"mock GRBL {self.name}: device disconnected")
            self._update()
            out = bytearray()
            while self._out and self._out[0][0] <= self._t:
                out += self._out.popleft()[1]
            return bytes(out)

    def exchange(self, text: str) -> list[str]:
        """Send ``text`` and return the reply lines ready now (what a terminal shows)."""
        self.receive(text.encode())
        return [line for line in self.transmit().decode().split("\r\n") if line]

    def waiting(self) -> int:
        with self._lock:
            if not self.connected:
                raise DeviceDisconnected(f"mock GRBL {self.name}: device disconnected")
            self._update()
            return sum(len(b) for t, b in self._out if t <= self._t)

    # ------------------------------------------------------------------ for tests and the camera

    def inject(self, fault: Fault) -> None:
        with self._lock:
            self.faults.append(fault)
            self._update()
            self._fire()

    def physical_position(self) -> np.ndarray:
        """Where the carriage really is (mm, machine axes), as the camera sees it.

        With ``true_steps_per_mm`` set, the firmware's MPos counts steps at its $100-$102
        while the motors move ``$10x / true`` mm per commanded mm (a mis-set steps/mm).
        """
        with self._lock:
            self._update()
            return self._physical()

    def _step_scale(self) -> np.ndarray:
        true = self.config.true_steps_per_mm
        if true is None:
            return np.ones(3)
        return np.array([self.settings[100 + i] / true[i] for i in range(3)])

    def _physical(self) -> np.ndarray:
        return self._pos * self._step_scale() + self._offset

    def machine_position(self) -> np.ndarray:
        with self._lock:
            self._update()
            return self._pos.copy()

    @property
    def state(self) -> str:
        with self._lock:
            self._update()
            return self._state()

    @property
    def moving(self) -> bool:
        with self._lock:
            self._update()
            return (self._v > 0 and not self._stalled) or self._homing_until is not None

    @property
    def alarm(self) -> int | None:
        return self._alarm

    def advance(self, dt: float) -> None:
        """Let ``dt`` seconds pass (simulated clock only)."""
        self.clock.sleep(dt)
        with self._lock:
            self._update()

    def lines_received(self) -> list[str]:
        return [s for _, s in self.lines]

    # ------------------------------------------------------------------ output

    def _emit(self, *lines: str) -> None:
        f = self._active("drop", "out")
        g = self._active("garble", "out")
        for s in lines:
            if f is not None and self._rng.random() < f.probability:
                continue
            b = bytearray((s + "\r\n").encode())
            if g is not None:
                for i in range(len(b) - 2):
                    if self._rng.random() < g.probability:
                        b[i] = int(self._rng.integers(0x80, 0x100))
            self._out.append((self._t + self._slow, bytes(b)))

    def _state(self) -> str:
        if self._alarm is not None:
            return "Alarm"
        if self._homing_until is not None:
            return "Home"
        if self._hold and (self._queue or self._v > 0):
            return "Hold:1" if self._v > 0 else "Hold:0"
        if self._queue:
            return "Jog" if self._queue[0].kind == "jog" else "Run"
        return "Idle"

    def _status(self) -> str:
        mask = int(self.settings[10])
        pos = ",".join(f"{v:.3f}" for v in self._pos)
        parts = [self._state(), ("MPos:" if mask & 1 else "WPos:") + pos]
        if mask & 2:
            parts.append(f"Bf:{PLANNER_BLOCKS - len(self._queue)},{RX_BUFFER - len(self._rx)}")
        if self._line_no is not None:
            parts.append(f"Ln:{self._line_no}")
        parts.append(f"FS:{self._v * 60:.0f},0")
        if self._pins:
            parts.append(f"Pn:{self._pins}")
        if self._reports % 10 == 0:
            parts.append("WCO:0.000,0.000,0.000")
        elif self._reports % 10 == 1:
            parts.append("Ov:100,100,100")
        self._reports += 1
        return "<" + "|".join(parts) + ">"

    # ------------------------------------------------------------------ realtime commands

    def _realtime(self, b: int) -> None:
        if b == RT_STATUS:
            self._emit(self._status())
        elif b == RT_RESET:
            self._reset()
        elif self._critical:
            return
        elif b == RT_HOLD:
            if self._queue and self._queue[0].kind == "jog":
                self._cancel_jog()
            elif self._queue or self._v > 0:
                self._hold = True
        elif b == RT_START:
            self._hold = False
        elif b == RT_JOG_CANCEL:
            if self._queue and self._queue[0].kind == "jog":
                self._cancel_jog()

    def _cancel_jog(self) -> None:
        self._rx.clear()
        if self._v == 0.0:
            while self._queue and self._queue[0].kind == "jog":
                self._queue.popleft()
            self._exit = self._exit_limits()
            return
        self._hold = True
        self._jog_cancel = True

    def _reset(self) -> None:
        moving = self._v > 0 or self._homing_until is not None or (self._queue and not self._hold)
        self._queue.clear()
        self._exit = []
        self._rx.clear()
        self._v = 0.0
        self._hold = False
        self._homing_until = None
        self._critical = False
        self._jog_cancel = False
        self._line_no = None
        self._modal.update(motion=0, distance=90, units=21)
        if moving:
            self._emit("ALARM:3")
            self._alarm = 3
            self._homed = False
        self._emit("", BANNER)
        if self._alarm is not None or (self.settings[22] and not self._homed):
            self._alarm = self._alarm if self._alarm is not None else 0
            self._emit("[MSG:'$H'|'$X' to unlock]")

    def _raise_alarm(self, code: int, critical: bool = True) -> None:
        self._queue.clear()
        self._exit = []
        self._v = 0.0
        self._hold = False
        self._alarm = code
        self._critical = critical
        if code in (1, 3):
            self._homed = False
        self._emit(f"ALARM:{code}")
        if critical:
            self._emit("[MSG:Reset to continue]")

    # ------------------------------------------------------------------ faults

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
            elif f.kind == "alarm":
                if f.code == 1:
                    self._pins = "X"
                self._raise_alarm(f.code, critical=f.code in (1, 2, 10))

    # ------------------------------------------------------------------ time

    def _update(self) -> None:
        now = self.clock.now()
        tick = self.config.tick
        while self._t < now:
            busy = bool(self._queue) or self._v > 0
            if self._homing_until is not None:
                self._t = min(now, self._homing_until)
                if self._t >= self._homing_until:
                    self._homing_until = None
                    self._pos[:] = 0.0
                    self._offset[:] = 0.0
                    self._homed = True
                    self._alarm = None
                    self._emit("ok")
                    self._process()
            elif busy and not (self._hold and self._v == 0.0) and self._alarm is None:
                dt = min(tick, now - self._t)
                self._t += dt
                self._move(dt)
                if not self._queue:
                    self._process()
            else:
                pending = [f.at_time for f in self.faults if f.fired_at is None and f.at_time is not None]
                self._t = min([now] + [t for t in pending if t > self._t]) if pending else now
            if self.faults and any(f.fired_at is None for f in self.faults):
                self._fire()
        if self._rx and not self._critical:
            self._process()

    def _move(self, dt: float) -> None:
        if self._alarm is not None:
            return
        if not self._queue:
            self._v = 0.0
            return
        b = self._queue[0]
        if b.kind == "dwell":
            b.duration -= dt
            if b.duration <= 0:
                self._pop()
            return
        rem = float(np.dot(b.target - self._pos, b.unit))
        if self._hold:
            self._v = max(0.0, self._v - b.accel * dt)
            if self._v == 0.0 and getattr(self, "_jog_cancel", False):
                while self._queue and self._queue[0].kind == "jog":
                    self._queue.popleft()
                self._exit = self._exit_limits()
                self._hold = False
                self._jog_cancel = False
                return
        else:
            limit = min(b.feed, math.sqrt(self._exit[0] ** 2 + 2 * b.accel * max(rem, 0.0)))
            self._v = min(self._v + b.accel * dt, limit) if self._v < limit else max(limit, self._v - b.accel * dt)
        ds = 0.0 if self._stalled else self._v * dt
        if ds >= rem and not self._stalled:
            self._pos = b.target.copy()
            self._v = min(self._v, self._exit[0])
            self._pop()
        else:
            self._pos = self._pos + b.unit * ds
        self._check_hard_limits()

    def _pop(self) -> None:
        self._queue.popleft()
        self._exit = self._exit_limits()
        if not self._queue:
            self._v = 0.0
            if self._hold:
                self._hold = False

    def _check_hard_limits(self) -> None:
        if not self.settings[21]:
            return
        switches = self.config.limit_switches
        if switches is None:
            if self.settings[20]:   # with soft limits on no target leaves the travel
                return
            travel = np.array([self.settings[130 + i] for i in range(3)])
            phys = self._pos
            over = (phys < -1.0) | (phys > travel + 1.0)
        else:                       # real switches: where the carriage physically is
            phys = self._physical()
            over = (phys < -1.0) | (phys > np.asarray(switches, float))
        if np.any(over):
            self._pins = "".join(a for a, o in zip("XYZ", over) if o)
            self._raise_alarm(1)

    def _exit_limits(self) -> list[float]:
        """Each queued block's exit speed limit: junction speed and room to stop later (look-ahead)."""
        q = list(self._queue)
        out = [0.0] * len(q)
        nxt = 0.0
        for i in range(len(q) - 1, -1, -1):
            if i == len(q) - 1 or q[i].kind == "dwell" or q[i + 1].kind == "dwell":
                out[i] = 0.0
            else:
                a, b = q[i], q[i + 1]
                cos = float(np.dot(a.unit, b.unit))
                junction = min(a.feed, b.feed) * max(0.0, cos) ** 2
                out[i] = min(junction, math.sqrt(nxt ** 2 + 2 * b.accel * b.length))
            nxt = out[i]
        return out

    # ------------------------------------------------------------------ lines

    def _process(self) -> None:
        while True:
            i = next((k for k, c in enumerate(self._rx) if c in (10, 13)), -1)
            if i < 0 or self._critical or self._homing_until is not None:
                return
            if len(self._queue) >= PLANNER_BLOCKS:
                return
            raw = bytes(self._rx[:i]).decode("ascii", errors="replace")
            del self._rx[: i + 1]
            self._n_lines += 1
            self.lines.append((self._t, raw))
            self._fire()
            if self._critical:
                return
            if self._error_next is not None:
                code, self._error_next = self._error_next, None
                self._emit(f"error:{code}")
                continue
            reply = self._execute(raw)
            if reply is not None:
                self._emit(*reply)

    def _execute(self, raw: str) -> list[str] | None:
        s = "".join(raw.split()).upper()
        s = _strip_comments(s)
        if s == "":
            return ["ok"]
        if s.startswith("$"):
            return self._dollar(s)
        if self._alarm is not None:
            return ["error:9"]
        if self._queue and self._queue[0].kind == "jog":
            return ["error:9"]
        return self._gcode(s, jog=False)

    def _dollar(self, s: str) -> list[str] | None:
        if s == "$$":
            return [f"${k}={_fmt(k, v)}" for k, v in sorted(self.settings.items())] + ["ok"]
        if s == "$X":
            if self._alarm is not None:
                self._alarm = None
                self._pins = ""
                return ["[MSG:Caution: Unlocked]", "ok"]
            return ["ok"]
        if s == "$H":
            if not self.settings[22]:
                return ["error:5"]
            if self._queue or self._v > 0:
                return ["error:8"]
            d = float(np.linalg.norm(self._physical()))
            self._homing_until = self._t + 0.5 + d / (self.settings[25] / 60.0)
            self._pins = ""
            return None      # ok when the cycle completes
        if s == "$I":
            return ["[VER:1.1h.20190825:]", "[OPT:V,15,128]", "ok"]
        if s == "$G":
            m = self._modal
            return [f"[GC:G{m['motion']} G54 G17 G{m['units']} G{m['distance']} G94 M5 M9 T0 F{m['feed'] * 60:g} S0]", "ok"]
        if s == "$#":
            return [f"[G{n}:0.000,0.000,0.000]" for n in (54, 55, 56, 57, 58, 59, 28, 30, 92)] + ["[TLO:0.000]", "[PRB:0.000,0.000,0.000:0]", "ok"]
        if s.startswith("$J="):
            if self._alarm is not None or self._hold or (self._queue and self._queue[0].kind != "jog"):
                return ["error:8"]
            return self._gcode(s[3:], jog=True)
        if "=" in s and s[1:].split("=")[0].isdigit():
            key, val = s[1:].split("=", 1)
            try:
                v = float(val)
            except ValueError:
                return ["error:2"]
            if int(key) not in self.settings:
                return ["error:3"]
            if self.config.true_steps_per_mm is not None and 100 <= int(key) <= 102 and v > 0:
                i = int(key) - 100          # GRBL keeps the step count: MPos rescales, the carriage stays
                self._pos[i] *= self.settings[int(key)] / v
            self.settings[int(key)] = v
            return ["ok"]
        return ["error:3"]

    def _gcode(self, s: str, jog: bool) -> list[str]:
        words = _words(s)
        if words is None:
            return ["error:1"]
        if isinstance(words, str):
            return [words]
        motion = None if not jog else 1
        distance, units = self._modal["distance"], self._modal["units"]
        feed = None
        axes: dict[str, float] = {}
        dwell = None
        for letter, value in words:
            if letter == "G":
                g = value
                if g in (0.0, 1.0):
                    if jog:
                        return ["error:16"]
                    motion = int(g)
                elif g == 4.0:
                    dwell = 0.0
                elif g in (90.0, 91.0):
                    distance = int(g)
                elif g in (20.0, 21.0):
                    units = int(g)
                elif g in (17.0, 54.0, 94.0):
                    pass
                else:
                    return ["error:20"]
            elif letter in "XYZ":
                axes[letter] = value
            elif letter == "F":
                feed = value
            elif letter == "P":
                if dwell is None:
                    return ["error:20"]
                dwell = value
            elif letter == "N":
                self._line_no = int(value)
            else:
                return ["error:20"]
        k = 25.4 if units == 20 else 1.0
        if not jog:
            self._modal.update(distance=distance, units=units)
            if feed is not None:
                self._modal["feed"] = feed * k / 60.0
        if dwell is not None:
            self._queue.append(_Block("dwell", self._end().copy(), duration=dwell))
            self._exit = self._exit_limits()
            return ["ok"]
        if not axes:
            if jog:
                return ["error:16"]
            return ["ok"]
        if motion is None:
            motion = self._modal["motion"]
        if not jog:
            self._modal["motion"] = motion
        start = self._end()
        target = start.copy()
        for i, a in enumerate("XYZ"):
            if a in axes:
                target[i] = axes[a] * k + (start[i] if distance == 91 else 0.0)
        travel = np.array([self.settings[130 + i] for i in range(3)])
        if self.settings[20] and (np.any(target < -1e-6) or np.any(target > travel + 1e-6)):
            if jog:
                return ["error:15"]
            self._raise_alarm(2)
            return []
        if jog:
            if feed is None:
                return ["error:22"]
            f = feed * k / 60.0
        elif motion == 0:
            f = math.inf
        else:
            f = self._modal["feed"]
            if not f > 0:
                return ["error:22"]
        vec = target - start
        length = float(np.linalg.norm(vec))
        if length < 1e-9:
            return ["ok"]
        unit = vec / length
        nz = np.abs(unit) > 1e-12
        rates = np.array([self.settings[110 + i] for i in range(3)]) / 60.0
        accs = np.array([self.settings[120 + i] for i in range(3)])
        f = min(f, float(np.min(rates[nz] / np.abs(unit[nz]))))
        a = float(np.min(accs[nz] / np.abs(unit[nz])))
        self._queue.append(_Block("jog" if jog else "line", target, f, a, unit, length))
        self._exit = self._exit_limits()
        return ["ok"]

    def _end(self) -> np.ndarray:
        """Where the planner will be after its queued blocks."""
        return self._queue[-1].target if self._queue else self._pos


_INT_SETTINGS = {0, 1, 2, 3, 4, 5, 6, 10, 13, 20, 21, 22, 23, 26, 30, 31, 32}


def _fmt(key: int, v: float) -> str:
    return str(int(v)) if key in _INT_SETTINGS else f"{float(v):.3f}"


def _strip_comments(s: str) -> str:
    out, depth = [], 0
    for ch in s:
        if ch == ";" and depth == 0:
            break
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth = max(0, depth - 1)
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def _words(s: str):
    """G-code words as (letter, value) pairs; an error:N string on bad syntax; None if empty."""
    out = []
    i = 0
    while i < len(s):
        letter = s[i]
        if not letter.isalpha():
            return "error:1"
        j = i + 1
        while j < len(s) and (s[j].isdigit() or s[j] in ".-+"):
            j += 1
        num = s[i + 1: j]
        try:
            value = float(num)
        except ValueError:
            return "error:2"
        if not math.isfinite(value):
            return "error:2"
        out.append((letter, value))
        i = j
    return out
