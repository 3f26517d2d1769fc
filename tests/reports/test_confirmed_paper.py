"""``curriculum_figures.confirmed_paper_section``: the paper succession judged on trials of its own,
beside the committed succession, seed for seed."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import curriculum_figures  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"


def _copy(src: Path, dst: Path, change) -> None:
    dst.mkdir(parents=True)
    rec = json.loads((src / "curriculum.json").read_text())
    for st in rec["stages"]:
        change(st)
    (dst / "curriculum.json").write_text(json.dumps(rec))


def test_each_task_is_counted_with_its_refused_tries_and_set_against_the_committed_seeds(tmp_path):
    committed = {s: RUNS / f"incremental-paper-s{s}" for s in (1, 2)}
    for s, src in committed.items():
        shutil.copytree(src, tmp_path / src.name, ignore=shutil.ignore_patterns("*.csv", "*.json", "*.toml"))
        shutil.copy(src / "curriculum.json", tmp_path / src.name / "curriculum.json")

    def judged(seed):
        def change(st):
            st.update(level_rule="best", level_trials=128)
            if st["task"] == "wander":          # seed 1 reaches wander, seed 2 is refused twice and does not
                st["reached_at"] = 3 if seed == 1 else None
                st["unconfirmed"] = 0 if seed == 1 else 2
            else:
                st["reached_at"], st["unconfirmed"] = None, 0
        return change

    for s, src in committed.items():
        _copy(src, tmp_path / f"confirmed-paper-s{s}", judged(s))
    lines = curriculum_figures.confirmed_paper_section(tmp_path)
    assert lines[0] == "## Succession `paper` with each level judged on trials of its own"
    assert "`best` rule on 128 fresh trials" in lines[2]
    wander = next(x for x in lines if x.startswith("- `wander`:"))
    assert wander.startswith("- `wander`: 1 of 2 reached the level within 40 generations")
    assert "2 tries refused" in wander
    base = [json.loads((committed[s] / "curriculum.json").read_text())["stages"][0]["reached_at"] for s in (1, 2)]
    assert f"against {sum(r is not None and r < 40 for r in base)} of 2 for the committed succession" in wander
    dyn = next(x for x in lines if x.startswith("- `dynamic-world`:"))
    assert dyn.startswith("- `dynamic-world`: 0 of 2 reached") and "0 tries refused" in dyn
    rows = [x for x in lines if x.startswith("| 1 |") or x.startswith("| 2 |")]
    assert len(rows) == 2 and rows[0].split(" | ")[1] == "3" and rows[1].split(" | ")[1] == "—"
    assert curriculum_figures.confirmed_paper_section(tmp_path / "none") == []


def test_an_extended_stage_s_saved_best_is_scored_on_new_trials_beside_its_reach(tmp_path):
    src = RUNS / "extended-triangle-not-square-s1"
    dst = tmp_path / src.name
    dst.mkdir()
    for name in ("fitness.csv", "extended.json", "best.json"):
        shutil.copy(src / name, dst / name)
    lines = curriculum_figures.extended_section(tmp_path)
    assert "Reached as the curriculum judges: 0 of 1." in lines[4] and "interval wholly above it in 0 of 1" in lines[4]
    row = next(x for x in lines if x.startswith("| 1 |"))
    again = curriculum_figures._extended_again(dst)
    assert row.endswith(f"| {again.mean:.3g} [{again.lo:.3g}, {again.hi:.3g}] |") and again.hi < 175
    plain = curriculum_figures.extended_section(tmp_path, again=False)
    assert not any("new trials" in x for x in plain) and next(x for x in plain if x.startswith("| 1 |")).count("|") == 7
