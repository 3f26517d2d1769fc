"""Evolve each listed task from scratch and compare with a random-motor controller.

Usage: python reports/scripts/tasks_table.py OUT GENERATIONS task,task,...
"""
import sys, time
from pathlib import Path
import numpy as np
from evolution.config import Experiment
from evolution.executors import ProcessExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.tasks import get_task
from rig.interface import Optics, RobotParams
from sim import SimRig

def main():

    ROBOT = RobotParams()
    root = Path(sys.argv[1]); gens = int(sys.argv[2])
    tasks = sys.argv[3].split(",")
    ex = ProcessExecutor(2)
    rows = []
    for name in tasks:
        task = get_task(name); scene = task.scene
        seeds = list(range(500, 540))
        rig = SimRig(len(seeds)); rng = np.random.default_rng(0)
        p0 = np.stack([task.start_pose(s, scene, ROBOT) for s in seeds])
        rig.reset(scene, Optics.blind(), p0, seed=seeds)
        traj = [rig.poses()]
        for t in range(300):
            rig.step(rng.uniform(-1, 1, (len(seeds), 2))); traj.append(rig.poses())
        rand = task.score(np.stack(traj, 1), np.zeros((len(seeds), 301, 0)), scene)
        exp = Experiment(task=name, generations=gens, seed=1, record="none", pose_grid=False)  # before the lattice
        t0 = time.perf_counter()
        ev = Evolution(exp, RunDir(root / name), scene); ev.start(); reps = ev.run_all(ex)
        wall = time.perf_counter() - t0
        best = max(r.best for r in reps)
        reached = next((r.generation for r in reps if r.best >= task.level), None)
        rows.append((name, gens, reps[0].best, best, reps[-1].median, float(np.mean(rand)), float(np.min(rand)), task.level, reached, wall))
        print(rows[-1], flush=True)
    ex.close()
    print("| task | generations | gen-0 best | best evolved (worst of 4 trials) | last median | random controller mean (min) | level | reached at | wall s |")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]:.3g} | {r[3]:.3g} | {r[4]:.3g} | {r[5]:.3g} ({r[6]:.3g}) | {r[7]:g} | {r[8]} | {r[9]:.0f} |")


if __name__ == "__main__":
    main()
