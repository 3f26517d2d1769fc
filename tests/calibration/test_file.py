"""The file grows a step at a time; until it is whole the gantry backend refuses it, naming the step."""

from __future__ import annotations

import datetime as dt

import pytest

import sim.gantry as sg
from calibration.file import read_sections, write_sections
from rig.gantry.calibration import CalibrationError, calibration_from_table, load_calibration


def _truth(name="filetest"):
    sg.new_bench(name)
    return calibration_from_table(sg.bench_calibration_table(name))


def test_each_step_adds_its_sections_and_keeps_the_others(tmp_path):
    cal = _truth()
    p = tmp_path / "rig.toml"
    _, missing = write_sections(p, "rig-a", mirror=cal.mirror)
    assert missing == ("gantry", "brightness")
    with pytest.raises(CalibrationError, match=r"no \[gantry\] section; re-run `rig calibrate gantry`"):
        load_calibration(p)
    write_sections(p, None, gantry=cal.gantry, arena=cal.arena)
    _, missing = write_sections(p, "rig-a", brightness=cal.brightness)
    assert missing == ()
    got = load_calibration(p)
    assert got.rig_id == "rig-a" and got.date == dt.date.today() and got.format == 1
    assert (got.mirror, got.gantry, got.arena, got.brightness) == (cal.mirror, cal.gantry, cal.arena, cal.brightness)
    rid, have = read_sections(p)
    assert rid == "rig-a" and set(have) == {"mirror", "gantry", "arena", "brightness"}
    _, missing = write_sections(p, None, mirror=cal.mirror)          # re-running a step keeps the rest
    assert missing == () and load_calibration(p).gantry == cal.gantry


def test_another_rigs_file_is_not_overwritten(tmp_path):
    p = tmp_path / "rig.toml"
    write_sections(p, "rig-a", mirror=_truth().mirror)
    with pytest.raises(CalibrationError, match="calibration of rig 'rig-a', not 'rig-b'"):
        write_sections(p, "rig-b", brightness=_truth().brightness)


@pytest.mark.parametrize("text,match", [
    ("format = = 1", "not valid TOML"),
    ('format = 0\nrig_id = "x"\n', "format 0 is not 1"),
    ('format = 1\nrig_id = "x"\ndate = 2026-01-01\n[mirror]\ncentre = "middle"\n', r"\[mirror\] 'centre'.*rig calibrate mirror"),
])
def test_a_malformed_or_stale_file_is_refused_naming_it(tmp_path, text, match):
    p = tmp_path / "rig.toml"
    p.write_text(text)
    with pytest.raises(CalibrationError, match=match):
        write_sections(p, None, brightness=_truth().brightness)
