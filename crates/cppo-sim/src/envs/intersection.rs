//! highway-env 1.12.1's `IntersectionEnv` (intersection-v0, `envs/intersection_env.py`) as
//! a reusable environment: `reset(seed)` spawns an episode the way highway-env does,
//! `step(action)` plays one decision and returns highway-env's reward, termination,
//! truncation and info (spec `highway-env-intersection.md` §6 and §9).
//!
//! ## What an episode is
//!
//! **Reset** ([`IntersectionEnv::reset`], spec §6.2–6.4): the stock network (one lane per
//! direction), then `_make_vehicles(initial_vehicle_count)`:
//! 1. for t = 0 … n − 2 a spawn attempt at `longitudinal = linspace(0, 80, n)[t]`
//!    (position and speed deviations 1, probability 0.6: `_spawn_vehicle`'s own default,
//!    not `config["spawn_probability"]`, which only the end-of-step spawns use);
//! 2. 3 s of warm-up (3 × `simulation_frequency` frames, regulation on, no ego; the
//!    regulated road's counter keeps them, env time and frames restart at 0);
//! 3. the "challenger": a spawn at 60 with probability 1, straight on, position deviation
//!    0.1, speed deviation 0;
//! 4. the ego ([`VehicleKind::Mdp`], target speeds of the action config, highway-env's
//!    controller constants): on `o0 → ir0` at s = 60 + 5·N(1, 1), heading of the lane at
//!    s = 60, speed = the lane's limit (10 m/s), so speed index 2 and target speed 9 with
//!    [0, 4.5, 9]; route to `destination` (or to `"o" + integers(1, 4)` when it is `None`
//!    or empty); appended after the traffic;
//! 5. the vehicles whose centre is closer than 20 m to the ego are removed (highway-env
//!    1.12.1 iterates over a copy of the list, so every close vehicle goes).
//!
//! A spawn (`_spawn_vehicle`, §6.4): `uniform() > p` → nothing; two distinct arms
//! (r0, r1) (r1 = r0 + 2 mod 4 when straight on); an IDM vehicle on `o{r0} → ir{r0}` at
//! s = longitudinal + 5 + N(0,1)·position_deviation, speed 8 + N(0,1)·speed_deviation
//! (both normals always drawn), target speed = speed, IDM constants of the intersection
//! (7, 6, −3); discarded when any vehicle (ego included) is closer than 15 m (centre to
//! centre); otherwise route to `o{r1}`, δ = uniform(3.5, 4.5), appended. Vehicle ids count
//! the vehicles appended (spawn order, the ego included), as in the recordings.
//!
//! **Step** ([`IntersectionEnv::step`], §6.5–6.6): env time += 1/policy frequency; the
//! meta-action goes to the ego on the first frame; `simulation_frequency /
//! policy_frequency` frames ([`World::policy_step`]); observation, reward, termination,
//! truncation (`time ≥ duration`) and info of that state; then `_clear_vehicles` (non-ego
//! vehicles on an exit lane at s ≥ L − 4·LENGTH = 80 m, or without a route) and one spawn
//! attempt (longitudinal 0, deviations 1, probability `spawn_probability`), also on the
//! terminal step, so neither shows in the returned observation. After a terminated or
//! truncated step the episode is over and `step` returns [`IntersectionEnvError::NotRunning`].
//!
//! Reward, termination and info come from [`highway_env_intersection_reward`], which the
//! conformance replay ([`crate::conformance`]) uses too.
//!
//! ## Randomness
//!
//! Every draw comes from one explicit generator, in highway-env's order (§9.2, §9.3): per
//! spawn attempt `uniform()`, then (only if it passes) the two arms, the position normal,
//! the speed normal, and (only if the 15 m test passes) `uniform(3.5, 4.5)`; for the ego
//! `integers(1, 4)` (only without a destination) then `normal(1)`; one spawn attempt per
//! step. The generator is numpy's, ported bit for bit ([`crate::numpy_random`]): highway-env
//! draws through Gymnasium's `np_random`, `Generator(PCG64(SeedSequence(seed)))`, so
//! [`IntersectionEnv::reset`] with seed `s` plays highway-env's episode of `reset(seed=s)`,
//! and [`IntersectionEnv::reset_continue`] (Gymnasium's `reset()` without a seed) goes on
//! with the generator where the last episode left it, as highway-env does. The draws are
//! behind the [`IntersectionDraws`] trait: [`IntersectionEnv::reset_with_draws`] takes any
//! source, e.g. numpy's values reconstructed from a recording.
//!
//! After the first episodes `step` does not allocate: removed vehicles' route buffers are
//! reused by later spawns and routes are looked up in a cache.

use crate::episode::initial_world;
use crate::episode::{meta_action_names, EpisodeConfig, EpisodeFile, RewardComponents};
use crate::math::lmap;
use crate::numpy_random::{Generator, SeedSequence};
use crate::observation::{
    observe, Feature, KinematicsConfig, ObservationOrder, ObservationScratch,
    DEFAULT_PERCEPTION_DISTANCE_M,
};
use crate::quirks::Quirks;
use crate::road::network::{LaneIndex, NodeId, RoadNetwork, RouteEntry};
use crate::road::regulation::RegulationParams;
use crate::vehicle::behavior::NeighbourSearch;
use crate::vehicle::controller::MetaAction;
use crate::vehicle::{kinematics, IdmParams, Vehicle, VehicleKind, VehicleParams};
use crate::world::{has_arrived, is_leaving, SimClock, SimParams, World, ARRIVAL_EXIT_DISTANCE_M};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Spawned vehicles start this far beyond `longitudinal` on their approach (m).
pub const SPAWN_OFFSET_M: f64 = 5.0;
/// Mean start speed of a spawned vehicle (m/s).
pub const SPAWN_SPEED_MPS: f64 = 8.0;
/// A spawn is discarded when another vehicle's centre is closer than this (m).
pub const SPAWN_SPACING_M: f64 = 15.0;
/// Probability of each initial spawn attempt: `_make_vehicles` calls `_spawn_vehicle`
/// without `spawn_probability`, so its default 0.6 holds whatever the config says.
pub const INITIAL_SPAWN_PROBABILITY: f64 = 0.6;
/// Range of the initial spawn positions: `linspace(0, this, n)` (m).
pub const INITIAL_SPAWN_SPAN_M: f64 = 80.0;
/// Warm-up before the challenger and the ego (s).
pub const WARM_UP_S: u32 = 3;
/// The challenger's `longitudinal` (m) and position deviation (m).
pub const CHALLENGER_LONGITUDINAL_M: f64 = 60.0;
pub const CHALLENGER_POSITION_DEVIATION_M: f64 = 0.1;
/// The ego starts at s = this + scale·N(1, 1) on `o0 → ir0`, heading of the lane here (m).
pub const EGO_LONGITUDINAL_M: f64 = 60.0;
pub const EGO_LONGITUDINAL_SCALE_M: f64 = 5.0;
/// Vehicles closer than this to the ego are removed after it is placed (m).
pub const EGO_CLEARANCE_M: f64 = 20.0;
/// `IDMVehicle.DELTA_RANGE`, drawn by `randomize_behavior`.
pub const DELTA_RANGE: [f64; 2] = [3.5, 4.5];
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

// ------------------------------------------------------------------------------------------
// Configuration

