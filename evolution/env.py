"""The paper's robot as a Gymnasium environment, one robot or N in one batch (docs/gym.md).

Observation: the six touch sensors then the k photoreceptors, in [0, 1] (float64, shape
(6 + k,), as the rig reports them). Action: the two motor signals in [-1, 1] (left, right), quantised by the rig to
the paper's five rates. Reward: per-step increments of E1/E2/E3 or of a task's score,
so an episode's return is the fitness the evolution loop gives the same trial
(``evolution.env_scoring``). An episode is ``steps`` long and never terminates early
(the paper's trials have a fixed length): it ends truncated.

``reset(seed=...)`` seeds the env's generator, which draws one episode seed per episode;
that seed fixes the start pose and the rig's noise exactly as ``run_batch`` does for
an evolved trial (``info["episode_seed"]``; ``info["network_seed"]`` seeds a
``controller.NetworkBatch`` to replay an evolved controller bit for bit).

The rig is injected (``ToytownEnv(rig=...)``, any ``rig.interface.Rig``); ``make_env`` and
``make_vector_env`` build one — a ``sim.SimRig`` or, with ``backend="gantry"``, the
gantry — importing the backend lazily, as ``evolution.executors.evaluate_job`` does.
Importing this module registers ``toytown/Cylinder-v0`` and one id per task.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from evolution.env_scoring import EpisodeScorer
from evolution.episode import EpisodeSpec, noise_seeds, start_pose
from rig.interface import TOUCH_SENSORS, Optics, RobotParams, stack_optics
from rig.scene import Scene, load_scene

DEFAULT_OPTICS = Optics.paired(math.pi / 2, math.pi / 5)
"""The paper's Figure 3 eyes: α = 1.571, β = 0.628."""

SEED_HIGH = 2**63 - 1


def resolve(fitness: str = "e3", task: str | None = None, scene: str | Scene | None = None,
            optics: Optics | None = None, blind: bool = False):
    """(task or None, scene, optics) of an env's settings; a task brings its own scene."""
    task_obj = None
    if task:
        from evolution.tasks import get_task
        if scene is not None:
            raise ValueError("give a task (which brings its scene) or a scene, not both")
        task_obj = get_task(task)
        scene = task_obj.scene
    elif scene is None or isinstance(scene, str):
        scene = load_scene(scene or "cylinder")
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a name, a path or a rig.scene.Scene, got {type(scene).__name__}")
    if blind and optics is not None and optics.count:
        raise ValueError("blind=True with optics that have receptors")
    optics = Optics.blind() if blind else (optics or DEFAULT_OPTICS)
    return task_obj, scene, optics


class RobotTrials:
    """``n`` trials of the paper's robot on one rig, reset and stepped together: what both
    environments run (the single env with n = 1, the vector env with n robots in one batch)."""

    def __init__(self, rig, *, fitness: str, task, scene: Scene, optics: Optics, steps: int,
                 robot: RobotParams) -> None:
        if steps < 1:
            raise ValueError(f"steps must be at least 1, got {steps}")
        self.rig, self.n = rig, rig.robots
        self.fitness, self.task, self.scene, self.optics = fitness, task, scene, optics
        self.steps, self.robot = int(steps), robot
        self.k = optics.count
        _, _, mask = stack_optics(optics, self.n)
        self.scorer = EpisodeScorer(self.n, scene, mask, fitness=fitness, task=task)
        self.t = 0
        self.polarity = np.ones((self.n, 2))

    def observation(self, obs) -> np.ndarray:
        return np.concatenate([obs.touch, obs.eyes[:, :self.k]], axis=1)

    def reset(self, episode_seeds: Sequence[int]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        seeds = [int(s) for s in episode_seeds]
        specs = [EpisodeSpec(0, 0, s) for s in seeds]
        starts = self.task.start_pose if self.task is not None else start_pose
        poses = np.stack([starts(s, self.scene, self.robot) for s in seeds])
        if self.task is not None and self.task.reversal:
            self.polarity = np.stack([self.task.polarity(s) for s in seeds])
        rig_seeds, net_seeds = noise_seeds(specs)
        obs = self.rig.reset(self.scene, self.optics, poses, seed=rig_seeds)
        self.t = 0
        truth = self.rig.poses()
        self.scorer.reset(truth, obs.eyes)
        info = {"pose": truth, "time": np.full(self.n, obs.time), "episode_seed": np.array(seeds, dtype=np.int64),
                "network_seed": net_seeds.astype(np.uint64), "polarity": self.polarity.copy()}
        return self.observation(obs), info

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool, dict[str, np.ndarray]]:
        if self.t >= self.steps:
            raise RuntimeError("step after the episode ended: call reset")
        a = np.asarray(actions, dtype=float).reshape(self.n, 2) * self.polarity
        obs = self.rig.step(a)
        self.t += 1
        truth = self.rig.poses()
        reward = self.scorer.step(truth, obs.eyes)
        info = {"pose": truth, "time": np.full(self.n, obs.time), "score": self.scorer.score.copy()}
        done = self.t >= self.steps
        if done:
            info["fitness"] = self.scorer.final()
        return self.observation(obs), reward, done, info


