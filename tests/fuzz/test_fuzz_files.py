"""Fuzzing the files a user hands `rig`: scenes, genotypes, experiment configs, calibrations.

Each example writes one malformed file and runs the command that reads it; see ``fuzzkit``
for what is asserted (refused, one line, no traceback, no hang, nothing written).
"""

import json
import math

from fuzz_strategies import (DEEP, DEEP_TOML, DROP, JUNK, NON_FINITE, WRONG_TYPES, bad_int, bad_number, damaged,
                             deep_json, deep_toml)
from fuzzkit import fuzz_settings, scratch, to_toml
from hypothesis import given
from hypothesis import strategies as st

from evolution.config import Experiment
from rig.gantry.calibration import Calibration, calibration_to_table
from rig.scene import load_scene
import datetime as dt

# ---------------------------------------------------------------------------- scenes

SCENE = load_scene("moving-object").to_dict()   # a circle with a moving cylinder and marks
ROOM = load_scene("maze").to_dict()             # a rectangle with walls
BOXES = load_scene("obstacles").to_dict()


def _object_bad(scene: dict) -> dict:
    bad = {}
    for i, o in enumerate(scene.get("objects", [])):
        p = f"objects.{i}."
        bad[p + "kind"] = st.one_of(st.sampled_from(["sphere", "", "Cylinder"]), WRONG_TYPES)
        for k in ("x", "y"):
            bad[p + k] = bad_number((1.2e1, 1e6), (-1e6, -1.2e1))
        for k in o:
            if (k == "radius" and o["kind"] in ("cylinder", "mark")) or (k in ("width", "depth") and o["kind"] == "box"):
                bad[p + k] = bad_number((-1e6, 0.0), (1e2, 1e307))
            elif k == "thickness":
                bad[p + k] = bad_number((-1e6, 0.0), (1e2, 1e307))
            elif k in ("x2", "y2"):
                bad[p + k] = bad_number((1.3e1, 1e6), (-1e6, -1.3e1))
            elif k in ("brightness", "stripe_brightness"):
                bad[p + k] = bad_number((-1e6, -1e-9), (1.000001, 1e6))
            elif k == "height":
                bad[p + k] = bad_number((-1e6, -1e-9), (1e3, 1e307))
            elif k == "speed":
                bad[p + k] = bad_number((-1e6, -1e-9), (1.01e2, 1e307))
            elif k == "angle":
                bad[p + k] = bad_number((1.01e3, 1e307), (-1e307, -1.01e3))
            elif k == "stripes":
                bad[p + k] = bad_int((-10**6, -1), (1001, 10**18))
            elif k == "path":
                bad[p + k] = st.one_of(WRONG_TYPES.filter(lambda v: v != []), st.sampled_from([[[0.0, 0.0]], [[0, 0, 0], [1, 1]], "x",
                                                                     [[1e5, 0.0], [0.0, 0.0]], [[0.0, 1e9]] * 2]))
    return bad


def _scene_bad(scene: dict) -> dict:
    a = scene["arena"]
    bad = {
        "wall_height": bad_number((-1e6, 0.0), (1.001e3, 1e307)),
        "name": st.one_of(st.integers(), st.just("x" * 300), st.just([])),
        "wall_stripes": bad_int((-10**6, -1), (1001, 10**18)),
        "arena": st.one_of(WRONG_TYPES.filter(lambda v: not isinstance(v, dict)), st.just({"shape": "circle"})),
        "arena.shape": st.one_of(st.sampled_from(["hexagon", "Circle", ""]), WRONG_TYPES),
        "objects": st.sampled_from([{"kind": "box"}, 5, "x", [1], [[]]]),
        "brightness.wall": bad_number((-1e6, -1e-9), (1.000001, 1e6)),
        "brightness.floor": bad_number((-1e6, -1e-9), (1.000001, 1e6)),
        "arena" if "radius" in a else "arena.width": DROP,
        "wall_height ": DROP,
    }
    bad.pop("wall_height ")
    bad["wall_height"] = st.one_of(bad["wall_height"], DROP)
    for k in ("radius", "width", "depth"):
        if k in a:
            bad[f"arena.{k}"] = bad_number((-1e6, 0.0), (1.001e3, 1e307))
    bad.update(_object_bad(scene))
    return bad


MALFORMED_SCENE_TEXT = st.one_of(
    *(damaged(s, _scene_bad(s)).map(to_toml) for s in (SCENE, ROOM, BOXES)),
    DEEP_TOML.map(lambda t: deep_toml(*t) + 'wall_height = 0.5\n[arena]\nradius = 1.0\n'),
    JUNK.map(lambda b: b"\xff" + b),
    st.text(max_size=200).filter(lambda t: "arena" not in t),
)


@fuzz_settings(700)
@given(text=MALFORMED_SCENE_TEXT, via_evolve=st.booleans())
def test_fuzz_scenes(judge, fuzz_dir, genotype_file, text, via_evolve):
    d = scratch(fuzz_dir)
    f = d / "scene.toml"
    f.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
    if via_evolve:
        judge("scenes", ["evolve", "--scene", f, "--population", "2", "--trials", "1", "--steps", "2",
                         "--generations", "1", "--out", d / "run", "--quiet"], protect=[f], absent=[d / "run"], note=text)
    else:
        judge("scenes", ["run", genotype_file, "--scene", f, "--trials", "1", "--steps", "2"], protect=[f, genotype_file], note=text)


