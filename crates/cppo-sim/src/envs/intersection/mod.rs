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

pub mod batch;
mod config;
mod observer;
mod reward;
mod spawning;
#[cfg(test)]
mod tests;

pub use config::*;
pub use reward::*;
pub use spawning::{
    IntersectionDraws, CHALLENGER_LONGITUDINAL_M, CHALLENGER_POSITION_DEVIATION_M, DELTA_RANGE,
    EGO_CLEARANCE_M, EGO_LONGITUDINAL_M, EGO_LONGITUDINAL_SCALE_M, INITIAL_SPAWN_PROBABILITY,
    INITIAL_SPAWN_SPAN_M, SPAWN_OFFSET_M, SPAWN_SPACING_M, SPAWN_SPEED_MPS, WARM_UP_S,
};

use crate::action::{ActionKind, ContinuousActionConfig};
use crate::episode::{initial_world, EpisodeFile};
use crate::numpy_random::{Generator, SeedSequence};
use crate::road::network::RoadNetwork;
use crate::vehicle::controller::MetaAction;
use crate::vehicle::{LowLevelAction, Vehicle, VehicleKind, VehicleParams};
use crate::world::{is_leaving, SimClock, World};
use observer::Observer;
use spawning::{
    finite_or_zero, remove_near_ego, reserve_world, spawn_vehicle, SpawnArgs, Traffic, ENTRY_NODES,
    OUTER_NODES, PREALLOCATED_ROUTES,
};
use std::path::Path;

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

/// One controlled vehicle's share of a step: highway-env's `_agent_rewards`,
/// `_agent_reward` and `_agent_is_terminal` of that vehicle (`info["agents_rewards"][k]`,
/// `info["agents_terminated"][k]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentStepInfo {
    /// `_agent_reward(vehicle)`.
    pub reward: f64,
    /// `_agent_is_terminal(vehicle)`: crashed or arrived.
    pub terminated: bool,
    pub speed_mps: f64,
    pub crashed: bool,
    pub arrived: bool,
    pub on_road: bool,
    /// `_agent_rewards(vehicle)`.
    pub collision_reward: f64,
    pub high_speed_reward: f64,
    pub arrived_reward: f64,
    pub on_road_reward: f64,
}

/// Why a call on the environment was refused.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IntersectionEnvError {
    #[error("step called before reset or after the episode ended; call reset first")]
    NotRunning,
    /// The action, and the number of actions.
    #[error("action {0} is out of range: expected 0..{1}")]
    BadAction(u32, usize),
    /// Actions given, and the number of controlled vehicles.
    #[error("{got} actions for {expected} controlled vehicles: expected 1 to {expected}")]
    BadAgentCount { got: usize, expected: usize },
    #[error("observation buffer has length {got}, expected {expected}")]
    BadBuffer { got: usize, expected: usize },
    #[error("cannot re-create the recorded episode: {0}")]
    Recording(String),
    /// The action type of the episode, and what the call needs.
    #[error("this env's action type is {0}: {1}")]
    WrongActionType(&'static str, &'static str),
    /// A continuous action of the wrong length or with a non-finite value.
    #[error("continuous action {got:?}: expected {expected} finite values")]
    BadContinuousAction { got: Vec<f64>, expected: usize },
}

/// How the ego's actions are executed (`config["action"]["type"]`).
#[derive(Debug, Clone)]
enum EgoControls {
    /// `DiscreteMetaAction`: the meta-actions by index.
    Meta(Vec<MetaAction>),
    /// `ContinuousAction`.
    Continuous(ContinuousActionConfig),
    /// `DiscreteAction`: the command of each action index.
    Discrete(Vec<LowLevelAction>),
}

impl EgoControls {
    fn of(cfg: &IntersectionConfig) -> Self {
        let a = &cfg.action;
        match a.kind {
            ActionKind::DiscreteMetaAction => EgoControls::Meta(cfg.meta_actions()),
            ActionKind::ContinuousAction => EgoControls::Continuous(a.continuous()),
            ActionKind::DiscreteAction => {
                EgoControls::Discrete(a.continuous().discrete_commands(a.actions_per_axis))
            }
        }
    }
}

