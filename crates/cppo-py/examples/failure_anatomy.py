"""Why episodes fail: classify the episodes exported by `cppo eval --export`.

Every non-success is put into one class:

- collision with a wreck: the ego's collision partner had crashed before the ego hit it;
- collision with a moving vehicle: the partner crashed in the same frame as the ego;
- time-out, a wreck blocks the ego's route;
- time-out, wreck in the box, route blocked by a car jammed behind it (a stationary,
  uncrashed vehicle blocks the route);
- time-out, wreck in the box, route free;
- time-out, wreck outside the box only;
- time-out, no wreck;
- off-road;
- collision, partner unknown (no other crashed vehicle in the ego's crash frame).

Each episode is also tested for a surrounding-vehicle crash (SV-SV: a surrounding vehicle
crashed in a frame other than the ego's crash frame), whether that came before the ego left
the box, and whether an SV-SV wreck blocked the ego's route before the ego left the box.

Heuristics:

- Routes. The ego's possible routes are its box lanes to the goal exit (both straight lanes
  when going straight, the one turning lane otherwise), each followed by the exit road. Their
  shape comes from the ego's positions in an N_sv = 0 export (no traffic to avoid), which
  gives the reference path of every box lane and exit lane.
- Route blocked. A vehicle blocks the route when its 5 m x 2 m body, at the last frame in
  which it appears, comes within the ego's half-width plus a margin of every one of these
  paths.
- Partner is a wreck. The ego's collision partner is the nearest crashed vehicle in the frame
  of the ego's crash; it is a wreck when it crashed in an earlier frame.
- Strict bound ("impossible"). An SV-SV wreck on every route crashed before an ego at top
  speed from t = 0 could have passed it: straight-line distance from the ego's start to the
  first blocking point, plus one body length, at top speed.

Limits: the reference paths are those of one driver without traffic, so an ego that swerves
is not covered; the straight-line distance makes the strict bound optimistic for the ego;
traffic reacts to the ego, so the blocked episodes of one driver are not exactly another's;
the nearest crashed vehicle is not always the one the ego hit.

Usage (any policy; the N_sv = 0 export is the reference of the ego's box-lane paths):

    cppo eval --policy rule --config configs/highway_env.toml --vehicles 0 \\
        --episodes 200 --seed 0 --export exp/rule_0
    cppo eval --policy P --config configs/highway_env.toml --vehicles 4 \\
        --episodes 200 --seed 0 --export exp/p_4
    python crates/cppo-py/examples/failure_anatomy.py --reference exp/rule_0 exp/p_4
"""

from __future__ import annotations

import argparse
import collections
import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

EGO_ID = 0
EGO_TOP_SPEED_MPS = 9.0  # the ego's highest target speed
EGO_HALF_WIDTH_M = 1.0
CLEARANCE_MARGIN_M = 0.3  # extra clearance beyond the ego's half-width
VEHICLE_LENGTH_M = 5.0
VEHICLE_WIDTH_M = 2.0
STALLED_SPEED_MPS = 0.3  # an uncrashed vehicle slower than this counts as stationary
GOAL_ARM = {"west": 1, "north": 2, "east": 3}  # exit name -> arm index of its lanes

Lane = tuple  # (from node, to node, lane index), as in the export


def frames(episode: dict) -> Iterator[dict]:
    """Every simulation frame of an episode, in order."""
    for step in episode["steps"]:
        yield from step["frames"]


def vehicle(frame: dict, vid: int) -> dict | None:
    """The vehicle with id `vid` in a frame, or None."""
    return next((v for v in frame["vehicles"] if v["id"] == vid), None)


def in_box(lane: list) -> bool:
    """True for a lane inside the intersection box (from an entry to an exit node)."""
    return lane[0].startswith("ir") and lane[1].startswith("il")


def build_reference(refdir: Path) -> dict[Lane, np.ndarray]:
    """Ego positions per lane over every episode of an export, as (n, 2) arrays (m)."""
    points = collections.defaultdict(list)
    for path in refdir.glob("nsv*.json"):
        for frame in frames(json.loads(path.read_text())):
            ego = vehicle(frame, EGO_ID)
            if ego is not None:
                points[tuple(ego["lane"])].append((ego["x"], ego["y"]))
    return {lane: np.array(p) for lane, p in points.items()}


