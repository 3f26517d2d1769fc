"""The message schemas of an episode file and their fast encoders.

- ``toytown.EpisodeMeta`` (jsonschema / json): who the episode was, its genotype and scene.
- ``toytown.CompactSeries`` (protobuf): the whole episode's per-step arrays in the compact,
  lossless ``rig.record.codec`` encoding (format 2, written now).
- ``toytown.EpisodeSeries`` (protobuf, a FileDescriptorSet built here; format 1, still read):
  the whole episode's per-step arrays as packed repeated doubles. Packed doubles are on the wire a tag, a length
  and the raw little-endian float64 bytes, so ``ndarray.tobytes`` encodes them at memory
  speed and the values come back bit for bit.
- Foxglove's well-known ``foxglove.PosesInFrame`` and ``foxglove.FrameTransform`` are encoded
  here too, vectorised with numpy (the Foxglove SDK's per-object encoders cost microseconds
  per pose); ``foxglove.Log`` and the image schemas use the SDK's own encoders. Schema bytes
  always come from the SDK (``get_schema()``).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from google.protobuf import descriptor_pb2

META_SCHEMA_NAME = "toytown.EpisodeMeta"
SERIES_SCHEMA_NAME = "toytown.EpisodeSeries"
COMPACT_SCHEMA_NAME = "toytown.CompactSeries"
FORMAT = "toytown.episodes/2"
FORMATS_READ = ("toytown.episodes/1", FORMAT)

META_JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": META_SCHEMA_NAME,
    "description": "One episode of one robot: generation, individual, trial, genotype, optics, scene, fitness. "
                   "Non-finite numbers are written as null (NaN) or the strings 'inf' / '-inf'.",
    "type": "object",
    "properties": {
        "format": {"type": "string"},
        "episode_id": {"type": "string"},
        "generation": {"type": "integer"},
        "individual": {"type": "integer"},
        "trial": {"type": "integer"},
        "seed": {"type": "integer"},
        "genotype": {"type": ["string", "null"], "description": "the genotype's JSON text"},
        "acceptance": {"type": ["number", "null", "string"], "description": "alpha, radians"},
        "directions": {"type": "array", "items": {"type": "number"},
                       "description": "receptor directions relative to heading, radians"},
        "elevations": {"type": "array", "items": {"type": "number"},
                       "description": "receptor axis elevations, radians (absent: all horizontal)"},
        "acceptances": {"type": "array", "items": {"type": "number"},
                        "description": "each receptor's acceptance angle, radians (absent: all 'acceptance')"},
        "network": {"type": ["object", "null"]},
        "scene": {"type": ["object", "null"]},
        "task": {"type": "string"},
        "robot_radius": {"type": "number"},
        "fitness": {"type": ["number", "null", "string"]},
        "trial_score": {"type": ["number", "null", "string"]},
        "steps": {"type": "integer"},
        "receptors": {"type": "integer"},
        "log_start_ns": {"type": "integer", "description": "log time of the episode's t = 0"},
        "genotype_ref": {"type": "string", "description": "genotype is null: it is that earlier episode's"},
        "network_ref": {"type": "string", "description": "network is null: it is that earlier episode's"},
        "scene_ref": {"type": "string", "description": "scene is null: it is that earlier episode's"},
    },
    "required": ["episode_id", "generation", "individual", "trial", "steps", "receptors"],
}

# (field number, name) of EpisodeSeries; 1-3 scalars, the rest packed repeated doubles.
SERIES_FIELDS: tuple[tuple[int, str], ...] = (
    (4, "time"), (5, "x"), (6, "y"), (7, "heading"), (8, "eyes"), (9, "touch"),
    (10, "motor_left"), (11, "motor_right"), (12, "outputs"),
)


def _series_descriptor() -> bytes:
    fds = descriptor_pb2.FileDescriptorSet()
    f = fds.file.add(name="toytown/EpisodeSeries.proto", package="toytown", syntax="proto3")
    m = f.message_type.add(name="EpisodeSeries")
    F = descriptor_pb2.FieldDescriptorProto
    m.field.add(name="episode_id", number=1, type=F.TYPE_STRING, label=F.LABEL_OPTIONAL)
    m.field.add(name="steps", number=2, type=F.TYPE_UINT32, label=F.LABEL_OPTIONAL)
    m.field.add(name="receptors", number=3, type=F.TYPE_UINT32, label=F.LABEL_OPTIONAL)
    for number, name in SERIES_FIELDS:
        m.field.add(name=name, number=number, type=F.TYPE_DOUBLE, label=F.LABEL_REPEATED)
    return fds.SerializeToString()


SERIES_DESCRIPTOR: bytes = _series_descriptor()
"""Row-major flattening: eyes is (steps+1) x receptors, touch (steps+1) x 6, outputs steps x 4."""


def _compact_descriptor() -> bytes:
    fds = descriptor_pb2.FileDescriptorSet()
    f = fds.file.add(name="toytown/CompactSeries.proto", package="toytown", syntax="proto3")
    m = f.message_type.add(name="CompactSeries")
    F = descriptor_pb2.FieldDescriptorProto
    m.field.add(name="episode_id", number=1, type=F.TYPE_STRING, label=F.LABEL_OPTIONAL)
    m.field.add(name="steps", number=2, type=F.TYPE_UINT32, label=F.LABEL_OPTIONAL)
    m.field.add(name="receptors", number=3, type=F.TYPE_UINT32, label=F.LABEL_OPTIONAL)
    m.field.add(name="codec", number=4, type=F.TYPE_STRING, label=F.LABEL_OPTIONAL)
    m.field.add(name="data", number=5, type=F.TYPE_BYTES, label=F.LABEL_OPTIONAL)
    return fds.SerializeToString()


COMPACT_DESCRIPTOR: bytes = _compact_descriptor()
"""``data``: one zstd frame of the episode's columns (``rig.record.codec``, named by ``codec``)."""


