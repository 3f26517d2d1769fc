"""`rig evolve --executor ray` starts a local Ray that gives the in-process fitness, listens on
loopback only and dies with rig, even by ``kill -9``."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("ray", reason="the Ray executor is an optional extra: pip install -e '.[ray]'")
if not sys.platform.startswith("linux"):
    pytest.skip("reads /proc, which only Linux has", allow_module_level=True)

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "evolution"))
import procs  # noqa: E402

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]
RUN = ["--population", "6", "--trials", "2", "--steps", "200", "--record", "none", "--quiet", "--seed", "7"]


def fitness_rows(path, n):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)][:n]


def test_a_local_ray_gives_the_local_fitness_listens_only_on_loopback_and_dies_with_rig(tmp_path):
    proc = subprocess.Popen([*RIG, "evolve", "--executor", "ray", "--workers", "2", *RUN, "--generations", "500",
                             "--out", str(tmp_path / "run")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen = set()
    try:
        gens = 0
        for line in proc.stdout:  # two generations done: every Ray process is up and has worked
            gens += line.startswith("gen ")
            if gens == 2:
                break
        else:
            pytest.fail(f"rig ended before two generations: {proc.stderr.read()}")
        seen = procs.descendants(proc.pid)
        sockets = procs.listening(seen)
        raylets = [p for p in seen if open(f"/proc/{p}/comm").read().strip() == "raylet"]
        assert raylets and len(sockets) >= 3, sockets  # the GCS, the raylet, the workers ...
        outside = {p: [a for a in addrs if not procs.is_loopback(a)] for p, addrs in sockets.items()}
        assert not any(outside.values()), f"listening beyond loopback: {outside}"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 20
    while any(procs.alive(p) for p in seen) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = procs.kill_all(seen)
    assert not left, f"outlived rig: {[open(f'/proc/{p}/comm').read().strip() for p in left if procs.alive(p)]}"
    local = subprocess.run([*RIG, "evolve", *RUN, "--generations", "2", "--out", str(tmp_path / "local")],
                           capture_output=True, text=True, timeout=120)
    assert local.returncode == 0, local.stderr
    assert fitness_rows(tmp_path / "run" / "fitness.csv", 2) == fitness_rows(tmp_path / "local" / "fitness.csv", 2)