def body_distance(px: np.ndarray, py: np.ndarray, v: dict) -> np.ndarray:
    """Distance (m) of points to the body rectangle of vehicle `v` (0 inside)."""
    c, s = math.cos(v["h"]), math.sin(v["h"])
    dx, dy = px - v["x"], py - v["y"]
    along = dx * c + dy * s
    across = -dx * s + dy * c
    ex = np.maximum(np.abs(along) - VEHICLE_LENGTH_M / 2, 0)
    ey = np.maximum(np.abs(across) - VEHICLE_WIDTH_M / 2, 0)
    return np.hypot(ex, ey)


def route_paths(episode: dict, ref: dict[Lane, np.ndarray]) -> list[np.ndarray]:
    """The ego's alternative routes to its goal exit: each a box lane then the exit lanes."""
    arm = GOAL_ARM[episode["meta"]["task"]["goal"]["exit"]]
    box_lanes = [("ir0", f"il{arm}", 0)]
    if arm == 2:  # straight on: both lanes
        box_lanes.append(("ir0", f"il{arm}", 1))
    exit_points = [p for lane, p in ref.items() if lane[0] == f"il{arm}"]
    return [np.concatenate([ref[lane], *exit_points]) for lane in box_lanes]


def blocking_points(v: dict, path: np.ndarray) -> np.ndarray:
    """The points of `path` that the body of `v` leaves too little room to pass."""
    dist = body_distance(path[:, 0], path[:, 1], v)
    return path[dist < EGO_HALF_WIDTH_M + CLEARANCE_MARGIN_M]


def blocks_route(v: dict, paths: list[np.ndarray]) -> bool:
    """True if the body of `v` blocks every alternative route."""
    return all(len(blocking_points(v, p)) for p in paths)


def earliest_pass_s(v: dict, paths: list[np.ndarray], ego_start: list) -> float:
    """Lower bound on when the ego could have got past `v` on its best route, at top speed
    from its start (straight-line distance plus one body length)."""
    best = math.inf
    for path in paths:
        q = blocking_points(v, path)
        dmin = np.hypot(q[:, 0] - ego_start[0], q[:, 1] - ego_start[1]).min()
        best = min(best, (dmin + VEHICLE_LENGTH_M) / EGO_TOP_SPEED_MPS)
    return best


def last_state(fl: list[dict], vid: int) -> dict:
    """The state of vehicle `vid` in the last frame it appears in."""
    return next(v for fr in reversed(fl) if (v := vehicle(fr, vid)) is not None)


def classify_collision(fl: list[dict], first_crash: dict[int, int]) -> str:
    """Wreck or moving vehicle: the nearest crashed vehicle in the ego's crash frame."""
    frame_i = first_crash[EGO_ID]
    ego = vehicle(fl[frame_i], EGO_ID)
    others = [v for v in fl[frame_i]["vehicles"] if v["id"] != EGO_ID and v["crashed"]]
    if not others:
        return "collision: partner unknown"
    partner = min(others, key=lambda v: math.hypot(v["x"] - ego["x"], v["y"] - ego["y"]))
    if first_crash[partner["id"]] < frame_i:
        return "collision with a wreck"
    return "collision with a moving vehicle"


def classify_timeout(last: dict, paths: list[np.ndarray]) -> str:
    """What the ego is stuck behind, from the last frame."""
    others = [v for v in last["vehicles"] if v["id"] != EGO_ID]
    wrecks = [v for v in others if v["crashed"]]
    stalled = [v for v in others if not v["crashed"] and abs(v["v"]) < STALLED_SPEED_MPS]
    if any(blocks_route(v, paths) for v in wrecks):
        return "time-out: a wreck blocks the ego route"
    if any(in_box(v["lane"]) for v in wrecks):
        if any(blocks_route(v, paths) for v in stalled):
            return "time-out: wreck in box, route blocked by a car jammed behind it"
        return "time-out: wreck in box, route free"
    if wrecks:
        return "time-out: wreck outside box only"
    return "time-out: no wreck"


