import dataclasses
import logging
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from rig.record.episode import RecordError
from rig.record.mcap_io import (
    TOPIC_POSES, TOPIC_SERIES, TOPIC_TRANSFORM, GenerationWriter, best_episode, read_episodes, read_metas,
    read_run_info, salvage,
)

from rig.record import codec

from .conftest import make_generation

ARRAYS = ("time", "poses", "eyes", "touch", "motors", "outputs")


def _same_meta(a, b) -> bool:
    da, db = dataclasses.asdict(a), dataclasses.asdict(b)
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)) for x, y in zip(da.values(), db.values()))


def _write(path: Path, eps, **kw) -> Path:
    with GenerationWriter(path, eps[0].meta.generation, run_info={"seed": 7}, **kw) as w:
        for ep in eps:
            w.write(ep)
    return path


def test_a_generation_file_holds_population_times_trials_episodes_each_with_its_steps(tmp_path, generation):
    path = _write(tmp_path / "gen-0003.mcap", generation)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        series = [m for _, ch, m in reader.iter_messages(topics=[TOPIC_SERIES])]
    assert len(series) == 5 * 2
    assert summary.statistics.chunk_count == 10  # one flushed chunk per episode
    back = list(read_episodes(path))
    assert [e.meta.episode_id for e in back] == [e.meta.episode_id for e in generation]
    assert all(e.steps == 40 and e.poses.shape == (41, 3) for e in back)
    assert read_run_info(path) == {"generation": 3, "format": "toytown.episodes/2", "run_info": {"seed": 7}}


def test_read_episodes_are_bit_for_bit_the_written_ones(tmp_path, generation):
    generation[0].outputs[::3] = np.nan
    blind = make_generation(3, 1, 1, 12, blind=True)[0]
    blind.meta.episode_id = "blind"
    blind.meta.fitness = float("-inf")
    path = _write(tmp_path / "g.mcap", generation + [blind])
    back = list(read_episodes(path))
    for a, b in zip(generation + [blind], back):
        assert _same_meta(a.meta, b.meta)
        for name in ARRAYS:
            x, y = getattr(a, name), getattr(b, name)
            assert x.shape == y.shape and np.ascontiguousarray(x).tobytes() == y.tobytes(), name
    assert back[-1].eyes.shape == (13, 0) and back[-1].meta.fitness == float("-inf")


def test_series_and_poses_decode_with_the_standard_protobuf_decoder(tmp_path, generation):
    path = _write(tmp_path / "g.mcap", generation[:2], transforms=True, poses=True)
    with open(path, "rb") as f:
        msgs = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=[TOPIC_SERIES, TOPIC_POSES, TOPIC_TRANSFORM]))
    ep = generation[0]
    series = next(d for _, ch, _, d in msgs if ch.topic == TOPIC_SERIES)
    assert series.episode_id == ep.meta.episode_id and series.steps == 40 and series.receptors == 2
    assert series.codec == codec.CODEC
    assert codec.decode(series.data)["poses"].tobytes() == ep.poses.tobytes()
    poses = next(d for _, ch, _, d in msgs if ch.topic == TOPIC_POSES)
    assert poses.frame_id == "world" and len(poses.poses) == 41
    p = poses.poses[7]
    assert (p.position.x, p.position.y) == (ep.poses[7, 0], ep.poses[7, 1])
    assert (p.orientation.z, p.orientation.w) == (math.sin(ep.poses[7, 2] / 2), math.cos(ep.poses[7, 2] / 2))
    tf = [(m.log_time, d) for _, ch, m, d in msgs if ch.topic == TOPIC_TRANSFORM]
    assert len(tf) == 2 * 41
    assert tf[5][1].parent_frame_id == "world" and tf[5][1].child_frame_id == "robot"
    assert tf[5][1].translation.x == ep.poses[5, 0]
    assert tf[5][0] == round(ep.time[5] * 1e9)


