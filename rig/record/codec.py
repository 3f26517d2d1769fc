"""The compact, lossless encoding of an episode's per-step arrays (``toytown.compact/2``).

Every float64 the rig produced comes back bit for bit, but each column is stored as what it is:

- receptor readings, the network's outputs, and motor signals when not derived: *levels* —
  a uint8 code per step, the value being ``(code - bias) / L`` exactly (receptors are one of
  the rig's 32 levels, ``round(v·31)/31``; outputs mostly 0 or 1); a value no level reproduces
  bit for bit is an *exception*, kept as its exact float64;
- touch: *bits*, the six sensors packed into one byte per step when every value is 0.0 or 1.0;
- motor signals: *derived* when they are exactly S1 − S2 and S3 − S4 of the recorded outputs
  (as the network computes them), so they cost nothing;
- poses on the pose lattice (``rig.interface.POSITION_QUANTUM`` and ``HEADING_QUANTUM``, the
  sim's with ``pose_grid``, ``sim.lattice``): *grid*, the second difference of the whole
  number of quanta, zigzagged, in as many byte planes as its largest value needs (one or two
  for a robot's step) — exact, since a column is stored so only when every value is its
  whole number times the quantum bit for bit;
- time and other poses: *delta*, the second difference of the float64 bit patterns (as uint64,
  wrapping; zigzagged so a small change either way has zero high bytes), byte-shuffled so
  that zstd sees each byte plane in a run — a pose changes smoothly, so its high bytes repeat.

The blob is a header, then each column's block, laid out for a general-purpose compressor:
the file's zstd chunk compression (MCAP's own) does the rest, once (a blob may also be a zstd
frame of the same, which ``decode`` reads too). Decoding uses only integer arithmetic and one
IEEE division per level, so it gives the same bits anywhere.
A robot's pose noise is real entropy: off the lattice (wheel noise ~1e-3 m against a float64
ulp ~1e-16 m) about 43 bits per coordinate per moving step, on it about 10.

``toytown.compact/1`` (before the grid column) is the same layout without it: it reads as ever.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import zstandard

from rig.interface import HEADING_QUANTUM, POSITION_QUANTUM

CODEC = "toytown.compact/2"
CODECS_READ = ("toytown.compact/1", CODEC)
"""Codec names ``decode`` reads (a /1 blob is a /2 blob without grid columns)."""
_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_MAGIC = b"TTC1"
_DELTA, _LEVELS, _BITS, _DERIVED, _RAW, _GRID = 1, 2, 3, 4, 5, 6
_POSE_QUANTA = (POSITION_QUANTUM, POSITION_QUANTUM, HEADING_QUANTUM)  # x, y, heading
_EXC = 255                       # the code of an exception (its float64 is stored after the codes)
# (L, bias) tried in order: receptors first at the rig's 32 levels; outputs mostly 0 or 1;
# motor signals at the five rates' values -1, -1/2, 0, 1/2, 1
_EYE_LEVELS = ((31, 0), (255, 0), (63, 0), (15, 0))
_OUTPUT_LEVELS = ((1, 0), (31, 0))
_MOTOR_LEVELS = ((2, 2), (31, 31))
_ANY_LEVELS = ((1, 0),)
_BIT_WEIGHTS = (1 << np.arange(6)).astype(np.uint8)



class CodecError(ValueError):
    """A compact blob that cannot be decoded (damaged or of an unknown layout)."""


# ---------------------------------------------------------------------------- columns
# Each encoder takes R columns of one length as an (R, n) array and returns R blocks, so a
# batch of episodes is encoded with a few numpy calls per kind of column, not per episode.


def _zigzag(d: np.ndarray) -> np.ndarray:
    s = d.view(np.int64)
    return ((s << 1) ^ (s >> 63)).view(np.uint64)


def _unzigzag(z: np.ndarray) -> np.ndarray:
    return ((z >> np.uint64(1)) ^ (np.uint64(0) - (z & np.uint64(1)))).view(np.uint64)


def _delta(cols: np.ndarray) -> list[bytes]:
    """Second differences of the bit patterns (a steady drift costs zero bytes), zigzagged,
    the eight byte planes one after another."""
    b = np.ascontiguousarray(cols, dtype="<f8").view("<u8")
    d = np.diff(np.diff(b, axis=1, prepend=np.uint64(0)), axis=1, prepend=np.uint64(0))
    planes = np.ascontiguousarray(_zigzag(d).view(np.uint8).reshape(b.shape[0], b.shape[1], 8).transpose(0, 2, 1))
    head = bytes([_DELTA])
    return [head + p.tobytes() for p in planes]


def _undelta(buf: memoryview, pos: int, n: int) -> tuple[np.ndarray, int]:
    planes = np.frombuffer(buf, np.uint8, 8 * n, pos).reshape(8, n)
    z = np.ascontiguousarray(planes.T).view("<u8").reshape(n)
    d1 = np.cumsum(_unzigzag(z), dtype=np.uint64)
    return np.cumsum(d1, dtype=np.uint64).view("<f8"), pos + 8 * n


def _grid_or_delta(cols: np.ndarray, quanta: np.ndarray) -> list[bytes]:
    """Each column whose every value is a whole number of its quantum (``quanta`` (R,)), bit for
    bit as decoded, as *grid*: the zigzagged second differences of those numbers, in the byte
    planes they need; any other column as *delta*."""
    v = np.ascontiguousarray(cols, dtype="<f8")
    q = np.asarray(quanta, dtype=np.float64)[:, None]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        k = np.rint(v / q)
        fits = np.isfinite(k) & (np.abs(k) < 2.0 ** 52)
        ki = np.where(fits, k, 0.0).astype(np.int64)
    ok = (fits & ((ki.astype(np.float64) * q).view("<u8") == v.view("<u8"))).all(axis=1)
    out: list[bytes | None] = [None] * v.shape[0]
    if ok.any():
        d = np.diff(np.diff(ki[ok], axis=1, prepend=0), axis=1, prepend=0)
        z = ((d << 1) ^ (d >> 63)).view(np.uint64)
        top = np.floor(np.log2(np.maximum(z.max(axis=1), 1).astype(np.float64))).astype(int)
        width = np.clip((top >> 3) + 1, 1, 8)                               # bytes the largest value needs
        planes = z.view(np.uint8).reshape(z.shape[0], z.shape[1], 8)
        for j, r in enumerate(np.flatnonzero(ok)):
            w = int(width[j])
            out[r] = (struct.pack("<BdB", _GRID, float(q[r, 0]), w)
                      + np.ascontiguousarray(planes[j, :, :w].T).tobytes())
    rest = np.flatnonzero(~ok)
    if rest.size:
        for r, blk in zip(rest, _delta(v[rest])):
            out[r] = blk
    return out  # type: ignore[return-value]


def _ungrid(buf: memoryview, pos: int, n: int) -> tuple[np.ndarray, int]:
    q, w = struct.unpack_from("<dB", buf, pos)
    pos += 9
    if not 1 <= w <= 8 or not (math.isfinite(q) and q > 0):
        raise CodecError(f"grid column with {w} byte planes and quantum {q!r}")
    planes = np.frombuffer(buf, np.uint8, w * n, pos).reshape(w, n)
    z8 = np.zeros((n, 8), np.uint8)
    z8[:, :w] = planes.T
    d = _unzigzag(z8.view("<u8").reshape(n)).view(np.int64)
    k = np.cumsum(np.cumsum(d, dtype=np.int64), dtype=np.int64)
    return k.astype(np.float64) * q, pos + w * n


def _levels(cols: np.ndarray, tries) -> list[bytes]:
    """Each column as level codes and exceptions, by the first (L, bias) of ``tries`` that
    leaves at most a quarter of its values as exceptions; else its exact float64 (raw)."""
    v = np.ascontiguousarray(cols, dtype="<f8")
    R, n = v.shape
    vb = v.view("<u8")
    out: list[bytes | None] = [None] * R
    for L, bias in tries:
        todo = [r for r in range(R) if out[r] is None]
        if not todo:
            break
        with np.errstate(invalid="ignore", over="ignore"):
            c = np.rint(v * L) + bias
            ok = (c >= 0) & (c < _EXC)
            codes = np.where(ok, c, _EXC).astype(np.uint8)
        ok &= ((codes.astype(np.float64) - bias) / L).view("<u8") == vb    # exactly as decoded
        codes[~ok] = _EXC
        exc = n - np.count_nonzero(ok, axis=1)
        cb, xb = codes.tobytes(), v[~ok].tobytes()          # row-major: row r's exceptions in order
        ends = np.cumsum(exc) * 8
        for r in todo:
            if exc[r] * 4 <= n:
                out[r] = (struct.pack("<BHBI", _LEVELS, L, bias, int(exc[r])) + cb[r * n:(r + 1) * n]
                          + xb[ends[r] - 8 * exc[r]:ends[r]])
    return [blk if blk is not None else bytes([_RAW]) + v[r].tobytes() for r, blk in enumerate(out)]


def _unlevels(buf: memoryview, pos: int, n: int) -> tuple[np.ndarray, int]:
    L, bias, exc = struct.unpack_from("<HBI", buf, pos)
    pos += 7
    if L == 0:
        raise CodecError("level count 0")
    codes = np.frombuffer(buf, np.uint8, n, pos)
    pos += n
    out = (codes.astype(np.float64) - bias) / L
    bad = codes == _EXC
    if int(np.count_nonzero(bad)) != exc:
        raise CodecError("level codes and exceptions disagree")
    out[bad] = np.frombuffer(buf, "<f8", exc, pos)
    return out, pos + 8 * exc


def _read_column(buf: memoryview, pos: int, n: int) -> tuple[np.ndarray, int]:
    kind = buf[pos]
    pos += 1
    if kind == _DELTA:
        return _undelta(buf, pos, n)
    if kind == _GRID:
        return _ungrid(buf, pos, n)
    if kind == _LEVELS:
        return _unlevels(buf, pos, n)
    if kind == _RAW:
        return np.frombuffer(buf, "<f8", n, pos).copy(), pos + 8 * n
    raise CodecError(f"unknown column kind {kind}")


def _per_episode(blocks: list[bytes], N: int, per: int) -> list[list[bytes]]:
    return [blocks[i * per:(i + 1) * per] for i in range(N)]


# ---------------------------------------------------------------------------- episodes


def encode(ep) -> bytes:
    """One episode's arrays (time, poses, eyes, touch, motors, outputs) as one compact blob."""
    return encode_many([ep])[0]


