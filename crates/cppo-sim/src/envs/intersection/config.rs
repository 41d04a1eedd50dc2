//! `IntersectionEnv.default_config()` as a typed config: highway-env's keys with units
//! appended, intersection-v0's defaults, and a `validate()` that names the bad field.

use super::reward::IntersectionRewardParams;
use crate::action::{
    ActionKind, ContinuousActionConfig, DEFAULT_ACTIONS_PER_AXIS, MAX_ACTIONS_PER_AXIS,
};
use crate::episode::{meta_action_names, EpisodeConfig};
use crate::observation::lidar::LidarConfig;
use crate::observation::occupancy_grid::OccupancyGridConfig;
use crate::observation::time_to_collision::TimeToCollisionConfig;
use crate::observation::{
    Feature, KinematicsConfig, ObservationKind, ObservationOrder, DEFAULT_PERCEPTION_DISTANCE_M,
};
use crate::quirks::Quirks;
use crate::road::regulation::RegulationParams;
use crate::vehicle::behavior::NeighbourSearch;
use crate::vehicle::controller::MetaAction;
use crate::world::SimParams;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// intersection-v0's ego target speeds (m/s).
pub const DEFAULT_TARGET_SPEEDS_MPS: [f64; 3] = [0.0, 4.5, 9.0];
/// Largest accepted `initial_vehicle_count` (at most ~30 vehicles fit the approaches
/// with 15 m spacing; the rest are rejected anyway).
pub const MAX_INITIAL_VEHICLE_COUNT: u32 = 10_000;
/// Largest accepted `simulation_frequency_hz`.
pub const MAX_SIMULATION_FREQUENCY_HZ: u32 = 1000;
/// Largest accepted number of observation rows / features / target speeds.
pub const MAX_OBSERVED_VEHICLES: usize = crate::episode::MAX_OBSERVED_VEHICLES;
pub const MAX_FEATURES: usize = 64;
pub const MAX_TARGET_SPEEDS: usize = 64;
/// Largest accepted `controlled_vehicles` (agent k starts on approach k mod 4, so beyond 4
/// agents share approaches).
pub const MAX_CONTROLLED_VEHICLES: u32 = 16;

/// `config["action"]`: highway-env's action type and its keyword arguments (the keys of
/// every type side by side; each type reads its own). intersection-v0: `DiscreteMetaAction`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionActionConfig {
    /// `"type"`: `DiscreteMetaAction`, `ContinuousAction` or `DiscreteAction` (the last two
    /// on a plain commanded `Vehicle`, or with `dynamical` on a `BicycleVehicle`).
    #[serde(rename = "type")]
    pub kind: ActionKind,
    /// Meta-actions: LANE_LEFT / LANE_RIGHT; continuous: the steering axis.
    /// intersection-v0: false.
    pub lateral: bool,
    /// Meta-actions: SLOWER / FASTER; continuous: the throttle axis. intersection-v0: true.
    pub longitudinal: bool,
    /// `DiscreteMetaAction`: the ego's discrete target speeds (m/s). intersection-v0:
    /// [0, 4.5, 9].
    pub target_speeds_mps: Vec<f64>,
    /// Continuous types: accelerations at −1 and +1 (m/s²). [−5, 5].
    pub acceleration_range_mps2: [f64; 2],
    /// Continuous types: steering angles at −1 and +1 (rad). [−π/4, π/4].
    pub steering_range_rad: [f64; 2],
    /// `ContinuousAction`: the ego's speed guard [MIN_SPEED, MAX_SPEED] (m/s); `None` keeps
    /// ±40.
    pub speed_range_mps: Option<[f64; 2]>,
    /// Continuous types: clip actions to [−1, 1]. true.
    pub clip: bool,
    /// `DiscreteAction`: values per axis. 3.
    pub actions_per_axis: usize,
    /// Continuous types: the controlled vehicles are highway-env's dynamical
    /// `BicycleVehicle` (tyre slip, RK4) instead of the kinematic `Vehicle`.
    /// intersection-v0: false; intersection-v1: true.
    pub dynamical: bool,
}

