"""The conical mirror in the image: centre and radii, the radial→elevation map, the azimuth.

``detect_mirror`` finds the mirror's rim (outer circle) and apex (inner circle: inside
it the camera sees itself) in one or more frames. A first estimate comes from Hough
circles (``cv2.HoughCircles``) on an image whose light has been evened out (the log of
the levels turns a lamp's gain field into a slow offset); if Hough finds no circle that
the edges confirm, the contours of an Otsu threshold of the same image stand in
(``method`` says which was used). The estimate is then refined from sub-pixel edges
along rays from the centre and a robust least-squares circle fit, which is what makes
the result accurate to a fraction of a pixel under gradients, vignetting and noise.

The radial→elevation map comes either from the cone's geometry (``cone_focal``: the
half-angle and the pinhole focal length, or the camera's height above the apex and the
rim's radius, which fix the focal length with the detected rim) or from a marker of
known height seen at several distances (``marker_radii`` finds it in a frame,
``fit_elevation_map`` turns the sightings into a smooth, monotonic table). ``fit_azimuth`` finds the image
angle of machine +x and the handedness from the bearings at which a marker was seen.
``draw_detection`` draws the result for the user to check.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np

from rig.gantry.calibration import CalibrationError, MirrorCalibration

log = logging.getLogger(__name__)

STEP = "mirror"


@dataclass(frozen=True)
class MirrorDetection:
    """The mirror found in an image (pixels; x right, y down)."""

    image_size: tuple[int, int]                 # (width, height)
    centre: tuple[float, float]                 # the rim's centre: the cone's axis
    inner_radius: float
    outer_radius: float
    method: str                                 # "hough" or "contour": what gave the first estimate
    inner_centre: tuple[float, float]           # the apex circle's own centre (a check of the axis)
    outer_rms: float                            # px, rms distance of the rim's edge points from the circle
    inner_rms: float
    outer_points: np.ndarray                    # (n, 2) edge points the rim was fitted to
    inner_points: np.ndarray

    @property
    def concentricity(self) -> float:
        """px between the apex's and the rim's centres (large: camera tilted or mirror off-axis)."""
        return float(math.dist(self.centre, self.inner_centre))


# ---------------------------------------------------------------------------- images


def mean_frame(frames) -> np.ndarray:
    """One float32 gray image: the mean of ``frames`` (a frame, or a sequence of frames, gray or BGR)."""
    if isinstance(frames, np.ndarray) and frames.ndim == 2:
        frames = [frames]
    elif isinstance(frames, np.ndarray) and frames.ndim == 3 and frames.shape[2] == 3:
        frames = [frames]
    acc = None
    n = 0
    for f in frames:
        f = np.asarray(f)
        if f.ndim == 3:
            f = cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)
        if f.ndim != 2 or min(f.shape) < 16:
            raise CalibrationError(f"a frame of shape {f.shape} is not a camera image", STEP)
        f = f.astype(np.float32)
        if acc is not None and f.shape != acc.shape:
            raise CalibrationError(f"frames of different sizes ({acc.shape} and {f.shape})", STEP)
        acc = f if acc is None else acc + f
        n += 1
    if acc is None:
        raise CalibrationError("no frames to find the mirror in", STEP)
    return acc / n


def _evened(img: np.ndarray) -> np.ndarray:
    """8-bit image with multiplicative light evened out: the log of the smoothed levels, stretched."""
    s = cv2.GaussianBlur(img, (0, 0), 1.5)
    lg = np.log1p(np.maximum(s, 0.0))
    lo, hi = np.percentile(lg, [1, 99.5])
    return np.clip((lg - lo) * (255.0 / max(hi - lo, 1e-6)), 0, 255).astype(np.uint8)


def _sample(img: np.ndarray, cx: float, cy: float, angles: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Bilinear samples along rays: (len(angles), len(radii)); image angle CCW with y up."""
    mx = (cx + radii[None, :] * np.cos(angles)[:, None]).astype(np.float32)
    my = (cy - radii[None, :] * np.sin(angles)[:, None]).astype(np.float32)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


# ---------------------------------------------------------------------------- circles


