"""The calibration file: everything the gantry backend must know about one physical rig.

One TOML file, written by ``rig calibrate`` (issue 7) and read by ``GantryRig``::

    format = 1
    rig_id = "toytown-1"
    date = "2026-01-31"

    [mirror]                      # rig calibrate mirror
    image_size = [640, 480]       # px, the camera frame the rest refers to
    centre = [321.5, 238.0]       # px, the cone's axis in the image
    inner_radius = 8.0            # px, apex: inside it the camera sees itself
    outer_radius = 220.0          # px, the mirror's rim
    model = "cone"                # radial→elevation map: "cone" or "table"
    half_angle = 1.0472           # rad, cone surface off its axis (cone model)
    focal_px = 184.6              # px, pinhole focal length (cone model)
    radii = []                    # px, increasing (table model) ...
    elevations = []               # rad, the elevation seen at each radius (table model)
    azimuth_offset = 0.0          # rad, image angle (CCW, y up) of machine +x
    flipped = false               # true if the image angle runs clockwise with machine azimuth

    [gantry]                      # rig calibrate gantry
    steps_per_mm = [80.0, 80.0, 400.0]
    travel = [600.0, 600.0, 100.0]      # mm, measured machine travel; the table frame is [0, travel]
    soft_min = [5.0, 5.0]               # mm (table frame), no target is ever sent outside [soft_min, soft_max]
    soft_max = [595.0, 595.0]
    park = [300.0, 300.0]               # mm, where close() leaves the carriage
    feed_rate = 6000.0                  # mm/min, stepped moves
    home_on_connect = true
    force_origin = false                # the machine's build: HOMING_FORCE_SET_ORIGIN ("Z" in $I's [OPT:])
    homing_dir_mask = 0                 # its $23 when calibrated
    work_offset = [0.0, 0.0, 0.0]       # mm, its WCO (G54 + G92) when calibrated

    [arena]                       # rig calibrate gantry: world (metres) → machine (mm)
    origin = [300.0, 300.0]       # mm, machine position of the world origin
    scale = 180.0                 # mm per world metre
    rotation = 0.0                # rad, machine angle of world +x

    [brightness]                  # rig calibrate brightness
    dark = 20.0                   # pixel level read as brightness 0
    bright = 230.0                # pixel level read as brightness 1

    [[touch.channels]]            # rig calibrate touch (none: virtual touch)
    channel = 0                   # index in the touch board's "T" line
    angle = 0.0                   # rad, machine-frame bearing of the sensor round the mirror
    kind = "bumper"               # "bumper" or "whisker"
    threshold = 512               # raw reading at or above which it is pressed
    invert = false                # true if pressed reads low

A missing, stale (older format, or no longer matching the device or camera) or
malformed file raises ``CalibrationError`` naming the ``rig calibrate <step>`` to re-run.
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from rig import safeio
from rig.interface import ToytownError

FORMAT_VERSION = 1
STEPS = ("mirror", "gantry", "touch", "brightness")
"""The ``rig calibrate`` steps, in the order a new rig runs them."""

_SECTION_STEP = {"mirror": "mirror", "gantry": "gantry", "arena": "gantry", "brightness": "brightness", "touch": "touch"}


class CalibrationError(ToytownError):
    """The calibration cannot be used; the message names the step to re-run."""

    def __init__(self, message: str, step: str | None = None) -> None:
        self.step = step
        if step is not None and "rig calibrate" not in message:
            message = f"{message}; re-run `rig calibrate {step}`"
        super().__init__(message)


# ---------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class MirrorCalibration:
    """Where the conical mirror sits in the image and which elevation each radius sees."""

    image_size: tuple[int, int] = (640, 480)
    centre: tuple[float, float] = (320.0, 240.0)
    inner_radius: float = 8.0
    outer_radius: float = 220.0
    model: str = "cone"
    half_angle: float = math.radians(60)
    focal_px: float = 184.6
    radii: tuple[float, ...] = ()
    elevations: tuple[float, ...] = ()
    azimuth_offset: float = 0.0
    flipped: bool = False

    def __post_init__(self) -> None:
        if not all(isinstance(v, (int, float)) and float(v).is_integer() for v in self.image_size):
            raise ValueError(f"image_size must be whole pixels, got {list(self.image_size)}")
        object.__setattr__(self, "image_size", tuple(int(v) for v in self.image_size))
        object.__setattr__(self, "centre", tuple(float(v) for v in self.centre))
        object.__setattr__(self, "radii", tuple(float(v) for v in self.radii))
        object.__setattr__(self, "elevations", tuple(float(v) for v in self.elevations))
        if len(self.image_size) != 2 or min(self.image_size) < 1:
            raise ValueError(f"image_size must be two positive ints, got {self.image_size}")
        if len(self.centre) != 2:
            raise ValueError("centre must be [x, y]")
        if not 0 <= self.inner_radius < self.outer_radius:
            raise ValueError(f"need 0 <= inner_radius < outer_radius, got {self.inner_radius}, {self.outer_radius}")
        _check_mirror_in_image(self)
        if self.model == "cone":
            if not 0 < self.half_angle < math.pi / 2:
                raise ValueError(f"half_angle must be in (0, pi/2), got {self.half_angle}")
            if not self.focal_px > 0:
                raise ValueError(f"focal_px must be positive, got {self.focal_px}")
            if math.atan(self.outer_radius / self.focal_px) >= self.half_angle:
                raise ValueError("outer_radius looks past the cone's surface (atan(outer/focal) >= half_angle)")
        elif self.model == "table":
            r, e = np.asarray(self.radii), np.asarray(self.elevations)
            if r.size < 2 or r.size != e.size:
                raise ValueError("a table model needs radii and elevations of equal length, at least 2")
            if np.any(np.diff(r) <= 0) or not (np.all(np.diff(e) < 0) or np.all(np.diff(e) > 0)):
                raise ValueError("table radii must increase and elevations change monotonically")
            if np.any(np.abs(e) >= math.pi / 2):
                raise ValueError("table elevations must lie in (-pi/2, pi/2)")
        else:
            raise ValueError(f"model must be 'cone' or 'table', got {self.model!r}")

    def elevation(self, rho: np.ndarray) -> np.ndarray:
        """Elevation (rad, up from horizontal) of the world ray seen at image radius ``rho``.

        Cone model: the pinhole ray at φ = atan(ρ/f) off the axis meets a cone of
        half-angle θ and leaves at elevation 2θ − π/2 − φ (the meridional reflection).
        """
        rho = np.asarray(rho, dtype=float)
        if self.model == "cone":
            return 2 * self.half_angle - math.pi / 2 - np.arctan(rho / self.focal_px)
        r, e = np.asarray(self.radii), np.asarray(self.elevations)
        return np.interp(rho, r, e)

    def radius(self, elevation: np.ndarray) -> np.ndarray:
        """Image radius (px) at which the world ray of ``elevation`` is seen (inverse of ``elevation``)."""
        el = np.asarray(elevation, dtype=float)
        if self.model == "cone":
            phi = 2 * self.half_angle - math.pi / 2 - el
            return self.focal_px * np.tan(np.clip(phi, 0.0, self.half_angle))
        r, e = np.asarray(self.radii), np.asarray(self.elevations)
        if e[0] > e[-1]:
            return np.interp(el, e[::-1], r[::-1])
        return np.interp(el, e, r)

    @property
    def band(self) -> tuple[float, float]:
        """The elevations the mirror shows, (lowest, highest) in radians."""
        a, b = self.elevation(np.array([self.inner_radius, self.outer_radius]))
        return (float(min(a, b)), float(max(a, b)))


@dataclass(frozen=True)
class GantryCalibration:
    """The machine: its settings, travel, and the soft limits toytown keeps inside."""

    steps_per_mm: tuple[float, float, float] = (80.0, 80.0, 400.0)
    travel: tuple[float, float, float] = (600.0, 600.0, 100.0)
    soft_min: tuple[float, float] = (5.0, 5.0)
    soft_max: tuple[float, float] = (595.0, 595.0)
    park: tuple[float, float] = (300.0, 300.0)
    feed_rate: float = 6000.0
    home_on_connect: bool = True
    force_origin: bool = False
    homing_dir_mask: int = 0
    work_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def machine_low(self) -> tuple[float, float]:
        """Machine position (mm) of the table frame's corner, by the recorded convention
        (``rig.gantry.grbl.MachineFrame.low``): table = MPos − machine_low."""
        if not self.home_on_connect:
            return (0.0, 0.0)
        return tuple(0.0 if self.force_origin and self.homing_dir_mask >> i & 1 else -self.travel[i] for i in range(2))

    @property
    def convention(self) -> str:
        if not self.home_on_connect:
            return "power-up origin (homing off)"
        return f"{'force-origin' if self.force_origin else 'default (negative space)'}, $23={self.homing_dir_mask}"

    def __post_init__(self) -> None:
        if isinstance(self.homing_dir_mask, bool) or int(self.homing_dir_mask) != self.homing_dir_mask or not 0 <= self.homing_dir_mask <= 7:
            raise ValueError(f"homing_dir_mask must be a whole number 0..7 (GRBL's $23), got {self.homing_dir_mask}")
        object.__setattr__(self, "homing_dir_mask", int(self.homing_dir_mask))
        for n, size in (("steps_per_mm", 3), ("travel", 3), ("soft_min", 2), ("soft_max", 2), ("park", 2), ("work_offset", 3)):
            v = tuple(float(x) for x in getattr(self, n))
            if len(v) != size:
                raise ValueError(f"{n} must have {size} values, got {len(v)}")
            object.__setattr__(self, n, v)
        if min(self.steps_per_mm) <= 0 or min(self.travel) <= 0:
            raise ValueError("steps_per_mm and travel must be positive")
        for i, axis in enumerate("XY"):
            if not 0 <= self.soft_min[i] < self.soft_max[i] <= self.travel[i]:
                raise ValueError(f"{axis} soft limits [{self.soft_min[i]}, {self.soft_max[i]}] must lie inside the travel [0, {self.travel[i]}]")
            if not self.soft_min[i] <= self.park[i] <= self.soft_max[i]:
                raise ValueError(f"park {axis}={self.park[i]} is outside the soft limits")
        if not self.feed_rate > 0:
            raise ValueError("feed_rate must be positive")
        _check_machine_ranges(self)


@dataclass(frozen=True)
class ArenaCalibration:
    """The world frame (metres, the scene's) placed in machine coordinates (mm)."""

    origin: tuple[float, float] = (300.0, 300.0)
    scale: float = 180.0
    rotation: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))
        if len(self.origin) != 2:
            raise ValueError("origin must be [x, y]")
        if not self.scale > 0:
            raise ValueError(f"scale must be positive, got {self.scale}")
        if self.scale > MAX_ARENA_SCALE:
            raise ValueError(f"scale {self.scale:g} mm per world metre is more than {MAX_ARENA_SCALE:g}")

    def to_machine(self, xy: np.ndarray) -> np.ndarray:
        """World positions (..., 2) in metres → machine positions (..., 2) in mm."""
        xy = np.asarray(xy, dtype=float)
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        x, y = xy[..., 0], xy[..., 1]
        return np.stack([self.origin[0] + self.scale * (c * x - s * y),
                         self.origin[1] + self.scale * (s * x + c * y)], axis=-1)

    def to_world(self, mxy: np.ndarray) -> np.ndarray:
        """Machine positions (..., 2) in mm → world positions (..., 2) in metres."""
        mxy = np.asarray(mxy, dtype=float)
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        dx, dy = (mxy[..., 0] - self.origin[0]) / self.scale, (mxy[..., 1] - self.origin[1]) / self.scale
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


