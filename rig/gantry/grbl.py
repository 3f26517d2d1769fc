"""A GRBL 1.1 client over any pyserial-like transport (``read``/``write``/``in_waiting``).

It opens nothing itself: ``GrblClient(serial.serial_for_url(url, timeout=0))`` works
on a real port, a pty, or ``mockgrbl://NAME``. Replies are parsed exactly: ``ok``,
``error:N`` (raises ``GrblError`` naming the code and the line it answered),
``ALARM:N`` (fatal: raises ``GrblAlarm`` named, e.g. "ALARM:2 soft limit"), status
reports ``<...>`` into ``GrblStatus``, and the bracketed messages; anything else is a
garbled reply (``GrblProtocolError``). Lines are streamed by character counting
against GRBL's 128-byte receive buffer; realtime bytes (``?``, ``!``, ``~``, 0x18,
0x85) bypass it. Every wait has a deadline on the client's clock: the transport's
``clock`` if it has one (a simulated device does, so tests run in simulated time),
else the monotonic clock.
"""

from __future__ import annotations

import math

import logging
import threading
import time
from collections import deque
from dataclasses import dataclass

from rig.interface import RigError

log = logging.getLogger(__name__)

RX_BUFFER = 128
BANNER_PREFIX = "Grbl "
STATUS, HOLD, START, RESET, JOG_CANCEL = b"?", b"!", b"~", b"\x18", b"\x85"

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


class GrblAlarm(RigError):
    """GRBL raised ``ALARM:N``: motion has stopped and the machine needs a reset."""

    def __init__(self, code: int | None, port: str) -> None:
        self.code = code
        self.name = ALARM_CODES.get(code, "unknown alarm") if code is not None else "alarm state"
        tag = f"ALARM:{code} {self.name}" if code is not None else "Alarm state"
        super().__init__(f"{port}: {tag}")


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

    @property
    def idle(self) -> bool:
        return self.state == "Idle"

    def position(self, wco: tuple[float, ...] | None = None) -> tuple[float, ...]:
        """Machine position: MPos, or WPos + WCO (this report's or the last one seen)."""
        if self.mpos is not None:
            return self.mpos
        off = self.wco or wco or (0.0,) * len(self.wpos or ())
        return tuple(w + o for w, o in zip(self.wpos or (), off))


def parse_status(text: str) -> GrblStatus:
    """Parse ``<Idle|MPos:1.000,2.000,0.000|FS:0,0|...>``; raises ValueError on anything else."""
    if not (text.startswith("<") and text.endswith(">")):
        raise ValueError(f"not a status report: {text!r}")
    parts = text[1:-1].split("|")
    state, _, sub = parts[0].partition(":")
    if state not in ("Idle", "Run", "Hold", "Jog", "Alarm", "Door", "Check", "Home", "Sleep"):
        raise ValueError(f"unknown state {parts[0]!r} in {text!r}")
    kw: dict = {"state": state, "substate": int(sub) if sub else None, "raw": text}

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
        else:
            raise ValueError(f"unknown field {key!r} in {text!r}")
    return GrblStatus(**kw)


# ---------------------------------------------------------------------------- clock, timeouts


