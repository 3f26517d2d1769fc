"""A simulated grbl 1.1h gantry: the firmware's serial protocol, its states and timings.

Driven through its wire only: ``receive(bytes)`` is what the host writes, ``transmit()``
what it reads back; everything is computed lazily from a clock (``SimClock``: a host's
sleep advances it at once; ``RealClock`` behind a pseudo-terminal). Modelled from the
firmware's sources and docs, each behaviour pinned by a byte-level test in
``tests/sim/gantry/test_device.py`` citing them: realtime bytes (``?``, ``!``, ``~``,
0x18, 0x85; a feed hold while idle suspends it, Hold:0); the 128-byte receive buffer and
15-block planner (``planner``); G-code with offsets, G53 and G4 (``gcode``); the ``$``
commands and their state checks (``system_commands``); the conventions and one limit pin
per axis, homing and its failures (``homing``, ``machine``); alarms as printed (ALARM:N,
0.5 s of silence, then for ALARM:1/2 ``[MSG:Reset to continue]`` and a lock that hears
only a reset); faults (``faults``). ``received``, ``lines`` and ``realtime`` keep what
the host sent, with the simulated time.
"""

from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np

from sim.gantry.faults import FaultInjection
from sim.gantry.gcode import GcodeState, strip
from sim.gantry.homing import engaged, switches
from sim.gantry.machine import (
    ALARM_DELAY, BANNER, PLANNER_BLOCKS, RX_BUFFER, DeviceDisconnected, Fault, MachineConfig, RealClock, SimClock,
    default_settings, space_low,
)
from sim.gantry.planner import Planner
from sim.gantry.system_commands import UNLOCK, SystemCommands

__all__ = ["BANNER", "DeviceDisconnected", "Fault", "GrblDevice", "MachineConfig", "RealClock", "SimClock"]

RT_STATUS, RT_HOLD, RT_START, RT_RESET, RT_JOG_CANCEL = ord("?"), ord("!"), ord("~"), 0x18, 0x85
_REALTIME = {RT_STATUS, RT_HOLD, RT_START, RT_RESET, RT_JOG_CANCEL} | set(range(0x84, 0xA6))


