"""PettingZoo's ``ParallelEnv`` over highway-env's multi-agent intersection: every controlled
vehicle an agent, all acting at once.

    from cppo.pettingzoo import IntersectionParallelEnv
    env = IntersectionParallelEnv(config={"controlled_vehicles": 3})
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

The episode is ``cppo/intersection-multi-agent-v0``'s (:class:`MultiAgentIntersectionEnv`,
highway-env's config dict; the same seed plays the same episode): agent ``agent_k`` is
controlled vehicle k, its observation and action those of ``MultiAgentObservation`` /
``MultiAgentAction``, its reward ``info["agents_rewards"][k]`` and its termination
``info["agents_terminated"][k]`` (it crashed or arrived), as highway-env's
``MultiAgentWrapper`` gives them. The episode ends as highway-env's ``_is_terminated`` says
(one vehicle crashed, or every one arrived) or at the time limit; the agents still driving
then are truncated. An agent that arrived leaves ``agents``; its vehicle drives on with the
idle action (``IDLE``, or zero throttle and steering) until the episode ends.

Requires ``pip install pettingzoo`` (``cppo[pettingzoo]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - exercised without the extra
    raise ImportError(
        "cppo.pettingzoo needs PettingZoo: pip install pettingzoo (or cppo[pettingzoo])"
    ) from e

from gymnasium import spaces

from cppo.highway.intersection import MultiAgentIntersectionEnv

__all__ = ["IntersectionParallelEnv", "parallel_env"]


class IntersectionParallelEnv(ParallelEnv):
    """The multi-agent intersection as a PettingZoo ``ParallelEnv`` (see the module docs).

    Args:
        config: highway-env's config dict, merged into ``MultiAgentIntersectionEnv``'s
            defaults (two controlled vehicles, meta-actions, Kinematics). Its action and
            observation must stay ``MultiAgentAction`` / ``MultiAgentObservation``.
        render_mode: None or ``"rgb_array"``.
        quirks: the core's bug switches (``"highway_env_1_12"``, the default, or ``"none"``).
    """

    metadata = {
        "name": "cppo_intersection_multi_agent_v0",
        "render_modes": ["rgb_array"],
        "is_parallelizable": True,
        "render_fps": 15,
    }

    def __init__(
        self,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        quirks: Any = "highway_env_1_12",
    ) -> None:
        self.env = MultiAgentIntersectionEnv(config=config, render_mode=render_mode, quirks=quirks)
        self.render_mode = render_mode
        if not (
            isinstance(self.env.action_space, spaces.Tuple)
            and isinstance(self.env.observation_space, spaces.Tuple)
        ):
            raise ValueError(
                "config: the PettingZoo env needs MultiAgentAction and MultiAgentObservation "
                "(one action and one observation per controlled vehicle)"
            )
        n = len(self.env.action_space.spaces)
        self.possible_agents = [f"agent_{k}" for k in range(n)]
        self._index = {agent: k for k, agent in enumerate(self.possible_agents)}
        self._observation_spaces = dict(
            zip(self.possible_agents, self.env.observation_space.spaces)
        )
        self._action_spaces = dict(zip(self.possible_agents, self.env.action_space.spaces))
        self._idle = [self._idle_action(s) for s in self.env.action_space.spaces]
        self.agents: list[str] = []

    def _idle_action(self, space: spaces.Space) -> Any:
        """The action of a vehicle whose agent has left: IDLE, or zero throttle and steering."""
        if isinstance(space, spaces.Discrete):
            names = self.env.action_names
            return names.index("IDLE") if "IDLE" in names else space.n // 2
        return np.zeros(space.shape, dtype=space.dtype)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        # Like highway-env's reset, read `options["config"]` and nothing else.
        config = (options or {}).get("config")
        obs, info = self.env.reset(
            seed=seed, options=None if config is None else {"config": config}
        )
        self.agents = list(self.possible_agents)
        return self._by_agent(obs), self._infos(info)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step called after the episode ended; call reset first")
        unknown = [a for a in actions if a not in self._index or a not in self.agents]
        missing = [a for a in self.agents if a not in actions]
        if unknown or missing:
            raise ValueError(
                f"actions: expected one per live agent {self.agents}; "
                f"unknown or finished {unknown}, missing {missing}"
            )
        joint = tuple(
            actions[agent] if agent in actions else self._idle[k]
            for k, agent in enumerate(self.possible_agents)
        )
        obs, _, episode_over, truncated, info = self.env.step(joint)
        live = self.agents
        rewards = {a: float(info["agents_rewards"][self._index[a]]) for a in live}
        terminations = {a: bool(info["agents_terminated"][self._index[a]]) for a in live}
        # The episode is over for every vehicle (one crashed, all arrived, or time is up):
        # those that neither crashed nor arrived are cut short.
        ended = bool(episode_over or truncated)
        truncations = {a: ended and not terminations[a] for a in live}
        observations = {a: o for a, o in self._by_agent(obs).items() if a in live}
        infos = {a: i for a, i in self._infos(info).items() if a in live}
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def _by_agent(self, obs: tuple) -> dict[str, Any]:
        return dict(zip(self.possible_agents, obs))

    def _infos(self, info: dict[str, Any]) -> dict[str, dict]:
        """Each agent's share of highway-env's info."""
        state = self.env.agents_state
        return {
            agent: {
                "reward": float(info["agents_rewards"][k]),
                "terminated": bool(info["agents_terminated"][k]),
                "speed": float(state[k]["speed"]),
                "crashed": bool(state[k]["crashed"]),
                "arrived": bool(state[k]["arrived"]),
                "on_road": bool(state[k]["on_road"]),
            }
            for k, agent in enumerate(self.possible_agents)
        }

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def parallel_env(**kwargs: Any) -> IntersectionParallelEnv:
    """PettingZoo's conventional constructor name."""
    return IntersectionParallelEnv(**kwargs)
