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

import logging
import math
import threading
import time
from collections import deque
from dataclasses import dataclass

from rig.gantry.grbl_frame import MachineFrame
from rig.gantry.grbl_queries import MachineQueries
from rig.gantry.grbl_replies import (  # noqa: F401  (re-exported: the client's vocabulary)
    ALARM_CODES, ALARM_HINTS, CRITICAL_ALARMS, DERIVATIVE_STATES, ERROR_CODES, STATES, GrblAlarm, GrblError, GrblPortError,
    GrblProtocolError, GrblStatus, GrblTimeout, parse_status,
)
from rig.interface import RigError

log = logging.getLogger(__name__)

RX_BUFFER = 128
BANNER_PREFIX = "Grbl "
STATUS, HOLD, START, RESET, JOG_CANCEL = b"?", b"!", b"~", b"\x18", b"\x85"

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
    """Deadlines (s) for each kind of wait, and the polling cadence.

    A motion's deadline follows from the move: ``motion_factor`` × its trapezoid time
    (distance, feed capped by ``$110``/``$111``, acceleration ``$120``/``$121``) +
    ``motion_slack``; ``motion`` is used only when the move is unknown. Status is polled at
    ``status_every`` (5 Hz: interface.md, "we recommend querying Grbl for a ? real-time
    status report at no more than 5Hz"), after sleeping the move's expected time.
    """

    reply: float = 2.0          # an ok / error to one line, a status report
    reset: float = 3.0          # the banner after a soft reset (an alarm's 0.5 s delay included)
    motion: float = 20.0        # one move of unknown length to reach Idle
    motion_factor: float = 1.5  # × the expected time of a known move
    motion_slack: float = 2.0   # + s
    homing: float = 90.0        # the $H cycle
    stall: float = 1.0          # Run/Jog with the position not changing this long is a stall
    poll: float = 0.002         # sleep between reads
    motion_poll: float = 0.02   # sleep between reads while a move runs (an alarm is read within it)
    status_every: float = 0.2   # '?' cadence while waiting for motion (5 Hz)
    lock_message: float = 1.5   # ALARM:1/2 → [MSG:Reset to continue] (the firmware waits 0.5 s)


# ---------------------------------------------------------------------------- the client


