"""``gym.make_vec("cppo/intersection-v0")``: N envs stepped in Rust give what Gymnasium's
``SyncVectorEnv`` over N single ``cppo/intersection-v0`` envs gives with same-step autoreset
(observations, rewards, flags, infos with their masks, ``final_obs`` / ``final_info``), and
sub-env i of ``reset(seed=s)`` plays highway-env's episode ``s + i``."""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import cppo  # noqa: F401  (registers cppo/intersection-v0)
from cppo.highway.vector import IntersectionVectorEnv

CONFIGS = {
    "defaults": None,
    "continuous": {"action": {"type": "ContinuousAction"}},
    "occupancy grid, 5 Hz": {"observation": {"type": "OccupancyGrid"}, "policy_frequency": 5},
}


def sync(config, n: int) -> SyncVectorEnv:
    return SyncVectorEnv(
        [lambda: gym.make("cppo/intersection-v0", config=config) for _ in range(n)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )


def assert_same(ours, theirs, path="", skip=("action",)):
    """Equal nested infos (dicts of arrays), skipping the randomly sampled reset actions."""
    if isinstance(theirs, dict):
        assert set(ours) == set(theirs), f"{path}: {sorted(ours)} vs {sorted(theirs)}"
        for key in theirs:
            if key in skip:
                continue
            assert_same(ours[key], theirs[key], f"{path}.{key}", skip)
        return
    theirs = np.asarray(theirs)
    ours = np.asarray(ours)
    assert ours.dtype == theirs.dtype, f"{path}: dtype {ours.dtype} vs {theirs.dtype}"
    if theirs.dtype == object:
        for a, b in zip(ours, theirs):
            if b is None:
                assert a is None, path
            else:
                np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=0, err_msg=path)
    else:
        np.testing.assert_array_equal(ours, theirs, err_msg=path)


def test_make_vec_is_the_rust_batch():
    envs = gym.make_vec("cppo/intersection-v0", num_envs=3, config={"duration": 5})
    assert isinstance(envs.unwrapped, IntersectionVectorEnv)
    single = gym.make("cppo/intersection-v0", config={"duration": 5})
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space.shape == (3, *single.observation_space.shape)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_batch_equals_sync_vector_env_with_same_step_autoreset(name):
    config, n = CONFIGS[name], 4
    ours = gym.make_vec("cppo/intersection-v0", num_envs=n, config=config)
    theirs = sync(config, n)
    obs_o, info_o = ours.reset(seed=40)
    obs_t, info_t = theirs.reset(seed=40)
    np.testing.assert_array_equal(obs_o, obs_t)
    assert_same(info_o, info_t)
    theirs.action_space.seed(7)
    endings = 0
    for step in range(70):
        actions = theirs.action_space.sample()
        out_o = ours.step(actions)
        out_t = theirs.step(actions)
        for k in range(4):
            np.testing.assert_array_equal(out_o[k], out_t[k], err_msg=f"step {step} item {k}")
        assert_same(out_o[4], out_t[4], f"step {step}")
        if "final_info" in out_t[4]:
            endings += int(out_t[4]["_final_info"].sum())
            # The last step's action is in final_info; the reset info holds a sampled one.
            assert_same(
                out_o[4]["final_info"]["action"], out_t[4]["final_info"]["action"], "final action"
            )
    assert endings > 0, "some episodes ended and were reset on the same step"


@pytest.mark.skipif(
    os.environ.get("CI") != "true" and not __import__("importlib").util.find_spec("highway_env"),
    reason="needs `pip install highway-env==1.12.1`",
)
def test_sub_env_i_plays_highway_envs_episode_seed_plus_i():
    import highway_env  # noqa: F401

    envs = gym.make_vec("cppo/intersection-v0", num_envs=3)
    obs, _ = envs.reset(seed=900)
    for i in range(3):
        want, _ = gym.make("intersection-v0").reset(seed=900 + i)
        np.testing.assert_allclose(obs[i], want, atol=1e-6)


def test_seeds_and_unseeded_resets():
    envs = gym.make_vec("cppo/intersection-v0", num_envs=2)
    a, _ = envs.reset(seed=[5, 9])
    b, _ = gym.make_vec("cppo/intersection-v0", num_envs=2).reset(seed=5)
    np.testing.assert_array_equal(a[0], b[0])
    single = gym.make("cppo/intersection-v0")
    single.reset(seed=9)
    follow, _ = single.reset()
    c, _ = envs.reset()  # goes on with each env's generator
    np.testing.assert_array_equal(c[1], follow)


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="num_envs"):
        IntersectionVectorEnv(num_envs=0)
    envs = gym.make_vec("cppo/intersection-v0", num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.array([0, 1]))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        envs.step(np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="action 7 is out of range"):
        envs.step(np.array([0, 7]))
    with pytest.raises(ValueError, match="seed"):
        envs.reset(seed=[1])
    with pytest.raises(ValueError, match="config"):
        gym.make_vec("cppo/intersection-v0", num_envs=2, config={"duration": "long"})
