"""The compact episode encoding: what the rig produced comes back bit for bit; old files read."""

import math
from pathlib import Path

import numpy as np
import pytest
import zstandard

from rig.record import codec, pack_episodes
from rig.record.episode import Episode
from rig.record.mcap_io import GenerationWriter, read_episodes, read_metas, read_run_info

from .conftest import make_generation, make_meta

ARRAYS = ("time", "poses", "eyes", "touch", "motors", "outputs")
DATA = Path(__file__).parent / "data"


def _same_bits(a: Episode, b: Episode) -> None:
    for name in ARRAYS:
        x, y = np.ascontiguousarray(getattr(a, name)), np.ascontiguousarray(getattr(b, name))
        assert x.shape == y.shape and x.dtype == y.dtype == np.float64, name
        assert x.tobytes() == y.tobytes(), f"{a.meta.episode_id}: {name} differs"


def _sim_generation(tmp_path, pack: bool):
    import dataclasses

    from evolution.config import Experiment
    from evolution.executors import evaluate_job
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import cylinder

    ev = Evolution(Experiment(population=4, trials=2, steps=40, seed=3), RunDir(tmp_path / f"run{pack}"), cylinder())
    ev.start()
    seeds = ev.rng.integers(0, 2**63 - 1, size=(4, 2), dtype=np.int64)
    return evaluate_job(dataclasses.replace(ev.make_job(seeds), pack=pack))


def test_every_value_the_sim_produced_reads_back_bit_for_bit(tmp_path):
    _, episodes = _sim_generation(tmp_path, pack=False)
    path = tmp_path / "gen-0000.mcap"
    with GenerationWriter(path, 0) as w:
        w.write_many(episodes, show=[episodes[0].meta.episode_id])
    back = list(read_episodes(path, recover=False))
    assert [e.meta.episode_id for e in back] == [e.meta.episode_id for e in episodes]
    for a, b in zip(episodes, back):
        _same_bits(a, b)
        assert b.meta.genotype == a.meta.genotype and b.meta.network == a.meta.network and b.meta.scene == a.meta.scene
    assert read_run_info(path)["format"] == "toytown.episodes/2"


def test_episodes_packed_in_a_worker_are_the_episodes_evaluated_in_process(tmp_path):
    scores, plain = _sim_generation(tmp_path, pack=False)
    scores2, packed = _sim_generation(tmp_path, pack=True)
    assert scores.tobytes() == scores2.tobytes()
    assert all(hasattr(p, "blob") for p in packed)
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 0) as w:
        w.write_many(packed, show=[packed[1].meta.episode_id])
    for a, p, b in zip(plain, packed, read_episodes(path)):
        _same_bits(a, p.unpack())
        _same_bits(a, b)


def _odd_episode(rng, steps: int, k: int) -> Episode:
    """Arrays that fit no level: arbitrary bit patterns (NaNs with payloads, infinities,
    subnormals, -0.0), so every column takes its exact fallback."""
    def arb(*shape):
        return rng.integers(0, 2**64, size=shape, dtype=np.uint64).view(np.float64)

    meta = make_meta(1, 0, 0)
    meta.directions = tuple(0.1 * j for j in range(k))
    touch = rng.choice([0.0, 1.0, -0.0, 0.5], size=(steps + 1, 6))
    eyes = np.round(rng.uniform(0, 1, (steps + 1, k)) * 31) / 31
    eyes[3 % (steps + 1)] = -0.0
    eyes[::7] = arb(len(eyes[::7]), k)
    outputs = arb(steps, 4)
    outputs[::3] = 1.0
    return Episode(meta, np.cumsum(np.full(steps + 1, 0.1)) - 0.1, arb(steps + 1, 3), eyes, touch,
                   arb(steps, 2), outputs)


@pytest.mark.parametrize("steps,k", [(0, 2), (1, 0), (50, 2), (120, 6)])
def test_any_float64_bit_pattern_survives_the_encoding(steps, k):
    rng = np.random.default_rng(steps + k)
    ep = _odd_episode(rng, steps, k)
    d = codec.decode(codec.encode(ep))
    for name in ARRAYS:
        assert d[name].tobytes() == np.ascontiguousarray(getattr(ep, name)).tobytes(), name


