"""`rig reproduce --quick`: every condition runs, and the report states each claim with evidence."""

import subprocess
import sys

from evolution.reproduce import CONDITIONS


def test_quick_reproduce_runs_every_condition_and_writes_a_report_with_a_verdict_per_claim(tmp_path):
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "reproduce", "--quick",
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    runs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert runs == sorted(f"{c}-seed{s}" for c in CONDITIONS for s in (1, 2))
    report = (tmp_path / "report.md").read_text()
    verdicts = [ln for ln in report.splitlines() if ln in ("**held.**", "**did not hold.**", "**partly held.**")]
    assert len(verdicts) == 5
    assert "permutation test p =" in report
    for line in report.splitlines():
        if line.startswith("![") and "](" in line:
            assert (tmp_path / line.split("](")[1].rstrip(")")).exists()
    assert "headline:" in r.stdout
