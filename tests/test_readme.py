"""The README's examples work as written: the simulated gantry's calibration, step by step,
with the bench's mirror parameters as the README states them."""

import math
import re
import shlex
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
RIG = [sys.executable, "-c", "from rig.cli import main; main()"]


def _commands(prefix: str) -> list[list[str]]:
    blocks = re.findall(r"```bash\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    return [shlex.split(line.split("#")[0]) for b in blocks for line in b.splitlines() if line.startswith(prefix)]


def test_the_readme_states_the_simulated_benchs_true_mirror():
    from sim.gantry import MirrorGeometry

    g = MirrorGeometry()
    mirror = _commands("rig calibrate mirror --camera sim://")
    assert len(mirror) == 1
    args = mirror[0]
    assert float(args[args.index("--half-angle") + 1]) == round(math.degrees(g.half_angle), 3)
    assert float(args[args.index("--focal-px") + 1]) == g.focal_px
    text = README.read_text(encoding="utf-8")
    assert f"{g.width} × {g.height} camera" in text and f"rim {g.rim_radius_mm:g} mm" in text


def test_the_readmes_simulated_gantry_calibration_runs_as_written(tmp_path):
    steps = _commands("rig calibrate ")
    steps = [s for s in steps if any(a.startswith(("sim://", "mockgrbl://", "mocktouch://")) for a in s)]
    assert [s[2] for s in steps] == ["mirror", "gantry", "touch", "brightness"]
    for s in steps:
        r = subprocess.run(RIG + s[1:], capture_output=True, text=True, timeout=120, cwd=tmp_path)
        assert r.returncode == 0, (s, r.stderr)
    assert r.stdout.splitlines()[-1].startswith("complete:")
    assert (tmp_path / "bench.toml").exists() and (tmp_path / "bench-mirror.png").exists()
