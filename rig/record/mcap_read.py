"""Reading a generation file: a sequential scan of its chunks (a cut or damaged file is read
up to its last whole chunk), decoding format-1 and format-2 series, metas with shared
fields, and the gantry's panoramas (PNG CompressedImage or RawImage) back into Episodes.
The layout is described in ``rig.record.mcap_io``, which re-exports these names."""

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

from rig.record import schemas
from rig.record.bounds import ChunkBoundsError, bounded_chunk
from rig.record.episode import Episode, EpisodeMeta, RecordError

log = logging.getLogger(__name__)

MAGIC = b"\x89MCAP0\r\n"
GAP_NS = 1_000_000_000
TOPIC_META, TOPIC_SERIES, TOPIC_POSES, TOPIC_LOG, TOPIC_TRANSFORM = (
    "/episode/meta", "/episode/series", "/episode/poses", "/log", "/robot/transform")
TOPIC_PANORAMA, TOPIC_SCENE = "/gantry/panorama", "/scene"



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
        fitness=d["fitness"], trial_score=d["trial_score"], elevations=tuple(d.get("elevations", ())),
        acceptances=tuple(d.get("acceptances", ())),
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
