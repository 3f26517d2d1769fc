"""One MCAP file per generation, every episode in it: writing, reading, salvaging.

Layout of ``episodes/gen-NNNN.mcap`` (channels; every message encoding named):

==================  ======================  ==========  ======================================
topic               schema                  encoding    per episode
==================  ======================  ==========  ======================================
/episode/meta       toytown.EpisodeMeta     json        1: ids, seed, genotype, α, directions,
                    (jsonschema)                        network, scene, fitness, log_start_ns
/episode/series     toytown.EpisodeSeries   protobuf    1: every step's time, pose, eyes, touch,
                                                        motors, outputs (packed float64)
/episode/poses      foxglove.PosesInFrame   protobuf    1: the whole trajectory (frame "world");
                                                        ``poses=False`` leaves it out
/log                foxglove.Log            protobuf    1: a line naming the episode and fitness
/robot/transform    foxglove.FrameTransform protobuf    opt-in: one per step, world → robot
(caller's topic)    foxglove.RawImage /     protobuf    ``write_image``: gantry frames, panoramas
                    foxglove.CompressedImage
==================  ======================  ==========  ======================================

A metadata record ``toytown`` holds the format tag, the generation and the run info.

Log time: each episode's messages sit at its own slot, ``log_start_ns`` (stored in its meta):
the first episode starts at 0 and each next one at the previous one's end plus one second,
rounded up to a whole second, so episodes never overlap in Foxglove's or Rerun's timeline;
per-step transforms are at ``log_start_ns`` + the step's sim time.

Cost: per-step messages would cost ~3 µs each in the Python MCAP writer (48,000 a default
generation), so the per-step arrays travel as one ``EpisodeSeries`` per episode and the
trajectory as one ``PosesInFrame``; per-step ``FrameTransform`` messages are written only when
asked (``transforms=True``, e.g. for a generation's best episode or ``--record-poses``).
A default generation (160 episodes x 300 steps) takes ~37 ms to write and ~4.5 MB
(~25 ms and 3.1 MB without the PosesInFrame); see ``benchmarks/bench_record.py``.
Chunks are LZ4-compressed (zstd adds ~50 % to the write time for ~20 % less space) and each
``write`` ends by flushing its chunk, so a crash loses at most the episode under way;
``read_episodes`` and ``salvage`` read a cut file up to its last whole chunk.
"""

from __future__ import annotations

import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Iterator

import numpy as np
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from rig.record import schemas
from rig.record.bounds import ChunkBoundsError, bounded_chunk
from rig.record.episode import Episode, EpisodeMeta, RecordError

log = logging.getLogger(__name__)

MAGIC = b"\x89MCAP0\r\n"
GAP_NS = 1_000_000_000
TOPIC_META, TOPIC_SERIES, TOPIC_POSES, TOPIC_LOG, TOPIC_TRANSFORM = (
    "/episode/meta", "/episode/series", "/episode/poses", "/log", "/robot/transform")
TOPIC_PANORAMA = "/gantry/panorama"
_COMPRESSION = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "none": CompressionType.NONE}


def _foxglove(name: str):
    import foxglove.messages as fm  # the SDK is heavy; import it only when writing

    return getattr(fm, name)