def analyse(episode: dict, ref: dict[Lane, np.ndarray]) -> dict:
    """Outcome, failure class and SV-SV crash facts of one exported episode."""
    fps = episode["config"]["simulation_frequency"]
    fl = list(frames(episode))
    outcome = episode["meta"]["task"]["outcome"]
    ego_start = vehicle(episode["initial_state"], EGO_ID)["position"]

    first_crash: dict[int, int] = {}  # vehicle id -> frame of its first crash
    ego_cross = None  # first frame with the ego on an exit road
    for i, frame in enumerate(fl):
        for v in frame["vehicles"]:
            if v["crashed"] and v["id"] not in first_crash:
                first_crash[v["id"]] = i
            if v["id"] == EGO_ID and ego_cross is None and v["lane"][0].startswith("il"):
                ego_cross = i
    ego_crash = first_crash.get(EGO_ID)

    svsv = [f for k, f in first_crash.items() if k != EGO_ID and f != ego_crash]
    first_svsv = min(svsv, default=None)
    paths = route_paths(episode, ref)

    impossible = blocked = False
    for vid, f in first_crash.items():
        if vid == EGO_ID or (ego_crash is not None and f >= ego_crash):
            continue
        wreck = last_state(fl, vid)
        if not blocks_route(wreck, paths):
            continue
        if f / fps < earliest_pass_s(wreck, paths, ego_start):
            impossible = True
        if ego_cross is None or f < ego_cross:
            blocked = True

    svsv_before_cross = first_svsv is not None and (ego_cross is None or first_svsv < ego_cross)
    cls = None
    if outcome == "collision":
        cls = classify_collision(fl, first_crash)
    elif outcome == "timeout":
        cls = classify_timeout(fl[-1], paths)
    elif outcome == "offroad":
        cls = "off-road"
    return {
        "outcome": outcome,
        "cls": cls,
        "svsv": first_svsv is not None,
        "svsv_before_cross": svsv_before_cross,
        "impossible": impossible,
        "blocked": blocked,
    }


def pct(k: int, n: int) -> float:
    """`k` of `n` in percent."""
    return 100 * k / max(1, n)


def report(name: str, res: list[dict]) -> None:
    """Print the class counts and the SV-SV crash figures of one export."""
    n = len(res)

    def successes(rs: list[dict]) -> int:
        return sum(r["outcome"] == "success" for r in rs)

    print("##", name, n, f"episodes; success {pct(successes(res), n):.1f} %")
    counts = collections.Counter(r["cls"] for r in res if r["cls"])
    for cls, k in sorted(counts.items(), key=lambda t: -t[1]):
        print(f"  {cls:<62} {k:3d}  ({pct(k, n):.1f} %)")
    sv = [r for r in res if r["svsv"]]
    svb = [r for r in res if r["svsv_before_cross"]]
    print(
        f"  SV-SV crash in episode: {len(sv)} ({pct(len(sv), n):.1f} %); "
        f"before ego crossed the box: {len(svb)} ({pct(len(svb), n):.1f} %), "
        f"of which ego success {successes(svb)} ({pct(successes(svb), len(svb)):.1f} % of them)"
    )
    imp = [r for r in res if r["impossible"]]
    print(
        "  impossible (SV-SV wreck blocks every route alternative before the ego could have "
        f"passed at {EGO_TOP_SPEED_MPS:g} m/s): {len(imp)} ({pct(len(imp), n):.1f} %); "
        f"of them ego success {successes(imp)}"
    )
    print(
        f"  non-successes in impossible episodes: {len(imp) - successes(imp)}; "
        "non-successes outside them: "
        f"{sum(r['outcome'] != 'success' and not r['impossible'] for r in res)}"
    )
    bl = [r for r in res if r["blocked"]]
    print(
        "  route blocked (SV-SV wreck on every route alternative, crashed before the ego "
        f"crossed, any time): {len(bl)} ({pct(len(bl), n):.1f} %); "
        f"of them ego success {successes(bl)}"
    )
    print("    their failures:", dict(collections.Counter(r["cls"] for r in bl if r["cls"])))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--reference", type=Path, required=True, help="an N_sv = 0 export (`cppo eval --export`)"
    )
    parser.add_argument("exports", type=Path, nargs="+", help="export folders to classify")
    parser.add_argument(
        "--per-episode",
        action="store_true",
        help="also write each folder's per-episode classes to FOLDER.anatomy.json",
    )
    args = parser.parse_args()

    ref = build_reference(args.reference)
    for folder in args.exports:
        files = sorted(folder.glob("nsv*.json"))
        res = [analyse(json.loads(f.read_text()), ref) for f in files]
        report(str(folder), res)
        if args.per_episode:
            rows = [{"file": f.name, **r} for f, r in zip(files, res)]
            out = folder.parent / f"{folder.name}.anatomy.json"
            out.write_text(json.dumps(rows, indent=0))


if __name__ == "__main__":
    main()
