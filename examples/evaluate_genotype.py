"""Evaluate one genotype as evolution does: four trials from random starts, scored by the worst.

    python examples/evaluate_genotype.py [GENOTYPE.json] [--fitness e3] [--trials 4] [--steps 300] [--quick]

Without a file, a random generation-0 genotype is made (and saved as ``genotype.json``);
give a run's ``best.json`` to evaluate an evolved one. ``run_batch`` runs every trial at
once on one ``SimRig``; each trial's seed fixes its start pose and all its noise, so the
same seed gives the same score, alone or in any batch.
"""

from __future__ import annotations

import argparse

import numpy as np

from controller import NetworkParams
from evolution.episode import EpisodeSpec, run_batch
from evolution.fitness import worst_of_trials
from evolution.genotype import load_genotype, random_genotype, save_genotype
from rig.interface import RobotParams
from rig.scene import load_scene
from sim import SimParams, SimRig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("genotype", nargs="?", help="a genotype JSON file (a run's best.json)")
    ap.add_argument("--fitness", choices=["e1", "e2", "e3"], default="e3")
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="2 trials of 40 steps")
    a = ap.parse_args()
    trials, steps = (2, 40) if a.quick else (a.trials, a.steps)

    if a.genotype:
        g = load_genotype(a.genotype)
    else:
        g = random_genotype(np.random.default_rng(a.seed), genes=30)
        save_genotype("genotype.json", g)
    net, optics = g.decode(NetworkParams())
    print(f"network: {net.n_links} links, {net.n_hidden} hidden units; "
          f"eyes: {optics.count} (α {optics.acceptance:.3f}, β {optics.eccentricity:.3f})")

    robot = RobotParams()
    seeds = np.random.default_rng(a.seed).integers(0, 2**63 - 1, trials)
    specs = [EpisodeSpec(individual=0, trial=t, seed=int(s)) for t, s in enumerate(seeds)]
    with SimRig(len(specs), SimParams(robot=robot)) as rig:
        res = run_batch(rig, load_scene("cylinder"), [g], specs, steps=steps, fitness=a.fitness, robot=robot,
                        network=NetworkParams(), record=True)
    for spec, score, ep in zip(specs, res.scores, res.episodes):
        print(f"trial {spec.trial} (seed {spec.seed}): {a.fitness.upper()} {score:.4g}, "
              f"ends at ({ep.poses[-1, 0]:+.2f}, {ep.poses[-1, 1]:+.2f}) m")
    print(f"fitness (worst of {trials} trials): {worst_of_trials(res.scores[None])[0]:.4g}")


if __name__ == "__main__":
    main()