def test_episodes_do_not_overlap_in_log_time(tmp_path, generation):
    path = _write(tmp_path / "g.mcap", generation, transforms=True)
    assert len(read_metas(path)) == len(generation)
    with open(path, "rb") as f:
        times = [m.log_time for _, ch, m in make_reader(f).iter_messages(topics=[TOPIC_TRANSFORM], log_time_order=False)]
    per_episode = [times[i * 41 : (i + 1) * 41] for i in range(len(generation))]
    for a, b in zip(per_episode, per_episode[1:]):
        assert b[0] > a[-1]


def test_each_write_flushes_its_episode_to_disk(tmp_path, generation):
    path = tmp_path / "g.mcap"
    w = GenerationWriter(path, 3)
    try:
        for i, ep in enumerate(generation[:4]):
            w.write(ep)
            copy = tmp_path / f"copy{i}.mcap"
            shutil.copyfile(path, copy)  # what a crash now would leave
            assert len(list(read_episodes(copy, recover=True))) == i + 1
    finally:
        w.close()
        w.close()


def test_a_file_cut_at_random_bytes_is_salvaged_up_to_the_last_flushed_chunk(tmp_path, generation, caplog):
    path = _write(tmp_path / "g.mcap", generation)
    with open(path, "rb") as f:
        chunk_ends = sorted(c.chunk_start_offset + c.chunk_length for c in make_reader(f).get_summary().chunk_indexes)
    data = path.read_bytes()
    rng = np.random.default_rng(5)
    cuts = list(rng.integers(1, len(data) - 1, 6)) + [chunk_ends[3], chunk_ends[3] - 1]
    for cut in cuts:
        cut_path = tmp_path / f"cut{cut}.mcap"
        cut_path.write_bytes(data[:cut])
        expected = sum(end <= cut for end in chunk_ends)
        with pytest.raises(RecordError, match="truncated"):
            list(read_episodes(cut_path, recover=False))
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            got = list(read_episodes(cut_path))
        assert len(got) == expected and "truncated" in caplog.text
        for a, b in zip(generation, got):
            assert a.poses.tobytes() == b.poses.tobytes()
        out = tmp_path / f"fixed{cut}.mcap"
        assert salvage(cut_path, out) == expected
        fixed = list(read_episodes(out, recover=False))
        assert [e.meta.episode_id for e in fixed] == [e.meta.episode_id for e in generation[:expected]]


def test_salvage_names_its_output_beside_the_input(tmp_path, generation):
    path = _write(tmp_path / "gen-0003.mcap", generation[:3])
    assert salvage(path) == 3
    assert len(list(read_episodes(tmp_path / "gen-0003.recovered.mcap", recover=False))) == 3


def test_reading_one_episode_by_id_and_the_best(tmp_path, generation):
    path = _write(tmp_path / "g.mcap", generation)
    (one,) = read_episodes(path, episode="g0003-i002-t1")
    assert one.meta.individual == 2 and one.meta.trial == 1
    best = best_episode(path)
    assert best.meta.fitness == max(e.meta.fitness for e in generation)
    with pytest.raises(RecordError, match="no episode 'nope'.*holds 10"):
        list(read_episodes(path, episode="nope"))


def test_bad_files_raise_one_clear_error(tmp_path):
    with pytest.raises(RecordError, match="no such episode file"):
        list(read_episodes(tmp_path / "missing.mcap"))
    junk = tmp_path / "junk.mcap"
    junk.write_text("hello, not an mcap file")
    with pytest.raises(RecordError, match="not an MCAP file"):
        list(read_episodes(junk))
    with pytest.raises(RecordError, match="cannot write"):
        GenerationWriter(junk / "sub" / "g.mcap", 0)


