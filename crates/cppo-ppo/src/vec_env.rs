//! The batched-environment interface the trainer drives, and its preallocated step buffers.
//!
//! A [`VecEnv`] holds `num_envs` independent copies of one task and steps them together.
//! Contract:
//!
//! * Observations are `f32`, flat, `obs_dim` per env, contiguous `[num_envs × obs_dim]`.
//! * Actions are discrete indices `0..num_actions`, one per env (no masking).
//! * **Auto-reset**: when an episode ends in `step` (terminated or truncated), the env resets
//!   that copy at once; `StepBuffers::obs` then holds the *first observation of the next
//!   episode*, and `StepBuffers::final_obs` holds the last observation of the finished one.
//!   The trainer bootstraps truncated episodes from `final_obs`.
//! * `terminated` = the MDP reached a terminal state (no bootstrap); `truncated` = the episode
//!   was cut by a time limit (bootstrap with the value of `final_obs`). If both hold,
//!   `terminated` wins.
//! * Each finished episode is reported once through [`StepBuffers::push_episode`] with its
//!   undiscounted return, its length in steps, and `episode_info_dim` task-defined numbers
//!   (for the intersection task: outcome code, N_car, ...; named by
//!   [`EnvDescription::episode_info`]).
//! * Determinism: `reset(seed)` followed by the same actions gives the same results. For
//!   bit-identical resume, the env serialises its whole state with [`VecEnv::save_state`].
//! * Groups (optional): an env that can hand out disjoint groups of consecutive copies
//!   ([`VecEnv::groups`]) lets the trainer run a whole rollout of each group on one thread,
//!   inference included, instead of one parallel phase per step. Stepping the groups must give
//!   exactly what stepping the whole batch gives.

use serde::{Deserialize, Serialize};

/// Error an environment reports from `reset`, `step` or `restore_state`.
#[derive(Debug, thiserror::Error)]
#[error("environment error: {message}")]
pub struct EnvError {
    /// What went wrong, naming the env and field where possible.
    pub message: String,
}

impl EnvError {
    /// An error with a message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// Which episode-info column holds a categorical outcome code, and the names of its codes.
///
/// With this, the trainer reports the share of finished episodes per outcome (for the
/// intersection task: success / collision / time-out / off-road rates).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutcomeField {
    /// Index into the episode-info vector; the value there is the code `0..names.len()`.
    pub info_index: usize,
    /// Name of each outcome code, e.g. `["success", "collision", "timeout", "offroad"]`.
    pub names: Vec<String>,
}

/// Self-description of an environment, stored in checkpoints so that a saved policy can be
/// checked against (and run outside) this project.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvDescription {
    /// Task name, e.g. `"CartPole-v1"`.
    pub name: String,
    /// Observation shape before flattening (its product is `obs_dim`), e.g. `[15, 7]`.
    pub obs_shape: Vec<usize>,
    /// Name of each discrete action, `num_actions` entries.
    pub action_names: Vec<String>,
    /// Name of each number in a finished episode's info vector (may be empty).
    pub episode_info: Vec<String>,
    /// Optional outcome column among `episode_info`.
    pub outcome: Option<OutcomeField>,
    /// Free-form task details (scenario parameters, observation feature names, ...).
    pub extra: serde_json::Value,
}

impl EnvDescription {
    /// Flattened observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_shape.iter().product()
    }

    /// Number of discrete actions.
    pub fn num_actions(&self) -> usize {
        self.action_names.len()
    }
}

/// Statistics of one finished episode (its info numbers live in [`StepBuffers`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeStats {
    /// Which env copy finished.
    pub env_index: usize,
    /// Undiscounted sum of rewards.
    pub episode_return: f64,
    /// Steps taken in the episode.
    pub length: u32,
}

/// Preallocated outputs of one [`VecEnv::step`]; the trainer owns one and reuses it.
#[derive(Clone, Debug)]
pub struct StepBuffers {
    num_envs: usize,
    obs_dim: usize,
    info_dim: usize,
    /// Next observations `[num_envs × obs_dim]` (after auto-reset).
    pub obs: Vec<f32>,
    /// Rewards `[num_envs]`.
    pub rewards: Vec<f32>,
    /// Episode reached a terminal state `[num_envs]`.
    pub terminated: Vec<bool>,
    /// Episode cut by a time limit `[num_envs]`.
    pub truncated: Vec<bool>,
    /// Last observation of the finished episode `[num_envs × obs_dim]`; meaningful only where
    /// `terminated || truncated`.
    pub final_obs: Vec<f32>,
    episodes: Vec<EpisodeStats>,
    episode_info: Vec<f64>,
}