class GenerationWriter:
    """Writes one generation's episodes to ``path``; use as a context manager."""

    def __init__(self, path: Path, generation: int, *, run_info: dict | None = None,
                 transforms: bool = False, poses: bool = True, compression: str = "lz4") -> None:
        """``transforms``: per-step FrameTransforms for every episode (else per ``write``);
        ``poses``: one PosesInFrame per episode (what Foxglove and Rerun draw; ~30 % of the bytes)."""
        self.path = Path(path)
        self.generation = int(generation)
        self.transforms = transforms
        self.poses = poses
        self.episodes_written = 0
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {', '.join(_COMPRESSION)}, got {compression!r}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file: IO[bytes] | None = open(self.path, "wb")
        except OSError as e:
            raise RecordError(f"{self.path}: cannot write episodes: {e.strerror or e}") from None
        self._w = Writer(self._file, chunk_size=64 << 20, compression=_COMPRESSION[compression])
        self._w.start(profile="", library="toytown rig.record")
        self._w.add_metadata("toytown", {
            "format": schemas.FORMAT, "generation": str(self.generation),
            "run_info": json.dumps(run_info or {}, sort_keys=True, default=str),
        })
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq = 0
        self._cursor = 0
        self._channel(TOPIC_META, schemas.META_SCHEMA_NAME, "jsonschema",
                      json.dumps(schemas.META_JSON_SCHEMA).encode(), "json")
        self._channel(TOPIC_SERIES, schemas.SERIES_SCHEMA_NAME, "protobuf", schemas.SERIES_DESCRIPTOR, "protobuf")
        self._fox_channel(TOPIC_POSES, "PosesInFrame")
        self._fox_channel(TOPIC_LOG, "Log")

    # ----------------------------------------------------------------- channels

    def _channel(self, topic: str, schema_name: str, schema_encoding: str, data: bytes, encoding: str) -> int:
        if topic not in self._channels:
            if schema_name not in self._schemas:
                self._schemas[schema_name] = self._w.register_schema(schema_name, schema_encoding, data)
            self._channels[topic] = self._w.register_channel(topic, encoding, self._schemas[schema_name])
        return self._channels[topic]

    def _fox_channel(self, topic: str, message: str) -> int:
        if topic in self._channels:
            return self._channels[topic]
        s = _foxglove(message).get_schema()
        return self._channel(topic, s.name, s.encoding, bytes(s.data), "protobuf")

    def _add(self, channel: int, t_ns: int, data: bytes) -> None:
        self._seq += 1
        self._w.add_message(channel, t_ns, data, t_ns, self._seq)

    def _check_open(self) -> None:
        if self._file is None:
            raise RecordError(f"{self.path}: writer already closed")

    # ----------------------------------------------------------------- writing

    def write(self, episode: Episode, *, transforms: bool | None = None) -> None:
        """Write one episode and flush its chunk to disk."""
        self._check_open()
        episode.check(str(self.path))
        start = self._cursor
        t = np.asarray(episode.time, dtype=float)
        rel_ns = np.round((t - t[0]) * 1e9).astype(np.int64) if t.size else np.zeros(0, np.int64)
        end = start + (int(rel_ns[-1]) if rel_ns.size else 0)
        self._cursor = int(math.ceil((end + GAP_NS) / 1e9)) * 1_000_000_000
        m = episode.meta
        self._add(self._channels[TOPIC_META], start, schemas.encode_meta(episode, start))
        self._add(self._channels[TOPIC_SERIES], start, schemas.encode_series(episode))
        if self.poses:
            self._add(self._channels[TOPIC_POSES], start, schemas.encode_poses_in_frame(episode.poses, start))
        text = (f"generation {m.generation} individual {m.individual} trial {m.trial} ({m.episode_id}): "
                f"{episode.steps} steps, fitness {m.fitness:.4g}, trial score {m.trial_score:.4g}")
        self._add(self._channels[TOPIC_LOG], start, self._log_bytes(text, start, "Info"))
        for t_img, img in episode.images:  # the gantry's panoramas, as foxglove.RawImage (mono8)
            self.write_image(TOPIC_PANORAMA, start + int(round((t_img - t[0]) * 1e9)), img, frame_id="panorama")
        if self.transforms if transforms is None else transforms:
            ch = self._fox_channel(TOPIC_TRANSFORM, "FrameTransform")
            stamps = start + rel_ns
            for ts, data in zip(stamps, schemas.encode_frame_transforms(episode.poses, stamps)):
                self._add(ch, int(ts), data)
        self._w.flush()
        self.episodes_written += 1

    def _log_bytes(self, text: str, t_ns: int, level: str) -> bytes:
        fm_log, ts, lv = _foxglove("Log"), _foxglove("Timestamp"), _foxglove("LogLevel")
        sec, nsec = divmod(int(t_ns), 1_000_000_000)
        return fm_log(timestamp=ts(sec=sec, nsec=nsec), level=getattr(lv, level), message=text,
                      name="toytown").encode()

    def log(self, text: str, *, level: str = "Info", timestamp_ns: int | None = None) -> None:
        """A ``foxglove.Log`` line on /log (level: Debug, Info, Warning, Error, Fatal)."""
        self._check_open()
        t = self._cursor if timestamp_ns is None else int(timestamp_ns)
        self._add(self._channels[TOPIC_LOG], t, self._log_bytes(text, t, level))

    def write_image(self, topic: str, timestamp_ns: int, frame, *, frame_id: str = "camera",
                    format: str = "jpeg", encoding: str | None = None) -> None:
        """A camera frame or panorama: a uint8 array (H, W) or (H, W, 3) as ``foxglove.RawImage``
        (encoding mono8 / rgb8 unless given, e.g. "bgr8"), or encoded bytes as
        ``foxglove.CompressedImage`` of ``format`` ("jpeg", "png")."""
        self._check_open()
        sec, nsec = divmod(int(timestamp_ns), 1_000_000_000)
        stamp = _foxglove("Timestamp")(sec=sec, nsec=nsec)
        if isinstance(frame, (bytes, bytearray, memoryview)):
            ch = self._fox_channel(topic, "CompressedImage")
            data = _foxglove("CompressedImage")(timestamp=stamp, frame_id=frame_id, data=bytes(frame),
                                                 format=format).encode()
        else:
            a = np.ascontiguousarray(frame)
            if a.dtype != np.uint8 or a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] != 3):
                raise ValueError(f"write_image: need a uint8 (H, W) or (H, W, 3) array, got {a.dtype} {a.shape}")
            enc = encoding or ("mono8" if a.ndim == 2 else "rgb8")
            ch = self._fox_channel(topic, "RawImage")
            data = _foxglove("RawImage")(timestamp=stamp, frame_id=frame_id, width=a.shape[1], height=a.shape[0],
                                         encoding=enc, step=a.strides[0], data=a.tobytes()).encode()
        self._add(ch, int(timestamp_ns), data)

    def close(self) -> None:
        if self._file is None:
            return
        try:
            self._w.finish()
        finally:
            self._file.close()
            self._file = None

    def __enter__(self) -> "GenerationWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---------------------------------------------------------------------------- reading


