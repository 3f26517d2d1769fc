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
so a crash loses at most the episode under way (``write_many``: the chunk under way, ``CHUNK_EPISODES``);
``read_episodes`` and ``salvage`` read a cut file up to its last whole chunk. ``write_many`` encodes a batch of episodes in a
few numpy calls; a ``PackedEpisode`` (encoded where it was evaluated, e.g. in a worker
process) is written as it is. ``prepare_many`` does all of ``write_many``'s work but the
file's — the encoding, the metadata JSON, every message's bytes — before the file is opened,
and ``write_prepared`` writes the result, the same bytes (the evolution loop's writer
process prepares a generation while its champions are re-evaluated).
"""

from __future__ import annotations

import json
import logging
import math
import os
from pathlib import Path
from typing import IO

import numpy as np
from mcap.records import Channel, Message, Schema
from mcap.writer import CompressionType, Writer

from rig import safeio
from rig.record import codec, schemas
from rig.record.episode import Episode, EpisodeMeta, PackedEpisode, RecordError
from rig.record.mcap_read import (  # noqa: F401  (re-exported: the reading half of this module's file format)
    GAP_NS, MAGIC, TOPIC_LOG, TOPIC_META, TOPIC_PANORAMA, TOPIC_POSES, TOPIC_SCENE, TOPIC_SERIES, TOPIC_TRANSFORM,
    ScanResult, _open, _scan, best_episode, read_episodes, read_metas, read_run_info,
)

log = logging.getLogger(__name__)

_COMPRESSION = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "none": CompressionType.NONE}
CHUNK_EPISODES = 256
"""Episodes to a flushed chunk: a default generation's 160 in one (one zstd stream compresses
them about 4 % smaller than chunks of 16). A crash loses at most the chunk under way, and the
loop rewrites a cut generation whole on resume, so nothing kept is lost with a bigger chunk."""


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
        self._messages = _Messages(transforms, poses)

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
        blob = packed.blob if packed else codec.encode(episode)
        self._write(self._messages.episode(episode, blob, show, transforms, poses))

    def write_many(self, episodes, *, show=(), chunk: int = CHUNK_EPISODES) -> None:
        """Write episodes in order, ``chunk`` to a flushed chunk (fewer, better-compressed
        chunks than one an episode: a crash loses at most the chunk under way, and the loop
        rewrites a cut generation whole on resume); those whose id is in ``show`` with their
        per-step Foxglove messages. Unpacked ones are encoded together."""
        self._check_open()
        self._write_all(self._messages.prepare(episodes, show, chunk, str(self.path)))

    def write_prepared(self, prepared: PreparedEpisodes) -> None:
        """Write what ``prepare_many`` built: the bytes ``write_many`` of those episodes
        would write, their encoding done beforehand. They are placed as a new file's first
        episodes (log times, references): a writer that has written any, or writes every
        episode's transforms or poses, refuses them (``RecordError``)."""
        self._check_open()
        if prepared.start != self._messages.state():
            raise RecordError(f"{self.path}: episodes prepared for another place in a file (prepare them for this one)")
        self._write_all(prepared)
        self._messages.restore(prepared.end)

    def _write_all(self, prepared: PreparedEpisodes) -> None:
        for messages, flush in zip(prepared.messages, prepared.flush):
            self._write(messages, flush)

    def _write(self, messages: list, flush: bool = True) -> None:
        """One episode's messages (topic, Foxglove schema or None, log time, bytes), a
        channel registered where its first message goes; ``flush``: end the chunk."""
        for topic, kind, t_ns, data in messages:
            self._add(self._channels[topic] if kind is None else self._fox_channel(topic, kind), t_ns, data)
        if flush:
            self._w.flush()
        self.episodes_written += 1

    def log(self, text: str, *, level: str = "Info", timestamp_ns: int | None = None) -> None:
        """A ``foxglove.Log`` line on /log (level: Debug, Info, Warning, Error, Fatal)."""
        self._check_open()
        t = self._messages.cursor if timestamp_ns is None else int(timestamp_ns)
        self._add(self._channels[TOPIC_LOG], t, _log_bytes(text, t, level))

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
            data = _compressed_image(timestamp_ns, frame, frame_id, format)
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
            self._file.flush()
            os.fsync(self._file.fileno())  # a finished episode file survives a power cut,
        finally:
            self._file.close()
            self._file = None
        safeio.fsync_dir(self.path.parent)  # and so does its name

    def __enter__(self) -> "GenerationWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PreparedEpisodes:
    """Episodes made into the messages of a file (``prepare_many``), to be written by
    ``GenerationWriter.write_prepared``: every message's bytes, log time and topic."""

    def __init__(self, messages: list, flush: list, start: tuple, end: tuple) -> None:
        self.messages = messages    # per episode: [(topic, Foxglove schema or None, log time ns, bytes)]
        self.flush = flush          # per episode: its chunk ends after it
        self.start, self.end = start, end   # the file's placement state before and after them

    def __len__(self) -> int:
        return len(self.messages)


def prepare_many(episodes, *, show=(), chunk: int = CHUNK_EPISODES, transforms: bool = False,
                 poses: bool = False) -> PreparedEpisodes:
    """Everything ``GenerationWriter.write_many`` computes for a new file — the compact
    encoding, the metadata JSON, the Foxglove messages — without the file: the CPU work of
    writing, done before the file can be opened (the evolution loop's writer process does
    it while the generation's champions are re-evaluated). ``transforms`` / ``poses`` as
    the writer's."""
    return _Messages(transforms, poses).prepare(episodes, show, chunk, "episode")


