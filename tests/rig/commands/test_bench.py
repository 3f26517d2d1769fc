"""``rig bench`` as a user runs it: figures printed and written as JSON; one line per failure."""

from __future__ import annotations

import json
import subprocess
import sys

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]


def rig(*args, timeout=300):
    return subprocess.run(RIG + [str(a) for a in args], capture_output=True, text=True, timeout=timeout)


def test_bench_prints_the_figures_and_writes_them_as_json(tmp_path):
    out = tmp_path / "bench.json"
    r = rig("bench", "--quick", "--repeats", "1", "--only", "reference", "--json", out)
    assert r.returncode == 0, r.stderr
    assert "reference.robot_steps" in r.stdout and "robot-steps/s" in r.stdout
    assert str(out) in r.stdout.splitlines()[-1]
    doc = json.loads(out.read_text())
    assert doc["settings"]["quick"] is True and doc["settings"]["repeats"] == 1
    fig = doc["figures"]["reference.robot_steps"]
    assert fig["unit"] == "robot-steps/s" and fig["value"] > 0 and len(fig["runs"]) == 1
    assert "peer.neat_python" in doc["figures"] or "peer.neat_python" in doc["skipped"]


def test_bench_refuses_an_unknown_group_and_an_unwritable_json_in_one_line(tmp_path):
    r = rig("bench", "--only", "sim,warp")
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0 and "warp" in r.stderr and "choose from" in r.stderr
    r = rig("bench", "--quick", "--only", "reference", "--json", tmp_path / "no" / "such" / "dir.json")
    assert r.returncode == 1 and r.stderr.strip().count("\n") == 0 and "does not exist" in r.stderr


def test_bench_without_the_benchmarks_directory_says_so_in_one_line(tmp_path):
    code = ("import rig.commands.bench as b, pathlib; b.BENCHMARKS = pathlib.Path(%r); "
            "from rig.cli import main; main(['bench', '--quick'])" % str(tmp_path / "gone"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0 and "benchmarks/" in r.stderr and "source checkout" in r.stderr
