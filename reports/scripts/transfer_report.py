"""The sim-to-rig transfer report (issue 19): ``reports/transfer/report.md`` from one command.

    python reports/scripts/transfer_report.py [--out reports/transfer] [--trials 6] [--ingredient-trials 3]
        [--champion-trials 4] [--steps 300] [--seeds 8] [--generations 100] [--workers 2] [--camera 160x120|full]

1. the reproduction's E3 sighted winners (``reports/transfer/winners/e3-sighted-seed1..8/best.json``: the
   8 seeds x 200 generations reproduction of commit 86e09b1, kept here since reports/reproduce was redone)
   on the sim and the simulated gantry, ``--trials`` paired trials each (``rig transfer``);
2. the gap taken apart on the first ``--ingredient-trials`` of those trials per winner: the six
   mixed configurations of motion, eyes and touch (``evolution.transfer.decompose``);
3. E3 champions evolved ``--seeds`` times without and with the robust setting
   (``rig evolve --robust 0|1 --generations G --record none``, in ``OUT/runs/``; complete runs
   are reused), each transferred over ``--champion-trials`` trials.

Each winner or champion is one job on a simulated gantry of its own (``mockgrbl://reportN``, the
default bench with a ``--camera`` of that frame size; each finished job is kept in ``OUT/jobs/``);
``--workers`` jobs run at once. Every figure in the report comes from ``OUT/data.json``, which
this script writes; the same command with the same options gives the same numbers.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
WINNERS = ROOT / "reports" / "transfer" / "winners"  # the 8 x 200 reproduction's E3 winners (commit 86e09b1)


def _slice(ev, k):
    from evolution.transfer import Evaluation
    return Evaluation(ev.name, ev.scores[:k], ev.poses[:k], ev.seconds * k / len(ev.scores), None)


def _rel(path) -> str:
    p = Path(path).resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def job(args) -> dict:
    """One genotype: the transfer over ``trials``, and (if ``k``) the decomposition on the first ``k``."""
    idx, label, genotype_path, trials, k, steps, camera, cache = args
    key = {"genotype": _rel(genotype_path), "trials": trials, "ingredient_trials": k, "steps": steps,
           "camera": list(camera) if camera else None}     # as JSON gives it back
    cached = Path(cache) / f"{label}.json"
    if cached.is_file():
        old = json.loads(cached.read_text())
        if old.get("key") == key:
            return old
    from controller import NetworkParams
    from evolution.genotype import load_genotype
    from evolution.transfer import INGREDIENTS, config_name, decompose, trial_specs, transfer
    from rig.commands.transfer import open_backends
    from rig.interface import RobotParams
    from rig.scene import cylinder

    import sim.gantry as sg
    from rig.commands.mock_gantry import enable_simulated_gantry

    robot, network, scene = RobotParams(), NetworkParams(), cylinder()
    enable_simulated_gantry()
    mirror = sg.MirrorGeometry()
    if camera:
        mirror = mirror.sized(*camera)
    sg.new_bench(f"report{idx}", sg.BenchConfig(mirror=mirror))
    g = load_genotype(genotype_path)
    t0 = time.process_time()
    gantry, make = open_backends(f"mockgrbl://report{idx}", f"sim://report{idx}", None, None, scene, motor_noise=0.0,
                                 mode="stepped", seed=1, trials=trials, robot=robot)
    try:
        kw = dict(steps=steps, fitness="e3", robot=robot, network=network)
        specs = trial_specs(trials, 1)
        tr = transfer(make, g, scene, specs, **kw)
        net, optics = g.decode(network)
        out = {"label": label, "genotype": _rel(genotype_path), "alpha": optics.acceptance,
               "beta": optics.eccentricity, "links": net.n_links, "sim": tr.sim.scores.tolist(),
               "gantry": tr.gantry.scores.tolist(), "parting": tr.parting.tolist(), "configurations": {}}
        if k:
            known = {frozenset(): _slice(tr.sim, k), frozenset(INGREDIENTS): _slice(tr.gantry, k)}
            d = decompose(make, g, scene, specs[:k], known=known, **kw)
            out["configurations"] = {config_name(c): r.scores.tolist() for c, r in d.runs.items()}
            diff = d.runs[frozenset({"eyes"})].receptor_diff
            if diff is not None and diff.size:
                out["receptor_diff"] = {"mean": float(diff.mean()), "sd": float(diff.std()),
                                        "mean_abs": float(np.abs(diff).mean()), "n": int(diff.size)}
    finally:
        gantry.close()
    out["cpu_seconds"] = time.process_time() - t0
    out["key"] = key
    cached.parent.mkdir(parents=True, exist_ok=True)
    cached.write_text(json.dumps(out) + "\n")
    return out


def evolve_one(args) -> dict:
    """One plain or robust run (made if missing, resumed if short) and its champion's record."""
    out, cond, strength, seed, generations = args
    d = Path(out) / "runs" / f"{cond}-seed{seed}"

    def rows():
        f = d / "fitness.csv"
        return f.read_text().splitlines()[1:] if f.is_file() else []

    if len(rows()) < generations:
        cmd = [sys.executable, "-m", "rig.cli", "evolve", "--robust", str(strength), "--generations", str(generations),
               "--seed", str(seed), "--record", "none", "--quiet"]
        cmd += ["--resume", str(d)] if (d / "checkpoint.json").is_file() else ["--out", str(d)]
        print(" ".join(cmd), flush=True)
        subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    return {"condition": cond, "seed": seed, "dir": str(d), "evolved_best": max(float(r.split(",")[1]) for r in rows())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "transfer")
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--ingredient-trials", type=int, default=3)
    ap.add_argument("--champion-trials", type=int, default=4)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--winners", type=int, default=8, help="E3 winners of the reproduction (seeds 1..N)")
    ap.add_argument("--camera", default="160x120",
                    help="the simulated camera's frame size WxH ('full': the default bench's 640x480)")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    camera = None if a.camera == "full" else tuple(int(v) for v in a.camera.lower().split("x"))
    cache = str(a.out / "jobs")
    winners = [(i, f"e3-sighted-seed{s}", str(WINNERS / f"e3-sighted-seed{s}" / "best.json"), a.trials,
                a.ingredient_trials, a.steps, camera, cache) for i, s in enumerate(range(1, a.winners + 1))]
    evolutions = [(str(a.out), cond, strength, seed, a.generations) for seed in range(1, a.seeds + 1)
                  for cond, strength in (("plain", 0), ("robust", 1))]

    def done(r):
        print(f"{r['label']}: sim {np.mean(r['sim']):.4g} gantry {np.mean(r['gantry']):.4g} "
              f"({r['cpu_seconds']:.0f} s cpu)", flush=True)
        return r

    # one pool of --workers processes: the evolution runs (each a `rig evolve` its worker waits
    # for) and the winners' transfers share it; the champions' transfers follow their runs
    with ProcessPoolExecutor(a.workers, mp_context=get_context("spawn")) as pool:
        evo = [pool.submit(evolve_one, e) for e in evolutions]
        win = [pool.submit(job, w) for w in winners]
        runs = [f.result() for f in evo]
        champ = [pool.submit(job, (100 + i, f"{r['condition']}-seed{r['seed']}", str(Path(r["dir"]) / "best.json"),
                                   a.champion_trials, 0, a.steps, camera, cache)) for i, r in enumerate(runs)]
        results = [done(f.result()) for f in win + champ]
    for r, run in zip(results[a.winners:], runs):
        r["condition"], r["seed"], r["evolved_best"] = run["condition"], run["seed"], run["evolved_best"]
    data = {"options": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(a).items()},
            "command": "python reports/scripts/transfer_report.py " + " ".join(sys.argv[1:]),
            "wall_seconds": time.perf_counter() - t0, "cpu_seconds_transfer": sum(r["cpu_seconds"] for r in results),
            "winners": results[:a.winners], "champions": results[a.winners:]}
    (a.out / "data.json").write_text(json.dumps(data, indent=1) + "\n")
    from transfer_markdown import write_report
    write_report(data, a.out / "report.md")
    print(f"written {a.out / 'report.md'} in {data['wall_seconds']:.0f} s", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
