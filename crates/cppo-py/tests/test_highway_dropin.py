"""``cppo/intersection-v0`` beside the real highway-env 1.12.1's ``intersection-v0``: the same
config dict (merging, defaults, ``configure``), the same spaces and info keys; what we cannot
honour yet is a clear ``ValueError``."""

from __future__ import annotations

import os
import warnings

import gymnasium as gym
import numpy as np
import pytest

import cppo  # noqa: F401  (registers the ids)
from cppo.highway import observations as he_observations

if os.environ.get("CI") != "true":  # CI installs it (.ci/test) and must run these tests
    pytest.importorskip("highway_env", reason="needs `pip install highway-env==1.12.1`")
import highway_env  # noqa: E402, F401

# Configs of the kinds people pass to gym.make("intersection-v0", config=...).
ACCEPTED = {
    "defaults": None,
    "spawn counts": {"initial_vehicle_count": 4, "spawn_probability": 0.2},
    "destination": {"destination": "o3"},
    "random destination": {"destination": None},
    "reward weights": {"collision_reward": -10, "high_speed_reward": 0.5, "normalize_reward": True},
    "duration": {"duration": 20},
    "policy frequency": {"policy_frequency": 5},
    "target speeds": {"action": {"type": "DiscreteMetaAction", "target_speeds": [0, 3, 6, 9]}},
    "action type, lateral": {"action": {"type": "DiscreteMetaAction", "lateral": True}},
    "observation type only": {"observation": {"type": "Kinematics"}},
    "kinematics, 10 vehicles": {"observation": {"type": "Kinematics", "vehicles_count": 10}},
    "kinematics, every feature": {
        "observation": {
            "type": "Kinematics",
            "features": list(he_observations.KINEMATICS_FEATURES),
            "absolute": False,
            "normalize": False,
        }
    },
    "flatten key": {"observation": {"type": "Kinematics", "flatten": False}},
    "continuous action": {"action": {"type": "ContinuousAction"}},
    "continuous throttle only, speed range": {
        "action": {"type": "ContinuousAction", "lateral": False, "speed_range": [0, 12]}
    },
    "continuous, own ranges": {
        "action": {
            "type": "ContinuousAction",
            "acceleration_range": [-3, 2],
            "steering_range": [-0.3, 0.3],
            "clip": False,
        }
    },
    "occupancy grid": {"observation": {"type": "OccupancyGrid"}},
    "occupancy grid, aligned, as image": {
        "observation": {
            "type": "OccupancyGrid",
            "features": ["presence", "x", "y", "on_road"],
            "features_range": {"x": [-30, 30], "y": [-30, 30]},
            "grid_step": [2, 2],
            "align_to_vehicle_axes": True,
            "as_image": True,
        }
    },
    "time to collision": {"observation": {"type": "TimeToCollision"}},
    "time to collision, 2 Hz, horizon 5": {
        "observation": {"type": "TimeToCollision", "horizon": 5},
        "policy_frequency": 2,
    },
    "lidar": {"observation": {"type": "LidarObservation"}},
    "lidar, raw, 32 cells": {
        "observation": {
            "type": "LidarObservation",
            "cells": 32,
            "maximum_range": 40,
            "normalize": False,
        }
    },
    "discrete action": {"action": {"type": "DiscreteAction"}},
    "discrete action, 5 steering values": {
        "action": {"type": "DiscreteAction", "longitudinal": False, "actions_per_axis": 5}
    },
}

NOT_YET = {
    "TupleObservation": {"observation": {"type": "TupleObservation", "observation_configs": []}},
    "more controlled vehicles than the core takes": {"controlled_vehicles": 17},
}


def pair(config):
    theirs = gym.make("intersection-v0", config=config).unwrapped
    ours = gym.make("cppo/intersection-v0", config=config).unwrapped
    return theirs, ours