# ---------------------------------------------------------------------------- protobuf wire


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _len_field(number: int, payload: bytes) -> bytes:
    return _varint(number << 3 | 2) + _varint(len(payload)) + payload


def _doubles(number: int, a: np.ndarray) -> bytes:
    if a.size == 0:
        return b""
    return _len_field(number, np.ascontiguousarray(a, dtype="<f8").tobytes())


def _timestamp(ns: int) -> bytes:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return (b"\x08" + _varint(sec) if sec else b"") + (b"\x10" + _varint(nsec) if nsec else b"")


def _read_varint(buf: memoryview, pos: int) -> tuple[int, int]:
    shift = result = 0
    while True:
        if pos >= len(buf):
            raise ValueError("truncated varint")
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise ValueError("varint too long")


def parse_fields(data: bytes) -> dict[int, Any]:
    """Top-level fields of a protobuf message: varints and fixed32/64 as int, length-delimited
    as bytes (a repeated field keeps its last value). Groups (wire types 3, 4) are an error.
    """
    buf = memoryview(data)
    pos, out = 0, {}
    while pos < len(buf):
        key, pos = _read_varint(buf, pos)
        number, wire = key >> 3, key & 7
        if wire == 0:
            out[number], pos = _read_varint(buf, pos)
        elif wire == 2:
            n, pos = _read_varint(buf, pos)
            if pos + n > len(buf):
                raise ValueError("truncated field")
            out[number] = bytes(buf[pos : pos + n])
            pos += n
        elif wire in (1, 5):
            size = 8 if wire == 1 else 4
            if pos + size > len(buf):
                raise ValueError("truncated field")
            out[number] = int.from_bytes(buf[pos : pos + size], "little")
            pos += size
        else:
            raise ValueError(f"unexpected wire type {wire} for field {number}")
    return out


# ---------------------------------------------------------------------------- EpisodeSeries


def encode_series(ep) -> bytes:
    """One ``toytown.EpisodeSeries`` message holding every array of the episode."""
    k = int(ep.eyes.shape[1])
    poses = np.asarray(ep.poses, dtype=float)
    motors = np.asarray(ep.motors, dtype=float)
    parts = [
        _len_field(1, ep.meta.episode_id.encode()),
        b"\x10" + _varint(int(motors.shape[0])),
        b"\x18" + _varint(k),
        _doubles(4, ep.time),
        _doubles(5, poses[:, 0]), _doubles(6, poses[:, 1]), _doubles(7, poses[:, 2]),
        _doubles(8, ep.eyes), _doubles(9, ep.touch),
        _doubles(10, motors[:, 0]), _doubles(11, motors[:, 1]),
        _doubles(12, ep.outputs),
    ]
    return b"".join(parts)