/// `config["action"]`: highway-env's `DiscreteMetaAction`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionActionConfig {
    /// LANE_LEFT / LANE_RIGHT. intersection-v0: false.
    pub lateral: bool,
    /// SLOWER / FASTER. intersection-v0: true.
    pub longitudinal: bool,
    /// The ego's discrete target speeds (m/s). intersection-v0: [0, 4.5, 9].
    pub target_speeds_mps: Vec<f64>,
}

impl Default for IntersectionActionConfig {
    fn default() -> Self {
        IntersectionActionConfig {
            lateral: false,
            longitudinal: true,
            target_speeds_mps: DEFAULT_TARGET_SPEEDS_MPS.to_vec(),
        }
    }
}

/// `config["observation"]`: highway-env's `Kinematics` observation keys (defaults =
/// intersection-v0's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionObservationConfig {
    /// Rows, ego included. 15.
    pub vehicles_count: usize,
    /// Columns. presence, x, y, vx, vy, cos_h, sin_h.
    pub features: Vec<Feature>,
    /// Normalisation ranges; `None` or empty = highway-env's defaults (x ±200 m, y ±4 m ×
    /// lanes, vx, vy ±80 m/s). x, y ±100, vx, vy ±20.
    pub features_range: Option<BTreeMap<Feature, [f64; 2]>>,
    /// Absolute coordinates for every row. true.
    pub absolute: bool,
    /// "sorted" (highway-env) or "unsorted" (the road's list order; not a highway-env
    /// value). "sorted".
    pub order: ObservationOrder,
    pub normalize: bool,
    pub clip: bool,
    pub see_behind: bool,
    pub observe_intentions: bool,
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
        }
    }

    /// Length of the observation buffer: rows × features.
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

fn config_error(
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
            },
            observation: IntersectionObservationConfig::from_kinematics(
                &config.observation.to_kinematics_config(),
            ),
            quirks,
            ..IntersectionConfig::default()
        }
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
    fn meta_actions(&self) -> Vec<MetaAction> {
        meta_action_names(self.action.lateral, self.action.longitudinal)
            .iter()
            .filter_map(|n| MetaAction::from_name(n))
            .collect()
    }
}

// ------------------------------------------------------------------------------------------
// Reward, termination, info

/// The weights and flags of highway-env's intersection reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntersectionRewardParams {
    pub collision_reward: f64,
    pub high_speed_reward: f64,
    pub arrived_reward: f64,
    pub reward_speed_range_mps: [f64; 2],
    pub normalize_reward: bool,
    pub offroad_terminal: bool,
}

impl IntersectionRewardParams {
    /// The values of a recorded episode's config.
    pub fn from_recording(config: &EpisodeConfig) -> Self {
        IntersectionRewardParams {
            collision_reward: config.collision_reward,
            high_speed_reward: config.high_speed_reward,
            arrived_reward: config.arrived_reward,
            reward_speed_range_mps: config.reward_speed_range,
            normalize_reward: config.normalize_reward,
            offroad_terminal: config.offroad_terminal,
        }
    }
}

/// highway-env's reward, termination and per-agent info of one ego.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntersectionReward {
    /// `_agent_rewards`: collision (0/1), high speed (clipped to [0, 1]), arrived (0/1),
    /// on road (0/1).
    pub components: RewardComponents,
    /// `_agent_reward`.
    pub reward: f64,
    pub crashed: bool,
    /// `has_arrived` (with the quirk `arrival_any_exit`: any exit lane, s ≥ 25).
    pub arrived: bool,
    pub on_road: bool,
    /// `_is_terminated` (one ego): crashed, arrived, or off the road with `offroad_terminal`.
    pub terminated: bool,
    /// `info["agents_terminated"]` of the ego: crashed or arrived.
    pub agent_terminated: bool,
}

/// `IntersectionEnv._agent_rewards` / `_agent_reward` / `_is_terminated` for one ego (spec
/// §6.6), the one implementation used by [`IntersectionEnv`] and the conformance replay:
/// 1. R = collision_reward·crashed + high_speed_reward·clip(lmap(v, range, [0, 1]), 0, 1)
///    \+ arrived_reward·arrived (the on-road component has no weight);
/// 2. R = arrived_reward when arrived (even after a crash);
/// 3. R ·= on_road;
/// 4. with `normalize_reward`, R = lmap(R, [collision_reward, arrived_reward], [0, 1]) (not
///    clipped).
pub fn highway_env_intersection_reward(
    params: &IntersectionRewardParams,
    ego: &Vehicle,
    network: &RoadNetwork,
    quirks: &Quirks,
) -> IntersectionReward {
    let crashed = ego.crashed;
    let arrived = has_arrived(ego, network, ARRIVAL_EXIT_DISTANCE_M, quirks);
    let on_road = kinematics::on_road(ego, network);
    let scaled_speed = lmap(ego.speed, params.reward_speed_range_mps, [0.0, 1.0]);
    let components = RewardComponents {
        collision_reward: f64::from(u8::from(crashed)),
        high_speed_reward: scaled_speed.clamp(0.0, 1.0),
        arrived_reward: f64::from(u8::from(arrived)),
        on_road_reward: f64::from(u8::from(on_road)),
    };
    // Σ config.get(name, 0) · component, in the dict's order; there is no on_road_reward
    // key, so its weight is 0.
    let mut reward = 0.0;
    reward += params.collision_reward * components.collision_reward;
    reward += params.high_speed_reward * components.high_speed_reward;
    reward += params.arrived_reward * components.arrived_reward;
    reward += 0.0 * components.on_road_reward;
    if components.arrived_reward != 0.0 {
        reward = params.arrived_reward;
    }
    reward *= components.on_road_reward;
    if params.normalize_reward {
        reward = lmap(
            reward,
            [params.collision_reward, params.arrived_reward],
            [0.0, 1.0],
        );
    }
    IntersectionReward {
        components,
        reward,
        crashed,
        arrived,
        on_road,
        terminated: crashed || arrived || (params.offroad_terminal && !on_road),
        agent_terminated: crashed || arrived,
    }
}

// ------------------------------------------------------------------------------------------
// Randomness

/// The random draws of highway-env's intersection env, named after the numpy calls they
/// stand for. Values out of range are tolerated (arms are taken mod 4, non-finite numbers
/// count as 0, integers are clamped), so a scripted source cannot make the env panic.
pub trait IntersectionDraws {
    /// `np_random.uniform()`: in [0, 1).
    fn uniform(&mut self) -> f64;
    /// `np_random.uniform(low, high)`.
    fn uniform_in(&mut self, low: f64, high: f64) -> f64;
    /// `np_random.normal()`: a standard normal number.
    fn standard_normal(&mut self) -> f64;
    /// `np_random.choice(range(4), size=2, replace=False)`: two distinct arms.
    fn two_distinct_arms(&mut self) -> [u8; 2];
    /// `np_random.integers(low, high)`: in [low, high).
    fn integer_in(&mut self, low: u32, high: u32) -> u32;
}

/// numpy's own draws, as highway-env makes them through `np_random`.
impl IntersectionDraws for Generator {
    fn uniform(&mut self) -> f64 {
        self.random()
    }

    fn uniform_in(&mut self, low: f64, high: f64) -> f64 {
        // numpy refuses only a non-finite range; the env's ranges are constants.
        Generator::uniform(self, low, high).unwrap_or(low)
    }