impl StepBuffers {
    /// Buffers for `num_envs` envs with `obs_dim` features and `info_dim` episode-info numbers.
    pub fn new(num_envs: usize, obs_dim: usize, info_dim: usize) -> Self {
        Self {
            num_envs,
            obs_dim,
            info_dim,
            obs: vec![0.0; num_envs * obs_dim],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
            final_obs: vec![0.0; num_envs * obs_dim],
            episodes: Vec::with_capacity(num_envs),
            episode_info: Vec::with_capacity(num_envs * info_dim),
        }
    }

    /// Number of envs.
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Episode-info length.
    pub fn info_dim(&self) -> usize {
        self.info_dim
    }

    /// Forgets the finished episodes of the previous step (keeps capacity). Envs call this at
    /// the start of `step`.
    pub fn clear_episodes(&mut self) {
        self.episodes.clear();
        self.episode_info.clear();
    }

    /// Records a finished episode; `info` must have `info_dim` numbers.
    pub fn push_episode(&mut self, stats: EpisodeStats, info: &[f64]) {
        assert_eq!(info.len(), self.info_dim, "episode info length");
        self.episodes.push(stats);
        self.episode_info.extend_from_slice(info);
    }

    /// Episodes finished in the last step.
    pub fn episodes(&self) -> &[EpisodeStats] {
        &self.episodes
    }

    /// Info numbers of the `i`-th finished episode of the last step.
    pub fn episode_info(&self, i: usize) -> &[f64] {
        &self.episode_info[i * self.info_dim..(i + 1) * self.info_dim]
    }

    /// Observation row of env `i`.
    pub fn obs_row(&self, i: usize) -> &[f32] {
        &self.obs[i * self.obs_dim..(i + 1) * self.obs_dim]
    }
}

/// Consecutive copies `first_env .. first_env + num_envs` of a [`VecEnv`], stepped on their
/// own (see [`VecEnv::groups`]).
pub trait EnvGroup {
    /// Index of the group's first copy in the whole batch.
    fn first_env(&self) -> usize;
    /// Copies in the group.
    fn num_envs(&self) -> usize;
    /// [`VecEnv::step`] of the group's copies: one action per copy; `out` is sized for the
    /// group (row `j` is copy `first_env + j`), and its finished episodes carry the copy's index
    /// in the whole batch.
    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError>;
}

/// A batch of `num_envs` copies of one task, stepped together. See the module docs for the
/// auto-reset, termination and determinism contract.
pub trait VecEnv {
    /// Observation/action description, stored in checkpoints.
    fn description(&self) -> EnvDescription;
    /// Number of env copies.
    fn num_envs(&self) -> usize;
    /// Flattened observation length.
    fn obs_dim(&self) -> usize;
    /// Number of discrete actions.
    fn num_actions(&self) -> usize;
    /// Length of the info vector of a finished episode (default 0).
    fn episode_info_dim(&self) -> usize {
        0
    }
    /// Resets every copy from `seed` (copy `i` must get a distinct stream) and writes the first
    /// observations `[num_envs × obs_dim]`.
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError>;
    /// Applies one action per copy and fills `out` (calling `out.clear_episodes()` first).
    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError>;
    /// The copies as disjoint groups of `group_envs` consecutive copies (the last may be
    /// shorter), in order, which may be stepped on different threads at once; `None` (the
    /// default) for an env that only steps as a whole.
    fn groups(&mut self, _group_envs: usize) -> Option<Vec<Box<dyn EnvGroup + Send + '_>>> {
        None
    }
    /// Serialises the complete state (every copy, generators, running episode statistics), or
    /// `None` if the env cannot; then a resumed run restarts episodes and is not bit-identical.
    fn save_state(&self) -> Option<Vec<u8>> {
        None
    }
    /// Restores a state from [`VecEnv::save_state`].
    fn restore_state(&mut self, _state: &[u8]) -> Result<(), EnvError> {
        Err(EnvError::new(
            "this environment cannot restore a saved state",
        ))
    }
}
