"""Record highway-env 1.12.1's `OccupancyGridObservation` on seeded intersection-v0 episodes,
as conformance fixtures for `crates/cppo-sim/tests/golden_occupancy_grid.rs`.

    .venv/bin/python tools/highway_env/record_occupancy_fixtures.py [--seeds 0 1 ... 7] [--out DIR]

Each seed's episode runs in `gym.make("intersection-v0")` with the first observation config
below as the env's own observation, under random actions from the seeded action space, until it
terminates or is truncated. At the reset and after every step the script writes the state of
every road vehicle (in `road.vehicles` order) and the grid of every config, computed by
highway-env's own `observation_factory` on the same env (an observation changes no dynamics,
so this is what `gym.make` with that config would return; the env's own observation is checked
against it). One file per seed, `occupancy_seed<N>.json`, and `occupancy_probes_seed<N>.json`
for the first seed: its reset scene with the ego turned and the other vehicles moved onto cell
boundaries, kept where a 1-ULP error in the rotation or in the x, y round trip would move a
vehicle to another cell. Each file holds:

* `configs`: name -> the observation config dict passed to highway-env, plus `shape`.
* `lane_order`: every lane index `[from, to, id]` in `road.network.graph` order (the order
  `fill_road_layer_by_lanes` walks).
* `steps[]`: `vehicles` (`class`, `position`, `heading`, `speed`, `lane_index`, `route` as
  lane indices with null ids or null for no route, `crashed`; the ego adds `target_speeds` and
  `speed_index`), `observer` (the ego's position in `vehicles`) and `grids`: name -> one entry
  per layer, a list of `[value, [cells]]` with every cell (flat index `i * ny + j`) holding that
  value; cells holding +0.0 are left out. Values are the float32 (or uint8) numbers highway-env
  returns, written as exact doubles (Python's `repr` round-trips).
"""

from __future__ import annotations

import argparse
import json
import math
import random
import struct
import warnings
from pathlib import Path

import gymnasium as gym
import highway_env
import numpy as np
from highway_env import utils
from highway_env.envs.common.observation import observation_factory

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "crates/cppo-sim/tests/golden/observations"

ALL_FEATURES = [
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
    "on_road",
]

# The env's own observation comes first.
CONFIGS: dict[str, dict] = {
    # The class defaults: presence, vx, vy, on_road on an 11 x 11 grid of 5 m cells.
    "defaults": {"type": "OccupancyGrid"},
    # Cells in the ego's frame; x and y normalised then recovered (a lossy round trip).
    "aligned": {
        "type": "OccupancyGrid",
        "features": ["presence", "x", "y", "vx", "vy", "cos_h", "on_road"],
        "features_range": {
            "x": [-27.5, 27.5],
            "y": [-27.5, 27.5],
            "vx": [-20, 20],
            "vy": [-20, 20],
        },
        "align_to_vehicle_axes": True,
    },
    # uint8 image of 2 m cells (27 x 27: the 55 m do not divide evenly).
    "image": {"type": "OccupancyGrid", "grid_step": [2, 2], "as_image": True},
    # Every feature, unclipped, on an off-centre grid of unequal steps; vx, vy stay raw
    # because a non-empty features_range replaces the defaults.
    "everything": {
        "type": "OccupancyGrid",
        "features": ALL_FEATURES,
        "grid_size": [[-20, 40], [-15, 15]],
        "grid_step": [3, 2.5],
        "features_range": {
            "x": [-40, 40],
            "y": [-30, 10],
            "heading": [-3.2, 3.2],
            "long_off": [0, 100],
        },
        "clip": False,
    },
}


def lane_ref(index) -> list:
    return [index[0], index[1], None if index[2] is None else int(index[2])]


def vehicle_record(v) -> dict:
    rec = {
        "class": type(v).__name__,
        "position": [float(v.position[0]), float(v.position[1])],
        "heading": float(v.heading),
        "speed": float(v.speed),
        "lane_index": lane_ref(v.lane_index),
        "route": None if v.route is None else [lane_ref(r) for r in v.route],
        "crashed": bool(v.crashed),
    }
    if hasattr(v, "target_speeds"):
        rec["target_speeds"] = [float(s) for s in v.target_speeds]
        rec["speed_index"] = int(v.speed_index)
    return rec


def sparse_grid(obs: np.ndarray) -> list:
    """Per layer, `[value, [flat cells]]` groups in first-seen order; +0.0 cells left out."""
    layers = []
    for layer in obs.reshape(obs.shape[0], -1):
        groups: dict[bytes, list] = {}
        for k, value in enumerate(layer.tolist()):
            if value == 0 and math.copysign(1.0, value) > 0:
                continue
            key = struct.pack("<d", value)
            groups.setdefault(key, [value, []])[1].append(k)
        layers.append(list(groups.values()))
    return layers