def encode_many(episodes) -> list[bytes]:
    """``encode`` of each episode; episodes of one shape are encoded together (fast)."""
    out: list[bytes | None] = [None] * len(episodes)
    groups: dict[tuple, list[int]] = {}
    for i, ep in enumerate(episodes):
        groups.setdefault((np.shape(ep.motors)[0], np.shape(ep.eyes)[1]), []).append(i)
    for (steps, k), idx in groups.items():
        for i, blob in zip(idx, _encode_group([episodes[i] for i in idx], steps, k)):
            out[i] = blob
    return out  # type: ignore[return-value]


def _encode_group(eps, steps: int, k: int) -> list[bytes]:
    N, n = len(eps), steps + 1
    f8 = np.float64
    time = np.stack([np.asarray(e.time, f8) for e in eps])                          # (N, n)
    poses = np.stack([np.asarray(e.poses, f8) for e in eps]).transpose(0, 2, 1)     # (N, 3, n)
    eyes = np.stack([np.asarray(e.eyes, f8) for e in eps]).transpose(0, 2, 1)       # (N, k, n)
    touch = np.stack([np.asarray(e.touch, f8) for e in eps])                        # (N, n, 6)
    motors = np.stack([np.asarray(e.motors, f8) for e in eps]).reshape(N, steps, 2)
    outputs = np.stack([np.asarray(e.outputs, f8) for e in eps]).reshape(N, steps, 4)

    t_blk = _delta(time)
    p_blk = _per_episode(_grid_or_delta(poses.reshape(N * 3, n), np.tile(_POSE_QUANTA, N)), N, 3)
    e_blk = _per_episode(_levels(eyes.reshape(N * k, n), _EYE_LEVELS), N, k) if k else [[] for _ in range(N)]
    binary = ((touch == 0.0) | (touch == 1.0)).all(axis=(1, 2)) & ~np.signbit(touch).any(axis=(1, 2))
    packed = ((touch == 1.0).astype(np.uint8) @ _BIT_WEIGHTS).astype(np.uint8)       # (N, n)
    o_blk = _per_episode(_levels(outputs.transpose(0, 2, 1).reshape(N * 4, steps), _OUTPUT_LEVELS), N, 4)
    left = (outputs[:, :, 0] - outputs[:, :, 1]).view("<u8") == motors[:, :, 0].view("<u8")
    right = (outputs[:, :, 2] - outputs[:, :, 3]).view("<u8") == motors[:, :, 1].view("<u8")
    derived = (left & right).all(axis=1)
    head = _MAGIC + struct.pack("<II", steps, k)
    blobs = []
    for i in range(N):
        parts = [head, t_blk[i], *p_blk[i], *e_blk[i]]
        if binary[i]:
            parts.append(bytes([_BITS]) + packed[i].tobytes())
        else:
            parts += [bytes([_RAW]), *_levels(touch[i].T, _ANY_LEVELS)]
        parts += o_blk[i]
        if derived[i]:
            parts.append(bytes([_DERIVED]))
        else:
            parts += [bytes([_RAW]), *_levels(motors[i].T, _MOTOR_LEVELS)]
        blobs.append(b"".join(parts))
    return blobs


