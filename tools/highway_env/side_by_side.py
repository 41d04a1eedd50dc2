"""Step seeded random-action episodes of one of highway-env 1.12.1's intersection ids
(`intersection-v0`, `-v1`, `-v2`, `intersection-multi-agent-v0`, `-v1`, `-v2`) and of its
`cppo/` counterpart side by side, from the same seeds and the same actions, and count the
episodes that are identical within the golden README's tolerances.

    python tools/highway_env/side_by_side.py --episodes 1000 --first-seed 5000 \
        [--env intersection-v1] [--config JSON]

prints one line per episode that differs (its first difference, and whether highway-env itself
is that sensitive there) and a summary line, and exits 1 when an episode differs that is not
chaotic. Used by `crates/cppo-py/tests/test_highway_side_by_side.py`.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from tolerances import (
    OBS_TOL_NORMALIZED,
    OBS_TOL_RAW_ABS,
    OBS_TOL_RAW_REL,
    POSITION_TOL_M,
    REWARD_TOL,
    SENSITIVITY_PERTURBATION,
)
from tolerances import SPEED_TOL_MPS as SPEED_TOL


@dataclass
class EpisodeComparison:
    seed: int
    steps: int = 0
    differences: list[str] = field(default_factory=list)
    # highway-env against itself with every initial position, heading and speed scaled by
    # 1 + 1e-12, up to the step that differed: the largest distance between the same vehicle's
    # positions in the two runs (m; infinite when their vehicles differ), measured only on a
    # difference.
    sensitivity: float | None = None

    @property
    def identical(self) -> bool:
        return not self.differences

    @property
    def chaotic(self) -> bool:
        """highway-env's own vehicles move past the position tolerance under a 1e-12
        perturbation by then (a vehicle near a stop, as the golden README describes): not a
        logic difference. The state is compared, not the observation, since an observation
        type may not see the vehicle that diverges until our rounding has grown larger."""
        return self.sensitivity is not None and self.sensitivity > POSITION_TOL_M


def _obs_close(ours, theirs, normalized: bool) -> bool:
    if isinstance(theirs, tuple):  # MultiAgentObservation: one array per controlled vehicle
        return (
            isinstance(ours, tuple)
            and len(ours) == len(theirs)
            and all(_obs_close(o, t, normalized) for o, t in zip(ours, theirs))
        )
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    if ours.shape != theirs.shape:
        return False
    if normalized:
        return bool(np.all(np.abs(ours - theirs) <= OBS_TOL_NORMALIZED))
    tol = np.maximum(OBS_TOL_RAW_ABS, OBS_TOL_RAW_REL * np.abs(theirs))
    return bool(np.all(np.abs(ours - theirs) <= tol))


def _compare_info(ours: dict, theirs: dict, where: str, out: list[str]) -> None:
    if abs(float(ours["speed"]) - float(theirs["speed"])) > SPEED_TOL:
        out.append(f"{where}: info.speed {ours['speed']!r} vs {theirs['speed']!r}")
    if bool(ours["crashed"]) != bool(theirs["crashed"]):
        out.append(f"{where}: info.crashed {ours['crashed']} vs {theirs['crashed']}")
    for name, value in theirs["rewards"].items():
        if abs(float(ours["rewards"][name]) - float(value)) > REWARD_TOL:
            out.append(f"{where}: info.rewards.{name} {ours['rewards'][name]!r} vs {value!r}")
    for name in ("agents_rewards", "agents_terminated"):
        a, b = np.asarray(ours[name], float), np.asarray(theirs[name], float)
        if a.shape != b.shape or not np.allclose(a, b, 0, 1e-9):
            out.append(f"{where}: info.{name} {ours[name]} vs {theirs[name]}")


def _make(env_id: str, config: dict | None) -> gym.Env:
    """The env as `gym.make` gives it (its `MultiAgentWrapper` kept), without the passive
    checker, whose warnings are not the comparison's business."""
    return gym.make(env_id, config=config, disable_env_checker=True)


def _normalized(env: gym.Env) -> bool:
    observation = env.unwrapped.config["observation"]
    observation = observation.get("observation_config", observation)
    return bool(observation.get("normalize", True))


def _max_difference(ours, theirs) -> float:
    """The largest absolute difference between two observations (tuples: over every agent's);
    infinite when their shapes differ."""
    if isinstance(theirs, tuple):
        if not isinstance(ours, tuple) or len(ours) != len(theirs):
            return float("inf")
        return max((_max_difference(o, t) for o, t in zip(ours, theirs)), default=0.0)
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    if ours.shape != theirs.shape:
        return float("inf")
    return float(np.max(np.abs(ours - theirs), initial=0.0))


def _same_action(ours, theirs) -> bool:
    if isinstance(theirs, tuple):
        return len(ours) == len(theirs) and all(_same_action(o, t) for o, t in zip(ours, theirs))
    return np.array_equal(np.asarray(ours), np.asarray(theirs))