def test_quantised_signals_cost_about_a_byte_and_derived_motors_nothing():
    ep = make_generation(2, 1, 1, 300)[0]
    outputs = np.round(ep.outputs)              # outputs all 0 or 1, as a saturated network's
    motors = np.stack([outputs[:, 0] - outputs[:, 1], outputs[:, 2] - outputs[:, 3]], axis=1)
    still = Episode(ep.meta, ep.time, np.zeros_like(ep.poses), ep.eyes, ep.touch, motors, outputs)
    blob = codec.encode(still)                  # a robot that never moves
    assert len(blob) < 8 * 301 + 12 * 8 * 301    # 7 one-byte codes a step; time and poses 8 bytes a value
    size = len(zstandard.compress(blob))         # as the file's zstd chunks store it
    assert size < 3 * 301
    moved = Episode(ep.meta, ep.time, np.zeros_like(ep.poses), ep.eyes, ep.touch, motors + 0.0, outputs)
    moved.motors[5, 0] = 0.25                    # no longer S1 - S2: stored, and so it costs bytes
    assert len(codec.encode(moved)) > len(blob)
    assert codec.decode(codec.encode(moved))["motors"].tobytes() == moved.motors.tobytes()


def _column_kinds(blob: bytes, n: int) -> list[int]:
    """The kind bytes of an encoded episode's time and three pose columns."""
    return [blob[a] for a, _ in _spans(blob, n)]


def _spans(blob: bytes, n: int) -> list[tuple[int, int]]:
    """Where an encoded episode's time and three pose columns lie in it."""
    out, pos = [], 12
    for _ in range(4):
        _, end = codec._read_column(memoryview(blob), pos, n)
        out.append((pos, end))
        pos = end
    return out


def _pose_bytes(blob: bytes, n: int) -> int:
    """Bytes of the three pose columns once zstd-compressed (as the file's chunks store them)."""
    spans = _spans(blob, n)
    return len(zstandard.compress(blob[spans[1][0]:spans[3][1]]))


def _lattice_episode(rng, steps: int) -> Episode:
    from rig.interface import HEADING_QUANTUM, POSITION_QUANTUM
    ep = make_generation(2, 1, 1, steps)[0]
    walk = np.cumsum(rng.normal(0, 60, (steps + 1, 2)), axis=0).round() + 30000   # ~1 mm steps, 0.46 m out
    k = (np.cumsum(rng.normal(0, 40, steps + 1)).round() + 8192) % 16384 - 8192   # wraps at ±π
    poses = np.column_stack([walk * POSITION_QUANTUM, k * HEADING_QUANTUM])
    return Episode(ep.meta, ep.time, poses, ep.eyes, ep.touch, ep.motors, ep.outputs)


def test_poses_on_the_lattice_are_stored_as_whole_quanta_exactly_and_in_a_third_of_the_bytes():
    rng = np.random.default_rng(5)
    ep = _lattice_episode(rng, 300)
    blob = codec.encode(ep)
    assert _column_kinds(blob, 301)[1:] == [codec._GRID] * 3
    d = codec.decode(blob)
    assert d["poses"].tobytes() == ep.poses.tobytes()
    jitter = rng.uniform(0, 2.0 ** -16, ep.poses.shape)                # the same walk as float poses
    off = Episode(ep.meta, ep.time, ep.poses + jitter, ep.eyes, ep.touch, ep.motors, ep.outputs)
    off_blob = codec.encode(off)
    assert _column_kinds(off_blob, 301)[1:] == [codec._DELTA] * 3
    assert codec.decode(off_blob)["poses"].tobytes() == off.poses.tobytes()
    assert 3 * _pose_bytes(blob, 301) < _pose_bytes(off_blob, 301)


def test_a_column_with_one_value_off_the_lattice_or_a_negative_zero_is_stored_exactly_as_floats():
    rng = np.random.default_rng(6)
    for damage in (lambda p: p.__setitem__((17, 0), p[17, 0] + 2.0 ** -40), lambda p: p.__setitem__((0, 1), -0.0),
                   lambda p: p.__setitem__((9, 2), np.nan), lambda p: p.__setitem__((4, 0), 2.0 ** 60)):
        ep = _lattice_episode(rng, 40)
        damage(ep.poses)
        blob = codec.encode(ep)
        kinds = _column_kinds(blob, 41)[1:]
        assert kinds.count(codec._DELTA) == 1 and kinds.count(codec._GRID) == 2
        assert codec.decode(blob)["poses"].tobytes() == ep.poses.tobytes()


