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
import warnings
from collections.abc import Mapping
from typing import Any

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

#: ``KinematicObservation.__init__``'s keyword defaults (``features=None`` means its FEATURES).
KINEMATICS_DEFAULTS: dict[str, Any] = {
    "features": ["presence", "x", "y", "vx", "vy"],
    "vehicles_count": 5,
    "features_range": None,
    "absolute": False,
    "order": "sorted",
    "normalize": True,
    "clip": True,
    "see_behind": False,
    "observe_intentions": False,
    "include_obstacles": True,
}
KINEMATICS_FEATURES = (
    "presence",
    "x",
    "y",
    "vx",
    "vy",
    "heading",
    "cos_h",
    "sin_h",
    "cos_d",
    "sin_d",
    "long_off",
    "lat_off",
    "ang_off",
)

#: ``DiscreteMetaAction.__init__``'s keyword defaults (``target_speeds=None`` means
#: ``MDPVehicle.DEFAULT_TARGET_SPEEDS`` = linspace(20, 30, 3)).
DISCRETE_META_ACTION_DEFAULTS: dict[str, Any] = {
    "longitudinal": True,
    "lateral": True,
    "target_speeds": [20.0, 25.0, 30.0],
}

#: highway-env's observation and action types, and what this package does with each.
OBSERVATION_TYPES = {
    "Kinematics": None,
    "OccupancyGrid": "not yet supported",
    "TimeToCollision": "not yet supported",
    "LidarObservation": "not yet supported",
    "GrayscaleObservation": "needs pygame's pixels, which this package does not draw",
    "KinematicsGoal": "not an intersection observation",
    "AttributesObservation": "not an intersection observation",
    "ExitObservation": "not an intersection observation",
    "MultiAgentObservation": "multi-agent intersections are not yet supported",
    "TupleObservation": "not yet supported",
}
ACTION_TYPES = {
    "DiscreteMetaAction": None,
    "ContinuousAction": "not yet supported",
    "DiscreteAction": "not yet supported",
    "MultiAgentAction": "multi-agent intersections are not yet supported",
}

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

# Keys an entry may carry without a warning: `type`, and `flatten`, which highway-env's own
# intersection defaults pass to Kinematics (it ignores it).
QUIET_EXTRA_KEYS = {"type", "flatten"}

_warned: set[tuple[str, ...]] = set()


def merge(defaults: Mapping[str, Any], user: Mapping[str, Any] | None) -> dict[str, Any]:
    """highway-env's ``configure``: a deep copy of ``defaults``, then a shallow update."""
    if user is not None and not isinstance(user, Mapping):
        raise TypeError(f"config: expected a dict, got {type(user).__name__}")
    config = copy.deepcopy(dict(defaults))
    config.update(copy.deepcopy(dict(user or {})))
    return config


def _fail(key: str, allowed: str, got: Any) -> ValueError:
    return ValueError(f"config[{key}]: expected {allowed}, got {got!r}")


def _bool(config: Mapping[str, Any], key: str, path: str) -> bool:
    value = config[key]
    if not isinstance(value, (bool, int)) or isinstance(value, float):
        raise _fail(path, "a bool", value)
    return bool(value)


def _number(config: Mapping[str, Any], key: str, path: str, lo=-math.inf, hi=math.inf) -> float:
    value = config[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, "a number", value)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise _fail(path, f"a finite number in [{lo}, {hi}]", value)
    return float(value)


def _int(config: Mapping[str, Any], key: str, path: str, lo: int, hi: int) -> int:
    value = config[key]
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise _fail(path, f"an integer in [{lo}, {hi}]", value)
    return int(value)


def _pair(value: Any, path: str) -> list[float]:
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not all(math.isfinite(v) for v in value):
        raise _fail(path, "[low, high] with two finite numbers", value)
    return [float(value[0]), float(value[1])]


