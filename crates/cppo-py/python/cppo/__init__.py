"""cppo: curriculum PPO for self-driving at unsignalized intersections.

Every simulation step runs in Rust (a number-exact port of highway-env 1.12.1's
intersection); this package makes it a Gymnasium citizen:

* ``gymnasium.make("cppo/Intersection-v0")`` — the CPPO task (two lanes per direction,
  goal exits, the paper's reward); ``gymnasium.make("cppo/IntersectionStock-v0")`` —
  highway-env's own intersection-v0 with its defaults.
* ``gymnasium.make_vec("cppo/Intersection-v0", num_envs=N)`` or :class:`VectorEnv` — N
  environments stepped together in Rust, the GIL released, into NumPy buffers.
* :class:`Policy` — load a trained policy; :func:`evaluate` — the ``cppo eval`` protocol
  for any policy, including a Python callable; :func:`train` — the Rust trainer.
"""

from __future__ import annotations

import gymnasium as _gym

from cppo import _core
from cppo._core import (
    ACTION_NAMES,
    MAX_SURROUNDING_VEHICLES,
    NUM_ACTIONS,
    OUTCOME_NAMES,
    REWARD_TERM_NAMES,
    Policy,
    follow_on_seed,
)
from cppo.envs import IntersectionEnv, IntersectionStockEnv
from cppo.evaluation import evaluate
from cppo.training import resolved_experiment_config, train
from cppo.vector import VectorEnv

__version__ = _core.__version__

__all__ = [
    "ACTION_NAMES",
    "MAX_SURROUNDING_VEHICLES",
    "NUM_ACTIONS",
    "OUTCOME_NAMES",
    "REWARD_TERM_NAMES",
    "IntersectionEnv",
    "IntersectionStockEnv",
    "Policy",
    "VectorEnv",
    "evaluate",
    "follow_on_seed",
    "resolved_experiment_config",
    "train",
    "__version__",
]


def _register() -> None:
    """Registers the environments with Gymnasium (idempotent)."""
    if "cppo/Intersection-v0" not in _gym.registry:
        _gym.register(
            id="cppo/Intersection-v0",
            entry_point="cppo.envs:IntersectionEnv",
            vector_entry_point="cppo.vector:VectorEnv",
        )
    if "cppo/IntersectionStock-v0" not in _gym.registry:
        _gym.register(
            id="cppo/IntersectionStock-v0",
            entry_point="cppo.envs:IntersectionStockEnv",
        )
    # highway-env's ids under our namespace, with highway-env's config dict (cppo.highway).
    # The two wrapped ids are factories that return the env in MultiAgentWrapper:
    # Gymnasium refuses a vector entry point beside `additional_wrappers`.
    for name, entry, vector in (
        ("intersection-v0", "IntersectionEnv", "IntersectionVectorEnv"),
        ("intersection-v1", "ContinuousIntersectionEnv", "make_vec_v1"),
        ("intersection-v2", "ConnectedLaneIntersectionEnv", "make_vec_v2"),
        ("intersection-multi-agent-v0", "MultiAgentIntersectionEnv", "make_vec_multi_agent_v0"),
        ("intersection-multi-agent-v1", "make_multi_agent_v1", "make_vec_multi_agent_v1"),
        ("intersection-multi-agent-v2", "make_multi_agent_v2", "make_vec_multi_agent_v2"),
    ):
        if f"cppo/{name}" not in _gym.registry:
            _gym.register(
                id=f"cppo/{name}",
                entry_point=f"cppo.highway.intersection:{entry}",
                vector_entry_point=f"cppo.highway.vector:{vector}",
            )


_register()
