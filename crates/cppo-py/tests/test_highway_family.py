"""The rest of highway-env 1.12.1's intersection family beside the real one: ``intersection-v1``
(the dynamical ``BicycleVehicle`` under continuous control), ``intersection-v2`` (connected-lane
neighbours) and ``intersection-multi-agent-v0`` / ``-v1`` / ``-v2`` (several controlled
vehicles, ``MultiAgentAction`` / ``MultiAgentObservation``, ``MultiAgentWrapper``): defaults,
spaces, seeded random episodes step by step (``tools/highway_env/side_by_side.py``), the vector
envs against single ones, and the PettingZoo ``ParallelEnv`` with PettingZoo's own API test."""

from __future__ import annotations

import os
import sys

import gymnasium as gym
import numpy as np
import pytest

import cppo  # noqa: F401  (registers the ids)
from conftest import REPO

if os.environ.get("CI") != "true":  # CI installs it (.ci/test) and must run these tests
    pytest.importorskip("highway_env", reason="needs `pip install highway-env==1.12.1`")
import highway_env  # noqa: E402, F401
from highway_env.envs import intersection_env as he  # noqa: E402

sys.path.insert(0, str(REPO / "tools" / "highway_env"))

import side_by_side  # noqa: E402

IDS = {
    "intersection-v1": he.ContinuousIntersectionEnv,
    "intersection-v2": he.ConnectedLaneIntersectionEnv,
    "intersection-multi-agent-v0": he.MultiAgentIntersectionEnv,
    "intersection-multi-agent-v1": he.MultiAgentIntersectionEnv,
    "intersection-multi-agent-v2": he.ConnectedLaneMultiAgentIntersectionEnv,
}

# (id, config, episodes): every id at its defaults, and the configs that stress what is new.
EPISODES = {
    "v1 defaults": ("intersection-v1", None, 20),
    "v1, 30 s of gentle random steering": (
        "intersection-v1",
        {
            "duration": 30,
            "action": {
                "type": "ContinuousAction",
                "steering_range": [-0.05, 0.05],
                "dynamical": True,
            },
        },
        8,
    ),
    "v1, throttle only, empty road": (
        "intersection-v1",
        {
            "initial_vehicle_count": 0,
            "spawn_probability": 0,
            "action": {"type": "ContinuousAction", "lateral": False, "dynamical": True},
        },
        8,
    ),
    "v1, discrete dynamical actions": (
        "intersection-v1",
        {"action": {"type": "DiscreteAction", "dynamical": True, "actions_per_axis": 5}},
        8,
    ),
    "v2 defaults": ("intersection-v2", None, 20),
    "multi-agent v0 defaults": ("intersection-multi-agent-v0", None, 20),
    "multi-agent v1 defaults": ("intersection-multi-agent-v1", None, 10),
    "multi-agent v2 defaults": ("intersection-multi-agent-v2", None, 10),
    "multi-agent, 4 vehicles, random destinations, lateral actions": (
        "intersection-multi-agent-v0",
        {
            "controlled_vehicles": 4,
            "destination": None,
            "action": {
                "type": "MultiAgentAction",
                "action_config": {"type": "DiscreteMetaAction", "lateral": True},
            },
        },
        8,
    ),
    "multi-agent, 3 dynamical bicycles, occupancy grids": (
        "intersection-multi-agent-v0",
        {
            "controlled_vehicles": 3,
            "action": {
                "type": "MultiAgentAction",
                "action_config": {"type": "ContinuousAction", "dynamical": True},
            },
            "observation": {
                "type": "MultiAgentObservation",
                "observation_config": {"type": "OccupancyGrid"},
            },
        },
        8,
    ),
    "two controlled vehicles, single-agent types (the first acts)": (
        "intersection-v0",
        {"controlled_vehicles": 2},
        8,
    ),
}


def plain(value):
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


