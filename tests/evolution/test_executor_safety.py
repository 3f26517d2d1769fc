"""The process pool under attack: a killed worker costs time, not the result; a killed
parent leaves no worker (nor the resource tracker) behind."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from evolution.executors import ExecutorError, LocalExecutor, ProcessExecutor, die_with_parent
from evolution.loop import Evolution
from evolution.config import Experiment
from evolution.rundir import RunDir
from rig.scene import cylinder

SMALL = Experiment(fitness="e3", population=8, generations=1, trials=2, steps=150, seed=4, initial_genes=24,
                   record="none")
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG and /proc are Linux's")


def a_job(steps=SMALL.steps):
    ev = Evolution(SMALL.replace(steps=steps), RunDir("unused"), cylinder())
    ev.population = [__import__("evolution.genotype", fromlist=["x"]).random_genotype(ev.rng, genes=24)
                     for _ in range(SMALL.population)]
    return ev.make_job(ev.rng.integers(0, 2**63 - 1, size=(SMALL.population, SMALL.trials)))


def kill_a_worker_when_busy(ex, times=1):
    """Kill one worker of the pool as soon as it is up (mid-share), ``times`` times."""
    def run():
        for _ in range(times):
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                procs = [p for p in ex._workers() if p.is_alive()]
                if procs:
                    time.sleep(0.3)
                    try:
                        os.kill(procs[0].pid, signal.SIGKILL)
                    except ProcessLookupError:
                        continue
                    break
                time.sleep(0.02)
            while any(p.is_alive() for p in ex._workers()) and procs[0] in ex._workers():
                time.sleep(0.02)
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


@linux
def test_a_killed_pool_worker_has_its_share_re_run_and_the_fitness_is_unchanged(caplog):
    job = a_job(steps=1500)  # long enough that the kill, 0.3 s into a share, lands mid-share
    want, _ = LocalExecutor().evaluate(job)
    ex = ProcessExecutor(2)
    try:
        killer = kill_a_worker_when_busy(ex)
        got, _ = ex.evaluate(job)
        killer.join(5)
    finally:
        ex.close()
    assert got.tolist() == want.tolist()
    assert "killed by SIGKILL" in caplog.text and "re-running" in caplog.text


@linux
def test_a_pool_that_keeps_losing_workers_stops_in_one_line():
    ex = ProcessExecutor(2, retries=0)
    try:
        kill_a_worker_when_busy(ex)
        with pytest.raises(ExecutorError) as e:
            ex.evaluate(a_job(steps=1500))  # long enough that the kill, 0.3 s into a share, lands mid-share
    finally:
        ex.close()
    msg = str(e.value)
    assert "\n" not in msg and "killed by SIGKILL" in msg and "checkpoint of the last whole generation is kept" in msg


def children(pid):
    out = []
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(p))
            except OSError:
                pass
    return out


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


PARENT = """
import sys, time
from evolution.executors import ProcessExecutor
ex = ProcessExecutor(2)
[f.result() for f in [ex.pool.submit(time.sleep, 0.5) for _ in range(2)]]
print("up", flush=True)
time.sleep(120)
"""


@linux
def test_no_pool_worker_nor_the_resource_tracker_outlives_a_kill_9_of_their_parent():
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout.readline().strip() == "up"
        deadline = time.monotonic() + 30
        while len(children(parent.pid)) < 3 and time.monotonic() < deadline:  # 2 workers + the resource tracker
            time.sleep(0.05)
        kids = children(parent.pid)
        assert len(kids) >= 3, kids
    finally:
        parent.kill()
        parent.wait()
    deadline = time.monotonic() + 15
    while any(alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [k for k in kids if alive(k)]
    for k in left:
        os.kill(k, signal.SIGKILL)
    assert not left, f"outlived their parent: {left}"


@linux
def test_die_with_parent_is_asked_of_the_kernel():
    code = ("import ctypes, sys; from evolution.executors import die_with_parent; assert die_with_parent(); "
            "libc = ctypes.CDLL(None); s = ctypes.c_int(); libc.prctl(2, ctypes.byref(s), 0, 0, 0); print(s.value)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == str(int(signal.SIGKILL)), r.stderr
    assert die_with_parent is not None
