"""A simulated touch board (the line protocol of ``rig.gantry.touch``) with a scripted finger.

The board for bench NAME (``mock_touch_board(NAME)``, reached as ``mocktouch://NAME``)
has channels wired to sensors round the mirror in an order only it knows
(``TouchBoardConfig.wiring``: channel of each sensor of the layout, in the layout's
order), each with its rest and pressed readings (a channel may read low when pressed)
and noise. Tests press channels directly (``press``/``release``), or let the finger
press the layout's sensors in turn (``finger``: starting ``lead`` s after the first
reading, each held ``hold`` s with ``gap`` s between), as a user following
``rig calibrate touch`` would. Time is the bench's clock.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class TouchBoardConfig:
    channels: int = 8
    wiring: tuple[int, ...] = (3, 0, 6, 1, 7, 2, 5, 4)   # channel of layout sensor i
    rest: tuple[float, ...] = (40, 35, 900, 50, 45, 30, 60, 38)
    pressed: tuple[float, ...] = (880, 900, 120, 860, 910, 870, 890, 905)
    noise_sd: float = 4.0
    finger: bool = True
    lead: float = 1.0
    hold: float = 0.6
    gap: float = 0.6
    name: str = "toytown-touch-sim"
    seed: int = 0

    def __post_init__(self) -> None:
        for n in ("rest", "pressed"):
            if len(getattr(self, n)) != self.channels:
                raise ValueError(f"{n} needs {self.channels} values")
        if sorted(self.wiring) != sorted(set(self.wiring)) or any(not 0 <= c < self.channels for c in self.wiring):
            raise ValueError(f"wiring must name distinct channels in [0, {self.channels})")


@dataclass
class SimTouchBoard:
    config: TouchBoardConfig
    clock: object
    held: set[int] = field(default_factory=set)
    queries: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.config.seed)
        self._t0: float | None = None
        self._lock = threading.Lock()

    def press(self, channel: int) -> None:
        self.held.add(int(channel))

    def release(self, channel: int | None = None) -> None:
        self.held.clear() if channel is None else self.held.discard(int(channel))

    def pressed_now(self) -> set[int]:
        c = self.config
        out = set(self.held)
        if c.finger and self._t0 is not None:
            t = self.clock.now() - self._t0 - c.lead
            period = c.hold + c.gap
            j = int(t // period) if t >= 0 else -1
            if 0 <= j < len(c.wiring) and t - j * period < c.hold:
                out.add(c.wiring[j])
        return out

    def reading(self) -> np.ndarray:
        c = self.config
        on = self.pressed_now()
        v = np.array([c.pressed[i] if i in on else c.rest[i] for i in range(c.channels)], float)
        v += self._rng.normal(0.0, c.noise_sd, v.shape)
        return np.clip(np.rint(v), 0, 1023).astype(int)

    def respond(self, line: str) -> str:
        """The reply to one host line."""
        with self._lock:
            cmd = line.strip()
            if cmd == "?":
                if self._t0 is None:
                    self._t0 = self.clock.now()
                self.queries += 1
                return "T " + " ".join(str(v) for v in self.reading())
            if cmd == "I":
                return f"ID {self.config.name} 1.0"
            return "E unknown command"


_BOARDS: dict[str, SimTouchBoard] = {}
_LOCK = threading.Lock()


def mock_touch_board(name: str, config: TouchBoardConfig | None = None, *, fresh: bool = False) -> SimTouchBoard:
    """The simulated touch board of bench ``name`` (made on first use, or anew with ``fresh``)."""
    from sim.gantry import bench, bench_name

    name = bench_name(name)
    with _LOCK:
        b = _BOARDS.get(name)
        if b is None or fresh or config is not None:
            b = _BOARDS[name] = SimTouchBoard(config or TouchBoardConfig(), bench(name).clock)
        return b
