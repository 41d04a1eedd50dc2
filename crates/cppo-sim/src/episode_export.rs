//! Writing episodes in the recorded-episode format (`highway-env-golden-episode/1`, see
//! `tests/golden/README.md` and [`crate::episode`]): the inverse of the replay's
//! [`crate::episode::initial_world`], from a [`World`] and its frames to an
//! [`EpisodeFile`] that `cppo conformance` replays and highway-env can re-create.
//!
//! [`EpisodeRecorder`] takes the world right after a reset, then for every policy step the
//! action ([`EpisodeRecorder::begin_step`]), every simulation frame
//! ([`EpisodeRecorder::frame`]) and the vehicles removed after the step
//! ([`EpisodeRecorder::end_step`]). It writes:
//!
//! * `initial_state`: the clocks (env time and frames, the regulated road's frame counter),
//!   the vehicle order, and every vehicle's full state: kinematics, closest and target lane,
//!   target speed, the partly consumed route (`null` when it never had one), the collision
//!   flags and pending impact, yielding, every LENGTH/WIDTH/controller/IDM constant, the
//!   IDM's `DELTA`, `timer` (MOBIL clock) and `enable_lane_change`, the ego's target speeds
//!   and speed index. Every number is the `f64` itself (serde_json writes the shortest
//!   round-tripping form), so a replay starts from exactly this state.
//! * per step: the action, `available_actions` before it, and every frame's vehicles in road
//!   order; then what **highway-env's `IntersectionEnv`** reports for the state after the
//!   step, computed with the functions the replay uses: its observation (intersection-v0's
//!   Kinematics observation, `config.observation`), its reward, reward components and info
//!   ([`highway_env_intersection_reward`]), `terminated` (crashed or arrived),
//!   `truncated` (env time ≥ `config.duration`), and the ids removed after the step.
//! * `outcome`: the highway-env view of the last step (terminated, truncated, ego crashed
//!   or arrived, label, other vehicles that crashed, removals).
//!
//! What a replay (`cppo conformance`) checks, and what it cannot:
//! * It replays the actions from `initial_state` with highway-env's stock logic and every
//!   quirk on ([`crate::quirks::Quirks::highway_env_1_12`]), and compares every frame's
//!   vehicle states, the observations, rewards, flags and removals. An episode simulated
//!   with every quirk on, no towing of wrecks and no ego acceleration bound (the task's
//!   `highway_env` preset) therefore passes; one simulated with the corrected behaviour
//!   does not (the frames differ wherever a quirk matters), and that is the point of the
//!   check, not a defect of the file.
//! * The ego's acceleration bound (`VehicleParams::max_accel_mps2`) has no field in the
//!   schema (highway-env has none); a replay always uses none.
//! * Vehicles a caller removes for its own reasons (a task towing wrecks) are listed in
//!   `removed_after_step`, but the replay only removes vehicles that leave the map, so
//!   such an episode does not replay.
//! * The reward, termination and observation written are highway-env's, not those of the
//!   environment that produced the episode: a caller with its own reward, goal test or
//!   observation stores those outside the schema (the task writes them under `task`), and
//!   no replay checks them.

use crate::conformance::available_action_indices;
use crate::envs::intersection::{highway_env_intersection_reward, IntersectionRewardParams};
use crate::episode::{
    meta_action_names, ActionConfigRecord, ActionRecord, ConstantsRecord, EnvClockRecord,
    EpisodeConfig, EpisodeFile, FrameRecord, FrameVehicle, InitialState, LaneRef,
    ObservationConfigRecord, RewardComponents, RoadRecord, RouteRef, StepInfo, StepRecord,
    VehicleState, EPISODE_FORMAT,
};
use crate::observation::{observe, KinematicsConfig, ObservationOrder, ObservationScratch};
use crate::quirks::Quirks;
use crate::road::network::{LaneIndex, RoadNetwork};
use crate::vehicle::behavior::NeighbourSearch;
use crate::vehicle::{Vehicle, VehicleKind};
use crate::world::{FrameReport, SimClock, SimParams, World};
use serde::Serialize;

/// The highway-env version whose logic the written fields follow.
pub const HIGHWAY_ENV_VERSION: &str = "1.12.1";

/// A lane index as recorded.
pub fn lane_ref(network: &RoadNetwork, lane: LaneIndex) -> LaneRef {
    LaneRef(
        network.node_name(lane.from).to_string(),
        network.node_name(lane.to).to_string(),
        lane.id,
    )
}