impl Default for IntersectionActionConfig {
    fn default() -> Self {
        let continuous = ContinuousActionConfig::default();
        IntersectionActionConfig {
            kind: ActionKind::DiscreteMetaAction,
            lateral: false,
            longitudinal: true,
            target_speeds_mps: DEFAULT_TARGET_SPEEDS_MPS.to_vec(),
            acceleration_range_mps2: continuous.acceleration_range_mps2,
            steering_range_rad: continuous.steering_range_rad,
            speed_range_mps: None,
            clip: true,
            actions_per_axis: DEFAULT_ACTIONS_PER_AXIS,
            dynamical: false,
        }
    }
}

impl IntersectionActionConfig {
    /// The keys of the continuous types as [`ContinuousActionConfig`] (`DiscreteAction`
    /// drops `speed_range`, as highway-env's does).
    pub fn continuous(&self) -> ContinuousActionConfig {
        ContinuousActionConfig {
            acceleration_range_mps2: self.acceleration_range_mps2,
            steering_range_rad: self.steering_range_rad,
            speed_range_mps: match self.kind {
                ActionKind::ContinuousAction => self.speed_range_mps,
                _ => None,
            },
            longitudinal: self.longitudinal,
            lateral: self.lateral,
            clip: self.clip,
        }
    }
}

/// `config["observation"]`: highway-env's observation type and its keyword arguments (the
/// keys of every type side by side; each type reads its own). Defaults = intersection-v0's
/// Kinematics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionObservationConfig {
    /// `"type"`: Kinematics, OccupancyGrid, TimeToCollision or LidarObservation.
    #[serde(rename = "type")]
    pub kind: ObservationKind,
    /// Kinematics: rows, ego included. 15.
    pub vehicles_count: usize,
    /// Kinematics and OccupancyGrid: columns / layers. presence, x, y, vx, vy, cos_h, sin_h.
    pub features: Vec<Feature>,
    /// Kinematics and OccupancyGrid: normalisation ranges; `None` or empty = highway-env's
    /// defaults (Kinematics: x ±200 m, y ±4 m × lanes, vx, vy ±80 m/s; the grid: vx, vy
    /// ±80 m/s). x, y ±100, vx, vy ±20.
    pub features_range: Option<BTreeMap<Feature, [f64; 2]>>,
    /// Kinematics: absolute coordinates for every row (the grid refuses true, as
    /// highway-env's raises NotImplementedError). true.
    pub absolute: bool,
    /// Kinematics: "sorted" (highway-env) or "unsorted" (the road's list order; not a
    /// highway-env value). "sorted".
    pub order: ObservationOrder,
    /// Kinematics and LidarObservation: normalise.
    pub normalize: bool,
    /// Kinematics and OccupancyGrid: clip to [−1, 1].
    pub clip: bool,
    pub see_behind: bool,
    pub observe_intentions: bool,
    /// TimeToCollision: the horizon (s). 10.
    pub horizon_s: f64,
    /// LidarObservation: angular sectors. 16.
    pub cells: usize,
    /// LidarObservation: range (m). 60.
    pub maximum_range_m: f64,
    /// OccupancyGrid: [[x min, x max], [y min, y max]] around the observer (m). ±27.5.
    pub grid_size_m: [[f64; 2]; 2],
    /// OccupancyGrid: cell size [x, y] (m). [5, 5].
    pub grid_step_m: [f64; 2],
    /// OccupancyGrid: grid axes along the observer's heading. false.
    pub align_to_vehicle_axes: bool,
    /// OccupancyGrid: uint8 values in [0, 255] (as f32 here). false.
    pub as_image: bool,
}

impl Default for IntersectionObservationConfig {
    fn default() -> Self {
        IntersectionObservationConfig::from_kinematics(&KinematicsConfig::intersection())
    }
}

