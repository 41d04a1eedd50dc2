"""`cppo/intersection-v0` and the real highway-env 1.12.1's `intersection-v0`, stepped side by
side from the same seeds with the same random actions (`tools/highway_env/side_by_side.py`):
the same observations, rewards, flags and info, episode after episode. Also: a later
`reset()` without a seed goes on with the generator as highway-env's does, and an env rebuilt by
`configure()` keeps it."""

from __future__ import annotations

import os
import sys

import gymnasium as gym
import numpy as np
import pytest

import cppo  # noqa: F401  (registers cppo/intersection-v0)
from conftest import REPO

if os.environ.get("CI") != "true":  # CI installs it (.ci/test) and must run these tests
    pytest.importorskip("highway_env", reason="needs `pip install highway-env==1.12.1`")

sys.path.insert(0, str(REPO / "tools" / "highway_env"))

import side_by_side  # noqa: E402

CONFIGS = {
    "defaults": (None, 50),
    "lateral actions, random destination": (
        {
            "action": {"type": "DiscreteMetaAction", "lateral": True, "target_speeds": [0, 4.5, 9]},
            "destination": None,
        },
        50,
    ),
    "raw relative kinematics, every feature": (
        {
            "observation": {
                "type": "Kinematics",
                "vehicles_count": 10,
                "features": [
                    "presence", "x", "y", "vx", "vy", "heading", "cos_h", "sin_h",
                    "cos_d", "sin_d", "long_off", "lat_off", "ang_off",
                ],
                "absolute": False,
                "normalize": False,
            }
        },
        25,
    ),
    "Kinematics' own defaults (relative, highway-env's ranges)": (
        {"observation": {"type": "Kinematics"}},
        25,
    ),
    "continuous actions (float32, as action_space.sample() gives)": (
        {"action": {"type": "ContinuousAction"}},
        50,
    ),
    "continuous throttle only, speed range, 20 s": (
        {
            "action": {"type": "ContinuousAction", "lateral": False, "speed_range": [0, 12]},
            "duration": 20,
        },
        15,
    ),
    "discrete actions, 4 per axis": (
        {"action": {"type": "DiscreteAction", "actions_per_axis": 4}},
        25,
    ),
    "time to collision": ({"observation": {"type": "TimeToCollision"}}, 50),
    "time to collision, 2 Hz, horizon 5, lateral actions": (
        {
            "observation": {"type": "TimeToCollision", "horizon": 5},
            "policy_frequency": 2,
            "action": {"type": "DiscreteMetaAction", "lateral": True, "target_speeds": [0, 4.5, 9]},
        },
        15,
    ),
    "lidar": ({"observation": {"type": "LidarObservation"}}, 50),
    "lidar, raw, 32 cells": (
        {
            "observation": {
                "type": "LidarObservation",
                "cells": 32,
                "maximum_range": 40,
                "normalize": False,
            }
        },
        15,
    ),
    "occupancy grid": ({"observation": {"type": "OccupancyGrid"}}, 50),
    "occupancy grid, aligned, x/y ranges, as image": (
        {
            "observation": {
                "type": "OccupancyGrid",
                "features": ["presence", "x", "y", "vx", "cos_h", "on_road"],
                "features_range": {"x": [-30, 30], "y": [-30, 30], "vx": [-20, 20]},
                "grid_step": [2, 2],
                "align_to_vehicle_axes": True,
                "as_image": True,
            }
        },
        15,
    ),
    "dense, 5 Hz decisions": (
        {"initial_vehicle_count": 16, "spawn_probability": 0.9, "policy_frequency": 5},
        25,
    ),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_seeded_random_episodes_equal_highway_envs(name):
    config, episodes = CONFIGS[name]
    results = side_by_side.compare_many(config, range(episodes))
    print(f"\n{name}: {side_by_side.summary(results, config)}")
    for r in results:
        if not r.identical:
            kind = "chaotic" if r.chaotic else "DIFFERENT"
            print(
                f"  {kind} seed {r.seed}: {r.differences[0]}; highway-env vs itself {r.sensitivity}"
            )
    different = [r for r in results if not (r.identical or r.chaotic)]
    assert not different, [f"seed {r.seed}: {r.differences[0]}" for r in different]
    assert sum(r.identical for r in results) >= 0.9 * len(results)


def test_unseeded_resets_go_on_with_highway_envs_generator():
    theirs = gym.make("intersection-v0").unwrapped
    ours = gym.make("cppo/intersection-v0").unwrapped
    for k in range(4):
        seed = 11 if k == 0 else None
        obs_t, _ = theirs.reset(seed=seed)
        obs_o, _ = ours.reset(seed=seed)
        np.testing.assert_allclose(obs_o, obs_t, atol=1e-6, err_msg=f"episode {k}")
        for _ in range(3):  # the end-of-step spawns draw from the same generator
            obs_t, *_ = theirs.step(1)
            obs_o, *_ = ours.step(1)
        np.testing.assert_allclose(obs_o, obs_t, atol=1e-6, err_msg=f"episode {k} steps")


def test_configure_keeps_the_generator():
    theirs = gym.make("intersection-v0").unwrapped
    ours = gym.make("cppo/intersection-v0").unwrapped
    theirs.reset(seed=5)
    ours.reset(seed=5)
    change = {"observation": {"type": "Kinematics", "vehicles_count": 8}}
    theirs.configure(change)
    ours.configure(change)
    obs_t, _ = theirs.reset()
    obs_o, _ = ours.reset()
    assert obs_o.shape == obs_t.shape == (8, 5)
    np.testing.assert_allclose(obs_o, obs_t, atol=1e-6)


def test_the_stock_env_seeds_as_highway_env_too():
    theirs = gym.make("intersection-v0").unwrapped
    ours = cppo.IntersectionStockEnv()
    np.testing.assert_allclose(ours.reset(seed=21)[0], theirs.reset(seed=21)[0], atol=1e-6)
