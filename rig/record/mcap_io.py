"""One MCAP file per generation, every episode in it: writing, reading, salvaging.

Layout of ``episodes/gen-NNNN.mcap`` (channels; every message encoding named):

==================  ========================  ==========  ====================================
topic               schema                    encoding    per episode
==================  ========================  ==========  ====================================
/episode/meta       toytown.EpisodeMeta       json        1: ids, seed, genotype, α, directions,
                    (jsonschema)                          network, scene, fitness, log_start_ns
/episode/series     toytown.CompactSeries     protobuf    1: every step's time, pose, eyes,
                                                          touch, motors, outputs, lossless
                                                          (``rig.record.codec``; format 1
                                                          files: toytown.EpisodeSeries)
/log                foxglove.Log              protobuf    1: a line naming the episode and fitness
/scene              foxglove.SceneUpdate      protobuf    once a file: the room, its objects and
                                                          the robot's body (frame "robot")
/robot/transform    foxglove.FrameTransform   protobuf    shown episodes: one per step, world →
                                                          robot, at log_start_ns + the step's time
/episode/poses      foxglove.PosesInFrame     protobuf    shown episodes: the whole trajectory
/gantry/panorama    foxglove.CompressedImage  protobuf    gantry: every observation's panorama (PNG)
==================  ========================  ==========  ====================================

A metadata record ``toytown`` holds the format tag, the generation and the run info.

*Shown* episodes are the ones a viewer plays (``write(..., show=True)``; the evolution loop
shows the generation's best individual's trials): the compact series is the ground truth for
every episode, and the per-step Foxglove messages (about 100 bytes a step before compression)
would multiply a file's size if every episode had them.

Log time: each episode's messages sit at its own slot, ``log_start_ns`` (stored in its meta):
the first episode starts at 0 and each next one at the previous one's end plus one second,
rounded up to a whole second, so episodes never overlap in Foxglove's or Rerun's timeline.

Chunks are zstd-compressed (format 1 files: LZ4); each ``write`` ends by flushing its chunk,
so a crash loses at most the episode under way (``write_many``: the chunk of 16 under way);
``read_episodes`` and ``salvage`` read a cut file up to its last whole chunk. ``write_many`` encodes a batch of episodes in a
few numpy calls; a ``PackedEpisode`` (encoded where it was evaluated, e.g. in a worker
process) is written as it is.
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

from rig.record import codec, schemas
from rig.record.episode import Episode, EpisodeMeta, PackedEpisode, RecordError

log = logging.getLogger(__name__)

MAGIC = b"\x89MCAP0\r\n"
GAP_NS = 1_000_000_000
TOPIC_META, TOPIC_SERIES, TOPIC_POSES, TOPIC_LOG, TOPIC_TRANSFORM = (
    "/episode/meta", "/episode/series", "/episode/poses", "/log", "/robot/transform")
TOPIC_PANORAMA, TOPIC_SCENE = "/gantry/panorama", "/scene"
_COMPRESSION = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "none": CompressionType.NONE}


def _foxglove(name: str):
    import foxglove.messages as fm  # the SDK is heavy; import it only when writing

    return getattr(fm, name)


class GenerationWriter:
    """Writes one generation's episodes to ``path``; use as a context manager."""

    def __init__(self, path: Path, generation: int, *, run_info: dict | None = None,
                 transforms: bool = False, poses: bool = False, compression: str = "zstd") -> None:
        """``transforms`` / ``poses``: per-step FrameTransforms / one PosesInFrame for every
        episode, not only the shown ones (each ~20 compressed bytes a step)."""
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
        self._channel(TOPIC_SERIES, schemas.COMPACT_SCHEMA_NAME, "protobuf", schemas.COMPACT_DESCRIPTOR, "protobuf")
        self._fox_channel(TOPIC_LOG, "Log")
        self._scene_key: tuple | None = None
        self._shared: dict[str, tuple[str, object]] = {}   # key -> (episode id holding it, the value)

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

    def write(self, episode: Episode | PackedEpisode, *, show: bool = False, transforms: bool | None = None,
              poses: bool | None = None) -> None:
        """Write one episode and flush its chunk to disk; ``show``: with its per-step
        FrameTransforms and its PosesInFrame, for Foxglove's 3D panel and Rerun."""
        self._check_open()
        packed = episode if isinstance(episode, PackedEpisode) else None
        if packed is None:
            episode.check(str(self.path))
        self._write(episode, packed.blob if packed else codec.encode(episode), show, transforms, poses)

    def write_many(self, episodes, *, show=(), chunk: int = 16) -> None:
        """Write episodes in order, ``chunk`` to a flushed chunk (fewer, better-compressed
        chunks than one an episode: a crash loses at most the chunk under way, and the loop
        rewrites a cut generation whole on resume); those whose id is in ``show`` with their
        per-step Foxglove messages. Unpacked ones are encoded together."""
        self._check_open()
        raw = [e for e in episodes if not isinstance(e, PackedEpisode)]
        for e in raw:
            e.check(str(self.path))
        blobs = iter(codec.encode_many(raw))
        show = set(show)
        episodes = list(episodes)
        for i, e in enumerate(episodes):
            blob = e.blob if isinstance(e, PackedEpisode) else next(blobs)
            self._write(e, blob, e.meta.episode_id in show, None, None,
                        flush=(i + 1) % max(1, chunk) == 0 or i + 1 == len(episodes))

    def _write(self, episode, blob: bytes, show: bool, transforms: bool | None, poses: bool | None,
               flush: bool = True) -> None:
        m = episode.meta
        times = episode.time
        t0 = float(times[0]) if len(times) else 0.0
        rel_ns = np.round((np.asarray(times, dtype=float) - t0) * 1e9).astype(np.int64)
        start = self._cursor
        end = start + (int(rel_ns[-1]) if rel_ns.size else 0)
        self._cursor = int(math.ceil((end + GAP_NS) / 1e9)) * 1_000_000_000
        key = (m.scene, float(m.robot_radius))
        if key != self._scene_key:  # the room (again only if it changed): Foxglove's 3D panel
            from rig.record.foxglove_scene import scene_update

            self._scene_key = key
            self._add(self._fox_channel(TOPIC_SCENE, "SceneUpdate"), start,
                      scene_update(m.scene, m.robot_radius, start))
        self._add(self._channels[TOPIC_META], start, schemas.encode_meta(episode, start, self._refs(m)))
        self._add(self._channels[TOPIC_SERIES], start,
                  schemas.encode_compact_series(m.episode_id, episode.steps, episode.receptors, blob))
        text = (f"generation {m.generation} individual {m.individual} trial {m.trial} ({m.episode_id}): "
                f"{episode.steps} steps, fitness {m.fitness:.4g}, trial score {m.trial_score:.4g}")
        self._add(self._channels[TOPIC_LOG], start, self._log_bytes(text, start, "Info"))
        for t_img, img in episode.images:  # the gantry's panoramas, lossless PNG
            self.write_image(TOPIC_PANORAMA, start + int(round((t_img - t0) * 1e9)), _png(img), frame_id="panorama",
                             format="png")
        want_poses = show or (self.poses if poses is None else poses)
        want_tf = show or (self.transforms if transforms is None else transforms)
        if want_poses or want_tf:
            xyh = episode.unpack().poses if isinstance(episode, PackedEpisode) else episode.poses
            if want_poses:
                self._add(self._fox_channel(TOPIC_POSES, "PosesInFrame"), start,
                          schemas.encode_poses_in_frame(xyh, start))
            if want_tf:
                ch = self._fox_channel(TOPIC_TRANSFORM, "FrameTransform")
                stamps = start + rel_ns
                for ts, data in zip(stamps, schemas.encode_frame_transforms(xyh, stamps)):
                    self._add(ch, int(ts), data)
        if flush:
            self._w.flush()
        self.episodes_written += 1

    def _refs(self, m: EpisodeMeta) -> dict[str, str]:
        """The shared meta fields an earlier episode of this file already holds."""
        refs = {}
        for key in schemas.SHARED_KEYS:
            value = getattr(m, key)
            held = self._shared.get(key)
            if held is not None and held[1] == value:
                refs[key] = held[0]
            else:  # the value itself: a meta is not changed once written (the loop sets fitness before)
                self._shared[key] = (m.episode_id, value)
        return refs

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