def fit_circle(points: np.ndarray, iterations: int = 4) -> tuple[float, float, float, np.ndarray]:
    """Robust least-squares circle through ``points`` (n, 2): (cx, cy, r, inlier mask)."""
    pts = np.asarray(points, dtype=float)
    keep = np.ones(len(pts), bool)
    cx = cy = r = float("nan")
    for _ in range(iterations):
        p = pts[keep]
        if len(p) < 5:
            raise CalibrationError(f"too few edge points ({len(p)}) to fit a circle", STEP)
        a = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
        sol, *_ = np.linalg.lstsq(a, (p ** 2).sum(axis=1), rcond=None)
        cx, cy = sol[0] / 2, sol[1] / 2
        r = math.sqrt(max(sol[2] + cx * cx + cy * cy, 0.0))
        res = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r
        mad = 1.4826 * float(np.median(np.abs(res[keep] - np.median(res[keep]))))
        new = np.abs(res) <= max(3.0 * mad, 0.3)
        if np.array_equal(new, keep):
            break
        keep = new
    return float(cx), float(cy), float(r), keep


def _ring_peaks(img: np.ndarray, cx: float, cy: float, r_lo: float, r_hi: float, step: float) -> np.ndarray:
    """Radii of circles concentric with (cx, cy) that carry an edge: the peaks of the mean
    absolute radial derivative over all rays, at least 30 % of the strongest."""
    radii = np.arange(max(r_lo, 0.5), r_hi, step)
    if radii.size < 5:
        return np.zeros(0)
    prof = _sample(img, cx, cy, np.arange(360) * (math.pi / 180), radii).astype(float)
    ring = np.abs(np.gradient(prof, step, axis=1)).mean(axis=0)
    ring = np.convolve(ring, np.ones(3) / 3, mode="same")
    inner = ring[1:-1]
    peak = (inner >= ring[:-2]) & (inner > ring[2:]) & (inner >= 0.3 * ring[2:-2].max(initial=0.0))
    return radii[1:-1][peak]


def _edges(img: np.ndarray, cx: float, cy: float, r_lo: float, r_hi: float, rays: int, step: float):
    """Sub-pixel edge along each ray between radii ``r_lo`` and ``r_hi`` (the strongest of
    the prevailing polarity). Returns (points (n, 2) of the rays with a clear edge, their count)."""
    angles = np.arange(rays) * (2 * math.pi / rays)
    radii = np.arange(max(r_lo, 0.5), r_hi, step)
    if radii.size < 5:
        return np.zeros((0, 2)), 0
    prof = _sample(img, cx, cy, angles, radii).astype(float)
    d = np.gradient(prof, step, axis=1)
    rows = np.arange(rays)
    sign = np.sign(np.median(d[rows, np.argmax(np.abs(d), axis=1)])) or 1.0
    sd = d * sign
    idx = np.argmax(sd, axis=1)
    peak = sd[rows, idx]
    ok = (idx > 0) & (idx < radii.size - 1) & (peak > 0)
    i0 = np.clip(idx, 1, radii.size - 2)
    y0, y1, y2 = sd[rows, i0 - 1], sd[rows, i0], sd[rows, i0 + 1]
    den = y0 - 2 * y1 + y2
    safe = np.where(np.abs(den) > 1e-12, den, 1.0)
    frac = np.where(np.abs(den) > 1e-12, 0.5 * (y0 - y2) / safe, 0.0)
    rho = radii[i0] + np.clip(frac, -0.5, 0.5) * step
    if ok.any():
        ok &= peak >= 0.3 * np.median(peak[ok])
    pts = np.column_stack([cx + rho * np.cos(angles), cy - rho * np.sin(angles)])
    return pts[ok], int(ok.sum())


