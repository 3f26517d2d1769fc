"""Progress of a run of generations: one line per generation, updated in place in a terminal.

In a terminal (stderr a TTY) the generation under way is one line rewritten in place —
``gen 2 (3/50) [######------] 52%  about 41 s left`` (generation 2, the third of 50) — and replaced by the generation's summary
when it ends, so each generation leaves exactly one line. Redirected (a log file, a pipe),
nothing is drawn: each generation prints its plain summary line, with k/N and the time left.
The time left is the mean wall time of the generations run so far in this call times
the generations still to run (the first generation's own rate until one has finished).
"""

from __future__ import annotations

import sys
import time

import click

BAR = 24


def duration(seconds: float) -> str:
    """A short human duration: 8 s, 4 min 05 s, 2 h 13 min."""
    s = max(0, int(round(seconds)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class GenerationProgress:
    """Draws the progress of generations ``first``..``total - 1`` and prints their summaries."""

    def __init__(self, first: int, total: int, *, quiet: bool = False, stream=None) -> None:
        self.first, self.total = first, total
        self.stream = stream if stream is not None else sys.stderr
        self.live = not quiet and _isatty(self.stream)
        self.t0 = time.monotonic()
        self.done = 0
        self._gen_start = self.t0
        self._drawn = 0.0

    def left(self, frac: float = 0.0) -> float | None:
        """Seconds left for the whole run, from the pace so far; None before any pace is known."""
        now = time.monotonic()
        remaining = self.total - self.first - self.done
        if self.done:
            per = (self._gen_start - self.t0) / self.done
            return per * (remaining - frac)
        if frac <= 0:
            return None
        return (now - self._gen_start) / frac * (remaining - frac)

    def begin(self, generation: int) -> None:
        self.generation = generation
        self._gen_start = time.monotonic()
        self._drawn = -1.0
        self.tick(0.0)

    def tick(self, frac: float) -> None:
        """The share ``frac`` of the generation under way is done (redrawn at most every 1 %)."""
        if not self.live or frac - self._drawn < 0.01:
            return
        self._drawn = frac
        fill = int(round(frac * BAR))
        left = self.left(frac)
        eta = f"  about {duration(left)} left" if left is not None else ""
        line = f"gen {self.generation} ({self.generation + 1}/{self.total}) [{'#' * fill}{'-' * (BAR - fill)}] {frac * 100:3.0f}%{eta}"
        self.stream.write("\r\033[K" + line)
        self.stream.flush()

    def end(self, text: str) -> None:
        """The generation finished: its summary line (``text``) replaces the progress line."""
        self.done += 1
        self._gen_start = time.monotonic()
        if self.live:
            self.stream.write("\r\033[K")
            self.stream.flush()
        left = self.left()
        tail = f", {duration(left)} left" if left is not None and self.first + self.done < self.total else ""
        click.echo(text.replace("{left}", tail))

    def clear(self) -> None:
        """Remove a half-drawn progress line (before an error or interrupt message)."""
        if self.live:
            self.stream.write("\r\033[K")
            self.stream.flush()


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
