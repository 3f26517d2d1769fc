"""The synthetic gantry camera ``sim://NAME``: the scene reflected in a conical mirror.

Geometry (all in machine axes; the mirror never rotates): a pinhole camera sits on the
mirror's axis ``camera_height_mm`` above the apex, looking straight down; the mirror is
a cone with its apex pointing up at the camera and half-angle θ. The pixel at image
radius ρ sees along φ = atan(ρ/f) off the axis, meets the cone at horizontal distance
r = H·tanφ·tanθ/(tanθ − tanφ) from the axis, r/tanθ below the apex, and reflects into
the world ray of elevation 2θ − π/2 − φ at the pixel's image azimuth (image angle ψ,
counter-clockwise with image y up, is machine azimuth + ``azimuth_offset``, or minus it
when ``flipped``). Inside ``inner_radius`` the camera sees its own reflection (dark);
beyond ``outer_radius`` the mirror's housing. Each ray starts at its own reflection
point (a cone has no single viewpoint) and its brightness comes from
``sim.vision.cast_rays`` in the scene scaled to the rig; then brightness b becomes the
pixel level dark + b·(bright − dark), blurred (Gaussian), lit (``lighting``: uneven or
dim light, see ``sim.gantry.lighting``) and noisy, uint8 gray.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from rig.scene import Scene


@dataclass(frozen=True)
class MirrorGeometry:
    """The true optics of a simulated rig (the calibration tool must recover these)."""

    width: int = 640
    height: int = 480
    centre: tuple[float, float] = (322.5, 237.5)
    focal_px: float = 184.6
    half_angle: float = math.radians(60)
    inner_radius: float = 8.0
    outer_radius: float = 220.0
    rim_radius_mm: float = 12.0      # the mirror's physical radius
    eye_height_mm: float = 27.0      # height above the floor of the horizontal ray's reflection
    azimuth_offset: float = 0.0
    flipped: bool = False
    dark: float = 20.0               # pixel level of brightness 0
    bright: float = 230.0            # pixel level of brightness 1
    apex_level: float = 40.0
    housing_level: float = 12.0
    blur_sigma: float = 0.8          # px
    noise_sd: float = 1.5            # pixel levels

    def sized(self, width: int, height: int) -> "MirrorGeometry":
        """The same optics on a smaller or larger sensor (radii and focal length scale)."""
        k = width / self.width
        return replace(self, width=width, height=height, centre=(self.centre[0] * k, self.centre[1] * height / self.height),
                       focal_px=self.focal_px * k, inner_radius=self.inner_radius * k, outer_radius=self.outer_radius * k,
                       blur_sigma=self.blur_sigma * k)

    @property
    def camera_height_mm(self) -> float:
        """Pinhole height above the apex that puts the rim at ``outer_radius`` in the image."""
        t, tp = math.tan(self.half_angle), self.outer_radius / self.focal_px
        return self.rim_radius_mm * (t - tp) / (tp * t)

    @property
    def apex_height_mm(self) -> float:
        """Height of the apex above the floor."""
        phi0 = 2 * self.half_angle - math.pi / 2        # the horizontal ray
        r0, _ = self._hit(np.array(phi0))
        return self.eye_height_mm + float(r0) / math.tan(self.half_angle)

    def _hit(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reflection point of the ray at φ: horizontal distance from the axis and depth below the apex (mm)."""
        t = math.tan(self.half_angle)
        tp = np.tan(phi)
        r = self.camera_height_mm * tp * t / (t - tp)
        return r, r / t

    def pixel_rays(self) -> dict[str, np.ndarray]:
        """For every mirror pixel: flat index, machine azimuth, elevation, reflection point offset (mm)."""
        v, u = np.mgrid[0: self.height, 0: self.width]
        du, dv = u - self.centre[0], v - self.centre[1]
        rho = np.hypot(du, dv)
        on = (rho >= self.inner_radius) & (rho <= self.outer_radius)
        psi = np.arctan2(-dv[on], du[on])
        az = (self.azimuth_offset - psi) if self.flipped else (psi - self.azimuth_offset)
        phi = np.arctan(rho[on] / self.focal_px)
        el = 2 * self.half_angle - math.pi / 2 - phi
        r, depth = self._hit(phi)
        return {
            "index": np.flatnonzero(on), "azimuth": az, "elevation": el,
            "dx": r * np.cos(az), "dy": r * np.sin(az), "z": self.apex_height_mm - depth,
            "apex": np.flatnonzero(rho.ravel() < self.inner_radius),
        }


