"""highway-env 1.12.1's intersection family behind highway-env's own interface: its config
dict (:mod:`cppo.highway.config`), ``configure()``, ``config``, ``default_config()``, its
spaces, its info dict, on the Rust core's :class:`cppo.IntersectionStockEnv` logic (every
highway-env bug switch on).

=================================  ==========================================================
``cppo/intersection-v0``           :class:`IntersectionEnv`
``cppo/intersection-v1``           :class:`ContinuousIntersectionEnv` (dynamical bicycle)
``cppo/intersection-v2``           :class:`ConnectedLaneIntersectionEnv`
``cppo/intersection-multi-agent-v0``  :class:`MultiAgentIntersectionEnv`
``cppo/intersection-multi-agent-v1``  the same in :class:`MultiAgentWrapper`
``cppo/intersection-multi-agent-v2``  :class:`ConnectedLaneMultiAgentIntersectionEnv` in
                                   :class:`MultiAgentWrapper`
=================================  ==========================================================

One difference from highway-env, on purpose: with ``MultiAgentAction`` /
``MultiAgentObservation`` the spaces hold one entry per configured controlled vehicle from
the start. highway-env builds them from the vehicles of the last reset, so before the first
``reset()`` its spaces are empty Tuples; after it they are equal.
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
    """highway-env's ``IntersectionEnv`` (``intersection-v0``); its subclasses are the other
    intersection ids (their defaults differ, nothing else).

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

    #: highway-env's ``default_config()`` of the class.
    DEFAULTS: dict[str, Any] = he_config.INTERSECTION_V0_DEFAULTS

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """The class's ``default_config()`` of highway-env 1.12.1 (a fresh copy)."""
        return he_config.merge(cls.DEFAULTS, None)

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
        self._multi_action, self._multi_observation = he_config.multi_agent_io(self.config)
        agent_space = he_observations.observation_space(self._core, core_config["observation"])
        if self._multi_observation:
            self.observation_space = gym.spaces.Tuple([agent_space] * self._core.agent_count)
        else:
            self.observation_space = agent_space
        self.action_space = he_actions.action_space(self._core, self._multi_action)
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
        """highway-env's info: the first controlled vehicle's speed and crash, each reward
        component averaged over the controlled vehicles (floats, as ``_rewards`` divides the
        sums), and each vehicle's reward and termination."""
        rewards = core_info["rewards"]
        agents = core_info["agents"]
        # Each controlled vehicle's speed, crash and arrival (cppo.pettingzoo's infos).
        self.agents_state = tuple(
            {key: agent[key] for key in ("speed", "crashed", "arrived", "on_road")}
            for agent in agents
        )
        return {
            "speed": core_info["speed"],
            "crashed": core_info["crashed"],
            "action": action,
            "rewards": {name: float(rewards[name]) for name in REWARD_COMPONENTS},
            "agents_rewards": tuple(float(a["reward"]) for a in agents),
            "agents_terminated": tuple(bool(a["terminated"]) for a in agents),
        }

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, core_info = he_actions.step_core(
            self._core, action, self._multi_action
        )
        info = self._info(core_info, action=action)
        obs = he_observations.as_numpy(obs, self.observation_space)
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(*self._frame)
        return None


#: highway-env's ``info["rewards"]`` keys, in its order.
REWARD_COMPONENTS = ("collision_reward", "high_speed_reward", "arrived_reward", "on_road_reward")


class ContinuousIntersectionEnv(IntersectionEnv):
    """highway-env's ``ContinuousIntersectionEnv`` (``intersection-v1``): throttle and
    steering of the dynamical ``BicycleVehicle``, a 5-row Kinematics with lane offsets."""

    DEFAULTS = he_config.INTERSECTION_V1_DEFAULTS


class ConnectedLaneIntersectionEnv(IntersectionEnv):
    """highway-env's ``ConnectedLaneIntersectionEnv`` (``intersection-v2``): v0 with
    ``neighbour_vehicles_connected_lanes``."""

    DEFAULTS = he_config.INTERSECTION_V2_DEFAULTS


class MultiAgentIntersectionEnv(IntersectionEnv):
    """highway-env's ``MultiAgentIntersectionEnv`` (``intersection-multi-agent-v0``; in
    :class:`MultiAgentWrapper`, ``-v1``): two controlled vehicles by default, from the south
    and the west, a Tuple of actions in and a Tuple of observations out; the reward is their
    mean, and the episode ends when one crashes or all arrive."""

    DEFAULTS = he_config.MULTI_AGENT_V0_DEFAULTS


class ConnectedLaneMultiAgentIntersectionEnv(IntersectionEnv):
    """highway-env's ``ConnectedLaneMultiAgentIntersectionEnv`` (in
    :class:`MultiAgentWrapper`, ``intersection-multi-agent-v2``)."""

    DEFAULTS = he_config.MULTI_AGENT_V2_DEFAULTS


class MultiAgentWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """highway-env's ``MultiAgentWrapper``: ``step`` returns each controlled vehicle's reward
    and termination (``info["agents_rewards"]``, ``info["agents_terminated"]``) instead of
    the aggregates; truncation stays one flag."""

    def __init__(self, env: gym.Env) -> None:
        gym.Wrapper.__init__(self, env)
        gym.utils.RecordConstructorArgs.__init__(self)

    def step(self, action: Any) -> tuple[Any, tuple, tuple, bool, dict[str, Any]]:
        obs, _, _, truncated, info = self.env.step(action)
        return obs, info["agents_rewards"], info["agents_terminated"], truncated, info


def make_multi_agent_v1(**kwargs: Any) -> MultiAgentWrapper:
    """``cppo/intersection-multi-agent-v1``: :class:`MultiAgentIntersectionEnv` in
    :class:`MultiAgentWrapper` (``gym.make``'s keyword arguments go to the env)."""
    return MultiAgentWrapper(MultiAgentIntersectionEnv(**kwargs))


def make_multi_agent_v2(**kwargs: Any) -> MultiAgentWrapper:
    """``cppo/intersection-multi-agent-v2``: :class:`ConnectedLaneMultiAgentIntersectionEnv`
    in :class:`MultiAgentWrapper`."""
    return MultiAgentWrapper(ConnectedLaneMultiAgentIntersectionEnv(**kwargs))