class GrblClient(MachineQueries):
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
        self.settings: dict[int, float] = {}   # the last $$ read
        self.origin: tuple[float, float] = (0.0, 0.0)
        """Machine position (mm) of the table frame's corner: ``move_to``, ``jog_to`` and
        ``table_position`` speak the table frame, the wire machine coordinates (G53)."""
        self.frame: MachineFrame | None = None
        self.tolerant = False                  # a GRBL derivative: accept its extra status fields
        self.lock_pending = False              # ALARM:1/2 seen, [MSG:Reset to continue] not yet
        self.locked = False                    # ALARM:1/2 seen and no reset since: GRBL answers nothing but a reset
        self.alarm_code: int | None = None     # the last ALARM:N
        self.moving = False                    # a motion was sent and Idle not seen since
        self._self_reset = False               # the firmware resets itself after this alarm (3, 6-9)
        self._last_target: tuple[float, float] | None = None
        self._pending_expected: float | None = None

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
            self.alarm_code = code
            self.moving = False
            self.lock_pending = code in CRITICAL_ALARMS
            self.locked = self.locked or code in CRITICAL_ALARMS
            self._self_reset = code not in CRITICAL_ALARMS   # 3, 6-9: the firmware resets itself 0.5 s later
            if self._expect_reset:  # a Ctrl-X during motion reports ALARM:3 before the banner: expected
                log.info("%s: ALARM:%d while resetting", self.port, code)
                self.messages.append(line)
                return
            raise GrblAlarm(code, self.port)
        elif line.startswith("<"):
            try:
                st = parse_status(line, self.tolerant)
            except ValueError as e:
                raise GrblProtocolError(f"{self.port}: garbled status report: {e}") from None
            if st.wco is not None:
                self.wco = st.wco
            if st.state in ("Idle", "Alarm"):
                self.moving = False
            self.last_status = st
            self._statuses += 1
        elif line.startswith("[") and line.endswith("]") or line.startswith("$") and "=" in line or line.startswith(">"):
            self.messages.append(line)
            if line == "[MSG:Reset to continue]":
                self.lock_pending = False
            log.debug("%s: %s", self.port, line)
        elif line.lower().startswith("grbl") and "['$'" in line:   # Grbl 1.1h ['$' for help]; GrblHAL 1.1f ['$' or '$HELP' for help]
            first = self.banner is None          # a board that reboots as the port opens (Arduino DTR) greets first
            if not first and not self._expect_reset and not self._self_reset and self.clock.now() > self._banner_grace:
                raise GrblProtocolError(f"{self.port}: the controller reset itself ({line!r})")
            self.banner = line
            self.tolerant = not line.startswith(BANNER_PREFIX)
            self._expect_reset = False
            self._self_reset = False
            self.locked = False
            self.moving = False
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

    def expected_time(self, start, target, feed: float) -> float | None:
        """Seconds a rest-to-rest move from ``start`` to ``target`` (mm) at ``feed`` (mm/min)
        takes under the machine's ``$110``/``$111`` rates and ``$120``/``$121`` accelerations."""
        if start is None or not self.settings:
            return None
        d = [float(t) - float(s) for s, t in zip(start, target)]
        length = math.hypot(*d)
        if length < 1e-9:
            return 0.0
        u = [abs(v) / length for v in d]
        rate = min([feed / 60.0] + [self.settings.get(110 + i, math.inf) / 60.0 / u[i] for i in range(2) if u[i] > 1e-12])
        acc = min(self.settings.get(120 + i, math.inf) / u[i] for i in range(2) if u[i] > 1e-12)
        if not (rate > 0 and acc > 0 and math.isfinite(rate) and math.isfinite(acc)):
            return None
        return 2 * math.sqrt(length / acc) if rate * rate / acc >= length else length / rate + rate / acc

    def motion_deadline(self, expected: float | None) -> float:
        """The deadline (s) for a move expected to take ``expected`` s (None: unknown)."""
        t = self.timeouts
        return t.motion if expected is None else t.motion_factor * expected + t.motion_slack

    def wait_idle(self, timeout: float | None = None, expected: float | None = None) -> GrblStatus:
        """Poll status until Idle; an Alarm raises, no progress for ``timeouts.stall`` is a stall,
        a Hold the client did not ask for is reported as a feed hold. ``expected`` (s, the
        move's time) sets the deadline when ``timeout`` is not given and the first poll's delay."""
        timeout = self.motion_deadline(expected if expected is not None else self._pending_expected) if timeout is None else timeout
        first = self._pending_expected if expected is None else expected
        self._pending_expected = None
        t0 = self.clock.now()
        deadline = t0 + timeout
        if first:
            self._sleep_pumping(min(first, timeout), self.timeouts.motion_poll)
        last_pos, last_move = None, self.clock.now()
        while True:
            st = self.status()
            now = self.clock.now()
            if st.state == "Idle":
                self.moving = False
                return st
            if st.state == "Alarm":
                raise GrblAlarm(self.alarm_code if self.alarm_code is not None and self.lock_pending else None, self.port)
            if st.state in ("Door", "Sleep", "Check", "Tool"):
                raise RigError(f"{self.port}: gantry in state {st.state} while moving")
            pos = st.position(self.wco)
            if st.state == "Hold" and st.substate == 0:
                raise RigError(f"{self.port}: gantry in feed hold (Hold:0) at {_xy(self.table_xy(pos))}: someone pressed "
                               "feed hold or another sender sent '!'; nothing runs until cycle start '~' or a reset")
            if pos != last_pos:
                last_pos, last_move = pos, now
            elif st.state in ("Run", "Jog") and now - last_move > self.timeouts.stall:
                raise GrblTimeout(f"{self.port}: gantry stalled at {_xy(self.table_xy(pos))} ({st.state}, no progress for {now - last_move:.2f} s)")
            if now >= deadline:
                raise GrblTimeout(f"{self.port}: gantry did not reach Idle within {timeout:g} s (state {st.state} at {_xy(self.table_xy(pos))})")
            self._sleep_pumping(min(self.timeouts.status_every, max(deadline - now, self.timeouts.poll)), self.timeouts.motion_poll)

    def _sleep_pumping(self, dt: float, step: float | None = None) -> None:
        end = self.clock.now() + dt
        step = self.timeouts.poll if step is None else step
        while self.clock.now() < end:
            if not self._pump():
                self.clock.sleep(min(step, max(end - self.clock.now(), 0.0)))

    def sleep_until(self, t: float) -> None:
        """Keep reading replies until the client's clock reaches ``t``."""
        self._sleep_pumping(max(0.0, t - self.clock.now()))

    def table_xy(self, pos) -> tuple[float, float]:
        """A machine position (mm) in the table frame (``origin`` subtracted)."""
        return (float(pos[0]) - self.origin[0], float(pos[1]) - self.origin[1])

    def table_position(self, st: GrblStatus | None = None) -> tuple[float, float]:
        """Where the carriage is (table frame, mm), from ``st`` or a fresh status report."""
        st = st or self.status()
        return self.table_xy(st.position(self.wco))

    def _machine(self, x: float, y: float) -> tuple[float, float]:
        return (x + self.origin[0], y + self.origin[1])

    def move_to(self, x: float, y: float, feed: float) -> str:
        """Feed move to table-frame (x, y) mm, sent in machine coordinates (G53: no work
        offset applies); returns the line sent. Does not wait for the motion, but notes its
        expected time for the next ``wait_idle``."""
        mx, my = self._machine(x, y)
        start = self._last_target
        if start is None:                        # after a reset or homing: ask where the carriage is
            st = self.status()
            start = self.table_xy(st.position(self.wco)) if st.state == "Idle" else None
        line = f"G90 G53 G1 X{mx:.3f} Y{my:.3f} F{feed:.0f}"
        self.command(line)
        self.moving = True
        self._pending_expected = self.expected_time(start, (x, y), feed)
        self._last_target = (x, y)
        return line

    def jog_to(self, x: float, y: float, feed: float) -> str:
        """Jog ($J=, machine coordinates) to table-frame (x, y); queued by character counting, not waited for."""
        mx, my = self._machine(x, y)
        line = f"$J=G53 G21 X{mx:.3f} Y{my:.3f} F{max(feed, 1.0):.0f}"
        self.send(line)
        self.moving = True
        self._last_target = (x, y)
        return line

    def feed_hold(self) -> None:
        self.realtime(HOLD)

    def cycle_start(self) -> None:
        self.realtime(START)

    def jog_cancel(self) -> None:
        self.realtime(JOG_CANCEL)

    # ------------------------------------------------------------------ session

    def wait_lock_message(self) -> None:
        """After ALARM:1/2 wait for ``[MSG:Reset to continue]``: the firmware drops a reset sent
        before it (protocol.c clears EXEC_RESET on entering the critical loop)."""
        if not self.lock_pending:
            return
        try:
            self._wait(lambda: not self.lock_pending, self.timeouts.lock_message, "[MSG:Reset to continue] after the alarm")
        except GrblTimeout:
            log.info("%s: no [MSG:Reset to continue]; resetting anyway", self.port)
            self.lock_pending = False

    def soft_reset(self) -> str:
        """Ctrl-X and wait for the banner ``Grbl 1.1h ['$' for help]`` (after an ALARM:1/2,
        first for the firmware's ``[MSG:Reset to continue]``)."""
        self.wait_lock_message()
        self._drain()
        self._expect_reset = True
        self._write(RESET)
        try:
            self._wait(lambda: not self._expect_reset, self.timeouts.reset, "GRBL banner after reset")
        finally:
            self._expect_reset = False
        self._pending.clear()
        self.moving = False
        self._last_target = None
        self._pending_expected = None
        if not self.banner.startswith("Grbl 1.1"):
            log.warning("%s: %s is not GRBL 1.1; continuing", self.port, self.banner)
        return self.banner

    def stop(self) -> str:
        """Stop motion the way the firmware keeps its position, and leave it able to run:
        Run → feed hold, wait for Hold:0, reset (a reset mid-deceleration is ALARM:3);
        Jog → jog cancel; Hold:0 → reset; Idle/Alarm → nothing (a feed hold while idle
        would suspend the firmware). Returns what it did."""
        st = self.status()
        if st.state == "Jog":
            self.jog_cancel()
            self.wait_idle(timeout=self.timeouts.reply + 2.0)
            return "jog cancelled"
        if st.state == "Run" or (st.state == "Hold" and st.substate == 1):
            self.feed_hold()
            self._wait_hold_complete()
            self.soft_reset()
            return "feed hold, then reset"
        if st.state == "Hold":
            self.soft_reset()
            return "reset (was in feed hold)"
        self.moving = False
        return "already stopped"

    def _wait_hold_complete(self) -> None:
        deadline = self.clock.now() + self.timeouts.reply + 2.0
        while True:
            st = self.status()
            if st.state != "Hold" or st.substate == 0:
                return
            if self.clock.now() >= deadline:
                raise GrblTimeout(f"{self.port}: the feed hold did not complete")
            self._sleep_pumping(0.05)

    def _drain(self) -> None:
        """Discard whatever was waiting (a boot banner, replies to a previous session)."""
        try:
            while n := self.transport.in_waiting:
                self.transport.read(n)
        except Exception as e:
            raise GrblPortError(f"{self.port}: lost the port: {e}") from None
        self._rx.clear()
        self._pending.clear()

    def unlock(self) -> None:
        self.command("$X")

    def home(self) -> None:
        self.command("$H", timeout=self.timeouts.homing)
        self._last_target = None

    def connect(self, home: bool) -> dict[int, float]:
        """Reset, clear the alarm (home or unlock), read and return the settings; the
        coordinate convention is detected (``read_frame``) so the table frame is set."""
        self.soft_reset()
        st = self.status()
        if st.state == "Hold":          # left suspended by another sender's feed hold: a reset clears it
            self.soft_reset()
            st = self.status()
        if st.state == "Alarm":
            self.home() if home else self.unlock()
        elif home:
            self.home()
        settings = self.read_settings()
        self.read_frame(settings)
        return settings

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