/// One decision's input: a meta-action, or a low-level command with `ContinuousAction`'s
/// speed guard.
#[derive(Debug, Clone, Copy)]
enum EgoInput {
    Meta(MetaAction),
    Command(LowLevelAction, Option<[f64; 2]>),
}

/// highway-env's intersection-v0 environment (see the module docs).
#[derive(Debug, Clone)]
pub struct IntersectionEnv {
    /// The config the env was built with (used by every `reset`).
    cfg: IntersectionConfig,
    /// The config of the current episode: `cfg`, or a recording's.
    episode: IntersectionConfig,
    observer: Observer,
    controls: EgoControls,
    reward_params: IntersectionRewardParams,
    stock_network: RoadNetwork,
    world: World,
    /// Whether `world.network` is the stock network (a two-lane recording replaces it).
    world_is_stock: bool,
    /// highway-env's `np_random`: every draw of a reset and of the end-of-step spawns.
    rng: Generator,
    traffic: Traffic,
    removed: Vec<u32>,
    removed_vehicles: Vec<Vehicle>,
    /// The controlled vehicles' ids, in agent order (highway-env's `controlled_vehicles`;
    /// the first is `env.vehicle`).
    controlled: Vec<u32>,
    /// One decision's inputs, one per controlled vehicle (reused).
    inputs: Vec<EgoInput>,
    /// One decision's meta-actions with their vehicles' indices (reused).
    commands: Vec<(usize, MetaAction)>,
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
            observer: Observer::new(&cfg, PREALLOCATED_ROUTES),
            controls: EgoControls::of(&cfg),
            reward_params: cfg.reward_params(),
            episode: cfg.clone(),
            cfg,
            stock_network,
            world,
            world_is_stock: true,
            rng: Generator::from_seed(0),
            traffic,
            removed: Vec::with_capacity(PREALLOCATED_ROUTES),
            removed_vehicles: Vec::with_capacity(PREALLOCATED_ROUTES),
            controlled: Vec::with_capacity(MAX_CONTROLLED_VEHICLES as usize),
            inputs: Vec::with_capacity(MAX_CONTROLLED_VEHICLES as usize),
            commands: Vec::with_capacity(MAX_CONTROLLED_VEHICLES as usize),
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

    /// numpy's shape of the observation of the current episode: (rows, features) = (15, 7)
    /// by default.
    pub fn obs_shape(&self) -> Vec<usize> {
        self.observer.shape().to_vec()
    }

    /// Length of one controlled vehicle's observation: rows × features. 105 by default.
    pub fn obs_dim(&self) -> usize {
        self.observer.len()
    }

    /// Number of controlled vehicles (agents) of the current episode's config: 1 by
    /// default, `controlled_vehicles` in general.
    pub fn agent_count(&self) -> usize {
        self.episode.controlled_vehicles as usize
    }

    /// Length of the observation buffer of `reset` and `step`: one [`obs_dim`] block per
    /// agent, in agent order.
    ///
    /// [`obs_dim`]: IntersectionEnv::obs_dim
    pub fn obs_buffer_len(&self) -> usize {
        self.observer.len() * self.agent_count()
    }

    /// Number of discrete actions of the current episode: 3 (SLOWER, IDLE, FASTER) by
    /// default, 5 with lateral actions, `actions_per_axis^axes` for `DiscreteAction`, 0 for
    /// `ContinuousAction`.
    pub fn num_actions(&self) -> usize {
        match &self.controls {
            EgoControls::Meta(actions) => actions.len(),
            EgoControls::Discrete(commands) => commands.len(),
            EgoControls::Continuous(_) => 0,
        }
    }

    /// The action type of the current episode.
    pub fn action_kind(&self) -> ActionKind {
        self.episode.action.kind
    }

    /// `ContinuousAction`'s number of axes (1 or 2); `None` for the discrete types.
    pub fn continuous_action_size(&self) -> Option<usize> {
        match &self.controls {
            EgoControls::Continuous(cfg) => Some(cfg.size()),
            _ => None,
        }
    }

