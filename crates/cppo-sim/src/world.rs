//! The world step (highway-env's `Road.act` / `RegulatedRoad.step` / `AbstractEnv._simulate`).
//!
//! One **frame** (spec §8), given everything it touches explicitly:
//! 1. the ego's meta-action, when given (highway-env applies it on the first frame of a
//!    policy step only);
//! 2. every vehicle decides, in list order (IDM/MOBIL for traffic, lane and speed
//!    control for the ego), each seeing the decisions already taken this frame;
//! 3. the road step: the regulation counter is incremented and the right-of-way rules are
//!    enforced every `period` road steps (int((1/dt)/2) = 7 at 15 Hz), before anybody
//!    moves; every vehicle integrates one step; every pair i < j is checked for collision;
//! 4. the frame counter is incremented.
//!
//! A **policy step** = int(simulation_frequency / policy_frequency) frames (15 at
//! defaults), with env time advanced by 1/policy_frequency first.
//!
//! The frame step does not allocate once the scratch buffers have grown, and is
//! deterministic (no randomness at all).

use crate::quirks::Quirks;
use crate::road::network::RoadNetwork;
use crate::road::regulation::{
    enforce_road_rules, RegulationParams, RegulationParamsError, RegulationScratch,
};
use crate::vehicle::behavior::{ego_act, idm_act, NeighbourSearch, Others};
use crate::vehicle::collision::{handle_collisions, is_colliding};
use crate::vehicle::controller::MetaAction;
use crate::vehicle::kinematics;
use crate::vehicle::{Vehicle, VehicleKind};
use serde::{Deserialize, Serialize};

/// highway-env's `has_arrived` exit distance (m along the exit lane).
pub const ARRIVAL_EXIT_DISTANCE_M: f64 = 25.0;
/// `_clear_vehicles` removes a vehicle once it is this many vehicle lengths from the end of
/// an exit lane.
pub const LEAVING_LENGTHS_BEFORE_END: f64 = 4.0;

/// Simulation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimParams {
    /// Frames per simulated second (Hz); dt = 1/this. Default 15.
    pub simulation_frequency_hz: u32,
    /// Decisions of the ego per simulated second (Hz). Default 1 (15 frames per action).
    pub policy_frequency_hz: u32,
    /// Whether the right-of-way regulation runs (highway-env's `RegulatedRoad`). Default true.
    pub regulate: bool,
    /// Right-of-way regulation constants.
    pub regulation: RegulationParams,
    /// Neighbour search of IDM/MOBIL. Default single lane (intersection-v0).
    pub neighbour_search: NeighbourSearch,
    /// highway-env bug switches. Default: all off (corrected behaviour).
    pub quirks: Quirks,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            simulation_frequency_hz: 15,
            policy_frequency_hz: 1,
            regulate: true,
            regulation: RegulationParams::default(),
            neighbour_search: NeighbourSearch::SingleLane,
            quirks: Quirks::default(),
        }
    }
}

/// A [`SimParams`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimParamsError {
    #[error("simulation parameters: {field} = {value}: {expected}")]
    Field {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("simulation parameters: {0}")]
    Regulation(#[from] RegulationParamsError),
}

impl SimParams {
    /// highway-env 1.12.1's intersection-v0 settings with every quirk on.
    pub fn highway_env_1_12() -> Self {
        SimParams {
            quirks: Quirks::highway_env_1_12(),
            ..SimParams::default()
        }
    }

    pub fn validate(&self) -> Result<(), SimParamsError> {
        if self.simulation_frequency_hz == 0 {
            return Err(SimParamsError::Field {
                field: "simulation_frequency_hz",
                value: "0".into(),
                expected: "a positive number of Hz",
            });
        }
        if self.policy_frequency_hz == 0 || self.policy_frequency_hz > self.simulation_frequency_hz
        {
            return Err(SimParamsError::Field {
                field: "policy_frequency_hz",
                value: self.policy_frequency_hz.to_string(),
                expected: "a positive number of Hz, at most simulation_frequency_hz",
            });
        }
        self.regulation.validate()?;
        Ok(())
    }

    /// Simulation time step (s): 1 / simulation frequency.
    #[inline]
    pub fn dt_s(&self) -> f64 {
        1.0 / f64::from(self.simulation_frequency_hz)
    }

    /// Frames per policy step: int(simulation_frequency // policy_frequency).
    #[inline]
    pub fn frames_per_policy_step(&self) -> u64 {
        u64::from(self.simulation_frequency_hz / self.policy_frequency_hz.max(1))
    }

    /// Road steps between two rule enforcements.
    #[inline]
    pub fn regulation_period_steps(&self) -> u64 {
        self.regulation.period_steps(self.dt_s())
    }
}

/// Counters of the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimClock {
    /// env.time (s): policy steps × 1/policy frequency, advanced before simulating.
    pub time_s: f64,
    /// env.steps: frames since the episode started.
    pub env_steps: u64,
    /// The regulated road's own frame counter (warm-up frames included).
    pub road_steps: u64,
}

/// Reusable buffers of the frame step.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    pub regulation: RegulationScratch,
}