def _refine(img: np.ndarray, cx: float, cy: float, r: float, rays: int, windows: Sequence[float], step: float):
    """Edges in shrinking windows round the circle, refitted each time: (cx, cy, r, points, rms,
    fraction of rays with a clear edge, fraction of those on the circle), or None."""
    pts, keep, n = np.zeros((0, 2)), np.zeros(0, bool), 0
    for win in windows:
        pts, n = _edges(img, cx, cy, r - win, r + win, rays, step)
        if n < max(8, rays // 4):
            return None
        cx, cy, r, keep = fit_circle(pts)
    res = np.hypot(pts[keep, 0] - cx, pts[keep, 1] - cy) - r
    return cx, cy, r, pts[keep], float(np.sqrt(np.mean(res ** 2))), n / rays, float(keep.mean())


def _hough(ev: np.ndarray, min_r: float, max_r: float) -> list[tuple[float, float, float]]:
    small = cv2.GaussianBlur(cv2.pyrDown(ev), (0, 0), 1.0)
    h, w = small.shape
    out = cv2.HoughCircles(small, cv2.HOUGH_GRADIENT, dp=1, minDist=min(h, w) / 4, param1=100, param2=40,
                           minRadius=int(min_r / 2), maxRadius=int(max_r / 2))
    if out is None:
        return []
    return [(2 * float(x) + 0.5, 2 * float(y) + 0.5, 2 * float(r)) for x, y, r in out[0][:3]]


def _contour(ev: np.ndarray, min_r: float, max_r: float) -> list[tuple[float, float, float]]:
    _, mask = cv2.threshold(cv2.GaussianBlur(ev, (0, 0), 2.0), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = []
    for c in sorted(contours, key=cv2.contourArea, reverse=True)[:3]:
        if len(c) < 20:
            continue
        (x, y), r = cv2.minEnclosingCircle(c)
        hull = cv2.convexHull(c)
        if len(hull) >= 5 and min_r <= r <= max_r:
            (ex, ey), axes, _ = cv2.fitEllipse(hull)   # the hull: a rim partly as dark as the housing leaves a bite
            out.append((float(ex), float(ey), float(max(axes)) / 2))
    return out


def detect_mirror(frames, *, method: str = "auto", min_radius: float | None = None, max_radius: float | None = None,
                  inner_max: float | None = None) -> MirrorDetection:
    """Find the mirror's centre, inner and outer radii in ``frames`` (one or several, averaged).

    ``method``: "hough", "contour", or "auto" (Hough, then the contour fallback). The rim is
    the outermost circle with an edge, concentric with the first estimate, between
    ``min_radius`` and ``max_radius`` (default a quarter and 0.7 of the image's shorter
    side); the apex the innermost within ``inner_max`` (default a third of the rim).
    """
    if method not in ("auto", "hough", "contour"):
        raise ValueError(f"method must be auto, hough or contour, got {method!r}")
    img = mean_frame(frames)
    h, w = img.shape
    min_r = min_radius or 0.25 * min(h, w)
    max_r = max_radius or 0.7 * min(h, w)
    ev = _evened(img)
    smooth = cv2.GaussianBlur(img, (0, 0), 1.0)
    tried = []
    for name, finder in (("hough", _hough), ("contour", _contour)):
        if method not in ("auto", name):
            continue
        candidates = finder(ev, min_r, max_r)
        if not candidates:
            tried.append(f"{name} found no circle")
        for cx, cy, r in candidates:
            rim = _rim(smooth, cx, cy, r, min_r, max_r)
            if rim is None:
                tried.append(f"{name} circle at ({cx:.0f}, {cy:.0f}) r={r:.0f} not confirmed by its edges")
                continue
            ocx, ocy, orad, opts, orms = rim
            apex = _apex(smooth, ocx, ocy, inner_max or orad / 3)
            if apex is None:
                raise CalibrationError(f"found the mirror's rim (centre {ocx:.1f}, {ocy:.1f}, radius {orad:.1f} px) "
                                       f"but no apex circle inside it; is the image focused and the mirror lit?", STEP)
            icx, icy, irad, ipts, irms = apex
            log.info("mirror by %s: centre (%.2f, %.2f), radii %.2f / %.2f px", name, ocx, ocy, irad, orad)
            return MirrorDetection((w, h), (ocx, ocy), irad, orad, name, (icx, icy), orms, irms, opts, ipts)
    raise CalibrationError("no mirror found in the image (" + "; ".join(tried) + "); is the mirror in view, in focus and lit?", STEP)


def _rim(img, cx, cy, r, min_r, max_r):
    """The rim: the outermost concentric edge circle, refined; None if the edges do not confirm it."""
    for _ in range(2):           # a second look from the better centre
        peaks = _ring_peaks(img, cx, cy, 0.8 * min_r, 1.1 * max_r, 0.5)
        if peaks.size == 0:
            return None
        found = _refine(img, cx, cy, float(peaks[-1]), 720, (6.0, 3.0, 2.0), 0.25)
        if found is None or found[5] < 0.5 or found[6] < 0.7:
            return None
        cx, cy, r = found[:3]
    return found[:5]


def _apex(img, cx, cy, r_max):
    """The apex: the innermost concentric edge circle, refined; None if there is none."""
    peaks = _ring_peaks(img, cx, cy, 1.0, r_max, 0.25)
    peaks = peaks[peaks > 1.5]
    if peaks.size == 0:
        return None
    r0 = float(peaks[0])
    found = _refine(img, cx, cy, r0, 180, (min(3.0, 0.5 * r0), min(2.0, 0.4 * r0), min(1.5, 0.3 * r0)), 0.1)
    if found is None or found[5] < 0.5:
        return None
    return found[:5]


# ---------------------------------------------------------------------------- the radial→elevation map


def cone_focal(outer_radius: float, half_angle: float, *, camera_height_mm: float | None = None,
               rim_radius_mm: float | None = None) -> float:
    """Pinhole focal length (px) that puts the cone's rim at ``outer_radius`` in the image.

    A camera ``camera_height_mm`` above the apex sees the rim (``rim_radius_mm`` from the
    axis, ``rim/tan θ`` below the apex) at tan φ = R·tan θ / (H·tan θ + R) off its axis.
    """
    if not 0 < half_angle < math.pi / 2:
        raise CalibrationError(f"the cone's half-angle must be between 0 and 90 degrees, got {math.degrees(half_angle):g}", STEP)
    if camera_height_mm is None or rim_radius_mm is None or camera_height_mm <= 0 or rim_radius_mm <= 0:
        raise CalibrationError("the cone model needs the focal length, or the camera's height above the apex "
                               "and the rim's radius (both positive, mm)", STEP)
    t = math.tan(half_angle)
    return outer_radius * (camera_height_mm * t + rim_radius_mm) / (rim_radius_mm * t)


def marker_radii(frame: np.ndarray, centre: tuple[float, float], inner_radius: float, outer_radius: float,
                 image_angle: float | None = None, *, spread: float = math.radians(1.0), clear: float = math.radians(20)):
    """Where a dark marker (a post) crosses the mirror: (image angle, top radius, foot radius).

    The marker is sought along ``image_angle`` (rad, CCW with y up) or, if None, as the
    darkest radial streak. Its top is the inner end of the dark run (None if the run
    reaches the apex: the top is out of view), its foot the outer end (None at the rim).
    Ends are sub-pixel crossings of the level half-way between the marker and the
    background, read ``clear`` to either side (the marker must look narrower than that).
    """
    img = mean_frame(frame)
    cx, cy = centre
    lo, hi = inner_radius + 2.0, outer_radius - 2.0
    radii = np.arange(lo, hi, 0.25)
    if image_angle is None:
        angles = np.arange(1440) * (2 * math.pi / 1440)
        prof = _sample(img, cx, cy, angles, radii[::4])
        score = prof.mean(axis=1) - np.median(prof.mean(axis=1))
        k = int(np.argmin(score))
        win = np.arange(k - 12, k + 13) % 1440
        wgt = np.clip(-score[win], 0.0, None)
        if wgt.sum() <= 0:
            raise CalibrationError("no marker seen in the mirror", STEP)
        offs = (np.arange(-12, 13) * (2 * math.pi / 1440))
        image_angle = float(angles[k] + (wgt * offs).sum() / wgt.sum())
    angles = image_angle + np.linspace(-spread, spread, 9)
    prof = np.median(_sample(img, cx, cy, angles, radii), axis=0).astype(float)
    side = image_angle + np.concatenate([np.linspace(-clear - spread, -clear + spread, 5), np.linspace(clear - spread, clear + spread, 5)])
    background = np.median(_sample(img, cx, cy, side, radii), axis=0).astype(float)
    dark = float(np.percentile(prof, 2))
    contrast = float(np.median(background)) - dark
    if contrast < 10.0:
        raise CalibrationError(f"no marker along image angle {math.degrees(image_angle):.1f} deg "
                               f"(contrast {contrast:.1f} levels)", STEP)
    mid = (background + dark) / 2
    below = prof < mid
    runs = np.flatnonzero(np.diff(np.concatenate([[0], below.astype(int), [0]])))
    starts, ends = runs[0::2], runs[1::2]
    j = int(np.argmax(ends - starts))
    a, b = starts[j], ends[j] - 1

    def cross(i0: int, i1: int) -> float:
        v0, v1 = prof[i0] - mid[i0], prof[i1] - mid[i1]
        return float(radii[i0] + v0 / (v0 - v1) * (radii[i1] - radii[i0])) if v1 != v0 else float(radii[i0])

    top = cross(a - 1, a) if a > 0 else None
    foot = cross(b, b + 1) if b < radii.size - 1 else None
    return float(image_angle % (2 * math.pi)), top, foot


def fit_elevation_map(radii, heights_mm, distances_mm, inner_radius: float, outer_radius: float, *,
                      eye_height_mm: float | None = None, points: int = 16) -> tuple[np.ndarray, np.ndarray, float]:
    """A monotonic radial→elevation table over [inner, outer] from marker sightings.

    Each sighting: a marker point ``heights_mm`` above the floor, ``distances_mm`` from the
    mirror's axis (horizontally), seen at image radius ``radii``. The ray seen at radius ρ
    is the line z = b(ρ) + tan ε(ρ)·d (a cone has no single viewpoint: b, the height at
    which the ray crosses the axis, changes with ρ); tan ε is fitted as a cubic in ρ and b
    as a line — or a constant with fewer than three distinct heights, or fixed at
    ``eye_height_mm`` if given — by linear least squares. Returns (radii, elevations, rms
    of the fit in mm of height).
    """
    r, h, d = (np.asarray(v, float).ravel() for v in np.broadcast_arrays(radii, heights_mm, distances_mm))
    good = np.isfinite(r) & np.isfinite(h) & np.isfinite(d)
    r, h, d = r[good], h[good], d[good]
    if np.any(d <= 0):
        raise CalibrationError("marker distances must be positive", STEP)
    heights = np.unique(np.round(h, 3))
    b_deg = -1 if eye_height_mm is not None else (1 if heights.size >= 3 else 0)
    t_deg = int(min(3, r.size - b_deg - 3))
    if t_deg < 1:
        raise CalibrationError(f"the marker was seen only {r.size} times; use more distances (and a second marker height)", STEP)
    x = r / outer_radius
    cols = [x ** k for k in range(b_deg + 1)] + [d * x ** k for k in range(t_deg + 1)]
    rhs = h - (eye_height_mm or 0.0)
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), rhs, rcond=None)
    fitted = np.column_stack(cols) @ coef
    rms = float(np.sqrt(np.mean((rhs - fitted) ** 2)))
    table_r = np.linspace(inner_radius, outer_radius, points)
    tx = table_r / outer_radius
    tan_el = sum(c * tx ** k for k, c in enumerate(coef[b_deg + 1:]))
    table_e = np.arctan(tan_el)
    de = np.diff(table_e)
    if not (np.all(de < 0) or np.all(de > 0)):
        raise CalibrationError("the marker sightings do not give a monotonic radial-to-elevation map "
                               f"(fit rms {rms:.2f} mm); check the markers' heights and distances", STEP)
    log.info("elevation map from %d marker sightings (%d heights): rms %.3f mm", r.size, heights.size, rms)
    return table_r, table_e, rms


