"""Calibration files that parse but cannot describe a rig, or are hostile, are refused naming the field."""

import copy

import pytest

from rig.gantry.calibration import (
    Calibration, CalibrationError, calibration_to_table, dumps_toml, load_calibration,
)
import datetime as dt

GOOD = calibration_to_table(Calibration(rig_id="t", date=dt.date(2026, 1, 1)))


def with_(section, **kw):
    t = copy.deepcopy(GOOD)
    t[section].update(kw)
    return t


NONSENSE = [
    (with_("mirror", centre=[-5.0, 240.0]), "off the 640x480 image"),
    (with_("mirror", centre=[900.0, 240.0]), "off the 640x480 image"),
    (with_("mirror", centre=[320.0, 1e9]), "off the"),
    (with_("mirror", outer_radius=400.0, focal_px=1000.0), "runs off"),
    (with_("mirror", image_size=[10**6, 10**6], centre=[5e5, 5e5]), "image_size"),
    (with_("gantry", steps_per_mm=[80.0, 80.0, 1e300]), "steps_per_mm"),
    (with_("gantry", feed_rate=1e12), "feed_rate"),
    (with_("arena", origin=[5000.0, 300.0]), "origin"),
    (with_("arena", scale=1e300), "scale"),
    ({**copy.deepcopy(GOOD), "touch": {"channels": [{"channel": 0, "angle": 0.0, "threshold": 5000}]}}, "threshold"),
    ({**copy.deepcopy(GOOD), "touch": {"channels": [{"channel": 10**6, "angle": 0.0}]}}, "channel"),
    (with_("mirror", inner_radius=10**400), "too large"),
    (with_("mirror", image_size=[640.5, 480]), "whole pixels"),        # found by tests/fuzz
    ({**copy.deepcopy(GOOD), "format": 1.0}, "format"),                 # found by tests/fuzz
]


@pytest.mark.parametrize("table, field", NONSENSE, ids=[f"{i}-{f}" for i, (_, f) in enumerate(NONSENSE)])
def test_nonsense_calibrations_are_refused_naming_the_field(tmp_path, table, field):
    p = tmp_path / "cal.toml"
    p.write_text(dumps_toml(table))
    with pytest.raises(CalibrationError) as e:
        load_calibration(p)
    msg = str(e.value)
    assert field in msg and str(p) in msg and "\n" not in msg and "rig calibrate" in msg, msg


@pytest.mark.parametrize("make, message", [
    (lambda p: p.mkdir(), "is a directory"),
    (lambda p: p.write_text("format = 1\nx = " + "[" * 4000 + "]" * 4000), "nested"),
    (lambda p: p.write_text("format = 1\n[" + ".".join(["m"] * 40000) + "]\n"), "nested"),
    (lambda p: p.write_bytes(b"#" * (3 << 20)), "more than"),
])
def test_hostile_calibration_files_are_refused_quickly(tmp_path, make, message):
    p = tmp_path / "cal.toml"
    make(p)
    with pytest.raises(CalibrationError, match=message):
        load_calibration(p)


def test_the_default_calibration_is_within_the_ranges(tmp_path):
    p = tmp_path / "cal.toml"
    p.write_text(dumps_toml(GOOD))
    assert load_calibration(p).mirror.centre == (320.0, 240.0)
