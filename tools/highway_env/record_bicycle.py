"""Record highway-env 1.12.1's dynamical bicycle (`BicycleVehicle`, intersection-v1's ego)
under random continuous control, frame by frame, as golden fixtures for
`crates/cppo-sim/tests/golden_dynamics.rs`.

Each episode: `gym.make("intersection-v1")` reset from a seed with no traffic (no initial
vehicles, no spawns, the challenger taken off the road), so the ego starts where
intersection-v1 puts it; then for `--seconds` simulated
seconds one random float32 action in [-1, 1]² per decision (1 Hz, uniform from
`numpy.random.default_rng(seed)`; every `--hold-every`-th episode holds a gentle one, so that
some trajectories follow the road instead of leaving it). Each decision is played as the env
plays it (`ContinuousAction.act`, then 15 frames of `road.act()` / `road.step(1/15)`, the
steps counted as the env counts them), without the env's termination: the vehicle drives on
after it leaves the road or reaches an exit. After every frame the script records the ego's
state.

Output `crates/cppo-sim/tests/golden/unit/bicycle.json`:

* `constants`: the class constants (`MASS`, `LENGTH_A`, `LENGTH_B`, `INERTIA_Z`,
  `FRICTION_FRONT`, `FRICTION_REAR`, `MAX_ANGULAR_SPEED`) and the action ranges;
* `episodes[]`: `seed`, `initial` (the ego's state), `decisions[]` with the float32 `action`
  (as doubles, exact), the mapped `command` (`acceleration`, `steering`: what `act` stored)
  and `frames[]`, each `[x, y, heading, speed, lateral_speed, yaw_rate, crashed]` plus the
  closest `lane` index;
* `state_fields` names those columns.

Floats are written with `repr` (they round-trip bit for bit).

    python tools/highway_env/record_bicycle.py [--episodes 6] [--seconds 40] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

REPO = Path(__file__).resolve().parents[2]
OUT = REPO / "crates" / "cppo-sim" / "tests" / "golden" / "unit" / "bicycle.json"
STATE_FIELDS = ["x", "y", "heading", "speed", "lateral_speed", "yaw_rate", "crashed"]


def state_of(v) -> list:
    return [
        float(v.position[0]),
        float(v.position[1]),
        float(v.heading),
        float(v.speed),
        float(v.lateral_speed),
        float(v.yaw_rate),
        bool(v.crashed),
    ]


def lane_of(v) -> list:
    a, b, i = v.lane_index
    return [a, b, int(i)]


def record_episode(seed: int, seconds: int, gentle: bool) -> dict:
    import highway_env  # noqa: F401

    env = gym.make(
        "intersection-v1",
        config={"initial_vehicle_count": 0, "spawn_probability": 0.0, "duration": seconds},
        disable_env_checker=True,
    ).unwrapped
    env.reset(seed=seed)
    ego = env.vehicle
    assert type(ego).__name__ == "BicycleVehicle"
    # The challenger spawns whatever the counts say: take it off the road.
    env.road.vehicles = [ego]
    initial = {"state": state_of(ego), "lane": lane_of(ego)}
    rng = np.random.default_rng(seed)
    frames_per_decision = env.config["simulation_frequency"] // env.config["policy_frequency"]
    dt = 1 / env.config["simulation_frequency"]
    decisions = []
    for _ in range(seconds * env.config["policy_frequency"]):
        scale = 0.15 if gentle else 1.0
        action = (rng.uniform(-1, 1, size=2) * scale).astype(np.float32)
        env.action_type.act(action)
        command = {k: float(v) for k, v in ego.action.items()}
        frames = []
        for _ in range(frames_per_decision):
            env.road.act()
            env.road.step(dt)
            env.steps += 1
            frames.append({"state": state_of(ego), "lane": lane_of(ego)})
        decisions.append(
            {"action": [float(x) for x in action], "command": command, "frames": frames}
        )
    env.close()
    return {"seed": seed, "gentle": gentle, "initial": initial, "decisions": decisions}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--seconds", type=int, default=40)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--hold-every", type=int, default=2, help="every k-th episode gentle")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    import highway_env
    from highway_env.envs.common.action import ContinuousAction
    from highway_env.vehicle.dynamics import BicycleVehicle as B

    config = gym.make("intersection-v1", disable_env_checker=True).unwrapped.config["action"]
    golden = {
        "generator": "tools/highway_env/record_bicycle.py",
        "highway_env_version": highway_env.__version__,
        "numpy_version": np.__version__,
        "constants": {
            "MASS": B.MASS,
            "LENGTH_A": B.LENGTH_A,
            "LENGTH_B": B.LENGTH_B,
            "INERTIA_Z": B.INERTIA_Z,
            "FRICTION_FRONT": B.FRICTION_FRONT,
            "FRICTION_REAR": B.FRICTION_REAR,
            "MAX_ANGULAR_SPEED": B.MAX_ANGULAR_SPEED,
            "acceleration_range": list(ContinuousAction.ACCELERATION_RANGE),
            "steering_range": [float(x) for x in config["steering_range"]],
            "simulation_frequency": 15,
        },
        "state_fields": STATE_FIELDS,
        "episodes": [
            record_episode(seed, args.seconds, gentle=(k % args.hold_every == args.hold_every - 1))
            for k, seed in enumerate(range(args.first_seed, args.first_seed + args.episodes))
        ],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(golden, separators=(",", ":")) + "\n")
    frames = sum(len(d["frames"]) for e in golden["episodes"] for d in e["decisions"])
    print(f"{args.out}: {len(golden['episodes'])} episodes, {frames} frames", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
