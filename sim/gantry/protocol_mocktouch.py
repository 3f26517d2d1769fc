"""pyserial URL handler ``mocktouch://NAME``: the simulated touch board of bench NAME.

Lines written (``?``, ``I``) are answered by ``sim.gantry.touchboard.mock_touch_board(NAME)``;
the port carries ``clock``, the bench's clock, as ``mockgrbl://`` does.
"""

from __future__ import annotations

import urllib.parse

from serial.serialutil import PortNotOpenError, SerialException

from sim.gantry.virtual_serial import VirtualSerial


class Serial(VirtualSerial):
    def __init__(self, *args, **kwargs):
        self._board = None
        self._rx = bytearray()
        self._out = bytearray()
        super().__init__(*args, **kwargs)

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        p = urllib.parse.urlsplit(self._port or "")
        if p.scheme != "mocktouch" or not p.netloc:
            raise SerialException(f"expected a URL mocktouch://NAME, got {self._port!r}")
        from sim.gantry.touchboard import mock_touch_board

        self._board = mock_touch_board(p.netloc)
        self._rx.clear()
        self._out.clear()
        self.is_open = True

    def close(self):
        self.is_open = False
        self._board = None

    def _reconfigure_port(self):
        pass

    @property
    def clock(self):
        return self._board.clock if self._board is not None else None

    def write(self, data):
        if self._board is None:
            raise PortNotOpenError()
        self._rx += bytes(data)
        while (i := self._rx.find(b"\n")) >= 0:
            line = bytes(self._rx[:i]).decode("ascii", errors="replace")
            del self._rx[: i + 1]
            if line.strip():
                self._out += (self._board.respond(line) + "\n").encode()
        return len(data)

    @property
    def in_waiting(self):
        if self._board is None:
            raise PortNotOpenError()
        return len(self._out)

    def read(self, size=1):
        if self._board is None:
            raise PortNotOpenError()
        data = bytes(self._out[:size])
        del self._out[:size]
        return data

    def reset_input_buffer(self):
        self._out.clear()