@dataclass
class ScanResult:
    """What a sequential scan of a file found: complete or not, and why it stopped."""

    complete: bool = False
    error: str = ""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)


def _open(path: Path) -> IO[bytes]:
    if Path(path).exists() and not Path(path).is_file():  # a directory, FIFO or device: never open it
        raise RecordError(f"{path}: not a regular file, so not an episode file")
    try:
        f = open(path, "rb")
    except FileNotFoundError:
        raise RecordError(f"{path}: no such episode file") from None
    except OSError as e:
        raise RecordError(f"{path}: cannot read: {e.strerror or e}") from None
    head = f.read(8)
    if head != MAGIC[: len(head)] or (len(head) == 8 and head != MAGIC):
        f.close()
        raise RecordError(f"{path}: not an MCAP file")
    f.seek(0)
    return f


def _tail_ok(f: IO[bytes]) -> bool:
    f.seek(0, os.SEEK_END)
    size = f.tell()
    if size < 16:
        f.seek(0)
        return False
    f.seek(size - 8)
    ok = f.read(8) == MAGIC
    f.seek(0)
    return ok


def _scan(f: IO[bytes], result: ScanResult) -> Iterator[tuple[str, object]]:
    """Yield ("chunk", [records]) per whole chunk and ("record", r) for records outside chunks,
    stopping quietly (``result.error`` set) at the first record that cannot be read."""
    source = str(getattr(f, "name", "<episode file>"))
    size = os.fstat(f.fileno()).st_size if hasattr(f, "fileno") else 1 << 31
    reader = StreamReader(f, emit_chunks=True, validate_crcs=True, record_size_limit=min(size, 1 << 31))
    try:
        for rec in reader.records:
            if isinstance(rec, Chunk):
                yield "chunk", breakup_chunk(bounded_chunk(rec, source), validate_crc=True)
            elif isinstance(rec, Metadata):
                result.metadata[rec.name] = dict(rec.metadata)
            elif isinstance(rec, Footer):
                result.complete = True
            else:
                yield "record", rec
    except ChunkBoundsError:
        raise  # not damage to read past: a chunk no reader should decompress
    except Exception as e:  # a cut or damaged file stops here: EndOfFile, struct, CRC, lz4 ...
        result.error = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__


