"""Fuzzing what a run reads back and what a user types: checkpoints, CLI numbers, episode files.

A damaged copy of a finished run must be refused by ``rig evolve --resume`` in one line with
every file's bytes unchanged; a number the machine cannot hold or a config cannot round-trip
must be refused before anything is written; a damaged episode file must end ``rig replay`` in
a salvage or one line, never a traceback or a hang, and a crafted decompression bomb must be
refused.
"""

import json
import math
import os
import shutil
import subprocess
import sys

from fuzz_strategies import DEEP, DROP, JUNK, WRONG_TYPES, bad_int, bad_number, damaged, deep_json
from fuzzkit import fuzz_settings, scratch
from hypothesis import given
from hypothesis import strategies as st

# ---------------------------------------------------------------------------- checkpoints

GENOTYPE_TEXT_BAD = st.sampled_from([5, None, {}, [], "not json", '{"format": "x"}', "[1]", deep_json(50, "list"),
                                     '{"format": "toytown-genotype/1", "network": "012", "optics": "", "blind": 0}'])


def _not_u128(v) -> bool:
    return not (isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**128)


def _checkpoint_bad(state: dict) -> dict:
    n = len(state["population"])
    bad = {
        "format": st.one_of(st.sampled_from(["toytown-checkpoint/2", ""]), WRONG_TYPES),
        "generation": bad_int((-10**9, -1), (4, 10**30)).filter(lambda v: v != 3 and v != 2),
        "experiment": WRONG_TYPES.filter(lambda v: not isinstance(v, dict)),
        "experiment.population": bad_int((-5, 1), (10**12, 10**18)),
        "experiment.link_cost": bad_number((-1e6, -1e-9)),
        "experiment.seed": bad_int((-10, -1), (2**63, 2**70)),
        "experiment.generations": bad_int((-10, 0)),
        "population": st.one_of(WRONG_TYPES.filter(lambda v: v != [[1, 2]] and v != [1.0]), st.just([])),
        "rng": st.one_of(WRONG_TYPES, st.just({})),
        "rng.bit_generator": st.sampled_from(["MT19937", "", 5]),
        "rng.state": st.one_of(WRONG_TYPES, st.just({"state": 1})),
        "rng.state.state": bad_int((-(2**130), -1), (2**128, 2**140)).filter(_not_u128),
        "rng.state.inc": bad_int((-(2**130), -1), (2**128, 2**140)).filter(_not_u128),
        "rng.has_uint32": bad_int((-5, -1), (2, 10)),
        "rng.uinteger": bad_int((-5, -1), (2**32, 2**40)),
        "best": st.sampled_from(["a string", {}, [], 5, True]),
        "best.fitness": st.sampled_from([math.nan, math.inf, "1", None, [], True]),
        "best.generation": bad_int((-10, -1), (3, 10**9)),
        "best.individual": bad_int((-10, -1), (n, 10**9)),
        "best.genotype": GENOTYPE_TEXT_BAD,
        "scene": st.sampled_from([[1], 5, "cylinder", {"arena": 5}, {"wall_height": 0.5}]),
    }
    for i in range(n):
        bad[f"population.{i}"] = GENOTYPE_TEXT_BAD
    for k in ("generation", "experiment", "population", "rng", "format"):
        bad[f"{k}"] = st.one_of(bad[k], DROP)
    return bad