# ---------------------------------------------------------------------------- genotypes

G1 = {"format": "toytown-genotype/1", "network": "011000010110" * 4, "optics": "01100101", "blind": False}
G2 = {"format": "toytown-genotype/2", "network": "110000010111" * 3, "optics": "0" * 31, "blind": False}
G3 = {"format": "toytown-genotype/3", "network": "110000010111" * 3, "optics": "0" * 55, "blind": False}
G4 = {"format": "toytown-genotype/4", "network": "110000010111" * 3, "optics": "0" * 79, "blind": False}
GB = {"format": "toytown-genotype/1", "network": "011000010110", "optics": "", "blind": True}
BITS_BAD = st.one_of(WRONG_TYPES, st.just(""), st.text(min_size=1, max_size=30).filter(lambda t: set(t) - {"0", "1"}),
                     st.just("0" * (12 * 100_000 + 12)))


def _geno_bad(g):
    return {
        "format": st.one_of(st.sampled_from(["toytown-genotype/5", "toytown-genotype", ""]), WRONG_TYPES),
        "network": BITS_BAD,
        "optics": st.one_of(BITS_BAD.filter(lambda b: not (isinstance(b, str) and b == "" and g["blind"])),
                            st.integers(1, 90).filter(lambda n: n not in (0, 8, 31, 55, 79)).map(lambda n: "1" * n)),
        "blind": st.one_of(st.sampled_from(["true", 0, 1, None]), WRONG_TYPES.filter(lambda v: not isinstance(v, bool))),
        "info": st.just(json.loads(deep_json(40, "list"))),
        "network ": DROP,
    }


def _drop_key(g):
    return st.sampled_from(["format", "network", "optics", "blind"]).map(lambda k: {x: v for x, v in g.items() if x != k})


MALFORMED_GENOTYPE_TEXT = st.one_of(
    *(damaged(g, {k: v for k, v in _geno_bad(g).items() if k != "network "}).map(json.dumps) for g in (G1, G2, G3, G4, GB)),
    *(_drop_key(g).map(json.dumps) for g in (G1, G2, G3, G4, GB)),
    st.sampled_from([[], "x", 5, None, [G1]]).map(json.dumps),
    DEEP.map(lambda t: deep_json(*t)),
    st.integers(1, 60).map(lambda n: json.dumps(G1)[:n]),          # a strict prefix is never valid JSON
    JUNK.map(lambda b: b"\xfe" + b),
    st.just('{"format": "toytown-genotype/1", "network": "0101", "optics": "01100101", "blind": NaN}'),
)


@fuzz_settings(500)
@given(text=MALFORMED_GENOTYPE_TEXT)
def test_fuzz_genotypes(judge, fuzz_dir, text):
    f = scratch(fuzz_dir) / "g.json"
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    judge("genotypes", ["run", f, "--trials", "1", "--steps", "2"], protect=[f], note=text)


# ---------------------------------------------------------------------------- experiment configs

EXP = Experiment().to_dict()
EXP_BAD = {
    "backend": st.one_of(st.sampled_from(["moon", "Sim", ""]), WRONG_TYPES),
    "fitness": st.one_of(st.sampled_from(["e4", "E3", ""]), WRONG_TYPES),
    "blind": st.one_of(st.sampled_from(["yes", 1, 0]), WRONG_TYPES.filter(lambda v: not isinstance(v, bool))),
    "scene": st.one_of(st.just("no-such-room-xyz"), st.integers()),
    "task": st.one_of(st.just("no-such-task-xyz"), st.integers()),
    "population": bad_int((-10**6, 1), (10**11, 10**18)),
    "generations": bad_int((-10**6, 0), (2**63, 2**70)),
    "trials": bad_int((-10**6, 0), (10**10, 10**18)),
    "steps": bad_int((-10**6, 0), (10**11, 10**18)),
    "seed": bad_int((-10**6, -1), (2**63, 2**70)),
    "crossover": bad_number((-1e6, -1e-9), (1.000001, 1e6)),
    "mutation": bad_number((-1e6, -1e-9), (1.01e6, 1e300)),
    "selection_pressure": bad_number((-1e6, 0.999), (2.001, 1e6)),
    "elitism": bad_int((-10**6, -1), (40, 10**12)),
    "initial_genes": bad_int((-10**6, 0), (100_001, 10**12)),
    "record": st.one_of(st.sampled_from(["some", "ALL", ""]), WRONG_TYPES),
    "link_cost": bad_number((-1e6, -1e-9)),
    "genetic_receptors": st.sampled_from([1, "no", 0.0, []]),
}
MALFORMED_CONFIG_TEXT = st.one_of(
    damaged(EXP, EXP_BAD).map(lambda e: to_toml({"experiment": e})),
    st.sampled_from([{"experiment": 5}, {"experiment": [1]}, {"Experiment": EXP}, {}]).map(to_toml),
    st.just(to_toml({"experiment": {**EXP, "blind": True, "fitness": "e2"}})),
    DEEP_TOML.map(lambda t: deep_toml(*t) + "[experiment]\npopulation = 4\n"),
    JUNK.map(lambda b: b"\xff" + b),
)


