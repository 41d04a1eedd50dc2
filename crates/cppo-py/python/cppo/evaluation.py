"""``cppo.evaluate``: the evaluation protocol of ``cppo eval`` from Python."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any, Callable, Union

import numpy as np

from cppo import _core

PolicyLike = Union[str, "os.PathLike[str]", _core.Policy, Callable[[np.ndarray], Any]]


def _batch_callable(fn: Callable[[np.ndarray], Any]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(obs [rows, dim])`` returning actions — an array, a list, or a tuple whose first
    item is the actions (Stable-Baselines3's ``predict`` returns ``(actions, state)``) — as
    a function returning an int64 array of ``rows`` actions."""

    def act(obs: np.ndarray) -> np.ndarray:
        out = fn(obs)
        if isinstance(out, tuple):
            out = out[0]
        actions = np.asarray(out)
        if actions.dtype.kind not in "iu":
            if actions.dtype.kind == "f" and np.all(np.mod(actions, 1) == 0):
                actions = actions.astype(np.int64)
            else:
                raise TypeError(
                    f"the policy must return integer actions, got dtype {actions.dtype}"
                )
        return np.ascontiguousarray(actions.reshape(-1), dtype=np.int64)

    return act


def evaluate(
    policy: PolicyLike,
    vehicles: Sequence[int] = (0, 1, 2, 3, 4, 5, 6),
    episodes: int = 200,
    seed: int = 0,
    config: dict[str, Any] | str | None = None,
    label: str | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Outcome rates of ``policy`` at each N_sv in ``vehicles``: ``episodes`` episodes per
    count, on evaluation seeds derived from ``seed`` that no training run uses — exactly the
    episodes of ``cppo eval --policy ... --seed SEED``.

    Args:
        policy: ``"rule"`` (the rule-based reference driver), ``"random"``, a policy
            directory, a :class:`cppo.Policy`, or any callable from an observation batch
            ``[rows, obs_dim]`` (float32) to ``rows`` actions — for example
            ``lambda obs: model.predict(obs, deterministic=True)`` for a Stable-Baselines3
            model. A callable sees observations only; it is called once per decision with
            every running episode of the current N_sv.
        vehicles: the N_sv values.
        episodes: episodes per N_sv.
        seed: evaluation seed.
        config: the task (a dict, a TOML path); by default a policy's own training task, the
            default task otherwise.
        label: the ``driver`` field of the report.
        threads: threads for a policy or driver (None: one per core, or
            ``RAYON_NUM_THREADS``); the report is the same for any count. A callable runs on
            the calling thread.

    Returns:
        The report of ``cppo eval --json``: ``driver``, ``seed``, ``rows`` (per N_sv:
        ``episodes``, ``success``, ``collision``, ``timeout``, ``offroad`` in %, their 95 %
        Wilson intervals ``*_ci``, ``mean_time_to_goal_s``, ``mean_return``) and
        ``failures`` (every failed episode with the seed that replays it).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)):
        raise TypeError(f"episodes: expected an integer, got {episodes!r}")
    if isinstance(vehicles, (int, np.integer)):
        vehicles = [int(vehicles)]
    counts = [int(v) for v in vehicles]
    if any(v < 0 for v in counts):
        raise ValueError(f"vehicles: expected counts >= 0, got {counts}")
    if episodes < 1:
        raise ValueError(f"episodes: expected at least 1, got {episodes}")
    target: Any = policy
    if not isinstance(policy, (str, os.PathLike, _core.Policy)) and callable(policy):
        target = _batch_callable(policy)
        if label is None:
            label = getattr(policy, "__qualname__", None) or type(policy).__name__
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)):
        raise TypeError(f"threads: expected an integer, got {threads!r}")
    text = _core.evaluate(target, counts, int(episodes), int(seed), config, label, threads)
    return json.loads(text)
