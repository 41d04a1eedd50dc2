//! `[ego]`: the ego vehicle's start, goal and actuator limits.

use super::checks::check_range;
use super::error::ConfigError;
use super::exit::Exit;
use super::lane_choice::LaneChoice;
use serde::{Deserialize, Serialize};

/// The ego vehicle: start, goal, actuator limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EgoConfig {
    /// Range of the start position along the south approach (m from its outer end; the
    /// approach is 100 m long and ends at the stop line). Default [40, 70]: 30–60 m before
    /// the box.
    pub start_s_range_m: [f64; 2],
    /// Start lane on the south approach. Default "random".
    pub start_lane: LaneChoice,
    /// Range of the initial speed (m/s). Default [6, 9].
    pub start_speed_range_mps: [f64; 2],
    /// Exits the goal is drawn from. Default all three (west = left turn, north, east).
    pub goal_exits: Vec<Exit>,
    /// Goal lane on the exit road. Default "random".
    pub goal_lane: LaneChoice,
    /// Whether success requires the goal lane (otherwise any lane of the goal exit). Default
    /// false: the paper's goal is a zone of an exit, and with the lane required greedy
    /// policies drove along the exit road without ever changing lanes (docs/EXPERIMENTS.md).
    pub require_goal_lane: bool,
    /// Acceleration bound of the ego (m/s²). Default 8 (the paper). `inf` = unbounded, as
    /// highway-env's MDPVehicle (the `highway_env` preset); JSON, which has no infinity,
    /// writes it as `null`.
    #[serde(deserialize_with = "accel_or_unbounded")]
    pub max_accel_mps2: f64,
    /// Steering bound of the ego (degrees). Default 45 (the paper); highway-env's
    /// MDPVehicle steers up to 60 (the `highway_env` preset).
    pub max_steering_deg: f64,
    /// Speeds (m/s) the FASTER / SLOWER meta-actions step through. Default [0, 4.5, 9]
    /// (highway-env's intersection).
    pub target_speeds_mps: Vec<f64>,
}

impl Default for EgoConfig {
    fn default() -> Self {
        EgoConfig {
            start_s_range_m: [40.0, 70.0],
            start_lane: LaneChoice::RANDOM,
            start_speed_range_mps: [6.0, 9.0],
            goal_exits: Exit::ALL.to_vec(),
            goal_lane: LaneChoice::RANDOM,
            require_goal_lane: false,
            max_accel_mps2: 8.0,
            max_steering_deg: 45.0,
            target_speeds_mps: vec![0.0, 4.5, 9.0],
        }
    }
}

/// highway-env's `ControlledVehicle.MAX_STEERING_ANGLE` (`np.pi / 3`) in degrees:
/// `60f64.to_radians()` is that double exactly.
pub const HIGHWAY_ENV_MAX_STEERING_DEG: f64 = 60.0;

/// A bound where `null` (JSON's spelling of infinity) means unbounded.
fn accel_or_unbounded<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

impl EgoConfig {
    /// Check every field; the error names the first bad one (`ego.…`). A fixed lane must lie
    /// below `lanes_per_direction` (`scenario.lanes_per_direction`, validated before).
    pub fn validate(&self, lanes_per_direction: usize) -> Result<(), ConfigError> {
        let n_lanes = lanes_per_direction as u8;
        check_range("ego.start_s_range_m", self.start_s_range_m, 0.0, 95.0)?;
        check_range(
            "ego.start_speed_range_mps",
            self.start_speed_range_mps,
            0.0,
            20.0,
        )?;
        if let LaneChoice::Fixed(l) = self.start_lane {
            if l >= n_lanes {
                return Err(ConfigError::invalid(
                    "ego.start_lane",
                    "\"random\" or a lane id below scenario.lanes_per_direction",
                    l,
                ));
            }
        }
        if let LaneChoice::Fixed(l) = self.goal_lane {
            if l >= n_lanes {
                return Err(ConfigError::invalid(
                    "ego.goal_lane",
                    "\"random\" or a lane id below scenario.lanes_per_direction",
                    l,
                ));
            }
        }
        if self.goal_exits.is_empty() {
            return Err(ConfigError::invalid(
                "ego.goal_exits",
                "a non-empty list of \"west\", \"north\", \"east\"",
                &self.goal_exits,
            ));
        }
        if self.max_accel_mps2.is_nan() || self.max_accel_mps2 <= 0.0 {
            return Err(ConfigError::invalid(
                "ego.max_accel_mps2",
                "a number > 0 (inf = unbounded)",
                self.max_accel_mps2,
            ));
        }
        if !(self.max_steering_deg.is_finite()
            && self.max_steering_deg > 0.0
            && self.max_steering_deg < 90.0)
        {
            return Err(ConfigError::invalid(
                "ego.max_steering_deg",
                "a number in (0, 90)",
                self.max_steering_deg,
            ));
        }
        if self.target_speeds_mps.len() < 2
            || self
                .target_speeds_mps
                .iter()
                .any(|v| !v.is_finite() || *v < 0.0 || *v > 40.0)
            || self.target_speeds_mps.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(ConfigError::invalid(
                "ego.target_speeds_mps",
                "at least two increasing speeds in [0, 40]",
                &self.target_speeds_mps,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::config::TaskConfig;

    #[test]
    fn max_accel_accepts_inf_but_not_nan_or_zero() {
        let c = TaskConfig::from_toml_str("[ego]\nmax_accel_mps2 = inf\n", "<a>").unwrap();
        assert_eq!(c.ego.max_accel_mps2, f64::INFINITY);
        for bad in ["nan", "0.0", "-inf"] {
            let msg =
                TaskConfig::from_toml_str(&format!("[ego]\nmax_accel_mps2 = {bad}\n"), "c.toml")
                    .unwrap_err()
                    .to_string();
            assert!(msg.contains("ego.max_accel_mps2"), "{bad} -> {msg}");
        }
    }
}
