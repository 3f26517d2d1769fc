"""Benches and rigs on the simulated gantry, each test with its own bench (simulated time)."""

from __future__ import annotations

import itertools

import pytest

import sim.gantry as sg
from rig.commands.mock_gantry import enable_simulated_gantry, gantry_calibration
from rig.gantry import open_gantry_rig

_names = itertools.count()


def small_bench_config(**kw) -> sg.BenchConfig:
    """A bench with a 160x120 camera: same optics, a sixteenth of the pixels (fast tests)."""
    return sg.BenchConfig(mirror=sg.MirrorGeometry().sized(160, 120), **kw)


@pytest.fixture
def make_bench():
    made = []

    def make(config: sg.BenchConfig | None = None, time: str = "sim") -> sg.Bench:
        enable_simulated_gantry()
        name = f"test{next(_names)}"
        made.append(name)
        return sg.new_bench(name, config or small_bench_config(), time=time)

    yield make
    for n in made:
        sg.drop_bench(n)


@pytest.fixture
def open_rig():
    rigs = []

    def open_(bench: sg.Bench, calibration=None, port: str | None = None, **kw):
        port = port or f"mockgrbl://{bench.name}"
        cal = calibration or gantry_calibration(f"mockgrbl://{bench.name}", f"sim://{bench.name}", None)
        rig = open_gantry_rig(port, f"sim://{bench.name}", cal, **kw)
        rigs.append(rig)
        return rig

    yield open_
    for r in rigs:
        r.close()
