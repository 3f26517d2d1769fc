"""Calibration of the toytown gantry rig: pure functions from frames and moves to results.

Each module makes one section of the calibration file (``rig.gantry.calibration``):
``mirror`` the mirror's centre, radii and radial→elevation map; ``gantry`` the
machine's settings, travel, soft limits and steps per mm; ``touch`` the touch board's
mapping; ``brightness`` the levels read as 0 and 1; ``file`` writes the file a step at
a time. ``rig calibrate`` is the interactive front; nothing here prompts or prints.
"""

from calibration.brightness import BrightnessResult, from_scene, from_targets
from calibration.file import read_sections, write_sections
from calibration.gantry import (
    SettingsReport, StepsCheck, Travel, check_settings, check_steps, home, probe_travel, soft_limits, travel_from,
    verify_reach,
)
from calibration.mirror import (
    MirrorDetection, cone_focal, detect_mirror, draw_detection, fit_azimuth, fit_elevation_map, marker_radii,
    mirror_calibration, post_sightings,
)
from calibration.touch import Press, Sensor, parse_layout, touch_calibration, wait_for_press, wait_for_release

__all__ = [
    "BrightnessResult", "MirrorDetection", "Press", "Sensor", "SettingsReport", "StepsCheck", "Travel", "check_settings",
    "check_steps", "cone_focal", "detect_mirror", "draw_detection", "fit_azimuth", "fit_elevation_map", "from_scene",
    "from_targets", "home", "marker_radii", "mirror_calibration", "parse_layout", "post_sightings", "probe_travel",
    "read_sections", "soft_limits", "touch_calibration", "travel_from", "verify_reach", "wait_for_press",
    "wait_for_release", "write_sections",
]
