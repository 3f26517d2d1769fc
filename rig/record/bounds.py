"""Bounds on what reading an episode file may cost: a chunk is decompressed only after its
declared size has passed a check, and never to more than it declared.

An MCAP chunk states its own uncompressed size. A crafted file can state a gigabyte in a
few kilobytes of zstd (a decompression bomb), so before anything is decompressed the
declared size is compared with an absolute bound and with the most that the chunk's
compression can give from its compressed bytes (LZ4's format cannot exceed 255:1; zstd
gets past 1000:1 only on data like runs of zeros, which no episode holds); then the
decompressor is stopped at the declared size, so a chunk that lies about it is refused
too. ``bounded_chunk`` is the one function the readers call.
"""

from __future__ import annotations

import io

from mcap.records import Chunk

from rig import safeio
from rig.record.episode import RecordError

MAX_CHUNK_BYTES = 512 << 20
"""Uncompressed bytes of one chunk at most (the writer closes a chunk past 64 MiB)."""
MAX_RATIO = {"lz4": 300.0, "zstd": 1000.0, "": 1.0}


class ChunkBoundsError(RecordError):
    """A chunk that declares more than a reader may decompress, or decompresses to more than it
    declared: the whole file is refused. (Damaged compressed data is only damage: ValueError,
    and the reader keeps the episodes before it.)"""


def bounded_chunk(chunk: Chunk, source: str, *, limit: int = MAX_CHUNK_BYTES) -> Chunk:
    """The chunk with its records decompressed (compression ""), within the bounds above."""
    comp = chunk.compression
    if comp not in MAX_RATIO:
        raise ChunkBoundsError(f"{source}: chunk compression {safeio._short(comp)} is not one toytown reads "
                               f"(lz4, zstd or none)")
    declared = safeio.decompressed_bound(chunk.uncompressed_size, len(chunk.data), limit=limit,
                                         ratio=MAX_RATIO[comp], source=f"{source}: a {comp or 'plain'} chunk",
                                         error=ChunkBoundsError)
    if comp == "":
        data = chunk.data
    elif comp == "zstd":
        import zstandard
        try:
            data = _read_up_to(zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data)), declared + 1)
        except zstandard.ZstdError as e:
            raise ValueError(f"damaged zstd chunk ({e})") from None  # damage: the reader keeps what came before
    else:
        import lz4.frame
        try:
            data = lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=declared + 1)
        except RuntimeError as e:
            raise ValueError(f"damaged lz4 chunk ({e})") from None
    if len(data) > declared:
        raise ChunkBoundsError(f"{source}: a {comp or 'plain'} chunk holds more than the {declared} bytes it declares")
    if len(data) < declared:
        raise ValueError(f"a {comp or 'plain'} chunk holds {len(data)} bytes, not the {declared} it declares")
    return Chunk(compression="", data=bytes(data), message_end_time=chunk.message_end_time,
                 message_start_time=chunk.message_start_time, uncompressed_crc=chunk.uncompressed_crc,
                 uncompressed_size=declared)


def _read_up_to(reader, n: int) -> bytes:
    parts, got = [], 0
    while got < n:
        b = reader.read(min(n - got, 16 << 20))
        if not b:
            break
        parts.append(b)
        got += len(b)
    return b"".join(parts)
