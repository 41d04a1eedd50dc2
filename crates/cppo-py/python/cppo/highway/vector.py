"""``gym.make_vec("cppo/intersection-v0", num_envs=N, config=...)``: N highway-env
intersection-v0 environments stepped together in Rust (:class:`cppo._core.StockBatch`), with
the observations, rewards, flags and infos of Gymnasium's ``SyncVectorEnv`` over N single
``cppo/intersection-v0`` envs with same-step autoreset: sub-env i of ``reset(seed=s)`` plays
highway-env's episode ``s + i``, and an episode that ends is reset in the same step (its last
observation and info in ``infos["final_obs"]`` / ``infos["final_info"]``).

The other intersection ids vectorise the same way. With ``MultiAgentObservation`` /
``MultiAgentAction`` the batched spaces are Gymnasium's ``batch_space`` of the Tuples: a tuple
of per-agent arrays out, a tuple of per-agent action arrays in. Under
``MultiAgentWrapper`` (``intersection-multi-agent-v1`` / ``-v2``) the rewards and terminations
are per agent, ``[N, agents]``, as the wrapper returns them; an env is reset when its episode
ends as highway-env's ``_is_terminated`` says (a crash, or every vehicle arrived) or is
truncated. (highway-env's own ``make_vec`` of those two ids fails: its ``SyncVectorEnv``
cannot store a tuple reward.)"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cppo import _core
from cppo.highway.intersection import (
    REWARD_COMPONENTS,
    ConnectedLaneIntersectionEnv,
    ConnectedLaneMultiAgentIntersectionEnv,
    ContinuousIntersectionEnv,
    IntersectionEnv,
    MultiAgentIntersectionEnv,
)
from cppo.seeding import HIGHWAY_SEED_BITS, check_seed


class IntersectionVectorEnv(VectorEnv):
    """N ``cppo/intersection-v0`` envs of one config, stepped in Rust.

    Args:
        num_envs: how many.
        config: highway-env's config dict, as :class:`cppo.highway.IntersectionEnv` takes it.
        quirks: the core's bug switches (``"highway_env_1_12"``, the default, or ``"none"``).
        num_threads: threads that step the envs (None: one per core).
        copy: return copies of the observations (True, as ``SyncVectorEnv``) or the Rust
            buffers themselves, overwritten by the next step.
        env_class: the single env's class (its ``default_config``): one of
            :mod:`cppo.highway.intersection`'s.
        per_agent: return each controlled vehicle's reward and termination
            (``MultiAgentWrapper``'s), ``[N, agents]``.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: dict[str, Any] | None = None,
        quirks: Any = "highway_env_1_12",
        num_threads: int | None = None,
        copy: bool = True,
        render_mode: str | None = None,
        env_class: type[IntersectionEnv] = IntersectionEnv,
        per_agent: bool = False,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("render_mode: the vector env does not render; use single envs")
        single = env_class(config=config, quirks=quirks)
        single._define_spaces()
        self.config = single.config
        self.num_envs = num_envs
        self.copy = copy
        self._per_agent = per_agent
        self._multi_action = single._multi_action
        self._multi_observation = single._multi_observation
        self._batch = _core.StockBatch(num_envs, single._built, num_threads)
        self._agents = self._batch.agent_count
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        agent_action = (
            self.single_action_space[0] if self._multi_action else self.single_action_space
        )
        self._continuous = isinstance(agent_action, gym.spaces.Box)
        self._seeded = np.zeros(num_envs, dtype=bool)
        agent_obs = (
            self.single_observation_space[0]
            if self._multi_observation
            else self.single_observation_space
        )
        self._agent_obs_space = agent_obs
        # The core's rows hold every agent's observation in turn.
        self._shape = (num_envs, self._agents, *agent_obs.shape)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if options:
            raise ValueError(
                f"reset options: expected none (configure single envs instead), got {options}"
            )
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"seed: expected {self.num_envs} seeds, one per env, got {len(seeds)}"
                )
        seeds = [check_seed(s, HIGHWAY_SEED_BITS) for s in seeds]
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seeds[0])
        for i, s in enumerate(seeds):
            if s is None and not self._seeded[i]:
                # A fresh env's first reset() draws np_random's seed from the OS.
                seeds[i] = int(np.random.SeedSequence().entropy)
        self._seeded[:] = True
        self._batch.reset(seeds)
        infos = self._infos(self._batch.infos(), self._sampled_actions(self.num_envs))
        return self._observations(), infos

    def _per_env_actions(self, actions: Any) -> np.ndarray:
        """The actions as ``[N, agents, ...]`` (``[N, ...]`` for a single action type)."""
        if not self._multi_action:
            want = self.action_space.shape
            if np.shape(actions) != want:
                raise ValueError(
                    f"actions: expected shape {want} (one action per env), got {np.shape(actions)}"
                )
            return np.asarray(actions)
        if not isinstance(actions, (tuple, list)) or len(actions) != self._agents:
            raise ValueError(
                f"actions: expected a tuple of {self._agents} arrays (MultiAgentAction's batched "
                f"space: one per controlled vehicle), got {type(actions).__name__}"
            )
        per_agent = [np.asarray(a) for a in actions]
        for k, (a, space) in enumerate(zip(per_agent, self.action_space.spaces)):
            if a.shape != space.shape:
                raise ValueError(f"actions[{k}]: expected shape {space.shape}, got {a.shape}")
        return np.stack(per_agent, axis=1)

    def _played(self, actions: Any, per_env: np.ndarray) -> np.ndarray:
        """Each env's action as its info reports it: the array row, or with
        ``MultiAgentAction`` the tuple of its agents' actions (an object array)."""
        if not self._multi_action:
            return np.array(per_env, copy=True)
        out = np.empty(self.num_envs, dtype=object)
        for i in range(self.num_envs):
            out[i] = tuple(np.asarray(a)[i] for a in actions)
        return out

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        per_env = self._per_env_actions(actions)
        if self._continuous:
            float32 = per_env.dtype == np.float32
            rows = np.ascontiguousarray(per_env, dtype=np.float64).reshape(self.num_envs, -1)
            self._batch.step_continuous(rows, float32)
        else:
            self._batch.step(np.ascontiguousarray(per_env, dtype=np.int64).reshape(-1))
        ended, final = self._batch.final_infos()
        ended = np.asarray(ended, dtype=bool)
        played = self._played(actions, per_env)
        actions_seen = played.copy()
        if ended.any():
            # The reset info of the next episode holds a sampled action, as highway-env's.
            actions_seen[ended] = self._sampled_actions(int(ended.sum()))
        infos = self._infos(self._batch.infos(), actions_seen)
        if ended.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            rows = np.asarray(self._batch.final_obs).reshape(self._shape)
            for i in np.flatnonzero(ended):
                final_obs[i] = self._as_obs(rows[i].copy())
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"] = self._infos(final, played[ended], ended)
            infos["_final_info"] = ended.copy()
        if self._per_agent:
            # MultiAgentWrapper: each vehicle's reward and termination, of the episode that
            # ended where an env was reset.
            rewards = np.array(infos["agents_reward_rows"], dtype=float)
            terminated = np.array(infos["agents_terminated_rows"], dtype=bool)
            if ended.any():
                rewards[ended] = infos["final_info"]["agents_reward_rows"][ended]
                terminated[ended] = infos["final_info"]["agents_terminated_rows"][ended]
        else:
            rewards = np.array(self._batch.rewards, copy=True)
            terminated = np.array(self._batch.terminated, copy=True)
        return (
            self._observations(),
            rewards,
            terminated,
            np.array(self._batch.truncated, copy=True),
            infos,
        )

    def _as_obs(self, obs: np.ndarray) -> Any:
        """One env's observation from its rows ``[agents, ...]``."""
        space = self._agent_obs_space
        obs = obs if space.dtype == np.float32 else obs.astype(space.dtype)
        return tuple(obs) if self._multi_observation else obs[0]

    def _observations(self) -> Any:
        obs = np.asarray(self._batch.obs).reshape(self._shape)
        dtype = self._agent_obs_space.dtype
        if dtype != np.float32:
            obs = obs.astype(dtype)
        elif self.copy:
            obs = obs.copy()
        if self._multi_observation:
            return tuple(obs[:, k] for k in range(self._agents))
        return obs[:, 0]

    def _sampled_actions(self, count: int) -> Any:
        samples = [self.single_action_space.sample() for _ in range(count)]
        if self._multi_action:
            out = np.empty(count, dtype=object)
            for i, sample in enumerate(samples):
                out[i] = sample
            return out
        return np.array(samples)

    def _infos(
        self, core: dict[str, np.ndarray], actions: np.ndarray, rows: np.ndarray | None = None
    ) -> dict[str, Any]:
        """highway-env's info dicts of the envs, batched as ``SyncVectorEnv`` batches them:
        an array per key with its ``_key`` mask; ``rows`` (a mask) places the values of a
        subset of the envs."""
        n = self.num_envs
        mask = np.ones(n, dtype=bool) if rows is None else rows.copy()

        def place(values: np.ndarray, dtype: Any) -> np.ndarray:
            out = np.zeros((n, *np.shape(values)[1:]), dtype=dtype)
            out[mask] = values
            return out

        def objects(values: list) -> np.ndarray:
            out = np.full(n, None, dtype=object)
            for i, v in zip(np.flatnonzero(mask), values):
                out[i] = v
            return out

        crashed = np.asarray(core["crashed"], dtype=bool)
        agents_reward = np.asarray(core["agents_reward"], dtype=float)
        agents_terminated = np.asarray(core["agents_terminated"], dtype=bool)
        rewards = {name: place(np.asarray(core[name], float), float) for name in REWARD_COMPONENTS}
        for key in list(rewards):
            rewards[f"_{key}"] = mask.copy()
        if self._multi_action:
            action = objects(list(actions))
        else:
            action_dtype = self.single_action_space.dtype
            action = place(np.asarray(actions, dtype=action_dtype), action_dtype)
        infos = {
            "speed": place(core["speed"], float),
            "crashed": place(crashed, bool),
            "action": action,
            "rewards": rewards,
            "agents_rewards": objects([tuple(float(r) for r in row) for row in agents_reward]),
            "agents_terminated": objects(
                [tuple(bool(t) for t in row) for row in agents_terminated]
            ),
        }
        for key in list(infos):
            infos[f"_{key}"] = mask.copy()
        if self._per_agent:
            # The per-agent rows step() returns (not highway-env info keys).
            infos["agents_reward_rows"] = place(agents_reward, float)
            infos["agents_terminated_rows"] = place(agents_terminated, bool)
        return infos


def make_vec(num_envs: int = 1, **kwargs: Any) -> IntersectionVectorEnv:
    """Gymnasium's ``vector_entry_point`` of ``cppo/intersection-v0``."""
    return IntersectionVectorEnv(num_envs=num_envs, **kwargs)


def _entry(env_class: type[IntersectionEnv], per_agent: bool = False):
    def make(num_envs: int = 1, **kwargs: Any) -> IntersectionVectorEnv:
        return IntersectionVectorEnv(
            num_envs=num_envs, env_class=env_class, per_agent=per_agent, **kwargs
        )

    make.__doc__ = f"Gymnasium's ``vector_entry_point`` of {env_class.__name__}."
    return make


# The vector entry points of the other intersection ids (cppo/__init__.py registers them).
make_vec_v1 = _entry(ContinuousIntersectionEnv)
make_vec_v2 = _entry(ConnectedLaneIntersectionEnv)
make_vec_multi_agent_v0 = _entry(MultiAgentIntersectionEnv)
make_vec_multi_agent_v1 = _entry(MultiAgentIntersectionEnv, per_agent=True)
make_vec_multi_agent_v2 = _entry(ConnectedLaneMultiAgentIntersectionEnv, per_agent=True)
