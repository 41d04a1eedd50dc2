//! `[traffic]`: the surrounding (IDM/MOBIL) vehicles: how many, where and how fast they
//! start, how they give way to each other, when wrecks are towed.

use super::checks::check_range;
use super::count_range::CountRange;
use super::error::ConfigError;
pub use cppo_sim::road::conflict_zone::YieldingRule;
use serde::{Deserialize, Serialize};

/// A duration in seconds where `null` (JSON's spelling of infinity) means never.
fn seconds_or_never<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// Default of [`TrafficConfig::tow_crashed_after_s`] (s): long enough that the crash is seen
/// (the vehicles stop, the ego must not drive into them), short next to a 30 s episode.
pub const DEFAULT_TOW_CRASHED_AFTER_S: f64 = 3.0;

/// Surrounding (IDM/MOBIL) traffic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrafficConfig {
    /// Number of surrounding vehicles N_sv per episode. Default 4.
    pub vehicles: CountRange,
    /// Whether some vehicles may also start on the south approach behind the ego.
    /// Default false (the paper's traffic comes from the other three arms).
    pub spawn_behind_ego: bool,
    /// Range of the initial (and target) speed of surrounding vehicles (m/s). Default [6, 9].
    pub speed_range_mps: [f64; 2],
    /// Each vehicle is placed so that it would reach the box this many seconds after the
    /// ego would at its start speed, drawn uniformly from this range (s). Default [−3, 3]:
    /// the vehicles actually meet the ego in the box.
    pub arrival_offset_range_s: [f64; 2],
    /// Minimum distance between two vehicles spawned on the same lane (m), at least
    /// [`MIN_SPAWN_SPACING_M`]. Default 15.
    pub min_spacing_m: f64,
    /// Range of the IDM velocity exponent δ (highway-env's randomize_behavior). Default [3.5, 4.5].
    pub delta_range: [f64; 2],
    /// Surrounding vehicles that crashed into each other are towed away (removed) this many
    /// seconds after the crash (s). highway-env keeps wrecks until the episode ends, and at
    /// N_sv ≥ 5 a wreck in the box then blocks every route through it: the ego can only time
    /// out, whatever it does. `inf` (the `highway_env` preset) keeps wrecks; JSON, which has
    /// no infinity, writes it as `null`. Default 3.
    #[serde(deserialize_with = "seconds_or_never")]
    pub tow_crashed_after_s: f64,
    /// How surrounding vehicles give way to each other at the box: `"highway_env"`
    /// (highway-env's regulation: the lower-priority vehicle of a predicted conflict yields
    /// for one regulation period; two surrounding vehicles crash in about 15 % of episodes
    /// at N_sv = 6) or `"first_come_first_served"` (a vehicle enters only once every earlier
    /// request on a conflicting lane has left the box: `cppo_sim::road::conflict_zone`).
    /// Pairs with the ego follow highway-env's rule either way. Default `"highway_env"`.
    pub yielding: YieldingRule,
}

impl Default for TrafficConfig {
    fn default() -> Self {
        TrafficConfig {
            vehicles: CountRange::Fixed(4),
            spawn_behind_ego: false,
            speed_range_mps: [6.0, 9.0],
            arrival_offset_range_s: [-3.0, 3.0],
            min_spacing_m: 15.0,
            delta_range: [3.5, 4.5],
            tow_crashed_after_s: DEFAULT_TOW_CRASHED_AFTER_S,
            yielding: YieldingRule::HighwayEnv,
        }
    }
}

/// Smallest `traffic.min_spacing_m` (m): the spawn search walks the 100 m approach in steps
/// of the spacing, and closer than a fifth of a vehicle length is a collision anyway.
pub const MIN_SPAWN_SPACING_M: f64 = 1.0;

/// Largest number of surrounding vehicles a scenario supports (three arms × lanes, several
/// vehicles per lane).
pub const MAX_SURROUNDING_VEHICLES: u32 = 24;

impl TrafficConfig {
    /// Check every field; the error names the first bad one (`traffic.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let (lo, hi) = self.vehicles.bounds();
        if lo > hi || hi > MAX_SURROUNDING_VEHICLES {
            return Err(ConfigError::invalid(
                "traffic.vehicles",
                &format!("a count or {{ min, max }} with min <= max <= {MAX_SURROUNDING_VEHICLES}"),
                self.vehicles,
            ));
        }
        check_range("traffic.speed_range_mps", self.speed_range_mps, 0.5, 20.0)?;
        check_range(
            "traffic.arrival_offset_range_s",
            self.arrival_offset_range_s,
            -60.0,
            60.0,
        )?;
        if !(self.min_spacing_m.is_finite() && self.min_spacing_m >= MIN_SPAWN_SPACING_M) {
            return Err(ConfigError::invalid(
                "traffic.min_spacing_m",
                &format!("a finite number >= {MIN_SPAWN_SPACING_M}"),
                self.min_spacing_m,
            ));
        }
        check_range("traffic.delta_range", self.delta_range, 0.5, 20.0)?;
        if self.tow_crashed_after_s.is_nan() || self.tow_crashed_after_s < 0.0 {
            return Err(ConfigError::invalid(
                "traffic.tow_crashed_after_s",
                "a number of seconds >= 0 (inf keeps wrecks)",
                self.tow_crashed_after_s,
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
    fn traffic_yielding_parses_round_trips_and_names_the_field() {
        assert_eq!(
            TaskConfig::default().traffic.yielding,
            YieldingRule::HighwayEnv
        );
        for (name, rule) in YieldingRule::NAMES
            .iter()
            .zip([YieldingRule::HighwayEnv, YieldingRule::FirstComeFirstServed])
        {
            let text = format!("[traffic]\nyielding = \"{name}\"\n");
            let c = TaskConfig::from_toml_str(&text, "c.toml").unwrap();
            assert_eq!(c.traffic.yielding, rule);
            let saved = c.to_toml_string();
            assert!(saved.contains(&format!("yielding = \"{name}\"")), "{saved}");
            assert_eq!(TaskConfig::from_toml_str(&saved, "task.toml").unwrap(), c);
        }
        let msg = TaskConfig::from_toml_str("[traffic]\nyielding = \"polite\"\n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("yielding") && !msg.contains('\n'), "{msg}");
        assert!(msg.contains("first_come_first_served"), "{msg}");
    }
}