    fn standard_normal(&mut self) -> f64 {
        Generator::standard_normal(self)
    }

    fn two_distinct_arms(&mut self) -> [u8; 2] {
        let mut arms = [0usize; 2];
        self.choice_without_replacement_into(4, &mut arms)
            .expect("2 of 4 is a valid choice");
        [arms[0] as u8, arms[1] as u8]
    }

    fn integer_in(&mut self, low: u32, high: u32) -> u32 {
        self.integers(i64::from(low), i64::from(high))
            .map_or(low, |v| v as u32)
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

// ------------------------------------------------------------------------------------------
// The environment

/// What one step reports besides the observation (highway-env's reward, terminated,
/// truncated and info of the ego).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntersectionStepInfo {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// `info["speed"]` (m/s).
    pub speed_mps: f64,
    pub crashed: bool,
    /// `has_arrived(ego)`.
    pub arrived: bool,
    /// `info["rewards"]`.
    pub collision_reward: f64,
    pub high_speed_reward: f64,
    pub arrived_reward: f64,
    pub on_road_reward: f64,
    /// env.time after the step (s).
    pub time_s: f64,
}

/// Why a call on the environment was refused.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IntersectionEnvError {
    #[error("step called before reset or after the episode ended; call reset first")]
    NotRunning,
    /// The action, and the number of actions.
    #[error("action {0} is out of range: expected 0..{1}")]
    BadAction(u32, usize),
    #[error("observation buffer has length {got}, expected {expected}")]
    BadBuffer { got: usize, expected: usize },
    #[error("cannot re-create the recorded episode: {0}")]
    Recording(String),
}

/// One cached `plan_route_to` result.
#[derive(Debug, Clone)]
struct CachedRoute {
    from: LaneIndex,
    destination: NodeId,
    route: Vec<RouteEntry>,
}

/// The traffic bookkeeping: ids, route cache, recycled route buffers.
#[derive(Debug, Clone, Default)]
struct Traffic {
    next_id: u32,
    routes: Vec<CachedRoute>,
    spare_routes: Vec<Vec<RouteEntry>>,
}

/// Vehicles the env's buffers are sized for up front, and route buffers allocated up front
/// (spawned vehicles reuse them; routes have 3 entries).
const PREALLOCATED_ROUTES: usize = 64;
const ROUTE_CAPACITY: usize = 8;

impl Traffic {
    /// Route buffers and the routes of every spawn lane to every exit, ready before the
    /// first step.
    fn new(network: &RoadNetwork) -> Self {
        let mut routes = Vec::new();
        for from in 0..4 {
            let Some(lane) = network.lane_index(OUTER_NODES[from], ENTRY_NODES[from], 0) else {
                continue;
            };
            for to in OUTER_NODES {
                if let Some(destination) = network.node_id(to) {
                    routes.push(CachedRoute {
                        from: lane,
                        destination,
                        route: network.plan_route(lane, destination, None),
                    });
                }
            }
        }
        Traffic {
            next_id: 0,
            routes,
            spare_routes: {
                let mut pool = Vec::with_capacity(PREALLOCATED_ROUTES);
                pool.resize_with(PREALLOCATED_ROUTES, || Vec::with_capacity(ROUTE_CAPACITY));
                pool
            },
        }
    }

    /// `plan_route_to(destination)` for `v`, into a recycled buffer.
    fn plan_route(&mut self, v: &mut Vehicle, network: &RoadNetwork, destination: NodeId) {
        let k = match self
            .routes
            .iter()
            .position(|c| c.from == v.lane_index && c.destination == destination)
        {
            Some(k) => k,
            None => {
                self.routes.push(CachedRoute {
                    from: v.lane_index,
                    destination,
                    route: network.plan_route(v.lane_index, destination, None),
                });
                self.routes.len() - 1
            }
        };
        let mut route = self.spare_routes.pop().unwrap_or_default();
        route.clear();
        route.extend_from_slice(&self.routes[k].route);
        v.route = route;
        v.has_route = true;
    }

    /// Keep `v`'s route buffer for a later spawn (the pool never grows past its initial
    /// capacity, so this never reallocates; extra buffers are freed).
    fn recycle(&mut self, v: &mut Vehicle) {
        let route = std::mem::take(&mut v.route);
        if route.capacity() > 0 && self.spare_routes.len() < self.spare_routes.capacity() {
            self.spare_routes.push(route);
        }
    }
}

/// The arguments of `_spawn_vehicle`.
#[derive(Debug, Clone, Copy)]
struct SpawnArgs {
    longitudinal_m: f64,
    position_deviation_m: f64,
    speed_deviation_mps: f64,
    probability: f64,
    go_straight: bool,
}

/// `IntersectionEnv._spawn_vehicle` (spec §6.4); returns the id of the appended vehicle.
fn spawn_vehicle(
    world: &mut World,
    traffic: &mut Traffic,
    draws: &mut dyn IntersectionDraws,
    args: SpawnArgs,
) -> Option<u32> {
    if draws.uniform() > args.probability {
        return None;
    }
    let [a, b] = draws.two_distinct_arms();
    let r0 = a % 4;
    let r1 = if args.go_straight {
        (r0 + 2) % 4
    } else {
        b % 4
    };
    let network = &world.network;
    let lane_index = network.lane_index(
        OUTER_NODES[usize::from(r0)],
        ENTRY_NODES[usize::from(r0)],
        0,
    )?;
    let lane = network.lane(lane_index);
    let s = args.longitudinal_m
        + SPAWN_OFFSET_M
        + finite_or_zero(draws.standard_normal()) * args.position_deviation_m;
    let speed =
        SPAWN_SPEED_MPS + finite_or_zero(draws.standard_normal()) * args.speed_deviation_mps;
    let position = lane.position(s, 0.0);
    if !(position.is_finite() && speed.is_finite()) {
        return None;
    }
    if world
        .vehicles
        .iter()
        .any(|v| (v.position - position).norm() < SPAWN_SPACING_M)
    {
        return None;
    }
    let mut v = Vehicle::idm(
        traffic.next_id,
        network,
        position,
        lane.heading_at(s),
        speed,
        None,
        IdmParams::INTERSECTION,
    );
    let destination = network.node_id(OUTER_NODES[usize::from(r1)])?;
    traffic.plan_route(&mut v, network, destination);
    // randomize_behavior
    let delta = draws.uniform_in(DELTA_RANGE[0], DELTA_RANGE[1]);
    v.idm.delta = if delta.is_finite() {
        delta
    } else {
        IdmParams::INTERSECTION.delta
    };
    let id = v.id;
    traffic.next_id = traffic.next_id.saturating_add(1);
    world.vehicles.push(v);
    Some(id)
}

/// Node names of the arms: outer ends `o0` … `o3`, box entries `ir0` … `ir3`.
const OUTER_NODES: [&str; 4] = ["o0", "o1", "o2", "o3"];
const ENTRY_NODES: [&str; 4] = ["ir0", "ir1", "ir2", "ir3"];

