"""``gym.make_vec("cppo/intersection-v0", num_envs=N, config=...)``: N highway-env
intersection-v0 environments stepped together in Rust (:class:`cppo._core.StockBatch`), with
the observations, rewards, flags and infos of Gymnasium's ``SyncVectorEnv`` over N single
``cppo/intersection-v0`` envs with same-step autoreset: sub-env i of ``reset(seed=s)`` plays
highway-env's episode ``s + i``, and an episode that ends is reset in the same step (its last
observation and info in ``infos["final_obs"]`` / ``infos["final_info"]``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cppo import _core
from cppo.highway.intersection import IntersectionEnv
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
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("render_mode: the vector env does not render; use single envs")
        single = IntersectionEnv(config=config, quirks=quirks)
        single._define_spaces()
        self.config = single.config
        self.num_envs = num_envs
        self.copy = copy
        self._batch = _core.StockBatch(num_envs, single._built, num_threads)
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._continuous = isinstance(self.single_action_space, gym.spaces.Box)
        self._seeded = np.zeros(num_envs, dtype=bool)
        self._shape = (num_envs, *self.single_observation_space.shape)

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

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        want = self.action_space.shape
        if np.shape(actions) != want:
            raise ValueError(
                f"actions: expected shape {want} (one action per env), got {np.shape(actions)}"
            )
        if self._continuous:
            values = np.asarray(actions)
            float32 = values.dtype == np.float32
            rows = np.ascontiguousarray(values, dtype=np.float64).reshape(self.num_envs, -1)
            self._batch.step_continuous(rows, float32)
            per_env = values.reshape(self.num_envs, -1)
        else:
            per_env = np.asarray(actions).reshape(self.num_envs)
            self._batch.step(np.ascontiguousarray(per_env, dtype=np.int64))
        ended, final = self._batch.final_infos()
        ended = np.asarray(ended, dtype=bool)
        actions_seen = np.array(per_env, copy=True)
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
            infos["final_info"] = self._infos(final, per_env[ended], ended)
            infos["_final_info"] = ended.copy()
        return (
            self._observations(),
            np.array(self._batch.rewards, copy=True),
            np.array(self._batch.terminated, copy=True),
            np.array(self._batch.truncated, copy=True),
            infos,
        )

    def _as_obs(self, obs: np.ndarray) -> np.ndarray:
        space = self.single_observation_space
        return obs if space.dtype == np.float32 else obs.astype(space.dtype)

    def _observations(self) -> np.ndarray:
        obs = np.asarray(self._batch.obs).reshape(self._shape)
        if self.single_observation_space.dtype != np.float32:
            return obs.astype(self.single_observation_space.dtype)
        return obs.copy() if self.copy else obs

    def _sampled_actions(self, count: int) -> np.ndarray:
        return np.array([self.single_action_space.sample() for _ in range(count)])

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
        arrived = np.asarray(core["arrived"], dtype=bool)
        reward = np.asarray(core["reward"], dtype=float)
        rewards = {
            "collision_reward": place(core["collision_reward"].astype(bool), bool),
            "high_speed_reward": place(core["high_speed_reward"], float),
            "arrived_reward": place(core["arrived_reward"].astype(bool), bool),
            "on_road_reward": place(core["on_road_reward"].astype(bool), bool),
        }
        for key in list(rewards):
            rewards[f"_{key}"] = mask.copy()
        action_dtype = self.single_action_space.dtype
        infos = {
            "speed": place(core["speed"], float),
            "crashed": place(crashed, bool),
            "action": place(np.asarray(actions, dtype=action_dtype), action_dtype),
            "rewards": rewards,
            "agents_rewards": objects([(float(r),) for r in reward]),
            "agents_terminated": objects([(bool(c or a),) for c, a in zip(crashed, arrived)]),
        }
        for key in list(infos):
            infos[f"_{key}"] = mask.copy()
        return infos


def make_vec(num_envs: int = 1, **kwargs: Any) -> IntersectionVectorEnv:
    """Gymnasium's ``vector_entry_point`` of ``cppo/intersection-v0``."""
    return IntersectionVectorEnv(num_envs=num_envs, **kwargs)
