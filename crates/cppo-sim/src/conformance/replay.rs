//! The replay of a recorded episode: the world rebuilt from `initial_state` alone, then the
//! recorded actions played through the stock `IntersectionEnv.step` logic (see
//! [`crate::conformance`]). The stock environment's step sits here with the replayed types
//! it returns.

use crate::envs::intersection::{
    highway_env_intersection_reward, IntersectionReward, IntersectionRewardParams,
};
use crate::episode::{
    initial_world, meta_action_names, EpisodeError, EpisodeFile, RewardComponents,
};
use crate::math::Vec2;
use crate::observation::{observe, KinematicsConfig, ObservationScratch};
use crate::quirks::Quirks;
use crate::road::network::{LaneIndex, RoadNetwork};
use crate::vehicle::controller::{available_actions, MetaAction};
use crate::vehicle::Vehicle;
use crate::world::World;
use std::path::Path;

/// One vehicle after one replayed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSnapshot {
    pub id: u32,
    pub position: Vec2,
    pub heading: f64,
    pub speed: f64,
    pub lane: LaneIndex,
    pub crashed: bool,
    pub yielding: bool,
    pub target_speed: f64,
    pub target_lane: LaneIndex,
    pub steering: f64,
    pub acceleration: f64,
    pub impact: Option<Vec2>,
}

impl VehicleSnapshot {
    fn of(v: &Vehicle) -> Self {
        VehicleSnapshot {
            id: v.id,
            position: v.position,
            heading: v.heading,
            speed: v.speed,
            lane: v.lane_index,
            crashed: v.crashed,
            yielding: v.is_yielding,
            target_speed: v.target_speed,
            target_lane: v.target_lane_index,
            steering: v.action.steering_rad,
            acceleration: v.action.acceleration_mps2,
            impact: v.impact,
        }
    }
}

/// One replayed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedFrame {
    pub frame: u64,
    pub road_steps: u64,
    pub regulation: bool,
    pub vehicles: Vec<VehicleSnapshot>,
}

/// The info dict of a replayed step.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedInfo {
    pub speed: f64,
    pub crashed: bool,
    pub rewards: RewardComponents,
    pub agent_reward: f64,
    pub agent_terminated: bool,
}

/// One replayed policy step.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedStep {
    pub action: u32,
    /// Available action indices before the step, in highway-env's order.
    pub available_actions: Vec<u32>,
    pub time: f64,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: ReplayedInfo,
    /// rows × columns, row-major.
    pub obs: Vec<f32>,
    pub removed: Vec<u32>,
    pub frames: Vec<ReplayedFrame>,
}

/// Everything a replay produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayResult {
    pub network: RoadNetwork,
    pub obs_columns: usize,
    pub initial_observation: Vec<f32>,
    pub reset_info: ReplayedInfo,
    pub steps: Vec<ReplayedStep>,
}

/// The stock intersection env's reward, termination and info around a [`World`].
struct StockEnv<'a> {
    file: &'a EpisodeFile,
    world: World,
    ego_id: u32,
    obs_config: KinematicsConfig,
    obs_scratch: ObservationScratch,
}

impl StockEnv<'_> {
    fn ego(&self) -> &Vehicle {
        self.world
            .vehicle(self.ego_id)
            .expect("the ego is never removed")
    }

    fn observe(&mut self) -> Vec<f32> {
        let mut out = vec![0.0f32; self.obs_config.len()];
        let ego = self
            .world
            .index_of(self.ego_id)
            .expect("the ego is never removed");
        observe(
            &self.obs_config,
            &self.world.network,
            &self.world.vehicles,
            ego,
            &self.world.params.quirks,
            &mut self.obs_scratch,
            &mut out,
        );
        out
    }

    /// highway-env's reward, termination and info of the ego, from the one implementation
    /// shared with the environment ([`highway_env_intersection_reward`]).
    fn reward(&self) -> IntersectionReward {
        highway_env_intersection_reward(
            &IntersectionRewardParams::from_recording(&self.file.config),
            self.ego(),
            &self.world.network,
            &self.world.params.quirks,
        )
    }

    fn info(&self) -> ReplayedInfo {
        let r = self.reward();
        ReplayedInfo {
            speed: self.ego().speed,
            crashed: r.crashed,
            rewards: r.components,
            agent_reward: r.reward,
            agent_terminated: r.agent_terminated,
        }
    }

    fn terminated(&self) -> bool {
        self.reward().terminated
    }

    /// `get_available_actions()` as indices of the configured action space.
    fn available_actions(&self) -> Vec<u32> {
        let a = &self.file.config.action;
        available_action_indices(self.ego(), &self.world.network, a.lateral, a.longitudinal)
    }
}

