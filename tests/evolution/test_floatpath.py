"""A checkpoint keeps the floating-point path it was written on, and a resume on another path
says so in one warning (evolution.floatpath)."""

import json
import logging
import os
import subprocess
import sys

from evolution import floatpath, loop
from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.scene import cylinder

SMALL = Experiment(fitness="e1", population=4, generations=2, trials=1, steps=10, seed=3, initial_genes=24)


def _started(root):
    ev = Evolution(SMALL, RunDir(root), cylinder())
    ev.start()
    ev.step(LocalExecutor())
    ev.close()
    return ev.run


def test_a_checkpoint_keeps_this_processs_path(tmp_path):
    run = _started(tmp_path / "run")
    stored = json.loads(run.checkpoint.read_text())["float_path"]
    assert stored == floatpath.float_path()
    assert set(stored) == {"numpy", "numpy_simd", "numba", "machine"}


def test_numpys_simd_targets_follow_the_disabling_variable():
    """With every target above the baseline turned off, numpy dispatches to none of them: the
    path named is the one the loops take (a real numpy, in a fresh process)."""
    here = floatpath.numpy_simd()
    assert here is not None and here, "this numpy names no dispatch target above its baseline"
    code = "from evolution.floatpath import numpy_simd; print(','.join(numpy_simd()))"
    env = dict(os.environ, **{floatpath.DISABLE_ENV: " ".join(here)})
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_a_resume_on_another_path_warns_once_and_on_the_same_path_not_at_all(tmp_path, monkeypatch, caplog):
    run = _started(tmp_path / "run")
    with caplog.at_level(logging.WARNING, logger="evolution.loop"):
        Evolution.resume(RunDir(run.root), cylinder()).close()
    assert "floating-point path" not in caplog.text
    other = floatpath.float_path() | {"numpy_simd": ["X86_V3"]}
    monkeypatch.setattr(loop, "float_path", lambda: other)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="evolution.loop"):
        ev = Evolution.resume(RunDir(run.root), cylinder())
        ev.step(LocalExecutor())   # the run goes on
        ev.close()
    warned = [r for r in caplog.records if "floating-point path" in r.getMessage()]
    assert len(warned) == 1
    assert f"numpy_simd {floatpath.float_path()['numpy_simd']!r} -> ['X86_V3']" in warned[0].getMessage()
    assert json.loads(run.checkpoint.read_text())["float_path"] == other   # the new checkpoint: the path it ran on


def test_a_checkpoint_from_before_paths_were_kept_is_not_compared(tmp_path, caplog):
    run = _started(tmp_path / "run")
    state = json.loads(run.checkpoint.read_text())
    del state["float_path"]
    run.checkpoint.write_text(json.dumps(state))
    with caplog.at_level(logging.WARNING, logger="evolution.loop"):
        Evolution.resume(RunDir(run.root), cylinder()).close()
    assert "floating-point path" not in caplog.text
    assert floatpath.differences(None, floatpath.float_path()) == []
