"""highway-env's environments as drop-ins: ``gym.make("cppo/intersection-v0")`` where
highway-env users write ``gym.make("intersection-v0")``, with highway-env's config dict
(:mod:`cppo.highway.config`) and interface.

``cppo/IntersectionStock-v0`` stays: the same scenario with the core's typed config (keys with
units, ``duration_s``, ...) and its ``reset_from_recording``.
"""

from __future__ import annotations

from cppo.highway.intersection import IntersectionEnv

__all__ = ["IntersectionEnv"]