def post_sightings(top: float | None, foot: float | None, distance_mm: float, *, height_mm: float, radius_mm: float,
                   eye_height_mm: float) -> list[tuple[float, float, float]]:
    """(radius px, height mm, distance mm) sightings of a round post ``distance_mm`` from the
    axis to its centre: its foot is the near side's (d − r); its top edge the near rim if
    the top is above the eye (``eye_height_mm``, roughly the mirror's height), else the far
    rim (d + r), the post's top face being in view."""
    out = []
    if top is not None:
        out.append((top, height_mm, distance_mm + (radius_mm if height_mm < eye_height_mm else -radius_mm)))
    if foot is not None:
        out.append((foot, 0.0, distance_mm - radius_mm))
    return out


def fit_azimuth(bearings, image_angles) -> tuple[float, bool, float]:
    """Image angle of machine +x and the handedness from marker sightings: machine bearings
    (rad) and the image angles (rad, CCW with y up) they were seen at. Returns (offset,
    flipped, rms rad); ``flipped`` means the image angle runs clockwise with the bearing."""
    b, a = np.asarray(bearings, float), np.asarray(image_angles, float)
    if b.size < 2 or np.ptp(np.unwrap(b)) < math.radians(20):
        raise CalibrationError("the azimuth needs the marker seen from bearings at least 20 degrees apart", STEP)
    best = None
    for flipped in (False, True):
        d = (a + b) if flipped else (a - b)
        off = float(np.angle(np.mean(np.exp(1j * d))))
        res = np.angle(np.exp(1j * (d - off)))
        rms = float(np.sqrt(np.mean(res ** 2)))
        if best is None or rms < best[2]:
            best = (off % (2 * math.pi), flipped, rms)
    return best


