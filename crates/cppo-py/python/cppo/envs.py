"""Gymnasium environments over the Rust simulator.

Seeding follows Gymnasium: ``reset(seed=s)`` starts a stream, and each later ``reset()``
plays the next episode of that stream. Episode 0 of a stream is reset with ``s`` itself, so
the episode seeds that ``cppo eval --failures`` and :func:`cppo.evaluate` report replay with
``env.reset(seed=that_seed)``; episode k > 0 uses ``cppo.follow_on_seed(s, k)``. Without any
seed the stream is drawn from the OS entropy, as Gymnasium does.
"""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from cppo import _core
from cppo.seeding import HIGHWAY_SEED_BITS, check_seed, core_reset

#: Keys of ``reset(options=...)`` for the task environment.
RESET_OPTIONS = ("vehicles", "goal_exit", "goal_lane", "start_lane")


class _SeedStream:
    """The Gymnasium seed stream of one environment (see the module docs)."""

    def __init__(self) -> None:
        self.seed: int | None = None
        self.episode = 0

    def next(self, seed: int | None, np_random: np.random.Generator) -> int:
        if seed is not None:
            self.seed, self.episode = seed, 0
        elif self.seed is None:
            self.seed, self.episode = int(np_random.integers(0, 2**63)), 0
        else:
            self.episode += 1
        return _core.follow_on_seed(self.seed, self.episode)


class _RustEnv(gym.Env):
    """What both environments share: render mode and frame size, the seed stream, and
    frames drawn by the Rust core (``self._core.render_rgb``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def _init_common(self, render_mode: str | None, width_px: int, height_px: int) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": self._core.policy_frequency_hz}
        self._size = (int(width_px), int(height_px))
        self._stream = _SeedStream()

    @property
    def config_toml(self) -> str:
        """The resolved config as TOML."""
        return self._core.config_toml()

    def _next_episode_seed(self, seed: Any) -> int:
        """Gymnasium's seeding (``super().reset``), then the seed of the episode to play."""
        seed = check_seed(seed)
        super().reset(seed=seed)
        return self._stream.next(seed, self.np_random)

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(*self._size)
        return None


class IntersectionEnv(_RustEnv):
    """The CPPO task: the ego starts on the south approach of the two-lane intersection and
    must reach its goal exit (west, north or east) through IDM/MOBIL traffic.

    Args:
        config: the task config — a dict with the sections and keys of ``configs/task.toml``
            (``{"traffic": {"vehicles": 6}}``; omitted keys keep their defaults), a path to a
            TOML file, or None for the defaults.
        render_mode: None or ``"rgb_array"`` (H×W×3 uint8 frames drawn by cppo-render).
        width_px, height_px: the size of rendered frames.

    Observation: ``Box`` of ``float32`` with the documented length (see
    :attr:`observation_spec`), in [-1, 1] when the observation is clipped (the default).
    Actions: ``Discrete(5)`` — 0 LANE_LEFT, 1 IDLE, 2 LANE_RIGHT, 3 FASTER, 4 SLOWER.
    ``reset(options=...)`` may fix, for one episode, ``vehicles`` (N_sv), ``goal_exit``
    ("west", "north", "east"), ``goal_lane`` and ``start_lane``. ``info`` holds the
    ``outcome`` (None, "success", "collision", "timeout" or "offroad"), every named reward
    term (``rewards``), ``n_sv``, ``n_car``, the episode time ``time_s`` and the ego's speed
    ``ego_speed_mps``.
    """

    def __init__(
        self,
        config: dict[str, Any] | str | None = None,
        render_mode: str | None = None,
        width_px: int = 600,
        height_px: int = 600,
    ) -> None:
        self._core = _core.TaskEnv(config)
        self._init_common(render_mode, width_px, height_px)
        bound = 1.0 if self._core.obs_clipped else np.inf
        self.observation_space = spaces.Box(
            -bound, bound, shape=(self._core.obs_dim,), dtype=np.float32
        )
        self.action_space = spaces.Discrete(_core.NUM_ACTIONS)

    @property
    def observation_spec(self) -> dict[str, Any]:
        """The machine-readable description of the observation (the ``observation`` entry
        saved beside every policy): length, matrix shape, columns, extra features, scaling."""
        return json.loads(self._core.observation_spec_json())

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        opts = dict(options or {})
        unknown = sorted(set(opts) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(
                f"reset options: unknown key {unknown[0]!r}, expected one of {list(RESET_OPTIONS)}"
            )
        episode_seed = self._next_episode_seed(seed)
        obs = self._core.reset(episode_seed, **opts)
        exit_name, lane = self._core.goal
        info = {
            "seed": episode_seed,
            "n_sv": self._core.vehicles_now,
            "goal_exit": exit_name,
            "goal_lane": lane,
        }
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return self._core.step(action)


class IntersectionStockEnv(_RustEnv):
    """highway-env 1.12.1's own ``intersection-v0``: one lane per direction, its spawning
    (initial vehicles, warm-up, challenger, one spawn attempt after every step), its
    ``Kinematics`` observation (15×7), its reward and its action set (``Discrete(3)``:
    SLOWER, IDLE, FASTER; 5 actions with ``{"action": {"lateral": True}}``), with
    highway-env's dynamics (every bug switch of ``quirks.rs`` on; ``{"quirks": "none"}``
    for the corrected simulator).

    The draws come from numpy's generator, ported to Rust bit for bit, seeded as Gymnasium
    seeds ``np_random``: ``reset(seed=s)`` plays highway-env's episode of ``reset(seed=s)``, and
    a later ``reset()`` goes on with the same generator. To re-create a recorded highway-env
    episode from its state use :meth:`reset_from_recording`. ``cppo/intersection-v0`` is the
    same env with highway-env's config dict instead of these typed keys.

    Args:
        config: a dict of intersection-v0 keys (``duration_s``, ``spawn_probability``,
            ``initial_vehicle_count``, ``destination``, ``action``, ``observation``, ...), a
            path to a TOML file, or None for intersection-v0's defaults.
        render_mode: None or ``"rgb_array"``.
    """

    def __init__(
        self,
        config: dict[str, Any] | str | None = None,
        render_mode: str | None = None,
        width_px: int = 600,
        height_px: int = 600,
    ) -> None:
        self._core = _core.StockEnv(config)
        self._init_common(render_mode, width_px, height_px)
        self._shape = tuple(self._core.obs_shape)
        bound = 1.0 if self._core.obs_clipped else np.inf
        self.observation_space = spaces.Box(-bound, bound, shape=self._shape, dtype=np.float32)
        self.action_space = spaces.Discrete(self._core.num_actions)
        self.action_names = list(self._core.action_names)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if options:
            raise ValueError(f"reset options: intersection-v0 takes none, got {sorted(options)}")
        seed = check_seed(seed, HIGHWAY_SEED_BITS)
        gym.Env.reset(self, seed=seed)
        obs = core_reset(self, seed).reshape(self._shape)
        return obs, {}

    def reset_from_recording(self, path: str) -> np.ndarray:
        """Re-create the initial state of a recorded highway-env episode (the JSON schema of
        ``crates/cppo-sim/tests/golden/episodes/``) and return its first observation; the
        recording's config holds for the episode (its action set and observation)."""
        return self._core.reset_from_recording(path).reshape(-1, self._shape[1])

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._core.step(action)
        return obs.reshape(-1, self._shape[1]), reward, terminated, truncated, info