@dataclass(frozen=True)
class BrightnessCalibration:
    """Pixel levels that map to receptor brightness 0 and 1."""

    dark: float = 20.0
    bright: float = 230.0

    def __post_init__(self) -> None:
        if not 0 <= self.dark < self.bright <= 255:
            raise ValueError(f"need 0 <= dark < bright <= 255, got dark={self.dark}, bright={self.bright}")


@dataclass(frozen=True)
class TouchChannel:
    """One sensor of the touch board, fixed round the (non-rotating) mirror."""

    channel: int
    angle: float
    kind: str = "bumper"
    threshold: int = 512
    invert: bool = False

    def __post_init__(self) -> None:
        if self.channel < 0:
            raise ValueError(f"channel must be >= 0, got {self.channel}")
        if self.kind not in ("bumper", "whisker"):
            raise ValueError(f"touch kind must be 'bumper' or 'whisker', got {self.kind!r}")
        if self.channel > MAX_TOUCH_CHANNEL:
            raise ValueError(f"channel must be at most {MAX_TOUCH_CHANNEL}, got {self.channel}")
        if not 0 <= self.threshold <= TOUCH_FULL_SCALE:
            raise ValueError(f"threshold must be in [0, {TOUCH_FULL_SCALE}] (the board's raw range), got {self.threshold}")


