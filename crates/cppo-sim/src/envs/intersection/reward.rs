//! highway-env's intersection reward, termination and per-agent info
//! (`_agent_rewards`, `_agent_reward`, `_is_terminated`), shared by the env and the
//! conformance replay.

use crate::episode::{EpisodeConfig, RewardComponents};
use crate::math::lmap;
use crate::quirks::Quirks;
use crate::road::network::RoadNetwork;
use crate::vehicle::{kinematics, Vehicle};
use crate::world::{has_arrived, ARRIVAL_EXIT_DISTANCE_M};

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