/// `config.observation` for a Kinematics observation (`order` is always "sorted").
pub fn observation_record(k: &KinematicsConfig) -> ObservationConfigRecord {
    ObservationConfigRecord {
        kind: "Kinematics".into(),
        features: Some(k.features.iter().map(|f| f.name().to_string()).collect()),
        vehicles_count: k.vehicles_count,
        features_range: k.features_range.as_ref().map(|ranges| {
            ranges
                .iter()
                .map(|(f, r)| (f.name().to_string(), *r))
                .collect()
        }),
        absolute: k.absolute,
        order: Some(
            match k.order {
                ObservationOrder::Sorted => "sorted",
                ObservationOrder::Unsorted => "unsorted",
            }
            .into(),
        ),
        normalize: k.normalize,
        clip: k.clip,
        see_behind: k.see_behind,
        observe_intentions: k.observe_intentions,
        include_obstacles: true,
    }
}

/// highway-env's intersection config (intersection-v0's observation and reward,
/// `DiscreteMetaAction` with both axes and `target_speeds`, no spawning) for a world with
/// these parameters, episodes of `duration_s` and `lanes_per_direction` lanes.
pub fn intersection_config(
    params: &SimParams,
    duration_s: f64,
    target_speeds_mps: &[f64],
    lanes_per_direction: usize,
) -> EpisodeConfig {
    EpisodeConfig {
        observation: observation_record(&KinematicsConfig::intersection()),
        action: ActionConfigRecord {
            kind: "DiscreteMetaAction".into(),
            longitudinal: true,
            lateral: true,
            target_speeds: Some(target_speeds_mps.to_vec()),
        },
        simulation_frequency: params.simulation_frequency_hz,
        policy_frequency: params.policy_frequency_hz,
        duration: duration_s,
        controlled_vehicles: 1,
        collision_reward: -5.0,
        high_speed_reward: 1.0,
        arrived_reward: 1.0,
        reward_speed_range: [7.0, 9.0],
        normalize_reward: false,
        offroad_terminal: false,
        neighbour_vehicles_connected_lanes: params.neighbour_search
            == NeighbourSearch::ConnectedLanes,
        manual_control: false,
        spawn_probability: 0.0,
        lanes_per_direction: Some(lanes_per_direction),
    }
}

/// One vehicle's full state (`initial_state.vehicles[]`), the inverse of
/// [`crate::episode::vehicle_from_state`].
pub fn vehicle_state(v: &Vehicle, network: &RoadNetwork) -> VehicleState {
    let p = &v.params;
    let idm = &v.idm;
    let is_idm = v.kind == VehicleKind::Idm;
    let idm_value = |x: f64| is_idm.then_some(x);
    VehicleState {
        id: v.id,
        class: match v.kind {
            VehicleKind::Idm => "IDMVehicle",
            VehicleKind::Mdp => "MDPVehicle",
            VehicleKind::Commanded => "Vehicle",
            VehicleKind::Bicycle => "BicycleVehicle",
        }
        .into(),
        is_ego: v.is_ego(),
        position: [v.position.x, v.position.y],
        heading: v.heading,
        speed: v.speed,
        lane_index: lane_ref(network, v.lane_index),
        crashed: v.crashed,
        hit: v.hit,
        impact: v.impact.map(|i| [i.x, i.y]),
        collidable: v.collidable,
        solid: v.solid,
        check_collisions: v.check_collisions,
        action: ActionRecord {
            steering: v.action.steering_rad,
            acceleration: v.action.acceleration_mps2,
        },
        constants: ConstantsRecord {
            LENGTH: p.length_m,
            WIDTH: p.width_m,
            MAX_SPEED: p.max_speed_mps,
            MIN_SPEED: p.min_speed_mps,
            TAU_ACC: p.tau_acc_s,
            TAU_HEADING: p.tau_heading_s,
            TAU_LATERAL: p.tau_lateral_s,
            TAU_PURSUIT: p.tau_pursuit_s,
            KP_A: 1.0 / p.tau_acc_s,
            KP_HEADING: 1.0 / p.tau_heading_s,
            KP_LATERAL: 1.0 / p.tau_lateral_s,
            MAX_STEERING_ANGLE: p.max_steering_rad,
            ACC_MAX: idm_value(idm.acc_max_mps2),
            COMFORT_ACC_MAX: idm_value(idm.comfort_acc_max_mps2),
            COMFORT_ACC_MIN: idm_value(idm.comfort_acc_min_mps2),
            DISTANCE_WANTED: idm_value(idm.distance_wanted_m),
            TIME_WANTED: idm_value(idm.time_wanted_s),
            DELTA: idm_value(idm.delta),
            POLITENESS: idm_value(idm.politeness),
            LANE_CHANGE_MIN_ACC_GAIN: idm_value(idm.lane_change_min_acc_gain_mps2),
            LANE_CHANGE_MAX_BRAKING_IMPOSED: idm_value(idm.lane_change_max_braking_imposed_mps2),
            LANE_CHANGE_DELAY: idm_value(idm.lane_change_delay_s),
        },
        target_lane_index: lane_ref(network, v.target_lane_index),
        target_speed: v.target_speed,
        route: v.has_route.then(|| {
            v.route
                .iter()
                .map(|e| {
                    RouteRef(
                        network.node_name(e.from).to_string(),
                        network.node_name(e.to).to_string(),
                        e.id,
                    )
                })
                .collect()
        }),
        is_yielding: v.is_yielding,
        yield_timer: Some(v.yield_timer),
        timer: idm_value(v.timer_s),
        enable_lane_change: is_idm.then_some(v.enable_lane_change),
        DELTA: idm_value(idm.delta),
        target_speeds: (!is_idm).then(|| v.target_speeds.clone()),
        speed_index: (!is_idm).then_some(v.speed_index),
        lateral_speed: (v.kind == VehicleKind::Bicycle).then_some(v.lateral_speed_mps),
        yaw_rate: (v.kind == VehicleKind::Bicycle).then_some(v.yaw_rate_radps),
    }
}