class MonotonicClock:
    """Real time for deadlines."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, dt: float) -> None:
        if dt > 0:
            time.sleep(dt)


@dataclass(frozen=True)
class GrblTimeouts:
    """Deadlines (s) for each kind of wait, and the polling cadence."""

    reply: float = 2.0          # an ok / error to one line, a status report
    reset: float = 3.0          # the banner after a soft reset
    motion: float = 20.0        # one move to reach Idle
    homing: float = 90.0        # the $H cycle
    stall: float = 1.0          # Run/Jog with the position not changing this long is a stall
    poll: float = 0.002         # sleep between reads
    status_every: float = 0.01  # '?' cadence while waiting for motion


# ---------------------------------------------------------------------------- the client


class GrblClient:
    """Talks GRBL 1.1 over ``transport``; see the module docstring."""

    def __init__(self, transport, *, port: str = "gantry", clock=None, timeouts: GrblTimeouts | None = None) -> None:
        self.transport = transport
        self.port = port
        self.clock = clock or getattr(transport, "clock", None) or MonotonicClock()
        self.timeouts = timeouts or GrblTimeouts()
        self.banner: str | None = None
        self.messages: list[str] = []          # every [..] and $N=V line received, in order
        self.last_status: GrblStatus | None = None
        self.wco: tuple[float, ...] | None = None
        self.sent: list[str] = []              # every line written (not realtime bytes)
        self._pending: deque[tuple[int, str]] = deque()
        self._acks = 0
        self._statuses = 0
        self._rx = bytearray()
        self._expect_reset = False
        self._banner_grace = -float("inf")
        self._wlock = threading.Lock()
        self._closed = False

    # ------------------------------------------------------------------ the wire

    def _write(self, data: bytes) -> None:
        if self._closed:
            raise GrblPortError(f"{self.port}: the GRBL connection is closed")
        try:
            with self._wlock:
                self.transport.write(data)
        except (OSError, ValueError) as e:
            raise GrblPortError(f"{self.port}: lost the port: {e}") from None
        except Exception as e:      # serial.SerialException and friends
            raise GrblPortError(f"{self.port}: lost the port: {e}") from None

    def realtime(self, byte: bytes) -> None:
        """Write one realtime command byte (bypasses the receive buffer; thread-safe)."""
        self._write(byte)

    def _pump(self) -> int:
        """Read what has arrived and handle every complete line; returns lines handled."""
        try:
            n = self.transport.in_waiting
            data = self.transport.read(n) if n else b""
        except Exception as e:
            raise GrblPortError(f"{self.port}: lost the port: {e}") from None
        if not data:
            return 0
        self._rx += data
        handled = 0
        while True:
            i = self._rx.find(b"\n")
            if i < 0:
                break
            raw = bytes(self._rx[:i]).rstrip(b"\r")
            del self._rx[: i + 1]
            self._handle(raw)
            handled += 1
        if len(self._rx) > 512:
            raise GrblProtocolError(f"{self.port}: garbled reply (no line end in {len(self._rx)} bytes)")
        return handled

    def _handle(self, raw: bytes) -> None:
        try:
            line = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise GrblProtocolError(f"{self.port}: garbled reply {raw!r}") from None
        if not line:
            return
        if line == "ok":
            if self._pending:
                self._pending.popleft()
            self._acks += 1
        elif line.startswith("error:"):
            code = _int(line[6:], line, self.port)
            sent = self._pending.popleft()[1] if self._pending else "?"
            raise GrblError(code, sent.strip(), self.port)
        elif line.startswith("ALARM:"):
            code = _int(line[6:], line, self.port)
            if self._expect_reset:  # a Ctrl-X during motion reports ALARM:3 before the banner: expected
                log.info("%s: ALARM:%d while resetting", self.port, code)
                self.messages.append(line)
                return
            raise GrblAlarm(code, self.port)
        elif line.startswith("<"):
            try:
                st = parse_status(line)
            except ValueError as e:
                raise GrblProtocolError(f"{self.port}: garbled status report: {e}") from None
            if st.wco is not None:
                self.wco = st.wco
            self.last_status = st
            self._statuses += 1
        elif line.startswith("[") and line.endswith("]") or line.startswith("$") and "=" in line or line.startswith(">"):
            self.messages.append(line)
            log.debug("%s: %s", self.port, line)
        elif line.startswith(BANNER_PREFIX) and "['$' for help]" in line:
            if not self._expect_reset and self.clock.now() > self._banner_grace:
                raise GrblProtocolError(f"{self.port}: the controller reset itself ({line!r})")
            self.banner = line
            self._expect_reset = False
            self._pending.clear()
            # a board that also rebooted when the port opened prints a second banner
            self._banner_grace = max(self._banner_grace, self.clock.now() + 0.5)
        else:
            raise GrblProtocolError(f"{self.port}: garbled reply {line!r}")

    def _wait(self, done, timeout: float, what: str) -> None:
        deadline = self.clock.now() + timeout
        while not done():
            handled = self._pump()
            if done():
                return
            if self.clock.now() >= deadline:  # checked on every pass: a chatty device cannot stall a wait
                raise GrblTimeout(f"{self.port}: no {what} within {timeout:g} s")
            if not handled:
                self.clock.sleep(self.timeouts.poll)

    # ------------------------------------------------------------------ lines

    def send(self, line: str) -> None:
        """Queue one line without waiting for its ok (waits only for receive-buffer room)."""
        data = (line.strip() + "\n").encode("ascii")
        if len(data) > RX_BUFFER - 1:
            raise ValueError(f"line too long for GRBL's buffer: {line!r}")
        self._wait(lambda: sum(n for n, _ in self._pending) + len(data) <= RX_BUFFER - 1,
                   self.timeouts.reply, f"room in the receive buffer for {line!r}")
        self._pending.append((len(data), line))
        self.sent.append(line.strip())
        self._write(data)

    def wait_acks(self, timeout: float | None = None) -> None:
        """Wait until every line sent has been answered."""
        self._wait(lambda: not self._pending, self.timeouts.reply if timeout is None else timeout, "ok")

    def command(self, line: str, timeout: float | None = None) -> list[str]:
        """Send a line and wait for its ok; returns the messages that came with it."""
        self.wait_acks(timeout)
        start = len(self.messages)
        self.send(line)
        self.wait_acks(timeout)
        return self.messages[start:]

    @property
    def in_flight(self) -> int:
        """Bytes sent and not yet acknowledged (the character count)."""
        return sum(n for n, _ in self._pending)

    # ------------------------------------------------------------------ status and motion

    def status(self, timeout: float | None = None) -> GrblStatus:
        """Ask for a status report and return it (re-asking if one goes missing)."""
        timeout = self.timeouts.reply if timeout is None else timeout
        deadline = self.clock.now() + timeout
        while True:
            seen = self._statuses
            self.realtime(STATUS)
            try:
                self._wait(lambda: self._statuses > seen, min(self.timeouts.reply / 4, max(deadline - self.clock.now(), 0.0)), "status report")
                return self.last_status
            except GrblTimeout:
                if self.clock.now() >= deadline:
                    raise GrblTimeout(f"{self.port}: no status report within {timeout:g} s") from None

    def wait_idle(self, timeout: float | None = None) -> GrblStatus:
        """Poll status until Idle; an Alarm raises, no progress for ``timeouts.stall`` is a stall."""
        timeout = self.timeouts.motion if timeout is None else timeout
        t0 = self.clock.now()
        deadline = t0 + timeout
        last_pos, last_move = None, t0
        while True:
            st = self.status()
            now = self.clock.now()
            if st.state == "Idle":
                return st
            if st.state == "Alarm":
                raise GrblAlarm(None, self.port)
            if st.state in ("Door", "Sleep", "Check"):
                raise RigError(f"{self.port}: gantry in state {st.state} while moving")
            pos = st.position(self.wco)
            if pos != last_pos:
                last_pos, last_move = pos, now
            elif st.state in ("Run", "Jog", "Hold") and now - last_move > self.timeouts.stall:
                raise GrblTimeout(f"{self.port}: gantry stalled at {_xy(pos)} ({st.state}, no progress for {now - last_move:.2f} s)")
            if now >= deadline:
                raise GrblTimeout(f"{self.port}: gantry did not reach Idle within {timeout:g} s (state {st.state} at {_xy(pos)})")
            self._sleep_pumping(self.timeouts.status_every)

    def _sleep_pumping(self, dt: float) -> None:
        end = self.clock.now() + dt
        while self.clock.now() < end:
            if not self._pump():
                self.clock.sleep(min(self.timeouts.poll, max(end - self.clock.now(), 0.0)))

    def sleep_until(self, t: float) -> None:
        """Keep reading replies until the client's clock reaches ``t``."""
        self._sleep_pumping(max(0.0, t - self.clock.now()))

    def move_to(self, x: float, y: float, feed: float) -> str:
        """Absolute feed move (G90 G1); returns the line sent. Does not wait for the motion."""
        line = f"G90 G1 X{x:.3f} Y{y:.3f} F{feed:.0f}"
        self.command(line)
        return line

    def jog_to(self, x: float, y: float, feed: float) -> str:
        """Absolute jog ($J=); queued by character counting, not waited for."""
        line = f"$J=G90 G21 X{x:.3f} Y{y:.3f} F{max(feed, 1.0):.0f}"
        self.send(line)
        return line

    def feed_hold(self) -> None:
        self.realtime(HOLD)

    def cycle_start(self) -> None:
        self.realtime(START)

    def jog_cancel(self) -> None:
        self.realtime(JOG_CANCEL)

    # ------------------------------------------------------------------ session

    def soft_reset(self) -> str:
        """Ctrl-X and wait for the banner ``Grbl 1.1h ['$' for help]``."""
        self._drain()
        self._expect_reset = True
        self._write(RESET)
        try:
            self._wait(lambda: not self._expect_reset, self.timeouts.reset, "GRBL banner after reset")
        finally:
            self._expect_reset = False
        self._pending.clear()
        if not self.banner.startswith("Grbl 1.1"):
            log.warning("%s: %s is not GRBL 1.1; continuing", self.port, self.banner)
        return self.banner

    def _drain(self) -> None:
        """Discard whatever was waiting (a boot banner, replies to a previous session)."""
        try:
            while n := self.transport.in_waiting:
                self.transport.read(n)
        except Exception as e:
            raise GrblPortError(f"{self.port}: lost the port: {e}") from None
        self._rx.clear()
        self._pending.clear()

    def read_settings(self) -> dict[int, float]:
        """``$$`` parsed into {N: value}."""
        out: dict[int, float] = {}
        for m in self.command("$$"):
            if m.startswith("$") and "=" in m:
                k, v = m[1:].split("=", 1)
                try:
                    out[int(k)] = float(v)
                except ValueError:
                    raise GrblProtocolError(f"{self.port}: garbled setting line {m!r}") from None
        return out

    def unlock(self) -> None:
        self.command("$X")

    def home(self) -> None:
        self.command("$H", timeout=self.timeouts.homing)

    def connect(self, home: bool) -> dict[int, float]:
        """Reset, clear the alarm (home or unlock), read and return the settings."""
        self.soft_reset()
        st = self.status()
        if st.state == "Alarm":
            self.home() if home else self.unlock()
        elif home:
            self.home()
        return self.read_settings()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.transport.close()
        except Exception as e:  # closing a dead port is not news
            log.debug("%s: closing the port: %s", self.port, e)


def _int(s: str, line: str, port: str) -> int:
    try:
        return int(s)
    except ValueError:
        raise GrblProtocolError(f"{port}: garbled reply {line!r}") from None


def _xy(pos) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in pos[:2]) + ")"