    /// The meta-action names by index (`DiscreteMetaAction`'s order); empty for the other
    /// action types.
    pub fn action_names(&self) -> Vec<&'static str> {
        match &self.controls {
            EgoControls::Meta(actions) => actions.iter().map(|a| a.name()).collect(),
            _ => Vec::new(),
        }
    }

    /// The simulation state.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The ego (the first controlled vehicle), once an episode has started.
    pub fn ego(&self) -> Option<&Vehicle> {
        self.controlled
            .first()
            .and_then(|&id| self.world.vehicle(id))
    }

    /// The controlled vehicles' ids, in agent order.
    pub fn controlled_ids(&self) -> &[u32] {
        &self.controlled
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
        self.observer = Observer::new(&cfg, PREALLOCATED_ROUTES);
        self.controls = EgoControls::of(&cfg);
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
        Self::check_buffer(
            obs,
            self.cfg.observation_len() * self.cfg.controlled_vehicles as usize,
        )?;
        self.rng = Generator::from_seed_sequence(&SeedSequence::new(seed));
        self.reset_continue(obs)
    }

    /// Start an episode without reseeding: highway-env's `reset()` after an earlier seeded
    /// one, the generator going on where the last episode left it (seed 0 before any).
    pub fn reset_continue(&mut self, obs: &mut [f32]) -> Result<(), IntersectionEnvError> {
        Self::check_buffer(
            obs,
            self.cfg.observation_len() * self.cfg.controlled_vehicles as usize,
        )?;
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
        Self::check_buffer(
            obs,
            self.cfg.observation_len() * self.cfg.controlled_vehicles as usize,
        )?;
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

        self.controlled.clear();
        for agent in 0..self.episode.controlled_vehicles {
            self.spawn_controlled(agent, draws);
        }
    }

    /// Controlled vehicle `agent` of `_make_vehicles` (spec §6.3 step 4–5): on
    /// `o{agent mod 4} → ir{agent mod 4}`, its destination drawn when the config has none,
    /// appended, then the traffic within 20 m of it removed.
    fn spawn_controlled(&mut self, agent: u32, draws: &mut dyn IntersectionDraws) {
        let arm = (agent % 4) as usize;
        let destination_arm = match self.episode.destination.as_deref() {
            Some(d) if !d.is_empty() => d.strip_prefix('o').and_then(|a| a.parse::<u8>().ok()),
            _ => Some(draws.integer_in(1, 4).clamp(1, 3) as u8),
        };
        let network = &self.world.network;
        let Some(lane_index) = network.lane_index(OUTER_NODES[arm], ENTRY_NODES[arm], 0) else {
            return;
        };
        let lane = network.lane(lane_index);
        let z = finite_or_zero(draws.standard_normal());
        // `60 + 5 * np_random.normal(1)`, normal(1) = 1 + 1·z.
        let s = EGO_LONGITUDINAL_M + EGO_LONGITUDINAL_SCALE_M * (1.0 + z);
        let ego_id = self.traffic.next_id;
        let position = lane.position(s, 0.0);
        let heading = lane.heading_at(EGO_LONGITUDINAL_M);
        let speed = lane.speed_limit_mps;
        let params = VehicleParams::HIGHWAY_ENV;
        let mut ego = match self.controls {
            EgoControls::Meta(_) => Vehicle::ego(
                ego_id,
                network,
                position,
                heading,
                speed,
                None,
                &self.episode.action.target_speeds_mps,
                params,
            ),
            // `BicycleVehicle` and the plain `Vehicle` have no `plan_route_to`: highway-env's
            // AttributeError leaves them without a route (the destination was drawn all the
            // same).
            _ if self.episode.action.dynamical => {
                Vehicle::bicycle(ego_id, network, position, heading, speed, params)
            }
            _ => Vehicle::commanded(ego_id, network, position, heading, speed, params),
        };
        if let Some(dest) = destination_arm
            .filter(|_| ego.kind == VehicleKind::Mdp)
            .and_then(|a| OUTER_NODES.get(usize::from(a)))
            .and_then(|name| network.node_id(name))
        {
            // plan_route_to(destination), from the route cache.
            self.traffic.plan_route(&mut ego, network, dest);
        }
        self.traffic.next_id = self.traffic.next_id.saturating_add(1);
        self.controlled.push(ego_id);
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
        Self::check_buffer(
            obs,
            cfg.observation_len() * cfg.controlled_vehicles as usize,
        )?;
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
        self.controlled.clear();
        self.controlled.push(file.initial_state.ego_id);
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

    /// Write each controlled vehicle's observation into its block of `obs` (its length was
    /// checked), in agent order.
    fn write_observation(&mut self, obs: &mut [f32]) {
        let len = self.observer.len();
        for (k, block) in obs.chunks_exact_mut(len.max(1)).enumerate() {
            match self
                .controlled
                .get(k)
                .and_then(|&id| self.world.index_of(id))
            {
                Some(i) => self.observer.observe(&self.world, i, block),
                None => block.fill(0.0),
            }
        }
    }

    /// Play discrete `action` for one decision (see the module docs): a meta-action index
    /// (`DiscreteMetaAction`) or an index into `DiscreteAction`'s grid. Writes the
    /// observation of the state after it into `obs` and returns highway-env's reward, flags
    /// and info. With several controlled vehicles use [`IntersectionEnv::step_agents`].
    pub fn step(
        &mut self,
        action: u32,
        obs: &mut [f32],
    ) -> Result<IntersectionStepInfo, IntersectionEnvError> {
        self.step_agents(std::slice::from_ref(&action), obs)
    }

    /// Play one discrete action per controlled vehicle (`MultiAgentAction` over
    /// `DiscreteMetaAction` or `DiscreteAction`), in agent order; `obs` gets one observation
    /// block per agent. Fewer actions than vehicles act for the first ones only (see
    /// `check_agent_count`).
    pub fn step_agents(
        &mut self,
        actions: &[u32],
        obs: &mut [f32],
    ) -> Result<IntersectionStepInfo, IntersectionEnvError> {
        self.check_agent_count(actions.len())?;
        self.inputs.clear();
        for &action in actions {
            let input = match &self.controls {
                EgoControls::Meta(metas) => EgoInput::Meta(
                    *metas
                        .get(action as usize)
                        .ok_or(IntersectionEnvError::BadAction(action, metas.len()))?,
                ),
                EgoControls::Discrete(commands) => EgoInput::Command(
                    *commands
                        .get(action as usize)
                        .ok_or(IntersectionEnvError::BadAction(action, commands.len()))?,
                    None,
                ),
                EgoControls::Continuous(_) => {
                    return Err(IntersectionEnvError::WrongActionType(
                        "ContinuousAction",
                        "call step_continuous",
                    ))
                }
            };
            self.inputs.push(input);
        }
        self.step_with(obs)
    }

    /// Play a `ContinuousAction` for one decision: `action` has one value per axis
    /// (throttle, then steering). `float32` says the values are numpy float32 (the dtype of
    /// highway-env's action space), which makes highway-env map them in float32. With several
    /// controlled vehicles, `action` holds each agent's values in turn.
    pub fn step_continuous(
        &mut self,
        action: &[f64],
        float32: bool,
        obs: &mut [f32],
    ) -> Result<IntersectionStepInfo, IntersectionEnvError> {
        let EgoControls::Continuous(cfg) = &self.controls else {
            return Err(IntersectionEnvError::WrongActionType(
                self.episode.action.kind.name(),
                "call step with an action index",
            ));
        };
        let size = cfg.size();
        let agents = self.agent_count();
        let whole =
            action.len().is_multiple_of(size) && (1..=agents).contains(&(action.len() / size));
        if !whole || !action.iter().all(|x| x.is_finite()) {
            return Err(IntersectionEnvError::BadContinuousAction {
                got: action.to_vec(),
                expected: size * agents,
            });
        }
        self.inputs.clear();
        for values in action.chunks_exact(size) {
            let input = EgoInput::Command(cfg.command(values, float32), cfg.speed_range_mps);
            self.inputs.push(input);
        }
        self.step_with(obs)
    }

    /// Actions for the first `got` controlled vehicles: at least one, at most one per
    /// vehicle. Fewer than the vehicles is highway-env's single-agent action type with
    /// several controlled vehicles: it acts for `env.vehicle` only, the others keep their
    /// last command (an `MDPVehicle` its target speed and lane).
    fn check_agent_count(&self, got: usize) -> Result<(), IntersectionEnvError> {
        let expected = self.agent_count();
        if got == 0 || got > expected {
            return Err(IntersectionEnvError::BadAgentCount { got, expected });
        }
        Ok(())
    }

    /// One decision with `self.inputs` (one per controlled vehicle).
    fn step_with(&mut self, obs: &mut [f32]) -> Result<IntersectionStepInfo, IntersectionEnvError> {
        if !self.running {
            return Err(IntersectionEnvError::NotRunning);
        }
        Self::check_buffer(obs, self.obs_buffer_len())?;
        self.commands.clear();
        for (&id, &input) in self.controlled.iter().zip(&self.inputs) {
            let Some(i) = self.world.index_of(id) else {
                self.running = false;
                return Err(IntersectionEnvError::NotRunning);
            };
            match input {
                EgoInput::Meta(meta) => self.commands.push((i, meta)),
                EgoInput::Command(command, speed_range) => {
                    // `ActionType.act` on the decision's first frame only stores the command
                    // (and the speed guard), so storing it before the frames is the same.
                    let v = &mut self.world.vehicles[i];
                    v.action = command;
                    if let Some([min, max]) = speed_range {
                        v.params.min_speed_mps = min;
                        v.params.max_speed_mps = max;
                    }
                }
            }
        }
        self.world
            .policy_step_commands(&self.commands, |_, _, _| {});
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

    /// Controlled vehicle `agent`'s reward, termination and reward components in the current
    /// state (`None` when there is no such agent).
    pub fn agent_info(&self, agent: usize) -> Option<AgentStepInfo> {
        let v = self.world.vehicle(*self.controlled.get(agent)?)?;
        let r = highway_env_intersection_reward(
            &self.reward_params,
            v,
            &self.world.network,
            &self.world.params.quirks,
        );
        Some(AgentStepInfo {
            reward: r.reward,
            terminated: r.agent_terminated,
            speed_mps: v.speed,
            crashed: r.crashed,
            arrived: r.arrived,
            on_road: r.on_road,
            collision_reward: r.components.collision_reward,
            high_speed_reward: r.components.high_speed_reward,
            arrived_reward: r.components.arrived_reward,
            on_road_reward: r.components.on_road_reward,
        })
    }

    /// highway-env's reward, flags and info of the current state (`None` without an ego):
    /// what `step` returns, and what highway-env's `reset` reports in its info dict. With
    /// several controlled vehicles, as highway-env aggregates them: the reward and each
    /// `info["rewards"]` component are the agents' mean (Σ from 0, then ÷ n, as Python's
    /// `sum(...) / len(...)`), speed and crash are the first agent's, and the episode is
    /// terminated when any agent crashed, all arrived, or (with `offroad_terminal`) the
    /// first left the road.
    pub fn info(&self) -> Option<IntersectionStepInfo> {
        let first = self.agent_info(0)?;
        let n = self.controlled.len();
        let (mut reward, mut collision, mut high_speed, mut arrived, mut on_road) =
            (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut any_crashed, mut all_arrived) = (false, true);
        for k in 0..n {
            let a = self.agent_info(k)?;
            reward += a.reward;
            collision += a.collision_reward;
            high_speed += a.high_speed_reward;
            arrived += a.arrived_reward;
            on_road += a.on_road_reward;
            any_crashed |= a.crashed;
            all_arrived &= a.arrived;
        }
        let n = n as f64;
        let time_s = self.world.clock.time_s;
        Some(IntersectionStepInfo {
            reward: reward / n,
            terminated: any_crashed
                || all_arrived
                || (self.reward_params.offroad_terminal && !first.on_road),
            truncated: time_s >= self.episode.duration_s,
            speed_mps: first.speed_mps,
            crashed: first.crashed,
            arrived: first.arrived,
            collision_reward: collision / n,
            high_speed_reward: high_speed / n,
            arrived_reward: arrived / n,
            on_road_reward: on_road / n,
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
            let keep = v.is_ego() || (v.has_route && !is_leaving(v, network));
            if !keep {
                removed.push(v.id);
                traffic.recycle(v);
            }
            keep
        });
    }
}