/// Remove every vehicle closer than [`EGO_CLEARANCE_M`] to `vehicles[ego]`, keeping the
/// order of the others. highway-env 1.12.1 iterates over a copy of the list
/// (`for v in self.road.vehicles.copy(): ... self.road.vehicles.remove(v)`), so every close
/// vehicle goes, also one right after another removed one. The removed vehicles are appended
/// to `removed`.
fn remove_near_ego(vehicles: &mut Vec<Vehicle>, ego_id: u32, removed: &mut Vec<Vehicle>) {
    let Some(ego_position) = vehicles.iter().find(|v| v.id == ego_id).map(|v| v.position) else {
        return;
    };
    let mut i = 0;
    while i < vehicles.len() {
        let v = &vehicles[i];
        if v.id != ego_id && (v.position - ego_position).norm() < EGO_CLEARANCE_M {
            removed.push(vehicles.remove(i));
        } else {
            i += 1;
        }
    }
}

/// Room in the world's buffers for [`PREALLOCATED_ROUTES`] vehicles.
fn reserve_world(world: &mut World) {
    let extra = PREALLOCATED_ROUTES.saturating_sub(world.vehicles.len());
    world.vehicles.reserve(extra);
    world
        .scratch
        .regulation
        .reserve(PREALLOCATED_ROUTES, &world.params.regulation);
}

/// highway-env's intersection-v0 environment (see the module docs).
#[derive(Debug, Clone)]
pub struct IntersectionEnv {
    /// The config the env was built with (used by every `reset`).
    cfg: IntersectionConfig,
    /// The config of the current episode: `cfg`, or a recording's.
    episode: IntersectionConfig,
    obs_config: KinematicsConfig,
    actions: Vec<MetaAction>,
    reward_params: IntersectionRewardParams,
    stock_network: RoadNetwork,
    world: World,
    /// Whether `world.network` is the stock network (a two-lane recording replaces it).
    world_is_stock: bool,
    /// highway-env's `np_random`: every draw of a reset and of the end-of-step spawns.
    rng: Generator,
    traffic: Traffic,
    obs_scratch: ObservationScratch,
    removed: Vec<u32>,
    removed_vehicles: Vec<Vehicle>,
    ego_id: u32,
    running: bool,
}

impl IntersectionEnv {
    /// A new environment (the config is validated). Call [`IntersectionEnv::reset`] before
    /// stepping.
    pub fn new(cfg: IntersectionConfig) -> Result<Self, IntersectionConfigError> {
        cfg.validate()?;
        let stock_network = RoadNetwork::intersection(1);
        let mut world = World::new(stock_network.clone(), cfg.sim_params())
            .map_err(|e| config_error("simulation_frequency_hz", e.to_string(), "-"))?;
        reserve_world(&mut world);
        let traffic = Traffic::new(&stock_network);
        Ok(IntersectionEnv {
            obs_config: cfg.observation.to_kinematics(),
            actions: cfg.meta_actions(),
            reward_params: cfg.reward_params(),
            episode: cfg.clone(),
            cfg,
            stock_network,
            world,
            world_is_stock: true,
            rng: Generator::from_seed(0),
            traffic,
            obs_scratch: ObservationScratch::with_capacity(PREALLOCATED_ROUTES),
            removed: Vec::with_capacity(PREALLOCATED_ROUTES),
            removed_vehicles: Vec::with_capacity(PREALLOCATED_ROUTES),
            ego_id: 0,
            running: false,
        })
    }

    /// The generator every draw comes from (highway-env's `np_random`).
    pub fn generator(&self) -> &Generator {
        &self.rng
    }

    /// Replace the generator (e.g. to carry one env's stream on in a rebuilt env).
    pub fn set_generator(&mut self, rng: Generator) {
        self.rng = rng;
    }

    /// The config the environment was built with.
    pub fn config(&self) -> &IntersectionConfig {
        &self.cfg
    }

    /// The config of the current episode: [`IntersectionEnv::config`] after
    /// [`IntersectionEnv::reset`], the recording's after
    /// [`IntersectionEnv::reset_from_recording`].
    pub fn episode_config(&self) -> &IntersectionConfig {
        &self.episode
    }

    /// (rows, features) of the observation of the current episode. (15, 7) by default.
    pub fn obs_shape(&self) -> (usize, usize) {
        (
            self.obs_config.vehicles_count,
            self.obs_config.features.len(),
        )
    }

    /// Length of the observation buffer: rows × features. 105 by default.
    pub fn obs_dim(&self) -> usize {
        self.obs_config.len()
    }

    /// Number of discrete actions of the current episode: 3 (SLOWER, IDLE, FASTER) by
    /// default, 5 with lateral actions.
    pub fn num_actions(&self) -> usize {
        self.actions.len()
    }