def new_env(seed: int):
    env = gym.make("intersection-v0", config={"observation": CONFIGS["defaults"]})
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    observations = {name: observation_factory(base, cfg) for name, cfg in CONFIGS.items()}
    network = base.road.network
    header = {
        "generator": "tools/highway_env/record_occupancy_fixtures.py",
        "highway_env_version": highway_env.__version__,
        "numpy_version": np.__version__,
        "env": "intersection-v0",
        "seed": seed,
        "configs": {
            name: {**CONFIGS[name], "shape": list(o.space().shape)}
            for name, o in observations.items()
        },
        "lane_order": [
            [a, b, k]
            for a in network.graph
            for b in network.graph[a]
            for k in range(len(network.graph[a][b]))
        ],
        "steps": [],
    }
    return env, obs, observations, header


def scene(base, observations: dict, env_obs: np.ndarray | None) -> dict:
    grids = {}
    for name, o in observations.items():
        with warnings.catch_warnings():
            # as_image casts the NaN of empty cells to uint8 (0 here) with a warning.
            warnings.simplefilter("ignore", RuntimeWarning)
            grid = o.observe()
        if name == "defaults" and env_obs is not None:
            assert np.array_equal(grid, env_obs), "the env's own observation differs"
        grids[name] = sparse_grid(grid)
    vehicles = base.road.vehicles
    return {
        "vehicles": [vehicle_record(v) for v in vehicles],
        "observer": vehicles.index(base.observation_type.observer_vehicle),
        "grids": grids,
    }


def record_seed(seed: int) -> dict:
    env, obs, observations, out = new_env(seed)
    base = env.unwrapped
    env.action_space.seed(seed)
    done = False
    while True:
        out["steps"].append(scene(base, observations, obs))
        if done:
            break
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    return out


def probe_cell(o, x: float, y: float, heading: float, round_trip: bool, fused: bool):
    """The cell of an observer-relative (x, y) under `o`: highway-env's own `pos_to_index`
    after its normalisation round trip (`round_trip`, `fused`), or one of two wrong
    replicas: no round trip, or the rotation as c·x + s·y (`fused` False)."""
    ranges = o.features_range
    for key in ("x", "y"):
        if round_trip and key in ranges:
            v = x if key == "x" else y
            v = utils.lmap(utils.lmap(v, ranges[key], [-1, 1]), [-1, 1], ranges[key])
            x, y = (v, y) if key == "x" else (x, v)
    if fused or not o.align_to_vehicle_axes:
        return o.pos_to_index((x, y), relative=True)
    c, s = np.cos(heading), np.sin(heading)
    x, y = c * x + s * y, -s * x + c * y
    return tuple(
        int(np.floor((p - o.grid_size[k, 0]) / o.grid_step[k])) for k, p in enumerate((x, y))
    )


def record_probes(seed: int, count: int) -> dict:
    """Scenes of the reset of `seed` with the ego turned and every other vehicle moved onto
    a cell boundary (in the observer's axes for "aligned", world axes for "everything"),
    kept when some vehicle's cell is not the same under the wrong replicas of
    `probe_cell`: they pin the rounding of the rotation and of the x, y round trip."""
    env, _, observations, out = new_env(seed)
    base = env.unwrapped
    out["probes"] = True
    rng = random.Random(seed)
    ego = base.observation_type.observer_vehicle
    others = [v for v in base.road.vehicles if v is not ego]
    # normalize() fills the default ranges of configs without any.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for o in observations.values():
            o.observe()
    while len(out["steps"]) < count:
        ego.heading = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(ego.heading), math.sin(ego.heading)
        sensitive = False
        for v in others:
            name = rng.choice(["aligned", "everything"])
            o = observations[name]
            (x0, x1), (y0, y1) = o.grid_size
            (sx, sy), (nx, ny) = o.grid_step, o.grid.shape[1:]
            u = x0 + sx * rng.randint(1, nx - 1)
            w = y0 + sy * rng.randint(1, ny - 1)
            u, w = (u, rng.uniform(y0, y1)) if rng.random() < 0.5 else (rng.uniform(x0, x1), w)
            if o.align_to_vehicle_axes:
                u, w = c * u - s * w, s * u + c * w
            v.position = ego.position + np.array([u, w])
            x, y = v.position[0] - ego.position[0], v.position[1] - ego.position[1]
            real = probe_cell(o, x, y, ego.heading, True, True)
            sensitive |= real != probe_cell(o, x, y, ego.heading, False, True)
            sensitive |= real != probe_cell(o, x, y, ego.heading, True, False)
        if sensitive:
            out["steps"].append(scene(base, observations, None))
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=(
            "Record highway-env's OccupancyGrid observation on seeded intersection-v0 "
            "episodes (four observation configs, every step) as JSON fixtures."
        )
    )
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=list(range(8)),
        help="episode seeds (default 0 to 7)",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})"
    )
    parser.add_argument(
        "--probes",
        type=int,
        default=12,
        help="boundary probe scenes, from the reset of the first seed (default 12)",
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    files = [
        (f"occupancy_seed{seed}.json", lambda seed=seed: record_seed(seed)) for seed in args.seeds
    ]
    if args.probes:
        seed = args.seeds[0]
        files.append(
            (f"occupancy_probes_seed{seed}.json", lambda: record_probes(seed, args.probes))
        )
    for name, record in files:
        data = record()
        path = args.out / name
        path.write_text(json.dumps(data, separators=(",", ":")) + "\n")
        print(f"{path}: {len(data['steps'])} steps, {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