def encode_compact_series(episode_id: str, steps: int, receptors: int, blob: bytes) -> bytes:
    """One ``toytown.CompactSeries`` message around an encoded blob (``rig.record.codec``)."""
    from rig.record.codec import CODEC

    return b"".join([_len_field(1, episode_id.encode()), b"\x10" + _varint(int(steps)),
                     b"\x18" + _varint(int(receptors)), _len_field(4, CODEC.encode()), _len_field(5, blob)])


def decode_compact_series(data: bytes) -> dict[str, Any]:
    """The arrays of a ``CompactSeries`` message, as ``decode_series`` gives them."""
    from rig.record import codec

    f = parse_fields(data)
    name = f.get(4, b"").decode(errors="replace")
    if name not in codec.CODECS_READ:
        raise ValueError(f"unknown series codec {name!r}")
    out = codec.decode(f.get(5, b""))
    steps, k = int(f.get(2, 0)), int(f.get(3, 0))
    if out["motors"].shape[0] != steps or out["eyes"].shape[1] != k:
        raise ValueError("compact series disagrees with its step and receptor counts")
    out["episode_id"] = f.get(1, b"").decode()
    return out


def decode_series(data: bytes) -> dict[str, Any]:
    """The arrays of an ``EpisodeSeries`` message, reshaped: time, poses, eyes, touch, motors, outputs."""
    f = parse_fields(data)
    steps, k = int(f.get(2, 0)), int(f.get(3, 0))

    def arr(number: int, shape: tuple[int, ...]) -> np.ndarray:
        raw = f.get(number, b"")
        a = np.frombuffer(raw, dtype="<f8").astype(float)
        if a.size != math.prod(shape):
            raise ValueError(f"field {number} holds {a.size} values, expected {math.prod(shape)}")
        return a.reshape(shape)

    t1 = steps + 1
    return {
        "episode_id": f.get(1, b"").decode(),
        "time": arr(4, (t1,)),
        "poses": np.stack([arr(5, (t1,)), arr(6, (t1,)), arr(7, (t1,))], axis=1),
        "eyes": arr(8, (t1, k)),
        "touch": arr(9, (t1, 6)),
        "motors": np.stack([arr(10, (steps,)), arr(11, (steps,))], axis=1),
        "outputs": arr(12, (steps, 4)),
    }


# ---------------------------------------------------------------------------- EpisodeMeta


def _jnum(v: float):
    v = float(v)
    if math.isnan(v):
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _unjnum(v) -> float:
    if v is None:
        return float("nan")
    return float(v)  # float("inf") / float("-inf") read the strings


class _LastJSON:
    """JSON text of the last value seen: episodes in a row share a scene, and trials of one
    individual share a network and genotype, so re-encoding them is mostly avoidable."""

    def __init__(self) -> None:
        self.value, self.text = object(), ""

    def __call__(self, v) -> str:
        if v != self.value:  # compared with a private copy, so a caller mutating v is seen
            self.text = json.dumps(v, separators=(",", ":"), allow_nan=False)
            self.value = json.loads(self.text)
        return self.text


_scene_json, _network_json, _genotype_json = _LastJSON(), _LastJSON(), _LastJSON()
_PLACEHOLDER_SCENE, _PLACEHOLDER_NETWORK, _PLACEHOLDER_GENOTYPE = '"__scene__"', '"__network__"', '"__genotype__"'


SHARED_KEYS = ("genotype", "network", "scene")
"""Meta fields an episode may share with an earlier one of its file: written once, then as
``"<key>_ref": "<episode id that holds it>"`` (format 2; the trials of an individual share
its genotype and network, a generation its scene)."""


