"""The brightness range: the pixel levels that receptors read as 0 and 1.

From frames of a black and a white target round the mirror (``from_targets``: the
median level of the mirror's annulus in each), or from frames of the scene itself
(``from_scene``: low and high percentiles of the annulus, the scene's darkest and
brightest surfaces). Either way the result says how even the light is, and refuses a
range too narrow to read or a white that saturates the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calibration.mirror import mean_frame
from rig.gantry.calibration import BrightnessCalibration, CalibrationError, MirrorCalibration

STEP = "brightness"
MIN_RANGE = 20.0
"""Pixel levels: a narrower range reads the receptors in too few steps."""


@dataclass(frozen=True)
class BrightnessResult:
    calibration: BrightnessCalibration
    dark_spread: float          # levels between the 5th and 95th percentiles of the dark target (or scene's dark end)
    bright_spread: float
    warnings: tuple[str, ...]


def annulus(mirror: MirrorCalibration, shape: tuple[int, ...], margin: float = 3.0) -> np.ndarray:
    """The pixels of the mirror that show the world: between its radii, ``margin`` px inside each edge."""
    h, w = shape[:2]
    v, u = np.mgrid[0:h, 0:w]
    rho = np.hypot(u - mirror.centre[0], v - mirror.centre[1])
    m = (rho >= mirror.inner_radius + margin) & (rho <= mirror.outer_radius - margin)
    if not m.any():
        raise CalibrationError("the mirror calibration leaves no pixels between its radii", "mirror")
    return m


def _levels(frames, mirror: MirrorCalibration) -> np.ndarray:
    img = mean_frame(frames)
    if (img.shape[1], img.shape[0]) != mirror.image_size:
        raise CalibrationError(f"frames are {img.shape[1]}x{img.shape[0]}, the mirror was calibrated on "
                               f"{mirror.image_size[0]}x{mirror.image_size[1]}", "mirror")
    return img[annulus(mirror, img.shape)]


def _result(dark: float, bright: float, dark_spread: float, bright_spread: float, saturated: float) -> BrightnessResult:
    if saturated > 0.01:
        raise CalibrationError(f"{100 * saturated:.0f}% of the white reads 255: the camera saturates; "
                               "lower its exposure or gain", STEP)
    if bright - dark < MIN_RANGE:
        raise CalibrationError(f"dark {dark:.1f} and bright {bright:.1f} are only {bright - dark:.1f} levels apart "
                               f"(need {MIN_RANGE:g}); light the targets better", STEP)
    warnings = []
    for what, spread in (("dark", dark_spread), ("bright", bright_spread)):
        if spread > 0.2 * (bright - dark):
            warnings.append(f"the {what} level varies by {spread:.0f} levels across the mirror: the light is uneven")
    return BrightnessResult(BrightnessCalibration(dark=round(float(dark), 2), bright=round(float(bright), 2)),
                            float(dark_spread), float(bright_spread), tuple(warnings))


def from_targets(dark_frames, bright_frames, mirror: MirrorCalibration) -> BrightnessResult:
    """Dark and bright levels from frames of a black and a white target filling the mirror's view."""
    d, b = _levels(dark_frames, mirror), _levels(bright_frames, mirror)
    d5, dm, d95 = np.percentile(d, [5, 50, 95])
    b5, bm, b95 = np.percentile(b, [5, 50, 95])
    return _result(dm, bm, d95 - d5, b95 - b5, float(np.mean(b >= 254.5)))


def from_scene(frames, mirror: MirrorCalibration, low: float = 2.0, high: float = 98.0) -> BrightnessResult:
    """Dark and bright levels from the scene itself: the ``low`` and ``high`` percentiles of the
    annulus (the scene must show its darkest and brightest surfaces, e.g. black walls, white floor)."""
    lv = _levels(frames, mirror)
    dl, dm, bm, bh = np.percentile(lv, [max(low / 4, 0.0), low, high, min(high + (100 - high) * 0.75, 100.0)])
    return _result(dm, bm, 2 * (dm - dl), 2 * (bh - bm), float(np.mean(lv >= 254.5)))