def _png(img) -> bytes:
    import cv2

    a = np.ascontiguousarray(np.clip(img, 0, 255).astype(np.uint8))
    ok, buf = cv2.imencode(".png", a if a.ndim == 2 else a[:, :, ::-1], [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise RecordError(f"cannot encode a {a.shape} panorama as PNG")
    return buf.tobytes()


# ---------------------------------------------------------------------------- reading


@dataclass
class ScanResult:
    """What a sequential scan of a file found: complete or not, and why it stopped."""

    complete: bool = False
    error: str = ""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)


def _open(path: Path) -> IO[bytes]:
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
    reader = StreamReader(f, emit_chunks=True, validate_crcs=True, record_size_limit=1 << 31)
    try:
        for rec in reader.records:
            if isinstance(rec, Chunk):
                yield "chunk", breakup_chunk(rec, validate_crc=True)
            elif isinstance(rec, Metadata):
                result.metadata[rec.name] = dict(rec.metadata)
            elif isinstance(rec, Footer):
                result.complete = True
            else:
                yield "record", rec
    except Exception as e:  # a cut or damaged file stops here: EndOfFile, struct, CRC, lz4 ...
        result.error = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__


class _Decoder:
    """Turns the records of a scan into Episodes (format 1 and 2 series, and panoramas)."""

    def __init__(self, want: str | None = None, metas_only: bool = False, images: bool = True) -> None:
        self.want, self.metas_only, self.images = want, metas_only, images
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metas: dict[str, dict] = {}
        self.shared: dict[str, tuple[str, object]] = {}
        self.pending: tuple[Episode, int, np.ndarray] | None = None   # the last episode, its start, rel ns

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
                yield from self.finish()
                d = self._resolve(schemas.decode_meta(rec.data))
                if self.want is None or d["episode_id"] == self.want:
                    if self.metas_only:
                        yield _meta(d)
                    else:
                        self.metas[d["episode_id"]] = d
            elif ch.topic == TOPIC_SERIES and not self.metas_only and self.metas:
                schema = self.schemas.get(ch.schema_id)
                if schema is not None and schema.name == schemas.COMPACT_SCHEMA_NAME:
                    s = schemas.decode_compact_series(rec.data)
                else:
                    s = schemas.decode_series(rec.data)
                d = self.metas.pop(s["episode_id"], None)
                if d is not None:
                    ep = Episode(_meta(d), s["time"], s["poses"], s["eyes"], s["touch"], s["motors"], s["outputs"])
                    t = ep.time
                    rel = np.round((t - t[0]) * 1e9).astype(np.int64) if t.size else np.zeros(0, np.int64)
                    self.pending = (ep, int(d.get("log_start_ns", rec.log_time)), rel)
            elif ch.topic == TOPIC_PANORAMA and self.images and self.pending is not None:
                self._image(ch, rec)

    def _resolve(self, d: dict) -> dict:
        """Fill in the fields this meta shares with an earlier episode (format 2)."""
        for key in schemas.SHARED_KEYS:
            ref = d.pop(key + "_ref", None)
            if ref is None:
                self.shared[key] = (d["episode_id"], d.get(key))
                continue
            held = self.shared.get(key)
            if held is None or held[0] != ref:
                raise ValueError(f"episode {d['episode_id']}: its {key} refers to episode {ref}, not read before it")
            d[key] = held[1]
        return d

    def _image(self, ch: Channel, rec: Message) -> None:
        ep, start, rel = self.pending
        schema = self.schemas.get(ch.schema_id)
        img = _decode_image(schema.name if schema else "", rec.data)
        if img is None:
            return
        i = int(np.searchsorted(rel, rec.log_time - start))
        exact = i < rel.size and rel[i] == rec.log_time - start
        ep.images.append((float(ep.time[i]) if exact else float(ep.time[0]) + (rec.log_time - start) / 1e9, img))

    def finish(self) -> Iterator[Episode]:
        if self.pending is not None:
            ep, self.pending = self.pending[0], None
            yield ep


def _decode_image(schema_name: str, data: bytes) -> np.ndarray | None:
    """A panorama as the uint8 array the rig saw: from a PNG CompressedImage or a RawImage."""
    f = schemas.parse_fields(data)
    if schema_name == "foxglove.CompressedImage":
        import cv2

        a = cv2.imdecode(np.frombuffer(f.get(2, b""), np.uint8), cv2.IMREAD_UNCHANGED)
        if a is None:
            raise ValueError("undecodable panorama image")
        return a if a.ndim == 2 else np.ascontiguousarray(a[:, :, ::-1])
    if schema_name == "foxglove.RawImage":  # format 1: timestamp 1, frame_id 7, width 2, height 3, encoding 4, step 5, data 6
        w, h, enc, step = int(f.get(2, 0)), int(f.get(3, 0)), f.get(4, b"").decode(), int(f.get(5, 0))
        ch = 3 if enc in ("rgb8", "bgr8") else 1
        raw = np.frombuffer(f.get(6, b""), np.uint8)
        if raw.size < h * step or step < w * ch:
            raise ValueError("truncated panorama image")
        a = raw[: h * step].reshape(h, step)[:, : w * ch]
        a = a.reshape(h, w, ch) if ch == 3 else a.reshape(h, w)
        return np.ascontiguousarray(a[:, :, ::-1] if enc == "bgr8" else a)
    return None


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
                if kind == "chunk":  # an episode's messages end with its chunk
                    for out in decoder.finish():
                        n += 1
                        yield out
            for out in decoder.finish():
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
    with _open(path) as f, open(tmp, "wb") as g:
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
