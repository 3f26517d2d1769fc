"""``rig transfer`` on the simulated gantry: zero gap where the backends must agree, and an
injected receptor offset found in the eyes ingredient and nowhere else."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

from controller import NetworkParams
from evolution.fitness import e1_distance, e3_distance_centre
from evolution.genotype import Genotype, genotype_to_json
from evolution.tasks import Task
from evolution.transfer import INGREDIENTS, decompose, trial_specs, transfer
from rig.check import check_rig
from rig.cli import cli
from rig.commands.mock_gantry import gantry_calibration
from rig.commands.transfer import open_backends
from rig.gantry.calibration import BrightnessCalibration
from rig.interface import RobotParams
from rig.scene import cylinder

ROBOT, NETWORK = RobotParams(), NetworkParams()


def gene(kind: int, source: int, target: int) -> str:
    return f"{kind:02b}{source:05b}{target:05b}"


STILL = Genotype(gene(0, 0, 6), "00110010")                       # one silent gene: never moves
STRAIGHT = Genotype(gene(1, 6, 6) + gene(1, 8, 8), "00110010")   # S1 and S3 jam on: both wheels full ahead
LOOKING = Genotype(gene(1, 10, 6) + gene(1, 8, 8), "00110010")   # left wheel driven by the left eye, α = π/4

# starts near the centre, so 30 steps at full speed never reach a wall: open space
OPEN = Task("open", "open space", "cylinder", lambda poses, scene: e3_distance_centre(poses, None, scene.arena.inscribed()),
            0.0, start_region=(-0.1, -0.1, 0.1, 0.1))
# the same starts scored by distance only (E1): brighter eyes drive the left wheel faster, so farther
OPEN_E1 = dataclasses.replace(OPEN, score_fn=lambda poses, scene: e1_distance(poses, None, scene.arena.inscribed()))


def _backends(bench, calibration=None, trials=6):
    cal = calibration or gantry_calibration(f"mockgrbl://{bench.name}", f"sim://{bench.name}", None)
    return open_backends(f"mockgrbl://{bench.name}", f"sim://{bench.name}", cal, None, cylinder(), motor_noise=0.0,
                         mode="stepped", seed=1, trials=trials, robot=ROBOT)


def test_a_robot_standing_still_shows_no_gap_and_no_parting(make_bench, tmp_path):
    b = make_bench()
    g = tmp_path / "still.json"
    g.write_text(genotype_to_json(STILL))
    out = tmp_path / "t.json"
    r = CliRunner().invoke(cli, ["transfer", str(g), "--trials", "3", "--steps", "15", "--port", f"mockgrbl://{b.name}",
                                 "--camera", f"sim://{b.name}", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "never part" in r.output
    rec = json.loads(out.read_text())[0]
    # the sim's arc arithmetic leaves a still robot within 1e-17 m of its start: zero within rounding
    assert np.allclose(rec["sim"], 0, atol=1e-12) and np.allclose(rec["gantry"], 0, atol=1e-12)
    assert abs(rec["gap"]["diff"]) < 1e-12 and rec["gap"]["half_width"] < 1e-12 and rec["parting"] == [-1, -1, -1]


def test_a_straight_run_through_open_space_has_a_gap_within_noise(make_bench):
    gantry, make = _backends(make_bench(), trials=8)
    try:
        tr = transfer(make, STRAIGHT, cylinder(), trial_specs(8, 3), steps=30, fitness="e3", robot=ROBOT,
                      network=NETWORK, task=OPEN)
    finally:
        gantry.close()
    gap = tr.gap
    assert gap.mean_a > 1.0                                     # it did run
    assert not gap.excludes_zero and abs(gap.diff) < 0.03 * gap.mean_a
    far = np.hypot(*(tr.sim.poses[:, -1, :2] - tr.sim.poses[:, 0, :2]).T)
    assert far.min() > 0.4                                      # 30 steps at about full speed, nowhere near a wall
    # the paths agree to within wheel and heading noise: a few cm after 0.5 m
    end = np.hypot(*(tr.sim.poses[:, -1, :2] - tr.gantry.poses[:, -1, :2]).T)
    assert np.median(end) < 0.05


def _decompose(bench, calibration=None):
    gantry, make = _backends(bench, calibration)
    try:
        return decompose(make, LOOKING, cylinder(), trial_specs(6, 1), steps=30, fitness="e1", robot=ROBOT,
                         network=NETWORK, task=OPEN_E1)
    finally:
        gantry.close()


def test_an_injected_receptor_offset_shows_in_the_eyes_ingredient_and_nowhere_else(make_bench):
    b = make_bench()
    cal = gantry_calibration(f"mockgrbl://{b.name}", f"sim://{b.name}", None)
    # a brightness calibration 20 grey levels low: every receptor reads about +20/210 = +0.095 high
    bad = dataclasses.replace(cal, brightness=BrightnessCalibration(cal.brightness.dark - 20, cal.brightness.bright - 20))
    base, off = _decompose(b), _decompose(b, bad)
    eyes = frozenset({"eyes"})
    assert abs(base.runs[eyes].receptor_diff.mean()) < 0.02
    assert 0.06 < off.runs[eyes].receptor_diff.mean() < 0.1
    for d in (base, off):   # the shares add up to the gap, trial by trial
        total = sum(d.shapley(i) for i in INGREDIENTS)
        assert np.allclose(total, d.runs[frozenset(INGREDIENTS)].scores - d.runs[frozenset()].scores)
    assert not base.share("eyes").excludes_zero
    assert off.share("eyes").excludes_zero and off.share("eyes").diff > 0
    for i in ("motion", "touch"):
        assert not off.share(i).excludes_zero, i
        assert off.into_sim(i) == base.into_sim(i), i        # runs without the camera are untouched
    assert not off.gap.excludes_zero or off.gap.diff > 0


def test_transfer_refuses_a_run_without_a_champion_and_too_few_trials(tmp_path):
    (tmp_path / "run").mkdir()
    r = CliRunner().invoke(cli, ["transfer", str(tmp_path / "run")])
    assert r.exit_code != 0 and "best.json" in str(r.exception or r.output)
    g = tmp_path / "g.json"
    g.write_text(genotype_to_json(STILL))
    r = CliRunner().invoke(cli, ["transfer", str(g), "--trials", "1"])
    assert r.exit_code == 2 and "--trials" in r.output


@pytest.mark.parametrize("from_gantry", [{"eyes"}, {"motion"}, {"touch"}, {"motion", "touch"}], ids=str)
def test_every_composed_rig_passes_the_rig_conformance_check(make_bench, from_gantry):
    gantry, make = _backends(make_bench(), trials=1)
    try:
        rig = make(frozenset(from_gantry))
        assert "determinism" in check_rig(rig, steps=6)
    finally:
        gantry.close()


def test_a_genotype_is_transferred_under_the_wall_response_d_point_and_lattice_it_was_evolved_with(tmp_path):
    """A run's config (or a best.json's own) names its sim reading; a run from before the
    readings were settings ran with the mirror, the body centre and no pose lattice."""
    import json

    from rig.commands.transfer import _setting, resolve

    new, old = tmp_path / "new", tmp_path / "old"
    for d, extra in ((new, 'wall_response = "reflect"\ndistance_point = "axle"\npose_grid = true\n'), (old, "")):
        d.mkdir()
        (d / "best.json").write_text("{}")
        (d / "config.toml").write_text(f'[experiment]\nfitness = "e3"\n{extra}')
    assert _setting(resolve(new)[1], new / "best.json") == ("reflect", "axle", True)
    assert _setting(resolve(old)[1], old / "best.json") == ("mirror", "centre", False)
    g = tmp_path / "g.json"
    g.write_text(json.dumps({"info": {"config": {"experiment": {"wall_response": "reflect"}}}}))
    assert _setting(None, g) == ("reflect", "centre", False)
