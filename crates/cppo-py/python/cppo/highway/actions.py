"""highway-env's action types (``envs/common/action.py``): their keyword defaults, the checks
of ``config["action"]``, the Rust core's keys, the Gymnasium space, and how an agent's action
reaches the core.

``DiscreteMetaAction`` drives an ``MDPVehicle``; ``ContinuousAction`` and ``DiscreteAction``
drive a plain ``Vehicle`` by acceleration and steering, or with ``dynamical: True`` the
dynamical ``BicycleVehicle`` (intersection-v1). ``MultiAgentAction`` gives each controlled
vehicle its own action of the type of its ``action_config``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from cppo.highway.checks import (
    QUIET_EXTRA_KEYS,
    as_bool,
    as_int,
    fail,
    kind_of,
    pair,
    warn_ignored,
)

#: ``DiscreteMetaAction.__init__``'s keyword defaults (``target_speeds=None`` means
#: ``MDPVehicle.DEFAULT_TARGET_SPEEDS`` = linspace(20, 30, 3)).
DISCRETE_META_ACTION_DEFAULTS: dict[str, Any] = {
    "longitudinal": True,
    "lateral": True,
    "target_speeds": [20.0, 25.0, 30.0],
}

#: ``ContinuousAction.ACCELERATION_RANGE`` (m/s²) and ``STEERING_RANGE`` (rad).
ACCELERATION_RANGE = (-5, 5.0)
STEERING_RANGE = (-np.pi / 4, np.pi / 4)

#: ``ContinuousAction.__init__``'s keyword defaults (a falsy range means the class range).
CONTINUOUS_ACTION_DEFAULTS: dict[str, Any] = {
    "acceleration_range": None,
    "steering_range": None,
    "speed_range": None,
    "longitudinal": True,
    "lateral": True,
    "dynamical": False,
    "clip": True,
}

#: ``DiscreteAction.__init__``'s keyword defaults: ``ContinuousAction``'s without
#: ``speed_range`` (which it does not take, so highway-env ignores it), and the grid size.
DISCRETE_ACTION_DEFAULTS: dict[str, Any] = {
    **{k: v for k, v in CONTINUOUS_ACTION_DEFAULTS.items() if k != "speed_range"},
    "actions_per_axis": 3,
}

#: highway-env's action types, and what this package does with each.
ACTION_TYPES = {
    "DiscreteMetaAction": None,
    "ContinuousAction": None,
    "DiscreteAction": None,
    # Wraps a per-agent type (cppo.highway.checks.multi_agent_entry), never reaches here.
    "MultiAgentAction": "it must wrap a per-agent action type",
}

_DEFAULTS = {
    "DiscreteMetaAction": DISCRETE_META_ACTION_DEFAULTS,
    "ContinuousAction": CONTINUOUS_ACTION_DEFAULTS,
    "DiscreteAction": DISCRETE_ACTION_DEFAULTS,
}


def action_config(entry: Any) -> dict[str, Any]:
    """The core's keys of highway-env's ``config["action"]``."""
    kind = kind_of(entry, "action", ACTION_TYPES)
    defaults = _DEFAULTS[kind]
    act = {**defaults, **{k: v for k, v in entry.items() if k != "type"}}
    extra = [k for k in entry if k not in defaults and k not in QUIET_EXTRA_KEYS]
    warn_ignored("config['action']", extra)
    lateral = as_bool(act, "lateral", "action.lateral")
    longitudinal = as_bool(act, "longitudinal", "action.longitudinal")
    if not (lateral or longitudinal):
        raise fail("action", "lateral or longitudinal actions (or both)", entry)
    core: dict[str, Any] = {"type": kind, "lateral": lateral, "longitudinal": longitudinal}
    if kind == "DiscreteMetaAction":
        core["target_speeds_mps"] = _target_speeds(act["target_speeds"])
        return core
    core["dynamical"] = as_bool(act, "dynamical", "action.dynamical")
    core["acceleration_range_mps2"] = _range(act, "acceleration_range", ACCELERATION_RANGE)
    core["steering_range_rad"] = _range(act, "steering_range", STEERING_RANGE)
    core["clip"] = as_bool(act, "clip", "action.clip")
    if kind == "ContinuousAction":
        speed_range = act["speed_range"]
        if speed_range is not None and len(speed_range) > 0:  # highway-env: `if speed_range`
            low, high = pair(speed_range, "action.speed_range")
            if low > high:
                raise fail("action.speed_range", "[min, max] with min <= max", speed_range)
            core["speed_range_mps"] = [low, high]
    else:
        core["actions_per_axis"] = as_int(
            act, "actions_per_axis", "action.actions_per_axis", 1, 1024
        )
    return core


def _target_speeds(speeds: Any) -> list[float]:
    if speeds is None:
        speeds = DISCRETE_META_ACTION_DEFAULTS["target_speeds"]
    ok = isinstance(speeds, (list, tuple)) and len(speeds) > 0
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in speeds)
    if not ok or not all(math.isfinite(v) for v in speeds):
        raise fail("action.target_speeds", "a non-empty list of finite speeds (m/s)", speeds)
    return [float(v) for v in speeds]


def _range(act: Mapping[str, Any], key: str, default: tuple[float, float]) -> list[float]:
    value = act[key]
    # highway-env: `acceleration_range if acceleration_range else ACCELERATION_RANGE`.
    if value is None or (isinstance(value, (list, tuple)) and len(value) == 0):
        value = default
    return pair(value, f"action.{key}")


def agent_action_space(core: Any) -> spaces.Space:
    """highway-env's ``ActionType.space()`` of one controlled vehicle."""
    if core.action_kind == "ContinuousAction":
        return spaces.Box(-1.0, 1.0, shape=(core.continuous_action_size,), dtype=np.float32)
    return spaces.Discrete(core.num_actions)


def action_space(core: Any, multi_agent: bool = False) -> spaces.Space:
    """highway-env's ``ActionType.space()`` of the core env's action type; with
    ``MultiAgentAction`` a Tuple of one per controlled vehicle."""
    if multi_agent:
        return spaces.Tuple([agent_action_space(core) for _ in range(core.agent_count)])
    return agent_action_space(core)


def _continuous_values(action: Any, path: str) -> tuple[list[float], bool]:
    values = np.asarray(action)
    if values.dtype.kind not in "fiu":
        raise ValueError(f"{path}: expected numbers, got {action!r}")
    # highway-env maps float32 values (its action space's dtype) in float32 arithmetic.
    return [float(v) for v in values.reshape(-1)], values.dtype == np.float32


def step_core(core: Any, action: Any, multi_agent: bool = False) -> tuple:
    """One decision of the core env with ``action`` as highway-env's action type takes it:
    one action, or with ``MultiAgentAction`` a tuple of one per controlled vehicle. A single
    action type moves only the first controlled vehicle, as highway-env's does."""
    if multi_agent:
        n = core.agent_count
        if not isinstance(action, (tuple, list)) or len(action) != n:
            raise ValueError(
                f"action: expected a tuple of {n} actions (MultiAgentAction), one per "
                f"controlled vehicle, got {action!r}"
            )
        actions = list(action)
    else:
        actions = [action]
    if core.action_kind != "ContinuousAction":
        return core.step_agents([int(a) for a in actions])
    flat: list[float] = []
    dtypes = set()
    for k, a in enumerate(actions):
        values, float32 = _continuous_values(a, f"action[{k}]" if multi_agent else "action")
        flat.extend(values)
        dtypes.add(float32)
    if len(dtypes) > 1:
        raise ValueError("action: every agent's action must have the same dtype")
    return core.step_continuous(flat, dtypes.pop())
