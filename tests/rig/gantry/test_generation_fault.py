"""A fault part-way through a gantry generation keeps every episode finished before it."""

import numpy as np
import pytest

from evolution.config import Experiment
from evolution.executors import LocalExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from rig.commands.mock_gantry import gantry_rig_factory
from rig.interface import RigError
from rig.record import read_episodes
from rig.scene import cylinder
from sim.gantry import drop_bench, new_bench
from sim.gantry.device import Fault


def test_an_alarm_mid_generation_keeps_the_finished_episodes_and_the_last_checkpoint(tmp_path):
    b = new_bench("genfault")
    try:
        rig = gantry_rig_factory("mockgrbl://genfault", "sim://genfault")()
        exp = Experiment(backend="gantry", population=4, trials=1, steps=8, generations=2, seed=3)
        ev = Evolution(exp, RunDir(tmp_path / "run"), cylinder())
        ev.start()
        ex = LocalExecutor(rig)
        before = len(b.device.lines)
        ev.step(ex)
        ev.flush()
        per_generation = len(b.device.lines) - before
        b.device.inject(Fault("alarm", code=1, at_line=len(b.device.lines) + per_generation // 2))
        with pytest.raises(RigError, match="ALARM:1"):
            ev.step(ex)
        ev.close()
        rig.close()
    finally:
        drop_bench("genfault")
    partial = sorted((tmp_path / "run" / "episodes").glob("gen-0001.partial-*.mcap"))
    assert len(partial) == 1
    kept = list(read_episodes(partial[0]))
    assert 1 <= len(kept) < 4 and all(len(e.poses) == 9 for e in kept)
    assert all(np.isfinite(e.meta.trial_score) for e in kept)
    # the checkpoint is still the last whole generation's, and its complete file is there
    import json
    assert json.loads((tmp_path / "run" / "checkpoint.json").read_text())["generation"] == 1
    assert len(list(read_episodes(tmp_path / "run" / "episodes" / "gen-0000.mcap"))) == 4
    assert not list((tmp_path / "run" / "episodes").glob("gen-0000.partial-*"))
