"""Record highway-env 1.12.1's observations of seeded intersection-v0 episodes as golden
fixtures for `crates/cppo-sim/tests/golden_observation_types.rs`.

For each observation type of `OBSERVATIONS` the script plays the seeded episodes of its
`RUNS` (env config overrides such as the policy frequency, and seeds), with random
actions drawn from the seeded action space. The env observes with the run's `primary`
config. Whenever it observes (at the reset, and inside every step, before
IntersectionEnv removes arrived vehicles and spawns new ones), the script records every
vehicle's state and every config of the type computed on that scene by
`observation_factory`; the primary one must equal what `reset`/`step` returned.
Output: `crates/cppo-sim/tests/golden/observations/<file>.json`, compact JSON:

* `vehicle_fields` names the columns of each vehicle row: class name, x, y, heading,
  speed, lane index [from, to, id], route (list of [from, to, id|null], or null),
  crashed, solid (0/1);
* each step gives `ego` (the row of `env.vehicle`), its `target_speeds` and
  `speed_index`, and `observations`: config name -> the array, nested in numpy's shape.
  A float32 is written as its shortest float32 decimal when reading that decimal as a
  float64 and rounding to float32 gives it back (else as its exact float64 value).

`EXTRAS` adds per-step facts of a type (TimeToCollision: `is_connected_road` of the
ego's lane and route to each vehicle's lane), `SHAPE_CHECKS` per-file facts
(TimeToCollision: its time cells at frequencies where highway-env's two formulas
differ). To add an observation type, add its configs to `OBSERVATIONS`, its runs to
`RUNS` and its file name to `FILES`.

    python tools/highway_env/record_observation_fixtures.py [--only TYPE ...] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]
DEFAULT_OUT = REPO / "crates/cppo-sim/tests/golden/observations"
FORMAT = "highway-env-observation-golden/1"
VEHICLE_FIELDS = [
    "class",
    "x",
    "y",
    "heading",
    "speed",
    "lane_index",
    "route",
    "crashed",
    "solid",
]

# Observation type -> config name -> highway-env observation config.
OBSERVATIONS: dict[str, dict[str, dict[str, Any]]] = {
    "TimeToCollision": {
        "horizon10": {"type": "TimeToCollision", "horizon": 10},
    },
    "LidarObservation": {
        "default": {"type": "LidarObservation"},
        "cells32_range40_raw": {
            "type": "LidarObservation",
            "cells": 32,
            "maximum_range": 40,
            "normalize": False,
        },
    },
}

# Observation type -> runs: env config overrides, the config the env observes with, and
# the seeds (of the reset and of the action space). Seeds are few to keep the files small
# (every step stores the whole scene).
RUNS: dict[str, list[dict[str, Any]]] = {
    "TimeToCollision": [
        {"env": {"policy_frequency": 1}, "primary": "horizon10", "seeds": [3, 7, 11]},
        {"env": {"policy_frequency": 2}, "primary": "horizon10", "seeds": [3, 11]},
    ],
    "LidarObservation": [
        {"env": {"policy_frequency": 1}, "primary": "default", "seeds": [3, 7, 11]},
        {"env": {"policy_frequency": 1}, "primary": "cells32_range40_raw", "seeds": [3]},
    ],
}

FILES = {
    "TimeToCollision": "time_to_collision.json",
    "LidarObservation": "lidar.json",
}


def _ttc_extras(env) -> dict[str, Any]:
    ego = env.vehicle
    net = env.road.network
    connected = [
        None
        if v is ego
        else int(net.is_connected_road(ego.lane_index, v.lane_index, route=ego.route, depth=3))
        for v in env.road.vehicles
    ]
    return {"connected": connected}


EXTRAS: dict[str, Callable[[Any], dict[str, Any]]] = {"TimeToCollision": _ttc_extras}


def _ttc_shape_checks() -> list[dict[str, Any]]:
    """The time cells of the observation (`int(h / (1 / f))`, as the grid) and of the
    road-less observation (`int(h * f)`, what `observe` returns while `env.road` is None,
    only inside the env's constructor, which resets right after), at horizons and
    frequencies where the two differ and one where they agree."""
    import gymnasium as gym
    from highway_env.envs.common.observation import observation_factory

    checks = []
    for horizon, frequency in [(10, 1), (10, 93), (0.7, 10)]:
        config = {"type": "TimeToCollision", "horizon": horizon}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gym.make(
                "intersection-v0",
                config={"observation": config, "policy_frequency": frequency},
            )
        space = list(env.unwrapped.observation_space.shape)
        obs, _ = env.reset(seed=0)
        unwrapped = env.unwrapped
        road, unwrapped.road = unwrapped.road, None
        road_less = observation_factory(unwrapped, dict(config)).observe()
        unwrapped.road = road
        checks.append(
            {
                "horizon": horizon,
                "policy_frequency": frequency,
                "observation": list(obs.shape),
                "space_after_make": space,
                "road_less_observation": list(road_less.shape),
            }
        )
        env.close()
    return checks


SHAPE_CHECKS: dict[str, Callable[[], list[dict[str, Any]]]] = {"TimeToCollision": _ttc_shape_checks}


def _f32_value(x: np.float32) -> float | int:
    """The shortest decimal of a float32 that a float64 parse rounds back to it."""
    if x == np.round(x) and abs(x) < 2**24:
        return int(x)
    text = np.format_float_positional(x, unique=True, trim="-")
    value = float(text)
    if np.float32(value) != x:  # never seen; fall back to the exact float64 value
        value = float(x)
    return value


def _array(obs: np.ndarray) -> Any:
    """Nested lists in numpy's shape (C order), float32 values as `_f32_value`."""
    if obs.ndim > 1:
        return [_array(row) for row in obs]
    if obs.dtype == np.float32:
        return [_f32_value(x) for x in obs]
    return obs.tolist()


def _lane(index) -> list:
    return [index[0], index[1], None if index[2] is None else int(index[2])]


def _vehicle_row(v) -> list:
    route = None if v.route is None else [_lane(r) for r in v.route]
    return [
        type(v).__name__,
        float(v.position[0]),
        float(v.position[1]),
        float(v.heading),
        float(v.speed),
        _lane(v.lane_index),
        route,
        int(bool(v.crashed)),
        int(bool(v.solid)),
    ]


def _step_record(env, kind: str, returned: np.ndarray, primary: str) -> dict[str, Any]:
    from highway_env.envs.common.observation import observation_factory

    ego = env.vehicle
    observations = {}
    for name, config in OBSERVATIONS[kind].items():
        obs = observation_factory(env, dict(config)).observe()
        if name == primary and not (obs.shape == returned.shape and np.array_equal(obs, returned)):
            raise RuntimeError(f"{kind}/{name}: observe() differs from what the env returned")
        observations[name] = _array(obs)
    for v in env.road.vehicles:
        if (v.LENGTH, v.WIDTH) != (5.0, 2.0):
            raise RuntimeError(f"{type(v).__name__} is {v.LENGTH} x {v.WIDTH}, not 5 x 2")
    record = {
        "ego": next(k for k, v in enumerate(env.road.vehicles) if v is ego),
        "target_speeds": [float(s) for s in ego.target_speeds],
        "speed_index": int(ego.speed_index),
        "vehicles": [_vehicle_row(v) for v in env.road.vehicles],
        "observations": observations,
    }
    if kind in EXTRAS:
        record.update(EXTRAS[kind](env))
    return record


def record_episode(kind: str, run: dict[str, Any], seed: int) -> dict[str, Any]:
    import gymnasium as gym

    primary = run["primary"]
    config = {**run["env"], "observation": dict(OBSERVATIONS[kind][primary])}
    with warnings.catch_warnings():
        # gymnasium warns that intersection-v0 is not the newest version.
        warnings.simplefilter("ignore")
        env = gym.make("intersection-v0", config=config)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    unwrapped = env.unwrapped
    steps = [_step_record(unwrapped, kind, obs, primary)]
    # IntersectionEnv.step observes, then removes arrived vehicles and spawns new ones: the
    # scene must be recorded when the env observes, not after step() returns.
    observation_type = unwrapped.observation_type
    observe = observation_type.observe
    seen: list[tuple[np.ndarray, dict[str, Any]]] = []

    def observe_and_record() -> np.ndarray:
        obs = observe()
        seen.append((obs, _step_record(unwrapped, kind, obs, primary)))
        return obs

    observation_type.observe = observe_and_record
    actions = []
    done = False
    while not done:
        action = int(env.action_space.sample())
        seen.clear()
        obs, _, terminated, truncated, _ = env.step(action)
        if len(seen) != 1 or seen[0][0] is not obs:
            raise RuntimeError(f"step {len(actions)}: {len(seen)} observe() calls")
        actions.append(action)
        steps.append(seen[0][1])
        done = terminated or truncated
    env.close()
    return {
        "seed": seed,
        "env_config": run["env"],
        "primary": primary,
        "actions": actions,
        "steps": steps,
    }


def record_type(kind: str) -> dict[str, Any]:
    import highway_env

    episodes = [record_episode(kind, run, seed) for run in RUNS[kind] for seed in run["seeds"]]
    doc: dict[str, Any] = {
        "format": FORMAT,
        "highway_env": highway_env.__version__ if hasattr(highway_env, "__version__") else None,
        "numpy": np.__version__,
        "env": "intersection-v0",
        "type": kind,
        "vehicle_size_m": [5.0, 2.0],
        "vehicle_fields": VEHICLE_FIELDS,
        "configs": OBSERVATIONS[kind],
        "episodes": episodes,
    }
    if kind in SHAPE_CHECKS:
        doc["shape_checks"] = SHAPE_CHECKS[kind]()
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Writes one JSON file per observation type: "
        + ", ".join(f"{k} -> {v}" for k, v in FILES.items()),
    )
    parser.add_argument(
        "--only",
        nargs="+",
        choices=sorted(OBSERVATIONS),
        help="record only these observation types (default: all)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"output folder (default: {DEFAULT_OUT.relative_to(REPO)})",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for kind in args.only or sorted(OBSERVATIONS):
        doc = record_type(kind)
        path = args.out / FILES[kind]
        path.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
        steps = sum(len(e["steps"]) for e in doc["episodes"])
        size = path.stat().st_size
        print(f"{path}: {len(doc['episodes'])} episodes, {steps} steps, {size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
