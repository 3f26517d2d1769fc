"""The simulated gantry's planner and motion: a 15-block queue of straight moves and dwells,
each run at its feed (capped by ``$110``–``$112``) with acceleration (``$120``–``$122``) and
look-ahead junction speeds, integrated in ticks. A feed hold decelerates to a stop
(Hold:1, then Hold:0) and keeps the queue; a jog cancel decelerates and then drops the
queued jog blocks only (the planner, not the receive buffer).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from sim.gantry.machine import PLANNER_BLOCKS


@dataclass
class Block:
    kind: str                 # line | jog | dwell
    target: np.ndarray
    feed: float = 0.0         # mm/s, capped
    accel: float = 1.0        # mm/s^2 along the path
    unit: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    duration: float = 0.0     # dwell


class Planner:
    """The queue and the carriage's speed along it; positions are machine mm (MPos)."""

    def __init__(self) -> None:
        self.queue: deque[Block] = deque()
        self.exit: list[float] = []
        self.v = 0.0
        self.hold = False
        self.cancel_jog = False

    @property
    def full(self) -> bool:
        return len(self.queue) >= PLANNER_BLOCKS

    @property
    def busy(self) -> bool:
        return bool(self.queue) or self.v > 0

    @property
    def jogging(self) -> bool:
        return bool(self.queue) and self.queue[0].kind == "jog"

    def end(self, pos: np.ndarray) -> np.ndarray:
        """Where the planner will be after its queued blocks."""
        for b in reversed(self.queue):
            if b.kind != "dwell":
                return b.target
        return pos

    def clear(self) -> None:
        self.queue.clear()
        self.exit = []
        self.v = 0.0
        self.hold = False
        self.cancel_jog = False

    def add_move(self, kind: str, start: np.ndarray, target: np.ndarray, feed: float, settings: dict) -> None:
        vec = target - start
        length = float(np.linalg.norm(vec))
        if length < 1e-9:
            return
        unit = vec / length
        nz = np.abs(unit) > 1e-12
        rates = np.array([settings[110 + i] for i in range(3)]) / 60.0
        accs = np.array([settings[120 + i] for i in range(3)])
        f = min(feed, float(np.min(rates[nz] / np.abs(unit[nz]))))
        a = float(np.min(accs[nz] / np.abs(unit[nz])))
        self.queue.append(Block(kind, target.copy(), f, a, unit, length))
        self.exit = self._exit_limits()

    def add_dwell(self, pos: np.ndarray, seconds: float) -> None:
        self.queue.append(Block("dwell", self.end(pos).copy(), duration=seconds))
        self.exit = self._exit_limits()

    def start_jog_cancel(self) -> None:
        """0x85 (interface.md): decelerate to a stop and drop the queued jogs."""
        if self.v == 0.0:
            self._drop_jogs()
            return
        self.hold = True
        self.cancel_jog = True

    def _drop_jogs(self) -> None:
        while self.queue and self.queue[0].kind == "jog":
            self.queue.popleft()
        self.exit = self._exit_limits()
        self.hold = False
        self.cancel_jog = False

    def cruise(self, pos: np.ndarray) -> float:
        """Distance (mm) the carriage will keep its present speed along the first block
        (at its feed, not holding, clear of the braking point): it may be covered in one step."""
        if self.hold or not self.queue or self.queue[0].kind == "dwell" or self.v <= 0:
            return 0.0
        b = self.queue[0]
        if abs(self.v - b.feed) > 1e-9:
            return 0.0
        rem = float(np.dot(b.target - pos, b.unit))
        brake = (self.v ** 2 - self.exit[0] ** 2) / (2 * b.accel)
        return max(0.0, rem - brake - self.v * 0.01)

    def step(self, pos: np.ndarray, dt: float, stalled: bool) -> tuple[np.ndarray, bool]:
        """Advance ``dt``; returns (the new position, whether a block finished)."""
        if not self.queue:
            self.v = 0.0
            return pos, False
        b = self.queue[0]
        if b.kind == "dwell":
            if self.hold:
                return pos, False
            b.duration -= dt
            if b.duration <= 1e-12:
                self._pop()
                return pos, True
            return pos, False
        rem = float(np.dot(b.target - pos, b.unit))
        if self.hold:
            self.v = max(0.0, self.v - b.accel * dt)
            if self.v == 0.0 and self.cancel_jog:
                self._drop_jogs()
                return pos, True
        else:
            limit = min(b.feed, math.sqrt(self.exit[0] ** 2 + 2 * b.accel * max(rem, 0.0)))
            self.v = min(self.v + b.accel * dt, limit) if self.v < limit else max(limit, self.v - b.accel * dt)
        ds = 0.0 if stalled else self.v * dt
        if ds >= rem and not stalled and not (self.hold and self.v == 0.0):
            pos = b.target.copy()
            self.v = min(self.v, self.exit[0])
            self._pop()
            return pos, True
        return pos + b.unit * ds, False

    def _pop(self) -> None:
        self.queue.popleft()
        self.exit = self._exit_limits()
        if not self.queue:
            self.v = 0.0
            if self.cancel_jog:            # the jog ended while cancelling: the cancel is complete
                self.hold = self.cancel_jog = False

    def _exit_limits(self) -> list[float]:
        """Each queued block's exit speed limit: junction speed and room to stop later (look-ahead)."""
        q = list(self.queue)
        out = [0.0] * len(q)
        nxt = 0.0
        for i in range(len(q) - 1, -1, -1):
            if i == len(q) - 1 or q[i].kind == "dwell" or q[i + 1].kind == "dwell" or q[i].kind != q[i + 1].kind:
                out[i] = 0.0
            else:
                a, b = q[i], q[i + 1]
                cos = float(np.dot(a.unit, b.unit))
                junction = min(a.feed, b.feed) * max(0.0, cos) ** 2
                out[i] = min(junction, math.sqrt(nxt ** 2 + 2 * b.accel * b.length))
            nxt = out[i]
        return out


def move_time(length: float, feed: float, accel: float) -> float:
    """Seconds for a rest-to-rest trapezoid (or triangle) of ``length`` mm at ``feed`` mm/s, ``accel`` mm/s²."""
    if length <= 0:
        return 0.0
    if feed * feed / accel >= length:
        return 2 * math.sqrt(length / accel)
    return length / feed + feed / accel
