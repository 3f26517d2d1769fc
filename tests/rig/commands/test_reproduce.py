"""`rig reproduce --quick --ablate`: every condition runs under each setting; the reports carry a verdict per claim."""

import subprocess
import sys

from evolution.reproduce import CONDITIONS, Plan, ablation_settings
from evolution.report import VERDICTS


def test_quick_reproduce_with_an_ablation_runs_every_condition_per_setting_and_reports_each_claim(tmp_path):
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "reproduce", "--quick",
                        "--ablate", "crossover_framing", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    want = sorted(f"{c}-seed{s}" for c in CONDITIONS for s in (1, 2))
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == want
    alt = tmp_path / "ablation" / "crossover_framing-bit"
    assert sorted(p.name for p in (alt / "runs").iterdir()) == want
    assert 'crossover_framing = "bit"' in (alt / "runs" / "e3-sighted-seed1" / "config.toml").read_text()
    report = (tmp_path / "report.md").read_text()
    assert "Smoke test" in report
    verdicts = [ln for ln in report.splitlines() if ln in {f"**{v}.**" for v in VERDICTS}]
    assert len(verdicts) == 12
    assert "permutation test p =" in report and "Comparisons the paper does not make" in report
    for line in report.splitlines():
        if line.startswith("![") and "](" in line:
            assert (tmp_path / line.split("](")[1].rstrip(")")).exists()
    table = (tmp_path / "ablation" / "report.md").read_text()
    assert "| claim | default | crossover_framing=bit | differs from the default under |" in table
    assert sum(ln.startswith("| E") for ln in table.splitlines()) >= 12
    assert (tmp_path / "analysis.csv").read_text().count("\n") == 1 + len(want)
    assert "headline:" in r.stdout and "ablation:" in r.stdout


def test_an_ablation_is_the_default_then_each_other_value_of_each_choice():
    s = ablation_settings(["wall_response", "crossover_framing"])
    assert s == [(), (("wall_response", "mirror"),), (("crossover_framing", "bit"),)]
    assert Plan(settings=s[1]).experiment("e3-sighted", 1).wall_response == "mirror"


def test_reproduce_refuses_an_unknown_choice_in_one_line():
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "reproduce", "--ablate", "colour"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "unknown choice" in r.stderr and "Traceback" not in r.stderr
