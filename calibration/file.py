"""Updating the calibration file one step at a time.

``rig calibrate STEP`` writes its own sections into the one TOML file and keeps the
others. Until every step has run the file lacks sections, and the gantry backend's
loader (``rig.gantry.calibration.load_calibration``) refuses it, naming the first step
missing; ``read_sections`` reads such a partial file here, validating what it has.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Any

from rig.gantry.calibration import (
    FORMAT_VERSION, STEPS, Calibration, CalibrationError, calibration_from_table, calibration_to_table, dumps_toml,
    read_calibration_table,
)

SECTIONS = ("mirror", "gantry", "arena", "brightness", "touch")
SECTION_STEP = {"mirror": "mirror", "gantry": "gantry", "arena": "gantry", "brightness": "brightness", "touch": "touch"}


def read_sections(path: str | Path) -> tuple[str | None, dict[str, Any]]:
    """(rig id or None, {section: validated section object}) of a possibly partial file; a
    missing file has none. A malformed or stale file raises naming the file and the step."""
    p = Path(path)
    if not p.exists():
        return None, {}
    d = read_calibration_table(p)
    if d.get("format") != FORMAT_VERSION:
        raise CalibrationError(f"{p}: calibration format {d.get('format')!r} is not {FORMAT_VERSION} (stale or foreign); "
                               f"move it away and calibrate afresh from `rig calibrate {STEPS[0]}`", STEPS[0])
    rig_id = d.get("rig_id")
    present = [s for s in SECTIONS if s in d]
    full = calibration_to_table(Calibration(rig_id="unnamed", date=_dt.date.today()))
    full.update(d)                                  # what the file has, validated with defaults for the rest
    cal = calibration_from_table(full, str(p))
    return rig_id, {s: getattr(cal, s) for s in present}


def write_sections(path: str | Path, rig_id: str | None, **sections: Any) -> tuple[Path, tuple[str, ...]]:
    """Write ``sections`` into the file at ``path``, keeping its other sections, with today's
    date; returns the path and the steps still to run before the backend can use it."""
    p = Path(path)
    old_id, have = read_sections(p)
    if rig_id and old_id and rig_id != old_id:
        raise CalibrationError(f"{p} is the calibration of rig {old_id!r}, not {rig_id!r}; "
                               f"use --rig-id {old_id} or another --calibration file", STEPS[0])
    rig_id = rig_id or old_id or "toytown-1"
    bad = sorted(set(sections) - set(SECTIONS))
    if bad:
        raise ValueError(f"unknown calibration section(s) {bad}")
    have.update(sections)
    cal = Calibration(rig_id=rig_id, date=_dt.date.today(), **have)
    table = calibration_to_table(cal)
    for s in SECTIONS:
        if s not in have:
            table.pop(s, None)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(dumps_toml(table), encoding="utf-8")
    tmp.replace(p)
    missing = tuple(dict.fromkeys(SECTION_STEP[s] for s in SECTIONS if s not in have and s != "touch"))
    return p, missing