@pytest.mark.parametrize("env_id", sorted(IDS))
def test_defaults_and_spaces_are_highway_envs(env_id):
    theirs = gym.make(env_id, disable_env_checker=True)
    ours = gym.make(f"cppo/{env_id}", disable_env_checker=True)
    assert plain(ours.unwrapped.default_config()) == plain(IDS[env_id].default_config())
    theirs.reset(seed=0)
    ours.reset(seed=0)
    assert plain(ours.unwrapped.config) == plain(theirs.unwrapped.config)
    assert ours.observation_space == theirs.unwrapped.observation_space
    assert ours.action_space == theirs.unwrapped.action_space


@pytest.mark.parametrize("name", sorted(EPISODES))
def test_seeded_random_episodes_equal_highway_envs(name):
    env_id, config, episodes = EPISODES[name]
    results = side_by_side.compare_many(config, range(episodes), env_id)
    print(f"\n{name}: {side_by_side.summary(results, config, env_id)}")
    different = [r for r in results if not (r.identical or r.chaotic)]
    assert not different, [f"seed {r.seed}: {r.differences[0]}" for r in different]
    assert sum(r.identical for r in results) >= 0.85 * len(results)


def test_the_wrapper_returns_each_vehicles_reward_and_termination():
    env = gym.make("cppo/intersection-multi-agent-v1")
    obs, info = env.reset(seed=3)
    assert isinstance(obs, tuple) and len(obs) == 2
    obs, reward, terminated, truncated, info = env.step((1, 1))
    assert reward == info["agents_rewards"] and len(reward) == 2
    assert terminated == info["agents_terminated"]
    assert isinstance(truncated, bool)


def test_a_dynamical_ego_is_a_bicycle_with_lateral_dynamics():
    theirs = gym.make("intersection-v1").unwrapped
    ours = gym.make("cppo/intersection-v1").unwrapped
    theirs.reset(seed=8)
    ours.reset(seed=8)
    action = np.array([0.3, 0.8], dtype=np.float32)
    for _ in range(3):
        obs_t, *_ = theirs.step(action)
        obs_o, *_ = ours.step(action)
    assert type(theirs.vehicle).__name__ == "BicycleVehicle"
    assert abs(theirs.vehicle.lateral_speed) > 1e-3  # the tyres slip
    np.testing.assert_allclose(obs_o, obs_t, atol=1e-6)


@pytest.mark.parametrize(
    "env_id", ["intersection-v1", "intersection-multi-agent-v0", "intersection-multi-agent-v2"]
)
def test_vector_env_plays_the_single_envs_episodes(env_id):
    n = 3
    vec = gym.make_vec(f"cppo/{env_id}", num_envs=n)
    singles = [gym.make(f"cppo/{env_id}") for _ in range(n)]
    obs_v, _ = vec.reset(seed=40)
    obs_s = [s.reset(seed=40 + i)[0] for i, s in enumerate(singles)]
    for i, first in enumerate(obs_s):
        mine = tuple(x[i] for x in obs_v) if isinstance(obs_v, tuple) else (obs_v[i],)
        theirs = first if isinstance(first, tuple) else (first,)
        for a, b in zip(mine, theirs):
            np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(0)
    ends = 0
    for step in range(40):
        per_env = [side_by_side.random_action(s.action_space, rng) for s in singles]
        if isinstance(vec.action_space, gym.spaces.Tuple):
            actions = tuple(np.array([a[k] for a in per_env]) for k in range(len(per_env[0])))
        else:
            actions = np.array(per_env)
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(actions)
        for i, s in enumerate(singles):
            o, r, t, tr, info = s.step(per_env[i])
            done = tr or s.unwrapped._core.last_info()["terminated"]
            mine = tuple(x[i] for x in obs_v) if isinstance(obs_v, tuple) else obs_v[i]
            if done:
                ends += 1
                mine = info_v["final_obs"][i]
                s.reset()
            np.testing.assert_array_equal(np.asarray(rew_v[i]), np.asarray(r), f"{step} {i}")
            np.testing.assert_array_equal(np.asarray(term_v[i]), np.asarray(t), f"{step} {i}")
            assert (
                info_v["agents_rewards"][i]
                == (s.unwrapped._info(s.unwrapped._core.last_info(), None)["agents_rewards"])
            )
            for a, b in zip(np.atleast_1d(mine) if not isinstance(mine, tuple) else mine,
                            np.atleast_1d(o) if not isinstance(o, tuple) else o):  # fmt: skip
                np.testing.assert_array_equal(a, b)
    assert ends > 0


