"""Replay a recorded-episode file (`highway-env-golden-episode/1`) in the real highway-env 1.12.1
and compare it frame by frame, within the golden README's tolerances.

It checks what `cppo conformance` cannot: that an episode `cppo` exported (`cppo eval --export`,
`cppo render --export`) is highway-env's own episode. The env of the file's `env_class` is built
with the file's config and reset once (any seed: nothing after the reset depends on the
generator), then its road is replaced by the file's `initial_state`, vehicle by vehicle, and the
file's actions are stepped. Every vehicle takes **highway-env's class constants** (with the
intersection's IDM overrides); a recorded constant that differs from them is a mismatch, since
highway-env would not have driven that vehicle. Only what highway-env draws per vehicle
(`DELTA`, the MOBIL `timer`) and the dynamic state come from the file.

    python tools/highway_env/replay.py FILE.json [FILE.json ...]

prints one line per file and exits 1 when any file differs and is not chaotic. Used by
`crates/cppo-py/tests/test_highway_env_replay.py`.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from tolerances import (  # noqa: E402
    COMMAND_TOL_ABS,
    COMMAND_TOL_REL,
    HEADING_TOL_RAD,
    OBS_TOL_NORMALIZED,
    POSITION_TOL_M,
    REWARD_TOL,
    SENSITIVITY_PERTURBATION,
    SPEED_TOL_MPS,
)
from tolerances import close as _close  # noqa: E402

# Constants of a vehicle that highway-env draws per vehicle rather than per class.
PER_VEHICLE_CONSTANTS = {"DELTA"}


@dataclass
class ReplayReport:
    path: str
    steps: int = 0
    frames: int = 0
    max_position_error_m: float = 0.0
    mismatches: list[str] = field(default_factory=list)
    # highway-env's own divergence under a 1e-12 perturbation (only measured on a mismatch).
    sensitivity_m: float | None = None

    @property
    def identical(self) -> bool:
        return not self.mismatches

    @property
    def chaotic(self) -> bool:
        """highway-env itself diverges beyond the tolerance under a 1e-12 perturbation."""
        return self.sensitivity_m is not None and self.sensitivity_m > POSITION_TOL_M

    def line(self) -> str:
        verdict = "PASS" if self.identical else ("CHAOTIC" if self.chaotic else "FAIL")
        head = (
            f"{verdict} {self.path}: {self.steps} steps, {self.frames} frames, "
            f"max position error {self.max_position_error_m:.2e} m"
        )
        if self.mismatches:
            head += f"; first mismatch: {self.mismatches[0]}"
        if self.sensitivity_m is not None:
            head += "; highway-env's own divergence under a 1e-12 perturbation: "
            head += f"{self.sensitivity_m:.2e} m"
        return head


def _env_class(path: str):
    module, _, name = path.rpartition(".")
    return getattr(importlib.import_module(module), name)


def _highway_env_config(cls, recorded: dict) -> dict:
    """The recorded config, restricted to the keys the class knows (the recorded file may
    carry a few of its own, such as `lanes_per_direction` on the stock class)."""
    known = cls.default_config()
    return {k: v for k, v in recorded.items() if k in known}


def _lane(index) -> tuple:
    return (index[0], index[1], index[2])


def _make_vehicle(road, state: dict, mismatches: list[str]):
    from highway_env.road.regulation import RegulatedRoad
    from highway_env.vehicle.behavior import IDMVehicle
    from highway_env.vehicle.controller import MDPVehicle

    cls = {"IDMVehicle": IDMVehicle, "MDPVehicle": MDPVehicle}.get(state["class"])
    if cls is None:
        raise ValueError(f"vehicle {state['id']}: unknown class {state['class']!r}")
    vid = state["id"]
    for name, value in state["constants"].items():
        if name in PER_VEHICLE_CONSTANTS or value is None:  # None: the class has no such constant
            continue
        ours = getattr(cls, name, None)
        if ours is None or not np.allclose(np.asarray(value, float), np.asarray(ours, float)):
            mismatches.append(
                f"vehicle {vid}: constant {name} = {value}, highway-env's {cls.__name__} has {ours}"
            )
    route = None if state["route"] is None else [_lane(r) for r in state["route"]]
    kwargs = {}
    if cls is MDPVehicle:
        kwargs["target_speeds"] = np.array(state["target_speeds"], dtype=float)
    v = cls(
        road,
        np.array(state["position"], dtype=float),
        heading=state["heading"],
        speed=state["speed"],
        target_lane_index=_lane(state["target_lane_index"]),
        target_speed=state["target_speed"],
        route=route,
        **kwargs,
    )
    # Constructors treat 0.0 as missing (`target_speed or speed`, `timer or ...`), and
    # MDPVehicle re-quantises its target speed: assign every field afterwards.
    v.position = np.array(state["position"], dtype=float)
    v.heading = state["heading"]
    v.speed = state["speed"]
    v.lane_index = _lane(state["lane_index"])
    v.lane = road.network.get_lane(v.lane_index)
    v.target_lane_index = _lane(state["target_lane_index"])
    v.target_speed = state["target_speed"]
    v.route = route
    v.crashed = state["crashed"]
    v.hit = state["hit"]
    v.impact = None if state["impact"] is None else np.array(state["impact"], dtype=float)
    v.collidable = state["collidable"]
    v.solid = state["solid"]
    v.check_collisions = state["check_collisions"]
    v.action = dict(state["action"])
    if state["is_yielding"]:
        v.is_yielding = True
        v.yield_timer = state["yield_timer"]
        v.color = RegulatedRoad.YIELDING_COLOR
    if cls is IDMVehicle:
        v.DELTA = state["DELTA"] if "DELTA" in state else state["constants"]["DELTA"]
        v.timer = state["timer"]
        v.enable_lane_change = state["enable_lane_change"]
    else:
        v.speed_index = state["speed_index"]
    return v


@dataclass
class Trace:
    """What highway-env did from a file's initial state with the file's actions."""

    constant_mismatches: list[str] = field(default_factory=list)
    available: list[list[int]] = field(default_factory=list)
    action_names: list[str] = field(default_factory=list)
    frames: list[list[list[dict]]] = field(default_factory=list)  # per step, per frame
    results: list[tuple] = field(default_factory=list)  # (obs, reward, term, trunc, info)
    removed: list[list[int]] = field(default_factory=list)


def simulate(rec: dict, perturbation: float = 0.0) -> Trace:
    """Step highway-env from `rec`'s initial state with its actions. `perturbation` scales
    every initial position by (1 + perturbation): the sensitivity check of the golden README."""
    trace = Trace()
    cls = _env_class(rec["env_class"])
    env = cls(config=_highway_env_config(cls, rec["config"]))
    env.reset(seed=0)
    init = rec["initial_state"]
    road = env.road
    road.vehicles = []
    road.steps = init["road"]["steps"]
    env.time = init["env"]["time"]
    env.steps = init["env"]["steps"]
    by_id = {s["id"]: s for s in init["vehicles"]}
    ids = {}
    for vid in init["vehicle_order"]:
        v = _make_vehicle(road, by_id[vid], trace.constant_mismatches)
        v.position = v.position * (1.0 + perturbation)
        road.vehicles.append(v)
        ids[id(v)] = vid
    env.controlled_vehicles = [v for v in road.vehicles if ids[id(v)] == init["ego_id"]]
    if trace.constant_mismatches:
        return trace

    frames: list[list[dict]] = []
    original_step = road.step

    def recording_step(dt: float) -> None:
        original_step(dt)
        frames.append([_frame_vehicle(ids[id(v)], v) for v in road.vehicles])

    road.step = recording_step
    for step in rec["steps"]:
        trace.available.append(sorted(env.action_type.get_available_actions()))
        trace.action_names.append(env.action_type.actions[step["action"]])
        before = {ids[id(v)] for v in road.vehicles}
        frames = []
        trace.results.append(env.step(step["action"]))
        trace.frames.append(frames)
        trace.removed.append(sorted(before - {ids[id(v)] for v in road.vehicles}))
    env.close()
    return trace


def _frame_vehicle(vid: int, v) -> dict:
    return {
        "id": vid,
        "x": float(v.position[0]),
        "y": float(v.position[1]),
        "h": float(v.heading),
        "v": float(v.speed),
        "lane": list(v.lane_index),
        "crashed": bool(v.crashed),
        "yielding": bool(getattr(v, "is_yielding", False)),
        "ts": float(v.target_speed),
        "tl": list(v.target_lane_index),
        "steer": float(v.action["steering"]),
        "acc": float(v.action["acceleration"]),
    }


def max_divergence_m(a: Trace, b: Trace) -> float:
    """The largest distance between one vehicle's positions in two traces, over the frames
    where both have it."""
    worst = 0.0
    for frames_a, frames_b in zip(a.frames, b.frames):
        for fa, fb in zip(frames_a, frames_b):
            pos_b = {v["id"]: (v["x"], v["y"]) for v in fb}
            for v in fa:
                if v["id"] in pos_b:
                    x, y = pos_b[v["id"]]
                    worst = max(worst, math.hypot(v["x"] - x, v["y"] - y))
    return worst


def replay_file(path: str | Path, sensitivity: bool = True) -> ReplayReport:
    """Replay one file in highway-env; the report lists every mismatch. With `sensitivity`,
    a file that does not match is replayed once more with its initial positions perturbed by
    a relative 1e-12: when highway-env's own two runs then differ by more than the position
    tolerance, the episode is chaotic (a vehicle near a stop, as the golden README
    describes), and the report says so."""
    rec = json.loads(Path(path).read_text())
    report = ReplayReport(path=str(path))
    trace = simulate(rec)
    report.mismatches.extend(trace.constant_mismatches)
    if report.mismatches:
        return report
    for k, step in enumerate(rec["steps"]):
        _compare_step(report, k, step, trace)
    if report.mismatches and sensitivity:
        report.sensitivity_m = max_divergence_m(trace, simulate(rec, SENSITIVITY_PERTURBATION))
    return report


def _compare_step(report: ReplayReport, k: int, step: dict, trace: Trace) -> None:
    if trace.available[k] != sorted(step["available_actions"]):
        report.mismatches.append(
            f"step {k}: available actions {trace.available[k]}, recorded "
            f"{step['available_actions']}"
        )
    name = trace.action_names[k]
    if step.get("action_name") not in (None, name):
        report.mismatches.append(
            f"step {k}: action {step['action']} is {name}, recorded {step['action_name']}"
        )
    obs, reward, terminated, truncated, info = trace.results[k]
    report.steps += 1
    _compare_frames(report, k, trace.frames[k], step["frames"])
    if not _close(float(reward), step["reward"], REWARD_TOL):
        report.mismatches.append(f"step {k}: reward {reward}, recorded {step['reward']}")
    if (bool(terminated), bool(truncated)) != (step["terminated"], step["truncated"]):
        report.mismatches.append(
            f"step {k}: terminated/truncated {terminated}/{truncated}, recorded "
            f"{step['terminated']}/{step['truncated']}"
        )
    if bool(info["crashed"]) != step["info"]["crashed"]:
        report.mismatches.append(f"step {k}: info.crashed {info['crashed']}")
    if not _close(float(info["speed"]), step["info"]["speed"], SPEED_TOL_MPS):
        report.mismatches.append(f"step {k}: info.speed {info['speed']}")
    for term, value in step["info"]["rewards"].items():
        if not _close(float(info["rewards"][term]), value, REWARD_TOL):
            report.mismatches.append(f"step {k}: info.rewards.{term} {info['rewards'][term]}")
    want_obs = np.array(step["obs"], dtype=float)
    got_obs = np.asarray(obs, dtype=float)
    if got_obs.shape != want_obs.shape or np.max(np.abs(got_obs - want_obs)) > OBS_TOL_NORMALIZED:
        report.mismatches.append(f"step {k}: observation differs")
    if trace.removed[k] != sorted(step["removed_after_step"]):
        report.mismatches.append(
            f"step {k}: removed {trace.removed[k]}, recorded {step['removed_after_step']}"
        )


def _compare_frames(report: ReplayReport, k: int, got: list, want: list) -> None:
    if len(got) != len(want):
        report.mismatches.append(f"step {k}: {len(got)} frames, recorded {len(want)}")
        return
    for f, (g_frame, w_frame) in enumerate(zip(got, want)):
        report.frames += 1
        where = f"step {k} frame {f + 1}"
        g_ids = [v["id"] for v in g_frame]
        w_ids = [v["id"] for v in w_frame["vehicles"]]
        if g_ids != w_ids:
            report.mismatches.append(f"{where}: vehicles {g_ids}, recorded {w_ids}")
            continue
        for g, w in zip(g_frame, w_frame["vehicles"]):
            who = f"{where} vehicle {g['id']}"
            err = math.hypot(g["x"] - w["x"], g["y"] - w["y"])
            report.max_position_error_m = max(report.max_position_error_m, err)
            checks = [
                ("x", POSITION_TOL_M, 0.0),
                ("y", POSITION_TOL_M, 0.0),
                ("h", HEADING_TOL_RAD, 0.0),
                ("v", SPEED_TOL_MPS, 0.0),
                ("ts", SPEED_TOL_MPS, 0.0),
                ("steer", COMMAND_TOL_ABS, COMMAND_TOL_REL),
                ("acc", COMMAND_TOL_ABS, COMMAND_TOL_REL),
            ]
            for key, abs_tol, rel_tol in checks:
                if not _close(g[key], w[key], abs_tol, rel_tol):
                    report.mismatches.append(f"{who}: {key} {g[key]!r}, recorded {w[key]!r}")
            for key in ("lane", "tl", "crashed", "yielding"):
                if g[key] != w[key]:
                    report.mismatches.append(f"{who}: {key} {g[key]!r}, recorded {w[key]!r}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", help="recorded-episode JSON files")
    args = parser.parse_args(argv)
    reports = [replay_file(p) for p in args.files]
    for r in reports:
        print(r.line())
    same = sum(r.identical for r in reports)
    chaotic = sum(r.chaotic for r in reports)
    print(
        f"{same} of {len(reports)} episodes identical to highway-env 1.12.1's, {chaotic} chaotic "
        f"(highway-env itself diverges under a 1e-12 perturbation), "
        f"{len(reports) - same - chaotic} different"
    )
    return 0 if same + chaotic == len(reports) else 1


if __name__ == "__main__":
    sys.exit(main())
