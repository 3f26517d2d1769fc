"""`rig evolve` as a careless or unlucky user drives it: two at once, kill and hang-up,
a full disk at every write, an unreachable cluster — one line each, nothing lost."""

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from rig.cli import main

RIG = [sys.executable, "-c", "from rig.cli import main; main()"]
QUICK = ["--population", "6", "--trials", "2", "--steps", "40", "--seed", "3", "--quiet"]


def rig(*args, cwd=None, timeout=120):
    return subprocess.run(RIG + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def scores(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def in_process(capsys, *args):
    """`rig ARGS` in this process (so that a test can break the machine under it)."""
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return e.value.code, out, err


def wait_for_generation(ckpt, generation, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if json.loads(ckpt.read_text())["generation"] >= generation:
                return
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    raise AssertionError(f"{ckpt} never reached generation {generation}")


def test_two_resumes_at_once_one_is_refused_naming_the_other_and_the_run_stays_whole(tmp_path):
    run = tmp_path / "run"
    assert rig("evolve", *QUICK, "--generations", "2", "--out", run).returncode == 0
    first = subprocess.Popen([*RIG, "evolve", "--resume", str(run), "--generations", "100000", "--quiet"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_generation(run / "checkpoint.json", 3)  # the first is writing
    second = rig("evolve", "--resume", run, "--generations", "100000", "--quiet")
    first.send_signal(signal.SIGTERM)
    out, err = first.communicate(timeout=60)
    assert first.returncode == 128 + signal.SIGTERM, err
    assert second.returncode == 1
    line = second.stderr.strip().splitlines()
    assert len(line) == 1 and f"in use by another rig (pid {first.pid} on " in line[0], second.stderr
    assert "rig evolve --resume" in line[0]
    # one writer's rows only: each generation once, up to the kept checkpoint (and at most the rows
    # of the generation the stop cut, which a resume drops)
    kept = json.loads((run / "checkpoint.json").read_text())["generation"]
    gens = [int(r["generation"]) for r in scores(run / "fitness.csv")]
    assert gens[:kept] == list(range(kept)) and gens[kept:] in ([], [kept])
    with open(run / "population.csv") as f:
        pop = [int(r["generation"]) for r in csv.DictReader(f)]
    assert pop[:6 * kept] == [g for g in range(kept) for _ in range(6)] and set(pop[6 * kept:]) <= {kept}
    assert not (run / "rig.lock").exists()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_stop_evolve_as_ctrl_c_does(tmp_path, sig):
    proc = subprocess.Popen([*RIG, "evolve", *QUICK, "--steps", "300", "--generations", "50", "--out",
                             str(tmp_path / "run")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_generation(tmp_path / "run" / "checkpoint.json", 1)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"stopped by {sig.name}" in lines[0] and "--resume" in lines[0], err
    kept = json.loads((tmp_path / "run" / "checkpoint.json").read_text())["generation"]
    assert kept >= 1 and len(scores(tmp_path / "run" / "fitness.csv")) >= kept
    assert not (tmp_path / "run" / "rig.lock").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc, which only Linux has")
def test_a_ctrl_c_at_the_terminal_stops_a_run_with_a_writer_process_in_one_line_and_the_writer_with_it(tmp_path):
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "evolution"))
    from procs import alive, descendants

    # 10 x 2 x 1000 robot-steps a generation: the writer process's (evolution.writer.PROCESS_MIN_STEPS)
    proc = subprocess.Popen([*RIG, "evolve", "--population", "10", "--trials", "2", "--steps", "1000", "--seed", "3",
                             "--quiet", "--generations", "50", "--out", str(tmp_path / "run")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    wait_for_generation(tmp_path / "run" / "checkpoint.json", 2)
    children = descendants(proc.pid)
    assert children  # the writer process
    os.killpg(proc.pid, signal.SIGINT)  # as the terminal sends it: to the run's whole process group
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted:") and "--resume" in lines[0], err
    kept = json.loads((tmp_path / "run" / "checkpoint.json").read_text())["generation"]
    assert kept >= 2 and all((tmp_path / "run" / "episodes" / f"gen-{g:04d}.mcap").exists() for g in range(kept))
    assert not (tmp_path / "run" / "rig.lock").exists()
    deadline = time.monotonic() + 10
    while any(alive(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(p) for p in children)


def fsync_calls(monkeypatch, fail_at=None):
    real, calls = os.fsync, [0]

    def fsync(fd):
        calls[0] += 1
        if calls[0] == fail_at:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    return calls


def test_a_full_disk_at_any_write_ends_in_one_line_and_loses_nothing(tmp_path, capsys, monkeypatch):
    args = ["evolve", *QUICK, "--generations", "2"]
    calls = fsync_calls(monkeypatch)
    code, _, err = in_process(capsys, *args, "--out", tmp_path / "ref")
    assert code == 0, err
    n = calls[0]
    assert n >= 15, n
    for k in range(1, n + 1):
        run = tmp_path / f"full-{k}"
        fsync_calls(monkeypatch, fail_at=k)
        code, _, err = in_process(capsys, *args, "--out", run)
        lines = err.strip().splitlines()
        assert code == 1 and len(lines) == 1, (k, err)
        assert "No space left on device" in lines[0], (k, err)
        if (run / "rig.log").exists():  # from the moment the run has a log, the line names it
            assert str(run / "rig.log") in lines[0] and "Traceback" in (run / "rig.log").read_text(), (k, err)
        # the disk has room again: the run goes on (or starts again) and ends as an uninterrupted one
        fsync_calls(monkeypatch)
        undone = "the start was undone" in lines[0] or not (run / "checkpoint.json").exists()
        code, _, err = in_process(capsys, *args, *(["--out", run] if undone else ["--resume", run]))
        assert code == 0, (k, err)
        assert scores(run / "fitness.csv") == scores(tmp_path / "ref" / "fitness.csv"), k
        assert not [p for p in run.rglob("*.tmp")], k


def test_a_failed_start_is_undone_so_that_out_may_start_it_again(tmp_path, capsys, monkeypatch):
    from evolution import loop

    def broken(self, executor, progress=None):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(loop.Evolution, "step", broken)
    code, _, err = in_process(capsys, "evolve", *QUICK, "--generations", "2", "--out", tmp_path / "run")
    assert code == 1 and "the start was undone" in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["rig.log"]
    monkeypatch.undo()
    code, _, err = in_process(capsys, "evolve", *QUICK, "--generations", "2", "--out", tmp_path / "run")
    assert code == 0, err


def test_an_unreachable_ray_address_fails_at_once_in_one_line(tmp_path):
    pytest.importorskip("ray", reason="the Ray executor is an optional extra: pip install -e '.[ray]'")
    t = time.monotonic()
    r = rig("evolve", *QUICK, "--generations", "1", "--executor", "ray", "--ray-address", "127.0.0.1:1", "--out",
            tmp_path / "run", timeout=60)
    assert time.monotonic() - t < 30
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "no Ray cluster there" in lines[0], r.stderr
    assert not (tmp_path / "run").exists() or sorted(p.name for p in (tmp_path / "run").iterdir()) == ["rig.log"]


def test_record_under_an_existing_file_is_one_line(tmp_path):
    from evolution.genotype import Genotype, save_genotype
    g = tmp_path / "g.json"
    save_genotype(g, Genotype(network="01" + "0100000110" * 6 + "1000100010", optics="01110100"))
    (tmp_path / "afile").write_text("x")
    r = rig("run", g, "--trials", "1", "--steps", "5", "--record", tmp_path / "afile" / "out.mcap")
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1 and "afile" in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert (tmp_path / "afile").read_text() == "x"


def a_generation_file(path):
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "record"))
    from conftest import make_generation
    from rig.record import GenerationWriter
    with GenerationWriter(path, 0) as w:
        for e in make_generation(0, 2, 1, 20):
            w.write(e)
    return path


def test_replay_serve_on_a_busy_port_is_one_line(tmp_path):
    import socket
    f = a_generation_file(tmp_path / "gen-0000.mcap")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        r = rig("replay", f, "--serve", "--port", s.getsockname()[1], timeout=60)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "is in use" in lines[0], r.stderr


def test_replay_recover_in_a_read_only_directory_is_one_line_and_leaves_no_temporary_file(tmp_path, capsys,
                                                                                          monkeypatch):
    import builtins
    f = a_generation_file(tmp_path / "gen-0000.mcap")
    f.write_bytes(f.read_bytes()[:-40])  # cut: the footer is gone
    real = builtins.open

    def read_only(path, mode="r", *a, **k):  # as a read-only directory (or file system) answers
        if "w" in mode and str(path).startswith(str(tmp_path)):
            raise PermissionError(errno.EROFS, "Read-only file system", str(path))
        return real(path, mode, *a, **k)

    monkeypatch.setattr(builtins, "open", read_only)
    code, _, err = in_process(capsys, "replay", f, "--recover", "--save", tmp_path / "x.rrd")
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and "cannot write the salvaged copy" in lines[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gen-0000.mcap"]


HOLDER = """
import sys, time
from evolution.runlock import RunLock
RunLock(sys.argv[1], "rig evolve --out THERE").acquire()
print("held", flush=True)
time.sleep(60)
"""


@pytest.mark.parametrize("command", [["evolve", "--out"], ["curriculum", "--tasks", "wander", "--out"]])
def test_out_or_curriculum_on_a_directory_being_written_is_refused_naming_the_writer(tmp_path, command):
    (tmp_path / "run").mkdir()
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(tmp_path / "run")], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        r = rig(*command, tmp_path / "run", "--population", "4", "--steps", "5")
    finally:
        holder.kill()
        holder.wait()
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert f"in use by another rig (pid {holder.pid} on " in lines[0] and "rig evolve --out THERE" in lines[0]
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["rig.lock"]  # the holder's, untouched
