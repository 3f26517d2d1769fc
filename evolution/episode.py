"""The episode runner: genotypes on a Rig for a fixed number of steps, scored.

Every episode is fixed by its own seed, drawn by the generation loop for each
(individual, trial): the seed gives the random start pose and the noise streams of
the robot and of its network, so an episode's outcome does not depend on which
other episodes share its batch — the in-process, process-pool and Ray executors
give identical fitness. A batch runs as many episodes at once as the rig drives
(every trial of a generation at once on the sim; one at a time on the gantry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from controller import NetworkBatch, NetworkParams
from evolution.fitness import FITNESS
from evolution.genotype import Genotype, genotype_to_json
from rig.interface import Optics, Rig, RobotParams, stack_optics
from rig.record import EpisodeMeta, RecordingRig
from rig.scene import Scene

START_MARGIN = 0.02
"""m between the body and the wall at the farthest random start."""


@dataclass(frozen=True)
class EpisodeSpec:
    """One trial of one individual: who, which trial, and the seed that fixes it."""

    individual: int
    trial: int
    seed: int


def start_pose(seed: int, scene: Scene, robot: RobotParams) -> np.ndarray:
    """A random start: position uniform over the floor the body can stand on, any heading.

    Circular arenas sample the disc; rectangles their inner rectangle; a scene with solid
    objects (not only floor marks) rejects the points whose body would touch one, as the
    tasks do. Drawn from the episode's own seed (its first stream), so a trial starts where
    it always starts.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0]))
    if any(o.kind != "mark" for o in scene.objects):
        # solid objects: the tasks' sampler, uniform over the floor clear of walls and objects
        from evolution.arena import random_free_pose
        return random_free_pose(rng, scene, robot.radius, margin=START_MARGIN)
    a = scene.arena
    clear = robot.radius + START_MARGIN
    if a.shape == "circle":
        r = (a.radius - clear) * math.sqrt(rng.random())
        phi = rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(phi), r * math.sin(phi)
    else:
        x = rng.uniform(-(a.width / 2 - clear), a.width / 2 - clear)
        y = rng.uniform(-(a.depth / 2 - clear), a.depth / 2 - clear)
    return np.array([x, y, rng.uniform(-math.pi, math.pi)])


def noise_seeds(specs: Sequence[EpisodeSpec]) -> tuple[np.ndarray, np.ndarray]:
    """Per-episode seeds of the robot's and the network's noise streams."""
    rig = np.array([np.random.SeedSequence([s.seed, 1]).generate_state(2, np.uint64)[0] for s in specs], dtype=np.uint64)
    net = np.array([np.random.SeedSequence([s.seed, 2]).generate_state(2, np.uint64)[0] for s in specs], dtype=np.uint64)
    return rig, net


@dataclass
class BatchResult:
    scores: np.ndarray               # (n,) trial scores under the evaluation function
    episodes: list | None            # rig.record.Episode per spec when recorded


