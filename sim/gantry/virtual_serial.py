"""The part of a pyserial port that a simulated device does not need: modem lines that
always read as connected, no output buffering. The mock URL handlers subclass it."""

from __future__ import annotations

from serial.serialutil import SerialBase


class VirtualSerial(SerialBase):
    """``SerialBase`` with the line-state hooks of a wire that is always there."""

    def reset_output_buffer(self):
        pass

    @property
    def out_waiting(self):
        return 0

    def _update_break_state(self):
        pass

    def _update_rts_state(self):
        pass

    def _update_dtr_state(self):
        pass

    @property
    def cts(self):
        return True

    @property
    def dsr(self):
        return True

    @property
    def ri(self):
        return False

    @property
    def cd(self):
        return True
