"""Reset seeds: their check, and the seeding of the core's numpy generator as Gymnasium seeds
``np_random`` (the highway-env environments)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def check_seed(seed: Any, bits: int = 64) -> int | None:
    """A reset seed: None or an integer in [0, 2**bits) (TypeError / ValueError otherwise)."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed: expected an integer or None, got {seed!r}")
    if not 0 <= int(seed) < 2**bits:
        raise ValueError(f"seed: expected an integer in [0, 2**{bits}), got {seed}")
    return int(seed)


# numpy's SeedSequence takes any non-negative integer; the core takes 128 bits, as much entropy
# as Gymnasium draws from the OS.
HIGHWAY_SEED_BITS = 128


def core_reset(env: gym.Env, seed: int | None) -> np.ndarray:
    """Reset ``env._core`` as highway-env resets: its generator is Gymnasium's ``np_random``
    (``Generator(PCG64(SeedSequence(seed)))``), seeded by ``reset(seed=s)``, drawn from the OS
    by the first ``reset()`` without one (the entropy Gymnasium drew for ``env.np_random``),
    and going on from episode to episode otherwise. Call after ``gym.Env.reset(seed=seed)``."""
    if seed is None and getattr(env, "_core_seeded", False):
        return env._core.reset(None)
    if seed is None:
        seed = env.np_random_seed
        if seed is None or seed < 0:  # np_random was set by hand: fresh entropy
            seed = int(np.random.SeedSequence().entropy)
    env._core_seeded = True
    return env._core.reset(seed)
