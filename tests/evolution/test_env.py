"""The Gymnasium environments: the checker, seeding, return = fitness, vector = N singles, the gantry."""

import uuid

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controller import NetworkBatch, NetworkParams
from evolution.env import ToytownEnv, ToytownVectorEnv, env_ids, make_env, make_vector_env
from evolution.episode import EpisodeSpec, run_batch
from evolution.genotype import random_genotype
from evolution.tasks import get_task
from rig.interface import RobotParams
from rig.scene import cylinder
from sim import SimRig


@pytest.mark.parametrize("kw", [{}, {"fitness": "e1", "blind": True}, {"task": "approach-mark"}])
def test_the_single_env_passes_gymnasiums_env_checker(kw):
    env = make_env(steps=20, **kw)
    check_env(env, skip_render_check=True)
    assert env.observation_space.shape == (6 + (0 if kw.get("blind") else 2),)
    env.close()


def test_every_registered_id_makes_an_env_that_steps():
    for env_id, settings in env_ids().items():
        env = gym.make(env_id, steps=3)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs), env_id
        for _ in range(3):
            *_, trunc, info = env.step(env.action_space.sample())
        assert trunc and "fitness" in info, env_id
        env.close()
    assert {s.get("task") for s in env_ids().values()} >= {"maze", "doorway", "corridor"}


def test_reset_seed_fixes_the_episode_and_different_seeds_differ():
    env = make_env(steps=30)
    runs = []
    for seed in (7, 7, 8):
        obs, info = env.reset(seed=seed)
        env.action_space.seed(0)
        rewards = [env.step(env.action_space.sample())[1] for _ in range(30)]
        runs.append((info["episode_seed"], info["pose"], rewards))
    assert runs[0][0] == runs[1][0] and np.array_equal(runs[0][1], runs[1][1]) and runs[0][2] == runs[1][2]
    assert runs[0][0] != runs[2][0] and not np.array_equal(runs[0][1], runs[2][1])


def _network_episode(env, net, seed):
    """Drive ``env`` with an evolved network, seeded as the evolution loop seeds it."""
    obs, first = env.reset(options={"episode_seed": seed})
    info = first
    batch = NetworkBatch([net], NetworkParams())
    batch.reset(np.array([info["network_seed"]], dtype=np.uint64))
    k = env.observation_space.shape[0] - 6
    total, done = 0.0, False
    while not done:
        motors, _ = batch.step(obs[None, :6], obs[None, 6:6 + k])
        obs, r, _, done, info = env.step(motors[0])
        total += r
    return total, info, first


@pytest.mark.parametrize("fitness, task", [("e1", None), ("e2", None), ("e3", None), ("e3", "approach-mark+reversal")])
def test_an_episodes_return_is_the_fitness_evolution_gives_the_same_trial(fitness, task):
    g = random_genotype(np.random.default_rng(12), genes=30)    # one whose left motor runs
    net, optics = g.decode(NetworkParams())
    seed, steps = 424246, 80                              # a seed whose trial reverses the left motor
    scene = get_task(task).scene if task else cylinder()
    res = run_batch(SimRig(1), scene, [g], [EpisodeSpec(0, 0, seed)], steps=steps, fitness=fitness, robot=RobotParams(),
                    network=NetworkParams(), record=True, task=get_task(task) if task else None)
    env = ToytownEnv(SimRig(1), fitness=fitness, task=task, optics=optics, steps=steps)
    total, info, first = _network_episode(env, net, seed)
    assert res.scores[0] > 0
    if task:
        assert list(first["polarity"]) == [-1.0, 1.0]
    assert info["fitness"] == res.scores[0]                 # the last step's info: evolution's score, exactly
    assert total == pytest.approx(res.scores[0], rel=1e-9, abs=1e-12)
    assert np.array_equal(info["pose"], res.episodes[0].poses[-1])


def _play(env, actions):
    out = [env.reset(seed=100)]
    for a in actions:
        out.append(env.step(a))
    return out


def test_the_vector_envs_robots_give_what_n_single_envs_with_the_same_seeds_give():
    n, steps = 5, 25
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (2 * steps + 3, n, 2)).astype(np.float32)  # two episodes and the autoreset between
    vec = make_vector_env(n, steps=steps)
    singles = gym.vector.SyncVectorEnv([lambda: make_env(steps=steps) for _ in range(n)])
    a, b = _play(vec, actions), _play(singles, actions)
    for t, (x, y) in enumerate(zip(a, b)):
        for u, v in zip(x, y):
            if isinstance(u, dict):
                assert sorted(u) == sorted(v), t
                for key in u:
                    assert np.array_equal(u[key], v[key]) and u[key].dtype == v[key].dtype, (t, key)
            else:
                assert np.array_equal(u, v), t
    rewards = np.array([r[1] for r in a[1:]])
    assert rewards.std() > 0 and len({float(x) for x in rewards[steps - 1]}) == n   # robots really differ
    assert a[steps][3].all() and not a[steps + 1][3].any()                          # end, then reset together
    vec.close()
    singles.close()


def test_the_vector_env_registered_entry_point_is_one_simrig_batch():
    vec = gym.make_vec("toytown/Cylinder-v0", num_envs=4, steps=5)
    assert isinstance(vec.unwrapped if hasattr(vec, "unwrapped") else vec, ToytownVectorEnv)
    assert vec.rig.robots == 4 and vec.observation_space.shape == (4, 8)
    vec.close()


def test_the_single_env_refuses_a_batch_rig_and_a_task_with_a_scene():
    with pytest.raises(ValueError, match="one robot"):
        ToytownEnv(SimRig(3))
    with pytest.raises(ValueError, match="not both"):
        make_env(task="maze", scene="cylinder")
    with pytest.raises(ValueError, match="blind"):
        make_env(fitness="e2", blind=True)


def test_the_env_runs_on_the_simulated_gantry_and_passes_the_checker():
    import sim.gantry as sg

    name = f"env{uuid.uuid4().hex[:8]}"
    env = make_env("gantry", port=f"mockgrbl://{name}", camera=f"sim://{name}", steps=6)
    try:
        check_env(env, skip_render_check=True)
        obs, info = env.reset(seed=2)
        total = 0.0
        for _ in range(6):
            obs, r, _, done, info = env.step(np.array([1.0, 0.5], dtype=np.float32))
            total += r
        assert done and total == pytest.approx(info["fitness"], rel=1e-9) and info["fitness"] > 0
        assert env.rig.__class__.__name__ == "GantryRig"
    finally:
        env.close()
        sg.drop_bench(name)
    with pytest.raises(ValueError, match="camera"):
        make_env("gantry", port="mockgrbl://x")
