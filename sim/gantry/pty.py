"""Serve a simulated GRBL device on a pseudo-terminal, so any serial tool can talk to it.

``serve_pty(device)`` opens a pty pair in raw mode and runs a thread that copies bytes
from the master to ``device.receive`` and ``device.transmit()`` back; ``path`` is the
slave's name (e.g. /dev/pts/7) to give to pyserial or a G-code sender. The device
should run on a real-time clock.
"""

from __future__ import annotations

import os
import select
import threading
import tty

from sim.gantry.device import DeviceDisconnected, GrblDevice


class PtyServer:
    """A running pty bridge; ``close()`` stops it."""

    def __init__(self, device: GrblDevice, poll: float = 0.001) -> None:
        self.device = device
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tty.setraw(self.master)
        self.path = os.ttyname(self.slave)
        self.poll = poll
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"pty-{device.name}", daemon=True)
        self._thread.start()

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def _run(self) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([self.master], [], [], self.poll)
            try:
                if r:
                    data = os.read(self.master, 4096)
                    if data:
                        self.device.receive(data)
                out = self.device.transmit()
                if out:
                    os.write(self.master, out)
            except DeviceDisconnected:
                return
            except OSError:
                if self._stop.is_set():
                    return
                raise

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def serve_pty(device: GrblDevice) -> PtyServer:
    return PtyServer(device)