def _spaces(k: int) -> tuple[spaces.Box, spaces.Box]:
    # float64: the values the rig reports, unrounded, so an evolved network fed them acts as in evolution
    obs = spaces.Box(0.0, 1.0, shape=(len(TOUCH_SENSORS) + k,), dtype=np.float64)
    act = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return obs, act


def _draw(rng: np.random.Generator) -> int:
    return int(rng.integers(0, SEED_HIGH))


class ToytownEnv(gym.Env):
    """One robot of the paper on an injected one-robot ``rig`` (module docstring).

    ``fitness`` "e1" | "e2" | "e3" scores in ``scene`` (default the paper's cylinder);
    ``task`` (a name of ``rig tasks``) brings its own scene, start poses and score instead.
    ``options={"episode_seed": s}`` on reset replays the episode of seed s.
    """

    metadata = {"render_modes": []}

    def __init__(self, rig, *, fitness: str = "e3", task: str | None = None, scene: str | Scene | None = None,
                 optics: Optics | None = None, blind: bool = False, steps: int = 300,
                 robot: RobotParams | None = None, owns_rig: bool = False) -> None:
        if rig.robots != 1:
            raise ValueError(f"ToytownEnv drives one robot; the rig drives {rig.robots} (use ToytownVectorEnv)")
        task_obj, scene_obj, optics = resolve(fitness, task, scene, optics, blind)
        self.trials = RobotTrials(rig, fitness=fitness, task=task_obj, scene=scene_obj, optics=optics, steps=steps,
                                  robot=robot or RobotParams())
        self.rig, self.owns_rig = rig, owns_rig
        self.observation_space, self.action_space = _spaces(optics.count)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        ep = (options or {}).get("episode_seed")
        obs, info = self.trials.reset([_draw(self.np_random) if ep is None else int(ep)])
        return obs[0], _first(info)

    def step(self, action):
        obs, reward, done, info = self.trials.step(np.asarray(action)[None])
        return obs[0], float(reward[0]), False, done, _first(info)

    def close(self) -> None:
        if self.owns_rig:
            self.rig.close()


def _first(info: dict[str, np.ndarray]) -> dict[str, Any]:
    return {k: v[0] for k, v in info.items()}   # numpy scalars keep their dtype (uint64 seeds)


class ToytownVectorEnv(VectorEnv):
    """``rig.robots`` robots stepped in one batch of one rig; sub-env i gives exactly what a
    ``ToytownEnv`` reset with the same seed gives. All episodes have ``steps`` steps, so they
    end together; the step after the end resets them all (``AutoresetMode.NEXT_STEP``)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, rig, *, fitness: str = "e3", task: str | None = None, scene: str | Scene | None = None,
                 optics: Optics | None = None, blind: bool = False, steps: int = 300,
                 robot: RobotParams | None = None, owns_rig: bool = False) -> None:
        task_obj, scene_obj, optics = resolve(fitness, task, scene, optics, blind)
        self.trials = RobotTrials(rig, fitness=fitness, task=task_obj, scene=scene_obj, optics=optics, steps=steps,
                                  robot=robot or RobotParams())
        self.rig, self.owns_rig = rig, owns_rig
        self.num_envs = rig.robots
        self.single_observation_space, self.single_action_space = _spaces(optics.count)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._ended = False

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
            for i, s in enumerate(seeds):
                if s is not None:
                    self._rngs[i] = seeding.np_random(s)[0]
        eps = (options or {}).get("episode_seeds")
        if eps is not None and len(eps) != self.num_envs:
            raise ValueError(f"got {len(eps)} episode seeds for {self.num_envs} envs")
        self._ended = False
        obs, info = self.trials.reset([_draw(r) for r in self._rngs] if eps is None else eps)
        return obs, _masked(info, self.num_envs)

    def step(self, actions):
        n = self.num_envs
        if self._ended:  # next-step autoreset: this step's actions are ignored
            obs, info = self.reset()
            return obs, np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), info
        obs, reward, done, info = self.trials.step(actions)
        self._ended = done
        return obs, reward, np.zeros(n, dtype=bool), np.full(n, done), _masked(info, n)

    def close_extras(self, **kwargs) -> None:
        if self.owns_rig:
            self.rig.close()


def _masked(info: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """Infos as ``SyncVectorEnv`` batches them: each key's array and a ``_key`` mask."""
    out: dict[str, np.ndarray] = {}
    for k, v in info.items():
        out[k] = v
        out[f"_{k}"] = np.ones(n, dtype=bool)
    return out


