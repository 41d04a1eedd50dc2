//! `[scenario]`: the road layout.

use super::error::ConfigError;
use serde::{Deserialize, Serialize};

/// Road layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// Lanes per direction on every arm. Default 2 (the paper's bi-lane carriageways).
    pub lanes_per_direction: usize,
    /// Controlled vehicles, one per approach from the south: 1 (the paper's task) to 4. With
    /// more than 1, training drives them all with one shared policy
    /// (`cppo_env::multi_agent`); the single-agent env and its evaluation play agent 0
    /// alone.
    pub controlled_vehicles: usize,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig {
            lanes_per_direction: 2,
            controlled_vehicles: 1,
        }
    }
}

impl ScenarioConfig {
    /// Check every field; the error names the first bad one (`scenario.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=4).contains(&self.lanes_per_direction) {
            return Err(ConfigError::invalid(
                "scenario.lanes_per_direction",
                "an integer in 1..=4",
                self.lanes_per_direction,
            ));
        }
        if !(1..=4).contains(&self.controlled_vehicles) {
            return Err(ConfigError::invalid(
                "scenario.controlled_vehicles",
                "an integer in 1..=4 (one per approach)",
                self.controlled_vehicles,
            ));
        }
        Ok(())
    }
}