@dataclass(frozen=True)
class TouchCalibration:
    channels: tuple[TouchChannel, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "channels", tuple(self.channels))
        idx = [c.channel for c in self.channels]
        if len(set(idx)) != len(idx):
            raise ValueError(f"touch channels repeat: {sorted(idx)}")


# ---------------------------------------------------------------------------- ranges
# Values that parse but cannot describe a real rig; each check names the field.

MAX_IMAGE_SIDE = 16384
"""px: a larger frame is a typo (and its unwarp maps would not fit in memory)."""
MAX_STEPS_PER_MM = 10_000.0
MAX_TRAVEL_MM = 10_000.0
MAX_FEED_RATE = 1e6
"""mm/min"""
MAX_ARENA_SCALE = 1e5
"""mm per world metre"""
MAX_TOUCH_CHANNEL = 63
TOUCH_FULL_SCALE = 1023
"""The touch board's raw readings are 0..1023 (README: touch board line protocol)."""


def _check_mirror_in_image(m: "MirrorCalibration") -> None:
    w, h = m.image_size
    if max(w, h) > MAX_IMAGE_SIDE:
        raise ValueError(f"image_size {w}x{h} is larger than {MAX_IMAGE_SIDE} px a side")
    cx, cy = m.centre
    if not (0 <= cx < w and 0 <= cy < h):
        raise ValueError(f"centre ({cx:g}, {cy:g}) is off the {w}x{h} image")
    slack = 2.0 + 0.005 * 2 * m.outer_radius  # px: a rim detected a hair past the frame's edge
    if min(cx, cy, w - cx, h - cy) + slack < m.outer_radius:
        raise ValueError(f"the rim (outer_radius {m.outer_radius:g} px round ({cx:g}, {cy:g})) runs off the "
                         f"{w}x{h} image, where the unwarp could only repeat the edge")
    if m.model == "cone" and m.focal_px > 1e6:
        raise ValueError(f"focal_px {m.focal_px:g} is more than 1e6 px")
    if len(m.radii) > 10_000:
        raise ValueError(f"the table model holds {len(m.radii)} radii, more than 10000")


