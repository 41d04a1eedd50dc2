//! [`EpisodeFile::validate`]: everything the replay relies on, checked before it runs; the
//! first problem is returned, naming the field as a JSON path.

use crate::observation::Feature;
use std::path::Path;

use super::*;

impl EpisodeFile {
    /// Check everything the replay relies on; the first problem is returned.
    pub fn validate(&self, path: &Path) -> Result<(), EpisodeError> {
        let bad = |field: &str, expected: &str| Err(EpisodeError::invalid(path, field, expected));
        if self.format != EPISODE_FORMAT {
            return bad("format", &format!("\"{EPISODE_FORMAT}\""));
        }
        let c = &self.config;
        if c.simulation_frequency == 0 {
            return bad("config.simulation_frequency", "a positive number of Hz");
        }
        if c.policy_frequency == 0 || c.policy_frequency > c.simulation_frequency {
            return bad(
                "config.policy_frequency",
                "a positive number of Hz, at most simulation_frequency",
            );
        }
        if c.controlled_vehicles != 1 {
            return bad("config.controlled_vehicles", "1 (one ego)");
        }
        if c.manual_control {
            return bad("config.manual_control", "false");
        }
        if c.spawn_probability != 0.0 {
            return bad(
                "config.spawn_probability",
                "0 (spawns draw from the env RNG, which a replay from the state cannot reproduce)",
            );
        }
        for (field, x) in [
            ("config.duration", c.duration),
            ("config.collision_reward", c.collision_reward),
            ("config.high_speed_reward", c.high_speed_reward),
            ("config.arrived_reward", c.arrived_reward),
        ] {
            if !x.is_finite() {
                return bad(field, "a finite number");
            }
        }
        let [lo, hi] = c.reward_speed_range;
        if !(lo.is_finite() && hi.is_finite() && lo != hi) {
            return bad("config.reward_speed_range", "two finite, distinct speeds");
        }
        if c.normalize_reward && c.collision_reward == c.arrived_reward {
            return bad(
                "config.arrived_reward",
                "a value other than collision_reward (normalisation range)",
            );
        }
        if c.action.kind != "DiscreteMetaAction" {
            return bad("config.action.type", "\"DiscreteMetaAction\"");
        }
        if meta_action_names(c.action.lateral, c.action.longitudinal).is_empty() {
            return bad("config.action", "lateral or longitudinal actions");
        }
        let o = &c.observation;
        if o.kind != "Kinematics" {
            return bad("config.observation.type", "\"Kinematics\"");
        }
        if let Some(order) = &o.order {
            if order != "sorted" {
                return bad(
                    "config.observation.order",
                    "\"sorted\" (a shuffle draws from the env RNG)",
                );
            }
        }
        if o.vehicles_count == 0 || o.vehicles_count > MAX_OBSERVED_VEHICLES {
            return bad(
                "config.observation.vehicles_count",
                &format!("1 to {MAX_OBSERVED_VEHICLES}"),
            );
        }
        if let Some(features) = &o.features {
            for (k, f) in features.iter().enumerate() {
                // on_road is a layer of the OccupancyGrid, not a Kinematics feature.
                if Feature::from_name(f).is_none_or(|f| f == Feature::OnRoad) {
                    return bad(
                        &format!("config.observation.features[{k}]"),
                        "a Kinematics feature name",
                    );
                }
            }
        }
        if let Some(ranges) = &o.features_range {
            for (name, [lo, hi]) in ranges {
                if !(lo.is_finite() && hi.is_finite() && lo != hi) {
                    return bad(
                        &format!("config.observation.features_range.{name}"),
                        "finite, distinct [min, max]",
                    );
                }
            }
        }
        let r = &self.initial_state.road;
        if !(r.regulation_frequency.is_finite() && r.regulation_frequency > 0.0) {
            return bad(
                "initial_state.road.REGULATION_FREQUENCY",
                "a positive number of Hz",
            );
        }
        if !(r.yield_duration.is_finite() && r.yield_duration >= 0.0) {
            return bad(
                "initial_state.road.YIELD_DURATION",
                "a finite number of seconds >= 0",
            );
        }
        let e = &self.initial_state.env;
        if !e.time.is_finite() {
            return bad("initial_state.env.time", "a finite time");
        }
        // The replay adds one per frame to both counters.
        if e.steps > MAX_FRAME_COUNTER {
            return bad("initial_state.env.steps", "a frame count of at most 2^53");
        }
        if r.steps > MAX_FRAME_COUNTER {
            return bad("initial_state.road.steps", "a frame count of at most 2^53");
        }
        let names = meta_action_names(c.action.lateral, c.action.longitudinal);
        if self.actions.len() != self.steps.len() {
            return bad(
                "actions",
                &format!("one action per step ({} steps)", self.steps.len()),
            );
        }
        for (k, &a) in self.actions.iter().enumerate() {
            if a as usize >= names.len() {
                return bad(
                    &format!("actions[{k}]"),
                    &format!("an action index below {}", names.len()),
                );
            }
        }
        let frames = (c.simulation_frequency / c.policy_frequency) as usize;
        for (k, s) in self.steps.iter().enumerate() {
            if s.step != k {
                return bad(&format!("steps[{k}].step"), &format!("{k}"));
            }
            if s.action != self.actions[k] {
                return bad(
                    &format!("steps[{k}].action"),
                    &format!("actions[{k}] = {}", self.actions[k]),
                );
            }
            if let Some(name) = &s.action_name {
                let want = names[s.action as usize];
                if name != want {
                    return bad(
                        &format!("steps[{k}].action_name"),
                        &format!("{want:?}, the name of action {}", s.action),
                    );
                }
            }
            if s.frames.len() != frames {
                return bad(
                    &format!("steps[{k}].frames"),
                    &format!("{frames} frames per policy step"),
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::episode::load_episode;
    use std::path::Path;

    #[test]
    fn regression_on_road_was_accepted_as_a_kinematics_feature() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/golden/episodes/intersection_seed1000_arrived.json");
        let mut file = load_episode(&path).unwrap();
        file.validate(&path).unwrap();
        file.config.observation.features = Some(vec!["presence".into(), "on_road".into()]);
        let err = file.validate(&path).unwrap_err().to_string();
        assert!(err.contains("config.observation.features[1]"), "{err}");
    }
}
