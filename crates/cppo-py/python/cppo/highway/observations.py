"""highway-env's observation types (``envs/common/observation.py``): their keyword defaults,
the checks of ``config["observation"]``, the Rust core's keys and the Gymnasium space."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from cppo.highway.checks import (
    QUIET_EXTRA_KEYS,
    as_bool,
    as_int,
    as_number,
    fail,
    kind_of,
    pair,
    warn_ignored,
)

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

#: ``TimeToCollisionObservation``, ``LidarObservation`` and ``OccupancyGridObservation``'s
#: keyword defaults.
TIME_TO_COLLISION_DEFAULTS: dict[str, Any] = {"horizon": 10}
LIDAR_DEFAULTS: dict[str, Any] = {"cells": 16, "maximum_range": 60, "normalize": True}
OCCUPANCY_GRID_DEFAULTS: dict[str, Any] = {
    "features": ["presence", "vx", "vy", "on_road"],
    "grid_size": [[-5.5 * 5, 5.5 * 5], [-5.5 * 5, 5.5 * 5]],
    "grid_step": [5, 5],
    "features_range": None,
    "absolute": False,
    "align_to_vehicle_axes": False,
    "clip": True,
    "as_image": False,
}

#: highway-env's observation types, and what this package does with each.
OBSERVATION_TYPES = {
    "Kinematics": None,
    "OccupancyGrid": None,
    "TimeToCollision": None,
    "LidarObservation": None,
    "GrayscaleObservation": "needs pygame's pixels, which this package does not draw",
    "KinematicsGoal": "not an intersection observation",
    "AttributesObservation": "not an intersection observation",
    "ExitObservation": "not an intersection observation",
    # Wraps a per-agent type (cppo.highway.checks.multi_agent_entry), never reaches here.
    "MultiAgentObservation": "it must wrap a per-agent observation type",
    "TupleObservation": "not yet supported",
}

_DEFAULTS = {
    "Kinematics": KINEMATICS_DEFAULTS,
    "OccupancyGrid": OCCUPANCY_GRID_DEFAULTS,
    "TimeToCollision": TIME_TO_COLLISION_DEFAULTS,
    "LidarObservation": LIDAR_DEFAULTS,
}


def observation_config(entry: Any) -> dict[str, Any]:
    """The core's keys of highway-env's ``config["observation"]``."""
    kind = kind_of(entry, "observation", OBSERVATION_TYPES)
    defaults = _DEFAULTS[kind]
    obs = {**defaults, **{k: v for k, v in entry.items() if k != "type"}}
    extra = [k for k in entry if k not in defaults and k not in QUIET_EXTRA_KEYS]
    warn_ignored("config['observation']", extra)
    core: dict[str, Any] = {"type": kind}
    if kind == "Kinematics":
        core.update(_kinematics(obs))
    elif kind == "TimeToCollision":
        core["horizon_s"] = as_number(obs, "horizon", "observation.horizon", 0.0, 10_000.0)
    elif kind == "LidarObservation":
        core["cells"] = as_int(obs, "cells", "observation.cells", 1, 4096)
        core["maximum_range_m"] = as_number(obs, "maximum_range", "observation.maximum_range", 0.0)
        if core["maximum_range_m"] <= 0:
            raise fail("observation.maximum_range", "a range > 0 m", obs["maximum_range"])
        core["normalize"] = as_bool(obs, "normalize", "observation.normalize")
    else:
        core.update(_occupancy_grid(obs))
    return core


def _features(obs: Mapping[str, Any], allowed: tuple[str, ...], default: list[str]) -> list[str]:
    features = obs["features"] or default  # highway-env: `features or self.FEATURES`
    if not isinstance(features, (list, tuple)) or not all(isinstance(f, str) for f in features):
        raise fail("observation.features", "a list of feature names", features)
    unknown = [f for f in features if f not in allowed]
    if unknown:
        raise fail("observation.features", f"names among {list(allowed)}", unknown)
    return list(features)


def _ranges(obs: Mapping[str, Any], allowed: tuple[str, ...]) -> dict[str, list[float]]:
    """``features_range``; {} for highway-env's own ranges (the core's format, TOML, has no
    null)."""
    ranges = obs["features_range"]
    if not ranges:
        return {}
    if not isinstance(ranges, Mapping):
        raise fail("observation.features_range", "a dict of feature -> [low, high]", ranges)
    checked = {k: pair(v, f"observation.features_range.{k}") for k, v in ranges.items()}
    for k in checked:
        if k not in allowed:
            raise fail("observation.features_range", f"keys among {list(allowed)}", k)
    return checked


def _kinematics(obs: Mapping[str, Any]) -> dict[str, Any]:
    if obs["order"] not in ("sorted", "shuffled"):
        raise fail("observation.order", "'sorted' or 'shuffled'", obs["order"])
    if obs["order"] == "shuffled":
        raise ValueError(
            "config[observation.order] = 'shuffled': highway-env accepts it, but this package "
            "does not shuffle rows yet (highway-env shuffles with the env's generator)"
        )
    return {
        "vehicles_count": as_int(obs, "vehicles_count", "observation.vehicles_count", 1, 1000),
        "features": _features(obs, KINEMATICS_FEATURES, KINEMATICS_DEFAULTS["features"]),
        "features_range": _ranges(obs, KINEMATICS_FEATURES),
        "absolute": as_bool(obs, "absolute", "observation.absolute"),
        "order": "sorted",
        "normalize": as_bool(obs, "normalize", "observation.normalize"),
        "clip": as_bool(obs, "clip", "observation.clip"),
        "see_behind": as_bool(obs, "see_behind", "observation.see_behind"),
        "observe_intentions": as_bool(obs, "observe_intentions", "observation.observe_intentions"),
        # include_obstacles: the intersection has no obstacles, so either value observes the same.
    }


def _occupancy_grid(obs: Mapping[str, Any]) -> dict[str, Any]:
    grid_features = (*KINEMATICS_FEATURES, "on_road")
    if as_bool(obs, "absolute", "observation.absolute"):
        raise ValueError(
            "config[observation.absolute] = True: highway-env's OccupancyGrid raises "
            "NotImplementedError for it"
        )
    size = obs["grid_size"]
    if not (isinstance(size, (list, tuple, np.ndarray)) and len(size) == 2):
        raise fail("observation.grid_size", "[[x min, x max], [y min, y max]]", size)
    grid_size = [pair(list(axis), "observation.grid_size") for axis in size]
    grid_step = pair(list(obs["grid_step"]), "observation.grid_step")
    if min(grid_step) <= 0:
        raise fail("observation.grid_step", "two cell sizes > 0 m", obs["grid_step"])
    return {
        "features": _features(obs, grid_features, OCCUPANCY_GRID_DEFAULTS["features"]),
        "features_range": _ranges(obs, grid_features),
        "absolute": False,
        "grid_size_m": grid_size,
        "grid_step_m": grid_step,
        "align_to_vehicle_axes": as_bool(
            obs, "align_to_vehicle_axes", "observation.align_to_vehicle_axes"
        ),
        "clip": as_bool(obs, "clip", "observation.clip"),
        "as_image": as_bool(obs, "as_image", "observation.as_image"),
    }


def observation_space(core: Any, observation: Mapping[str, Any]) -> spaces.Space:
    """highway-env's ``ObservationType.space()``: the core env's shape, with the bounds and
    dtype of the type (``observation`` is the core's observation config)."""
    shape = tuple(core.obs_shape)
    kind = observation["type"]
    if kind == "TimeToCollision":
        return spaces.Box(low=0, high=1, shape=shape, dtype=np.float32)
    if kind == "LidarObservation":
        high = 1 if observation["normalize"] else observation["maximum_range_m"]
        return spaces.Box(low=-high, high=high, shape=shape, dtype=np.float32)
    if kind == "OccupancyGrid" and observation["as_image"]:
        return spaces.Box(low=0, high=255, shape=shape, dtype=np.uint8)
    return spaces.Box(low=-np.inf, high=np.inf, shape=shape, dtype=np.float32)


def as_numpy(obs: np.ndarray, space: spaces.Space) -> Any:
    """The core's flat float32 observation in the space's shape and dtype: one array, or for
    a ``MultiAgentObservation``'s Tuple space a tuple of the agents' arrays (the core's buffer
    holds every agent's observation in turn; a single-agent space takes the first)."""
    if isinstance(space, spaces.Tuple):
        agents = obs.reshape(-1, *space.spaces[0].shape) if space.spaces else obs[:0]
        return tuple(as_numpy(agents[k], s) for k, s in enumerate(space.spaces))
    obs = obs[: int(np.prod(space.shape))].reshape(space.shape)
    return obs if space.dtype == np.float32 else obs.astype(space.dtype)
