//! The statistics of one finished episode, as a batch, an evaluation or a caller's own loop
//! reports them.

use crate::outcome::Outcome;
use serde::{Deserialize, Serialize};

/// Statistics of one finished episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    pub env_index: usize,
    /// The seed the episode was reset with.
    pub seed: u64,
    /// Undiscounted sum of rewards.
    pub episode_return: f64,
    /// Decisions taken.
    pub length: u32,
    pub outcome: Outcome,
    pub n_car: u32,
    /// Surrounding vehicles at the start.
    pub n_sv: u32,
    /// Episode time at the end (s).
    pub time_s: f64,
}
