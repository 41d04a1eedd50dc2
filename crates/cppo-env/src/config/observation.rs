//! `[observation]`: the state matrix and the features appended to it.

use super::checks::check_positive;
use super::error::ConfigError;
use serde::{Deserialize, Serialize};

/// The observation (see `observation.rs` for the exact layout).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Rows of the state matrix, the ego's included. Default 9 (ego + 8).
    pub vehicles_count: usize,
    /// Prepend a presence column (1 for a real row, 0 for padding). Default true.
    pub presence: bool,
    /// Give the other rows' x, y, vx, vy relative to the ego. Default true.
    pub relative: bool,
    /// Append the goal (one-hot exit, one-hot lane) after the matrix. Default true.
    pub goal_features: bool,
    /// Append the fraction of the episode's time left (1 → 0). The time-out and the success
    /// reward's time term depend on the episode time, which the state matrix does not show;
    /// with this feature the state is Markov again (Pardo et al., "Time Limits in
    /// Reinforcement Learning", 2018), and trained policies time out less. Default true.
    pub time_feature: bool,
    /// Position normalisation range (m): x, y are divided by it. Default 50: lanes 4 m apart
    /// differ by 0.08 (values beyond 50 m are clipped; the ego starts within 60 m of the box).
    pub position_range_m: f64,
    /// Velocity normalisation range (m/s). Default 20.
    pub velocity_range_mps: f64,
    /// Clip normalised values to [−1, 1]. Default true.
    pub clip: bool,
    /// Vehicles farther than this (m) are not observed. Default 200 (highway-env).
    pub perception_distance_m: f64,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig {
            vehicles_count: 9,
            presence: true,
            relative: true,
            goal_features: true,
            time_feature: true,
            position_range_m: 50.0,
            velocity_range_mps: 20.0,
            clip: true,
            perception_distance_m: 200.0,
        }
    }
}

impl ObservationConfig {
    /// Check every field; the error names the first bad one (`observation.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=64).contains(&self.vehicles_count) {
            return Err(ConfigError::invalid(
                "observation.vehicles_count",
                "an integer in 1..=64",
                self.vehicles_count,
            ));
        }
        check_positive("observation.position_range_m", self.position_range_m)?;
        check_positive("observation.velocity_range_mps", self.velocity_range_mps)?;
        check_positive(
            "observation.perception_distance_m",
            self.perception_distance_m,
        )?;
        Ok(())
    }
}
