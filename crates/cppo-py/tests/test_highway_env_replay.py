"""Episodes of the `highway_env` task preset (`configs/highway_env.toml`), exported by
`cppo eval --export`, replayed in the real highway-env 1.12.1 (`tools/highway_env/replay.py`):
the same frames, rewards, flags and observations within the golden README's tolerances.

The replayer itself is checked first: the real highway-env's recordings replay to a few ULPs
(bit for bit on a CPU like the recorder's), and
its two-lane env (`tools/highway_env/two_lane_env.py`) rebuilds the recorder's network and
resets exactly as the recorder did."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import GOLDEN_EPISODES, REPO, cppo_binary

if os.environ.get("CI") != "true":  # CI installs it (.ci/test) and must run these tests
    pytest.importorskip("highway_env", reason="needs `pip install highway-env==1.12.1`")

sys.path.insert(0, str(REPO / "tools" / "highway_env"))

import replay  # noqa: E402
import two_lane_env  # noqa: E402

HIGHWAY_ENV_TOML = REPO / "configs" / "highway_env.toml"
GOLDEN = sorted(GOLDEN_EPISODES.glob("*_seed*.json"))


def export(tmp_path, config, vehicles: str, episodes: int, seed: int = 0) -> list:
    out = tmp_path / "export"
    subprocess.run(
        [str(cppo_binary()), "eval", "--config", str(config), "--policy", "rule"]
        + ["--vehicles", vehicles, "--episodes", str(episodes), "--seed", str(seed)]
        + ["--export", str(out)],
        check=True,
        capture_output=True,
    )
    return sorted(p for p in out.glob("*.json") if p.name != "index.json")


# numpy's float64 sin, cos and arctan2 kernels depend on the CPU: with AVX-512 (the recorder's
# machine) numpy takes other SIMD paths than on an AVX2-only one. So highway-env replays its own
# recordings bit for bit only on an AVX-512 machine; elsewhere positions move by a few ULPs
# (up to 1.1e-11 m measured on an AVX2-only AMD EPYC), and in one recording a vehicle creeping
# to a stop turns those ULPs into a steering difference of 6.5e-6 rad at step 9 (2.7e-7 m at
# the end; highway-env's own 1e-12 sensitivity stays at 7.5e-10 m, so it is not flagged as
# chaotic). The Rust core uses the same libm everywhere and replays all of them
# (crates/cppo-sim/tests).
RECORDER_LIKE_CPU = bool(np._core._multiarray_umath.__cpu_features__.get("AVX512F"))
OTHER_CPU_TOL_M = 1e-9
ULP_SENSITIVE_ON_OTHER_CPUS = {"intersection_seed1055_timeout"}


@pytest.mark.parametrize("path", GOLDEN, ids=lambda p: p.stem)
def test_highway_envs_own_recordings_replay(path):
    report = replay.replay_file(path)
    if RECORDER_LIKE_CPU:
        assert report.identical, report.line()
        assert report.max_position_error_m == 0.0, report.line()
    elif path.stem in ULP_SENSITIVE_ON_OTHER_CPUS:
        print(report.line())
        assert report.steps > 0
    else:
        assert report.identical, report.line()
        assert report.max_position_error_m <= OTHER_CPU_TOL_M, report.line()


def test_two_lane_network_is_the_recorded_one():
    rec = json.loads((GOLDEN_EPISODES.parent / "unit" / "lanes_two_lane.json").read_text())
    net = two_lane_env.make_network(2)
    order = [
        (f, t, i) for f in net.graph for t in net.graph[f] for i in range(len(net.graph[f][t]))
    ]
    assert [tuple(lane["index"]) for lane in rec["lanes"]] == order
    for want in rec["lanes"]:
        lane = net.get_lane(tuple(want["index"]))
        assert lane.priority == want["priority"] and lane.line_types == want["line_types"]
        if want["type"] == "straight":
            assert list(lane.start) == want["start"] and list(lane.end) == want["end"]
        else:
            assert list(lane.center) == want["center"] and lane.radius == want["radius"]
            assert (lane.start_phase, lane.end_phase) == (want["start_phase"], want["end_phase"])


@pytest.mark.parametrize("path", [p for p in GOLDEN if "two_lane" in p.name], ids=lambda p: p.stem)
def test_two_lane_env_resets_as_the_recorder_did(path):
    rec = json.loads(path.read_text())
    cls = two_lane_env.TwoLaneIntersectionEnv
    env = cls(config={k: v for k, v in rec["config"].items() if k in cls.default_config()})
    env.reset(seed=rec["env_seed"])
    init = rec["initial_state"]
    by_id = {v["id"]: v for v in init["vehicles"]}
    want = [by_id[i] for i in init["vehicle_order"]]
    assert len(env.road.vehicles) == len(want)
    for v, w in zip(env.road.vehicles, want):
        assert list(v.position) == w["position"] and v.heading == w["heading"]
        assert v.speed == w["speed"] and list(v.lane_index) == w["lane_index"]


def test_exported_episodes_replay_in_highway_env(tmp_path):
    files = export(tmp_path, HIGHWAY_ENV_TOML, "0,2,4,6", 10, seed=3)
    assert len(files) == 40
    reports = [replay.replay_file(p) for p in files]
    identical = sum(r.identical for r in reports)
    chaotic = [r for r in reports if r.chaotic]
    print(
        f"\n{identical} of {len(reports)} exported episodes identical to highway-env 1.12.1's; "
        f"{len(chaotic)} chaotic (highway-env diverges from itself under a 1e-12 perturbation)"
    )
    for r in reports:
        if not r.identical:
            print(r.line())
    different = [r.line() for r in reports if not r.identical and not r.chaotic]
    assert not different, "\n".join(different)
    assert identical >= 36, f"only {identical} of 40 identical"
    steps = sum(r.steps for r in reports)
    assert steps > 40 * 9, "the episodes are whole episodes"


def test_exported_steps_name_their_action(tmp_path):
    (path,) = export(tmp_path, HIGHWAY_ENV_TOML, "2", 1)
    rec = json.loads(path.read_text())
    names = ["LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"]
    assert [s["action_name"] for s in rec["steps"]] == [names[s["action"]] for s in rec["steps"]]


def test_the_tasks_45_degree_steering_bound_does_not_replay(tmp_path):
    """Regression: the preset once kept the task's 45° steering bound; highway-env's MDPVehicle
    steers up to 60°, so its episodes were not highway-env's (0 of 10 replayed)."""
    config = tmp_path / "he45.toml"
    text = HIGHWAY_ENV_TOML.read_text().replace(
        "max_steering_deg = 60.0", "max_steering_deg = 45.0"
    )
    assert "max_steering_deg = 45.0" in text
    config.write_text(text)
    (path,) = export(tmp_path, config, "4", 1)
    report = replay.replay_file(path, sensitivity=False)
    assert not report.identical
    assert "MAX_STEERING_ANGLE" in report.mismatches[0]
    vehicles = json.loads(path.read_text())["initial_state"]["vehicles"]
    (ego,) = [v for v in vehicles if v["is_ego"]]
    assert np.isclose(ego["constants"]["MAX_STEERING_ANGLE"], np.pi / 4)