/// What happened in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameReport {
    /// Whether the right-of-way rules were enforced in this frame.
    pub regulation_ran: bool,
}

/// `a.handle_collisions(b)` for the pair (i, j), with the corrected early-crash rule when
/// the quirk is off: a push and a crash only when the bodies overlap now.
fn collide_pair(vehicles: &mut [Vehicle], i: usize, j: usize, dt: f64, quirks: &Quirks) {
    if quirks.collision_early_crash {
        handle_collisions(
            vehicles,
            i,
            j,
            dt,
            quirks.collision_precheck_first_speed_only,
        );
        return;
    }
    let (left, right) = vehicles.split_at_mut(j);
    let (a, b) = (&mut left[i], &mut right[0]);
    if !(a.check_collisions || b.check_collisions) || !(a.collidable && b.collidable) {
        return;
    }
    let result = is_colliding(a, b, dt, quirks.collision_precheck_first_speed_only);
    if !result.intersecting {
        return;
    }
    if a.solid && b.solid {
        if let (true, Some(t)) = (result.will_intersect, result.translation) {
            a.impact = Some(t * 0.5);
            b.impact = Some(-t * 0.5);
        }
        a.crashed = true;
        b.crashed = true;
    }
    if !a.solid {
        a.hit = true;
    }
    if !b.solid {
        b.hit = true;
    }
}

/// Every vehicle decides, in list order.
fn act_all(network: &RoadNetwork, vehicles: &mut [Vehicle], params: &SimParams) {
    for i in 0..vehicles.len() {
        let (before, rest) = vehicles.split_at_mut(i);
        let (me, after) = rest.split_first_mut().expect("index in range");
        match me.kind {
            VehicleKind::Idm => idm_act(
                me,
                Others::new(before, after),
                network,
                params.neighbour_search,
                &params.quirks,
            ),
            VehicleKind::Mdp => ego_act(me, network, None, &params.quirks),
        }
    }
}

/// The road step: regulation (every period), integration, collisions. Returns whether the
/// rules were enforced.
fn road_step(
    network: &RoadNetwork,
    vehicles: &mut [Vehicle],
    clock: &mut SimClock,
    params: &SimParams,
    scratch: &mut Scratch,
) -> bool {
    let dt = params.dt_s();
    clock.road_steps += 1;
    let regulation_ran = params.regulate
        && clock
            .road_steps
            .is_multiple_of(params.regulation_period_steps());
    if regulation_ran {
        enforce_road_rules(
            vehicles,
            network,
            &params.regulation,
            &params.quirks,
            &mut scratch.regulation,
        );
    }
    for v in vehicles.iter_mut() {
        if v.kind == VehicleKind::Idm {
            // IDMVehicle.step advances the MOBIL clock before moving.
            v.timer_s += dt;
        }
        kinematics::step(v, dt, network);
    }
    for i in 0..vehicles.len() {
        for j in i + 1..vehicles.len() {
            collide_pair(vehicles, i, j, dt, &params.quirks);
        }
    }
    regulation_ran
}

/// One simulation frame (see the module docs). `ego_command` = (index of the ego in
/// `vehicles`, meta-action) applies the meta-action before the decisions; pass it on the
/// first frame of a policy step only, as [`policy_step`] does.
pub fn step_frame(
    network: &RoadNetwork,
    vehicles: &mut [Vehicle],
    clock: &mut SimClock,
    params: &SimParams,
    scratch: &mut Scratch,
    ego_command: Option<(usize, MetaAction)>,
) -> FrameReport {
    if let Some((ego, action)) = ego_command {
        if let Some(v) = vehicles.get_mut(ego) {
            ego_act(v, network, Some(action), &params.quirks);
        }
    }
    act_all(network, vehicles, params);
    let regulation_ran = road_step(network, vehicles, clock, params, scratch);
    clock.env_steps += 1;
    FrameReport { regulation_ran }
}

/// One policy step: env time += 1/policy frequency, then the frames of one decision; the
/// meta-action goes to `vehicles[ego]` on the frame where env_steps is a multiple of the
/// frames per step (highway-env's test). `on_frame` sees the state after each frame.
#[allow(clippy::too_many_arguments)]
pub fn policy_step(
    network: &RoadNetwork,
    vehicles: &mut [Vehicle],
    clock: &mut SimClock,
    params: &SimParams,
    scratch: &mut Scratch,
    ego_command: Option<(usize, MetaAction)>,
    mut on_frame: impl FnMut(&[Vehicle], &SimClock, FrameReport),
) {
    clock.time_s += 1.0 / f64::from(params.policy_frequency_hz);
    let frames = params.frames_per_policy_step();
    for _ in 0..frames {
        let command = ego_command.filter(|_| clock.env_steps.is_multiple_of(frames));
        let report = step_frame(network, vehicles, clock, params, scratch, command);
        on_frame(vehicles, clock, report);
    }
}