/// highway-env's `get_available_actions()` for `ego`, as indices of the `DiscreteMetaAction`
/// space with the given axes, in highway-env's order (IDLE, LANE_LEFT, LANE_RIGHT, FASTER,
/// SLOWER; actions the space lacks are left out).
pub fn available_action_indices(
    ego: &Vehicle,
    network: &RoadNetwork,
    lateral: bool,
    longitudinal: bool,
) -> Vec<u32> {
    let names = meta_action_names(lateral, longitudinal);
    let mask = available_actions(ego, network);
    let mut out = Vec::new();
    let order = [
        MetaAction::Idle,
        MetaAction::LaneLeft,
        MetaAction::LaneRight,
        MetaAction::Faster,
        MetaAction::Slower,
    ];
    for action in order {
        if !mask[action.index() as usize] {
            continue;
        }
        if let Some(k) = names.iter().position(|n| *n == action.name()) {
            out.push(k as u32);
        }
    }
    out
}

/// Replay `file` from its initial state and actions with highway-env's quirks (the file is
/// validated first).
pub fn replay(file: &EpisodeFile, path: &Path) -> Result<ReplayResult, EpisodeError> {
    replay_with(file, path, Quirks::highway_env_1_12())
}

/// [`replay`] with other quirk switches (to see which recorded behaviour a quirk explains).
pub fn replay_with(
    file: &EpisodeFile,
    path: &Path,
    quirks: Quirks,
) -> Result<ReplayResult, EpisodeError> {
    file.validate(path)?;
    let world = initial_world(file, path, quirks)?;
    let obs_config = file.config.observation.to_kinematics_config();
    let mut env = StockEnv {
        file,
        ego_id: file.initial_state.ego_id,
        world,
        obs_config,
        obs_scratch: ObservationScratch::default(),
    };
    let names = meta_action_names(file.config.action.lateral, file.config.action.longitudinal);
    let initial_observation = env.observe();
    let reset_info = env.info();
    let mut steps = Vec::with_capacity(file.actions.len());
    for &action in &file.actions {
        let meta = names
            .get(action as usize)
            .and_then(|n| MetaAction::from_name(n))
            .expect("validated action index");
        let available = env.available_actions();
        let mut frames = Vec::new();
        let ego_id = env.ego_id;
        env.world
            .policy_step_with(Some(meta), |vehicles, clock, report| {
                frames.push(ReplayedFrame {
                    frame: clock.env_steps,
                    road_steps: clock.road_steps,
                    regulation: report.regulation_ran,
                    vehicles: vehicles.iter().map(VehicleSnapshot::of).collect(),
                });
            });
        debug_assert!(env.world.vehicle(ego_id).is_some());
        let obs = env.observe();
        let info = env.info();
        let terminated = env.terminated();
        let truncated = env.world.clock.time_s >= file.config.duration;
        let mut removed = Vec::new();
        env.world.remove_leaving_vehicles(&mut removed);
        steps.push(ReplayedStep {
            action,
            available_actions: available,
            time: env.world.clock.time_s,
            reward: info.agent_reward,
            terminated,
            truncated,
            info,
            obs,
            removed,
            frames,
        });
    }
    Ok(ReplayResult {
        obs_columns: env.obs_config.features.len(),
        network: env.world.network,
        initial_observation,
        reset_info,
        steps,
    })
}