def mirror_calibration(det: MirrorDetection, *, half_angle: float | None = None, focal_px: float | None = None,
                       radii=(), elevations=(), azimuth_offset: float = 0.0, flipped: bool = False) -> MirrorCalibration:
    """The ``[mirror]`` section: a cone model (``half_angle``, ``focal_px``) or a table (``radii``, ``elevations``)."""
    model = "table" if len(radii) else "cone"
    kw = dict(image_size=det.image_size, centre=tuple(round(v, 3) for v in det.centre), inner_radius=round(det.inner_radius, 3),
              outer_radius=round(det.outer_radius, 3), model=model, azimuth_offset=round(float(azimuth_offset) % (2 * math.pi), 6),
              flipped=bool(flipped), radii=tuple(round(float(v), 3) for v in radii),
              elevations=tuple(round(float(v), 6) for v in elevations))
    if model == "cone":
        if half_angle is None or focal_px is None:
            raise CalibrationError("the cone model needs the half-angle and the focal length", STEP)
        kw.update(half_angle=round(float(half_angle), 6), focal_px=round(float(focal_px), 3))
    try:
        return MirrorCalibration(**kw)
    except ValueError as e:
        raise CalibrationError(f"mirror calibration: {e}", STEP) from None


# ---------------------------------------------------------------------------- drawing