def test_pettingzoo_parallel_api_test_passes():
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    from cppo.pettingzoo import IntersectionParallelEnv, parallel_env

    parallel_api_test(IntersectionParallelEnv(), num_cycles=300)
    parallel_api_test(
        IntersectionParallelEnv(
            config={
                "controlled_vehicles": 4,
                "action": {
                    "type": "MultiAgentAction",
                    "action_config": {"type": "ContinuousAction", "dynamical": True},
                },
            }
        ),
        num_cycles=200,
    )
    parallel_seed_test(parallel_env)


def test_pettingzoo_plays_the_gym_envs_episode():
    pytest.importorskip("pettingzoo")
    from cppo.pettingzoo import IntersectionParallelEnv

    pz = IntersectionParallelEnv()
    gym_env = gym.make("cppo/intersection-multi-agent-v1")
    obs, _ = pz.reset(seed=12)
    obs_g, _ = gym_env.reset(seed=12)
    for k, agent in enumerate(pz.possible_agents):
        np.testing.assert_array_equal(obs[agent], obs_g[k])
    rng = np.random.default_rng(1)
    while pz.agents:
        joint = tuple(int(rng.integers(3)) for _ in pz.possible_agents)
        actions = {a: joint[k] for k, a in enumerate(pz.possible_agents) if a in pz.agents}
        obs, rewards, terms, truncs, infos = pz.step(actions)
        obs_g, rew_g, term_g, trunc_g, _ = gym_env.step(joint)
        for agent in rewards:
            k = pz.possible_agents.index(agent)
            assert rewards[agent] == rew_g[k]
            assert terms[agent] == term_g[k]
            np.testing.assert_array_equal(obs[agent], obs_g[k])
    assert not pz.agents
    with pytest.raises(RuntimeError, match="reset"):
        pz.step({})


def test_pettingzoo_refuses_single_agent_types():
    pytest.importorskip("pettingzoo")
    from cppo.pettingzoo import IntersectionParallelEnv

    with pytest.raises(ValueError, match="MultiAgentAction"):
        IntersectionParallelEnv(config={"action": {"type": "DiscreteMetaAction"}})


def test_bad_multi_agent_input_is_a_clear_error():
    env = gym.make("cppo/intersection-multi-agent-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="tuple of 2 actions"):
        env.step(1)
    with pytest.raises(ValueError, match="tuple of 2 actions"):
        env.step((1, 1, 1))
    with pytest.raises(ValueError, match="out of range"):
        env.step((1, 9))
    vec = gym.make_vec("cppo/intersection-multi-agent-v0", num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="tuple of 2 arrays"):
        vec.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        vec.step((np.zeros(2, dtype=np.int64), np.zeros(3, dtype=np.int64)))
    cont = gym.make("cppo/intersection-v1").unwrapped
    cont.reset(seed=0)
    with pytest.raises(ValueError):
        cont.step(np.array([np.nan, 0.0], dtype=np.float32))


def test_pettingzoo_bad_actions_name_the_agents():
    pytest.importorskip("pettingzoo")
    from cppo.pettingzoo import IntersectionParallelEnv

    env = IntersectionParallelEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing"):
        env.step({"agent_0": 1})
    with pytest.raises(ValueError, match="unknown or finished"):
        env.step({"agent_0": 1, "agent_1": 1, "agent_7": 1})