def _warn_ignored(where: str, keys: list[str]) -> None:
    if not keys:
        return
    token = (where, *sorted(keys))
    if token not in _warned:
        _warned.add(token)
        warnings.warn(
            f"{where}: ignoring {sorted(keys)}, as highway-env does (not keys of this entry)",
            UserWarning,
            stacklevel=4,
        )


def _kind(entry: Any, path: str, kinds: Mapping[str, str | None]) -> str:
    if not isinstance(entry, Mapping):
        raise _fail(path, "a dict with a 'type' key", entry)
    kind = entry.get("type")
    if kind not in kinds:
        raise _fail(f"{path}.type", f"one of {sorted(kinds)}", kind)
    why = kinds[kind]
    if why is not None:
        raise ValueError(f"config[{path}.type] = {kind!r}: highway-env accepts it, but {why}")
    return kind


def observation_config(entry: Any) -> dict[str, Any]:
    """The core's Kinematics keys of highway-env's ``config["observation"]``."""
    _kind(entry, "observation", OBSERVATION_TYPES)
    obs = {**KINEMATICS_DEFAULTS, **{k: v for k, v in entry.items() if k != "type"}}
    extra = [k for k in entry if k not in KINEMATICS_DEFAULTS and k not in QUIET_EXTRA_KEYS]
    _warn_ignored("config['observation']", extra)
    features = obs["features"] or KINEMATICS_DEFAULTS["features"]
    if not isinstance(features, (list, tuple)) or not all(isinstance(f, str) for f in features):
        raise _fail("observation.features", "a list of feature names", features)
    unknown = [f for f in features if f not in KINEMATICS_FEATURES]
    if unknown:
        raise _fail("observation.features", f"names among {list(KINEMATICS_FEATURES)}", unknown)
    ranges = obs["features_range"]
    if ranges is not None:
        if not isinstance(ranges, Mapping):
            raise _fail("observation.features_range", "a dict of feature -> [low, high]", ranges)
        ranges = {k: _pair(v, f"observation.features_range.{k}") for k, v in ranges.items()}
        for k in ranges:
            if k not in KINEMATICS_FEATURES:
                allowed = f"keys among {list(KINEMATICS_FEATURES)}"
                raise _fail("observation.features_range", allowed, k)
    if obs["order"] not in ("sorted", "shuffled"):
        raise _fail("observation.order", "'sorted' or 'shuffled'", obs["order"])
    if obs["order"] == "shuffled":
        raise ValueError(
            "config[observation.order] = 'shuffled': highway-env accepts it, but this package "
            "does not shuffle rows yet (highway-env shuffles with the env's generator)"
        )
    core = {
        "vehicles_count": _int(obs, "vehicles_count", "observation.vehicles_count", 1, 1000),
        "features": list(features),
        "absolute": _bool(obs, "absolute", "observation.absolute"),
        "order": "sorted",
        "normalize": _bool(obs, "normalize", "observation.normalize"),
        "clip": _bool(obs, "clip", "observation.clip"),
        "see_behind": _bool(obs, "see_behind", "observation.see_behind"),
        "observe_intentions": _bool(obs, "observe_intentions", "observation.observe_intentions"),
        # include_obstacles: the intersection has no obstacles, so either value observes the same.
    }
    # {}: highway-env's own ranges (x ±5·MAX_SPEED, y ±4 m per side lane, vx, vy ±2·MAX_SPEED);
    # the core's format, TOML, has no null.
    core["features_range"] = ranges or {}
    return core