# ------------------------------------------------------------------ factories and ids


def _sim_rig(robots: int, robot: RobotParams, task: str | None, noise: bool, sim_backend: str):
    from sim import SimParams, SimRig   # lazily: evolution builds a backend only here and in evaluate_job

    opts = {}
    if task:
        from evolution.tasks import get_task
        opts = dict(get_task(task).backend_options)
    opts.setdefault("backend", sim_backend)
    return SimRig(robots, SimParams(robot=robot), noise=noise, **opts)


def _gantry_rig(port, camera, calibration, touch_port, scene, robot: RobotParams):
    if not port or not camera:
        raise ValueError("backend='gantry' needs port= (a GRBL serial port, or mockgrbl://NAME) and camera=")
    if str(port).startswith("mockgrbl://") or str(camera).startswith("sim://"):
        import sim.gantry  # noqa: F401  registers mockgrbl:// and sim:// (the simulated gantry)
    from rig.gantry import open_gantry_rig

    return open_gantry_rig(port, camera, calibration, scene, touch_port=touch_port, params=robot)


def make_env(backend: str = "sim", *, port: str | None = None, camera: str | None = None, calibration=None,
             touch_port: str | None = None, noise: bool = True, sim_backend: str = "numba", **kw) -> ToytownEnv:
    """A ``ToytownEnv`` on a fresh one-robot rig: ``backend="sim"`` or ``"gantry"`` (with
    ``port`` and ``camera``; the simulated bench is ``mockgrbl://NAME`` with ``sim://NAME``)."""
    robot = kw.get("robot") or RobotParams()
    kw["robot"] = robot
    if backend == "sim":
        rig = _sim_rig(1, robot, kw.get("task"), noise, sim_backend)
    elif backend == "gantry":
        task_obj, scene, _ = resolve(kw.get("fitness", "e3"), kw.get("task"), kw.get("scene"))
        rig = _gantry_rig(port, camera, calibration, touch_port, scene, robot)
    else:
        raise ValueError(f"unknown backend {backend!r} (choose sim or gantry)")
    try:
        return ToytownEnv(rig, owns_rig=True, **kw)
    except BaseException:
        rig.close()
        raise


def make_vector_env(num_envs: int = 16, *, noise: bool = True, sim_backend: str = "numba", **kw) -> ToytownVectorEnv:
    """A ``ToytownVectorEnv`` of ``num_envs`` robots in one ``SimRig``."""
    robot = kw.get("robot") or RobotParams()
    kw["robot"] = robot
    rig = _sim_rig(num_envs, robot, kw.get("task"), noise, sim_backend)
    try:
        return ToytownVectorEnv(rig, owns_rig=True, **kw)
    except BaseException:
        rig.close()
        raise


def env_ids() -> dict[str, dict]:
    """Every registered id and its settings: the cylinder under E3, and one id per task."""
    from evolution.tasks import TASKS

    ids = {"toytown/Cylinder-v0": {"fitness": "e3"}}
    for name in TASKS:
        ids["toytown/" + "".join(w.capitalize() for w in name.split("-")) + "-v0"] = {"task": name}
    return ids


def register_envs() -> None:
    """Register ``env_ids()`` with Gymnasium (``gymnasium.make`` and ``make_vec``); idempotent."""
    for env_id, kwargs in env_ids().items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="evolution.env:make_env", vector_entry_point="evolution.env:make_vector_env",
                         kwargs=kwargs, disable_env_checker=False)


register_envs()
