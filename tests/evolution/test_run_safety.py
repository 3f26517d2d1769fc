"""A run directory survives its users: one writer, durable files, a start that can be
redone, temporary files cleaned up, a full disk that loses nothing."""

import errno
import json
import logging
import os
import subprocess
import sys

import pytest

from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir, RunError
from evolution.runlock import LOCK_NAME, RunLock, RunLocked
from rig.scene import cylinder

SMALL = Experiment(fitness="e1", population=6, generations=2, trials=2, steps=30, seed=5, initial_genes=24)

HOLDER = """
import sys, time
from evolution.runlock import RunLock
RunLock(sys.argv[1], "rig evolve --resume THERE").acquire()
print("held", flush=True)
time.sleep(60)
"""


def evolve(root, exp=SMALL):
    ev = Evolution(exp, RunDir(root), cylinder())
    ev.start()
    ev.run_all(LocalExecutor())
    return ev


def test_a_second_writer_is_refused_naming_the_holder_and_a_dead_holders_lock_is_taken_over(tmp_path, caplog):
    root = tmp_path / "run"
    root.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(root)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunLocked, match=rf"in use by another rig \(pid {holder.pid} on .*rig evolve --resume THERE"):
            RunDir(root).lock()
        with pytest.raises(RunLocked, match="in use by another rig"):
            Evolution(SMALL, RunDir(root), cylinder()).start()
        assert [p.name for p in root.iterdir()] == [LOCK_NAME]  # the refused start wrote nothing
    finally:
        holder.kill()
        holder.wait()
    # kill -9 left its lock file behind: the kernel dropped the lock, the next writer takes it
    assert (root / LOCK_NAME).exists()
    with caplog.at_level(logging.INFO, logger="evolution.runlock"):
        run = RunDir(root)
        run.lock()
    assert f"pid {holder.pid}" in caplog.text and "ended without releasing" in caplog.text
    assert json.loads((root / LOCK_NAME).read_text())["pid"] == os.getpid()
    run.unlock()
    assert not (root / LOCK_NAME).exists()


def test_a_lock_released_between_open_and_flock_is_not_mistaken_for_a_held_one(tmp_path, monkeypatch):
    from evolution import runlock
    root = tmp_path / "run"
    root.mkdir()
    a = RunLock(root, "a")
    a.acquire()
    real, calls = runlock.fcntl.flock, []

    def flock(fd, op):  # b has opened a's lock file; a lets go (and removes it) just before b's flock
        calls.append(fd)
        if len(calls) == 1:
            a.release()
        return real(fd, op)

    monkeypatch.setattr(runlock.fcntl, "flock", flock)
    b = RunLock(root, "b")
    b.acquire()
    assert json.loads((root / LOCK_NAME).read_text())["command"] == "b"  # b holds the file on the path
    with pytest.raises(RunLocked, match="in use by another rig.*: b"):
        RunLock(root, "c").acquire()
    b.release()


def test_checkpoint_best_rows_episodes_and_their_directories_are_fsynced(tmp_path, monkeypatch):
    synced = []
    real = os.fsync

    def fsync(fd):
        synced.append(os.path.realpath(f"/proc/self/fd/{fd}"))
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    ev = evolve(tmp_path / "run")
    root = os.path.realpath(ev.run.root)
    for name in ("checkpoint.json", "best.json"):  # written atomically: fsynced as their temporary file
        assert any(os.path.dirname(p) == root and os.path.basename(p).startswith(f".{name}.") for p in synced), name
    for path in ("fitness.csv", "population.csv", "episodes/gen-0001.mcap"):
        assert os.path.join(root, path) in synced, path
    assert root in synced  # after each rename into the run directory
    assert os.path.join(root, "episodes") in synced  # after an episode file is finished
    assert os.path.dirname(root) in synced  # the new run directory's own entry