class _Decoder:
    """Turns the records of a scan into Episodes."""

    def __init__(self, want: str | None = None, metas_only: bool = False) -> None:
        self.want, self.metas_only = want, metas_only
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metas: dict[str, dict] = {}

    def feed(self, rec) -> Iterator[Episode | EpisodeMeta]:
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            self.channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = self.channels.get(rec.channel_id)
            if ch is None:
                return
            if ch.topic == TOPIC_META:
                d = schemas.decode_meta(rec.data)
                if self.want is None or d["episode_id"] == self.want:
                    if self.metas_only:
                        yield _meta(d)
                    else:
                        self.metas[d["episode_id"]] = d
            elif ch.topic == TOPIC_SERIES and not self.metas_only and self.metas:
                s = schemas.decode_series(rec.data)
                d = self.metas.pop(s["episode_id"], None)
                if d is not None:
                    yield Episode(_meta(d), s["time"], s["poses"], s["eyes"], s["touch"], s["motors"], s["outputs"])


def _meta(d: dict) -> EpisodeMeta:
    return EpisodeMeta(
        episode_id=d["episode_id"], generation=int(d["generation"]), individual=int(d["individual"]),
        trial=int(d["trial"]), seed=int(d.get("seed", 0)), genotype=d.get("genotype", ""),
        acceptance=d["acceptance"], directions=tuple(d.get("directions", ())), network=d.get("network"),
        scene=d.get("scene") or {}, task=d.get("task", "cylinder"), robot_radius=float(d.get("robot_radius", 0.1)),
        fitness=d["fitness"], trial_score=d["trial_score"],
    )


def _iterate(path: Path, recover: bool | None, decoder: _Decoder) -> Iterator:
    path = Path(path)
    with _open(path) as f:
        damaged = not _tail_ok(f)
        if damaged:
            if recover is False:
                raise RecordError(f"{path}: truncated (no MCAP footer); read it with recovery "
                                  f"(rig replay --recover) to salvage the episodes flushed before the cut")
            if recover is None:
                log.warning("%s: truncated (no MCAP footer); reading the episodes flushed before the cut", path)
        result = ScanResult()
        n = 0
        try:
            for kind, item in _scan(f, result):
                for rec in item if kind == "chunk" else (item,):
                    for out in decoder.feed(rec):
                        n += 1
                        yield out
        except ValueError as e:
            raise RecordError(f"{path}: damaged episode message: {e}") from None
        if result.error and not damaged:
            if recover is False:
                raise RecordError(f"{path}: damaged ({result.error}) after {n} episodes")
            log.warning("%s: damaged (%s); kept the %d episodes before the damage", path, result.error, n)
        elif damaged:
            log.warning("%s: recovered %d episodes", path, n)


def read_episodes(path: Path, *, recover: bool | None = None, episode: str | None = None) -> Iterator[Episode]:
    """The episodes of a generation file, in the order written; ``episode`` picks one by id.

    ``recover``: None reads a truncated file up to its last whole chunk with a logged
    warning; True does so silently; False refuses a truncated file with a ``RecordError``.
    """
    found = False
    for ep in _iterate(path, recover, _Decoder(episode)):
        found = True
        yield ep
    if episode is not None and not found:
        ids = [m.episode_id for m in read_metas(path, recover=True)]
        some = ", ".join(ids[:5]) + (" ..." if len(ids) > 5 else "")
        raise RecordError(f"{path}: no episode {episode!r} (it holds {len(ids)}: {some or 'none'})")


