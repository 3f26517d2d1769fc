"""The calibration file: round trip, and a missing, stale or malformed file naming the step to re-run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sim.gantry as sg
from rig.gantry import open_gantry_rig
from rig.gantry.calibration import (
    CalibrationError, calibration_from_table, calibration_to_table, load_calibration, save_calibration,
)
from rig.interface import ToytownError


def _table(name="caltest"):
    sg.new_bench(name)
    return sg.bench_calibration_table(name)


def test_a_saved_calibration_loads_back_equal(tmp_path):
    t = _table()
    t["touch"]["channels"] = [{"channel": 0, "angle": 0.5, "kind": "bumper", "threshold": 300, "invert": True},
                              {"channel": 3, "angle": -2.0, "kind": "whisker", "threshold": 512, "invert": False}]
    t["mirror"].update(model="table", radii=[8.0, 100.0, 220.0], elevations=[0.45, 0.02, -0.35])
    cal = calibration_from_table(t)
    p = save_calibration(cal, tmp_path / "cal.toml")
    assert load_calibration(p) == cal
    assert calibration_to_table(load_calibration(p)) == calibration_to_table(cal)


def test_the_cone_model_inverts_its_radial_to_elevation_map():
    cal = calibration_from_table(_table())
    rho = np.linspace(cal.mirror.inner_radius, cal.mirror.outer_radius, 50)
    assert np.allclose(cal.mirror.radius(cal.mirror.elevation(rho)), rho)
    lo, hi = cal.mirror.band
    assert math.degrees(lo) == pytest.approx(-20.0, abs=0.1) and math.degrees(hi) > 25


def test_a_missing_file_names_the_first_step(tmp_path):
    with pytest.raises(CalibrationError, match=r"no calibration file; run `rig calibrate mirror`") as e:
        load_calibration(tmp_path / "nope.toml")
    assert isinstance(e.value, ToytownError) and e.value.step == "mirror"


def test_an_older_format_is_stale(tmp_path):
    p = tmp_path / "old.toml"
    p.write_text('format = 0\nrig_id = "x"\ndate = 2025-01-01\n')
    with pytest.raises(CalibrationError, match=r"format 0 is stale.*`rig calibrate mirror`"):
        load_calibration(p)


def test_bad_toml_is_malformed(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("format = = 1")
    with pytest.raises(CalibrationError, match=r"not valid TOML.*re-run `rig calibrate mirror`"):
        load_calibration(p)


@pytest.mark.parametrize("section,key,value,step", [
    ("gantry", "soft_max", [700.0, 595.0], "gantry"),
    ("arena", "scale", -1.0, "gantry"),
    ("mirror", "outer_radius", "big", "mirror"),
    ("mirror", "half_angle", 0.1, "mirror"),
    ("brightness", "dark", 240.0, "brightness"),
    ("gantry", "surprise", 1, "gantry"),
])
def test_a_malformed_section_names_its_step(section, key, value, step):
    t = _table()
    t[section][key] = value
    with pytest.raises(CalibrationError, match=rf"\[{section}\].*re-run `rig calibrate {step}`"):
        calibration_from_table(t, "cal.toml")


def test_a_malformed_touch_channel_names_the_touch_step():
    t = _table()
    t["touch"]["channels"] = [{"channel": 0, "angle": 0.0, "kind": "antenna"}]
    with pytest.raises(CalibrationError, match=r"re-run `rig calibrate touch`"):
        calibration_from_table(t)


def test_a_missing_section_names_its_step():
    t = _table()
    del t["brightness"]
    with pytest.raises(CalibrationError, match=r"no \[brightness\] section; re-run `rig calibrate brightness`"):
        calibration_from_table(t)


def test_a_device_whose_settings_changed_makes_the_calibration_stale():
    from rig.commands.mock_gantry import enable_simulated_gantry

    enable_simulated_gantry()
    t = _table("stale1")
    t["gantry"]["steps_per_mm"] = [100.0, 80.0, 400.0]
    with pytest.raises(CalibrationError, match=r"stale: mockgrbl://stale1 has \$100=80.*re-run `rig calibrate gantry`"):
        open_gantry_rig("mockgrbl://stale1", "sim://stale1", calibration_from_table(t))
    assert not sg.bench("stale1").device.moving


def test_a_camera_of_another_size_makes_the_mirror_calibration_stale():
    from rig.commands.mock_gantry import enable_simulated_gantry

    enable_simulated_gantry()
    t = _table("stale2")
    m = t["mirror"]
    m["image_size"], m["centre"] = [320, 240], [c / 2 for c in m["centre"]]  # a mirror calibrated at half size
    m["inner_radius"], m["outer_radius"] = m["inner_radius"] / 2, m["outer_radius"] / 2
    with pytest.raises(CalibrationError, match=r"gives 640x480 frames.*re-run `rig calibrate mirror`"):
        open_gantry_rig("mockgrbl://stale2", "sim://stale2", calibration_from_table(t))


def test_without_a_file_a_simulated_bench_offers_its_known_truth_and_a_real_port_names_the_step():
    import sim.gantry  # noqa: F401  (registers mockgrbl:// and sim://)

    sg.new_bench("truth")
    rig = open_gantry_rig("mockgrbl://truth", "sim://truth", None, seed=3)
    assert rig.cal == calibration_from_table(sg.bench_calibration_table("truth"), "x")
    rig.close()
    with pytest.raises(CalibrationError, match=r"no calibration file given; run `rig calibrate mirror`"):
        open_gantry_rig("loop://", "sim://truth", None)
