"""The writer process (evolution.writer): the same files as the writer thread, the same
order and one-line failures, and no process left behind."""

import json
import logging
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from evolution import loop
from evolution.config import Experiment
from evolution.executors import LocalExecutor, ProcessExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.runlock import LOCK_NAME
from rig.record import RecordError, read_episodes
from rig.scene import cylinder

sys.path.insert(0, os.path.dirname(__file__))
from procs import alive, descendants  # noqa: E402

SMALL = Experiment(fitness="e1", population=6, generations=3, trials=2, steps=30, seed=5, initial_genes=24)
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc, /dev/full and PR_SET_PDEATHSIG, which only Linux has")


def run_files(root):
    """Every file of a run but its log of wall times (fitness.csv's wall_time column)."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.name not in ("fitness.csv", "rig.lock"):
            out[str(p.relative_to(root))] = p.read_bytes()
    return out


def evolve(root, writer, exp=SMALL, executor=None):
    ev = Evolution(exp, RunDir(root), cylinder(), writer=writer)
    ev.start()
    pids = set()
    ex = executor or LocalExecutor()
    try:
        while not ev.done:
            ev.step(ex)
            if ev.writer_pid:
                pids.add(ev.writer_pid)
    finally:
        ev.close()
    return ev, pids


@linux
def test_the_writer_process_writes_the_threads_files_bit_for_bit_and_leaves_no_process(tmp_path):
    _, none = evolve(tmp_path / "thread", "thread")
    ev, pids = evolve(tmp_path / "process", "process")
    assert not none and len(pids) == 1  # one writer process for the whole run
    assert run_files(tmp_path / "thread") == run_files(tmp_path / "process")
    assert len(list(read_episodes(ev.run.episode_file(2)))) == SMALL.population * SMALL.trials
    assert ev.writer_cpu > 0  # its CPU time came back with the results
    (pid,) = pids
    assert not alive(pid) and pid not in descendants(os.getpid())
    assert ev.writer_pid is None and not (ev.run.root / LOCK_NAME).exists()


@linux
def test_the_process_executors_packed_episodes_are_written_by_the_writer_process_the_same(tmp_path):
    pool = ProcessExecutor(2)
    try:
        _, pids = evolve(tmp_path / "process", "process", SMALL.replace(generations=2), pool)
    finally:
        pool.close()
    evolve(tmp_path / "local", "thread", SMALL.replace(generations=2))
    assert pids and run_files(tmp_path / "local") == run_files(tmp_path / "process")


def test_auto_writes_small_generations_in_the_thread_and_large_ones_in_the_process(tmp_path, monkeypatch):
    _, pids = evolve(tmp_path / "small", "auto", SMALL.replace(generations=1))
    assert not pids  # 360 robot-steps: no process started
    monkeypatch.setattr(loop, "PROCESS_MIN_STEPS", SMALL.population * SMALL.trials * SMALL.steps)
    _, pids = evolve(tmp_path / "large", "auto", SMALL.replace(generations=1))
    assert len(pids) == 1
    with pytest.raises(ValueError, match="writer must be one of"):
        Evolution(SMALL, RunDir(tmp_path / "x"), cylinder(), writer="elsewhere")


@linux
@pytest.mark.parametrize("writer", ["thread", "process"])
def test_a_full_disk_in_the_writer_is_one_line_and_holds_back_the_checkpoint(tmp_path, writer):
    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder(), writer=writer)
    ev.start()
    ev.step(LocalExecutor())
    ev.flush()
    pid = ev.writer_pid
    ev.run.episode_file(1).symlink_to("/dev/full")  # every write there: ENOSPC
    ev.step(LocalExecutor())
    with pytest.raises(RecordError) as e:
        ev.close()
    assert str(e.value) == f"{ev.run.episode_file(1)}: cannot write episodes: No space left on device"
    assert json.loads(ev.run.checkpoint.read_text())["generation"] == 1  # not 2: its episodes are not on disk
    assert not (ev.run.root / LOCK_NAME).exists()
    assert pid is None or not alive(pid)


def _after_one_generation_with_a_writer_process(tmp_path):
    """The uninterrupted run in tmp_path/whole (by a writer thread), and tmp_path/run after its
    first generation, written by a writer process."""
    evolve(tmp_path / "whole", "thread")
    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder(), writer="process")
    ev.start()
    ev.step(LocalExecutor())
    ev.flush()
    return ev


@linux
def test_a_killed_writer_process_is_one_line_and_the_run_resumes_as_the_uninterrupted_one(tmp_path):
    ev = _after_one_generation_with_a_writer_process(tmp_path)
    pid = ev.writer_pid
    os.kill(pid, signal.SIGSTOP)  # so that it dies with generation 1's job in hand
    ev.step(LocalExecutor())
    time.sleep(0.2)
    os.kill(pid, signal.SIGKILL)
    with pytest.raises(RecordError, match=r"gen-0001.mcap: cannot write episodes: the writer process "
                                          r"\(pid \d+\) killed by SIGKILL"):
        ev.close()
    assert json.loads(ev.run.checkpoint.read_text())["generation"] == 1
    ev = Evolution.resume(RunDir(tmp_path / "run"), cylinder(), writer="process")
    while not ev.done:
        ev.step(LocalExecutor())
    ev.close()
    a, b = run_files(tmp_path / "whole"), run_files(tmp_path / "run")
    assert a == b


@linux
def test_an_interrupt_keeps_the_last_whole_generation_and_stops_the_writer(tmp_path):
    class Interrupted(LocalExecutor):
        calls = 0

        def evaluate(self, job, progress=None, on_chunk=None):
            if job.generation == 2:
                raise KeyboardInterrupt
            return super().evaluate(job, progress, on_chunk)

    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder(), writer="process")
    ev.start()
    with pytest.raises(KeyboardInterrupt):
        ev.run_all(Interrupted())
    assert json.loads(ev.run.checkpoint.read_text())["generation"] == 2
    assert len(list(read_episodes(ev.run.episode_file(1), recover=False))) == SMALL.population * SMALL.trials
    assert ev.writer_pid is None and not (ev.run.root / LOCK_NAME).exists()


@linux
def test_the_writer_process_is_out_of_the_terminals_reach_and_dies_with_its_parent(tmp_path):
    script = textwrap.dedent(f"""
        import sys, time
        from evolution.config import Experiment
        from evolution.executors import LocalExecutor
        from evolution.loop import Evolution
        from evolution.rundir import RunDir
        from rig.scene import cylinder
        ev = Evolution(Experiment(fitness="e1", population=4, generations=1, trials=1, steps=20, seed=1),
                       RunDir({str(tmp_path / "run")!r}), cylinder(), writer="process")
        ev.start()
        ev.step(LocalExecutor())
        ev.flush()
        print(ev.writer_pid, flush=True)
        time.sleep(600)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(proc.stdout.readline())
        assert os.getpgid(pid) == pid  # its own process group: a Ctrl-C at the terminal is the run's
        proc.kill()
        proc.wait(30)
        deadline = time.monotonic() + 10
        while alive(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not alive(pid)
    finally:
        proc.kill()
        proc.wait()


def test_the_writer_processes_log_lines_reach_the_runs_log(tmp_path, caplog):
    exp = Experiment(population=4, trials=2, steps=15, generations=7, seed=5, retain="recent", retain_generations=2)
    caplog.set_level(logging.INFO)
    ev, pids = evolve(tmp_path / "run", "process", exp)
    assert pids
    rows = (ev.run.episodes / "retention.csv").read_text().splitlines()[1:]
    thinned = [r for r in caplog.records if r.name == "rig.record.retention" and "thinned" in r.getMessage()]
    assert rows and len(thinned) == len(rows)
    for row in rows:
        assert {e.meta.individual for e in read_episodes(ev.run.episode_file(int(row.split(",")[0])))} == {
            int(row.split(",")[3])}


@linux
def test_a_writer_process_lost_between_generations_is_replaced_with_a_warning(tmp_path, caplog):
    ev = _after_one_generation_with_a_writer_process(tmp_path)
    first = ev.writer_pid
    os.kill(first, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while ev._process.alive and time.monotonic() < deadline:
        time.sleep(0.02)
    while not ev.done:
        ev.step(LocalExecutor())
    assert ev.writer_pid != first
    ev.close()
    assert f"the writer process (pid {first}) killed by SIGKILL" in caplog.text and "starting another" in caplog.text
    assert run_files(tmp_path / "whole") == run_files(tmp_path / "run")