def test_images_are_written_with_foxglove_image_schemas(tmp_path, generation):
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 3) as w:
        w.write(generation[0])
        w.write_image("/gantry/camera", 5, np.arange(12, dtype=np.uint8).reshape(3, 4))
        w.write_image("/gantry/panorama", 6, np.zeros((2, 5, 3), np.uint8))
        w.write_image("/gantry/jpeg", 7, b"\xff\xd8 not really a jpeg", format="jpeg")
        w.log("hello", level="Warning")
        with pytest.raises(ValueError, match="uint8"):
            w.write_image("/gantry/camera", 8, np.zeros((2, 2), float))
    with open(path, "rb") as f:
        got = {ch.topic: (s.name, d) for s, ch, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/gantry/camera", "/gantry/panorama", "/gantry/jpeg"])}
    assert got["/gantry/camera"][0] == "foxglove.RawImage" and got["/gantry/camera"][1].encoding == "mono8"
    assert got["/gantry/camera"][1].data == bytes(range(12)) and got["/gantry/camera"][1].step == 4
    assert got["/gantry/panorama"][1].encoding == "rgb8" and got["/gantry/panorama"][1].width == 5
    assert got["/gantry/jpeg"][0] == "foxglove.CompressedImage" and got["/gantry/jpeg"][1].format == "jpeg"


def test_rerun_converts_the_mcap_file_as_it_is(tmp_path, generation):
    path = _write(tmp_path / "g.mcap", generation[:2], transforms=True, poses=True)
    rerun = Path(shutil.which("rerun") or Path(__import__("sys").executable).with_name("rerun"))
    rrd = tmp_path / "g.rrd"
    subprocess.run([str(rerun), "mcap", "convert", str(path), "-o", str(rrd)], check=True, capture_output=True)
    subprocess.run([str(rerun), "rrd", "verify", str(rrd)], check=True, capture_output=True)
    printed = subprocess.run([str(rerun), "rrd", "print", str(rrd)], check=True, capture_output=True, text=True).stdout
    for archetype in ("InstancePoses3D", "TextLog", "Transform3D", "toytown.CompactSeries"):
        assert archetype in printed


def test_poses_in_frame_is_left_out_unless_shown_and_the_episodes_still_read_back(tmp_path, generation):
    path = _write(tmp_path / "g.mcap", generation[:3])
    with open(path, "rb") as f:
        topics = {ch.topic for _, ch, _ in make_reader(f).iter_messages()}
    assert TOPIC_POSES not in topics
    assert [e.poses.tobytes() for e in read_episodes(path)] == [e.poses.tobytes() for e in generation[:3]]


def test_best_episode_is_the_trial_that_set_the_best_individuals_fitness(tmp_path, generation):
    for ep in generation:  # individual 3 is best; its trial 1 scored worst and so set its fitness
        ep.meta.fitness = 5.0 if ep.meta.individual == 3 else 1.0
        ep.meta.trial_score = {0: 7.0, 1: 5.0}[ep.meta.trial] if ep.meta.individual == 3 else 1.0
    path = _write(tmp_path / "g.mcap", generation)
    assert best_episode(path).meta.episode_id == "g0003-i003-t1"


def test_episodes_prepared_beforehand_are_written_as_write_many_writes_them(tmp_path, generation):
    from rig.record.mcap_io import prepare_many

    eps = list(generation)
    eps[1] = eps[1].pack()  # packed and raw ones alike
    eps[2].images = [(float(eps[2].time[0]), np.full((4, 6, 3), 90, np.uint8))]
    show = [eps[0].meta.episode_id]
    prepared = prepare_many(eps, show=show, chunk=3)
    assert len(prepared) == len(eps)
    with GenerationWriter(tmp_path / "prepared.mcap", 3, run_info={"seed": 7}) as w:
        w.write_prepared(prepared)
        w.write(eps[0])  # and the file goes on from where they end
    with GenerationWriter(tmp_path / "both.mcap", 3, run_info={"seed": 7}) as w:
        w.write_many(eps, show=show, chunk=3)
        w.write(eps[0])
    assert (tmp_path / "prepared.mcap").read_bytes() == (tmp_path / "both.mcap").read_bytes()
    with GenerationWriter(tmp_path / "x.mcap", 3) as w:
        w.write(eps[0])
        with pytest.raises(RecordError, match="prepared for another place in a file"):
            w.write_prepared(prepared)  # its log times and references are a new file's
    with GenerationWriter(tmp_path / "y.mcap", 3, transforms=True) as w, pytest.raises(RecordError):
        w.write_prepared(prepared)  # prepared without every episode's transforms
