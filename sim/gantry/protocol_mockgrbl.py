"""pyserial URL handler ``mockgrbl://NAME[?time=sim|real][&convention=default|force-origin][&dir=MASK]``.

NAME picks a bench from ``sim.gantry`` (made on first use; ``time`` sets its clock then:
simulated by default; ``convention`` and ``dir`` its machine then: grbl 1.1h's default
negative space or a build with HOMING_FORCE_SET_ORIGIN, and ``$23``, the homing
direction mask, 0..7, which is also where the home switches are built). Several opens of one NAME reach the same machine, as a
re-plugged cable does. The port object carries ``clock``, the bench's clock, so a
client can keep its deadlines in the device's time, and ``calibration_table()``, the
bench's known-truth calibration. A pulled cable (the disconnect
fault) raises ``serial.SerialException`` on every call.
"""

from __future__ import annotations

import urllib.parse

from serial.serialutil import PortNotOpenError, SerialException

from sim.gantry.device import DeviceDisconnected
from sim.gantry.virtual_serial import VirtualSerial


class Serial(VirtualSerial):
    """A serial port wired to a ``sim.gantry.device.GrblDevice``."""

    def __init__(self, *args, **kwargs):
        self._device = None
        self._bench = None
        self._buf = bytearray()
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------ pyserial hooks

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        from sim.gantry import bench  # late: the package imports this module's parent

        name, time_mode, _ = self._parse(self._port)      # checks the options; bench() applies them
        self._bench = bench(self._port, time=time_mode)
        self._device = self._bench.device
        if not self._device.connected:
            raise SerialException(f"{self._port}: device disconnected")
        self._buf.clear()
        self.is_open = True

    def close(self):
        self.is_open = False
        self._device = None

    def _reconfigure_port(self):
        pass

    @staticmethod
    def _parse(url: str) -> tuple[str, str, dict]:
        p = urllib.parse.urlsplit(url)
        if p.scheme != "mockgrbl" or not p.netloc:
            raise SerialException(f"expected a URL mockgrbl://NAME[?time=sim|real&convention=default|force-origin&dir=MASK], got {url!r}")
        q = urllib.parse.parse_qs(p.query)
        unknown = set(q) - {"time", "convention", "dir"}
        if unknown:
            raise SerialException(f"{url}: unknown option(s) {', '.join(sorted(unknown))} (known: time, convention, dir)")
        mode = q.get("time", ["sim"])[0]
        if mode not in ("sim", "real"):
            raise SerialException(f"{url}: time must be 'sim' or 'real', got {mode!r}")
        machine: dict = {}
        if "convention" in q:
            conv = q["convention"][0]
            if conv not in ("default", "force-origin"):
                raise SerialException(f"{url}: convention must be 'default' or 'force-origin', got {conv!r}")
            machine["force_origin"] = conv == "force-origin"
        if "dir" in q:
            d = q["dir"][0]
            if not (d.isdigit() and 0 <= int(d) <= 7):
                raise SerialException(f"{url}: dir must be GRBL's $23 homing direction mask 0..7, got {d!r}")
            machine["homing_dir_mask"] = int(d)
        return p.netloc, mode, machine

    def calibration_table(self) -> dict:
        """The bench's known-truth calibration file (a TOML table), for runs without a file."""
        from sim.gantry import bench_calibration_table

        return bench_calibration_table(self._bench.name)

    @property
    def clock(self):
        return self._bench.clock if self._bench is not None else None

    def _pull(self) -> None:
        if self._device is None:
            raise PortNotOpenError()
        try:
            self._buf += self._device.transmit()
        except DeviceDisconnected as e:
            raise SerialException(str(e)) from None

    @property
    def in_waiting(self):
        self._pull()
        return len(self._buf)

    def read(self, size=1):
        self._pull()
        clock = self._bench.clock
        if self._timeout is not None and self._timeout > 0 or self._timeout is None:
            deadline = None if self._timeout is None else clock.now() + self._timeout
            while len(self._buf) < size and (deadline is None or clock.now() < deadline):
                clock.sleep(0.001)
                self._pull()
        data = bytes(self._buf[:size])
        del self._buf[:size]
        return data

    def write(self, data):
        if self._device is None:
            raise PortNotOpenError()
        data = bytes(data)
        try:
            self._device.receive(data)
        except DeviceDisconnected as e:
            raise SerialException(str(e)) from None
        return len(data)

    def reset_input_buffer(self):
        self._pull()
        self._buf.clear()