def draw_detection(frame: np.ndarray, det: MirrorDetection, mirror: MirrorCalibration | None = None) -> np.ndarray:
    """A BGR image of ``frame`` with the rim and apex circles, the centre, the edge points
    used and (given the calibration) rings at elevations -10, 0 and +10 degrees."""
    img = np.asarray(frame)
    if img.ndim == 2:
        img = cv2.cvtColor(np.clip(img, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    else:
        img = img.astype(np.uint8).copy()
    sh = 4
    k = 1 << sh

    def circ(c, r, colour, t=1):
        cv2.circle(img, (int(round(c[0] * k)), int(round(c[1] * k))), int(round(r * k)), colour, t, cv2.LINE_AA, sh)

    for p in det.outer_points[::4]:
        cv2.circle(img, (int(round(p[0])), int(round(p[1]))), 1, (0, 200, 255), -1)
    for p in det.inner_points[::2]:
        cv2.circle(img, (int(round(p[0])), int(round(p[1]))), 0, (0, 200, 255), -1)
    circ(det.centre, det.outer_radius, (0, 255, 0))
    circ(det.inner_centre, det.inner_radius, (0, 255, 0))
    if mirror is not None:
        lo, hi = mirror.band
        for deg, colour in ((-10, (255, 160, 0)), (0, (255, 0, 255)), (10, (255, 160, 0))):
            el = math.radians(deg)
            if lo < el < hi:
                rho = float(mirror.radius(np.array(el)))
                circ(mirror.centre, rho, colour)
                cv2.putText(img, f"{deg:+d}", (int(mirror.centre[0] + rho * 0.71) + 2, int(mirror.centre[1] - rho * 0.71)),
                            cv2.FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv2.LINE_AA)
    cx, cy = det.centre
    cv2.line(img, (int(round((cx - 6) * k)), int(round(cy * k))), (int(round((cx + 6) * k)), int(round(cy * k))), (0, 0, 255), 1, cv2.LINE_AA, sh)
    cv2.line(img, (int(round(cx * k)), int(round((cy - 6) * k))), (int(round(cx * k)), int(round((cy + 6) * k))), (0, 0, 255), 1, cv2.LINE_AA, sh)
    text = (f"{det.method}: centre ({cx:.1f}, {cy:.1f})  r {det.inner_radius:.1f} / {det.outer_radius:.1f} px"
            f"  rms {det.outer_rms:.2f} px")
    cv2.putText(img, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 255, 0), 1, cv2.LINE_AA)
    return img
