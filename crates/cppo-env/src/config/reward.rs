//! `[reward]`: the reward design and the weights of its terms.

use super::checks::{check_finite_nonneg, check_positive};
use super::error::ConfigError;
use serde::{Deserialize, Serialize};

/// Which reward design is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// The paper's multi-term reward (section III-C) with the weights below.
    Cppo,
    /// highway-env's intersection reward: −5·collision + high-speed + arrived override, × on_road.
    HighwayEnv,
}

/// Reward weights. The paper gives the terms but no constants; see `reward.rs` for the
/// formulas and why these defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    pub kind: RewardKind,
    /// r_succ base. Default 1.0.
    pub success: f64,
    /// r_succ increase per vehicle of N_car. Default 0.1.
    pub success_per_car: f64,
    /// r_succ decrease per second of episode time T. Default 0.02.
    pub success_per_s: f64,
    /// Lower bound of r_succ. Default 0.5.
    pub success_min: f64,
    /// r_colli base penalty (positive number, subtracted). Default 2.0.
    pub collision: f64,
    /// r_colli increase per m/s of ego speed at the collision. Default 1.0.
    pub collision_per_mps: f64,
    /// r_colli increase per vehicle of N_car. Default 0.5.
    pub collision_per_car: f64,
    /// r_TO penalty (subtracted). Default 1.0.
    pub timeout: f64,
    /// r_OfR penalty (subtracted). Default 5.0.
    pub offroad: f64,
    /// r_LC penalty per lane-change action (subtracted). Default 0.
    pub lane_change: f64,
    /// r_l survival reward per decision. Default 0.
    pub survival: f64,
    /// Density-dependent speed term weight per decision. Default 0.05.
    pub speed: f64,
    /// Speed normalisation (m/s): the term uses v / this, clipped to [0, 1]. Default 9.
    pub speed_ref_mps: f64,
    /// Vehicles in the central area at which the speed term changes sign. Default 6.
    pub dense_traffic_vehicles: f64,
    /// Half size of the central area used by N_car and the speed term, beyond the box
    /// edge (m). Default 10.
    pub central_area_margin_m: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            kind: RewardKind::Cppo,
            success: 1.0,
            success_per_car: 0.1,
            success_per_s: 0.02,
            success_min: 0.5,
            collision: 2.0,
            collision_per_mps: 1.0,
            collision_per_car: 0.5,
            timeout: 1.0,
            offroad: 5.0,
            lane_change: 0.0,
            survival: 0.0,
            speed: 0.05,
            speed_ref_mps: 9.0,
            dense_traffic_vehicles: 6.0,
            central_area_margin_m: 10.0,
        }
    }
}

impl RewardConfig {
    /// Check every field; the error names the first bad one (`reward.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [
            ("reward.success", self.success),
            ("reward.success_per_car", self.success_per_car),
            ("reward.success_per_s", self.success_per_s),
            ("reward.success_min", self.success_min),
            ("reward.collision", self.collision),
            ("reward.collision_per_mps", self.collision_per_mps),
            ("reward.collision_per_car", self.collision_per_car),
            ("reward.timeout", self.timeout),
            ("reward.offroad", self.offroad),
            ("reward.lane_change", self.lane_change),
            ("reward.survival", self.survival),
            ("reward.speed", self.speed),
            ("reward.central_area_margin_m", self.central_area_margin_m),
        ] {
            check_finite_nonneg(name, v)?;
        }
        check_positive("reward.speed_ref_mps", self.speed_ref_mps)?;
        check_positive("reward.dense_traffic_vehicles", self.dense_traffic_vehicles)?;
        Ok(())
    }
}
