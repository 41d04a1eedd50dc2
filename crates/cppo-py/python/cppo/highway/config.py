"""highway-env's config dict, verbatim: its keys, defaults and merging, translated to the Rust
core's typed config.

highway-env builds an env's config as ``default_config()`` updated by the user's dict with a
plain, shallow ``dict.update``: a top-level key replaces that entry whole. The observation and
action entries are then handed to their classes as ``**kwargs``, so every key a class does not
name keeps that class's own default, and keys nobody knows are ignored. This module does the
same (:func:`merge`), warns once about the keys highway-env would ignore, and turns the result
into the core's config (:func:`to_core_config`). A value of a wrong type or out of range is a
``ValueError`` naming the key and what is allowed; a value highway-env accepts but this
package cannot honour yet is a ``ValueError`` that says so, never silently dropped.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

from cppo.highway.actions import action_config
from cppo.highway.checks import (
    as_bool,
    as_int,
    as_number,
    fail,
    multi_agent_entry,
    pair,
    warn_ignored,
)
from cppo.highway.observations import observation_config

#: ``AbstractEnv.default_config()`` of highway-env 1.12.1.
ABSTRACT_ENV_DEFAULTS: dict[str, Any] = {
    "observation": {"type": "Kinematics"},
    "action": {"type": "DiscreteMetaAction"},
    "simulation_frequency": 15,
    "policy_frequency": 1,
    "other_vehicles_type": "highway_env.vehicle.behavior.IDMVehicle",
    "screen_width": 600,
    "screen_height": 150,
    "centering_position": [0.3, 0.5],
    "scaling": 5.5,
    "show_trajectories": False,
    "render_agent": True,
    "offscreen_rendering": None,
    "manual_control": False,
    "real_time_rendering": False,
    "neighbour_vehicles_connected_lanes": False,
}

#: ``IntersectionEnv.default_config()`` of highway-env 1.12.1 (intersection-v0).
INTERSECTION_V0_DEFAULTS: dict[str, Any] = {
    **ABSTRACT_ENV_DEFAULTS,
    "observation": {
        "type": "Kinematics",
        "vehicles_count": 15,
        "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
        "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
        "absolute": True,
        "flatten": False,
        "observe_intentions": False,
    },
    "action": {
        "type": "DiscreteMetaAction",
        "longitudinal": True,
        "lateral": False,
        "target_speeds": [0, 4.5, 9],
    },
    "duration": 13,
    "destination": "o1",
    "controlled_vehicles": 1,
    "initial_vehicle_count": 10,
    "spawn_probability": 0.6,
    "screen_width": 600,
    "screen_height": 600,
    "centering_position": [0.5, 0.6],
    "scaling": 5.5 * 1.3,
    "collision_reward": -5,
    "high_speed_reward": 1,
    "arrived_reward": 1,
    "reward_speed_range": [7.0, 9.0],
    "normalize_reward": False,
    "offroad_terminal": False,
}

_KINEMATICS_V0 = INTERSECTION_V0_DEFAULTS["observation"]
_META_ACTION_V0 = INTERSECTION_V0_DEFAULTS["action"]

#: ``ContinuousIntersectionEnv.default_config()`` (intersection-v1): continuous throttle and
#: steering of a dynamical ``BicycleVehicle``, a 5-row Kinematics with lane offsets.
INTERSECTION_V1_DEFAULTS: dict[str, Any] = {
    **INTERSECTION_V0_DEFAULTS,
    "observation": {
        "type": "Kinematics",
        "vehicles_count": 5,
        "features": ["presence", "x", "y", "vx", "vy", "long_off", "lat_off", "ang_off"],
        "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
        "absolute": True,
        "flatten": False,
        "observe_intentions": False,
    },
    "action": {
        "type": "ContinuousAction",
        "steering_range": [-math.pi / 3, math.pi / 3],
        "longitudinal": True,
        "lateral": True,
        "dynamical": True,
        "target_speeds": [0, 4.5, 9],
    },
}

#: ``ConnectedLaneIntersectionEnv.default_config()`` (intersection-v2): v0 with the
#: connected-lane neighbour search of highway-env 1.12 (``ConnectedLaneNeighboursMixin``).
INTERSECTION_V2_DEFAULTS: dict[str, Any] = {
    **INTERSECTION_V0_DEFAULTS,
    "neighbour_vehicles_connected_lanes": True,
}

#: ``MultiAgentIntersectionEnv.default_config()`` (intersection-multi-agent-v0 and -v1): two
#: controlled vehicles, each with v0's meta-actions and Kinematics.
MULTI_AGENT_V0_DEFAULTS: dict[str, Any] = {
    **INTERSECTION_V0_DEFAULTS,
    "action": {
        "type": "MultiAgentAction",
        "action_config": {
            "type": "DiscreteMetaAction",
            "lateral": False,
            "longitudinal": True,
            "target_speeds": [0, 4.5, 9],
        },
    },
    "observation": {
        "type": "MultiAgentObservation",
        "observation_config": dict(_KINEMATICS_V0),
    },
    "controlled_vehicles": 2,
}

#: ``ConnectedLaneMultiAgentIntersectionEnv.default_config()`` (intersection-multi-agent-v2).
MULTI_AGENT_V2_DEFAULTS: dict[str, Any] = {
    **MULTI_AGENT_V0_DEFAULTS,
    "neighbour_vehicles_connected_lanes": True,
}

#: The most controlled vehicles the core simulates (agent k starts on approach k mod 4).
MAX_CONTROLLED_VEHICLES = 16

# Top-level keys that only concern highway-env's pygame viewer; our renderer takes the frame
# size (`screen_width`, `screen_height`) and nothing else from them.
RENDER_KEYS = {
    "screen_width",
    "screen_height",
    "centering_position",
    "scaling",
    "show_trajectories",
    "render_agent",
    "offscreen_rendering",
    "real_time_rendering",
}


def merge(defaults: Mapping[str, Any], user: Mapping[str, Any] | None) -> dict[str, Any]:
    """highway-env's ``configure``: a deep copy of ``defaults``, then a shallow update."""
    if user is not None and not isinstance(user, Mapping):
        raise TypeError(f"config: expected a dict, got {type(user).__name__}")
    config = copy.deepcopy(dict(defaults))
    config.update(copy.deepcopy(dict(user or {})))
    return config


