"""The benchmark suite behind ``rig bench`` on tiny sizes: every figure group runs and the
document is valid JSON with units, runs, machine, commit and the targets (not timings)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_generation  # noqa: E402
import bench_suite  # noqa: E402
from controller import decode_network  # noqa: E402
from bench_network import typical_networks  # noqa: E402

TINY = bench_suite.Settings(repeats=1, steps=3, reference_robots=1, reference_steps=1, vision_steps=1,
                            gantry_frames=1, gantry_steps=1, ray=False)  # no local Ray start in the test


def test_every_figure_group_runs_on_tiny_sizes_and_gives_a_json_document():
    seen = []
    doc = bench_suite.run(TINY, on_figure=lambda name, fig: seen.append(name))
    doc = json.loads(json.dumps(doc))
    assert doc["format"] == "toytown-bench/1"
    assert doc["machine"]["cores"] >= 1 and doc["machine"]["numpy"]
    assert set(doc["git"]) == {"commit", "dirty"}
    assert doc["groups"] == list(bench_suite.GROUPS)
    figs = doc["figures"]
    for name in ("sim.loop_1core", "sim.generation_1core", "sim.generation_all_cores", "reference.robot_steps",
                 "reference.speedup", "generation.record_on", "generation.record_off", "generation.recording_cost",
                 "executor.process_1", "executor.process_2", "executor.speedup_2", "gym.vector_env",
                 "gym.sync_vector_env", "gym.vector_over_sync", "record.bytes_per_robot_step",
                 "record.recording_cost", "record.recording_cpu_cost"):
        assert name in figs, name
    for name, fig in figs.items():
        assert math.isfinite(fig["value"]) and fig["unit"] and fig["what"], name
        if "runs" in fig:
            assert fig["value"] == sorted(fig["runs"])[len(fig["runs"]) // 2], name
    assert set(seen) == set(figs) | set(doc["skipped"])
    for group, first in (("vision", "vision.objects_10"), ("gantry", "gantry.unwarp_sample"),
                         ("peer", "peer.neat_python")):
        assert first in figs or any(k.startswith(group) and doc["skipped"][k] for k in doc["skipped"]), group
    assert {t["figure"] for t in doc["targets"]} <= set(figs)
    assert all(isinstance(t["met"], bool) for t in doc["targets"])
    assert figs["sim.loop_1core"]["unit"] == "robot-steps/s" and figs["generation.record_on"]["unit"] == "s"
    assert figs["gym.vector_env"]["unit"] == figs["gym.sync_vector_env"]["unit"] == "env-steps/s"


def test_only_some_groups_run_when_asked_and_an_unknown_group_is_refused():
    doc = bench_suite.run(TINY, only=["reference"])
    assert doc["groups"] == ["reference"]
    assert "reference.robot_steps" in doc["figures"] and "sim.loop_1core" not in doc["figures"]
    assert "reference.speedup" not in doc["figures"]          # nothing to divide without the loop
    with pytest.raises(ValueError, match="unknown figure group"):
        bench_suite.run(TINY, only=["warp"])


def test_the_typical_population_decodes_to_the_typical_networks():
    pop = bench_generation.typical_population(0)
    nets = typical_networks(__import__("numpy").random.default_rng(0), len(pop))
    for g, net in zip(pop, nets):
        got = g.decode()[0]
        assert got.n_eyes == 2 and got.n_links == net.n_links
        assert got == decode_network(bench_generation.encode_network(net), 2)