def _check_machine_ranges(g: "GantryCalibration") -> None:
    for name, hi in (("steps_per_mm", MAX_STEPS_PER_MM), ("travel", MAX_TRAVEL_MM)):
        v = getattr(g, name)
        if max(v) > hi:
            raise ValueError(f"{name} {list(v)} holds a value above {hi:g}")
    if g.feed_rate > MAX_FEED_RATE:
        raise ValueError(f"feed_rate {g.feed_rate:g} mm/min is more than {MAX_FEED_RATE:g}")


@dataclass(frozen=True)
class Calibration:
    """A whole rig's calibration (see the module docstring for the file)."""

    rig_id: str
    date: _dt.date
    mirror: MirrorCalibration = field(default_factory=MirrorCalibration)
    gantry: GantryCalibration = field(default_factory=GantryCalibration)
    arena: ArenaCalibration = field(default_factory=ArenaCalibration)
    brightness: BrightnessCalibration = field(default_factory=BrightnessCalibration)
    touch: TouchCalibration = field(default_factory=TouchCalibration)
    format: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        ox, oy = self.arena.origin
        tx, ty = self.gantry.travel[:2]
        if not (0 <= ox <= tx and 0 <= oy <= ty):
            raise CalibrationError(f"[arena] origin ({ox:g}, {oy:g}) mm lies outside the machine's travel "
                                   f"[0, {tx:g}] x [0, {ty:g}] mm", "gantry")

    def check_device(self, settings: Mapping[int, float], source: str = "the gantry", *, frame=None,
                     work_offset: tuple[float, ...] | None = None) -> None:
        """Raise if GRBL's settings ($100–$102 steps/mm, $130–$132 travel), its coordinate
        convention (``frame``: a ``rig.gantry.grbl.MachineFrame``) or its work offset no longer
        match the calibration; each message says what to do."""
        g = self.gantry
        if frame is not None:
            now = (frame.homing, frame.force_origin, frame.homing_dir_mask) if frame.homing else (False,)
            then = (g.home_on_connect, g.force_origin, g.homing_dir_mask) if g.home_on_connect else (False,)
            if now != then:
                conv = (f"{'force-origin' if frame.force_origin else 'default (negative space)'}, $23={frame.homing_dir_mask}"
                        if frame.homing else "power-up origin (homing off)")
                raise CalibrationError(f"calibration {self.rig_id} was made on a machine with coordinate convention {g.convention}, "
                                       f"but {source} now has {conv}: its soft limits would be in the wrong place; set the "
                                       f"machine back, or re-run `rig calibrate gantry`", "gantry")
        if work_offset is not None and any(abs(float(a) - float(b)) > 1e-3 for a, b in zip(work_offset, g.work_offset)):
            was = ", ".join(f"{a}{v:g}" for a, v in zip("XYZ", g.work_offset))
            now_s = ", ".join(f"{v:g}" for v in work_offset)
            raise CalibrationError(f"calibration {self.rig_id}: the work offset (G54 + G92) of {source} is now ({now_s}) mm but was "
                                   f"({', '.join(f'{v:g}' for v in g.work_offset)}) when calibrated (another sender changed it): "
                                   f"restore it with `G10 L2 P1 {was.replace(', ', ' ')}`, or re-run `rig calibrate gantry`", "gantry")
        for i, axis in enumerate("XYZ"):
            for key, want, what in ((100 + i, self.gantry.steps_per_mm[i], "steps/mm"), (130 + i, self.gantry.travel[i], "max travel")):
                got = settings.get(key)
                if got is not None and not math.isclose(got, want, rel_tol=1e-3, abs_tol=1e-3):
                    raise CalibrationError(f"calibration {self.rig_id} is stale: {source} has ${key}={got:g} ({axis} {what}) but the calibration has {want:g}", "gantry")

    def check_camera(self, image_shape: tuple[int, ...], source: str = "the camera") -> None:
        """Raise if the camera's frames are not the size the mirror was calibrated on."""
        h, w = image_shape[:2]
        if (w, h) != self.mirror.image_size:
            raise CalibrationError(f"calibration {self.rig_id} is stale: {source} gives {w}x{h} frames, the mirror was calibrated on {self.mirror.image_size[0]}x{self.mirror.image_size[1]}", "mirror")


