"""The conical-mirror unwarp and the virtual photoreceptors sampled from it (paper §6.1).

``Unwarper`` turns a camera frame into a panorama, azimuth × elevation in machine axes,
with one ``cv2.remap`` through maps precomputed from the calibration: column j looks
along machine azimuth 2πj/W; rows run from the mirror's highest elevation (row 0)
down to its lowest. ``Retina`` samples a robot's receptors from the panorama with the
same ``Optics`` meaning as the sim: each receptor's grid × grid rays at offsets
(i + ½)/g·α − α/2 round its axis, azimuth = virtual heading + direction + offset — so
"rotation of this visual field about the vertical axis" happens here, in software.
Pixel levels become brightness through the calibrated dark and bright levels; a value
is the mean of its rays, then noise and quantisation exactly as ``sim.vision`` does.
A ray above or below the mirror's band of elevations reads the band's edge.
"""

from __future__ import annotations

import logging
import math

import cv2
import numpy as np

from rig.gantry.calibration import BrightnessCalibration, MirrorCalibration
from rig.interface import ray_offsets, tilt

log = logging.getLogger(__name__)

TWO_PI = 2.0 * math.pi


class Unwarper:
    """Frame → panorama (``height`` × ``width`` float32 pixel levels) by precomputed remap."""

    def __init__(self, mirror: MirrorCalibration, width: int = 360, height: int = 90) -> None:
        self.mirror = mirror
        self.width, self.height = int(width), int(height)
        lo, hi = mirror.band
        self.band = (lo, hi)
        self.azimuths = np.arange(self.width) * (TWO_PI / self.width)
        self.elevations = hi - (np.arange(self.height) + 0.5) * ((hi - lo) / self.height)
        rho = mirror.radius(self.elevations)[:, None]
        psi = (mirror.azimuth_offset - self.azimuths) if mirror.flipped else (mirror.azimuth_offset + self.azimuths)
        cx, cy = mirror.centre
        self.map_x = (cx + rho * np.cos(psi)[None, :]).astype(np.float32)
        self.map_y = (cy - rho * np.sin(psi)[None, :]).astype(np.float32)

    def unwarp(self, frame: np.ndarray) -> np.ndarray:
        if frame.ndim == 3:
            frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        return cv2.remap(frame, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)

    def sample(self, panorama: np.ndarray, azimuth: np.ndarray, elevation: np.ndarray) -> np.ndarray:
        """Bilinear lookup at machine ``azimuth`` / ``elevation`` (broadcast arrays, radians)."""
        lo, hi = self.band
        col = (np.asarray(azimuth) % TWO_PI) * (self.width / TWO_PI)
        row = np.clip((hi - np.asarray(elevation)) * (self.height / (hi - lo)) - 0.5, 0.0, self.height - 1.0)
        col, row = np.broadcast_arrays(col, row)
        c0 = np.floor(col).astype(np.intp)
        r0 = np.minimum(np.floor(row).astype(np.intp), self.height - 2) if self.height > 1 else np.zeros_like(c0)
        fc, fr = col - c0, row - r0
        c0 %= self.width
        c1 = (c0 + 1) % self.width
        r1 = np.minimum(r0 + 1, self.height - 1)
        p = panorama
        top = p[r0, c0] * (1 - fc) + p[r0, c1] * fc
        bot = p[r1, c0] * (1 - fc) + p[r1, c1] * fc
        return top * (1 - fr) + bot * fr


class Retina:
    """One robot's virtual photoreceptors (``acceptance`` α, one for all or one each,
    ``directions`` relative to the heading, ``elevations`` of their axes, none for
    horizontal): each receptor's rays are
    sampled from the panorama at their azimuth and elevation, so a receptor the genotype
    tilts up or down reads a higher or lower row of the unwarped image."""

    def __init__(self, unwarper: Unwarper, brightness: BrightnessCalibration, acceptance,
                 directions: np.ndarray, grid: int, elevations: np.ndarray | None = None) -> None:
        self.unwarper = unwarper
        self.dark, self.span = brightness.dark, brightness.bright - brightness.dark
        self.directions = np.asarray(directions, dtype=float).reshape(-1)
        self.elevations = (np.zeros(self.directions.size) if elevations is None
                           else np.asarray(elevations, dtype=float).reshape(-1))
        if self.elevations.size != self.directions.size:
            raise ValueError(f"got {self.elevations.size} elevations for {self.directions.size} receptors")
        self.grid = int(grid)
        # one α for all, or one per receptor (Optics.acceptances): offsets (k, g) either way
        acc = np.broadcast_to(np.asarray(acceptance, dtype=float), self.directions.shape)
        self.offsets = ray_offsets(acc, self.grid)                          # (k, g)
        lo, hi = unwarper.band
        if self.directions.size:
            low, high = float(tilt(self.offsets.min(), self.elevations.min())), float(tilt(self.offsets.max(), self.elevations.max()))
            if low < lo - 1e-9 or high > hi + 1e-9:
                log.info("receptor rays span %.1f..%.1f deg of elevation; the mirror shows %.1f..%.1f deg, beyond it the band's edge is read",
                         math.degrees(low), math.degrees(high), math.degrees(lo), math.degrees(hi))

    @property
    def count(self) -> int:
        return self.directions.size

    def brightness(self, panorama: np.ndarray, heading: float) -> np.ndarray:
        """Mean brightness in [0, 1] of each receptor's rays (k,), noise-free; ``heading`` in machine axes."""
        if not self.count:
            return np.zeros(0)
        az = (heading + self.directions)[:, None, None] + self.offsets[:, None, :]      # (k, 1, g): azimuth columns
        el = tilt(self.offsets[:, :, None], self.elevations[:, None, None])           # (k, g, 1): elevation rows
        levels = self.unwarper.sample(panorama, az, el)                                # (k, g, g)
        b = np.clip((levels - self.dark) / self.span, 0.0, 1.0)
        return b.reshape(self.count, -1).mean(axis=1)


def noisy_levels(v: np.ndarray, noise_std: float, levels: int | None, rng: np.random.Generator | None) -> np.ndarray:
    """``sim.vision.receptor_values``' last stage: + N(0, σ), clip to [0, 1], round to ``levels`` levels."""
    v = np.array(v, dtype=float)
    if noise_std > 0:
        v += noise_std * rng.standard_normal(v.shape)
        np.clip(v, 0.0, 1.0, out=v)
    if levels:
        q = levels - 1
        v = np.round(v * q) / q
    return v
