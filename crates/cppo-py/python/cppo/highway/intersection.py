"""``cppo/intersection-v0``: highway-env 1.12.1's ``intersection-v0`` behind highway-env's own
interface: its config dict (:mod:`cppo.highway.config`), ``configure()``, ``config``,
``default_config()``, its spaces, its info dict, on the Rust core's
:class:`cppo.IntersectionStockEnv` logic (every highway-env bug switch on).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from cppo import _core
from cppo.highway import actions as he_actions
from cppo.highway import config as he_config
from cppo.highway import observations as he_observations
from cppo.seeding import HIGHWAY_SEED_BITS, check_seed, core_reset


class IntersectionEnv(gym.Env):
    """highway-env's ``IntersectionEnv`` (``intersection-v0``).

    Args:
        config: highway-env's config dict, merged into :meth:`default_config` as highway-env
            merges it (a top-level key replaces that entry whole).
        render_mode: None or ``"rgb_array"`` (our renderer; its pixels are not pygame's).
        quirks: the core's bug switches, ``"highway_env_1_12"`` (highway-env's behaviour,
            the default) or ``"none"`` (the corrected simulator).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(
        self,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        quirks: Any = "highway_env_1_12",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._quirks = quirks
        self.config = he_config.merge(self.default_config(), config)
        if self.config["offscreen_rendering"] is None:  # as highway-env's __init__ resolves it
            self.config["offscreen_rendering"] = render_mode != "human"
        self._built: dict[str, Any] | None = None
        self._define_spaces()

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """``IntersectionEnv.default_config()`` of highway-env 1.12.1 (a fresh copy)."""
        return he_config.merge(he_config.INTERSECTION_V0_DEFAULTS, None)

    def configure(self, config: dict[str, Any]) -> None:
        """highway-env's ``configure``: a shallow update; it takes effect at the next
        ``reset()``."""
        if config:
            self.config.update(config)

    def _define_spaces(self) -> None:
        """(Re)build the core when the config changed since the last build, then the spaces."""
        core_config = he_config.to_core_config(self.config, self._quirks)
        if core_config != self._built:
            previous = getattr(self, "_core", None)
            self._core = _core.StockEnv(core_config)
            if previous is not None:  # highway-env's np_random outlives a configure()
                self._core.set_generator_state(previous.generator_state())
            self._built = core_config
        self._frame = he_config.frame_size(self.config)
        # highway-env's update_metadata: two frames per decision played back in real time.
        self.metadata = {**self.metadata, "render_fps": 2 * self.config["policy_frequency"]}
        self.observation_space = he_observations.observation_space(
            self._core, core_config["observation"]
        )
        self._shape = self.observation_space.shape
        self.action_space = he_actions.action_space(self._core)
        self.action_names = list(self._core.action_names)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = check_seed(seed, HIGHWAY_SEED_BITS)
        super().reset(seed=seed)
        options = dict(options or {})
        if "config" in options:
            self.configure(options.pop("config"))
        if options:
            raise ValueError(f"reset options: expected only 'config', got {sorted(options)}")
        self._define_spaces()
        obs = he_observations.as_numpy(core_reset(self, seed), self.observation_space)
        info = self._info(self._core.last_info(), action=self.action_space.sample())
        return obs, info

    def _info(self, core_info: dict[str, Any], action: Any) -> dict[str, Any]:
        rewards = core_info["rewards"]
        agent_reward = core_info["reward"]
        return {
            "speed": core_info["speed"],
            "crashed": core_info["crashed"],
            "action": action,
            "rewards": {
                "collision_reward": bool(rewards["collision_reward"]),
                "high_speed_reward": float(rewards["high_speed_reward"]),
                "arrived_reward": bool(rewards["arrived_reward"]),
                "on_road_reward": bool(rewards["on_road_reward"]),
            },
            "agents_rewards": (agent_reward,),
            "agents_terminated": (bool(core_info["crashed"] or core_info["arrived"]),),
        }

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, core_info = he_actions.step_core(self._core, action)
        core_info = {**core_info, "reward": reward}
        info = self._info(core_info, action=action)
        obs = he_observations.as_numpy(obs, self.observation_space)
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(*self._frame)
        return None