# ---------------------------------------------------------------------------- TOML


def calibration_from_table(d: Mapping[str, Any], source: str = "<calibration>") -> Calibration:
    """Build and validate a calibration from a parsed TOML table; errors name ``source`` and the step."""
    if not isinstance(d, Mapping):
        raise CalibrationError(f"{source}: not a calibration table", STEPS[0])
    fmt = d.get("format")
    if fmt != FORMAT_VERSION or type(fmt) is not int:  # 1.0 or true is not the format tag 1
        if isinstance(fmt, int) and not isinstance(fmt, bool) and fmt < FORMAT_VERSION:
            raise CalibrationError(f"{source}: calibration format {fmt} is stale (this toytown reads format {FORMAT_VERSION}); "
                                   f"re-run `rig calibrate {STEPS[0]}` and the steps after it", STEPS[0])
        raise CalibrationError(f"{source}: missing or unknown calibration 'format' {fmt!r} (expected {FORMAT_VERSION}); "
                               f"re-run `rig calibrate {STEPS[0]}` and the steps after it", STEPS[0])
    unknown = sorted(set(d) - {"format", "rig_id", "date", *_SECTION_STEP})
    if unknown:
        raise CalibrationError(f"{source}: unknown field(s) {', '.join(unknown)}", STEPS[0])
    rig_id = d.get("rig_id")
    if not isinstance(rig_id, str) or not rig_id:
        raise CalibrationError(f"{source}: 'rig_id' must be a non-empty string", STEPS[0])
    date = d.get("date")
    if isinstance(date, str):
        try:
            date = _dt.date.fromisoformat(date)
        except ValueError:
            raise CalibrationError(f"{source}: 'date' {date!r} is not an ISO date", STEPS[0]) from None
    if isinstance(date, _dt.datetime):
        date = date.date()
    if not isinstance(date, _dt.date):
        raise CalibrationError(f"{source}: 'date' must be a date (YYYY-MM-DD)", STEPS[0])
    sections: dict[str, Any] = {}
    for name, cls in (("mirror", MirrorCalibration), ("gantry", GantryCalibration), ("arena", ArenaCalibration),
                      ("brightness", BrightnessCalibration)):
        step = _SECTION_STEP[name]
        if name not in d:
            raise CalibrationError(f"{source}: no [{name}] section", step)
        sections[name] = _section(cls, d[name], f"{source} [{name}]", step)
    sections["touch"] = _touch(d.get("touch", {}), f"{source} [touch]")
    if len(rig_id) > 200:
        raise CalibrationError(f"{source}: 'rig_id' is {len(rig_id)} characters long, more than 200", STEPS[0])
    try:
        return Calibration(rig_id=rig_id, date=date, **sections)
    except CalibrationError as e:  # a check across sections (the arena inside the travel)
        raise CalibrationError(f"{source}: {e}", e.step) from None


