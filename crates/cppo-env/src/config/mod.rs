//! The task's typed configuration: every field has a documented default and unit, unknown
//! keys are rejected, and [`TaskConfig::validate`] names the first bad field.
//!
//! A config is TOML; any omitted section or key takes its default, so an empty file is
//! the default task. Presets: [`TaskConfig::default`] (the CPPO task, goal features on),
//! [`TaskConfig::paper`] (the paper's bare state matrix), [`TaskConfig::highway_env`]
//! (highway-env's dynamics, behaviour and reward exactly: every quirk on, wrecks kept, the
//! ego's acceleration unbounded) and [`TaskConfig::highway_env_reward`] (highway-env's
//! reward on the corrected simulator).
//!
//! One file per section (`scenario.rs`, `simulation.rs`, `ego.rs`, `traffic.rs`,
//! `observation.rs`, `reward.rs`), each with its own `validate` whose errors name the full
//! field path (`ego.max_steering_deg`); [`TaskConfig::validate`] calls them in that order. The
//! value types ([`CountRange`], [`LaneChoice`], [`Exit`]), [`ConfigError`] and the shared checks
//! have files of their own.

mod checks;
mod count_range;
mod ego;
mod error;
mod exit;
mod lane_choice;
mod observation;
mod reward;
mod scenario;
mod simulation;
mod traffic;

pub use count_range::CountRange;
pub use ego::{EgoConfig, HIGHWAY_ENV_MAX_STEERING_DEG};
pub use error::ConfigError;
pub use exit::Exit;
pub use lane_choice::{LaneChoice, RandomTag};
pub use observation::ObservationConfig;
pub use reward::{RewardConfig, RewardKind};
pub use scenario::ScenarioConfig;
pub use simulation::SimulationConfig;
pub use traffic::{
    TrafficConfig, YieldingRule, DEFAULT_TOW_CRASHED_AFTER_S, MAX_SURROUNDING_VEHICLES,
    MIN_SPAWN_SPACING_M,
};

use cppo_sim::quirks::Quirks;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The whole task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    pub scenario: ScenarioConfig,
    pub simulation: SimulationConfig,
    pub ego: EgoConfig,
    pub traffic: TrafficConfig,
    pub observation: ObservationConfig,
    pub reward: RewardConfig,
}

// The TOML error formatter lives in `cppo_io::toml_error`, shared by every config kind; it is
// re-exported here for the Python binding's stock-environment config.
pub use cppo_io::toml_error::{line_column, one_line};

impl TaskConfig {
    /// The paper's bare observation: absolute [x, y, vx, vy, sin h, cos h] rows, no presence
    /// column, no goal features (the policy cannot tell where to go).
    pub fn paper() -> TaskConfig {
        let mut c = TaskConfig::default();
        c.observation.presence = false;
        c.observation.relative = false;
        c.observation.goal_features = false;
        c
    }

    /// highway-env's dynamics and behaviour on the CPPO scenario, exactly: every quirk of
    /// highway-env 1.12.1 on (`simulation.quirks = "highway_env_1_12"`), wrecks kept until
    /// the episode ends (`traffic.tow_crashed_after_s = inf`), the ego's acceleration
    /// unbounded and its steering bounded at 60° as highway-env's MDPVehicle
    /// (`ego.max_accel_mps2 = inf`, `ego.max_steering_deg = 60`) and highway-env's
    /// intersection reward (`reward.kind = "highway_env"`). `configs/highway_env.toml`.
    pub fn highway_env() -> TaskConfig {
        let mut c = TaskConfig::highway_env_reward();
        c.simulation.quirks = Quirks::highway_env_1_12();
        c.ego.max_accel_mps2 = f64::INFINITY;
        c.ego.max_steering_deg = HIGHWAY_ENV_MAX_STEERING_DEG;
        c
    }

    /// highway-env's own intersection reward on the corrected simulator (every other key at
    /// its default), wrecks kept as highway-env keeps them. `configs/highway_env_reward.toml`.
    pub fn highway_env_reward() -> TaskConfig {
        let mut c = TaskConfig::default();
        c.reward.kind = RewardKind::HighwayEnv;
        c.traffic.tow_crashed_after_s = f64::INFINITY;
        c
    }