    /// The action names by index (`DiscreteMetaAction`'s order).
    pub fn action_names(&self) -> Vec<&'static str> {
        self.actions.iter().map(|a| a.name()).collect()
    }

    /// The simulation state.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The ego, once an episode has started.
    pub fn ego(&self) -> Option<&Vehicle> {
        self.world.vehicle(self.ego_id)
    }

    /// Whether an episode is running (reset done, not terminated or truncated).
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// env.time (s).
    pub fn time_s(&self) -> f64 {
        self.world.clock.time_s
    }

    /// Ids `_clear_vehicles` removed after the last step.
    pub fn removed_last_step(&self) -> &[u32] {
        &self.removed
    }

    fn check_buffer(obs: &[f32], expected: usize) -> Result<(), IntersectionEnvError> {
        if obs.len() != expected {
            return Err(IntersectionEnvError::BadBuffer {
                got: obs.len(),
                expected,
            });
        }
        Ok(())
    }

    /// Make `cfg` the config of the coming episode.
    fn adopt(&mut self, cfg: IntersectionConfig) {
        self.obs_config = cfg.observation.to_kinematics();
        self.actions = cfg.meta_actions();
        self.reward_params = cfg.reward_params();
        self.episode = cfg;
    }

    /// Drop every vehicle, keeping their route buffers.
    fn clear_world(&mut self) {
        for v in self.world.vehicles.iter_mut() {
            self.traffic.recycle(v);
        }
        self.world.vehicles.clear();
        self.world.clock = SimClock::default();
    }

    /// Start an episode from `seed`: highway-env's `reset(seed=seed)`, the generator seeded
    /// as Gymnasium seeds `np_random`.
    pub fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), IntersectionEnvError> {
        self.reset_entropy(u128::from(seed), obs)
    }

    /// [`IntersectionEnv::reset`] for any seed numpy's `SeedSequence` takes up to 2¹²⁸ (the
    /// 128-bit entropy Gymnasium draws from the OS when no seed is given).
    pub fn reset_entropy(
        &mut self,
        seed: u128,
        obs: &mut [f32],
    ) -> Result<(), IntersectionEnvError> {
        Self::check_buffer(obs, self.cfg.observation.len())?;
        self.rng = Generator::from_seed_sequence(&SeedSequence::new(seed));
        self.reset_continue(obs)
    }

    /// Start an episode without reseeding: highway-env's `reset()` after an earlier seeded
    /// one, the generator going on where the last episode left it (seed 0 before any).
    pub fn reset_continue(&mut self, obs: &mut [f32]) -> Result<(), IntersectionEnvError> {
        Self::check_buffer(obs, self.cfg.observation.len())?;
        // reset_inner borrows self mutably: draw from a copy of the (small, plain) state.
        let mut rng = self.rng.clone();
        self.reset_inner(&mut rng, obs);
        self.rng = rng;
        Ok(())
    }

    /// [`IntersectionEnv::reset`] with the reset's draws taken from `draws` (e.g. numpy's
    /// values of a recorded reset). The end-of-step spawns of the episode draw from the
    /// env's own generator as the last [`IntersectionEnv::reset`] left it (seed 0 before
    /// any).
    pub fn reset_with_draws(
        &mut self,
        draws: &mut dyn IntersectionDraws,
        obs: &mut [f32],
    ) -> Result<(), IntersectionEnvError> {
        Self::check_buffer(obs, self.cfg.observation.len())?;
        self.reset_inner(draws, obs);
        Ok(())
    }

    fn reset_inner(&mut self, draws: &mut dyn IntersectionDraws, obs: &mut [f32]) {
        self.running = false;
        self.adopt(self.cfg.clone());
        self.clear_world();
        if !self.world_is_stock {
            self.world.network = self.stock_network.clone();
            self.world_is_stock = true;
            // The cached routes were planned on the recording's network.
            self.traffic.routes = Traffic::new(&self.stock_network).routes;
        }
        self.world.params = self.episode.sim_params();
        self.removed.clear();
        self.traffic.next_id = 0;
        self.make_vehicles(draws);
        self.running = true;
        self.write_observation(obs);
    }

    /// `_make_vehicles(initial_vehicle_count)` (spec §6.3).
    fn make_vehicles(&mut self, draws: &mut dyn IntersectionDraws) {
        let n = self.episode.initial_vehicle_count;
        let p = INITIAL_SPAWN_PROBABILITY;
        if n >= 2 {
            // numpy's linspace(0, 80, n)[t] = t · (80 / (n − 1)) + 0.
            let step = INITIAL_SPAWN_SPAN_M / f64::from(n - 1);
            for t in 0..n - 1 {
                let args = SpawnArgs {
                    longitudinal_m: f64::from(t) * step + 0.0,
                    position_deviation_m: 1.0,
                    speed_deviation_mps: 1.0,
                    probability: p,
                    go_straight: false,
                };
                spawn_vehicle(&mut self.world, &mut self.traffic, draws, args);
            }
        }
        for _ in 0..WARM_UP_S * self.episode.simulation_frequency_hz {
            self.world.step_frame(None);
        }
        // The warm-up drives the road directly: env time and frames stay at 0.
        self.world.clock.env_steps = 0;
        self.world.clock.time_s = 0.0;
        let challenger = SpawnArgs {
            longitudinal_m: CHALLENGER_LONGITUDINAL_M,
            position_deviation_m: CHALLENGER_POSITION_DEVIATION_M,
            speed_deviation_mps: 0.0,
            probability: 1.0,
            go_straight: true,
        };
        spawn_vehicle(&mut self.world, &mut self.traffic, draws, challenger);

        let destination_arm = match self.episode.destination.as_deref() {
            Some(d) if !d.is_empty() => d.strip_prefix('o').and_then(|a| a.parse::<u8>().ok()),
            _ => Some(draws.integer_in(1, 4).clamp(1, 3) as u8),
        };
        let network = &self.world.network;
        let Some(lane_index) = network.lane_index("o0", "ir0", 0) else {
            return;
        };
        let lane = network.lane(lane_index);
        let z = finite_or_zero(draws.standard_normal());
        // `60 + 5 * np_random.normal(1)`, normal(1) = 1 + 1·z.
        let s = EGO_LONGITUDINAL_M + EGO_LONGITUDINAL_SCALE_M * (1.0 + z);
        let ego_id = self.traffic.next_id;
        let mut ego = Vehicle::ego(
            ego_id,
            network,
            lane.position(s, 0.0),
            lane.heading_at(EGO_LONGITUDINAL_M),
            lane.speed_limit_mps,
            None,
            &self.episode.action.target_speeds_mps,
            VehicleParams::HIGHWAY_ENV,
        );
        if let Some(dest) = destination_arm
            .and_then(|a| OUTER_NODES.get(usize::from(a)))
            .and_then(|name| network.node_id(name))
        {
            // plan_route_to(destination), from the route cache.
            self.traffic.plan_route(&mut ego, network, dest);
        }
        self.traffic.next_id = self.traffic.next_id.saturating_add(1);
        self.ego_id = ego_id;
        self.world.vehicles.push(ego);
        self.removed_vehicles.clear();
        remove_near_ego(&mut self.world.vehicles, ego_id, &mut self.removed_vehicles);
        for mut v in self.removed_vehicles.drain(..) {
            self.traffic.recycle(&mut v);
        }
    }

    /// Re-create a recorded episode's initial state (as the conformance replay does: every
    /// vehicle from `initial_state`, the regulated road's counter, no randomness), with the
    /// recording's config for this episode ([`IntersectionConfig::from_recording`] with this
    /// env's quirks) and its network (two-lane recordings too). `obs` must have the
    /// recording's observation length. The end-of-step spawns draw from a generator seeded
    /// with the recording's `env_seed` (they add nothing with the recordings'
    /// `spawn_probability` 0, unless a draw is exactly 0).
    pub fn reset_from_recording(
        &mut self,
        file: &EpisodeFile,
        obs: &mut [f32],
    ) -> Result<(), IntersectionEnvError> {
        let path = Path::new("<recording>");
        let recording_err =
            |e: &dyn std::fmt::Display| IntersectionEnvError::Recording(e.to_string());
        file.validate(path).map_err(|e| recording_err(&e))?;
        let cfg = IntersectionConfig::from_recording(&file.config, self.cfg.quirks);
        cfg.validate()
            .map_err(|e| recording_err(&format!("config.{e}")))?;
        Self::check_buffer(obs, cfg.observation.len())?;
        let world = initial_world(file, path, self.cfg.quirks).map_err(|e| recording_err(&e))?;
        self.running = false;
        self.clear_world();
        self.adopt(cfg);
        self.world_is_stock = file.config.lanes_per_direction.unwrap_or(1) == 1;
        if !self.world_is_stock {
            // Node ids differ on another network: plan its routes afresh.
            self.traffic.routes.clear();
        }
        self.world = world;
        reserve_world(&mut self.world);
        self.removed.clear();
        self.ego_id = file.initial_state.ego_id;
        self.traffic.next_id = self
            .world
            .vehicles
            .iter()
            .map(|v| v.id.saturating_add(1))
            .max()
            .unwrap_or(0);
        // The generator as `reset(seed=env_seed)` seeds it; where highway-env's reset left
        // it is not recorded, so later spawns draw other numbers than the recording's env.
        self.rng = Generator::from_seed(file.env_seed.unwrap_or(0) as u64);
        self.running = true;
        self.write_observation(obs);
        Ok(())
    }

    /// Write the ego's observation into `obs` (its length was checked).
    fn write_observation(&mut self, obs: &mut [f32]) {
        let Some(ego) = self.world.index_of(self.ego_id) else {
            obs.fill(0.0);
            return;
        };
        observe(
            &self.obs_config,
            &self.world.network,
            &self.world.vehicles,
            ego,
            &self.world.params.quirks,
            &mut self.obs_scratch,
            obs,
        );
    }

    /// Play `action` for one decision (see the module docs), write the observation of the
    /// state after it into `obs`, and return highway-env's reward, flags and info.
    pub fn step(
        &mut self,
        action: u32,
        obs: &mut [f32],
    ) -> Result<IntersectionStepInfo, IntersectionEnvError> {
        if !self.running {
            return Err(IntersectionEnvError::NotRunning);
        }
        Self::check_buffer(obs, self.obs_config.len())?;
        let meta = *self
            .actions
            .get(action as usize)
            .ok_or(IntersectionEnvError::BadAction(action, self.actions.len()))?;
        if self.world.index_of(self.ego_id).is_none() {
            self.running = false;
            return Err(IntersectionEnvError::NotRunning);
        }
        self.world.policy_step(Some(meta));
        self.write_observation(obs);
        let Some(info) = self.info() else {
            self.running = false;
            return Err(IntersectionEnvError::NotRunning);
        };
        self.clear_vehicles();
        let spawn = SpawnArgs {
            longitudinal_m: 0.0,
            position_deviation_m: 1.0,
            speed_deviation_mps: 1.0,
            probability: self.episode.spawn_probability,
            go_straight: false,
        };
        spawn_vehicle(&mut self.world, &mut self.traffic, &mut self.rng, spawn);
        if info.terminated || info.truncated {
            self.running = false;
        }
        Ok(info)
    }

    /// highway-env's reward, flags and info of the current state (`None` without an ego):
    /// what `step` returns, and what highway-env's `reset` reports in its info dict.
    pub fn info(&self) -> Option<IntersectionStepInfo> {
        let ego = self.world.vehicle(self.ego_id)?;
        let r = highway_env_intersection_reward(
            &self.reward_params,
            ego,
            &self.world.network,
            &self.world.params.quirks,
        );
        let time_s = self.world.clock.time_s;
        Some(IntersectionStepInfo {
            reward: r.reward,
            terminated: r.terminated,
            truncated: time_s >= self.episode.duration_s,
            speed_mps: ego.speed,
            crashed: r.crashed,
            arrived: r.arrived,
            collision_reward: r.components.collision_reward,
            high_speed_reward: r.components.high_speed_reward,
            arrived_reward: r.components.arrived_reward,
            on_road_reward: r.components.on_road_reward,
            time_s,
        })
    }

    /// `_clear_vehicles`: drop the non-ego vehicles that are leaving (exit lane, s ≥ 80 m)
    /// or have no route, keeping their route buffers.
    fn clear_vehicles(&mut self) {
        self.removed.clear();
        let network = &self.world.network;
        let traffic = &mut self.traffic;
        let removed = &mut self.removed;
        self.world.vehicles.retain_mut(|v| {
            let keep = v.kind == VehicleKind::Mdp || (v.has_route && !is_leaving(v, network));
            if !keep {
                removed.push(v.id);
                traffic.recycle(v);
            }
            keep
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::vehicle::controller::plan_route_to;

    fn dist(a: Vec2, b: Vec2) -> f64 {
        (a - b).norm()
    }

    fn env(cfg: IntersectionConfig) -> (IntersectionEnv, Vec<f32>) {
        let env = IntersectionEnv::new(cfg).unwrap();
        let obs = vec![0.0; env.obs_dim()];
        (env, obs)
    }

    /// A draw source that replays fixed values (then repeats the last ones).
    #[derive(Debug, Default)]
    struct Script {
        uniforms: Vec<f64>,
        normals: Vec<f64>,
        arms: Vec<[u8; 2]>,
        ranged: Vec<f64>,
        integers: Vec<u32>,
    }

    fn next<T: Copy>(v: &mut Vec<T>, fallback: T) -> T {
        if v.is_empty() {
            fallback
        } else {
            v.remove(0)
        }
    }

    impl IntersectionDraws for Script {
        fn uniform(&mut self) -> f64 {
            next(&mut self.uniforms, 2.0)
        }
        fn uniform_in(&mut self, low: f64, _high: f64) -> f64 {
            next(&mut self.ranged, low)
        }
        fn standard_normal(&mut self) -> f64 {
            next(&mut self.normals, 0.0)
        }
        fn two_distinct_arms(&mut self) -> [u8; 2] {
            next(&mut self.arms, [1, 3])
        }
        fn integer_in(&mut self, low: u32, _high: u32) -> u32 {
            next(&mut self.integers, low)
        }
    }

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
        let (e, _) = env(c);
        assert_eq!(e.obs_shape(), (15, 7));
        assert_eq!(e.obs_dim(), 105);
        assert_eq!(e.num_actions(), 3);
        assert_eq!(e.action_names(), vec!["SLOWER", "IDLE", "FASTER"]);
        let (e, _) = env(IntersectionConfig {
            action: IntersectionActionConfig {
                lateral: true,
                ..Default::default()
            },
            ..Default::default()
        });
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

    #[test]
    fn reward_formula_with_arrival_override_and_on_road_factor() {
        let net = RoadNetwork::intersection(1);
        let p = IntersectionConfig::default().reward_params();
        let q = Quirks::highway_env_1_12();
        let place = |from: &str, to: &str, s: f64, speed: f64| {
            let lane = net.lane(net.lane_index(from, to, 0).unwrap());
            Vehicle::ego(
                0,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                speed,
                None,
                &DEFAULT_TARGET_SPEEDS_MPS,
                VehicleParams::HIGHWAY_ENV,
            )
        };
        // Approach, 8 m/s: high speed 0.5.
        let v = place("o0", "ir0", 50.0, 8.0);
        let r = highway_env_intersection_reward(&p, &v, &net, &q);
        assert_eq!(r.components.high_speed_reward, 0.5);
        assert_eq!(r.reward, 0.5);
        assert!(!r.terminated && r.on_road && !r.arrived);
        // Crashed at 10 m/s: −5 + 1.
        let mut v = place("o0", "ir0", 50.0, 10.0);
        v.crashed = true;
        let r = highway_env_intersection_reward(&p, &v, &net, &q);
        assert_eq!(r.reward, -4.0);
        assert!(r.terminated && r.agent_terminated);
        // Arrived (s ≥ 25 on an exit) after a crash: the arrival reward overrides.
        let mut v = place("il1", "o1", 30.0, 2.0);
        v.crashed = true;
        let r = highway_env_intersection_reward(&p, &v, &net, &q);
        assert!(r.arrived);
        assert_eq!(r.reward, 1.0);
        let v = place("il1", "o1", 20.0, 9.0);
        assert!(!highway_env_intersection_reward(&p, &v, &net, &q).arrived);
        // Off the road: the reward is multiplied by 0; terminal only with offroad_terminal.
        let mut v = place("o0", "ir0", 50.0, 9.0);
        v.position.x += 3.0;
        let r = highway_env_intersection_reward(&p, &v, &net, &q);
        assert!(!r.on_road);
        assert_eq!(r.reward, 0.0);
        assert!(!r.terminated);
        let off = IntersectionRewardParams {
            offroad_terminal: true,
            ..p
        };
        assert!(highway_env_intersection_reward(&off, &v, &net, &q).terminated);
        // Normalised: (R + 5) / 6.
        let norm = IntersectionRewardParams {
            normalize_reward: true,
            ..p
        };
        let v = place("o0", "ir0", 50.0, 8.0);
        let r = highway_env_intersection_reward(&norm, &v, &net, &q);
        assert!((r.reward - 5.5 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn same_seed_same_episode_other_seed_other_episode() {
        let (mut e, mut obs) = env(IntersectionConfig::default());
        let run = |e: &mut IntersectionEnv, obs: &mut Vec<f32>, seed| {
            e.reset(seed, obs).unwrap();
            let mut trace = vec![obs.clone()];
            let mut infos = Vec::new();
            let mut t = 0u32;
            while e.is_running() {
                infos.push(e.step(t % 3, obs).unwrap());
                trace.push(obs.clone());
                t += 1;
            }
            (trace, infos, e.world().vehicles.clone())
        };
        let a = run(&mut e, &mut obs, 5);
        let b = run(&mut e, &mut obs, 5);
        assert_eq!(a.0, b.0);
        assert_eq!(a.1, b.1);
        assert_eq!(a.2, b.2);
        let c = run(&mut e, &mut obs, 6);
        assert_ne!(a.0, c.0);
    }

    #[test]
    fn errors_before_reset_bad_action_bad_buffer() {
        let (mut e, mut obs) = env(IntersectionConfig::default());
        assert_eq!(e.step(1, &mut obs), Err(IntersectionEnvError::NotRunning));
        let mut short = vec![0.0; 3];
        assert_eq!(
            e.reset(1, &mut short),
            Err(IntersectionEnvError::BadBuffer {
                got: 3,
                expected: 105
            })
        );
        e.reset(1, &mut obs).unwrap();
        let err = e.step(3, &mut obs).unwrap_err();
        assert_eq!(err, IntersectionEnvError::BadAction(3, 3));
        assert_eq!(err.to_string(), "action 3 is out of range: expected 0..3");
        assert_eq!(
            e.step(u32::MAX, &mut obs),
            Err(IntersectionEnvError::BadAction(u32::MAX, 3))
        );
        assert!(matches!(
            e.step(1, &mut short),
            Err(IntersectionEnvError::BadBuffer { got: 3, .. })
        ));
        // Refused calls leave the episode untouched.
        assert_eq!(e.time_s(), 0.0);
        assert!(e.step(1, &mut obs).is_ok());
    }

    /// Regression: the initial spawns once used `config.spawn_probability`; highway-env's
    /// `_make_vehicles` calls `_spawn_vehicle` with its default 0.6 (seen as different resets
    /// from highway-env's with `spawn_probability = 0.9`).
    #[test]
    fn initial_spawns_ignore_spawn_probability() {
        let counts = |p: f64| -> Vec<usize> {
            let (mut e, mut obs) = env(IntersectionConfig {
                spawn_probability: p,
                ..Default::default()
            });
            (0..20)
                .map(|seed| {
                    e.reset(seed, &mut obs).unwrap();
                    e.world().vehicles.len()
                })
                .collect()
        };
        let default = counts(0.6);
        assert_eq!(counts(0.0), default);
        assert_eq!(counts(1.0), default);
        assert!(default.iter().all(|&n| n > 1), "{default:?}");
    }

    #[test]
    fn truncated_after_13_steps_then_not_running() {
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            spawn_probability: 0.0,
            destination: Some("o2".into()),
            ..Default::default()
        });
        // SLOWER to a stop on an empty road: never arrives, never crashes.
        e.reset(3, &mut obs).unwrap();
        for k in 1..=13 {
            let info = e.step(0, &mut obs).unwrap();
            assert_eq!(info.time_s, k as f64);
            assert!(!info.terminated);
            assert_eq!(info.truncated, k == 13, "step {k}");
        }
        assert!(!e.is_running());
        assert_eq!(e.step(1, &mut obs), Err(IntersectionEnvError::NotRunning));
    }

    #[test]
    fn ego_start_follows_make_vehicles() {
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            ..Default::default()
        });
        let net = RoadNetwork::intersection(1);
        let lane = net.lane(net.lane_index("o0", "ir0", 0).unwrap());
        for z in [-1.5, 0.0, 0.7] {
            // No initial spawns; the challenger is rejected by its uniform (2 > 1).
            let mut script = Script {
                normals: vec![z],
                ..Default::default()
            };
            e.reset_with_draws(&mut script, &mut obs).unwrap();
            let ego = e.ego().unwrap();
            assert_eq!(e.world().vehicles.len(), 1);
            let (s, r) = lane.local_coordinates(ego.position);
            assert!((s - (65.0 + 5.0 * z)).abs() < 1e-12 && r.abs() < 1e-12);
            assert_eq!(ego.heading, lane.heading_at(60.0));
            assert_eq!(ego.speed, 10.0);
            assert_eq!(ego.speed_index, 2);
            assert_eq!(ego.target_speed, 9.0);
            assert_eq!(ego.kind, VehicleKind::Mdp);
            let names: Vec<&str> = ego.route.iter().map(|r| net.node_name(r.to)).collect();
            assert_eq!(names, ["ir0", "il1", "o1"]);
            assert_eq!(e.world().clock.road_steps, 45);
            assert_eq!(e.world().clock.env_steps, 0);
            assert_eq!(e.time_s(), 0.0);
            assert_eq!(obs[0], 1.0);
        }
        // Without a destination the ego's exit is "o" + integers(1, 4), drawn before the
        // position.
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            destination: None,
            ..Default::default()
        });
        for k in 1..=3u32 {
            let mut script = Script {
                integers: vec![k],
                normals: vec![0.0],
                ..Default::default()
            };
            e.reset_with_draws(&mut script, &mut obs).unwrap();
            let last = e.ego().unwrap().route.last().unwrap().to;
            assert_eq!(e.world().network.node_name(last), format!("o{k}"));
        }
        let mut seen = [false; 4];
        for seed in 0..40 {
            e.reset(seed, &mut obs).unwrap();
            let last = e.ego().unwrap().route.last().unwrap().to;
            let name = e.world().network.node_name(last);
            seen[usize::from(name.as_bytes()[1] - b'0')] = true;
        }
        assert_eq!(seen, [false, true, true, true]);
    }

    #[test]
    fn spawn_places_on_the_approach_and_rejects_within_15_m() {
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            ..Default::default()
        });
        e.reset_with_draws(&mut Script::default(), &mut obs)
            .unwrap();
        let net = e.world().network.clone();
        let mut traffic = Traffic {
            next_id: 10,
            ..Default::default()
        };
        let args = SpawnArgs {
            longitudinal_m: 0.0,
            position_deviation_m: 1.0,
            speed_deviation_mps: 1.0,
            probability: 0.6,
            go_straight: false,
        };
        let mut world = e.world.clone();
        // u = 0.7 > 0.6: nothing drawn after the uniform.
        let mut script = Script {
            uniforms: vec![0.7],
            ..Default::default()
        };
        assert_eq!(
            spawn_vehicle(&mut world, &mut traffic, &mut script, args),
            None
        );
        assert_eq!(world.vehicles.len(), 1);
        // u = 0.6 passes (u > p is the rejection); arms (2, 0), s = 5 + 0.5, v = 8 − 0.25.
        let mut script = Script {
            uniforms: vec![0.6],
            arms: vec![[2, 0]],
            normals: vec![0.5, -0.25],
            ranged: vec![3.9],
            ..Default::default()
        };
        assert_eq!(
            spawn_vehicle(&mut world, &mut traffic, &mut script, args),
            Some(10)
        );
        let v = world.vehicles.last().unwrap();
        let lane_index = net.lane_index("o2", "ir2", 0).unwrap();
        assert_eq!(v.lane_index, lane_index);
        let (s, _) = net.lane(lane_index).local_coordinates(v.position);
        assert!((s - 5.5).abs() < 1e-12);
        assert_eq!(v.speed, 7.75);
        assert_eq!(v.target_speed, 7.75);
        assert_eq!(v.idm.delta, 3.9);
        assert_eq!(v.idm.distance_wanted_m, 7.0);
        assert_eq!(v.kind, VehicleKind::Idm);
        assert_eq!(net.node_name(v.route.last().unwrap().to), "o0");
        assert!(script.ranged.is_empty() && script.normals.is_empty());
        // Same arm, 10 m further: within 15 m of the last one → discarded before δ.
        let mut script = Script {
            uniforms: vec![0.0],
            arms: vec![[2, 1]],
            normals: vec![10.0, 0.0],
            ranged: vec![4.4],
            ..Default::default()
        };
        assert_eq!(
            spawn_vehicle(&mut world, &mut traffic, &mut script, args),
            None
        );
        assert_eq!(
            script.ranged,
            vec![4.4],
            "δ is not drawn for a rejected spawn"
        );
        // 16 m further: accepted, id 11. Straight on overrides the second arm.
        let mut script = Script {
            uniforms: vec![0.0],
            arms: vec![[2, 1]],
            normals: vec![16.0, 0.0],
            ..Default::default()
        };
        let straight = SpawnArgs {
            go_straight: true,
            ..args
        };
        assert_eq!(
            spawn_vehicle(&mut world, &mut traffic, &mut script, straight),
            Some(11)
        );
        let v = world.vehicles.last().unwrap();
        assert_eq!(net.node_name(v.route.last().unwrap().to), "o0");
        assert!(dist(v.position, world.vehicles[1].position) >= 15.0);
    }

    /// Regression: the port once skipped the vehicle after a removed one (Python's
    /// remove-while-iterating), but highway-env 1.12.1 iterates over a copy; seeds 28, 33,
    /// 39, 45 and 49 of intersection-v0 kept a vehicle 5 m ahead of the ego.
    #[test]
    fn clean_up_near_the_ego_removes_every_close_vehicle() {
        let net = RoadNetwork::intersection(1);
        let lane = net.lane(net.lane_index("o0", "ir0", 0).unwrap());
        let at = |id, s: f64| {
            Vehicle::idm(
                id,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                8.0,
                None,
                IdmParams::INTERSECTION,
            )
        };
        let mut ego = at(9, 60.0);
        ego.kind = VehicleKind::Mdp;
        // 1 and 2 are both close and adjacent in the list: both go. 4 is close too, after a
        // far one: removed.
        let mut vehicles = vec![
            at(0, 0.0),
            at(1, 50.0),
            at(2, 70.0),
            at(3, 10.0),
            at(4, 45.0),
            ego,
        ];
        let mut removed = Vec::new();
        remove_near_ego(&mut vehicles, 9, &mut removed);
        let ids: Vec<u32> = vehicles.iter().map(|v| v.id).collect();
        assert_eq!(ids, vec![0, 3, 9]);
        let gone: Vec<u32> = removed.iter().map(|v| v.id).collect();
        assert_eq!(gone, vec![1, 2, 4]);
    }

    #[test]
    fn end_of_step_spawn_and_clear_vehicles() {
        // p = 1: every step appends a vehicle unless the 15 m test rejects it.
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            spawn_probability: 1.0,
            ..Default::default()
        });
        let mut spawned = 0;
        for seed in 0..6 {
            e.reset(seed, &mut obs).unwrap();
            while e.is_running() {
                let before: Vec<u32> = e.world().vehicles.iter().map(|v| v.id).collect();
                let next_id = e.traffic.next_id;
                e.step(1, &mut obs).unwrap();
                let after = &e.world().vehicles;
                let new: Vec<&Vehicle> = after.iter().filter(|v| v.id >= next_id).collect();
                assert!(new.len() <= 1);
                for v in &new {
                    spawned += 1;
                    assert!(!before.contains(&v.id));
                    assert_eq!(v.id, after.last().unwrap().id, "appended last");
                    let li = v.lane_index;
                    let name = |n| e.world().network.node_name(n).to_string();
                    assert!(name(li.from).starts_with('o') && name(li.to).starts_with("ir"));
                    let (s, _) = e.world().network.lane(li).local_coordinates(v.position);
                    assert!((s - 5.0).abs() < 6.0, "s = {s}");
                    assert!((v.speed - 8.0).abs() < 6.0);
                    assert!((3.5..4.5).contains(&v.idm.delta));
                    for w in after.iter().filter(|w| w.id != v.id) {
                        assert!(dist(w.position, v.position) >= 15.0);
                    }
                }
            }
        }
        assert!(spawned >= 20, "{spawned} spawns in 6 episodes at p = 1");

        // _clear_vehicles: a non-ego vehicle at s ≥ 80 on an exit lane goes, one at 79
        // stays; a vehicle without a route goes; the ego stays.
        let (mut e, mut obs) = env(IntersectionConfig {
            initial_vehicle_count: 0,
            spawn_probability: 0.0,
            ..Default::default()
        });
        e.reset(0, &mut obs).unwrap();
        let net = e.world.network.clone();
        let exit = net.lane_index("il2", "o2", 0).unwrap();
        let lane = net.lane(exit);
        let mk = |id, s: f64| {
            let mut v = Vehicle::idm(
                id,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                0.0,
                None,
                IdmParams::INTERSECTION,
            );
            plan_route_to(&mut v, &net, net.node_id("o2").unwrap(), None);
            v
        };
        let mut routeless = mk(52, 30.0);
        routeless.has_route = false;
        routeless.route.clear();
        e.world.vehicles.insert(0, mk(50, 81.0));
        e.world.vehicles.insert(1, mk(51, 75.0));
        e.world.vehicles.insert(2, routeless);
        e.step(1, &mut obs).unwrap();
        assert_eq!(e.removed_last_step(), &[50, 52]);
        assert!(e.world().vehicle(51).is_some() && e.ego().is_some());
        // Removed at the end of the step: the returned observation still shows them.
        let rows = obs.chunks(7).filter(|r| r[0] == 1.0).count();
        assert!(rows >= 2);
    }

    #[test]
    fn initial_spawns_use_linspace_and_the_challenger_goes_straight() {
        let (mut e, mut obs) = env(IntersectionConfig::default());
        // Nine initial attempts all on arm 1 → 3 at s = 5 + 80·t/9 (every second one is
        // within 15 m of the previous), then the challenger (arms (2, x) → straight to o0).
        let mut script = Script {
            uniforms: vec![0.0; 10],
            arms: (0..9).map(|_| [1, 2]).chain([[2, 3]]).collect(),
            normals: vec![0.0; 20],
            ranged: vec![4.0; 10],
            ..Default::default()
        };
        e.reset_with_draws(&mut script, &mut obs).unwrap();
        let w = e.world();
        let ids: Vec<u32> = w.vehicles.iter().map(|v| v.id).collect();
        // t = 0, 2, 4, 6, 8 are kept (8.9 m apart is too close, 17.8 m is not); the ego is
        // at s ≈ 65 on arm 0, far from all; the challenger is id 5.
        assert_eq!(ids, vec![0, 1, 2, 3, 4, 5, 6]);
        let challenger = w.vehicle(5).unwrap();
        assert_eq!(
            w.network.node_name(challenger.route.last().unwrap().to),
            "o0"
        );
        assert_eq!(w.network.node_name(challenger.lane_index.from), "o2");
        assert_eq!(challenger.speed, 8.0);
        assert_eq!(e.ego().unwrap().id, 6);
        assert_eq!(w.vehicles.last().unwrap().id, 6, "the ego is appended last");
    }
}