def encode_meta(ep, log_start_ns: int, refs: dict[str, str] | None = None) -> bytes:
    """The meta's JSON; a key in ``refs`` is written as a reference to that episode's value."""
    m = ep.meta
    d = {
        "format": FORMAT, "episode_id": m.episode_id, "generation": int(m.generation),
        "individual": int(m.individual), "trial": int(m.trial), "seed": int(m.seed),
        "genotype": "__genotype__", "acceptance": _jnum(m.acceptance),
        "directions": [float(x) for x in m.directions], "network": "__network__", "scene": "__scene__",
        "task": m.task, "robot_radius": float(m.robot_radius), "fitness": _jnum(m.fitness),
        "trial_score": _jnum(m.trial_score), "steps": int(ep.steps),
        "receptors": int(ep.receptors), "log_start_ns": int(log_start_ns),
    }
    if m.elevations:
        d["elevations"] = [float(x) for x in m.elevations]
    if m.acceptances:
        d["acceptances"] = [float(x) for x in m.acceptances]
    for key, ref in (refs or {}).items():
        d[key] = None
        d[key + "_ref"] = ref
    text = json.dumps(d, separators=(",", ":"), allow_nan=False)
    refs = refs or {}
    if "genotype" not in refs:
        text = text.replace(_PLACEHOLDER_GENOTYPE, _genotype_json(m.genotype), 1)
    if "network" not in refs:
        text = text.replace(_PLACEHOLDER_NETWORK, _network_json(m.network), 1)
    if "scene" not in refs:
        text = text.replace(_PLACEHOLDER_SCENE, _scene_json(m.scene), 1)
    return text.encode()


def decode_meta(data: bytes) -> dict[str, Any]:
    d = json.loads(data)
    if not isinstance(d, dict) or "episode_id" not in d:
        raise ValueError("not a toytown.EpisodeMeta object")
    for k in ("acceptance", "fitness", "trial_score"):
        d[k] = _unjnum(d.get(k))
    return d


# ---------------------------------------------------------------------------- Foxglove poses


# One Pose inside PosesInFrame.poses (field 3), every field written: 69 bytes.
_POSE_DTYPE = np.dtype([
    ("tag", "u1"), ("len", "u1"),
    ("ptag", "u1"), ("plen", "u1"), ("xt", "u1"), ("x", "<f8"), ("yt", "u1"), ("y", "<f8"), ("zt", "u1"), ("z", "<f8"),
    ("otag", "u1"), ("olen", "u1"), ("qxt", "u1"), ("qx", "<f8"), ("qyt", "u1"), ("qy", "<f8"),
    ("qzt", "u1"), ("qz", "<f8"), ("qwt", "u1"), ("qw", "<f8"),
])
assert _POSE_DTYPE.itemsize == 69


_TEMPLATES: dict[tuple[int, int], np.ndarray] = {}


def _pose_records(poses: np.ndarray, tag: int) -> np.ndarray:
    """One 69-byte Pose record per pose: a cached template with the tags, then the values."""
    n = poses.shape[0]
    t = _TEMPLATES.get((n, tag))
    if t is None:
        t = np.zeros(n, dtype=_POSE_DTYPE)
        t["tag"], t["len"] = tag, 67
        t["ptag"], t["plen"], t["xt"], t["yt"], t["zt"] = 0x0A, 27, 0x09, 0x11, 0x19
        t["otag"], t["olen"], t["qxt"], t["qyt"], t["qzt"], t["qwt"] = 0x12, 36, 0x09, 0x11, 0x19, 0x21
        if len(_TEMPLATES) > 16:
            _TEMPLATES.clear()
        _TEMPLATES[(n, tag)] = t
    r = t.copy()
    r["x"], r["y"] = poses[:, 0], poses[:, 1]
    half = poses[:, 2] / 2
    r["qz"], r["qw"] = np.sin(half), np.cos(half)
    return r


def encode_poses_in_frame(poses: np.ndarray, timestamp_ns: int, frame_id: str = "world") -> bytes:
    """A ``foxglove.PosesInFrame``: every pose of a trajectory (heading as a z rotation)."""
    head = _len_field(1, _timestamp(timestamp_ns)) + _len_field(2, frame_id.encode())
    return head + _pose_records(np.asarray(poses, dtype=float), 0x1A).tobytes()


def encode_frame_transforms(poses: np.ndarray, timestamps_ns: np.ndarray, parent: str = "world",
                            child: str = "robot") -> list[bytes]:
    """One ``foxglove.FrameTransform`` (parent → child) per pose."""
    recs = _pose_records(np.asarray(poses, dtype=float), 0)
    frames = _len_field(2, parent.encode()) + _len_field(3, child.encode())
    out = []
    for rec, ts in zip(recs, timestamps_ns):
        b = rec.tobytes()  # translation (field 4) and rotation (field 5) have the Pose layout
        out.append(_len_field(1, _timestamp(int(ts))) + frames + b"\x22" + b[3:31] + b"\x2a" + b[32:69])
    return out