def action_config(entry: Any) -> dict[str, Any]:
    """The core's meta-action keys of highway-env's ``config["action"]``."""
    _kind(entry, "action", ACTION_TYPES)
    act = {**DISCRETE_META_ACTION_DEFAULTS, **{k: v for k, v in entry.items() if k != "type"}}
    extra = [
        k for k in entry if k not in DISCRETE_META_ACTION_DEFAULTS and k not in QUIET_EXTRA_KEYS
    ]
    _warn_ignored("config['action']", extra)
    speeds = act["target_speeds"]
    if speeds is None:
        speeds = DISCRETE_META_ACTION_DEFAULTS["target_speeds"]
    ok = isinstance(speeds, (list, tuple)) and len(speeds) > 0
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in speeds)
    if not ok or not all(math.isfinite(v) for v in speeds):
        raise _fail("action.target_speeds", "a non-empty list of finite speeds (m/s)", speeds)
    lateral = _bool(act, "lateral", "action.lateral")
    longitudinal = _bool(act, "longitudinal", "action.longitudinal")
    if not (lateral or longitudinal):
        raise _fail("action", "lateral or longitudinal actions (or both)", entry)
    return {
        "lateral": lateral,
        "longitudinal": longitudinal,
        "target_speeds_mps": [float(v) for v in speeds],
    }


def to_core_config(config: Mapping[str, Any], quirks: Any = "highway_env_1_12") -> dict[str, Any]:
    """The Rust core's config of a merged highway-env config (see the module docs)."""
    known = set(INTERSECTION_V0_DEFAULTS)
    _warn_ignored("config", [k for k in config if k not in known])
    if config["other_vehicles_type"] != ABSTRACT_ENV_DEFAULTS["other_vehicles_type"]:
        raise ValueError(
            f"config[other_vehicles_type] = {config['other_vehicles_type']!r}: only "
            f"{ABSTRACT_ENV_DEFAULTS['other_vehicles_type']!r} is simulated"
        )
    if _int(config, "controlled_vehicles", "controlled_vehicles", 1, 1000) != 1:
        raise ValueError(
            f"config[controlled_vehicles] = {config['controlled_vehicles']!r}: highway-env "
            "accepts it, but several controlled vehicles are not yet supported"
        )
    if _bool(config, "manual_control", "manual_control"):
        raise ValueError("config[manual_control] = True: there is no keyboard control here")
    for key in ("show_trajectories",):
        if _bool(config, key, key):
            raise ValueError(f"config[{key}] = True: our renderer draws no trajectories")
    destination = config["destination"]
    if destination not in (None, "", "o0", "o1", "o2", "o3"):
        raise _fail("destination", "None or one of 'o0', 'o1', 'o2', 'o3'", destination)
    sim = _int(config, "simulation_frequency", "simulation_frequency", 1, 1000)
    policy = _int(config, "policy_frequency", "policy_frequency", 1, 1000)
    if policy > sim:
        raise _fail("policy_frequency", f"at most simulation_frequency ({sim})", policy)
    return {
        "duration_s": _number(config, "duration", "duration", 0.0),
        "simulation_frequency_hz": sim,
        "policy_frequency_hz": policy,
        "initial_vehicle_count": _int(
            config, "initial_vehicle_count", "initial_vehicle_count", 0, 10_000
        ),
        "spawn_probability": _number(config, "spawn_probability", "spawn_probability", 0.0, 1.0),
        "destination": destination or "",  # "": drawn per episode, as highway-env's None
        "collision_reward": _number(config, "collision_reward", "collision_reward"),
        "high_speed_reward": _number(config, "high_speed_reward", "high_speed_reward"),
        "arrived_reward": _number(config, "arrived_reward", "arrived_reward"),
        "reward_speed_range_mps": _pair(config["reward_speed_range"], "reward_speed_range"),
        "normalize_reward": _bool(config, "normalize_reward", "normalize_reward"),
        "offroad_terminal": _bool(config, "offroad_terminal", "offroad_terminal"),
        "neighbour_vehicles_connected_lanes": _bool(
            config, "neighbour_vehicles_connected_lanes", "neighbour_vehicles_connected_lanes"
        ),
        "action": action_config(config["action"]),
        "observation": observation_config(config["observation"]),
        "quirks": quirks,
    }


def frame_size(config: Mapping[str, Any]) -> tuple[int, int]:
    """Our renderer's frame size from highway-env's ``screen_width`` / ``screen_height``."""
    w = _int(config, "screen_width", "screen_width", 16, 8192)
    h = _int(config, "screen_height", "screen_height", 16, 8192)
    return w, h
