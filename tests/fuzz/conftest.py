"""Fixtures of the fuzz suite (the harness is ``fuzzkit``, the strategies ``fuzz_strategies``)."""

import json
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # tests import in importlib mode: make the helpers importable

from fuzzkit import REPORT, Judge  # noqa: E402


@pytest.fixture(scope="session")
def judge():
    j = Judge()
    yield j
    if REPORT:
        Path(REPORT).write_text(json.dumps({"counts": j.counts, "samples": j.samples}, indent=1, default=int))


@pytest.fixture(scope="session")
def fuzz_dir():
    d = Path(tempfile.mkdtemp(prefix="toytown-fuzz-"))
    yield d
    shutil.rmtree(d, ignore_errors=True)



@pytest.fixture(scope="session")
def genotype_file(fuzz_dir):
    """A sound genotype: what `rig run` is given when the scene or a number is the damaged input."""
    p = fuzz_dir / "sound-genotype.json"
    p.write_text(json.dumps({"format": "toytown-genotype/1", "network": "011000010110" * 6, "optics": "01100101",
                             "blind": False}))
    return p


@pytest.fixture(scope="session")
def finished_run(fuzz_dir, judge):
    """A small finished run (3 generations, every episode recorded) to damage copies of."""
    run = fuzz_dir / "finished-run"
    code, out, err, crash, _ = judge.call(["evolve", "--population", "3", "--trials", "2", "--steps", "4",
                                           "--generations", "3", "--out", run, "--quiet"])
    assert code == 0 and crash is None, err
    return run