class SimCamera:
    """Frames of a ``sim.gantry`` bench: renders where the device's carriage really is."""

    def __init__(self, bench, *, seed: int = 0, cast_rays=None, lighting=None) -> None:
        self.bench = bench
        self.geometry: MirrorGeometry = bench.config.mirror
        self._rays = self.geometry.pixel_rays()
        self.seed = int(seed)
        self._seq = 0
        self._cast = cast_rays or cast_from_mirror
        self.lighting = lighting          # a sim.gantry.lighting.Lighting, or None: even light
        self.scene_time = 0.0             # s: where the scene's moving objects are drawn

    @property
    def clock(self):
        return self.bench.clock

    def stage(self, scene: Scene) -> None:
        """Build ``scene`` on the bench (the experimenter's job on a real rig); its time starts at 0."""
        self.bench.stage(scene)
        self.scene_time = 0.0

    def set_scene_time(self, t: float) -> None:
        """The frame-source hook ``GantryRig`` calls before each frame: the episode time (s),
        so moving objects are drawn where the rig's wall model has them."""
        self.scene_time = float(t)

    def render(self, machine_xy: np.ndarray, noise: bool = True) -> np.ndarray:
        """The frame seen with the mirror's axis at machine position ``machine_xy`` (mm)."""
        g, cfg, r = self.geometry, self.bench.config, self._rays
        k = cfg.arena_scale / 1000.0                      # physical metres per world metre
        scene = self.bench.scene.scaled(k)
        c, s = math.cos(cfg.arena_rotation), math.sin(cfg.arena_rotation)
        mx = (machine_xy[0] + r["dx"] - cfg.arena_origin[0]) / 1000.0
        my = (machine_xy[1] + r["dy"] - cfg.arena_origin[1]) / 1000.0
        x, y = c * mx + s * my, -s * mx + c * my
        b = self._cast(scene, x, y, r["z"] / 1000.0, r["azimuth"] - cfg.arena_rotation, r["elevation"],
                       time=self.scene_time)
        b = np.asarray(b, dtype=float)
        inside = _inside(scene, x, y)
        b = np.where(inside, np.clip(b, 0.0, 1.0), 0.5)
        img = np.full(g.width * g.height, g.housing_level, dtype=np.float32)
        img[r["index"]] = g.dark + b * (g.bright - g.dark)
        img[r["apex"]] = g.apex_level
        img = img.reshape(g.height, g.width)
        if g.blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), g.blur_sigma)
        noise_sd = g.noise_sd
        if self.lighting is not None:
            img = self.lighting.apply(img)
            noise_sd = math.hypot(noise_sd, self.lighting.noise_sd)
        if noise and noise_sd > 0:
            # the noise is a function of where the carriage stands: the same pose gives the same frame
            key = [self.seed] + [int(round(float(v) * 1000)) % 2**32 for v in machine_xy[:2]]
            img = img + np.random.default_rng(key).normal(0.0, noise_sd, img.shape).astype(np.float32)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def grab(self) -> tuple[np.ndarray, None, int]:
        """(frame, None: the caller stamps it on its own clock, sequence number)."""
        pos = self.bench.device.physical_position()
        frame = self.render(pos[:2])
        self._seq += 1
        return frame, None, self._seq

    def close(self) -> None:
        pass


def cast_from_mirror(scene: Scene, x, y, z, azimuth, elevation, *, z_step: float = 5e-5, time: float = 0.0) -> np.ndarray:
    """``sim.vision.cast_rays`` for rays that start at their own heights ``z`` (m) on the cone.

    A scene with objects is cast one band of start heights at a time (``z_step`` wide,
    0.05 mm: far below what a receptor can see), since the object caster takes one eye
    height per call; a bare room is cast in one call.
    """
    from sim.vision import cast_rays

    if not (scene.objects or scene.shapes) or np.ndim(z) == 0:
        return cast_rays(scene, x, y, z, azimuth, elevation, time=time)
    x, y, z, az, el = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, z, azimuth, elevation)))
    band = np.rint(z / z_step).astype(np.int64)
    keys, inverse = np.unique(band.ravel(), return_inverse=True)
    out = np.empty(band.size)
    order = np.argsort(inverse, kind="stable")
    bounds = np.searchsorted(inverse[order], np.arange(keys.size + 1))
    xf, yf, af, ef = x.ravel(), y.ravel(), az.ravel(), el.ravel()
    for k, key in enumerate(keys):
        idx = order[bounds[k]: bounds[k + 1]]
        out[idx] = cast_rays(scene, xf[idx], yf[idx], float(key) * z_step, af[idx], ef[idx], time=time)
    return out.reshape(band.shape)


def _inside(scene: Scene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    a = scene.arena
    if a.shape == "circle":
        return x * x + y * y < a.radius * a.radius
    return (np.abs(x) < a.width / 2) & (np.abs(y) < a.depth / 2)
