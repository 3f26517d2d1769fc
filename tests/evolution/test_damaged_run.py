"""A damaged run directory is refused in one line, and nothing in it changes (issue 14)."""

import hashlib
import json
import shutil

import pytest

from inprocess import rig  # noqa: E402  (tests/inprocess.py)


def snapshot(root):
    """Every file's hash, but the run's log (``rig.log``), which a refusal appends its details to."""
    return {p.relative_to(root): (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir")
            for p in sorted(root.rglob("*")) if p.name != "rig.log"}


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("run") / "r"
    code, _, err = rig("evolve", "--population", "4", "--trials", "1", "--steps", "5", "--generations", "3",
                       "--out", run, "--quiet", "--record", "none")
    assert code == 0, err
    return run


@pytest.fixture
def run(finished_run, tmp_path):
    dst = tmp_path / "r"
    shutil.copytree(finished_run, dst)
    return dst


def damage(run, **changes):
    p = run / "checkpoint.json"
    d = json.loads(p.read_text())
    for path, value in changes.items():
        node, *keys = path.split("__")
        target = d
        for k in [node] + keys[:-1]:
            target = target[int(k)] if isinstance(target, list) else target[k]
        last = (keys or [node])[-1]
        if keys:
            target[int(last) if isinstance(target, list) else last] = value
        else:
            d[node] = value
    p.write_text(json.dumps(d))


CASES = [
    ({"generation": -1}, "generation"),
    ({"generation": 10**30}, "generation"),
    ({"generation": 1, "best__generation": 0}, "rows of generation 2"),       # older than the CSVs: would drop a finished generation
    ({"best__fitness": float("nan")}, "best"),
    ({"best__fitness": float("inf")}, "best"),
    ({"best": "a string"}, "best"),
    ({"best": {}}, "best"),
    ({"best": []}, "best"),
    ({"best__generation": 7}, "best.generation"),
    ({"best__genotype": "{}"}, "best.genotype"),
    ({"population__0": {"format": "toytown-genotype/1"}}, "population[0]"),
    ({"population__1": None}, "population[1]"),
    ({"population": []}, "individuals"),
    ({"rng__state__state": -5}, "rng.state.state"),
    ({"rng__state__inc": 2**200}, "rng.state.inc"),
    ({"rng__bit_generator": "MT19937"}, "bit_generator"),
    ({"rng": "x"}, "rng"),
    ({"experiment__link_cost": float("inf")}, "link_cost"),
    ({"experiment__population": "4"}, "population"),
    ({"scene": [1]}, "scene"),
]


@pytest.mark.parametrize("changes, field", CASES, ids=[next(iter(c)) + "=" + repr(next(iter(c.values())))[:12]
                                                       for c, _ in CASES])
def test_a_damaged_checkpoint_is_refused_naming_the_field_and_nothing_changes(run, changes, field):
    damage(run, **changes)
    before = snapshot(run)
    code, out, err = rig("evolve", "--resume", run, "--generations", "5", "--quiet")
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert field in lines[0] and "checkpoint.json" in lines[0], lines[0]
    assert snapshot(run) == before


@pytest.mark.parametrize("name", ["checkpoint.json", "best.json", "fitness.csv"])
def test_a_run_file_that_is_a_directory_is_refused_in_one_line(run, name):
    (run / name).unlink()
    (run / name).mkdir()
    before = snapshot(run)
    code, out, err = rig("evolve", "--resume", run, "--generations", "5", "--quiet")
    assert code != 0 and len(err.strip().splitlines()) == 1, err
    assert name in err and "directory" in err
    assert snapshot(run) == before


@pytest.mark.parametrize("text", ["[" * 5000 + "]" * 5000, "{\"a\":" * 5000 + "1" + "}" * 5000])
def test_a_checkpoint_nested_thousands_deep_is_refused_in_one_line(run, text):
    (run / "checkpoint.json").write_text(text)
    code, out, err = rig("evolve", "--resume", run, "--quiet")
    assert code != 0 and len(err.strip().splitlines()) == 1 and "nested" in err, err


def test_a_sound_run_still_resumes_and_grows(run):
    code, out, err = rig("evolve", "--resume", run, "--generations", "4", "--quiet")
    assert code == 0, err
    rows = (run / "fitness.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["0", "1", "2", "3"]


def test_a_nan_best_in_memory_is_replaced_by_the_next_generation_best(tmp_path):
    # belt and braces behind the checkpoint check: NaN compares false with everything
    from evolution.config import Experiment
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import cylinder

    ev = Evolution(Experiment(population=3, trials=1, steps=3, generations=2, record="none"), RunDir(tmp_path / "r"),
                   cylinder())
    ev.start()
    ev.best = {"fitness": float("nan"), "generation": 0, "individual": 0, "genotype": "{}"}
    ev.step(LocalExecutor())
    ev.close()
    assert ev.best["fitness"] == ev.best["fitness"] and (tmp_path / "r" / "best.json").exists()
