"""Uneven and dim light for the synthetic camera: what a real rig's lamps do to a frame.

``Lighting`` multiplies the rendered levels by a gain field (overall ``gain`` for low
light, a linear ``gradient`` across the image, ``vignetting`` falling towards the
corners), adds stray light (``offset``) and extra sensor noise (``noise_sd``). Set it
on a camera (``SimCamera(bench, lighting=...)`` or ``camera.lighting = ...``) to test
that calibration copes with the light a real rig has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Lighting:
    gain: float = 1.0                          # overall light: < 1 is dim
    gradient: tuple[float, float] = (0.0, 0.0)  # gain change from the image centre to its right / bottom edge
    vignetting: float = 0.0                    # fraction of the gain lost at the image corners (quadratic)
    offset: float = 0.0                        # stray light, pixel levels
    noise_sd: float = 0.0                      # extra sensor noise, pixel levels

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise ValueError(f"gain must be positive, got {self.gain}")
        if not 0 <= self.vignetting < 1:
            raise ValueError(f"vignetting must be in [0, 1), got {self.vignetting}")
        if self.noise_sd < 0:
            raise ValueError(f"noise_sd must be >= 0, got {self.noise_sd}")
        object.__setattr__(self, "gradient", tuple(float(g) for g in self.gradient))

    def field(self, height: int, width: int) -> np.ndarray:
        """The gain at every pixel, (height, width) float32."""
        v, u = np.mgrid[0:height, 0:width].astype(np.float32)
        du, dv = (u - (width - 1) / 2) / (width / 2), (v - (height - 1) / 2) / (height / 2)
        g = self.gain * (1.0 + self.gradient[0] * du + self.gradient[1] * dv)
        g *= 1.0 - self.vignetting * (du * du + dv * dv) / 2.0
        return np.clip(g, 0.0, None).astype(np.float32)

    def apply(self, img: np.ndarray) -> np.ndarray:
        """``img`` (float levels) as this light shows it (noise is added by the camera)."""
        return img * self.field(*img.shape[:2]) + np.float32(self.offset)
