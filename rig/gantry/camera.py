"""Camera frames for the gantry: pluggable sources by URL scheme, timestamps, drop counting.

``open_camera(url)`` picks a source: a scheme registered with ``register_frame_source``
(the simulated camera registers ``sim``; rig code never imports it), else OpenCV's
``VideoCapture`` on a device index ("0"), a file, or a stream URL (rtsp://, http://).
A source only grabs: ``grab() -> (image, timestamp or None, sequence number or None)``.
``Camera`` adds what a rig needs: frames converted to 8-bit gray, stamped on the rig's
clock, frames older than asked for skipped (counted ``late``), gaps in the sequence
counted ``dropped``, and a deadline on every capture.
"""

from __future__ import annotations

import contextlib
import logging
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

import cv2
import numpy as np

from rig.interface import RigError

log = logging.getLogger(__name__)


class CameraError(RigError):
    """No frames: a camera that cannot be opened, or stops delivering."""


class FrameSource(Protocol):
    def grab(self) -> tuple[np.ndarray, float | None, int | None]: ...

    def close(self) -> None: ...


FRAME_SOURCES: dict[str, Callable[[str], FrameSource]] = {}
"""URL scheme → factory(url) of a frame source."""


def register_frame_source(scheme: str, factory: Callable[[str], FrameSource]) -> None:
    FRAME_SOURCES[scheme] = factory


@dataclass(frozen=True)
class Frame:
    image: np.ndarray      # (h, w) uint8 gray
    time: float            # on the rig's clock
    seq: int               # frames delivered by this camera, from 1


class OpenCVSource:
    """``cv2.VideoCapture`` on a device index, a file path or a stream URL."""

    def __init__(self, target: int | str) -> None:
        self.target = target
        with quiet_opencv():  # a missing device is our one-line CameraError, not OpenCV's warnings
            self.cap = cv2.VideoCapture(target)
        if not self.cap.isOpened():
            raise CameraError(f"camera {target!r}: OpenCV cannot open it")
        self._file = isinstance(target, str) and Path(target).exists()

    def grab(self) -> tuple[np.ndarray, float | None, int | None]:
        ok, img = self.cap.read()
        if not ok or img is None:
            raise CameraError(f"camera {self.target!r}: no frame (end of file or device gone)")
        seq = int(self.cap.get(cv2.CAP_PROP_POS_FRAMES)) if self._file else None
        return img, None, seq

    def close(self) -> None:
        self.cap.release()


def open_source(url: str) -> FrameSource:
    """The frame source a camera URL names (see the module docstring)."""
    scheme = urllib.parse.urlsplit(url).scheme if "://" in url else ""
    if scheme in FRAME_SOURCES:
        try:
            return FRAME_SOURCES[scheme](url)
        except (ValueError, OSError) as e:
            raise CameraError(f"camera {url}: {e}") from None
    if url.isdigit():
        return OpenCVSource(int(url))
    if scheme in ("", "file", "rtsp", "rtsps", "http", "https", "udp", "tcp"):
        if scheme in ("", "file") and not Path(url.removeprefix("file://")).exists():
            known = ", ".join(sorted(FRAME_SOURCES)) or "none registered"
            raise CameraError(f"camera {url!r}: no such file or device index (other schemes: {known})")
        return OpenCVSource(url.removeprefix("file://"))
    known = ", ".join(sorted(FRAME_SOURCES)) or "none registered"
    raise CameraError(f"camera {url!r}: unknown scheme {scheme!r} (registered: {known}; sim:// needs sim.gantry loaded)")


class Camera:
    """A frame source with timestamps on ``clock`` and drop/late accounting."""

    def __init__(self, source: FrameSource, name: str, clock, *, timeout: float = 2.0, max_skip: int = 30) -> None:
        self.source, self.name, self.clock = source, name, clock
        self.timeout, self.max_skip = timeout, max_skip
        self.frames = 0
        self.dropped = 0
        self.late = 0
        self._last_seq: int | None = None
        self._closed = False

    def capture(self, not_before: float | None = None) -> Frame:
        """The next frame taken at or after ``not_before`` (rig clock); older ones count as late."""
        deadline = self.clock.now() + self.timeout
        skipped = 0
        while True:
            if self._closed:
                raise CameraError(f"camera {self.name}: closed")
            img, t, seq = self.source.grab()
            t = self.clock.now() if t is None else t
            if seq is not None:
                if self._last_seq is not None and seq > self._last_seq + 1:
                    self.dropped += seq - self._last_seq - 1
                self._last_seq = seq
            if not_before is None or t >= not_before:
                break
            self.late += 1
            skipped += 1
            if skipped > self.max_skip or self.clock.now() > deadline:
                raise CameraError(f"camera {self.name}: no fresh frame within {self.timeout:g} s ({skipped} stale)")
        if img.ndim == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        if img.dtype != np.uint8:
            img = np.clip(img, 0, 255).astype(np.uint8)
        self.frames += 1
        return Frame(img, float(t), self.frames)

    def stage(self, scene) -> None:
        """Tell the source which scene an episode needs (a simulated bench builds it; a real rig logs it)."""
        stage = getattr(self.source, "stage", None)
        if stage is not None:
            stage(scene)
        else:
            log.info("camera %s: the rig must hold scene %r", self.name, getattr(scene, "name", scene))

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.source.close()


def open_camera(url: str, clock=None, **kw) -> Camera:
    """``Camera`` on the source ``url`` names; ``clock`` defaults to the source's own, else monotonic."""
    src = open_source(url)
    if clock is None:
        clock = getattr(src, "clock", None)
    if clock is None:
        from rig.gantry.grbl import MonotonicClock
        clock = MonotonicClock()
    return Camera(src, url, clock, **kw)


@contextlib.contextmanager
def quiet_opencv():
    """OpenCV's own log lines (its warnings on stderr) off for the block, unless logging at debug."""
    if log.isEnabledFor(logging.DEBUG):
        yield
        return
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        yield
    finally:
        cv2.utils.logging.setLogLevel(level)