/// One vehicle after one frame (`steps[].frames[].vehicles[]`).
pub fn frame_vehicle(v: &Vehicle, network: &RoadNetwork) -> FrameVehicle {
    FrameVehicle {
        id: v.id,
        x: v.position.x,
        y: v.position.y,
        h: v.heading,
        v: v.speed,
        lane: lane_ref(network, v.lane_index),
        crashed: v.crashed,
        yielding: v.is_yielding,
        ts: v.target_speed,
        tl: lane_ref(network, v.target_lane_index),
        steer: v.action.steering_rad,
        acc: v.action.acceleration_mps2,
        impact: v.impact.map(|i| [i.x, i.y]),
    }
}

/// `initial_state` of a world (vehicles in road order).
pub fn initial_state(world: &World, ego_id: u32) -> InitialState {
    let c = &world.clock;
    let r = &world.params.regulation;
    InitialState {
        env: EnvClockRecord {
            time: c.time_s,
            steps: c.env_steps,
        },
        road: RoadRecord {
            steps: c.road_steps,
            regulation_frequency: r.frequency_hz,
            yield_duration: r.yield_duration_s,
            regulation_period_steps: Some(world.params.regulation_period_steps()),
            neighbour_vehicles_connected_lanes: Some(
                world.params.neighbour_search == NeighbourSearch::ConnectedLanes,
            ),
        },
        ego_id,
        vehicle_order: world.vehicles.iter().map(|v| v.id).collect(),
        vehicles: world
            .vehicles
            .iter()
            .map(|v| vehicle_state(v, &world.network))
            .collect(),
    }
}

/// The removals after one step (`outcome.removed[]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RemovedRecord {
    pub after_step: usize,
    pub ids: Vec<u32>,
}

/// `outcome`: highway-env's view of the episode's last step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutcomeRecord {
    pub policy_steps: usize,
    pub terminated: bool,
    pub truncated: bool,
    pub ego_crashed: bool,
    pub ego_arrived: bool,
    /// `arrived`, `crashed` or `timeout` (highway-env's labels); `running` when the last
    /// step neither terminated nor truncated (the producer stopped for its own reason).
    pub label: String,
    /// Other vehicles that crashed during the episode, by id.
    pub other_crashed_ids: Vec<u32>,
    pub removed: Vec<RemovedRecord>,
}

/// An episode file as written: the schema of [`EpisodeFile`] plus `meta`, `outcome` and the
/// producer's own data (`producer`, free-form).
#[derive(Debug, Clone, Serialize)]
pub struct ExportedEpisode {
    #[serde(flatten)]
    pub file: EpisodeFile,
    pub meta: serde_json::Value,
    pub outcome: OutcomeRecord,
}

