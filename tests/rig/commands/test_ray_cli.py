"""`rig evolve --executor ray` starts a Ray that listens on loopback only and dies with it."""

import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("ray", reason="the Ray executor is an optional extra: pip install -e '.[ray]'")
if not sys.platform.startswith("linux"):
    pytest.skip("reads /proc", allow_module_level=True)

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "evolution"))
import procs  # noqa: E402

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]


def test_a_local_ray_listens_only_on_loopback_and_nothing_of_it_outlives_a_kill_9_of_rig(tmp_path):
    proc = subprocess.Popen([*RIG, "evolve", "--executor", "ray", "--workers", "2", "--population", "6", "--trials",
                             "2", "--steps", "200", "--generations", "500", "--record", "none", "--quiet", "--out",
                             str(tmp_path / "run")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen = set()
    try:
        for line in proc.stdout:  # the first generation is done: every Ray process is up and has worked
            if line.startswith("gen "):
                break
        else:
            pytest.fail(f"rig ended before a generation: {proc.stderr.read()}")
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
