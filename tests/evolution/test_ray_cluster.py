"""Scaling past one machine, shown on this one: a Ray cluster of a head and two worker nodes,
each with its own raylet, on loopback only, started and stopped here
(``ray.cluster_utils.Cluster``, Ray's own multi-node test harness).

The head has no CPU, so every share runs on a worker node, and the kill test kills whichever
worker node runs one first. With a CPU on the head and one worker node, the test waited for a
share on that named node and, now and then on a loaded machine, waited in vain: Ray may give
both shares to the head (a driver reuses a leased worker that is free before another node's
worker has started), and a process ending mid-scan stopped the watcher unseen."""

import os
import signal
import sys
import threading
import time

import pytest

ray = pytest.importorskip("ray", reason="the Ray executor is an optional extra: pip install -e '.[ray]'")
if not sys.platform.startswith("linux"):
    pytest.skip("reads /proc, which only Linux has", allow_module_level=True)

from evolution.config import Experiment  # noqa: E402
from evolution.executors import LocalExecutor, RayExecutor  # noqa: E402
from evolution.loop import Evolution  # noqa: E402
from evolution.ray_local import local_only  # noqa: E402
from evolution.rundir import RunDir  # noqa: E402
from rig.record import read_episodes  # noqa: E402
from rig.scene import cylinder  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import procs  # noqa: E402

EXP = Experiment(fitness="e3", population=8, generations=1, trials=2, steps=150, seed=11, initial_genes=24,
                 record="all")
# long enough a share (about half a second of one core, when the workers are warm) that the
# killer below sees it running on a quiet machine too, not only on a loaded one
KILL_EXP = EXP.replace(population=16, trials=4, steps=3000)


def raylet_of(node):
    return node.all_processes["raylet"][0].process.pid


def cmdline(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read()
    except OSError:  # it ended between the listing and the read
        return b""


@pytest.fixture(scope="module")
def cluster():
    from ray.cluster_utils import Cluster
    before = procs.descendants(os.getpid())  # not the cluster's (e.g. this session's resource tracker)
    with local_only():  # every server of both nodes on 127.0.0.1
        c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0, "include_dashboard": False,
                                                          "node_ip_address": "127.0.0.1"})
        workers = [c.add_node(num_cpus=1, node_ip_address="127.0.0.1") for _ in range(2)]
        c.wait_for_nodes()
    ex = RayExecutor(workers=2, address=c.address)
    mine = procs.descendants(os.getpid()) - before
    try:
        yield c, workers, ex
    finally:
        ray.shutdown()
        c.shutdown()
        mine |= procs.descendants(os.getpid()) - before
        deadline = time.monotonic() + 10
        while any(procs.alive(p) for p in mine) and time.monotonic() < deadline:
            time.sleep(0.2)
        procs.kill_all(mine)  # nothing of the cluster outlives the tests, even when one fails


def generation(root, executor, exp=EXP):
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start()
    rep = ev.step(executor)
    ev.close()
    return ev, rep


def episodes(path):
    return [(e.meta.episode_id, e.meta.fitness, e.time.tobytes(), e.poses.tobytes(), e.eyes.tobytes(),
             e.touch.tobytes(), e.motors.tobytes()) for e in read_episodes(path)]


def test_a_two_node_cluster_gives_the_in_process_fitness_and_its_episodes_reach_the_run(tmp_path, cluster):
    c, workers, ex = cluster
    nodes = [n for n in ray.nodes() if n["Alive"]]
    assert len(nodes) == 3 and all(n["NodeManagerAddress"] == "127.0.0.1" for n in nodes)
    local, _ = generation(tmp_path / "local", LocalExecutor())
    remote, _ = generation(tmp_path / "ray", ex)
    assert remote.run.population_csv.read_text() == local.run.population_csv.read_text()
    assert remote.run.checkpoint.read_text() == local.run.checkpoint.read_text()
    got = episodes(remote.run.episode_file(0))
    assert len(got) == EXP.population * EXP.trials and got == episodes(local.run.episode_file(0))


def test_a_process_already_on_one_cluster_refuses_another_address_instead_of_using_the_wrong_one(cluster):
    from evolution.ray_local import RayUnavailable, connect
    c, _, _ = cluster
    assert connect(c.address, None) is ray  # the one it is on
    with pytest.raises(RayUnavailable, match="already connected to the Ray at"):
        connect("127.0.0.1:1", None)


def test_a_worker_node_killed_mid_generation_has_its_episodes_re_run_and_the_result_is_unchanged(tmp_path, cluster):
    c, workers, ex = cluster
    local, _ = generation(tmp_path / "local", LocalExecutor(), KILL_EXP)
    raylets = {raylet_of(w): w for w in workers}
    killed = {}

    def kill_when_busy():  # the first worker node seen running a share, and then the whole node
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                for raylet, node in raylets.items():
                    busy = [p for p in procs.descendants(raylet) if cmdline(p).startswith(b"ray::evaluate_job")]
                    if busy:
                        time.sleep(0.2)  # inside its share (about half a second on a quiet machine)
                        killed.update(pid=busy[0], raylet=raylet)
                        os.kill(busy[0], signal.SIGKILL)
                        c.remove_node(node, allow_graceful=False)
                        return
                time.sleep(0.02)
        except Exception as e:  # reported by the assertion below, not lost with the thread
            killed["error"] = repr(e)

    t = threading.Thread(target=kill_when_busy, daemon=True)
    t.start()
    remote, _ = generation(tmp_path / "ray", ex, KILL_EXP)
    t.join(10)
    assert "pid" in killed and "error" not in killed, f"no worker node was killed mid-share: {killed}"
    assert not procs.alive(killed["raylet"]) and not procs.alive(killed["pid"])
    assert remote.run.population_csv.read_text() == local.run.population_csv.read_text()
    assert remote.run.checkpoint.read_text() == local.run.checkpoint.read_text()
    assert episodes(remote.run.episode_file(0)) == episodes(local.run.episode_file(0))