impl IntersectionObservationConfig {
    /// The same observation as a [`KinematicsConfig`] (perception distance 200 m).
    pub fn to_kinematics(&self) -> KinematicsConfig {
        KinematicsConfig {
            features: self.features.clone(),
            vehicles_count: self.vehicles_count,
            features_range: self
                .features_range
                .as_ref()
                .filter(|m| !m.is_empty())
                .map(|m| m.iter().map(|(f, r)| (*f, *r)).collect()),
            absolute: self.absolute,
            order: self.order,
            normalize: self.normalize,
            clip: self.clip,
            see_behind: self.see_behind,
            observe_intentions: self.observe_intentions,
            perception_distance_m: DEFAULT_PERCEPTION_DISTANCE_M,
        }
    }

    /// The keys of a [`KinematicsConfig`] (its perception distance is not a config key).
    pub fn from_kinematics(k: &KinematicsConfig) -> Self {
        IntersectionObservationConfig {
            kind: ObservationKind::Kinematics,
            vehicles_count: k.vehicles_count,
            features: k.features.clone(),
            features_range: k
                .features_range
                .as_ref()
                .map(|v| v.iter().copied().collect()),
            absolute: k.absolute,
            order: k.order,
            normalize: k.normalize,
            clip: k.clip,
            see_behind: k.see_behind,
            observe_intentions: k.observe_intentions,
            horizon_s: 10.0,
            cells: 16,
            maximum_range_m: 60.0,
            grid_size_m: [[-27.5, 27.5], [-27.5, 27.5]],
            grid_step_m: [5.0, 5.0],
            align_to_vehicle_axes: false,
            as_image: false,
        }
    }

    /// TimeToCollision's keys.
    pub fn to_time_to_collision(&self) -> TimeToCollisionConfig {
        TimeToCollisionConfig {
            horizon_s: self.horizon_s,
        }
    }

    /// LidarObservation's keys.
    pub fn to_lidar(&self) -> LidarConfig {
        LidarConfig {
            cells: self.cells,
            maximum_range_m: self.maximum_range_m,
            normalize: self.normalize,
        }
    }

    /// OccupancyGrid's keys.
    pub fn to_occupancy_grid(&self) -> OccupancyGridConfig {
        OccupancyGridConfig {
            features: self.features.clone(),
            grid_size_m: self.grid_size_m,
            grid_step_m: self.grid_step_m,
            features_range: self.features_range.clone(),
            absolute: self.absolute,
            align_to_vehicle_axes: self.align_to_vehicle_axes,
            clip: self.clip,
            as_image: self.as_image,
        }
    }