class GrblDevice(SystemCommands, FaultInjection):
    """One simulated grbl 1.1h machine (see the module docstring). Thread-safe."""

    def __init__(self, config: MachineConfig | None = None, clock=None, name: str = "mock") -> None:
        self.config = config or MachineConfig()
        self.clock = clock or SimClock()
        self.name = name
        self._lock = threading.RLock()
        c = self.config
        self.settings: dict[int, float] = default_settings(c)
        self.received = bytearray()
        self.lines: list[tuple[float, str]] = []
        self.realtime: list[tuple[float, int]] = []
        self.overflows = 0
        self.faults: list[Fault] = []
        self.connected = True
        self.gc = GcodeState()
        self.planner = Planner()
        self.startup_lines = ["", ""]
        self._out: deque[tuple[float, bytes]] = deque()
        self._events: list[tuple[float, int, object]] = []
        self._seq = 0
        self._t = self.clock.now()
        self._pos = np.zeros(3)                                       # MPos
        self._offset = np.asarray(c.start_position, float).copy()     # table-frame position − MPos × scale
        self._switches = switches(c)
        self._pins = engaged(c, self.settings, self._physical(), self._switches)
        self._rx = bytearray()
        self._state = "Idle"           # Idle | Alarm | Home | Hold | Check | Sleep (Run/Jog follow the planner)
        self._alarm: int | None = None
        self._busy = False             # the main loop is inside a delay (an alarm's 0.5 s, a homing cycle)
        self._critical = False         # ALARM:1/2 lock: only a reset is heard
        self._status_pending = False
        self._waiting: tuple[str, float] | None = None     # ("sync" | "dwell", seconds): a line's ok waits for the planner
        self._homed = False
        self._reports = 0
        self._wco_changed = True
        self._stalled = False
        self._slow = 0.0
        self._error_next: int | None = None
        self._rng = np.random.default_rng(0)
        self._n_lines = 0
        self._emit("", BANNER)
        if c.homing:                   # HOMING_INIT_LOCK: power-up with homing enabled is an alarm
            self._state = "Alarm"
            self._emit(UNLOCK)

    # ------------------------------------------------------------------ the wire

    def receive(self, data: bytes) -> None:
        """Bytes the host wrote."""
        with self._lock:
            self._check_connected()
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
                elif len(self._rx) >= RX_BUFFER:
                    self.overflows += 1
                else:
                    self._rx.append(b)
                    if b in (10, 13):
                        self._process()         # the main loop takes a line as it completes
            self._process()

    def transmit(self) -> bytes:
        """Bytes ready for the host to read now."""
        with self._lock:
            self._check_connected()
            self._update()
            out = bytearray()
            while self._out and self._out[0][0] <= self._t:
                out += self._out.popleft()[1]
            return bytes(out)

    def exchange(self, text: str) -> list[str]:
        """Send ``text`` and return the reply lines ready now (what a terminal shows)."""
        self.receive(text.encode("latin-1"))
        return [line for line in self.transmit().decode().split("\r\n") if line]

    def waiting(self) -> int:
        with self._lock:
            self._check_connected()
            self._update()
            return sum(len(b) for t, b in self._out if t <= self._t)

    def _check_connected(self) -> None:
        if not self.connected:
            raise DeviceDisconnected(f"mock GRBL {self.name}: device disconnected")

    # ------------------------------------------------------------------ for tests and the camera

    def inject(self, fault: Fault) -> None:
        with self._lock:
            self.faults.append(fault)
            self._update()
            self._fire()

    def physical_position(self) -> np.ndarray:
        """Where the carriage really is (table frame, mm: [0, travel] is machine space), as the camera sees it.

        GRBL counts steps: MPos = steps / ``$10x``; the motors move ``1 / true`` mm a step
        (``true_steps_per_mm``, default the power-up ``$10x``), so a mis-set ``$10x`` shows here.
        """
        with self._lock:
            self._update()
            return self._physical()

    def _scale(self) -> np.ndarray:
        true = self.config.true_steps_per_mm or self.config.steps_per_mm
        return np.array([self.settings[100 + i] / true[i] for i in range(3)])

    def _physical(self, pos: np.ndarray | None = None) -> np.ndarray:
        return (self._pos if pos is None else pos) * self._scale() + self._offset

    def machine_position(self) -> np.ndarray:
        with self._lock:
            self._update()
            return self._pos.copy()

    def work_offset(self) -> np.ndarray:
        """WCO: the selected G54–G59 plus G92 (mm)."""
        with self._lock:
            return self.gc.wco().copy()

    def machine_space(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) machine coordinates the soft limits allow, per axis (the convention)."""
        lo = np.array([space_low(self.config, self.settings, i) for i in range(3)])
        return lo, lo + np.array([self.settings[130 + i] for i in range(3)])

    @property
    def state(self) -> str:
        with self._lock:
            self._update()
            return self._state_text()

    @property
    def moving(self) -> bool:
        with self._lock:
            self._update()
            return (self.planner.v > 0 and not self._stalled) or self._state == "Home"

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

    # ------------------------------------------------------------------ output and events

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

    def _after(self, dt: float, what) -> None:
        self._seq += 1
        self._events.append((self._t + dt, self._seq, what))
        self._events.sort(key=lambda e: (e[0], e[1]))

    def _state_text(self) -> str:
        p = self.planner
        if self._state == "Hold":
            return "Hold:1" if p.v > 0 else "Hold:0"
        if self._state != "Idle":
            return self._state
        if p.queue:
            if p.hold and p.jogging:
                return "Jog"
            return "Jog" if p.jogging else "Run"
        return "Idle"

    def _status(self) -> str:
        """report.c ``report_realtime_status``."""
        mask = int(self.settings[10])
        wco = self.gc.wco()
        pos = self._pos if mask & 1 else self._pos - wco
        parts = [self._state_text(), ("MPos:" if mask & 1 else "WPos:") + ",".join(f"{v:.3f}" for v in pos)]
        if mask & 2:
            parts.append(f"Bf:{PLANNER_BLOCKS - len(self.planner.queue)},{RX_BUFFER - len(self._rx)}")
        if self.gc.line_number is not None:
            parts.append(f"Ln:{self.gc.line_number}")
        parts.append(f"FS:{self.planner.v * 60:.0f},0")
        if self._pins:
            parts.append(f"Pn:{self._pins}")
        if self._wco_changed or self._reports % 10 == 0:
            parts.append("WCO:" + ",".join(f"{v:.3f}" for v in wco))
            self._wco_changed = False
        elif self._reports % 10 == 1:
            parts.append("Ov:100,100,100")
        self._reports += 1
        return "<" + "|".join(parts) + ">"

    # ------------------------------------------------------------------ realtime commands

    def _realtime(self, b: int) -> None:
        if b == RT_RESET:
            self._on_reset()
        elif self._critical:
            return                                  # protocol.c: the critical loop waits for a reset only
        elif b == RT_STATUS:
            if self._busy or self._state == "Home":
                self._status_pending = True         # served when the main loop runs again
            else:
                self._emit(self._status())
        elif self._busy or self._state in ("Alarm", "Check", "Home", "Sleep"):
            return
        elif b == RT_HOLD:
            p = self.planner
            if p.jogging:
                p.start_jog_cancel()                # a hold cancels a jog (protocol.c)
            elif self._state == "Idle":
                self._state = "Hold"                # idle too: SUSPEND_HOLD_COMPLETE, Hold:0
                p.hold = True
        elif b == RT_START:
            if self._state == "Hold" and self.planner.v == 0.0:
                self._state = "Idle"
                self.planner.hold = False
        elif b == RT_JOG_CANCEL:
            if self.planner.jogging:
                self.planner.start_jog_cancel()

    def _on_reset(self) -> None:
        if self._busy:
            return                                  # inside report_alarm_message's delay: cleared before it is seen
        if self._state == "Home":
            self._homing = None
            self._events = [e for e in self._events if e[2] != "homed"]
            self._alarm_now(6, then="reset")
            return
        p = self.planner
        if p.v > 0 or (p.queue and not (self._state == "Hold" and p.v == 0.0) and not self._stalled) or \
                (p.queue and self._stalled):
            self._alarm_now(3, then="reset")        # mc_reset while moving: ALARM:3, position lost
            return
        self._do_reset()

    def _do_reset(self) -> None:
        """main.c's re-initialisation after an abort: buffers emptied, modes reset, the state kept if alarm."""
        self.planner.clear()
        self._rx.clear()
        self.gc.reset()
        self._wco_changed = True
        self._busy = self._critical = self._status_pending = False
        self._waiting = None
        self._events = [e for e in self._events if e[2] not in ("dwell", "homed")]
        self._emit("", BANNER)
        if self._state in ("Alarm", "Sleep"):
            self._state = "Alarm"
            self._emit(UNLOCK)
        else:
            self._state = "Idle"

    def _alarm_now(self, code: int, then: str = "") -> None:
        """ALARM:N now; 0.5 s later (report.c ``delay_ms(500)``) what follows: the critical lock,
        a reset, or (homing failures) the ``ok`` of ``$H`` and the reset."""
        self.planner.clear()
        self._waiting = None
        self._state = "Alarm"
        self._alarm = code
        if code in (1, 3, 6, 8, 9):
            self._homed = False
        self._emit(f"ALARM:{code}")
        self._busy = True
        self._after(ALARM_DELAY, ("alarm-done", code, then))

    def _alarm_done(self, code: int, then: str) -> None:
        self._busy = False
        if code in (1, 2):
            self._emit("[MSG:Reset to continue]")
            self._critical = True
            self._status_pending = False
            return
        if then == "homing":
            self._emit("ok")
            self._do_reset()
        elif then == "reset":
            self._do_reset()
        elif self._status_pending:
            self._status_pending = False
            self._emit(self._status())

    # ------------------------------------------------------------------ time

    def _update(self) -> None:
        now = self.clock.now()
        tick = self.config.tick
        while True:
            t_event = self._events[0][0] if self._events else math.inf
            pending = [f.at_time for f in self.faults if f.fired_at is None and f.at_time is not None and f.at_time > self._t]
            t_fault = min(pending) if pending else math.inf
            if self._t >= now and t_event > self._t:
                break
            if t_event <= self._t:
                _, _, what = self._events.pop(0)
                self._event(what)
                continue
            horizon = min(now, t_event, t_fault)
            if self.planner.busy and self._state not in ("Alarm", "Home") and not (self.planner.hold and self.planner.v == 0.0 and not self.planner.cancel_jog):
                dt = min(max(tick, self._cruise_time()), horizon - self._t)
                self._t += dt
                self._pos, done = self.planner.step(self._pos, dt, self._stalled)
                self._check_pins()
                if done or not self.planner.busy:
                    self._process()
            else:
                self._t = horizon
            if any(f.fired_at is None for f in self.faults):
                self._fire()
            if self._t >= now and (not self._events or self._events[0][0] > self._t):
                break
        self._process()

    def _event(self, what) -> None:
        if isinstance(what, tuple) and what[0] == "alarm-done":
            self._alarm_done(what[1], what[2])
        elif what == "homed":
            self._homing_done()
        elif what == "dwell":
            self._waiting = None
            self._emit("ok")
            self._process()

    def _cruise_time(self) -> float:
        """How long the carriage can cruise unchanged: to its braking point, and never across a
        limit switch (so a switch trips where it is, to the tick)."""
        if self._stalled:
            return 0.0
        d = self.planner.cruise(self._pos)
        if d <= 0:
            return 0.0
        u = self.planner.queue[0].unit * self._scale()
        phys = self._physical()
        for i in range(3):
            if abs(u[i]) < 1e-12:
                continue
            for sw in self._switches[i][:2]:
                if sw is not None and (sw - phys[i]) / u[i] > 0:
                    d = min(d, max(0.0, (sw - phys[i]) / u[i] - 0.05))
        return d / self.planner.v

    def _check_pins(self) -> None:
        """The limit pin-change interrupt: any change of a pin, a release too, is a hard limit (limits.c ISR)."""
        now = engaged(self.config, self.settings, self._physical(), self._switches)
        if now != self._pins:
            changed = self._pins != now
            self._pins = now
            if changed and self.settings[21] and self._state not in ("Alarm", "Home"):
                self._alarm_now(1)

    # ------------------------------------------------------------------ lines

    def _blocked(self) -> bool:
        return (self._busy or self._critical or self._waiting is not None or self.planner.cancel_jog
                or self._state in ("Home", "Hold", "Sleep"))

    def _process(self) -> None:
        while True:
            if self._waiting is not None and self._waiting[0] in ("sync", "dwell-sync") and not self.planner.busy:
                kind, secs = self._waiting
                if kind == "sync":
                    self._waiting = None
                    self._emit("ok")
                else:
                    self._waiting = ("dwell", secs)
                    self._after(secs, "dwell")
            i = next((k for k, ch in enumerate(self._rx) if ch in (10, 13)), -1)
            if i < 0 or self._blocked():
                return
            if self.planner.full:
                return
            raw = bytes(self._rx[:i]).decode("ascii", errors="replace")
            del self._rx[: i + 1]
            self._n_lines += 1
            self.lines.append((self._t, raw))
            self._fire()
            if self._blocked() and self._busy:
                return
            if self._error_next is not None:
                code, self._error_next = self._error_next, None
                self._emit(f"error:{code}")
                continue
            reply = self._execute(strip(raw))
            if reply:
                self._emit(*reply)

    def _execute(self, s: str) -> list[str]:
        if s == "":
            return ["ok"]
        if s.startswith("$"):
            return self._system(s)
        state = self._state_text()
        if state in ("Alarm", "Jog"):
            return ["error:9"]
        return self._gcode(s, jog=False)

    def _gcode(self, s: str, jog: bool) -> list[str]:
        start = self.planner.end(self._pos)
        act = self.gc.parse(s, start, jog=jog)
        if isinstance(act, int):
            return [f"error:{act}"]
        if self._state == "Check":
            return ["ok"]
        if act.kind == "sync":
            self._wco_changed = True
            self._waiting = ("sync", 0.0)
            self._process_waiting()
            return []
        if act.kind == "dwell":
            self._waiting = ("dwell-sync", act.seconds)
            self._process_waiting()
            return []
        if act.kind == "none":
            return ["ok"]
        lo, hi = self.machine_space()
        outside = bool(np.any(act.target < lo - 1e-6) or np.any(act.target > hi + 1e-6))
        if self.settings[20] and outside:
            if jog:
                return ["error:15"]
            self._alarm_now(2)                      # limits_soft_check: ALARM:2, a critical event
            return []
        self.planner.add_move("jog" if jog else "line", start, act.target, act.feed, self.settings)
        return ["ok"]

    def _process_waiting(self) -> None:
        if self._waiting is not None and not self.planner.busy:
            kind, secs = self._waiting
            if kind == "sync":
                self._waiting = None
                self._emit("ok")
            elif kind == "dwell-sync":
                self._waiting = ("dwell", secs)
                self._after(secs, "dwell")