impl ExportedEpisode {
    /// The JSON text of the file.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("episode records serialize")
    }
}

/// Why an episode cannot be recorded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    #[error("episode export: the world has no vehicle with the ego id {0}")]
    NoEgo(u32),
    #[error("episode export: {0} called out of order")]
    Order(&'static str),
    #[error("episode export: action {0} is not one of the config's meta-actions")]
    Action(u32),
}

/// Builds an [`ExportedEpisode`] from a world and its frames (see the module docs).
#[derive(Debug, Clone)]
pub struct EpisodeRecorder {
    network: RoadNetwork,
    quirks: Quirks,
    obs_config: KinematicsConfig,
    scratch: ObservationScratch,
    reward_params: IntersectionRewardParams,
    frames_per_step: usize,
    ego_id: u32,
    file: EpisodeFile,
    step: Option<StepRecord>,
    crashed: std::collections::BTreeSet<u32>,
    removed: Vec<RemovedRecord>,
}

impl EpisodeRecorder {
    /// Start from the world right after a reset; `config` is the highway-env config of the
    /// file (see [`intersection_config`]), `env_class` the highway-env class that re-creates
    /// the episode.
    pub fn new(
        world: &World,
        ego_id: u32,
        config: EpisodeConfig,
        env_class: &str,
    ) -> Result<EpisodeRecorder, ExportError> {
        if world.vehicle(ego_id).is_none() {
            return Err(ExportError::NoEgo(ego_id));
        }
        let obs_config = config.observation.to_kinematics_config();
        let frames_per_step = (config.simulation_frequency / config.policy_frequency) as usize;
        let mut rec = EpisodeRecorder {
            network: world.network.clone(),
            quirks: world.params.quirks,
            obs_config,
            scratch: ObservationScratch::default(),
            reward_params: IntersectionRewardParams::from_recording(&config),
            frames_per_step,
            ego_id,
            file: EpisodeFile {
                format: EPISODE_FORMAT.into(),
                highway_env_version: Some(HIGHWAY_ENV_VERSION.into()),
                env_class: env_class.into(),
                env_seed: None,
                config,
                initial_state: initial_state(world, ego_id),
                initial_observation: Vec::new(),
                reset_info: None,
                actions: Vec::new(),
                steps: Vec::new(),
            },
            step: None,
            crashed: Default::default(),
            removed: Vec::new(),
        };
        let (obs, info) = rec.observe_and_info(&world.vehicles, None);
        rec.file.initial_observation = obs;
        rec.file.reset_info = Some(info.0);
        rec.note_crashes(&world.vehicles);
        Ok(rec)
    }

    /// highway-env's observation (rows of doubles) and info / reward / terminated of this
    /// state.
    fn observe_and_info(
        &mut self,
        vehicles: &[Vehicle],
        action: Option<u32>,
    ) -> (Vec<Vec<f64>>, (StepInfo, f64, bool)) {
        let ego_index = vehicles
            .iter()
            .position(|v| v.id == self.ego_id)
            .expect("the ego is never removed");
        let mut out = vec![0.0f32; self.obs_config.len()];
        observe(
            &self.obs_config,
            &self.network,
            vehicles,
            ego_index,
            &self.quirks,
            &mut self.scratch,
            &mut out,
        );
        let columns = self.obs_config.features.len();
        let obs = out
            .chunks(columns)
            .map(|row| row.iter().map(|&x| f64::from(x)).collect())
            .collect();
        let ego = &vehicles[ego_index];
        let r =
            highway_env_intersection_reward(&self.reward_params, ego, &self.network, &self.quirks);
        let info = StepInfo {
            speed: ego.speed,
            crashed: r.crashed,
            action,
            rewards: r.components,
            agents_rewards: vec![r.reward],
            agents_terminated: vec![r.agent_terminated],
        };
        (obs, (info, r.reward, r.terminated))
    }

    fn note_crashes(&mut self, vehicles: &[Vehicle]) {
        for v in vehicles.iter().filter(|v| v.crashed && v.id != self.ego_id) {
            self.crashed.insert(v.id);
        }
    }

