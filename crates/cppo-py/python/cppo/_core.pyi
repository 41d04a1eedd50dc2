"""Type stubs of the Rust extension module ``cppo._core`` (see ``crates/cppo-py/src``)."""

from os import PathLike
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

__version__: str
NUM_ACTIONS: int
ACTION_NAMES: list[str]
OUTCOME_NAMES: list[str]
REWARD_TERM_NAMES: list[str]
MAX_SURROUNDING_VEHICLES: int

ConfigLike = dict[str, Any] | str | PathLike[str] | None

def follow_on_seed(seed: int, episode: int) -> int:
    """The seed of episode ``episode`` of a single environment first reset with ``seed``
    (episode 0 is ``seed`` itself)."""

def default_task_toml(preset: str = "default") -> str:
    """A task preset (``default``, ``paper``, ``highway_env``, ``highway_env_reward``) as
    TOML."""

def rust_single_env_rate(n_sv: int, decisions: int) -> float: ...
def rust_batched_rate(num_envs: int, n_sv: int, decisions: int, num_threads: int) -> float: ...
def rust_stock_env_rate(steps: int) -> float: ...
def _panic_for_tests() -> None: ...

class TaskEnv:
    """One CPPO task environment, reset with explicit seeds."""

    def __init__(self, config: ConfigLike = None) -> None: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def obs_clipped(self) -> bool: ...
    @property
    def episode_seed(self) -> int: ...
    @property
    def policy_frequency_hz(self) -> int: ...
    @property
    def goal(self) -> tuple[str, int]: ...
    @property
    def vehicles_now(self) -> int: ...
    def observation_spec_json(self) -> str: ...
    def config_toml(self) -> str: ...
    def reset(
        self,
        seed: int,
        vehicles: int | None = None,
        goal_exit: str | None = None,
        goal_lane: int | None = None,
        start_lane: int | None = None,
    ) -> npt.NDArray[np.float32]: ...
    def step(
        self, action: int
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...
    def render_rgb(self, width_px: int = 600, height_px: int = 600) -> npt.NDArray[np.uint8]: ...

class StockEnv:
    """highway-env's intersection-v0, reset with explicit seeds."""

    def __init__(self, config: ConfigLike = None) -> None: ...
    @property
    def obs_shape(self) -> tuple[int, int]: ...
    @property
    def num_actions(self) -> int: ...
    @property
    def action_names(self) -> list[str]: ...
    @property
    def policy_frequency_hz(self) -> int: ...
    @property
    def obs_clipped(self) -> bool: ...
    def config_toml(self) -> str: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def reset_from_recording(self, path: str | PathLike[str]) -> npt.NDArray[np.float32]: ...
    def step(
        self, action: int
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...
    def render_rgb(self, width_px: int = 600, height_px: int = 600) -> npt.NDArray[np.uint8]: ...

class BatchedEnv:
    """M task environments with same-step autoreset; the properties are NumPy views of the
    Rust buffers, overwritten by every step."""

    def __init__(
        self, num_envs: int, config: ConfigLike = None, num_threads: int | None = None
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def obs_clipped(self) -> bool: ...
    def reset(self, seeds: list[int], vehicles: int | None = None) -> None: ...
    def step(self, actions: Any) -> None: ...
    def episode_seed(self, i: int) -> int: ...
    @property
    def obs(self) -> npt.NDArray[np.float32]: ...
    @property
    def final_obs(self) -> npt.NDArray[np.float32]: ...
    @property
    def rewards(self) -> npt.NDArray[np.float64]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def outcome(self) -> npt.NDArray[np.int8]: ...
    @property
    def n_sv(self) -> npt.NDArray[np.uint32]: ...
    @property
    def time_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def ego_speed_mps(self) -> npt.NDArray[np.float64]: ...
    @property
    def reward_terms(self) -> npt.NDArray[np.float64]: ...
    @property
    def episode_return(self) -> npt.NDArray[np.float64]: ...
    @property
    def episode_length(self) -> npt.NDArray[np.uint32]: ...

class Policy:
    """A trained policy: the actor of a checkpoint directory and its training task."""

    @staticmethod
    def load(directory: str | PathLike[str], seed: int = 0) -> Policy:
        """Load the policy in ``directory`` (``runs/<run>/pi3``); ``seed`` seeds sampling."""
    @property
    def obs_dim(self) -> int: ...
    @property
    def num_actions(self) -> int: ...
    @property
    def directory(self) -> str: ...
    def task_toml(self) -> str: ...
    def observation_spec_json(self) -> str | None: ...
    def act(self, obs: npt.ArrayLike, deterministic: bool = True) -> npt.NDArray[np.int64]:
        """Actions for ``[obs_dim]`` or ``[rows, obs_dim]`` observations (int64)."""
    def state_dict(self) -> dict[str, npt.NDArray[np.float32]]:
        """The actor's weights under their PyTorch names (``actor.0.weight``, ...)."""

def evaluate(
    policy: str | PathLike[str] | Policy | Callable[[npt.NDArray[np.float32]], Any],
    vehicles: list[int],
    episodes: int,
    seed: int,
    config: ConfigLike = None,
    label: str | None = None,
    threads: int | None = None,
) -> str:
    """The ``cppo eval --json`` report, as JSON text."""

def train(
    out: str | PathLike[str],
    method: str | None = None,
    config: str | PathLike[str] | None = None,
    overrides: dict[str, Any] | None = None,
    seed: int | None = None,
    quick: bool = False,
    max_updates: int | None = None,
    resume: bool = False,
    progress: Callable[[dict[str, Any]], None] | None = None,
    threads: int | None = None,
) -> str:
    """Train into ``out``; the run summary as JSON text."""

def resolved_experiment_toml(
    method: str | None = None,
    config: str | PathLike[str] | None = None,
    overrides: dict[str, Any] | None = None,
    quick: bool = False,
    seed: int | None = None,
) -> str: ...