class _Messages:
    """Turns episodes into a file's messages: each episode at its slot of log time (the
    cursor), the room again only when it changes, shared meta fields referenced."""

    def __init__(self, transforms: bool, poses: bool) -> None:
        self.transforms, self.poses = transforms, poses
        self.cursor = 0
        self.scene_key: tuple | None = None
        self.shared: dict[str, tuple[str, object]] = {}   # key -> (episode id holding it, the value)

    def state(self) -> tuple:
        return (self.transforms, self.poses, self.cursor, self.scene_key, tuple(sorted(self.shared.items())))

    def restore(self, state: tuple) -> None:
        self.transforms, self.poses, self.cursor, self.scene_key, shared = state
        self.shared = dict(shared)

    def prepare(self, episodes, show, chunk: int, where: str) -> PreparedEpisodes:
        start = self.state()
        raw = [e for e in episodes if not isinstance(e, PackedEpisode)]
        for e in raw:
            e.check(where)
        blobs = iter(codec.encode_many(raw))
        show = set(show)
        episodes = list(episodes)
        messages = [self.episode(e, e.blob if isinstance(e, PackedEpisode) else next(blobs), e.meta.episode_id in show,
                                 None, None) for e in episodes]
        flush = [(i + 1) % max(1, chunk) == 0 or i + 1 == len(episodes) for i in range(len(episodes))]
        return PreparedEpisodes(messages, flush, start, self.state())

    def episode(self, episode, blob: bytes, show: bool, transforms: bool | None, poses: bool | None) -> list:
        """One episode's messages, in the order they go into the file."""
        m = episode.meta
        times = episode.time
        t0 = float(times[0]) if len(times) else 0.0
        rel_ns = np.round((np.asarray(times, dtype=float) - t0) * 1e9).astype(np.int64)
        start = self.cursor
        end = start + (int(rel_ns[-1]) if rel_ns.size else 0)
        self.cursor = int(math.ceil((end + GAP_NS) / 1e9)) * 1_000_000_000
        out = []
        key = (m.scene, float(m.robot_radius))
        if key != self.scene_key:  # the room (again only if it changed): Foxglove's 3D panel
            from rig.record.foxglove_scene import scene_update

            self.scene_key = key
            out.append((TOPIC_SCENE, "SceneUpdate", start, scene_update(m.scene, m.robot_radius, start)))
        out.append((TOPIC_META, None, start, schemas.encode_meta(episode, start, self._refs(m))))
        out.append((TOPIC_SERIES, None, start,
                    schemas.encode_compact_series(m.episode_id, episode.steps, episode.receptors, blob)))
        text = (f"generation {m.generation} individual {m.individual} trial {m.trial} ({m.episode_id}): "
                f"{episode.steps} steps, fitness {m.fitness:.4g}, trial score {m.trial_score:.4g}")
        out.append((TOPIC_LOG, None, start, _log_bytes(text, start, "Info")))
        for t_img, img in episode.images:  # the gantry's panoramas, lossless PNG
            t = start + int(round((t_img - t0) * 1e9))
            out.append((TOPIC_PANORAMA, "CompressedImage", t, _compressed_image(t, _png(img), "panorama", "png")))
        want_poses = show or (self.poses if poses is None else poses)
        want_tf = show or (self.transforms if transforms is None else transforms)
        if want_poses or want_tf:
            xyh = episode.unpack().poses if isinstance(episode, PackedEpisode) else episode.poses
            if want_poses:
                out.append((TOPIC_POSES, "PosesInFrame", start, schemas.encode_poses_in_frame(xyh, start)))
            if want_tf:
                stamps = start + rel_ns
                out += [(TOPIC_TRANSFORM, "FrameTransform", int(ts), data)
                        for ts, data in zip(stamps, schemas.encode_frame_transforms(xyh, stamps))]
        return out

    def _refs(self, m: EpisodeMeta) -> dict[str, str]:
        """The shared meta fields an earlier episode of this file already holds."""
        refs = {}
        for key in schemas.SHARED_KEYS:
            value = getattr(m, key)
            held = self.shared.get(key)
            if held is not None and held[1] == value:
                refs[key] = held[0]
            else:  # the value itself: a meta is not changed once written (the loop sets fitness before)
                self.shared[key] = (m.episode_id, value)
        return refs


def _log_bytes(text: str, t_ns: int, level: str) -> bytes:
    fm_log, ts, lv = _foxglove("Log"), _foxglove("Timestamp"), _foxglove("LogLevel")
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return fm_log(timestamp=ts(sec=sec, nsec=nsec), level=getattr(lv, level), message=text,
                  name="toytown").encode()


def _compressed_image(t_ns: int, data, frame_id: str, format: str) -> bytes:
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return _foxglove("CompressedImage")(timestamp=_foxglove("Timestamp")(sec=sec, nsec=nsec), frame_id=frame_id,
                                        data=bytes(data), format=format).encode()


def _png(img) -> bytes:
    import cv2

    a = np.ascontiguousarray(np.clip(img, 0, 255).astype(np.uint8))
    ok, buf = cv2.imencode(".png", a if a.ndim == 2 else a[:, :, ::-1], [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise RecordError(f"cannot encode a {a.shape} panorama as PNG")
    return buf.tobytes()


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
