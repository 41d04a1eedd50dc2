//! `[scenario]`: the road layout.

use super::error::ConfigError;
use serde::{Deserialize, Serialize};

/// Road layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// Lanes per direction on every arm. Default 2 (the paper's bi-lane carriageways).
    pub lanes_per_direction: usize,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig {
            lanes_per_direction: 2,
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
        Ok(())
    }
}