    /// Kinematics: length of the observation buffer, rows × features (see
    /// [`IntersectionConfig::observation_len`] for every type).
    pub fn len(&self) -> usize {
        self.vehicles_count.saturating_mul(self.features.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// highway-env's intersection-v0 config keys, defaults = intersection-v0's
/// `default_config` (spec §6.1). Keys are highway-env's with units appended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionConfig {
    /// Episode length (s): truncated once env time ≥ this. 13.
    pub duration_s: f64,
    /// Frames per simulated second. 15.
    pub simulation_frequency_hz: u32,
    /// Decisions per simulated second. 1.
    pub policy_frequency_hz: u32,
    /// `_make_vehicles(n)`: n − 1 spawn attempts before the warm-up. 10.
    pub initial_vehicle_count: u32,
    /// Probability of each end-of-step spawn attempt (the initial ones always use 0.6, as
    /// highway-env's `_make_vehicles` does). 0.6.
    pub spawn_probability: f64,
    /// The ego's exit node ("o0" … "o3"); `None` (or "") = `"o" + integers(1, 4)`. "o1".
    pub destination: Option<String>,
    /// Weight of the collision component. −5.
    pub collision_reward: f64,
    /// Weight of the high-speed component. 1.
    pub high_speed_reward: f64,
    /// Weight of the arrival component, and the reward on arrival. 1.
    pub arrived_reward: f64,
    /// Speeds mapped to high-speed reward 0 and 1 (m/s). [7, 9].
    pub reward_speed_range_mps: [f64; 2],
    /// Map the reward from [collision_reward, arrived_reward] to [0, 1]. false.
    pub normalize_reward: bool,
    /// Terminate when the ego leaves the road. false.
    pub offroad_terminal: bool,
    /// intersection-v2's connected-lane neighbour search. false.
    pub neighbour_vehicles_connected_lanes: bool,
    /// Number of controlled vehicles (agents): agent k starts on `o{k mod 4} → ir{k mod 4}`
    /// with its own action, observation and reward. 1; the multi-agent intersections: 2.
    pub controlled_vehicles: u32,
    pub action: IntersectionActionConfig,
    pub observation: IntersectionObservationConfig,
    /// highway-env bug switches. Default: all on ([`Quirks::highway_env_1_12`]). In a
    /// config file: `"highway_env_1_12"`, `"none"` (= `"corrected"`, all off), or a table
    /// of switches (missing switches stay on).
    #[serde(with = "crate::quirks::by_name::missing_on")]
    pub quirks: Quirks,
}

impl Default for IntersectionConfig {
    fn default() -> Self {
        IntersectionConfig {
            duration_s: 13.0,
            simulation_frequency_hz: 15,
            policy_frequency_hz: 1,
            initial_vehicle_count: 10,
            spawn_probability: 0.6,
            destination: Some("o1".to_string()),
            collision_reward: -5.0,
            high_speed_reward: 1.0,
            arrived_reward: 1.0,
            reward_speed_range_mps: [7.0, 9.0],
            normalize_reward: false,
            offroad_terminal: false,
            neighbour_vehicles_connected_lanes: false,
            controlled_vehicles: 1,
            action: IntersectionActionConfig::default(),
            observation: IntersectionObservationConfig::default(),
            quirks: Quirks::highway_env_1_12(),
        }
    }
}

/// A config value out of range: the field (as a serde path), what was expected and what
/// was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: expected {expected}, got {got}")]
pub struct IntersectionConfigError {
    pub field: String,
    pub expected: String,
    pub got: String,
}

pub(super) fn config_error(
    field: impl Into<String>,
    expected: impl Into<String>,
    got: impl std::fmt::Display,
) -> IntersectionConfigError {
    IntersectionConfigError {
        field: field.into(),
        expected: expected.into(),
        got: got.to_string(),
    }
}

impl IntersectionConfig {
    /// Check every value the environment relies on; the first bad field is returned.
    pub fn validate(&self) -> Result<(), IntersectionConfigError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(config_error(
                "duration_s",
                "a finite number > 0",
                self.duration_s,
            ));
        }
        if !(1..=MAX_SIMULATION_FREQUENCY_HZ).contains(&self.simulation_frequency_hz) {
            return Err(config_error(
                "simulation_frequency_hz",
                format!("1 to {MAX_SIMULATION_FREQUENCY_HZ} Hz"),
                self.simulation_frequency_hz,
            ));
        }
        if !(1..=self.simulation_frequency_hz).contains(&self.policy_frequency_hz) {
            return Err(config_error(
                "policy_frequency_hz",
                "1 Hz to simulation_frequency_hz",
                self.policy_frequency_hz,
            ));
        }
        if self.initial_vehicle_count > MAX_INITIAL_VEHICLE_COUNT {
            return Err(config_error(
                "initial_vehicle_count",
                format!("at most {MAX_INITIAL_VEHICLE_COUNT}"),
                self.initial_vehicle_count,
            ));
        }
        if !(1..=MAX_CONTROLLED_VEHICLES).contains(&self.controlled_vehicles) {
            return Err(config_error(
                "controlled_vehicles",
                format!("1 to {MAX_CONTROLLED_VEHICLES}"),
                self.controlled_vehicles,
            ));
        }
        if !(0.0..=1.0).contains(&self.spawn_probability) {
            return Err(config_error(
                "spawn_probability",
                "a probability in [0, 1]",
                self.spawn_probability,
            ));
        }
        if let Some(d) = &self.destination {
            if !(d.is_empty() || ["o0", "o1", "o2", "o3"].contains(&d.as_str())) {
                return Err(config_error(
                    "destination",
                    "an exit node \"o0\" … \"o3\", or null / \"\" for a random one",
                    format!("{d:?}"),
                ));
            }
        }
        for (field, x) in [
            ("collision_reward", self.collision_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("arrived_reward", self.arrived_reward),
        ] {
            if !x.is_finite() {
                return Err(config_error(field, "a finite number", x));
            }
        }
        let [lo, hi] = self.reward_speed_range_mps;
        if !(lo.is_finite() && hi.is_finite() && lo != hi) {
            return Err(config_error(
                "reward_speed_range_mps",
                "two finite, distinct speeds",
                format!("[{lo}, {hi}]"),
            ));
        }
        if self.normalize_reward && self.collision_reward == self.arrived_reward {
            return Err(config_error(
                "arrived_reward",
                "a value other than collision_reward when normalize_reward is on",
                self.arrived_reward,
            ));
        }
        let a = &self.action;
        if !(a.lateral || a.longitudinal) {
            return Err(config_error(
                "action",
                "lateral or longitudinal actions (or both)",
                "neither",
            ));
        }
        if a.kind != ActionKind::DiscreteMetaAction {
            a.continuous()
                .validate()
                .map_err(|e| config_error(format!("action.{}", e.field), e.expected, e.got))?;
        }
        if a.kind == ActionKind::DiscreteAction
            && !(1..=MAX_ACTIONS_PER_AXIS).contains(&a.actions_per_axis)
        {
            return Err(config_error(
                "action.actions_per_axis",
                format!("1 to {MAX_ACTIONS_PER_AXIS}"),
                a.actions_per_axis,
            ));
        }
        if a.target_speeds_mps.is_empty() || a.target_speeds_mps.len() > MAX_TARGET_SPEEDS {
            return Err(config_error(
                "action.target_speeds_mps",
                format!("1 to {MAX_TARGET_SPEEDS} speeds"),
                format!("{} speeds", a.target_speeds_mps.len()),
            ));
        }
        if let Some((k, s)) = a
            .target_speeds_mps
            .iter()
            .enumerate()
            .find(|(_, s)| !s.is_finite())
        {
            return Err(config_error(
                format!("action.target_speeds_mps[{k}]"),
                "a finite speed",
                s,
            ));
        }
        let o = &self.observation;
        match o.kind {
            ObservationKind::Kinematics => {}
            ObservationKind::TimeToCollision => {
                if self.action.kind != ActionKind::DiscreteMetaAction {
                    // highway-env reads the ego's target speeds and speed index.
                    return Err(config_error(
                        "observation.type",
                        "an MDPVehicle ego (DiscreteMetaAction) for TimeToCollision",
                        self.action.kind.name(),
                    ));
                }
                return o
                    .to_time_to_collision()
                    .validate(self.policy_frequency_hz)
                    .map_err(|e| {
                        config_error(format!("observation.{}", e.field), e.expected, "-")
                    });
            }
            ObservationKind::LidarObservation => {
                return o.to_lidar().validate().map_err(|e| {
                    config_error(format!("observation.{}", e.field), e.expected, "-")
                });
            }
            ObservationKind::OccupancyGrid => {
                return o.to_occupancy_grid().validate().map_err(|e| {
                    config_error(format!("observation.{}", e.field), e.expected, "-")
                });
            }
        }
        if o.features.contains(&Feature::OnRoad) {
            return Err(config_error(
                "observation.features",
                "Kinematics features (on_road is an OccupancyGrid layer)",
                "on_road",
            ));
        }
        if !(1..=MAX_OBSERVED_VEHICLES).contains(&o.vehicles_count) {
            return Err(config_error(
                "observation.vehicles_count",
                format!("1 to {MAX_OBSERVED_VEHICLES} rows"),
                o.vehicles_count,
            ));
        }
        if o.features.is_empty() || o.features.len() > MAX_FEATURES {
            return Err(config_error(
                "observation.features",
                format!("1 to {MAX_FEATURES} features"),
                format!("{} features", o.features.len()),
            ));
        }
        if let Some(ranges) = &o.features_range {
            for (f, [lo, hi]) in ranges {
                if !(lo.is_finite() && hi.is_finite() && lo != hi) {
                    return Err(config_error(
                        format!("observation.features_range.{}", f.name()),
                        "finite, distinct [min, max]",
                        format!("[{lo}, {hi}]"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The config a recorded episode was played with ([`EpisodeConfig`] holds the keys a
    /// replay reads), with `quirks`; keys the recording does not carry
    /// (`initial_vehicle_count`, `destination`) keep intersection-v0's defaults. An action
    /// config without target speeds gets highway-env's `MDPVehicle` default [20, 25, 30].
    /// Not validated.
    pub fn from_recording(config: &EpisodeConfig, quirks: Quirks) -> IntersectionConfig {
        IntersectionConfig {
            duration_s: config.duration,
            simulation_frequency_hz: config.simulation_frequency,
            policy_frequency_hz: config.policy_frequency,
            spawn_probability: config.spawn_probability,
            collision_reward: config.collision_reward,
            high_speed_reward: config.high_speed_reward,
            arrived_reward: config.arrived_reward,
            reward_speed_range_mps: config.reward_speed_range,
            normalize_reward: config.normalize_reward,
            offroad_terminal: config.offroad_terminal,
            neighbour_vehicles_connected_lanes: config.neighbour_vehicles_connected_lanes,
            action: IntersectionActionConfig {
                lateral: config.action.lateral,
                longitudinal: config.action.longitudinal,
                target_speeds_mps: config.action.target_speeds.clone().unwrap_or_else(|| {
                    crate::vehicle::controller::DEFAULT_TARGET_SPEEDS_MPS.to_vec()
                }),
                ..IntersectionActionConfig::default()
            },
            observation: IntersectionObservationConfig::from_kinematics(
                &config.observation.to_kinematics_config(),
            ),
            quirks,
            ..IntersectionConfig::default()
        }
    }

    /// numpy's shape of the observation of this config.
    pub fn observation_shape(&self) -> Vec<usize> {
        let o = &self.observation;
        match o.kind {
            ObservationKind::Kinematics => vec![o.vehicles_count, o.features.len()],
            ObservationKind::TimeToCollision => o
                .to_time_to_collision()
                .shape(self.policy_frequency_hz)
                .to_vec(),
            ObservationKind::LidarObservation => o.to_lidar().shape().to_vec(),
            ObservationKind::OccupancyGrid => o.to_occupancy_grid().shape().to_vec(),
        }
    }

    /// Length of the flat observation buffer of this config.
    pub fn observation_len(&self) -> usize {
        self.observation_shape().iter().product()
    }

    /// The reward weights and flags of [`highway_env_intersection_reward`].
    pub fn reward_params(&self) -> IntersectionRewardParams {
        IntersectionRewardParams {
            collision_reward: self.collision_reward,
            high_speed_reward: self.high_speed_reward,
            arrived_reward: self.arrived_reward,
            reward_speed_range_mps: self.reward_speed_range_mps,
            normalize_reward: self.normalize_reward,
            offroad_terminal: self.offroad_terminal,
        }
    }

    /// The simulation parameters of an episode with this config (regulation at highway-env's
    /// 2 Hz, no yield duration).
    pub fn sim_params(&self) -> SimParams {
        SimParams {
            simulation_frequency_hz: self.simulation_frequency_hz,
            policy_frequency_hz: self.policy_frequency_hz,
            regulate: true,
            regulation: RegulationParams::default(),
            neighbour_search: if self.neighbour_vehicles_connected_lanes {
                NeighbourSearch::ConnectedLanes
            } else {
                NeighbourSearch::SingleLane
            },
            quirks: self.quirks,
        }
    }

    /// The meta-actions by index (`DiscreteMetaAction`'s order).
    pub(super) fn meta_actions(&self) -> Vec<MetaAction> {
        meta_action_names(self.action.lateral, self.action.longitudinal)
            .iter()
            .filter_map(|n| MetaAction::from_name(n))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::intersection::IntersectionEnv;

    #[test]
    fn defaults_are_intersection_v0() {
        let c = IntersectionConfig::default();
        assert_eq!(c.duration_s, 13.0);
        assert_eq!((c.simulation_frequency_hz, c.policy_frequency_hz), (15, 1));
        assert_eq!(c.initial_vehicle_count, 10);
        assert_eq!(c.spawn_probability, 0.6);
        assert_eq!(c.destination.as_deref(), Some("o1"));
        assert_eq!(
            (c.collision_reward, c.high_speed_reward, c.arrived_reward),
            (-5.0, 1.0, 1.0)
        );
        assert_eq!(c.reward_speed_range_mps, [7.0, 9.0]);
        assert!(!c.normalize_reward && !c.offroad_terminal);
        assert_eq!(c.action, IntersectionActionConfig::default());
        assert_eq!(c.action.target_speeds_mps, vec![0.0, 4.5, 9.0]);
        assert_eq!(
            c.observation.to_kinematics(),
            KinematicsConfig::intersection()
        );
        assert_eq!(c.quirks, Quirks::highway_env_1_12());
        let e = IntersectionEnv::new(c).unwrap();
        assert_eq!(e.obs_shape(), vec![15, 7]);
        assert_eq!(e.obs_dim(), 105);
        assert_eq!(e.num_actions(), 3);
        assert_eq!(e.action_names(), vec!["SLOWER", "IDLE", "FASTER"]);
        let e = IntersectionEnv::new(IntersectionConfig {
            action: IntersectionActionConfig {
                lateral: true,
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        assert_eq!(e.num_actions(), 5);
        assert_eq!(
            e.action_names(),
            vec!["LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"]
        );
    }

    #[test]
    fn config_serde_round_trip_partial_tables_and_quirk_presets() {
        let c = IntersectionConfig::default();
        let text = serde_json::to_string(&c).unwrap();
        let back: IntersectionConfig = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c);
        let partial: IntersectionConfig = serde_json::from_str(
            r#"{"duration_s": 20, "destination": null, "action": {"lateral": true},
                "observation": {"vehicles_count": 5, "features_range": {"x": [-50, 50]}},
                "quirks": {"arrival_any_exit": false}}"#,
        )
        .unwrap();
        assert_eq!(partial.duration_s, 20.0);
        assert_eq!(partial.destination, None);
        assert!(partial.action.lateral && partial.action.longitudinal);
        assert_eq!(partial.action.target_speeds_mps, vec![0.0, 4.5, 9.0]);
        assert_eq!(partial.observation.vehicles_count, 5);
        assert_eq!(partial.observation.features.len(), 7);
        assert_eq!(
            partial.observation.features_range,
            Some([(Feature::X, [-50.0, 50.0])].into_iter().collect())
        );
        assert_eq!(
            partial.quirks,
            Quirks {
                arrival_any_exit: false,
                ..Quirks::highway_env_1_12()
            }
        );
        for (text, want) in [
            ("\"none\"", Quirks::corrected()),
            ("\"corrected\"", Quirks::corrected()),
            ("\"highway_env_1_12\"", Quirks::highway_env_1_12()),
        ] {
            let c: IntersectionConfig =
                serde_json::from_str(&format!("{{\"quirks\": {text}}}")).unwrap();
            assert_eq!(c.quirks, want, "{text}");
        }
        for bad in [
            r#"{"durationn": 1}"#,
            r#"{"quirks": "bogus"}"#,
            r#"{"quirks": {"no_such_quirk": true}}"#,
            r#"{"action": {"lateral": true, "x": 1}}"#,
            r#"{"observation": {"features": ["presence", "speed"]}}"#,
        ] {
            assert!(
                serde_json::from_str::<IntersectionConfig>(bad).is_err(),
                "{bad}"
            );
        }
        let err = serde_json::from_str::<IntersectionConfig>(r#"{"quirks": {"nope": true}}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown quirk `nope`"), "{err}");
    }

    #[test]
    fn validate_names_the_bad_field() {
        let bad = |f: &dyn Fn(&mut IntersectionConfig)| {
            let mut c = IntersectionConfig::default();
            f(&mut c);
            let e = c.validate().unwrap_err();
            assert!(IntersectionEnv::new(c).is_err());
            e
        };
        assert_eq!(
            bad(&|c| c.duration_s = -1.0).to_string(),
            "duration_s: expected a finite number > 0, got -1"
        );
        type Mutation = Box<dyn Fn(&mut IntersectionConfig)>;
        let cases: Vec<(&str, Mutation)> = vec![
            ("duration_s", Box::new(|c| c.duration_s = f64::NAN)),
            (
                "simulation_frequency_hz",
                Box::new(|c| c.simulation_frequency_hz = 0),
            ),
            (
                "simulation_frequency_hz",
                Box::new(|c| c.simulation_frequency_hz = 100_000),
            ),
            (
                "policy_frequency_hz",
                Box::new(|c| c.policy_frequency_hz = 0),
            ),
            (
                "policy_frequency_hz",
                Box::new(|c| c.policy_frequency_hz = 16),
            ),
            (
                "initial_vehicle_count",
                Box::new(|c| c.initial_vehicle_count = u32::MAX),
            ),
            ("spawn_probability", Box::new(|c| c.spawn_probability = 1.5)),
            (
                "spawn_probability",
                Box::new(|c| c.spawn_probability = f64::NAN),
            ),
            (
                "destination",
                Box::new(|c| c.destination = Some("il1".into())),
            ),
            (
                "collision_reward",
                Box::new(|c| c.collision_reward = f64::INFINITY),
            ),
            (
                "high_speed_reward",
                Box::new(|c| c.high_speed_reward = f64::NAN),
            ),
            ("arrived_reward", Box::new(|c| c.arrived_reward = f64::NAN)),
            (
                "reward_speed_range_mps",
                Box::new(|c| c.reward_speed_range_mps = [7.0, 7.0]),
            ),
            (
                "arrived_reward",
                Box::new(|c| {
                    c.normalize_reward = true;
                    c.arrived_reward = c.collision_reward;
                }),
            ),
            (
                "action",
                Box::new(|c| {
                    c.action.lateral = false;
                    c.action.longitudinal = false;
                }),
            ),
            (
                "action.target_speeds_mps",
                Box::new(|c| c.action.target_speeds_mps.clear()),
            ),
            (
                "action.target_speeds_mps[1]",
                Box::new(|c| c.action.target_speeds_mps[1] = f64::NAN),
            ),
            (
                "observation.vehicles_count",
                Box::new(|c| c.observation.vehicles_count = 0),
            ),
            (
                "observation.features",
                Box::new(|c| c.observation.features.clear()),
            ),
            (
                "observation.features_range.vx",
                Box::new(|c| {
                    c.observation
                        .features_range
                        .get_or_insert_with(BTreeMap::new)
                        .insert(Feature::Vx, [1.0, 1.0]);
                }),
            ),
        ];
        for (field, f) in &cases {
            assert_eq!(bad(f.as_ref()).field, *field);
        }
        // Random destinations are valid.
        for d in [None, Some(String::new()), Some("o3".to_string())] {
            let c = IntersectionConfig {
                destination: d,
                ..Default::default()
            };
            c.validate().unwrap();
        }
    }
}