def compare_episode(
    config: dict | None, seed: int, action_seed: int, env_id: str = "intersection-v0"
) -> EpisodeComparison:
    """One episode of each env from `reset(seed=seed)`, with uniform random actions from
    `numpy.random.default_rng(action_seed)`."""
    import highway_env  # noqa: F401

    import cppo  # noqa: F401  (registers the cppo/ ids)

    theirs = _make(env_id, config)
    ours = _make(f"cppo/{env_id}", config)
    result = EpisodeComparison(seed=seed)
    normalized = _normalized(ours)
    obs_t, info_t = theirs.reset(seed=seed)
    obs_o, info_o = ours.reset(seed=seed)
    if not _obs_close(obs_o, obs_t, normalized):
        result.differences.append("reset: observation")
        return result
    info_t = {**info_t, "action": None}
    _compare_info({**info_o, "action": None}, info_t, "reset", result.differences)
    actions = np.random.default_rng(action_seed)
    done = False
    played: list = []
    while not done and not result.differences:
        action = random_action(theirs.action_space, actions)
        played.append(action)
        obs_t, r_t, term_t, trunc_t, info_t = theirs.step(action)
        obs_o, r_o, term_o, trunc_o, info_o = ours.step(action)
        where = f"step {result.steps}"
        result.steps += 1
        if not _obs_close(obs_o, obs_t, normalized):
            worst = _max_difference(obs_o, obs_t)
            result.differences.append(f"{where}: observation (max difference {worst:.3g})")
        # MultiAgentWrapper's rewards and terminations are per-agent tuples.
        r_o, r_t = np.asarray(r_o, float), np.asarray(r_t, float)
        if r_o.shape != r_t.shape or np.any(np.abs(r_o - r_t) > REWARD_TOL):
            result.differences.append(f"{where}: reward {r_o!r} vs {r_t!r}")
        flags_o = (np.asarray(term_o, bool).tolist(), bool(trunc_o))
        flags_t = (np.asarray(term_t, bool).tolist(), bool(trunc_t))
        if flags_o != flags_t:
            result.differences.append(f"{where}: terminated/truncated {flags_o} vs {flags_t}")
        if not _same_action(info_o["action"], info_t["action"]):
            result.differences.append(f"{where}: info.action {info_o['action']}")
        _compare_info(info_o, info_t, where, result.differences)
        # The episode is over where highway-env's own _is_terminated says (the wrapper's
        # per-agent flags aside): the cppo envs refuse to step past it.
        done = bool(theirs.unwrapped._is_terminated() or trunc_t)
    theirs.close()
    if result.differences and result.steps > 0:
        result.sensitivity = highway_env_sensitivity(config, seed, played, env_id)
    return result


def random_action(space: gym.Space, rng: np.random.Generator):
    """A uniform random action of highway-env's space: an index, a float32 array in the box
    (the dtype `action_space.sample()` gives, which highway-env maps in float32), or for a
    Tuple space (MultiAgentAction) a tuple of those, one per controlled vehicle."""
    if isinstance(space, gym.spaces.Tuple):
        return tuple(random_action(s, rng) for s in space.spaces)
    if isinstance(space, gym.spaces.Discrete):
        return int(rng.integers(space.n))
    return rng.uniform(space.low, space.high).astype(space.dtype)


def highway_env_sensitivity(config, seed: int, actions: list, env_id: str = "intersection-v0"):
    """The largest distance (m) between the same vehicle in highway-env's episode and in the
    same episode with every initial position, heading and speed scaled by 1 + 1e-12 (an
    error of the size of our rounding, in every state variable: a vehicle creeping to a stop
    amplifies its heading and speed errors more than its position's), over `actions`; infinite
    when the two runs' vehicle lists differ."""
    base = _make(env_id, config).unwrapped
    perturbed = _make(env_id, config).unwrapped
    base.reset(seed=seed)
    perturbed.reset(seed=seed)
    for v in perturbed.road.vehicles:
        v.position = v.position * (1.0 + SENSITIVITY_PERTURBATION)
        v.heading = v.heading * (1.0 + SENSITIVITY_PERTURBATION)
        v.speed = v.speed * (1.0 + SENSITIVITY_PERTURBATION)
    worst = 0.0
    for action in actions:
        base.step(action)
        perturbed.step(action)
        a, b = base.road.vehicles, perturbed.road.vehicles
        if len(a) != len(b):
            worst = float("inf")
            break
        for u, v in zip(a, b):
            worst = max(worst, float(np.linalg.norm(u.position - v.position)))
    base.close()
    perturbed.close()
    return worst


def compare_many(
    config: dict | None, seeds: range, env_id: str = "intersection-v0"
) -> list[EpisodeComparison]:
    return [compare_episode(config, s, 10_000_000 + s, env_id) for s in seeds]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--config", type=json.loads, default=None, help="a config dict (JSON)")
    parser.add_argument("--env", default="intersection-v0", help="highway-env's id")
    args = parser.parse_args(argv)
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    results = compare_many(args.config, seeds, args.env)
    for r in results:
        if not r.identical:
            print(f"{'chaotic' if r.chaotic else 'DIFFERENT'} seed {r.seed}: {r.differences[0]}")
    print(summary(results, args.config, args.env))
    return 0 if all(r.identical or r.chaotic for r in results) else 1


def summary(results: list[EpisodeComparison], config, env_id: str = "intersection-v0") -> str:
    same = sum(r.identical for r in results)
    chaotic = sum(r.chaotic for r in results)
    steps = sum(r.steps for r in results)
    return (
        f"{env_id}: {same} of {len(results)} episodes identical to highway-env 1.12.1's, {chaotic} "
        f"chaotic (highway-env diverges from itself under a 1e-12 perturbation), "
        f"{len(results) - same - chaotic} different ({steps} steps; config {json.dumps(config)})"
    )


if __name__ == "__main__":
    sys.exit(main())