def _section(cls, table: Any, where: str, step: str):
    if not isinstance(table, Mapping):
        raise CalibrationError(f"{where}: must be a table", step)
    known = {f.name: f for f in fields(cls)}
    extra = sorted(set(table) - set(known))
    if extra:
        raise CalibrationError(f"{where}: unknown field(s) {', '.join(extra)}", step)
    kw = {}
    for k, v in table.items():
        default = getattr(cls(), k) if cls is not TouchChannel else None
        kw[k] = _value(v, default, f"{where} '{k}'", step)
    try:
        return cls(**kw)
    except (TypeError, ValueError) as e:
        raise CalibrationError(f"{where}: {e}", step) from None


def _value(v: Any, default: Any, where: str, step: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(v, bool):
            raise CalibrationError(f"{where} must be true or false, got {v!r}", step)
        return v
    if isinstance(default, str):
        if not isinstance(v, str):
            raise CalibrationError(f"{where} must be a string, got {v!r}", step)
        return v
    if isinstance(default, tuple):
        if not isinstance(v, list):
            raise CalibrationError(f"{where} must be an array of numbers, got {v!r}", step)
        return tuple(_number(x, where, step) for x in v)
    return _number(v, where, step)


def _number(v: Any, where: str, step: str) -> float:
    f = safeio.number(v, where, error=lambda m: CalibrationError(m, step))  # finite; a huge int too
    return v if isinstance(v, int) else f


def _touch(table: Any, where: str) -> TouchCalibration:
    if not isinstance(table, Mapping) or set(table) - {"channels"}:
        raise CalibrationError(f"{where}: must hold only [[touch.channels]] tables", "touch")
    chans = table.get("channels", [])
    if not isinstance(chans, list):
        raise CalibrationError(f"{where}: 'channels' must be an array of tables", "touch")
    out = []
    for i, c in enumerate(chans):
        w = f"{where} channels[{i}]"
        if not isinstance(c, Mapping):
            raise CalibrationError(f"{w}: must be a table", "touch")
        extra = sorted(set(c) - {"channel", "angle", "kind", "threshold", "invert"})
        if extra or "channel" not in c or "angle" not in c:
            raise CalibrationError(f"{w}: needs 'channel' and 'angle' (optional kind, threshold, invert), got {sorted(c)}", "touch")
        if isinstance(c["channel"], bool) or not isinstance(c["channel"], int):
            raise CalibrationError(f"{w} 'channel' must be a whole number", "touch")
        try:
            out.append(TouchChannel(channel=c["channel"], angle=float(_number(c["angle"], w, "touch")),
                                    kind=_value(c.get("kind", "bumper"), "", f"{w} 'kind'", "touch"),
                                    threshold=int(_number(c.get("threshold", 512), f"{w} 'threshold'", "touch")),
                                    invert=_value(c.get("invert", False), False, f"{w} 'invert'", "touch")))
        except ValueError as e:
            raise CalibrationError(f"{w}: {e}", "touch") from None
    try:
        return TouchCalibration(tuple(out))
    except ValueError as e:
        raise CalibrationError(f"{where}: {e}", "touch") from None


def calibration_to_table(cal: Calibration) -> dict[str, Any]:
    """The TOML table ``calibration_from_table`` reads back to an equal calibration."""
    d: dict[str, Any] = {"format": cal.format, "rig_id": cal.rig_id, "date": cal.date.isoformat()}
    for name in ("mirror", "gantry", "arena", "brightness"):
        sec = getattr(cal, name)
        d[name] = {f.name: (list(v) if isinstance(v := getattr(sec, f.name), tuple) else v) for f in fields(sec)}
    d["touch"] = {"channels": [{f.name: getattr(c, f.name) for f in fields(c)} for c in cal.touch.channels]}
    return d


MAX_CALIBRATION_BYTES = 1 << 20


def read_calibration_table(p: Path) -> dict:
    """The parsed TOML of a calibration file, read with bounds (size, nesting; regular files only)."""
    return safeio.load_toml(p, limit=MAX_CALIBRATION_BYTES, error=lambda m: CalibrationError(m, STEPS[0]),
                            what="calibration file")


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file; a missing or unreadable one names the first step to run."""
    p = Path(path)
    if not p.exists():
        raise CalibrationError(f"{p}: no calibration file; run `rig calibrate {STEPS[0]}` (then {', '.join(STEPS[1:])}) to make one", STEPS[0])
    return calibration_from_table(read_calibration_table(p), str(p))


def save_calibration(cal: Calibration, path: str | Path) -> Path:
    """Write ``cal`` as TOML (atomically: a temporary file renamed over the target)."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(dumps_toml(calibration_to_table(cal)), encoding="utf-8")
    tmp.replace(p)
    return p


def with_section(cal: Calibration, **sections: Any) -> Calibration:
    """A copy of ``cal`` with some sections replaced and today's date (for the calibration tool)."""
    return replace(cal, date=_dt.date.today(), **sections)


# -------------------------------------------------------------- a TOML writer for this file


def dumps_toml(d: Mapping[str, Any]) -> str:
    """TOML text for a table of scalars, arrays of scalars, sub-tables and arrays of tables."""
    out: list[str] = []
    _emit(d, [], out)
    return "\n".join(out).lstrip("\n") + "\n"


def _emit(d: Mapping[str, Any], path: list[str], out: list[str]) -> None:
    subs = []
    for k, v in d.items():
        if isinstance(v, Mapping):
            subs.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            subs.append((k, v))
        else:
            out.append(f"{k} = {_scalar(v)}")
    for k, v in subs:
        if isinstance(v, Mapping):
            if any(not isinstance(x, Mapping) and not (isinstance(x, list) and x and isinstance(x[0], Mapping)) for x in v.values()) or not v:
                out += ["", f"[{'.'.join(path + [k])}]"]
            _emit(v, path + [k], out)
        else:
            for item in v:
                out += ["", f"[[{'.'.join(path + [k])}]]"]
                _emit(item, path + [k], out)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