def plain(value):
    """A config value with numpy types and tuples made plain, for comparison."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def test_default_config_is_highway_envs():
    from highway_env.envs.intersection_env import IntersectionEnv

    assert plain(cppo.highway.IntersectionEnv.default_config()) == plain(
        IntersectionEnv.default_config()
    )


@pytest.mark.parametrize("name", sorted(ACCEPTED))
def test_config_and_spaces_equal_highway_envs(name):
    theirs, ours = pair(ACCEPTED[name])
    theirs.reset(seed=0)
    ours.reset(seed=0)
    assert plain(ours.config) == plain(theirs.config)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space


def test_info_has_highway_envs_keys_and_types():
    theirs, ours = pair(None)
    _, info_t = theirs.reset(seed=0)
    _, info_o = ours.reset(seed=0)
    assert info_o.keys() == info_t.keys()
    assert info_o["rewards"].keys() == info_t["rewards"].keys()
    step_t = theirs.step(1)[4]
    step_o = ours.step(1)[4]
    assert step_o.keys() == step_t.keys()
    for key in ("agents_rewards", "agents_terminated"):
        assert isinstance(step_o[key], tuple) and len(step_o[key]) == len(step_t[key]) == 1
    assert step_o["action"] == step_t["action"] == 1


def test_configure_then_reset_rebuilds_the_spaces():
    env = gym.make("cppo/intersection-v0").unwrapped
    assert env.action_space.n == 3
    env.configure({"action": {"type": "DiscreteMetaAction", "lateral": True}})
    env.reset(seed=1)
    assert env.action_space.n == 5
    # highway-env's shallow merge: the action entry was replaced whole, so its target speeds
    # are DiscreteMetaAction's own default, not intersection-v0's.
    assert env.config["action"] == {"type": "DiscreteMetaAction", "lateral": True}


def test_reset_options_config_as_highway_env():
    env = gym.make("cppo/intersection-v0").unwrapped
    env.reset(seed=0, options={"config": {"observation": {"type": "Kinematics"}}})
    assert env.observation_space.shape == (5, 5)


@pytest.mark.parametrize("name", sorted(NOT_YET))
def test_what_we_cannot_honour_yet_is_a_clear_error(name):
    with pytest.raises(ValueError, match="not yet supported|controlled_vehicles"):
        gym.make("cppo/intersection-v0", config=NOT_YET[name])


@pytest.mark.parametrize(
    "config, key",
    [
        ({"observation": {"type": "Nope"}}, "observation.type"),
        ({"action": {"type": "DiscreteMetaAction", "lateral": "yes"}}, "action.lateral"),
        ({"duration": "long"}, "duration"),
        ({"spawn_probability": 1.5}, "spawn_probability"),
        ({"observation": {"type": "Kinematics", "features": ["speed"]}}, "observation.features"),
        (
            {"observation": {"type": "Kinematics", "vehicles_count": 0}},
            "observation.vehicles_count",
        ),
        ({"destination": "o9"}, "destination"),
        ({"action": {"type": "ContinuousAction", "dynamical": "yes"}}, "action.dynamical"),
        ({"action": {"type": "MultiAgentAction"}}, "action"),
        (
            {"observation": {"type": "MultiAgentObservation", "observation_config": {"type": "X"}}},
            "observation.type",
        ),
        ({"controlled_vehicles": 0}, "controlled_vehicles"),
        ({"observation": {"type": "OccupancyGrid", "absolute": True}}, "observation.absolute"),
        ({"observation": {"type": "OccupancyGrid", "grid_step": [0, 5]}}, "observation.grid_step"),
        ({"observation": {"type": "LidarObservation", "cells": 0}}, "observation.cells"),
        (
            {"observation": {"type": "TimeToCollision"}, "action": {"type": "ContinuousAction"}},
            "observation.type",
        ),
        ({"action": {"type": "ContinuousAction", "speed_range": [9, 1]}}, "action.speed_range"),
        ({"action": {"type": "DiscreteAction", "actions_per_axis": 0}}, "action.actions_per_axis"),
        ({"policy_frequency": 30}, "policy_frequency"),
        ({"reward_speed_range": [7]}, "reward_speed_range"),
        ({"action": "DiscreteMetaAction"}, "action"),
    ],
)
def test_bad_values_name_the_key(config, key):
    with pytest.raises(ValueError, match=rf"config\[{key}\]"):
        gym.make("cppo/intersection-v0", config=config)


def test_unknown_keys_are_accepted_with_one_warning():
    config = {"my_key": 1, "observation": {"type": "Kinematics", "grid": 3}}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make("cppo/intersection-v0", config=config)
        env.reset(seed=0)
        env.unwrapped.configure({})
        env.reset(seed=1)
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert sum("my_key" in m for m in messages) == 1, messages
    assert sum("grid" in m for m in messages) == 1, messages
    # highway-env accepts the same config.
    gym.make("intersection-v0", config=config).reset(seed=0)