@st.composite
def damaged_run_files(draw, state, texts):
    """(file name, new bytes or a marker) for one damage to the run directory."""
    kind = draw(st.sampled_from(["field"] * 6 + ["deep", "junk", "prefix", "dir", "csv"]))
    if kind == "field":
        return "checkpoint.json", json.dumps(draw(damaged(state, _checkpoint_bad(state), extra_keys=False))).encode()
    if kind == "deep":
        return "checkpoint.json", deep_json(*draw(DEEP)).encode()
    if kind == "junk":
        return "checkpoint.json", b"\xff" + draw(JUNK)
    if kind == "prefix":
        text = texts["checkpoint.json"].rstrip()
        return "checkpoint.json", text[: draw(st.integers(0, len(text) - 1))]
    if kind == "dir":
        return draw(st.sampled_from(["checkpoint.json", "best.json", "fitness.csv", "population.csv", "config.toml"])), "DIR"
    name = draw(st.sampled_from(["fitness.csv", "population.csv"]))
    lines = texts[name].decode().splitlines(keepends=True)
    row = draw(st.sampled_from(["7,1,1", "x,1,2", "-1,2", "99999999999999999999999,1", "3.5,1"]))
    return name, ("".join(lines) + row + "\n").encode()


@fuzz_settings(400)
@given(data=st.data())
def test_fuzz_checkpoints(judge, fuzz_dir, finished_run, data):
    run = scratch(fuzz_dir) / "run"
    shutil.copytree(finished_run, run)
    texts = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    state = json.loads(texts["checkpoint.json"])
    name, new = data.draw(damaged_run_files(state, texts))
    target = run / name
    if new == "DIR":
        target.unlink()
        target.mkdir()
    else:
        target.write_bytes(new)
    judge("checkpoints", ["evolve", "--resume", run, "--generations", "5", "--quiet"], protect=[run],
          note=(name, _diff(texts.get(name, b""), new)))


def _diff(old: bytes, new) -> str:
    """What the damage changed, short: the differing top-level JSON values, or the bytes."""
    try:
        a, b = json.loads(old), json.loads(new)
        return repr({k: (a.get(k), b.get(k)) for k in set(a) | set(b) if a.get(k) != b.get(k)})[:600]
    except (ValueError, TypeError, AttributeError, RecursionError):
        return repr(new[:300])


# ---------------------------------------------------------------------------- CLI numbers

HUGE = st.sampled_from([10**12, 10**18, 2**64, 10**40])
CLI_BAD = {
    ("evolve", "--population"): st.one_of(st.integers(-10**6, 1), st.integers(10**12, 10**30)),
    ("evolve", "--generations"): st.one_of(st.integers(-10**6, 0), st.integers(2**63, 2**80)),
    ("evolve", "--trials"): st.one_of(st.integers(-10**6, 0), st.integers(10**10, 10**30)),
    ("evolve", "--steps"): st.one_of(st.integers(-10**6, 0), st.integers(10**11, 10**30)),
    ("evolve", "--seed"): st.one_of(st.integers(-10**6, -1), st.integers(2**63, 2**80)),
    ("evolve", "--elitism"): st.one_of(st.integers(-10**6, -1), st.integers(40, 10**9)),
    ("evolve", "--link-cost"): st.one_of(st.sampled_from(["inf", "nan", "-inf", "1e999", "Infinity", "-0.5"]),
                                         st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False)),
    ("evolve", "--workers"): st.one_of(st.integers(-100, 0), st.integers(10**4, 10**12)),
    ("run", "--trials"): st.one_of(st.integers(-100, 0), st.integers(10**10, 10**30)),
    ("run", "--steps"): st.one_of(st.integers(-100, 0), st.integers(10**12, 10**30)),
    ("run", "--seed"): st.integers(-10**6, -1),
    ("curriculum", "--levels"): st.sampled_from(["nan", "inf", "1,-inf", "x", "1,,nan"]),
    ("curriculum", "--budget"): st.integers(-100, 0),
    ("curriculum", "--population"): st.one_of(st.integers(-100, 1), st.integers(10**12, 10**20)),
    ("replay", "--port"): st.one_of(st.integers(-100, 0), st.integers(65536, 10**9)),
}
TEXT_NUMBERS = st.sampled_from(["abc", "1e3", "4.5", "", "0x10", "nan", "7x", "--"])


