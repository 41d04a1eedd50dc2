//! `[simulation]`: time stepping and highway-env's bugs in the simulated world.

use super::error::ConfigError;
use cppo_sim::quirks::Quirks;
use serde::{Deserialize, Serialize};

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Physics frequency (Hz). Default 15, as highway-env and the paper.
    pub simulation_frequency_hz: u32,
    /// Decision frequency of the ego (Hz); must divide the simulation frequency.
    /// Default 1, as highway-env's intersection: with the paper's discount 0.9 per decision
    /// the effective horizon 1/(1−γ) = 10 decisions is then ~10 s, long enough to see that
    /// waiting for a gap pays; at 5 Hz it is 2 s, and trained policies never learned to
    /// yield (docs/EXPERIMENTS.md). The vehicle dynamics still run at 15 Hz.
    pub policy_frequency_hz: u32,
    /// Episode time limit (s); reaching it is a time-out. Default 30: a left turn from the
    /// farthest start is about 110 m, 12 s at 9 m/s, and the traffic is timed to meet the
    /// ego in the box, so yielding to one or two vehicles costs another 5–10 s.
    pub duration_s: f64,
    /// highway-env 1.12.1's bugs in the simulated world (the switches of
    /// [`cppo_sim::quirks`], one per bug). Default `"none"`: every switch off, the corrected
    /// behaviour. `"highway_env_1_12"` turns every switch on: the traffic, right-of-way
    /// regulation and collisions then behave exactly as highway-env's (the `highway_env`
    /// preset). A table picks switches by name, e.g.
    /// `quirks = { collision_early_crash = true }`; switches missing from a table are
    /// **off** (the task's default is the corrected behaviour). `"corrected"` = `"none"`.
    /// Written back as `"none"` / `"highway_env_1_12"`, or as the table of all switches.
    /// Two switches have no effect on this task: `observation_lane_axis_order` (the task
    /// builds its own observation, see `observation.rs`) and `arrival_any_exit` (the ego's
    /// success is the task's goal test, see `env.rs`).
    #[serde(with = "cppo_sim::quirks::by_name")]
    pub quirks: Quirks,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            simulation_frequency_hz: 15,
            policy_frequency_hz: 1,
            duration_s: 30.0,
            quirks: Quirks::corrected(),
        }
    }
}

impl SimulationConfig {
    /// Simulation frames per decision.
    pub fn frames_per_action(&self) -> u32 {
        self.simulation_frequency_hz / self.policy_frequency_hz
    }

    /// Decisions per episode before the time-out.
    pub fn max_policy_steps(&self) -> u32 {
        (self.duration_s * self.policy_frequency_hz as f64).ceil() as u32
    }

    /// Check every field; the error names the first bad one (`simulation.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.simulation_frequency_hz == 0 || self.simulation_frequency_hz > 1000 {
            return Err(ConfigError::invalid(
                "simulation.simulation_frequency_hz",
                "an integer in 1..=1000",
                self.simulation_frequency_hz,
            ));
        }
        if self.policy_frequency_hz == 0
            || self.policy_frequency_hz > self.simulation_frequency_hz
            || !self
                .simulation_frequency_hz
                .is_multiple_of(self.policy_frequency_hz)
        {
            return Err(ConfigError::invalid(
                "simulation.policy_frequency_hz",
                "a divisor of simulation.simulation_frequency_hz",
                self.policy_frequency_hz,
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 3600.0) {
            return Err(ConfigError::invalid(
                "simulation.duration_s",
                "a number in (0, 3600]",
                self.duration_s,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TaskConfig;

    #[test]
    fn quirks_parse_names_and_tables_and_round_trip() {
        let parse = |t: &str| {
            TaskConfig::from_toml_str(t, "<q>")
                .unwrap()
                .simulation
                .quirks
        };
        assert_eq!(
            parse("[simulation]\nquirks = \"highway_env_1_12\"\n"),
            Quirks::highway_env_1_12()
        );
        assert_eq!(
            parse("[simulation]\nquirks = \"none\"\n"),
            Quirks::corrected()
        );
        assert_eq!(
            parse("[simulation]\nquirks = \"corrected\"\n"),
            Quirks::corrected()
        );
        let mixed = Quirks {
            collision_early_crash: true,
            idm_desired_gap_unfloored: true,
            ..Quirks::corrected()
        };
        // Missing switches of a table are off; inline and standard tables alike.
        assert_eq!(
            parse("[simulation]\nquirks = { collision_early_crash = true, idm_desired_gap_unfloored = true }\n"),
            mixed
        );
        assert_eq!(
            parse("[simulation.quirks]\ncollision_early_crash = true\nidm_desired_gap_unfloored = true\n"),
            mixed
        );
        assert_eq!(parse("[simulation.quirks]\n"), Quirks::corrected());

        let mut c = TaskConfig::highway_env();
        c.simulation.quirks = mixed;
        let text = c.to_toml_string();
        assert_eq!(
            TaskConfig::from_toml_str(&text, "<rt>").unwrap(),
            c,
            "{text}"
        );
        let json = serde_json::to_string(&c).unwrap();
        assert_eq!(
            serde_json::from_str::<TaskConfig>(&json).unwrap(),
            c,
            "{json}"
        );
        // checkpoint.json stores the task as a JSON value (`env.extra.task`).
        let value = serde_json::json!({ "task": c });
        assert_eq!(
            serde_json::from_value::<TaskConfig>(value["task"].clone()).unwrap(),
            c
        );
        let json = serde_json::to_string(&TaskConfig::highway_env()).unwrap();
        assert_eq!(
            serde_json::from_str::<TaskConfig>(&json).unwrap(),
            TaskConfig::highway_env()
        );
    }

    #[test]
    fn bad_quirks_name_the_field() {
        for (text, detail) in [
            (
                "[simulation.quirks]\ncollision_eraly_crash = true\n",
                "unknown quirk `collision_eraly_crash`",
            ),
            ("[simulation]\nquirks = \"all\"\n", "\"highway_env_1_12\""),
            ("[simulation]\nquirks = 1\n", "invalid type"),
            ("[simulation]\nquirks = true\n", "invalid type"),
            (
                "[simulation]\nquirks = { collision_early_crash = 1 }\n",
                "invalid type",
            ),
        ] {
            let msg = TaskConfig::from_toml_str(text, "c.toml")
                .unwrap_err()
                .to_string();
            assert!(
                msg.contains("c.toml: field `simulation.quirks") && msg.contains(detail),
                "{text:?} -> {msg}"
            );
            assert!(!msg.contains('\n'), "one line: {msg}");
        }
    }
}
