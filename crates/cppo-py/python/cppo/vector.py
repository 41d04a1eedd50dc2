"""``cppo.VectorEnv``: N task environments stepped together in Rust.

Autoreset mode: ``gymnasium.vector.AutoresetMode.SAME_STEP``. When a sub-environment's
episode ends in a step, that step already returns the first observation of its next
episode; the last observation of the ended episode is in ``info["final_obs"][i]`` (where
``info["_final_obs"][i]``), and the reward, ``terminated`` and ``truncated`` of the step are
those of the ended episode. ``info["final_info"]`` holds the ended episodes' outcome, return
and length.

Buffers: observations, rewards, flags and info arrays are NumPy views of memory owned by the
Rust batch (no copy). Each step overwrites them in place; keep a copy (``obs.copy()``) of
what must outlive the next step, or pass ``copy=True``.

Seeding: ``reset(seed=s)`` resets sub-environment i as ``IntersectionEnv.reset(seed=s + i)``
would, and its later episodes follow that single environment's stream
(``cppo.follow_on_seed(s + i, k)``); a list gives one seed per sub-environment.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from cppo import _core
from cppo.seeding import check_seed


class VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of ``cppo/Intersection-v0`` in one Rust batch.

    Args:
        num_envs: number of sub-environments.
        config: the task config (as for :class:`cppo.IntersectionEnv`).
        num_threads: threads of a pool of the batch's own; None uses rayon's global pool
            (one thread per core, or ``RAYON_NUM_THREADS``). Results do not depend on it.
        copy: return copies of the buffers instead of views.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: dict[str, Any] | str | None = None,
        num_threads: int | None = None,
        copy: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("render_mode: VectorEnv does not render; render a single env")
        self._core = _core.BatchedEnv(int(num_envs), config, num_threads)
        self.num_envs = int(num_envs)
        self.copy = bool(copy)
        bound = 1.0 if self._core.obs_clipped else np.inf
        self.single_observation_space = spaces.Box(
            -bound, bound, shape=(self._core.obs_dim,), dtype=np.float32
        )
        self.single_action_space = spaces.Discrete(_core.NUM_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        # Views of the Rust buffers, made once.
        c = self._core
        self._obs, self._final_obs = c.obs, c.final_obs
        self._rewards, self._terminated, self._truncated = c.rewards, c.terminated, c.truncated
        self._outcome, self._n_sv, self._time_s = c.outcome, c.n_sv, c.time_s
        self._ego_speed, self._terms = c.ego_speed_mps, c.reward_terms
        self._episode_return, self._episode_length = c.episode_return, c.episode_length
        self._all = np.ones(self.num_envs, dtype=bool)

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self.copy else a

    def reset(
        self,
        *,
        seed: int | list[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment; ``options={"vehicles": n}`` fixes N_sv from now on
        (``None`` restores the config's count)."""
        opts = dict(options or {})
        unknown = sorted(set(opts) - {"vehicles"})
        if unknown:
            raise ValueError(f"reset options: unknown key {unknown[0]!r}, expected 'vehicles'")
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [check_seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"seed: expected {self.num_envs} seeds, one per env, got {len(seeds)}"
                )
            super().reset(seed=seeds[0])
        else:
            seed = check_seed(seed)
            super().reset(seed=seed)
            if seed is None:
                seeds = [int(s) for s in self.np_random.integers(0, 2**63, self.num_envs)]
            else:
                seeds = [check_seed(seed + i) for i in range(self.num_envs)]
        self._core.reset(seeds, opts.get("vehicles"))
        info = {"seed": np.asarray(seeds, dtype=np.uint64), "_seed": self._all}
        return self._out(self._obs), info

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-environment (``actions``: N integers in 0..5)."""
        self._core.step(np.asarray(actions, dtype=np.int64).reshape(-1))
        info: dict[str, Any] = {
            "outcome": self._out(self._outcome),
            "n_sv": self._out(self._n_sv),
            "time_s": self._out(self._time_s),
            "ego_speed_mps": self._out(self._ego_speed),
            "rewards": {
                name: self._terms[:, k].copy() for k, name in enumerate(_core.REWARD_TERM_NAMES)
            },
            "_outcome": self._all,
            "_n_sv": self._all,
            "_time_s": self._all,
            "_ego_speed_mps": self._all,
            "_rewards": self._all,
        }
        done = self._terminated | self._truncated
        if done.any():
            final_obs = np.empty(self.num_envs, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = self._final_obs[i].copy()
            info["final_obs"] = final_obs
            info["_final_obs"] = done
            info["final_info"] = {
                "outcome": self._outcome.copy(),
                "episode_return": self._episode_return.copy(),
                "episode_length": self._episode_length.copy(),
                "_outcome": done,
                "_episode_return": done,
                "_episode_length": done,
            }
            info["_final_info"] = done
        return (
            self._out(self._obs),
            self._out(self._rewards),
            self._out(self._terminated),
            self._out(self._truncated),
            info,
        )

    def episode_seed(self, i: int) -> int:
        """The seed of sub-environment i's current episode."""
        return self._core.episode_seed(i)
