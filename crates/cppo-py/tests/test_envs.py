"""The single Gymnasium environments: API conformance, seeding, options, info, rendering."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cppo


@pytest.mark.parametrize(
    "env_id", ["cppo/Intersection-v0", "cppo/IntersectionStock-v0", "cppo/intersection-v0"]
)
def test_check_env_passes(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    rendering = gym.make(env_id, render_mode="rgb_array")
    check_env(rendering.unwrapped)


def test_spaces_are_the_documented_ones():
    env = gym.make("cppo/Intersection-v0").unwrapped
    spec = env.observation_spec
    assert env.observation_space == gym.spaces.Box(-1.0, 1.0, (spec["dim"],), np.float32)
    assert env.action_space == gym.spaces.Discrete(5)
    rows, cols = spec["matrix_shape"]
    assert spec["dim"] == rows * cols + len(spec["extra_features"])
    stock = gym.make("cppo/IntersectionStock-v0").unwrapped
    assert stock.observation_space.shape == (15, 7)
    assert stock.action_space == gym.spaces.Discrete(3)
    lateral = cppo.IntersectionStockEnv(config={"action": {"lateral": True}})
    assert lateral.action_space == gym.spaces.Discrete(5)


def rollout(env, seed, steps=40):
    obs, _ = env.reset(seed=seed)
    trace, rewards = [obs.copy()], []
    for t in range(steps):
        obs, r, term, trunc, _ = env.step((t * 3) % env.action_space.n)
        trace.append(obs.copy())
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
            trace.append(obs.copy())
    return np.array(trace), np.array(rewards)


@pytest.mark.parametrize("env_id", ["cppo/Intersection-v0", "cppo/IntersectionStock-v0"])
def test_same_seed_same_episodes_different_seed_different(env_id):
    a = rollout(gym.make(env_id), 7)
    b = rollout(gym.make(env_id), 7)
    c = rollout(gym.make(env_id), 8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0][0], c[0][0])


def test_reset_seed_is_the_episode_seed_and_later_resets_follow_the_stream():
    env = cppo.IntersectionEnv()
    _, info = env.reset(seed=123)
    assert info["seed"] == 123
    _, info = env.reset()
    assert info["seed"] == cppo.follow_on_seed(123, 1)
    # Any episode seed replays that episode.
    obs_a, _ = env.reset(seed=cppo.follow_on_seed(123, 1))
    other = cppo.IntersectionEnv()
    other.reset(seed=123)
    obs_b, _ = other.reset()
    np.testing.assert_array_equal(obs_a, obs_b)


def test_reset_options_fix_one_episode():
    env = cppo.IntersectionEnv()
    _, info = env.reset(
        seed=5, options={"vehicles": 6, "goal_exit": "west", "goal_lane": 1, "start_lane": 0}
    )
    assert (info["n_sv"], info["goal_exit"], info["goal_lane"]) == (6, "west", 1)
    info = env.step(1)[4]
    assert info["n_sv"] == 6
    exits = {env.reset(seed=s)[1]["goal_exit"] for s in range(30)}
    assert exits == {"west", "north", "east"}, "the options held for one episode only"


def test_step_info_holds_outcome_terms_n_sv_time_and_speed():
    env = cppo.IntersectionEnv(config={"traffic": {"vehicles": 3}})
    env.reset(seed=1)
    total, info, done = 0.0, None, False
    while not done:
        _, r, term, trunc, info = env.step(3)
        assert set(info["rewards"]) == set(cppo.REWARD_TERM_NAMES)
        assert r == pytest.approx(sum(info["rewards"].values()), abs=1e-12)
        total += r
        done = term or trunc
    assert info["outcome"] in cppo.OUTCOME_NAMES
    assert info["n_sv"] == 3 and info["time_s"] > 0 and info["ego_speed_mps"] >= 0
    assert (info["outcome"] == "timeout") == trunc


def test_config_dict_and_file_give_the_same_task(tmp_path):
    path = tmp_path / "task.toml"
    path.write_text("[traffic]\nvehicles = 2\n[simulation]\nduration_s = 12.0\n")
    a = cppo.IntersectionEnv(config={"traffic": {"vehicles": 2}, "simulation": {"duration_s": 12}})
    b = cppo.IntersectionEnv(config=str(path))
    assert a.config_toml == b.config_toml
    np.testing.assert_array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])


def test_rgb_array_frames():
    env = gym.make("cppo/Intersection-v0", render_mode="rgb_array", width_px=300, height_px=200)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (200, 300, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3, "the picture shows something"
    env.step(3)
    assert not np.array_equal(env.render(), frame), "the vehicles moved"
