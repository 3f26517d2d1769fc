"""Every example in examples/ runs, at its small size (``--quick``), and prints what it promises."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

EXPECT = {
    "drive_simrig.py": r"4 robots, 40 steps .* E3",
    "evaluate_genotype.py": r"fitness \(worst of 2 trials\)",
    "custom_task.py": r"gen 1: best .*\nrun in .*fitness.csv",
    "evolve_with_callback.py": r"3 generations in .*best so far",
    "read_mcap.py": r"/episode/.*\n(.*\n)*8 episodes(.*\n)*best episode g0000",
    "gym_vector_es.py": r"iteration 1: best return .*\(return = E3 fitness: True\)",
}


def test_every_example_is_listed_here():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(EXPECT)


@pytest.mark.parametrize("name", sorted(EXPECT))
def test_the_example_runs_at_its_small_size(name, tmp_path):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), "--quick"], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert re.search(EXPECT[name], r.stdout), r.stdout