def test_compact_1_files_from_before_the_lattice_still_read_bit_for_bit():
    """tests/rig/record/data/compact1-gen-0000.mcap was written by the toytown.compact/1 writer
    (poses as float64 deltas, before grid columns), from a small sim generation."""
    from mcap.reader import make_reader

    path = DATA / "compact1-gen-0000.mcap"
    want = np.load(DATA / "compact1-gen-0000.npz", allow_pickle=False)
    with open(path, "rb") as f:
        names = {bytes(m.data).split(b"toytown.compact/")[1][:1] for _, ch, m in make_reader(f).iter_messages()
                 if ch.topic == "/episode/series"}
    assert names == {b"1"}
    back = list(read_episodes(path, recover=False))
    assert [e.meta.episode_id for e in back] == ["g0000-i000-t0", "g0000-i000-t1", "g0000-i001-t0", "g0000-i001-t1"]
    for e in back:
        for name in ARRAYS:
            assert want[f"{e.meta.episode_id}.{name}"].tobytes() == getattr(e, name).tobytes(), name


def test_a_damaged_blob_is_one_clear_error():
    blob = bytearray(codec.encode(make_generation(2, 1, 1, 20)[0]))
    with pytest.raises(codec.CodecError):
        codec.decode(bytes(blob[: len(blob) // 2]))
    with pytest.raises(codec.CodecError):
        codec.decode(b"not a compact series at all")
    with pytest.raises(codec.CodecError):
        codec.decode(zstandard.compress(bytes(blob))[:-3])


def test_old_format_files_still_read_bit_for_bit():
    """tests/rig/record/data/old-format-gen-0002.mcap was written by the format-1 writer
    (float64 EpisodeSeries, LZ4 chunks, RawImage panoramas), before the compact encoding."""
    path = DATA / "old-format-gen-0002.mcap"
    want = np.load(DATA / "old-format-gen-0002.npz", allow_pickle=False)
    assert read_run_info(path)["format"] == "toytown.episodes/1"
    back = list(read_episodes(path, recover=False))
    assert [e.meta.episode_id for e in back] == ["g0002-i000-t0", "g0002-i000-t1", "g0002-i001-t0", "g0002-i001-t1"]
    for e in back:
        for name in ARRAYS:
            assert want[f"{e.meta.episode_id}.{name}"].tobytes() == getattr(e, name).tobytes(), name
    assert back[1].meta.network == make_meta(2, 0, 1).network and back[2].eyes.shape == (13, 0)
    pano = back[2]
    assert np.array_equal(np.stack([im for _, im in pano.images]), want["g0002-i001-t0.images"])
    assert [t for t, _ in pano.images] == list(want["g0002-i001-t0.image_times"])
    assert [m.fitness for m in read_metas(path)] == [0.0, 1.0, 0.25, 1.25]


def test_panoramas_are_stored_as_png_and_read_back_bit_for_bit(tmp_path):
    from mcap.reader import make_reader

    ep = make_generation(1, 1, 1, 6)[0]
    rng = np.random.default_rng(0)
    ep.images = [(float(ep.time[j]), rng.integers(0, 256, (9, 40), dtype=np.uint8)) for j in range(7)]
    colour = make_generation(1, 2, 1, 3)[1]
    colour.images = [(float(colour.time[1]), rng.integers(0, 256, (5, 8, 3), dtype=np.uint8))]
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 1) as w:
        w.write_many([ep, colour])
    with open(path, "rb") as f:
        kinds = {s.name for s, ch, _ in make_reader(f).iter_messages(topics=["/gantry/panorama"])}
    assert kinds == {"foxglove.CompressedImage"}
    back = list(read_episodes(path))
    for a, b in zip([ep, colour], back):
        assert [t for t, _ in b.images] == [t for t, _ in a.images]
        assert all(x.tobytes() == y.tobytes() and x.shape == y.shape for (_, x), (_, y) in zip(a.images, b.images))


def test_packing_keeps_the_panoramas():
    ep = make_generation(1, 1, 1, 4)[0]
    ep.images = [(0.0, np.zeros((2, 3), np.uint8))]
    p = pack_episodes([ep])[0]
    assert p.unpack().images[0][1].shape == (2, 3) and math.isclose(p.time[-1], ep.time[-1])
