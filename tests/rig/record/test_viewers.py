"""What Foxglove and Rerun get from an episode file: per-step poses, the room, panoramas,
one recording per episode; and the retention policy of long runs."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from rig.cli import cli
from rig.record.mcap_io import TOPIC_SCENE, TOPIC_TRANSFORM, GenerationWriter, read_episodes, read_run_info

from .conftest import make_generation


def _rerun(*args: str) -> str:
    exe = Path(sys.executable).with_name("rerun")
    exe = str(exe) if exe.exists() else shutil.which("rerun")
    return subprocess.run([exe, *args], check=True, capture_output=True, text=True).stdout


def test_a_shown_episode_has_timestamped_per_step_poses_and_the_file_a_scene_update_with_the_room(tmp_path):
    eps = make_generation(1, 3, 1, 30)
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 1) as w:
        w.write_many(eps, show=[eps[1].meta.episode_id])
    with open(path, "rb") as f:
        metas = {json.loads(m.data)["episode_id"]: json.loads(m.data)
                 for _, ch, m in make_reader(f).iter_messages(topics=["/episode/meta"])}
    with open(path, "rb") as f:
        msgs = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=[TOPIC_TRANSFORM, TOPIC_SCENE]))
    start = metas[eps[1].meta.episode_id]["log_start_ns"]
    tf = [(m.log_time, d) for _, ch, m, d in msgs if ch.topic == TOPIC_TRANSFORM]
    assert len(tf) == 31                              # one per observation, of the shown episode only
    for i, (t, d) in enumerate(tf):
        assert t == start + round((eps[1].time[i] - eps[1].time[0]) * 1e9)   # log time = episode time
        assert (d.translation.x, d.translation.y) == (eps[1].poses[i, 0], eps[1].poses[i, 1])
        assert d.parent_frame_id == "world" and d.child_frame_id == "robot"
    scenes = [(s.name, d) for s, ch, _, d in msgs if ch.topic == TOPIC_SCENE]
    assert len(scenes) == 1 and scenes[0][0] == "foxglove.SceneUpdate"
    entities = {e.id: e for e in scenes[0][1].entities}
    room, robot = entities["room"], entities["robot"]
    wall = room.lines[0].points
    assert room.frame_id == "world" and max(np.hypot(p.x, p.y) for p in wall) == np.float64(1.0)  # the 1 m cylinder
    assert robot.frame_id == "robot" and robot.frame_locked and robot.cylinders[0].size.x == 2 * eps[1].meta.robot_radius


def test_the_foxglove_layout_names_the_topics_the_files_hold():
    layout = json.loads((Path(__file__).parents[3] / "docs" / "foxglove-layout.json").read_text())
    text = json.dumps(layout)
    for topic in ("/robot/transform", "/scene", "/episode/poses", "/log", "/gantry/panorama"):
        assert topic in text, topic


def test_rerun_mcap_convert_turns_the_per_step_transforms_into_transform3d(tmp_path):
    eps = make_generation(1, 2, 1, 20)
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 1) as w:
        w.write_many(eps, show=[eps[0].meta.episode_id])
    rrd = tmp_path / "g.rrd"
    _rerun("mcap", "convert", str(path), "-o", str(rrd))
    stats = _rerun("rrd", "stats", str(rrd))
    assert "/robot/transform" in stats and "Transform3D:translation" in stats and "InstancePoses3D" in stats


def test_a_gantry_episode_replayed_to_rrd_holds_its_panoramas(tmp_path):
    ep = make_generation(2, 1, 1, 8)[0]
    ep.images = [(float(ep.time[j]), np.full((6, 24), 10 * j, np.uint8)) for j in range(9)]
    path = tmp_path / "gen-0002.mcap"
    with GenerationWriter(path, 2) as w:
        w.write(ep, show=True)
    rrd = tmp_path / "pano.rrd"
    res = CliRunner().invoke(cli, ["replay", str(path), "--save", str(rrd)])
    assert res.exit_code == 0, res.output
    stats = _rerun("rrd", "stats", str(rrd))
    assert "/camera/panorama" in stats and "Image:buffer" in stats


def test_replaying_a_generation_gives_one_recording_per_episode_fittest_first(tmp_path):
    eps = make_generation(2, 3, 1, 10)
    for i, e in enumerate(eps):
        e.meta.fitness = float(i)
    path = tmp_path / "gen-0002.mcap"
    with GenerationWriter(path, 2) as w:
        w.write_many(eps)
    rrd = tmp_path / "all.rrd"
    res = CliRunner().invoke(cli, ["replay", str(path), "--save", str(rrd)])
    assert res.exit_code == 0, res.output
    assert "3 episodes, each its own recording" in res.output
    printed = _rerun("rrd", "print", str(rrd))
    ids = [f"gen-0002/{e.meta.episode_id}" for e in eps]
    assert all(i in printed for i in ids)
    assert printed.count("StoreInfo") >= 3


def _run(tmp_path, name: str, **kw):
    from evolution.config import Experiment
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import cylinder

    ev = Evolution(Experiment(population=4, trials=2, steps=15, generations=7, seed=5, **kw), RunDir(tmp_path / name),
                   cylinder())
    ev.start()
    ev.run_all(LocalExecutor())
    return tmp_path / name


def test_retention_recent_thins_only_old_generations_whose_best_did_not_improve_and_logs_it(tmp_path):
    whole = _run(tmp_path, "all")
    thin = _run(tmp_path, "recent", retain="recent", retain_generations=2)
    assert 'retain = "recent"' in (thin / "config.toml").read_text()
    assert not (whole / "episodes" / "retention.csv").exists()
    rows = (thin / "episodes" / "retention.csv").read_text().splitlines()[1:]
    thinned = {int(r.split(",")[0]) for r in rows}
    for g in range(7):
        a, b = whole / "episodes" / f"gen-{g:04d}.mcap", thin / "episodes" / f"gen-{g:04d}.mcap"
        info = read_run_info(a)["run_info"]
        full = list(read_episodes(a))
        kept = list(read_episodes(b))
        assert len(full) == 8
        if g >= 5 or info["improved"]:              # the last 2 generations, and every improvement: whole
            assert g not in thinned and len(kept) == 8
        else:                                       # the rest: the best individual's trials, bit for bit
            assert g in thinned
            best = info["best_individual"]
            want = [e for e in full if e.meta.individual == best]
            assert [e.meta.episode_id for e in kept] == [e.meta.episode_id for e in want]
            assert all(x.poses.tobytes() == y.poses.tobytes() and x.eyes.tobytes() == y.eyes.tobytes()
                       for x, y in zip(want, kept))
            assert "kept individual" in read_run_info(b)["run_info"]["thinned"]
    assert thinned, "this seed gives generations that did not improve: the policy had work to do"
