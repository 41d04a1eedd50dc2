//! The serde types of a recorded episode (`highway-env-golden-episode/1`), one per JSON
//! object; units as highway-env records them (m, rad, m/s, s).

use crate::observation::{Feature, KinematicsConfig, ObservationOrder};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A lane index as recorded: `[from, to, id]`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
pub struct LaneRef(pub String, pub String, pub u8);

/// A route entry as recorded: `[from, to, id | null]`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
pub struct RouteRef(pub String, pub String, pub Option<u8>);

/// One episode file.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct EpisodeFile {
    pub format: String,
    #[serde(default)]
    pub highway_env_version: Option<String>,
    /// Python path of the recorded environment class.
    pub env_class: String,
    #[serde(default)]
    pub env_seed: Option<i64>,
    pub config: EpisodeConfig,
    pub initial_state: InitialState,
    /// Observation returned by `reset()` (rows × features, f32 values as doubles).
    pub initial_observation: Vec<Vec<f64>>,
    #[serde(default)]
    pub reset_info: Option<StepInfo>,
    /// The ego's action index at each policy step.
    pub actions: Vec<u32>,
    pub steps: Vec<StepRecord>,
}

/// The parts of the resolved `env.config` a replay reads.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct EpisodeConfig {
    pub observation: ObservationConfigRecord,
    pub action: ActionConfigRecord,
    pub simulation_frequency: u32,
    pub policy_frequency: u32,
    /// Episode length (s).
    pub duration: f64,
    #[serde(default = "one")]
    pub controlled_vehicles: usize,
    pub collision_reward: f64,
    pub high_speed_reward: f64,
    pub arrived_reward: f64,
    pub reward_speed_range: [f64; 2],
    pub normalize_reward: bool,
    pub offroad_terminal: bool,
    #[serde(default)]
    pub neighbour_vehicles_connected_lanes: bool,
    #[serde(default)]
    pub manual_control: bool,
    pub spawn_probability: f64,
    /// Two-lane variant only; 1 (stock) when absent.
    #[serde(default)]
    pub lanes_per_direction: Option<usize>,
}

fn one() -> usize {
    1
}
fn yes() -> bool {
    true
}

/// `config.observation` (highway-env's `KinematicObservation` keys and defaults).
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct ObservationConfigRecord {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub features: Option<Vec<String>>,
    #[serde(default = "five")]
    pub vehicles_count: usize,
    #[serde(default)]
    pub features_range: Option<BTreeMap<String, [f64; 2]>>,
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub order: Option<String>,
    #[serde(default = "yes")]
    pub normalize: bool,
    #[serde(default = "yes")]
    pub clip: bool,
    #[serde(default)]
    pub see_behind: bool,
    #[serde(default)]
    pub observe_intentions: bool,
    #[serde(default = "yes")]
    pub include_obstacles: bool,
}

fn five() -> usize {
    5
}

impl ObservationConfigRecord {
    /// The observation this record configures (unknown feature names are skipped; see
    /// [`EpisodeFile::validate`], which rejects them). The order is always "sorted".
    pub fn to_kinematics_config(&self) -> KinematicsConfig {
        let defaults = KinematicsConfig::default();
        let features = match &self.features {
            Some(names) => names.iter().filter_map(|n| Feature::from_name(n)).collect(),
            None => defaults.features.clone(),
        };
        let features_range = self.features_range.as_ref().map(|ranges| {
            ranges
                .iter()
                .filter_map(|(name, r)| Feature::from_name(name).map(|f| (f, *r)))
                .collect()
        });
        KinematicsConfig {
            features,
            vehicles_count: self.vehicles_count,
            features_range,
            absolute: self.absolute,
            order: ObservationOrder::Sorted,
            normalize: self.normalize,
            clip: self.clip,
            see_behind: self.see_behind,
            observe_intentions: self.observe_intentions,
            ..defaults
        }
    }
}

/// `config.action` (`DiscreteMetaAction`).
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct ActionConfigRecord {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default = "yes")]
    pub longitudinal: bool,
    #[serde(default = "yes")]
    pub lateral: bool,
    #[serde(default)]
    pub target_speeds: Option<Vec<f64>>,
}