    /// A policy step begins: `world` is the state before it, `action` the index of the
    /// ego's meta-action (`LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER`).
    pub fn begin_step(&mut self, world: &World, action: u32) -> Result<(), ExportError> {
        if self.step.is_some() {
            return Err(ExportError::Order("begin_step"));
        }
        let a = &self.file.config.action;
        let ego = world
            .vehicle(self.ego_id)
            .ok_or(ExportError::NoEgo(self.ego_id))?;
        let available = available_action_indices(ego, &world.network, a.lateral, a.longitudinal);
        let action_name = meta_action_names(a.lateral, a.longitudinal)
            .get(action as usize)
            .ok_or(ExportError::Action(action))?;
        self.step = Some(StepRecord {
            step: self.file.steps.len(),
            action,
            action_name: Some(action_name.to_string()),
            available_actions: available,
            time: f64::NAN,
            reward: f64::NAN,
            terminated: false,
            truncated: false,
            info: StepInfo {
                speed: f64::NAN,
                crashed: false,
                action: Some(action),
                rewards: RewardComponents {
                    collision_reward: 0.0,
                    high_speed_reward: 0.0,
                    arrived_reward: 0.0,
                    on_road_reward: 0.0,
                },
                agents_rewards: Vec::new(),
                agents_terminated: Vec::new(),
            },
            obs: Vec::new(),
            removed_after_step: Vec::new(),
            frames: Vec::with_capacity(self.frames_per_step),
        });
        Ok(())
    }

    /// One simulation frame of the current step (the world's `on_frame` callback). After
    /// the step's last frame the observation, reward and flags of the step are taken, before
    /// the caller removes any vehicle.
    pub fn frame(
        &mut self,
        vehicles: &[Vehicle],
        clock: &SimClock,
        report: FrameReport,
    ) -> Result<(), ExportError> {
        let mut step = self.step.take().ok_or(ExportError::Order("frame"))?;
        step.frames.push(FrameRecord {
            frame: clock.env_steps,
            road_steps: clock.road_steps,
            regulation: report.regulation_ran,
            vehicles: vehicles
                .iter()
                .map(|v| frame_vehicle(v, &self.network))
                .collect(),
        });
        self.note_crashes(vehicles);
        if step.frames.len() == self.frames_per_step {
            let (obs, (info, reward, terminated)) =
                self.observe_and_info(vehicles, Some(step.action));
            step.obs = obs;
            step.info = info;
            step.reward = reward;
            step.terminated = terminated;
            step.time = clock.time_s;
            step.truncated = clock.time_s >= self.file.config.duration;
        }
        self.step = Some(step);
        Ok(())
    }

    /// The current step ends; `removed` are the ids removed after it (observation and
    /// reward already taken).
    pub fn end_step(&mut self, removed: &[u32]) -> Result<(), ExportError> {
        let mut step = self.step.take().ok_or(ExportError::Order("end_step"))?;
        if step.frames.len() != self.frames_per_step {
            return Err(ExportError::Order("end_step before the step's last frame"));
        }
        step.removed_after_step = removed.to_vec();
        if !removed.is_empty() {
            self.removed.push(RemovedRecord {
                after_step: step.step,
                ids: removed.to_vec(),
            });
        }
        self.file.actions.push(step.action);
        self.file.steps.push(step);
        Ok(())
    }

    /// The policy steps recorded so far.
    pub fn steps(&self) -> &[StepRecord] {
        &self.file.steps
    }

    /// The file, with `meta` (free-form, e.g. the generator and the producer's own data).
    pub fn finish(self, meta: serde_json::Value) -> Result<ExportedEpisode, ExportError> {
        if self.step.is_some() {
            return Err(ExportError::Order("finish during a step"));
        }
        let last = self.file.steps.last();
        let (terminated, truncated, ego_crashed, ego_arrived) = match last {
            Some(s) => (
                s.terminated,
                s.truncated,
                s.info.crashed,
                s.info.rewards.arrived_reward != 0.0,
            ),
            None => (false, false, false, false),
        };
        let label = if ego_crashed {
            "crashed"
        } else if ego_arrived {
            "arrived"
        } else if truncated {
            "timeout"
        } else {
            "running"
        };
        let outcome = OutcomeRecord {
            policy_steps: self.file.steps.len(),
            terminated,
            truncated,
            ego_crashed,
            ego_arrived,
            label: label.into(),
            other_crashed_ids: self.crashed.iter().copied().collect(),
            removed: self.removed,
        };
        Ok(ExportedEpisode {
            file: self.file,
            meta,
            outcome,
        })
    }
}
