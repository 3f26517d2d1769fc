"""The simulated gantry: a GRBL device, a synthetic camera, and the bench that joins them.

A *bench* is one simulated rig, named: its machine (``device.GrblDevice``), its clock,
the scene built on it, and the true geometry of its mirror and arena. The serial URL
``mockgrbl://NAME`` and the camera URL ``sim://NAME`` reach the same bench, so the
camera sees wherever the device's carriage really is. Importing this package registers
``mockgrbl://`` with pyserial (``serial.protocol_handler_packages``) and ``sim://`` with
``rig.gantry.camera``'s frame sources.

Run against the mock without a calibration file::

    import sim.gantry
    table = sim.gantry.bench_calibration_table("bench")   # the known-truth calibration
    # rig.gantry.calibration.calibration_from_table(table) gives the Calibration
"""

from __future__ import annotations

import math
import threading
import urllib.parse
from dataclasses import dataclass, field

import serial

from rig.scene import Scene, cylinder
from sim.gantry.camera import MirrorGeometry, SimCamera
from sim.gantry.device import Fault, GrblDevice, MachineConfig, RealClock, SimClock

if "sim.gantry" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("sim.gantry")

__all__ = ["Bench", "BenchConfig", "Fault", "GrblDevice", "MachineConfig", "MirrorGeometry", "RealClock", "SimCamera",
           "SimClock", "bench", "bench_calibration_table", "drop_bench", "new_bench", "open_sim_camera"]


@dataclass(frozen=True)
class BenchConfig:
    """A simulated rig's truth: machine, optics, where the arena sits, the soft-limit margin."""

    machine: MachineConfig = field(default_factory=MachineConfig)
    mirror: MirrorGeometry = field(default_factory=MirrorGeometry)
    arena_origin: tuple[float, float] = (300.0, 300.0)   # mm, machine position of the world origin
    arena_scale: float = 180.0                           # mm per world metre
    arena_rotation: float = 0.0                          # rad
    soft_margin: float = 5.0                             # mm inside the travel
    feed_rate: float = 6000.0                            # mm/min for stepped moves


class Bench:
    """One named simulated rig (see the module docstring)."""

    def __init__(self, name: str, config: BenchConfig, time: str = "sim") -> None:
        self.name = name
        self.config = config
        self.time = time
        self.clock = SimClock() if time == "sim" else RealClock()
        self.device = GrblDevice(config.machine, self.clock, name=name)
        self.scene: Scene = cylinder()

    def stage(self, scene: Scene) -> None:
        self.scene = scene


_BENCHES: dict[str, Bench] = {}
_LOCK = threading.Lock()


def bench_name(name_or_url: str) -> str:
    """``bench`` from ``bench``, ``mockgrbl://bench?time=sim`` or ``sim://bench``."""
    if "://" in name_or_url:
        return urllib.parse.urlsplit(name_or_url).netloc
    return name_or_url


def bench(name: str, *, time: str = "sim", config: BenchConfig | None = None) -> Bench:
    """The bench called ``name``, made (with ``config``, or the machine options of a
    ``mockgrbl://NAME?...`` URL, or defaults) on first use."""
    if config is None and "?" in name and name.startswith("mockgrbl://"):
        from sim.gantry.protocol_mockgrbl import Serial

        machine = Serial._parse(name)[2]
        if machine:
            import dataclasses

            base = BenchConfig()
            config = dataclasses.replace(base, machine=dataclasses.replace(base.machine, **machine))
    name = bench_name(name)
    with _LOCK:
        b = _BENCHES.get(name)
        if b is None:
            b = _BENCHES[name] = Bench(name, config or BenchConfig(), time)
        return b


def new_bench(name: str, config: BenchConfig | None = None, *, time: str = "sim") -> Bench:
    """A fresh bench ``name`` (replacing any old one): a machine just powered on."""
    with _LOCK:
        b = _BENCHES[name] = Bench(name, config or BenchConfig(), time)
        return b


def drop_bench(name: str) -> None:
    with _LOCK:
        _BENCHES.pop(bench_name(name), None)


def open_sim_camera(url: str, *, seed: int = 0) -> SimCamera:
    """Frame source for ``sim://NAME`` (register it under the scheme "sim")."""
    p = urllib.parse.urlsplit(url)
    if p.scheme != "sim" or not p.netloc:
        raise ValueError(f"expected a camera URL sim://NAME, got {url!r}")
    q = urllib.parse.parse_qs(p.query)
    seed = int(q.get("seed", [seed])[0])
    return SimCamera(bench(p.netloc), seed=seed)


def bench_calibration_table(name: str, rig_id: str | None = None) -> dict:
    """The calibration file (as a TOML table) that the bench's true geometry implies.

    Soft limits sit ``soft_margin`` inside the machine's travel; the park position is the
    arena's centre. ``rig.gantry.calibration.calibration_from_table`` reads it.
    """
    b = bench(name)
    c, m, g = b.config, b.config.machine, b.config.mirror
    lo = [c.soft_margin, c.soft_margin]
    hi = [m.travel[0] - c.soft_margin, m.travel[1] - c.soft_margin]
    return {
        "format": 1,
        "rig_id": rig_id or f"mock-{b.name}",
        "date": "2026-01-01",
        "mirror": {
            "image_size": [g.width, g.height], "centre": list(g.centre), "inner_radius": g.inner_radius,
            "outer_radius": g.outer_radius, "model": "cone", "half_angle": g.half_angle, "focal_px": g.focal_px,
            "radii": [], "elevations": [], "azimuth_offset": g.azimuth_offset, "flipped": g.flipped,
        },
        "gantry": {
            "steps_per_mm": list(m.steps_per_mm), "travel": list(m.travel), "soft_min": lo, "soft_max": hi,
            "park": [min(max(c.arena_origin[i], lo[i]), hi[i]) for i in range(2)], "feed_rate": c.feed_rate,
            "home_on_connect": m.homing, "force_origin": m.force_origin, "homing_dir_mask": m.homing_dir_mask,
            "work_offset": [float(v) for v in b.device.work_offset()],
        },
        "arena": {"origin": list(c.arena_origin), "scale": c.arena_scale, "rotation": c.arena_rotation},
        "brightness": {"dark": g.dark, "bright": g.bright},
        "touch": {"channels": []},
    }


def _register_camera() -> None:
    """Register ``sim://`` with the gantry's frame sources (the one place sim reaches into rig.gantry,
    by the lead's design: importing sim.gantry is all a command does to get the simulated rig)."""
    from rig.gantry.camera import register_frame_source

    register_frame_source("sim", open_sim_camera)


def default_scale_note() -> str:
    """One line for logs: how the default bench maps the paper's room."""
    c = BenchConfig()
    return (f"default bench: 1 world metre = {c.arena_scale:g} mm; the cylinder room (radius 1 m) is "
            f"{c.arena_scale:g} mm in radius; eye height {c.mirror.eye_height_mm:g} mm; mirror rim {c.mirror.rim_radius_mm:g} mm "
            f"(half-angle {math.degrees(c.mirror.half_angle):.0f} deg)")


_register_camera()