@fuzz_settings(500)
@given(text=MALFORMED_CONFIG_TEXT)
def test_fuzz_configs(judge, fuzz_dir, text):
    d = scratch(fuzz_dir)
    f = d / "exp.toml"
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    judge("configs", ["evolve", "--config", f, "--generations", "1", "--out", d / "run", "--quiet"],
          protect=[f], absent=[d / "run"], note=text)


# ---------------------------------------------------------------------------- calibration files

CAL = calibration_to_table(Calibration(rig_id="fuzz", date=dt.date(2026, 1, 1)))
CAL_BAD = {
    "format": st.one_of(st.sampled_from([0, 2, "1", 1.0]), WRONG_TYPES),
    "rig_id": st.one_of(st.sampled_from(["", "x" * 300]), st.integers()),
    "date": st.sampled_from(["yesterday", "2026-13-01", 5, []]),
    "mirror": WRONG_TYPES.filter(lambda v: not isinstance(v, dict)),
    "mirror.image_size": st.sampled_from([[0, 480], [-640, 480], [640], [10**6, 10**6], "640x480", [640.5, 480]]),
    "mirror.centre": st.one_of(st.tuples(st.floats(-1e9, -0.001), st.floats(0, 479)).map(list),
                               st.tuples(st.floats(640, 1e9), st.floats(0, 479)).map(list),
                               st.tuples(st.floats(0, 639), st.floats(480, 1e300)).map(list),
                               st.just([math.nan, 240.0]), st.just([320.0])),
    "mirror.inner_radius": bad_number((-1e6, -1e-9), (220.0, 1e300)),
    "mirror.outer_radius": bad_number((-1e6, 8.0), (250.0, 1e300)),
    "mirror.model": st.sampled_from(["sphere", "", 1]),
    "mirror.half_angle": bad_number((-10.0, 0.0), (1.5708, 100.0)),
    "mirror.focal_px": bad_number((-1e6, 0.0)),
    "gantry.steps_per_mm": st.sampled_from([[0.0, 80.0, 400.0], [80.0, 80.0], [80.0, -1.0, 400.0],
                                            [80.0, 80.0, 1e300], "80"]),
    "gantry.travel": st.sampled_from([[600.0, 600.0], [0.0, 600.0, 100.0], [1e12, 600.0, 100.0]]),
    "gantry.soft_min": st.sampled_from([[-5.0, 5.0], [700.0, 5.0], [5.0]]),
    "gantry.soft_max": st.sampled_from([[605.0, 595.0], [1.0, 595.0], [595.0, 595.0, 1.0]]),
    "gantry.park": st.sampled_from([[0.0, 300.0], [300.0, 1e9]]),
    "gantry.feed_rate": bad_number((-1e6, 0.0), (1.01e6, 1e300)),
    "gantry.home_on_connect": st.sampled_from([1, "yes"]),
    "arena.origin": st.sampled_from([[-1.0, 300.0], [300.0, 700.0], [1e300, 0.0], [300.0]]),
    "arena.scale": bad_number((-1e6, 0.0), (1.01e5, 1e300)),
    "arena.rotation": NON_FINITE,
    "brightness.dark": bad_number((-1e6, -1e-9), (230.0, 1e6)),
    "brightness.bright": bad_number((-1e6, 20.0), (255.01, 1e6)),
    "touch.channels": st.sampled_from([
        [{"channel": 0, "angle": 0.0, "threshold": 5000}], [{"channel": -1, "angle": 0.0}],
        [{"channel": 10**6, "angle": 0.0}], [{"channel": 0, "angle": math.inf}], [{"channel": 0}],
        [{"channel": 0, "angle": 0.0, "kind": "laser"}], [{"channel": 1, "angle": 0}, {"channel": 1, "angle": 1}],
        [{"channel": 0.5, "angle": 0.0}], 5]),
}
MALFORMED_CALIBRATION_TEXT = st.one_of(
    damaged(CAL, CAL_BAD).map(to_toml),
    DEEP_TOML.map(lambda t: "format = 1\n" + deep_toml(*t)),
    JUNK.map(lambda b: b"\xff" + b),
)


@fuzz_settings(400)
@given(text=MALFORMED_CALIBRATION_TEXT)
def test_fuzz_calibrations(judge, fuzz_dir, text):
    d = scratch(fuzz_dir)
    f = d / "calibration.toml"
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    judge("calibration files", ["evolve", "--backend", "gantry", "--port", "mockgrbl://fuzz", "--camera", "sim://fuzz",
                                "--calibration", f, "--generations", "1", "--population", "2", "--trials", "1", "--steps", "2",
                                "--out", d / "run",
                                "--quiet"], protect=[f], absent=[d / "run"], note=text)