    /// The preset names [`TaskConfig::preset`] knows (`cppo` is also `default`).
    pub const PRESETS: [&'static str; 4] =
        ["default", "paper", "highway_env", "highway_env_reward"];

    /// A preset by name: `default` (or `cppo`), `paper`, `highway_env` or
    /// `highway_env_reward`.
    pub fn preset(name: &str) -> Option<TaskConfig> {
        match name {
            "default" | "cppo" => Some(TaskConfig::default()),
            "paper" => Some(TaskConfig::paper()),
            "highway_env" => Some(TaskConfig::highway_env()),
            "highway_env_reward" => Some(TaskConfig::highway_env_reward()),
            _ => None,
        }
    }

    /// Parse TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<TaskConfig, ConfigError> {
        // The path of the bad field (`simulation.duration_s`), line and column.
        let cfg: TaskConfig = cppo_io::toml_error::parse(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate().map_err(|e| e.in_file(origin))?;
        Ok(cfg)
    }

    /// Read and validate a TOML config file.
    pub fn from_toml_file(path: &Path) -> Result<TaskConfig, ConfigError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: origin.clone(),
            source,
        })?;
        TaskConfig::from_toml_str(&text, &origin)
    }

    /// The resolved config as TOML (saved beside every checkpoint and result).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a TaskConfig always serializes")
    }

    /// Check every field, section by section (each section's own `validate`); the error
    /// names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.scenario.validate()?;
        self.simulation.validate()?;
        self.ego.validate(self.scenario.lanes_per_direction)?;
        self.traffic.validate()?;
        self.observation.validate()?;
        self.reward.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_toml_is_the_default() {
        let c = TaskConfig::from_toml_str("", "<empty>").unwrap();
        assert_eq!(c, TaskConfig::default());
    }

    #[test]
    fn default_round_trips_through_toml() {
        for c in TaskConfig::PRESETS.map(|n| TaskConfig::preset(n).unwrap()) {
            let text = c.to_toml_string();
            assert_eq!(TaskConfig::from_toml_str(&text, "<rt>").unwrap(), c);
        }
    }

    #[test]
    fn presets_round_trip_through_json() {
        // The task is stored in checkpoint.json; `inf` must survive JSON's lack of infinity.
        for c in TaskConfig::PRESETS.map(|n| TaskConfig::preset(n).unwrap()) {
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<TaskConfig>(&json).unwrap(), c);
        }
    }

    #[test]
    fn highway_env_preset_is_highway_envs_dynamics_and_reward() {
        let c = TaskConfig::highway_env();
        assert_eq!(c.simulation.quirks, Quirks::highway_env_1_12());
        assert_eq!(c.ego.max_accel_mps2, f64::INFINITY);
        // Regression: the preset once kept the task's 45° bound, and its episodes did not
        // replay in highway-env (the ego's steering saturated earlier).
        assert_eq!(
            c.ego.max_steering_deg.to_radians(),
            cppo_sim::vehicle::VehicleParams::HIGHWAY_ENV.max_steering_rad
        );
        assert_eq!(c.traffic.tow_crashed_after_s, f64::INFINITY);
        assert_eq!(c.reward.kind, RewardKind::HighwayEnv);
        c.validate().unwrap();
        let r = TaskConfig::highway_env_reward();
        assert_eq!(r.simulation.quirks, Quirks::corrected());
        assert_eq!(r.ego.max_accel_mps2, EgoConfig::default().max_accel_mps2);
        assert_eq!(r.reward.kind, RewardKind::HighwayEnv);
        let text = c.to_toml_string();
        assert!(text.contains("quirks = \"highway_env_1_12\""), "{text}");
        assert!(text.contains("max_accel_mps2 = inf"), "{text}");
        let json = serde_json::to_value(&c).unwrap();
        assert_eq!(json["simulation"]["quirks"], "highway_env_1_12");
        assert!(json["ego"]["max_accel_mps2"].is_null());
        assert!(TaskConfig::default()
            .to_toml_string()
            .contains("quirks = \"none\""));
    }

    #[test]
    fn counts_and_lane_choices_parse_both_forms() {
        let c = TaskConfig::from_toml_str(
            "[traffic]\nvehicles = { min = 0, max = 6 }\n[ego]\nstart_lane = 1\ngoal_lane = \"random\"\n",
            "<t>",
        )
        .unwrap();
        assert_eq!(c.traffic.vehicles, CountRange::Range { min: 0, max: 6 });
        assert_eq!(c.ego.start_lane, LaneChoice::Fixed(1));
        assert_eq!(c.ego.goal_lane, LaneChoice::RANDOM);
    }

    #[test]
    fn unknown_key_is_rejected_with_its_name() {
        let err = TaskConfig::from_toml_str("[ego]\nmax_acel_mps2 = 3\n", "f.toml").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("f.toml") && msg.contains("max_acel_mps2"),
            "{msg}"
        );
    }

    #[test]
    fn bad_values_name_the_field() {
        let cases = [
            (
                "[simulation]\npolicy_frequency_hz = 4\n",
                "simulation.policy_frequency_hz",
            ),
            ("[ego]\nstart_lane = 2\n", "ego.start_lane"),
            (
                "[traffic]\nvehicles = { min = 5, max = 2 }\n",
                "traffic.vehicles",
            ),
            ("[reward]\ncollision = -1.0\n", "reward.collision"),
            ("[ego]\nmax_steering_deg = nan\n", "ego.max_steering_deg"),
            ("[ego]\ngoal_exits = []\n", "ego.goal_exits"),
            (
                "[traffic]\ntow_crashed_after_s = -1.0\n",
                "traffic.tow_crashed_after_s",
            ),
        ];
        for (text, field) in cases {
            let msg = TaskConfig::from_toml_str(text, "c.toml")
                .unwrap_err()
                .to_string();
            assert!(msg.contains(field), "{text:?} -> {msg}");
        }
    }

    #[test]
    fn wrong_type_is_a_parse_error() {
        let msg = TaskConfig::from_toml_str("[simulation]\nduration_s = \"long\"\n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("c.toml"), "{msg}");
    }
}
