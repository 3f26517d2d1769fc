"""``reports/scripts/neighbours.py``: a shape champion's one-bit neighbourhood, scored."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import neighbours  # noqa: E402
import spin_probe  # noqa: E402

RUNS = ROOT / "reports" / "curriculum" / "runs"
BEST = RUNS / "paired-grouped1-side-eyes-travel-held-common-pop60-onbest-to1500-triangle-not-square-s3" / "run" / "best.json"


def _small():
    """A two-gene champion: a silent gene (eye 0 -> S1 were it expressed) and a normal link eye 0 -> S3."""
    from controller import NetworkParams
    from evolution.genotype import Genotype
    g, *_ = spin_probe.setting(BEST)
    silent = "00" + "01010" + "00110"        # kind 00: no link
    normal = "01" + "01010" + "01000"        # eye 0 (address 10) -> S3 (address 8)
    return Genotype(silent + normal, g.optics, framing=g.framing), NetworkParams()


def test_every_neighbour_differs_from_the_champion_in_one_network_bit_in_bit_order():
    g, _ = _small()
    ns = neighbours.flips(g)
    assert len(ns) == len(g.network) == 24
    for i, h in enumerate(ns):
        diff = [k for k, (a, b) in enumerate(zip(g.network, h.network)) if a != b]
        assert diff == [i] and h.optics == g.optics


def test_a_flip_that_leaves_the_decoded_network_as_it_was_or_repeats_an_earlier_one_is_not_run():
    g, params = _small()
    kept, where = neighbours.distinct(g, neighbours.flips(g), params)
    # bit 0 turns the silent gene into a link (kind 10); bit 1 makes the same link (kind 01): a repeat
    assert 0 in where and 1 not in where
    # the silent gene's address bits (2..11) change nothing that is expressed
    assert not set(range(2, 12)) & set(where)
    # every bit of the expressed gene changes its link (kind 01 -> 11 is a veto; 01 -> 00 removes it)
    assert set(range(12, 24)) <= set(where)
    assert len(kept) == len(where)
    keys = {neighbours._key(h, params) for h in kept} | {neighbours._key(g, params)}
    assert len(keys) == len(kept) + 1


def test_genotypes_scored_together_share_their_trials_so_one_scored_twice_scores_alike(monkeypatch):
    g = spin_probe.setting(BEST)
    monkeypatch.setattr(neighbours, "CHUNK", 8)    # two genotypes in two rigs of 8 trials each
    a, b = neighbours.score([g[0], g[0]], g, 8, 9500)
    np.testing.assert_array_equal(a["worsts"], b["worsts"])
    assert a["spin"] == b["spin"] and len(a["worsts"]) == 2
    scores, _ = spin_probe.trials(BEST, 8, 9500)
    np.testing.assert_allclose(a["worsts"], scores.reshape(-1, 4).min(axis=1))   # rig run's own trials


def test_each_genotype_of_a_rig_is_scored_as_itself_wherever_it_stands_in_the_batch():
    g = spin_probe.setting(BEST)
    other, _ = _small()
    x = neighbours.score([g[0], other], g, 8, 9500)       # each genotype is scored as itself, wherever it stands
    y = neighbours.score([other, g[0]], g, 8, 9500)
    np.testing.assert_array_equal(x[0]["worsts"], y[1]["worsts"])
    np.testing.assert_array_equal(x[1]["worsts"], y[0]["worsts"])
    assert not np.array_equal(x[0]["worsts"], x[1]["worsts"])


def test_the_summary_counts_the_neighbours_above_below_and_spinning():
    base = {"level": 100.0, "spin": 5.0}
    scored = [{"level": 120.0, "spin": 5.0, "worsts": [120.0]}, {"level": 100.0, "spin": 14.9, "worsts": [100.0]},
              {"level": 20.0, "spin": 15.0, "worsts": [20.0]}, {"level": 90.0, "spin": 60.0, "worsts": [90.0]},
              {"level": 20.0, "spin": 15.0, "worsts": [20.0]}]
    assert neighbours.behaviours(scored) == [0, 1, 2, 3]      # the fifth behaves as the third
    lines = neighbours.summary(base, scored, flipped=10, neutral=5)
    assert lines[0] == ("10 one-bit neighbours: 5 decode to the champion's network or an earlier neighbour's; "
                        "5 scored, 1 above the champion's 100.0 on these trials, 3 below, 1 level with it; "
                        "4 distinct behaviours on these trials")
    assert lines[2].startswith("  3 spin at least 10 points more than the champion: 60 % at 90.0, 15 % at 20.0")
    assert len(lines) == 3          # a champion that hardly spins has no spin to lose
    spinner = {"level": 100.0, "spin": 40.0}
    lines = neighbours.summary(spinner, scored, flipped=10, neutral=5)
    assert lines[2] == "  1 spin at least 10 points more than the champion: 60 % at 90.0"
    assert lines[3] == ("  4 spin at least 10 points less than the champion: 5 % at 120.0, 15 % at 100.0, "
                        "15 % at 20.0, 15 % at 20.0")


def test_bad_command_lines_end_in_one_line_and_a_non_zero_exit(tmp_path, script):
    def run(*args):
        return script("neighbours.py", *args)
    r = run("--confirm-trials", "6", str(BEST))
    assert r.returncode == 2 and "--confirm-trials must be a multiple of 4" in r.stderr.strip().splitlines()[-1]
    r = run(str(tmp_path / "nothing.json"))
    assert r.returncode == 2 and "no such genotype file" in r.stderr.strip().splitlines()[-1]
    r = run("--trials", "8", str(RUNS / "onbest-wander-gantry-s1" / "03-follow-target" / "best.json"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "not a triangle-not-square genotype" in lines[0]


def test_the_second_step_counts_two_flip_genotypes_that_spin_and_score_above_the_champion(monkeypatch, capsys):
    import argparse
    g, params = _small()

    def fake(genotypes, setting, n, seed):      # a made-up landscape: ones count, spin is bit 0
        return [{"level": float(h.network.count("1")), "spin": 20.0 if h.network[0] == "1" else 0.0,
                 "worsts": np.array([h.network.count("1"), int(h.network, 2)])} for h in genotypes]

    monkeypatch.setattr(neighbours, "score", fake)
    base, *scored = fake([g], None, 8, 1) + fake(neighbours.distinct(g, neighbours.flips(g), params)[0], None, 8, 1)
    ones, bits = neighbours.distinct(g, neighbours.flips(g), params)
    setting = (g, None, None, params)
    found = neighbours.second_step(g, base, ones, bits, scored, setting, argparse.Namespace(second=1, trials=8, seed=1))
    assert [b for b, s in zip(bits, scored) if s["spin"] >= 10] == [0]       # the one spinner: bit 0 set
    assert found and all(h.network[0] == "1" and h.network.count("1") > g.network.count("1") for h, _, _ in found)
    assert all(label.startswith("bits 0 and ") for _, label, _ in found)
    assert g.network not in {h.network for h, _, _ in found}                # flipping bit 0 back is the champion
    out = capsys.readouterr().out
    assert "second steps, from the 1 best one-bit neighbours that spin:" in out
    assert f"{len(found)} behaviours spin and score above the champion's" in out


def test_write_flips_the_named_bits_and_says_the_file_is_not_an_evolved_genotype(tmp_path, script):
    import json
    d = neighbours.written(BEST, [3, 10])
    src = json.loads(BEST.read_text(encoding="utf-8"))
    assert [i for i, (a, b) in enumerate(zip(src["network"], d["network"])) if a != b] == [3, 10]
    assert d["optics"] == src["optics"] and d["info"]["config"] == src["info"]["config"]
    assert "not an evolved genotype" in d["info"]["what"] and d["info"]["flipped_network_bits"] == [3, 10]
    assert "score" not in d["info"]          # the champion's scores are not this genotype's
    for bad in ([3, 3], [len(src["network"])]):
        with pytest.raises(ValueError):
            neighbours.written(BEST, bad)

    def run(*args):
        return script("neighbours.py", *args)
    out = tmp_path / "two.json"
    assert run("--write", "3,10", "--out", str(out), str(BEST)).returncode == 0
    r = subprocess.run([sys.executable, "-m", "rig", "run", str(out), "--trials", "4"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 0 and "task triangle-not-square over 4 trials" in r.stdout
    before = out.read_text(encoding="utf-8")
    r = run("--write", "5", "--out", str(out), str(BEST))      # an existing file is not overwritten
    assert r.returncode == 1 and "not overwritten" in r.stderr and out.read_text(encoding="utf-8") == before
    r = run("--write", "99999", "--out", str(tmp_path / "x.json"), str(BEST))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "outside the network chromosome" in lines[0]
    assert run("--write", "3", str(BEST)).returncode == 2       # --write without --out


def test_a_path_scores_each_flip_alone_then_both_against_the_champion_on_the_confirming_trials(monkeypatch, capsys):
    g, _ = _small()
    steps, labels = neighbours.path(g, [0, 9])
    diff = [[i for i, (a, b) in enumerate(zip(g.network, h.network)) if a != b] for h in steps]
    assert diff == [[0], [9], [0, 9]] and labels == ["bit 0 alone", "bit 9 alone", "bits 0 and 9"]
    assert all(h.optics == g.optics for h in steps)
    for bad in ([0, 0], [len(g.network)]):
        with pytest.raises(ValueError):
            neighbours.path(g, bad)
    seen = []

    def fake(genotypes, setting, n, seed):      # the ones counted, as a group's worst
        seen.append((len(genotypes), n, seed))
        return [{"level": float(h.network.count("1")), "spin": 0.0,
                 "worsts": np.array([h.network.count("1")] * 2, float)} for h in genotypes]

    monkeypatch.setattr(neighbours, "score", fake)
    monkeypatch.setattr(spin_probe, "setting", lambda path: (g, None, None, None))
    neighbours.main(["--path", "0,9", "--confirm-trials", "16", "--confirm-seed", "7", str(BEST)])
    out = capsys.readouterr().out.splitlines()
    assert seen == [(4, 16, 7)]                 # the champion and the three steps, on the same trials
    ones = g.network.count("1")
    assert out[0].startswith("the path to bits 0 and 9, scored again on 16 trials (seed 7)")
    assert out[1].startswith(f"  bit 0 alone: {ones + 1:.1f}, against the champion +1.0")   # bit 0 is 0
    assert out[3].startswith(f"  bits 0 and 9: {ones + 2 - 2 * int(g.network[9]):.1f}")


def test_a_bad_path_ends_in_one_line_and_a_non_zero_exit(script):
    def run(*args):
        return script("neighbours.py", *args)
    r = run("--path", "3,x", str(BEST))
    assert r.returncode == 2 and "--path takes comma-separated bit numbers" in r.stderr.strip().splitlines()[-1]
    r = run("--path", "3,3", "--confirm-trials", "8", str(BEST))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "a bit named twice" in lines[0]
    r = run("--path", "3", "--write", "3", "--out", "x.json", str(BEST))
    assert r.returncode == 2 and "--write and --path are separate runs" in r.stderr