def test_a_full_disk_while_appending_rows_leaves_no_half_row(tmp_path, monkeypatch):
    run = RunDir(tmp_path / "run")
    run.create()
    before = run.fitness_csv.read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(RunError, match="fitness.csv: cannot append to it: No space left on device"):
        run.append_rows(run.fitness_csv, [[0, 1.5, 1.0, 0.5]])
    assert run.fitness_csv.read_bytes() == before


def test_a_start_killed_before_its_first_checkpoint_may_be_started_again_with_out(tmp_path):
    root = tmp_path / "run"
    ev = Evolution(SMALL, RunDir(root), cylinder())
    ev.start()
    ev.close()
    # as a kill before the checkpoint's rename leaves it: no checkpoint, its temporary file
    (root / "checkpoint.json").rename(root / ".checkpoint.json.k1ll3d.tmp")
    with pytest.raises(RunError, match="its start never finished; start it again with --out"):
        Evolution.resume(RunDir(root), cylinder())
    evolve(root)
    assert json.loads((root / "checkpoint.json").read_text())["generation"] == 2
    assert not (root / ".checkpoint.json.k1ll3d.tmp").exists()
    assert evolve(tmp_path / "ref").run.fitness_csv.read_text().count("\n") == (root / "fitness.csv").read_text().count("\n")


def test_out_never_replaces_a_run_with_a_whole_generation_or_files_of_its_own(tmp_path):
    evolve(tmp_path / "run")
    with pytest.raises(RunError, match="holds a run.*--resume"):
        Evolution(SMALL, RunDir(tmp_path / "run"), cylinder()).start()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "config.toml").write_text("mine")
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    with pytest.raises(RunError, match="not empty"):
        Evolution(SMALL, RunDir(tmp_path / "mine"), cylinder()).start()
    assert (tmp_path / "mine" / "config.toml").read_text() == "mine"


def test_resume_removes_temporary_files_a_killed_writer_left_and_nothing_with_data(tmp_path):
    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder())
    ev.start()
    ev.step(LocalExecutor())
    ev.close()
    run = ev.run
    stale = [run.root / ".checkpoint.json.abcd1234.tmp", run.root / ".fitness.csv.x.tmp",
             run.episodes / "gen-0000.recovered.mcap.tmp"]
    for p in stale:
        p.write_text("half")
    kept = [run.episodes / "gen-0000.recovered.mcap", run.root / "notes.tmp"]
    for p in kept:
        p.write_text("data")
    files = {p.name: p.read_bytes() for p in (run.checkpoint, run.fitness_csv, run.episode_file(0))}
    ev = Evolution.resume(RunDir(run.root), cylinder())
    assert not any(p.exists() for p in stale)
    assert all(p.read_text() == "data" for p in kept)
    assert {p.name: p.read_bytes() for p in (run.checkpoint, run.fitness_csv, run.episode_file(0))} == files
    ev.close()


def test_a_whole_generation_file_replaces_the_partial_files_of_earlier_attempts_at_it(tmp_path):
    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder())
    ev.start()
    old = ev.run.episodes / "gen-0000.partial-20260101-000000.mcap"
    old.write_bytes(b"an earlier, stopped attempt at generation 0")
    other = ev.run.episodes / "gen-0001.partial-20260101-000000.mcap"
    other.write_bytes(b"generation 1's: kept until generation 1 is whole")
    ev.step(LocalExecutor())
    ev.flush()
    assert not old.exists() and other.exists()
    ev.close()


def test_a_failed_episode_write_names_the_file_in_one_line(tmp_path, monkeypatch):
    from rig.record import RecordError
    from rig.record import mcap_io

    ev = Evolution(SMALL, RunDir(tmp_path / "run"), cylinder())
    ev.start()

    def full(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(mcap_io.GenerationWriter, "_write", full)  # every episode goes through it
    ev.step(LocalExecutor())
    with pytest.raises(RecordError, match=r"gen-0000.mcap: cannot write episodes: No space left on device"):
        ev.close()
    assert json.loads(ev.run.checkpoint.read_text())["generation"] == 0