def read_metas(path: Path, *, recover: bool | None = None) -> list[EpisodeMeta]:
    """Only the metadata of every episode (cheap: the per-step series are not decoded)."""
    return list(_iterate(path, recover, _Decoder(metas_only=True)))


def read_run_info(path: Path) -> dict:
    """The generation number and run info stored in the file's ``toytown`` metadata record."""
    with _open(Path(path)) as f:
        result = ScanResult()
        for _ in _scan(f, result):
            pass
    md = result.metadata.get("toytown", {})
    return {"generation": int(md.get("generation", -1)), "format": md.get("format", ""),
            "run_info": json.loads(md.get("run_info", "{}"))}


def best_episode(path: Path, *, recover: bool | None = None) -> Episode:
    """The episode with the highest fitness (NaN counts as worst); among the trials of that
    individual, the one whose score set its fitness (the worst trial, as the paper scores)."""
    metas = read_metas(path, recover=recover)
    if not metas:
        raise RecordError(f"{path}: holds no complete episode")

    def key(m: EpisodeMeta) -> tuple[float, float]:
        f = -math.inf if math.isnan(m.fitness) else m.fitness
        gap = abs(m.trial_score - m.fitness) if not math.isnan(m.trial_score - m.fitness) else math.inf
        return f, -gap

    best = max(metas, key=key)
    return next(read_episodes(path, recover=True, episode=best.episode_id))


def salvage(path: Path, out: Path | None = None) -> int:
    """Rewrite every whole chunk of a (cut) file as a complete MCAP; returns episodes kept.

    ``out`` defaults to ``<name>.recovered.mcap`` beside the input.
    """
    path = Path(path)
    out = Path(out) if out is not None else path.with_name(path.stem + ".recovered.mcap")
    tmp = out.with_name(out.name + ".tmp")
    kept, metas = 0, set()
    result = ScanResult()
    _open(path).close()  # the input first: no stray temporary for a file that cannot be read
    try:
        g_file = open(tmp, "wb")
    except OSError as e:
        raise RecordError(f"{out}: cannot write the salvaged copy here ({e.strerror or e})") from None
    with _open(path) as f, g_file as g:
        w = Writer(g, chunk_size=64 << 20, compression=CompressionType.LZ4)
        w.start(profile="", library="toytown rig.record salvage")
        sid: dict[int, int] = {}
        cid: dict[int, int] = {}
        topics: dict[int, str] = {}
        scan = list(_scan(f, result))
        for name, md in result.metadata.items():
            w.add_metadata(name, md)
        for kind, item in scan:
            for rec in item if kind == "chunk" else (item,):
                if isinstance(rec, Schema) and rec.id not in sid:
                    sid[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                elif isinstance(rec, Channel) and rec.id not in cid:
                    cid[rec.id] = w.register_channel(rec.topic, rec.message_encoding, sid.get(rec.schema_id, 0),
                                                     dict(rec.metadata))
                    topics[rec.id] = rec.topic
                elif isinstance(rec, Message) and rec.channel_id in cid:
                    w.add_message(cid[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                    topic = topics[rec.channel_id]
                    if topic == TOPIC_META:
                        metas.add(schemas.decode_meta(rec.data)["episode_id"])
                    elif topic == TOPIC_SERIES:
                        eid = schemas.parse_fields(rec.data).get(1, b"").decode()
                        if eid in metas:
                            kept += 1
                            metas.discard(eid)
            if kind == "chunk":
                w.flush()
        w.finish()
    os.replace(tmp, out)
    if result.error:
        log.info("%s: cut or damaged (%s); salvaged %d episodes into %s", path, result.error, kept, out)
    return kept