@fuzz_settings(400)
@given(key=st.sampled_from(sorted(CLI_BAD)), data=st.data())
def test_fuzz_cli_numbers(judge, fuzz_dir, genotype_file, finished_run, key, data):
    command, option = key
    value = data.draw(st.one_of(CLI_BAD[key], TEXT_NUMBERS) if option not in ("--link-cost", "--levels")
                      else CLI_BAD[key])
    d = scratch(fuzz_dir)
    if command == "evolve":
        extra = ["--executor", "process"] if option == "--workers" else []
        if option != "--generations":
            extra += ["--generations", "1"]
        argv = ["evolve", option, value, *extra, "--out", d / "run", "--quiet"]
    elif command == "run":
        argv = ["run", genotype_file, option, value]
    elif command == "curriculum":
        argv = ["curriculum", "--tasks", "obstacle-avoidance", option, value, "--out", d / "run"]
    else:
        argv = ["replay", finished_run / "episodes" / "gen-0000.mcap", option, value, "--save", d / "x.rrd"]
    judge("CLI numbers", argv, protect=[genotype_file, finished_run], absent=[d / "run", d / "x.rrd"])


# ---------------------------------------------------------------------------- episode files

def _bomb(declared: int, compression: str, payload: bytes) -> bytes:
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, DataEnd, Footer, Header

    from rig.record.mcap_io import MAGIC
    b = RecordBuilder()
    Header(profile="", library="fuzz").write(b)
    Chunk(compression=compression, data=payload, message_start_time=0, message_end_time=0, uncompressed_crc=0,
          uncompressed_size=declared).write(b)
    DataEnd(data_section_crc=0).write(b)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(b)
    return MAGIC + b.end() + MAGIC


@st.composite
def damaged_episode_file(draw, data: bytes):
    """(bytes, must it be refused?)"""
    kind = draw(st.sampled_from(["flip", "flip", "cut", "bomb", "junk", "empty"]))
    if kind == "flip":
        b = bytearray(data)
        for _ in range(draw(st.integers(1, 8))):
            b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
        return bytes(b), False
    if kind == "cut":
        return data[: draw(st.integers(0, len(data) - 1))], False
    if kind == "bomb":
        comp = draw(st.sampled_from(["zstd", "lz4", "", "brotli"]))
        payload = draw(st.binary(min_size=0, max_size=64))
        declared = draw(st.one_of(st.integers(1 << 30, 1 << 62), st.integers(300 * 64 + (70 << 10), 1 << 29)))
        return _bomb(declared, comp, payload), True
    if kind == "junk":
        return b"\x89MCAP0\r\n" + draw(JUNK), False
    return b"", True


@fuzz_settings(150)
@given(data=st.data())
def test_fuzz_episode_files(judge, fuzz_dir, finished_run, data):
    original = (finished_run / "episodes" / "gen-0001.mcap").read_bytes()
    blob, must_refuse = data.draw(damaged_episode_file(original))
    d = scratch(fuzz_dir)
    f = d / "gen-0001.mcap"
    f.write_bytes(blob)
    best = data.draw(st.booleans())
    judge("episode files", ["replay", f, *(["--best"] if best else []), "--save", d / "out.rrd"], protect=[f],
          may_accept=not must_refuse, absent=[d / "out.rrd"] if must_refuse else [], note=blob[:120])


# ---------------------------------------------------------------------------- a few through a real process

@fuzz_settings(3)
@given(text=st.sampled_from(['wall_height = 0.5\n[arena]\nshape = "rectangle"\nwidth = 0.1\ndepth = 9\n',
                             'wall_height = 0.5\n[arena]\nradius = 1.0\n[[objects]]\nkind = "cylinder"\nx = 40.0\nradius = 0.1\n',
                             "x = " + "[" * 5000 + "]" * 5000]))
def test_fuzz_scenes_through_a_subprocess(fuzz_dir, text):
    d = scratch(fuzz_dir)
    (d / "s.toml").write_text(text)
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "evolve", "--scene", "s.toml",
                        "--generations", "1", "--out", "run"], capture_output=True, text=True, cwd=d, timeout=120,
                       env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (d / "run").exists()