def run_batch(
    rig: Rig,
    scene: Scene,
    genotypes: Sequence[Genotype],
    specs: Sequence[EpisodeSpec],
    *,
    steps: int,
    fitness: str,
    robot: RobotParams,
    network: NetworkParams,
    generation: int = 0,
    record: bool = True,
    link_cost: float = 0.0,
    score_fn: Callable | None = None,
    progress: Callable[[float], None] | None = None,
    task=None,
    on_chunk: Callable[[list], None] | None = None,
    distance_point: str = "centre",
    motor_hook: Callable[[int, np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> BatchResult:
    """Run ``specs`` (episodes of ``genotypes[spec.individual]``) in chunks of ``rig.robots``.

    ``task`` (an ``evolution.tasks.Task``) replaces the paper's defaults: its start
    poses, its motor polarity per episode, and its score instead of ``fitness``.
    ``on_chunk`` receives each chunk's recorded episodes as soon as the chunk ends (the
    gantry runs one episode per chunk, and a fault later must not cost the earlier ones).
    ``distance_point`` ("centre" or "axle") is where the paper's D(t) is measured.
    ``motor_hook(t, motors, poses)``, for analyses only (never a run's evaluation): each step's
    motor signals (chunk, 2), as the networks give them, are replaced by what it returns, given
    the step and the poses the robots have before it (the experimenter's view). It sees a
    reversal task's motors before their polarity is applied, and a recorded episode keeps the
    motors it returned (``reports/scripts/spin_probe.py``).
    """
    decoded = {i: genotypes[i].decode(network) for i in sorted({s.individual for s in specs})}
    scores = np.empty(len(specs))
    episodes: list = []
    for lo in range(0, len(specs), rig.robots):
        chunk = list(specs[lo: lo + rig.robots])
        done = lo / len(specs)
        share = len(chunk) / len(specs)
        tick = None if progress is None else (lambda f, d=done, s=share: progress(d + s * f))
        res = _run_chunk(rig, scene, genotypes, decoded, chunk, steps=steps, fitness=fitness, robot=robot,
                         network=network, generation=generation, record=record, link_cost=link_cost,
                         score_fn=score_fn, progress=tick, task=task, distance_point=distance_point,
                         motor_hook=motor_hook)
        scores[lo: lo + len(chunk)] = res.scores
        if record:
            episodes.extend(res.episodes)
            if on_chunk is not None:
                on_chunk(res.episodes)
    return BatchResult(scores, episodes if record else None)


def _run_chunk(rig, scene, genotypes, decoded, chunk, *, steps, fitness, robot, network, generation, record,
               link_cost, score_fn, progress=None, task=None, distance_point="centre", motor_hook=None) -> BatchResult:
    n = len(chunk)
    if n < rig.robots:
        raise ValueError(f"a chunk of {n} episodes cannot fill a rig of {rig.robots} robots")
    nets = [decoded[s.individual][0] for s in chunk]
    optics: list[Optics] = [decoded[s.individual][1] for s in chunk]
    starts = task.start_pose if task is not None else start_pose
    poses = np.stack([starts(s.seed, scene, robot) for s in chunk])
    if task is not None and task.swap:
        poses = np.stack([task.trial_start(p, s.trial) for p, s in zip(poses, chunk)])
    polarity = None
    if task is not None and task.reversal:
        polarity = np.stack([task.polarity(s.seed) for s in chunk])
    rig_seeds, net_seeds = noise_seeds(chunk)
    rec = RecordingRig(rig)
    # what every trial of an individual shares is built once per individual (and the scene once)
    scene_dict = scene.to_dict()
    shared = {i: (genotype_to_json(genotypes[i]), decoded[i][0].to_dict() if record else None)
              for i in {s.individual for s in chunk}}
    rec.begin([
        EpisodeMeta(
            episode_id=f"g{generation:04d}-i{s.individual:03d}-t{s.trial}",
            generation=generation, individual=s.individual, trial=s.trial, seed=int(s.seed),
            genotype=shared[s.individual][0], acceptance=o.acceptance if o.count else 0.0,
            directions=o.directions, network=shared[s.individual][1], scene=scene_dict,
            task=scene.name, robot_radius=robot.radius, elevations=o.elevations, acceptances=o.acceptances,
        )
        for s, o in zip(chunk, optics)
    ])
    batch = NetworkBatch(nets, network)
    batch.reset(net_seeds)
    obs = rec.reset(scene, optics, poses, seed=rig_seeds)
    every = max(1, steps // 50)
    for t in range(steps):
        motors, outputs = batch.step(obs.touch, obs.eyes)
        rec.note_activity(outputs)
        if motor_hook is not None:
            motors = np.asarray(motor_hook(t, motors, rec.poses()), dtype=float)
        obs = rec.step(motors if polarity is None else motors * polarity)
        if progress is not None and (t + 1) % every == 0:
            progress((t + 1) / steps)
    eps = rec.episodes()
    all_poses = np.stack([e.poses for e in eps])
    _, _, mask = stack_optics(optics, n)
    all_eyes = np.zeros((n, steps + 1, mask.shape[1]))
    for i, e in enumerate(eps):  # each episode keeps its own receptors; pad to the batch's widest
        all_eyes[i, :, : e.eyes.shape[1]] = e.eyes
    if task is not None:
        scores = np.asarray(task.score(all_poses, all_eyes, scene, mask), dtype=float)
    else:
        fn = score_fn or FITNESS[fitness]
        offset = robot.axle_offset if distance_point == "axle" else 0.0
        scores = np.asarray(fn(all_poses, all_eyes, scene.arena.inscribed(), mask=mask, offset=offset), dtype=float)
    if link_cost:
        scores = scores - link_cost * np.array([net.n_links for net in nets])
    if record:
        for e, sc in zip(eps, scores):
            e.meta.trial_score = float(sc)
    return BatchResult(scores, eps if record else None)


def genotype_summary(g: Genotype, network: NetworkParams) -> dict:
    """α, β and network size of a genotype, for the per-generation line and CSVs."""
    net, optics = g.decode(network)
    return {
        "acceptance": optics.acceptance if optics.count else 0.0,
        "eccentricity": optics.eccentricity,
        "hidden": int(net.n_hidden),
        "links": int(net.n_links),
        "receptors": optics.count,
    }