def decode(blob: bytes) -> dict[str, np.ndarray]:
    """The arrays of an encoded episode: time, poses, eyes, touch, motors, outputs (float64)."""
    raw = bytes(blob)
    if raw[:4] == _ZSTD_MAGIC:
        try:
            raw = zstandard.ZstdDecompressor().decompress(raw, max_output_size=1 << 30)
        except zstandard.ZstdError as e:
            raise CodecError(f"damaged compact series: {e}") from None
    buf = memoryview(raw)
    if bytes(buf[:4]) != _MAGIC:
        raise CodecError("not a toytown.compact series")
    try:
        return _decode(buf)
    except (struct.error, ValueError, IndexError) as e:
        raise CodecError(f"damaged compact series: {e}") from None


def _decode(buf: memoryview) -> dict[str, np.ndarray]:
    steps, k = struct.unpack_from("<II", buf, 4)
    n = steps + 1
    pos = 12
    time, pos = _read_column(buf, pos, n)
    cols = []
    for _ in range(3):
        c, pos = _read_column(buf, pos, n)
        cols.append(c)
    poses = np.stack(cols, axis=1)
    eyes = np.empty((n, k))
    for j in range(k):
        eyes[:, j], pos = _read_column(buf, pos, n)
    kind = buf[pos]
    pos += 1
    if kind == _BITS:
        packed = np.frombuffer(buf, np.uint8, n, pos)
        pos += n
        touch = ((packed[:, None] & _BIT_WEIGHTS[None, :]) != 0).astype(np.float64)
    elif kind == _RAW:
        touch = np.empty((n, 6))
        for j in range(6):
            touch[:, j], pos = _read_column(buf, pos, n)
    else:
        raise CodecError(f"unknown touch block {kind}")
    outputs = np.empty((steps, 4))
    for j in range(4):
        outputs[:, j], pos = _read_column(buf, pos, steps)
    kind = buf[pos]
    pos += 1
    if kind == _DERIVED:
        motors = np.stack([outputs[:, 0] - outputs[:, 1], outputs[:, 2] - outputs[:, 3]], axis=1)
    elif kind == _RAW:
        motors = np.empty((steps, 2))
        for j in range(2):
            motors[:, j], pos = _read_column(buf, pos, steps)
    else:
        raise CodecError(f"unknown motor block {kind}")
    if pos != len(buf):
        raise CodecError(f"{len(buf) - pos} bytes left over")
    return {"time": time, "poses": poses, "eyes": eyes, "touch": touch, "motors": motors, "outputs": outputs}