def to_core_config(config: Mapping[str, Any], quirks: Any = "highway_env_1_12") -> dict[str, Any]:
    """The Rust core's config of a merged highway-env config (see the module docs)."""
    known = set(INTERSECTION_V0_DEFAULTS)
    warn_ignored("config", [k for k in config if k not in known])
    if config["other_vehicles_type"] != ABSTRACT_ENV_DEFAULTS["other_vehicles_type"]:
        raise ValueError(
            f"config[other_vehicles_type] = {config['other_vehicles_type']!r}: only "
            f"{ABSTRACT_ENV_DEFAULTS['other_vehicles_type']!r} is simulated"
        )
    controlled = as_int(
        config, "controlled_vehicles", "controlled_vehicles", 1, MAX_CONTROLLED_VEHICLES
    )
    if as_bool(config, "manual_control", "manual_control"):
        raise ValueError("config[manual_control] = True: there is no keyboard control here")
    for key in ("show_trajectories",):
        if as_bool(config, key, key):
            raise ValueError(f"config[{key}] = True: our renderer draws no trajectories")
    destination = config["destination"]
    if destination not in (None, "", "o0", "o1", "o2", "o3"):
        raise fail("destination", "None or one of 'o0', 'o1', 'o2', 'o3'", destination)
    sim = as_int(config, "simulation_frequency", "simulation_frequency", 1, 1000)
    policy = as_int(config, "policy_frequency", "policy_frequency", 1, 1000)
    if policy > sim:
        raise fail("policy_frequency", f"at most simulation_frequency ({sim})", policy)
    action_entry, _ = multi_agent_entry(
        config["action"], "action", "MultiAgentAction", "action_config"
    )
    observation_entry, _ = multi_agent_entry(
        config["observation"], "observation", "MultiAgentObservation", "observation_config"
    )
    action = action_config(action_entry)
    observation = observation_config(observation_entry)
    if observation["type"] == "TimeToCollision" and action["type"] != "DiscreteMetaAction":
        # highway-env's TTC reads the ego's target speeds: an AttributeError on a plain Vehicle.
        raise fail(
            "observation.type",
            "an action type with an MDPVehicle ego (DiscreteMetaAction) for TimeToCollision",
            action["type"],
        )
    return {
        "duration_s": as_number(config, "duration", "duration", 0.0),
        "simulation_frequency_hz": sim,
        "policy_frequency_hz": policy,
        "initial_vehicle_count": as_int(
            config, "initial_vehicle_count", "initial_vehicle_count", 0, 10_000
        ),
        "spawn_probability": as_number(config, "spawn_probability", "spawn_probability", 0.0, 1.0),
        "destination": destination or "",  # "": drawn per episode, as highway-env's None
        "collision_reward": as_number(config, "collision_reward", "collision_reward"),
        "high_speed_reward": as_number(config, "high_speed_reward", "high_speed_reward"),
        "arrived_reward": as_number(config, "arrived_reward", "arrived_reward"),
        "reward_speed_range_mps": pair(config["reward_speed_range"], "reward_speed_range"),
        "normalize_reward": as_bool(config, "normalize_reward", "normalize_reward"),
        "offroad_terminal": as_bool(config, "offroad_terminal", "offroad_terminal"),
        "neighbour_vehicles_connected_lanes": as_bool(
            config, "neighbour_vehicles_connected_lanes", "neighbour_vehicles_connected_lanes"
        ),
        "controlled_vehicles": controlled,
        "action": action,
        "observation": observation,
        "quirks": quirks,
    }


def multi_agent_io(config: Mapping[str, Any]) -> tuple[bool, bool]:
    """Whether the action and the observation are ``MultiAgentAction`` /
    ``MultiAgentObservation`` (a Tuple of one per controlled vehicle)."""
    action = config["action"]
    observation = config["observation"]
    return (
        isinstance(action, Mapping) and action.get("type") == "MultiAgentAction",
        isinstance(observation, Mapping) and observation.get("type") == "MultiAgentObservation",
    )


def frame_size(config: Mapping[str, Any]) -> tuple[int, int]:
    """Our renderer's frame size from highway-env's ``screen_width`` / ``screen_height``."""
    w = as_int(config, "screen_width", "screen_width", 16, 8192)
    h = as_int(config, "screen_height", "screen_height", 16, 8192)
    return w, h
