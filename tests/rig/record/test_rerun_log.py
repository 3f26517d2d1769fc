import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rig.record.geometry import ray_ends, scene_of, touch_positions
from rig.record.rerun_log import LiveStreamer, log_episode, open_recording, replay_blueprint

from .conftest import make_generation


def _rerun(*args: str) -> str:
    here = Path(sys.executable).with_name("rerun")
    exe = str(here) if here.exists() else shutil.which("rerun")
    return subprocess.run([exe, *args], check=True, capture_output=True, text=True).stdout


def _entities(rrd: Path) -> set[str]:
    _rerun("rrd", "verify", str(rrd))
    stats = _rerun("rrd", "stats", str(rrd))
    block = stats.split("Num chunks per entity")[1].split("Num chunks per index")[0]
    return set(re.findall(r"^(/[^:\s]+):", block, flags=re.M))


def test_an_episode_is_logged_onto_rerun_archetypes_with_a_blueprint(tmp_path):
    ep = make_generation(1, 1, 1, 50)[0]
    rrd = tmp_path / "one.rrd"
    rec = open_recording("toytown-test", save=rrd, blueprint=replay_blueprint(scene=ep.meta.scene))
    log_episode(ep, recording=rec)
    rec.flush()
    rec.disconnect()
    got = _entities(rrd)
    for e in ("/room/wall", "/robot/body", "/robot/heading", "/robot/receptors", "/robot/touch", "/trajectory/path",
              "/trajectory/headings", "/signals/eyes/0", "/signals/eyes/1", "/signals/motors/left",
              "/signals/touch/front_bumper", "/signals/outputs/S1", "/fitness", "/viewport"):
        assert e in got, e


def test_live_streamer_logs_each_generations_best_one_after_another(tmp_path):
    rrd = tmp_path / "live.rrd"
    with LiveStreamer(save=rrd) as live:
        for g in range(2):
            live.log_best(make_generation(g, 1, 1, 20)[0], g)
        assert live._step == 2 * (21 + LiveStreamer.GAP_STEPS)
    got = _entities(rrd)
    assert {"/best/robot/body", "/best/signals/eyes/0", "/evolution/best_fitness", "/room/wall"} <= got


def test_open_recording_needs_a_sink():
    with pytest.raises(ValueError, match="needs a sink"):
        open_recording("toytown-test")


def test_receptor_rays_end_on_the_arena_wall_and_touch_sensors_sit_round_the_body():
    ep = make_generation(1, 1, 1, 20)[0]
    scene = scene_of(ep.meta.scene)
    ends = ray_ends(scene, ep.poses, ep.meta.directions, ep.meta.acceptance)
    assert ends.shape == (21, 2, 4, 2)
    assert np.allclose(np.hypot(ends[..., 0], ends[..., 1]), scene.arena.radius)
    # the middle of the left field points left of the heading (counter-clockwise)
    v = ends[0, 0].mean(axis=0) - ep.poses[0, :2]
    rel = np.arctan2(v[1], v[0]) - ep.poses[0, 2]
    assert np.sin(rel) > 0
    t = touch_positions(ep.poses[:1], 0.1)[0]
    assert np.allclose(t[0], ep.poses[0, :2] + 0.1 * np.array([np.cos(ep.poses[0, 2]), np.sin(ep.poses[0, 2])]))
