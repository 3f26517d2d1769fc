"""A curriculum of tasks against its last task from scratch: generations to reach the level.

Usage: python reports/scripts/curriculum_vs_scratch.py OUT a,b,c BUDGET seed,seed,...
"""
import json, sys, time
from pathlib import Path
from evolution.config import Experiment
from evolution.curriculum import Curriculum
from evolution.executors import ProcessExecutor
from evolution.loop import Evolution
from evolution.rundir import RunDir
from evolution.tasks import get_task

def main():

    root = Path(sys.argv[1]); tasks = sys.argv[2].split(","); budget = int(sys.argv[3]); seeds = [int(s) for s in sys.argv[4].split(",")]
    ex = ProcessExecutor(2)
    for seed in seeds:
        base = Experiment(seed=seed, record="none", pose_grid=False)  # as the committed report, before the lattice
        t0 = time.perf_counter()
        cur = Curriculum.plan(root / f"cur-{seed}", tasks, base, budget=budget)
        stages = cur.run(ex)
        tc = time.perf_counter() - t0
        last = get_task(tasks[-1])
        t0 = time.perf_counter()
        ev = Evolution(base.replace(task=tasks[-1], generations=budget), RunDir(root / f"scratch-{seed}"), last.scene)
        ev.start()
        reached = None; best = float("-inf")
        while not ev.done:
            r = ev.step(ex); best = max(best, r.best)
            if r.best >= last.level:
                reached = r.generation; break
        ev.close()
        ts = time.perf_counter() - t0
        print(json.dumps({"seed": seed, "curriculum": [(s.task, s.generations, s.reached_at, round(s.best, 3)) for s in stages],
                          "scratch_last": {"reached_at": reached, "best": round(best, 3), "generations": ev.generation},
                          "wall": [round(tc), round(ts)]}), flush=True)
    ex.close()


if __name__ == "__main__":
    main()