/// `IntersectionEnv.has_arrived(v)`: on an exit lane (`il* → o*`) at least `exit_distance_m`
/// along it. With the quirk `arrival_any_exit` any exit counts; otherwise the lane must be
/// on the last road of the vehicle's route (and on its lane when the route names one).
pub fn has_arrived(
    v: &Vehicle,
    network: &RoadNetwork,
    exit_distance_m: f64,
    quirks: &Quirks,
) -> bool {
    let lane_index = v.lane_index;
    if !network.is_exit_lane(lane_index) {
        return false;
    }
    if !quirks.arrival_any_exit {
        if let Some(last) = v.route.last() {
            let on_destination = last.from == lane_index.from && last.to == lane_index.to;
            if !on_destination || last.id.is_some_and(|id| id != lane_index.id) {
                return false;
            }
        }
    }
    network.lane(lane_index).local_coordinates(v.position).0 >= exit_distance_m
}

/// `_clear_vehicles`' leaving test: on an exit lane within 4 vehicle lengths of its end.
pub fn is_leaving(v: &Vehicle, network: &RoadNetwork) -> bool {
    if !network.is_exit_lane(v.lane_index) {
        return false;
    }
    let lane = network.lane(v.lane_index);
    lane.local_coordinates(v.position).0
        >= lane.length_m - LEAVING_LENGTHS_BEFORE_END * v.params.length_m
}

/// `IntersectionEnv._clear_vehicles`: drop every vehicle that is not controlled (not an
/// MDP vehicle) and is leaving or has no route. The ids removed are appended to `removed`,
/// in list order; the others keep their order.
pub fn remove_leaving_vehicles(
    network: &RoadNetwork,
    vehicles: &mut Vec<Vehicle>,
    removed: &mut Vec<u32>,
) {
    vehicles.retain(|v| {
        let keep = v.kind == VehicleKind::Mdp || (v.has_route && !is_leaving(v, network));
        if !keep {
            removed.push(v.id);
        }
        keep
    });
}

/// The simulation state in one place: network, vehicles (in road order), counters,
/// parameters and scratch buffers.
#[derive(Debug, Clone)]
pub struct World {
    pub network: RoadNetwork,
    pub vehicles: Vec<Vehicle>,
    pub clock: SimClock,
    pub params: SimParams,
    pub scratch: Scratch,
}

impl World {
    /// An empty world on `network`.
    pub fn new(network: RoadNetwork, params: SimParams) -> Result<World, SimParamsError> {
        params.validate()?;
        Ok(World {
            network,
            vehicles: Vec::new(),
            clock: SimClock::default(),
            params,
            scratch: Scratch::default(),
        })
    }

    /// Index of the (first) controlled ego in the vehicle list.
    pub fn ego_index(&self) -> Option<usize> {
        self.vehicles.iter().position(Vehicle::is_ego)
    }

    /// Index of the vehicle with this id.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.vehicles.iter().position(|v| v.id == id)
    }

    pub fn vehicle(&self, id: u32) -> Option<&Vehicle> {
        self.vehicles.iter().find(|v| v.id == id)
    }

    pub fn vehicle_mut(&mut self, id: u32) -> Option<&mut Vehicle> {
        self.vehicles.iter_mut().find(|v| v.id == id)
    }

    /// The ego, if there is one.
    pub fn ego(&self) -> Option<&Vehicle> {
        self.vehicles.iter().find(|v| v.is_ego())
    }

    /// One frame; `ego_action` goes to the ego before the decisions.
    pub fn step_frame(&mut self, ego_action: Option<MetaAction>) -> FrameReport {
        let command = ego_action.and_then(|a| self.ego_index().map(|k| (k, a)));
        step_frame(
            &self.network,
            &mut self.vehicles,
            &mut self.clock,
            &self.params,
            &mut self.scratch,
            command,
        )
    }

    /// One policy step (see [`policy_step`]).
    pub fn policy_step(&mut self, ego_action: Option<MetaAction>) {
        self.policy_step_with(ego_action, |_, _, _| {});
    }

    /// One policy step, calling `on_frame` after every frame.
    pub fn policy_step_with(
        &mut self,
        ego_action: Option<MetaAction>,
        on_frame: impl FnMut(&[Vehicle], &SimClock, FrameReport),
    ) {
        let command = ego_action.and_then(|a| self.ego_index().map(|k| (k, a)));
        policy_step(
            &self.network,
            &mut self.vehicles,
            &mut self.clock,
            &self.params,
            &mut self.scratch,
            command,
            on_frame,
        );
    }

    /// `_clear_vehicles`: see [`remove_leaving_vehicles`].
    pub fn remove_leaving_vehicles(&mut self, removed: &mut Vec<u32>) {
        remove_leaving_vehicles(&self.network, &mut self.vehicles, removed);
    }

    /// [`has_arrived`] with the world's quirks and the stock exit distance.
    pub fn has_arrived(&self, v: &Vehicle) -> bool {
        has_arrived(
            v,
            &self.network,
            ARRIVAL_EXIT_DISTANCE_M,
            &self.params.quirks,
        )
    }

    /// `Vehicle.on_road`.
    pub fn on_road(&self, v: &Vehicle) -> bool {
        kinematics::on_road(v, &self.network)
    }
}