/// `initial_state`: the complete state right after `reset()`.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct InitialState {
    pub env: EnvClockRecord,
    pub road: RoadRecord,
    pub ego_id: u32,
    /// Vehicle ids in road-list order (order matters).
    pub vehicle_order: Vec<u32>,
    pub vehicles: Vec<VehicleState>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct EnvClockRecord {
    /// env.time (s).
    pub time: f64,
    /// env.steps (frames).
    pub steps: u64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct RoadRecord {
    /// The RegulatedRoad frame counter (45 after the warm-up).
    pub steps: u64,
    #[serde(rename = "REGULATION_FREQUENCY")]
    pub regulation_frequency: f64,
    #[serde(rename = "YIELD_DURATION")]
    pub yield_duration: f64,
    #[serde(default)]
    pub regulation_period_steps: Option<u64>,
    #[serde(default)]
    pub neighbour_vehicles_connected_lanes: Option<bool>,
}

/// The recorded low-level command.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
pub struct ActionRecord {
    pub steering: f64,
    pub acceleration: f64,
}

/// The class constants a vehicle reads (`constants` of a vehicle state).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[allow(non_snake_case)]
pub struct ConstantsRecord {
    pub LENGTH: f64,
    pub WIDTH: f64,
    pub MAX_SPEED: f64,
    pub MIN_SPEED: f64,
    pub TAU_ACC: f64,
    pub TAU_HEADING: f64,
    pub TAU_LATERAL: f64,
    pub TAU_PURSUIT: f64,
    pub KP_A: f64,
    pub KP_HEADING: f64,
    pub KP_LATERAL: f64,
    pub MAX_STEERING_ANGLE: f64,
    #[serde(default)]
    pub ACC_MAX: Option<f64>,
    #[serde(default)]
    pub COMFORT_ACC_MAX: Option<f64>,
    #[serde(default)]
    pub COMFORT_ACC_MIN: Option<f64>,
    #[serde(default)]
    pub DISTANCE_WANTED: Option<f64>,
    #[serde(default)]
    pub TIME_WANTED: Option<f64>,
    #[serde(default)]
    pub DELTA: Option<f64>,
    #[serde(default)]
    pub POLITENESS: Option<f64>,
    #[serde(default)]
    pub LANE_CHANGE_MIN_ACC_GAIN: Option<f64>,
    #[serde(default)]
    pub LANE_CHANGE_MAX_BRAKING_IMPOSED: Option<f64>,
    #[serde(default)]
    pub LANE_CHANGE_DELAY: Option<f64>,
}

/// One vehicle's full state (episodes' `initial_state.vehicles`, also used by the IDM and
/// observation unit goldens).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[allow(non_snake_case)]
pub struct VehicleState {
    pub id: u32,
    /// `IDMVehicle` or `MDPVehicle`.
    pub class: String,
    #[serde(default)]
    pub is_ego: bool,
    pub position: [f64; 2],
    pub heading: f64,
    pub speed: f64,
    /// The closest lane.
    pub lane_index: LaneRef,
    pub crashed: bool,
    #[serde(default)]
    pub hit: bool,
    pub impact: Option<[f64; 2]>,
    #[serde(default = "yes")]
    pub collidable: bool,
    #[serde(default = "yes")]
    pub solid: bool,
    #[serde(default = "yes")]
    pub check_collisions: bool,
    pub action: ActionRecord,
    pub constants: ConstantsRecord,
    pub target_lane_index: LaneRef,
    pub target_speed: f64,
    /// `null` = no route (highway-env's `route is None`).
    pub route: Option<Vec<RouteRef>>,
    #[serde(default)]
    pub is_yielding: bool,
    #[serde(default)]
    pub yield_timer: Option<f64>,
    /// IDM only.
    #[serde(default)]
    pub timer: Option<f64>,
    #[serde(default)]
    pub enable_lane_change: Option<bool>,
    #[serde(default)]
    pub DELTA: Option<f64>,
    /// Ego only.
    #[serde(default)]
    pub target_speeds: Option<Vec<f64>>,
    #[serde(default)]
    pub speed_index: Option<usize>,
    /// `BicycleVehicle` only: lateral speed (m/s) and yaw rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rate: Option<f64>,
}

/// The info dict of a step (and of the reset, with `action` null).
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct StepInfo {
    pub speed: f64,
    pub crashed: bool,
    pub action: Option<u32>,
    pub rewards: RewardComponents,
    pub agents_rewards: Vec<f64>,
    pub agents_terminated: Vec<bool>,
}

/// Per-component reward means (`info["rewards"]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct RewardComponents {
    pub collision_reward: f64,
    pub high_speed_reward: f64,
    pub arrived_reward: f64,
    pub on_road_reward: f64,
}

/// One policy step.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub action: u32,
    /// highway-env's name of `action` (`"IDLE"`, ...). Recordings and exports carry it;
    /// files exported before it existed do not, so it may be missing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_name: Option<String>,
    /// `get_available_actions()` before the step.
    pub available_actions: Vec<u32>,
    /// env.time after the step (s).
    pub time: f64,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
    pub obs: Vec<Vec<f64>>,
    /// Ids `_clear_vehicles` dropped after this step's observation and reward.
    pub removed_after_step: Vec<u32>,
    pub frames: Vec<FrameRecord>,
}

/// One simulation frame.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct FrameRecord {
    /// 1-based frame number within the episode.
    pub frame: u64,
    /// Road frame counter after the increment.
    pub road_steps: u64,
    /// Whether the rules were enforced in this frame (before the vehicles moved).
    pub regulation: bool,
    /// In road order.
    pub vehicles: Vec<FrameVehicle>,
}

/// One vehicle after one frame.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct FrameVehicle {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    /// Heading (rad).
    pub h: f64,
    /// Speed (m/s).
    pub v: f64,
    pub lane: LaneRef,
    pub crashed: bool,
    pub yielding: bool,
    /// Target speed (m/s).
    pub ts: f64,
    /// Target lane.
    pub tl: LaneRef,
    /// Command applied in this frame (after clip_actions).
    pub steer: f64,
    pub acc: f64,
    /// Pending collision displacement, when any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact: Option<[f64; 2]>,
}
