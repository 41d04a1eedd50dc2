"""The checks every part of a highway-env config goes through: one ``ValueError`` format that
names the key, what is allowed and what was given, and one warning per set of keys that
highway-env would ignore."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

# Keys an entry may carry without a warning: `type`; `flatten`, which highway-env's own
# intersection defaults pass to Kinematics, and `target_speeds`, which intersection-v1's pass
# to ContinuousAction (both ignore them).
QUIET_EXTRA_KEYS = {"type", "flatten", "target_speeds"}

_warned: set[tuple[str, ...]] = set()


def fail(key: str, allowed: str, got: Any) -> ValueError:
    return ValueError(f"config[{key}]: expected {allowed}, got {got!r}")


def as_bool(config: Mapping[str, Any], key: str, path: str) -> bool:
    value = config[key]
    if not isinstance(value, (bool, int)) or isinstance(value, float):
        raise fail(path, "a bool", value)
    return bool(value)


def as_number(config: Mapping[str, Any], key: str, path: str, lo=-math.inf, hi=math.inf) -> float:
    value = config[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail(path, "a number", value)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise fail(path, f"a finite number in [{lo}, {hi}]", value)
    return float(value)


def as_int(config: Mapping[str, Any], key: str, path: str, lo: int, hi: int) -> int:
    value = config[key]
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise fail(path, f"an integer in [{lo}, {hi}]", value)
    return int(value)


def pair(value: Any, path: str) -> list[float]:
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not all(math.isfinite(v) for v in value):
        raise fail(path, "[low, high] with two finite numbers", value)
    return [float(value[0]), float(value[1])]


def warn_ignored(where: str, keys: list[str]) -> None:
    """Warn once per (entry, keys) that highway-env ignores ``keys``."""
    if not keys:
        return
    token = (where, *sorted(keys))
    if token not in _warned:
        _warned.add(token)
        warnings.warn(
            f"{where}: ignoring {sorted(keys)}, as highway-env does (not keys of this entry)",
            UserWarning,
            stacklevel=5,
        )


def kind_of(entry: Any, path: str, kinds: Mapping[str, str | None]) -> str:
    """The ``type`` of an observation or action entry; a ``ValueError`` for an unknown type,
    and for one highway-env accepts that this package cannot honour (with the reason)."""
    if not isinstance(entry, Mapping):
        raise fail(path, "a dict with a 'type' key", entry)
    kind = entry.get("type")
    if kind not in kinds:
        raise fail(f"{path}.type", f"one of {sorted(kinds)}", kind)
    why = kinds[kind]
    if why is not None:
        raise ValueError(f"config[{path}.type] = {kind!r}: highway-env accepts it, but {why}")
    return kind


def multi_agent_entry(entry: Any, path: str, multi_type: str, inner_key: str) -> tuple[Any, bool]:
    """The per-agent entry of ``config[path]`` and whether it is wrapped in ``multi_type``
    (``MultiAgentObservation`` / ``MultiAgentAction``, whose ``inner_key`` holds the
    per-agent type's entry)."""
    if not (isinstance(entry, Mapping) and entry.get("type") == multi_type):
        return entry, False
    if inner_key not in entry:
        # highway-env: TypeError, a missing positional argument of the class.
        raise fail(path, f"a {multi_type} entry with its {inner_key!r}", entry)
    extra = [k for k in entry if k not in (inner_key, "type")]
    warn_ignored(f"config['{path}']", extra)
    inner = entry[inner_key]
    if isinstance(inner, Mapping) and inner.get("type") == multi_type:
        raise fail(f"{path}.{inner_key}.type", f"a per-agent type, not {multi_type}", multi_type)
    return inner, True
