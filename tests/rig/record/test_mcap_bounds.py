"""Episode files that would cost unbounded memory or time are refused at once, in one line."""

import io
import time
import zlib

import pytest
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Chunk, DataEnd, Footer, Header

from rig.record.bounds import ChunkBoundsError, bounded_chunk
from rig.record.episode import RecordError
from rig.record.mcap_io import MAGIC, read_episodes
from inprocess import rig  # noqa: E402  (tests/inprocess.py)


def mcap_with_chunk(chunk: Chunk) -> bytes:
    b = RecordBuilder()
    Header(profile="", library="crafted").write(b)
    chunk.write(b)
    DataEnd(data_section_crc=0).write(b)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(b)
    return MAGIC + b.end() + MAGIC


@pytest.fixture(scope="module")
def zstd_bomb(tmp_path_factory):
    """The issue's file: about 33 KB holding a zstd chunk of 1 GB (zeros), declared honestly."""
    size = 1 << 30
    cctx = zstandard.ZstdCompressor(level=1)
    out = io.BytesIO()
    with cctx.stream_writer(out, size=size, closefd=False) as w:
        zeros = bytes(16 << 20)
        for _ in range(size // len(zeros)):
            w.write(zeros)
    data = out.getvalue()
    p = tmp_path_factory.mktemp("bomb") / "bomb.mcap"
    p.write_bytes(mcap_with_chunk(Chunk(compression="zstd", data=data, message_start_time=0, message_end_time=0,
                                        uncompressed_crc=0, uncompressed_size=size)))
    return p


def test_the_1_gb_zstd_chunk_in_a_small_file_is_refused_before_decompressing(zstd_bomb):
    assert zstd_bomb.stat().st_size < 100_000
    t0 = time.monotonic()
    code, out, err = rig("replay", zstd_bomb, "--save", zstd_bomb.with_suffix(".rrd"))
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "uncompressed" in lines[0] and str(zstd_bomb) in lines[0], err
    assert time.monotonic() - t0 < 10  # a hang detector: it took 116 s and 1.08 GB
    assert not zstd_bomb.with_suffix(".rrd").exists()


def test_a_chunk_that_lies_about_its_size_is_stopped_at_the_declared_size():
    data = zstandard.ZstdCompressor().compress(bytes(1 << 20))  # 1 MiB of zeros, said to be 1 KiB
    lying = Chunk(compression="zstd", data=data, message_start_time=0, message_end_time=0,
                  uncompressed_crc=0, uncompressed_size=1024)
    with pytest.raises(ChunkBoundsError, match="more than"):
        bounded_chunk(lying, "f.mcap")


@pytest.mark.parametrize("compression, declared", [("lz4", 10**12), ("brotli", 10), ("", 10**6)])
def test_other_impossible_chunks_are_refused(tmp_path, compression, declared):
    raw = b"\x00" * 50
    p = tmp_path / "f.mcap"
    p.write_bytes(mcap_with_chunk(Chunk(compression=compression, data=raw, message_start_time=0, message_end_time=0,
                                        uncompressed_crc=zlib.crc32(raw), uncompressed_size=declared)))
    with pytest.raises(RecordError):
        list(read_episodes(p))


@pytest.mark.parametrize("path", ["/dev/zero", "."])
def test_a_device_or_a_directory_is_not_an_episode_file(path):
    code, out, err = rig("replay", path, "--save", "/nonexistent/x.rrd")
    assert code != 0 and len(err.strip().splitlines()) == 1, err


def test_a_salvaged_copy_that_cannot_be_written_is_one_line(tmp_path):
    src = tmp_path / "cut.mcap"
    src.write_bytes(MAGIC + b"\x01")
    (tmp_path / "cut.recovered.mcap.tmp").mkdir()  # where the copy would be written
    code, out, err = rig("replay", src, "--recover", "--save", tmp_path / "x.rrd")
    assert code == 1 and len(err.strip().splitlines()) == 1 and "cannot write the salvaged copy" in err, err


def test_record_under_an_existing_file_is_refused_before_the_trials(tmp_path):
    g = tmp_path / "g.json"
    g.write_text('{"format": "toytown-genotype/1", "network": "011000010110", "optics": "01100101", "blind": false}')
    (tmp_path / "afile").write_text("x")
    code, out, err = rig("run", g, "--trials", "1", "--steps", "2", "--record", tmp_path / "afile" / "x.mcap")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--record" in err and "trial" not in out, err
