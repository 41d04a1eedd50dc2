"""``python -m cppo.bench``: throughput from Python beside the Rust figures of ``cppo bench``,
measured in one run (one JSON object per line).

Rows: a single task environment stepped from Python (``cppo.IntersectionEnv.step``, and
through ``gymnasium.make``'s wrappers) against the same loop in Rust, at N_sv 0, 4 and 8;
``VectorEnv`` with 16 environments on 1 and 2 threads against the Rust batch; highway-env's
intersection-v0 scenario from Python against highway-env itself when it is installed, and
``cppo/intersection-v0`` per observation and action type beside highway-env with the same
config (a fixed cycle of actions of the type's space), its ``gym.make_vec`` of 16 on 1 and
2 threads, and each other intersection id (``intersection-v1``, ``-v2``,
``intersection-multi-agent-v0/-v1/-v2``) at its defaults beside highway-env's. Every loop
plays the action cycle ``t mod n_actions`` and resets with consecutive seeds, as ``cppo bench``
does. Each figure of ours is the best of five runs; machines are shared and noisy: compare
ratios within one run.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from importlib import metadata
from typing import Any

import gymnasium as gym
import numpy as np

from cppo import _core
from cppo.envs import IntersectionEnv, IntersectionStockEnv
from cppo.vector import VectorEnv


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _row(**fields: Any) -> dict[str, Any]:
    fields["peak_rss_mb"] = round(_peak_rss_mb(), 1)
    return fields


REPEATS = 5


def best_of(measure: Any, *args: Any) -> float:
    """The best of ``REPEATS`` runs of ``measure(*args)`` (the least disturbed by other
    work)."""
    return max(measure(*args) for _ in range(REPEATS))


def single_env_rate(
    env: Any, steps: int, n_actions: int, options: dict[str, Any] | None = None
) -> float:
    """Steps per second of a Gymnasium env under the action cycle (reset options fix N_sv as
    ``cppo bench`` does, so both play the same episodes)."""
    seed = 0
    env.reset(seed=seed, options=options)
    start = time.perf_counter()
    for t in range(steps):
        _, _, terminated, truncated, _ = env.step(t % n_actions)
        if terminated or truncated:
            seed += 1
            env.reset(seed=seed, options=options)
    return steps / (time.perf_counter() - start)


def vector_rate(num_envs: int, n_sv: int, decisions: int, threads: int) -> float:
    vec = VectorEnv(num_envs=num_envs, num_threads=threads)
    vec.reset(seed=1, options={"vehicles": n_sv})
    actions = np.zeros(num_envs, dtype=np.int64)
    steps = max(1, decisions // num_envs)
    start = time.perf_counter()
    for t in range(steps):
        actions.fill(t % 5)
        vec.step(actions)
    return steps * num_envs / (time.perf_counter() - start)


HIGHWAY_ENV_VERSION = "1.12.1"  # the version our simulator reproduces
HIGHWAY_ENV_HINT = f"pip install highway-env=={HIGHWAY_ENV_VERSION}"


def highway_env_problem(version=metadata.version) -> str | None:
    """Why the highway-env row cannot run (None when it can): the comparison is with the one
    version our simulator reproduces."""
    try:
        installed = version("highway-env")
    except metadata.PackageNotFoundError:
        return f"highway-env is not installed ({HIGHWAY_ENV_HINT})"
    if installed != HIGHWAY_ENV_VERSION:
        return (
            f"highway-env {installed} is installed, the row needs {HIGHWAY_ENV_VERSION} "
            f"({HIGHWAY_ENV_HINT})"
        )
    try:
        import highway_env  # noqa: F401
    except Exception as error:  # a broken install fails in many ways; say which
        return f"highway-env does not import ({type(error).__name__}: {error}; {HIGHWAY_ENV_HINT})"
    return None


def highway_env_rate(steps: int) -> float:
    """Agent steps per second of the real highway-env intersection-v0 (check
    :func:`highway_env_problem` first)."""
    import highway_env  # noqa: F401

    env = gym.make("intersection-v0")
    return single_env_rate(env.unwrapped, steps, env.action_space.n)


#: The drop-in's observation and action types, each measured against highway-env itself.
DROP_IN_CONFIGS: dict[str, dict[str, Any] | None] = {
    "Kinematics": None,
    "OccupancyGrid": {"observation": {"type": "OccupancyGrid"}},
    "TimeToCollision": {"observation": {"type": "TimeToCollision"}},
    "LidarObservation": {"observation": {"type": "LidarObservation"}},
    "ContinuousAction": {"action": {"type": "ContinuousAction"}},
}


#: The other intersection ids, each at its defaults against highway-env's (the multi-agent
#: ones unwrapped: ``MultiAgentWrapper`` only re-reads the info).
FAMILY_IDS = (
    "intersection-v1",
    "intersection-v2",
    "intersection-multi-agent-v0",
    "intersection-multi-agent-v1",
    "intersection-multi-agent-v2",
)


def _action_cycle(space: gym.Space) -> list:
    """A fixed cycle of actions of ``space`` (a Tuple: every agent the same cycle, shifted)."""
    if isinstance(space, gym.spaces.Tuple):
        agents = [_action_cycle(s) for s in space.spaces]
        n = len(agents[0])
        return [tuple(c[(t + k) % n] for k, c in enumerate(agents)) for t in range(n)]
    if isinstance(space, gym.spaces.Box):
        return [np.full(space.shape, v, dtype=space.dtype) for v in (0.5, -0.2, 0.0, 0.3)]
    return list(range(space.n))


def dropin_rate(env: Any, steps: int) -> float:
    """Steps per second of an intersection env (ours or highway-env's) under a fixed cycle
    of actions of its action space, reset with seeds 0, 1, ... as episodes end."""
    env.reset(seed=0)  # highway-env's multi-agent spaces exist after a reset
    cycle = _action_cycle(env.action_space)
    seed = 0
    env.reset(seed=seed)
    start = time.perf_counter()
    for t in range(steps):
        _, _, terminated, truncated, _ = env.step(cycle[t % len(cycle)])
        if terminated or truncated:
            seed += 1
            env.reset(seed=seed)
    return steps / (time.perf_counter() - start)


def dropin_rows(stock_steps: int, highway_steps: int, problem: str | None) -> list[dict]:
    """``cppo/intersection-v0`` against highway-env's ``intersection-v0``, per type."""
    rows = []
    for name, config in DROP_IN_CONFIGS.items():
        ours = gym.make("cppo/intersection-v0", config=config).unwrapped
        rate = best_of(dropin_rate, ours, stock_steps)
        he = None
        if problem is None:
            import highway_env  # noqa: F401

            theirs = gym.make("intersection-v0", config=config).unwrapped
            he = dropin_rate(theirs, highway_steps)
        rows.append(
            _row(
                scenario=f"intersection-v0 {name}",
                vehicles=None,
                threads=1,
                via="cppo/intersection-v0",
                agent_steps_per_s=round(rate),
                highway_env_steps_per_s=None if he is None else round(he, 1),
                speedup_over_highway_env=None if he is None else round(rate / he, 1),
                note=problem,
            )
        )
    return rows


def family_rows(stock_steps: int, highway_steps: int, problem: str | None) -> list[dict]:
    """``cppo/<id>`` against highway-env's ``<id>`` for each of :data:`FAMILY_IDS`."""
    rows = []
    for env_id in FAMILY_IDS:
        ours = gym.make(f"cppo/{env_id}").unwrapped
        rate = best_of(dropin_rate, ours, stock_steps)
        he = None
        if problem is None:
            import highway_env  # noqa: F401

            theirs = gym.make(env_id, disable_env_checker=True).unwrapped
            he = dropin_rate(theirs, highway_steps)
        rows.append(
            _row(
                scenario=env_id,
                vehicles=None,
                threads=1,
                via=f"cppo/{env_id}",
                agent_steps_per_s=round(rate),
                highway_env_steps_per_s=None if he is None else round(he, 1),
                speedup_over_highway_env=None if he is None else round(rate / he, 1),
                note=problem,
            )
        )
    return rows


def dropin_vector_rate(num_envs: int, steps: int, threads: int) -> float:
    """Agent steps per second of ``gym.make_vec("cppo/intersection-v0", num_envs)``."""
    envs = gym.make_vec("cppo/intersection-v0", num_envs=num_envs, num_threads=threads)
    envs.reset(seed=0)
    rounds = max(1, steps // num_envs)
    start = time.perf_counter()
    for t in range(rounds):
        envs.step(np.full(num_envs, t % 3, dtype=np.int64))
    return rounds * num_envs / (time.perf_counter() - start)


def run(decisions: int, stock_steps: int, highway_steps: int) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for n_sv in (0, 4, 8):
        opts = {"vehicles": n_sv}
        env, made = IntersectionEnv(), gym.make("cppo/Intersection-v0")
        py_rate = best_of(single_env_rate, env, decisions, 5, opts)
        wrapped = best_of(single_env_rate, made, decisions, 5, opts)
        rust = best_of(_core.rust_single_env_rate, n_sv, decisions)
        rows.append(
            _row(
                scenario="cppo-task",
                vehicles=n_sv,
                threads=1,
                via="rust",
                agent_steps_per_s=round(rust),
            )
        )
        rows.append(
            _row(
                scenario="cppo-task",
                vehicles=n_sv,
                threads=1,
                via="python",
                agent_steps_per_s=round(py_rate),
                fraction_of_rust=round(py_rate / rust, 3),
            )
        )
        rows.append(
            _row(
                scenario="cppo-task",
                vehicles=n_sv,
                threads=1,
                via="gymnasium.make",
                agent_steps_per_s=round(wrapped),
                fraction_of_rust=round(wrapped / rust, 3),
            )
        )
    vec = {}
    for threads in (1, 2):
        vec[threads] = best_of(vector_rate, 16, 4, decisions, threads)
        rust = best_of(_core.rust_batched_rate, 16, 4, decisions, threads)
        rows.append(
            _row(
                scenario="cppo-task-batched-16",
                vehicles=4,
                threads=threads,
                via="rust",
                agent_steps_per_s=round(rust),
            )
        )
        rows.append(
            _row(
                scenario="cppo-task-batched-16",
                vehicles=4,
                threads=threads,
                via="python-VectorEnv",
                agent_steps_per_s=round(vec[threads]),
                fraction_of_rust=round(vec[threads] / rust, 3),
            )
        )
    rows.append(
        _row(
            scenario="cppo-task-batched-16",
            vehicles=4,
            threads=2,
            via="python-VectorEnv",
            speedup_2_over_1_threads=round(vec[2] / vec[1], 3),
        )
    )
    stock = IntersectionStockEnv()
    stock_rate = best_of(single_env_rate, stock, stock_steps, stock.action_space.n)
    rust_stock = best_of(_core.rust_stock_env_rate, stock_steps)
    rows.append(
        _row(
            scenario="intersection-v0",
            vehicles=None,
            threads=1,
            via="rust",
            agent_steps_per_s=round(rust_stock),
        )
    )
    rows.append(
        _row(
            scenario="intersection-v0",
            vehicles=None,
            threads=1,
            via="python",
            agent_steps_per_s=round(stock_rate),
        )
    )
    problem = highway_env_problem()
    if problem is not None:
        print(f"note: the highway-env row is skipped: {problem}", file=sys.stderr)
    he = None if problem is not None else highway_env_rate(highway_steps)
    rows.append(
        _row(
            scenario="intersection-v0",
            vehicles=None,
            threads=1,
            via="highway-env",
            agent_steps_per_s=None if he is None else round(he, 1),
            speedup_over_highway_env=None if he is None else round(stock_rate / he, 1),
            note=problem,
        )
    )
    rows.extend(dropin_rows(stock_steps, highway_steps, problem))
    rows.extend(family_rows(stock_steps, highway_steps, problem))
    for threads in (1, 2):
        rate = best_of(dropin_vector_rate, 16, stock_steps, threads)
        rows.append(
            _row(
                scenario="intersection-v0-batched-16",
                vehicles=None,
                threads=threads,
                via="gymnasium.make_vec",
                agent_steps_per_s=round(rate),
                speedup_over_highway_env=None if he is None else round(rate / he, 1),
            )
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m cppo.bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--decisions",
        type=int,
        default=20_000,
        help="decisions per task measurement (default 20000)",
    )
    parser.add_argument(
        "--stock-steps",
        type=int,
        default=5_000,
        help="agent steps of the intersection-v0 measurements (default 5000)",
    )
    parser.add_argument(
        "--highway-env-steps",
        type=int,
        default=100,
        help="agent steps of highway-env itself, when installed (default 100)",
    )
    args = parser.parse_args(argv)
    if min(args.decisions, args.stock_steps, args.highway_env_steps) < 1:
        parser.error("step counts must be at least 1")
    for row in run(args.decisions, args.stock_steps, args.highway_env_steps):
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
