"""``curriculum_report.py from-champion``: new runs whose generation 0 is copies of one saved best."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import curriculum_report  # noqa: E402

TASK = "triangle-not-square"


def _arm(tmp_path, monkeypatch, seed: int = 6) -> Path:
    """A regrouped shape stage (``PREFIX-TASK-sSEED`` with its grouped.json and run/best.json) of
    two generations, four robots, in ``tmp_path``, which stands for the runs folder."""
    from evolution.config import Experiment
    from evolution.curriculum import Curriculum
    from evolution.executors import LocalExecutor

    monkeypatch.setattr(curriculum_report, "RUNS", tmp_path)
    src = tmp_path / f"tolevel-wander-gantry-s{seed}"
    base = Experiment(seed=seed, record="none", population=4, steps=20, trials=2, genetic_receptors=True,
                      initial_genes=24)
    Curriculum.plan(src, ["approach-target", TASK], base, budget=1, levels=[1e9, 1e9], level_trials=0).run(
        LocalExecutor())
    curriculum_report._regroup((src, TASK, 2, 1, 8, "best", False, "side", True, False, "count", True))
    arm = tmp_path / f"paired-grouped1-side-eyes-held-common-onbest-{TASK}-s{seed}"
    assert (arm / "run" / "best.json").is_file()
    return arm


def _gen0(run: Path) -> list[tuple]:
    with open(run / "population.csv") as f:
        return [(r["hidden"], r["links"], r["receptors"], r["fitness"]) for r in csv.DictReader(f)
                if r["generation"] == "0"]


def test_generation_0_is_copies_of_the_saved_best_in_its_own_setting_but_the_seed_and_budget(tmp_path, monkeypatch):
    from evolution.config import stored_experiment
    from evolution.genotype import load_genotype
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    arm = _arm(tmp_path, monkeypatch)
    best = load_genotype(arm / "run" / "best.json")
    info = json.loads((arm / "run" / "best.json").read_text())["info"]
    started = []
    real_start = Evolution.start
    monkeypatch.setattr(Evolution, "start", lambda self, population=None: started.append(population)
                        or real_start(self, population))
    dst = tmp_path / f"clones-{TASK}-s6-r3"
    line = curriculum_report._from_champion((arm, dst, TASK, 2, 3))
    assert line.startswith(dst.name) and "2 generations" in line
    assert len(started) == 1 and started[0] == [best] * 4          # four copies of the one best
    rows = _gen0(dst / "run")
    assert len(rows) == 4 and len(set(rows)) == 1                   # the same robot on common trials, four times
    ev = Evolution.resume(RunDir(dst / "run"), get_task(TASK).scene)
    ev.close()
    want = stored_experiment(info["config"]["experiment"], "best").replace(seed=6003, generations=2, record="none")
    assert ev.exp == want and ev.exp.seed == curriculum_report.clone_seed(6, 3)
    rec = json.loads((dst / "grouped.json").read_text())
    source = json.loads((arm / "grouped.json").read_text())
    assert rec["from_champion"] == {"folder": arm.name, "generation": info["generation"],
                                    "individual": info["individual"]}
    assert (rec["replicate"], rec["run_seed"], rec["generations"], rec["unconfirmed"]) == (3, 6003, 2, 0)
    assert (rec["level_rule"], rec["level_trials"]) == (source["level_rule"], source["level_trials"]) == ("best", 8)


def test_replicates_differ_and_a_replicate_resumed_to_a_longer_budget_goes_on_as_one_run(tmp_path, monkeypatch):
    arm = _arm(tmp_path, monkeypatch)
    one, two, again = (tmp_path / f"clones-{TASK}-s6-r{r}" for r in ("1", "2", "1b"))
    curriculum_report._from_champion((arm, one, TASK, 3, 1))
    curriculum_report._from_champion((arm, two, TASK, 3, 2))
    curriculum_report._from_champion((arm, again, TASK, 1, 1))
    line = curriculum_report._from_champion((arm, again, TASK, 3, 1))   # resumed, its budget grown
    assert "3 generations" in line

    def rows(d):
        with open(d / "run" / "fitness.csv") as f:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]
    assert rows(again) == rows(one) and len(rows(one)) == 3
    assert rows(two) != rows(one)                                    # another run seed, another run
    assert json.loads((again / "grouped.json").read_text())["generations"] == 3


def test_an_arm_without_saved_bests_is_refused_in_one_line_and_nothing_is_made(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(curriculum_report, "RUNS", tmp_path)
    (tmp_path / f"arm-{TASK}-s2" / "run").mkdir(parents=True)
    with pytest.raises(SystemExit) as e:
        curriculum_report.main(["from-champion", "arm", "clones", TASK, "5", "--seeds", "2"])
    assert "no run/best.json or grouped.json" in str(e.value) and f"arm-{TASK}-s2" in str(e.value)
    with pytest.raises(SystemExit) as e:
        curriculum_report.main(["from-champion", "none", "clones", TASK, "5"])
    assert "no runs" in str(e.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"arm-{TASK}-s2"]


def test_the_replicates_are_scored_against_their_champion_on_the_same_trials(tmp_path, monkeypatch):
    import from_champion
    import neighbours

    arm = _arm(tmp_path, monkeypatch)
    for r in (2, 1, 10):
        curriculum_report._from_champion((arm, tmp_path / f"clones-{TASK}-s6-r{r}", TASK, 1, r))
    reps = from_champion.replicates(tmp_path / f"clones-{TASK}-s6")
    assert [d.name[-3:] for d in reps] == ["-r1", "-r2", "r10"]           # in replicate order
    champion = from_champion.champion_of(reps)
    assert champion == arm / "run" / "best.json"
    seen = []
    real = neighbours.score
    monkeypatch.setattr(neighbours, "score", lambda gs, s, n, seed: seen.append((len(gs), n, seed)) or real(gs, s, n, seed))
    lines = from_champion.table(champion, reps, 8, 5)
    assert seen == [(4, 8, 5)]                  # the champion and the three bests, together, on one draw
    assert lines[0].startswith(f"{champion}: the champion ") and len(lines) == 5
    assert all(line.startswith(f"  clones-{TASK}-s6-r") and "1 generations, level not reached" in line
               for line in lines[1:4])
    assert lines[4].startswith("found a spin above the champion: ") and lines[4].endswith(
        "reached the level: 0 of 3 [0 %, 56 %]")
    (reps[0] / "grouped.json").write_text(json.dumps(json.loads((reps[0] / "grouped.json").read_text())
                                                     | {"from_champion": {"folder": "another"}}))
    with pytest.raises(ValueError, match="different champions"):
        from_champion.champion_of(reps)


def test_a_spin_is_found_only_above_the_champion_and_spinning_more_by_the_margin():
    import from_champion
    from neighbours import SPINS
    base = {"spin": 5.0}
    assert from_champion.found_spin(base, {"spin": 5.0 + SPINS}, 0.1)
    assert not from_champion.found_spin(base, {"spin": 5.0 + SPINS - 0.1}, 10.0)
    assert not from_champion.found_spin(base, {"spin": 60.0}, 0.0)
    assert from_champion.differing_bits("0110", "0011") == 2 and from_champion.differing_bits("01", "011") is None


def test_the_script_refuses_a_missing_set_in_one_line(tmp_path, script):
    r = script("from_champion.py", str(tmp_path / "none"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "no replicates" in lines[0]
    r = script("from_champion.py", "--trials", "6", "x")
    assert r.returncode == 2 and "--trials must be a multiple of 4" in r.stderr


def test_carriers_count_the_flipped_bits_in_networks_of_the_champions_length_only():
    import from_champion
    from evolution.genotype import Genotype
    champion = "000000"
    pop = [Genotype(n, "0" * 8) for n in ("100000", "101000", "001000", "100001", "1000000", "000000")]
    assert from_champion.carriers(pop, champion, [0, 2, 5]) == (5, [3, 2, 1], 2)   # the 7-bit one left out


def test_a_trace_makes_the_replicate_again_counts_its_carriers_and_says_whether_it_is_the_committed_run(
        tmp_path, monkeypatch):
    import from_champion

    arm = _arm(tmp_path, monkeypatch)
    rep = tmp_path / f"clones-{TASK}-s6-r4"
    curriculum_report._from_champion((arm, rep, TASK, 3, 4))
    seen = []
    real = from_champion.carriers
    monkeypatch.setattr(from_champion, "carriers", lambda p, c, b: seen.append(len(p)) or real(p, c, b))
    lines = from_champion.trace(rep, [0, 1, 2], every=1)
    assert seen == [4, 4, 4]                                   # each generation's bred population, four robots
    assert [line.split(":")[0].strip() for line in lines[1:4]] == ["1", "2", "3"]
    assert all("; 0 with another: " in line for line in lines[1:4])
    assert lines[-1].startswith("the run made again is the committed one")
    rows = (rep / "run" / "fitness.csv").read_text().splitlines()
    (rep / "run" / "fitness.csv").write_text("\n".join(rows[:-1] + [rows[-1].replace(",", ",9", 1)]) + "\n")
    assert from_champion.trace(rep, [0, 1], every=5)[-1].startswith("the run made again differs")
    with pytest.raises(ValueError, match="outside the champion's network"):
        from_champion.trace(rep, [0, 10 ** 6], every=5)


def test_seeds_are_ranges_single_seeds_or_several_comma_separated():
    assert curriculum_report._seeds("1-8") == list(range(1, 9))
    assert curriculum_report._seeds("7") == [7]
    assert curriculum_report._seeds("1,2,4-6,8") == [1, 2, 4, 5, 6, 8]


def test_replicates_with_another_mutation_rate_run_and_record_it_and_none_keeps_the_best_s(tmp_path, monkeypatch):
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from evolution.tasks import get_task

    arm = _arm(tmp_path, monkeypatch)
    two, one = tmp_path / f"clones-mut2-{TASK}-s6-r1", tmp_path / f"clones-{TASK}-s6-r1"
    curriculum_report._from_champion((arm, two, TASK, 2, 1, 2.0))
    curriculum_report._from_champion((arm, one, TASK, 2, 1))
    exps, pops = [], []
    for d in (two, one):
        ev = Evolution.resume(RunDir(d / "run"), get_task(TASK).scene)
        ev.close()
        exps.append(ev.exp)
        pops.append(ev.population)
    assert (exps[0].mutation, exps[1].mutation) == (2.0, 1.0)
    assert exps[0].replace(mutation=1.0) == exps[1]                  # nothing else differs
    assert json.loads((two / "grouped.json").read_text())["mutation"] == 2.0
    assert "mutation" not in json.loads((one / "grouped.json").read_text())
    assert _gen0(two / "run") == _gen0(one / "run")                   # the same copies, the same trials
    assert [g.network for g in pops[0]] != [g.network for g in pops[1]]  # but bred differently, the seed the same
