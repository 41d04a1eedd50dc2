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
use crate::road::conflict_zone::{ConflictZone, YieldingRule};
use crate::road::network::RoadNetwork;
use crate::road::regulation::{
    enforce_first_come_first_served, enforce_road_rules, RegulationParams, RegulationParamsError,
    RegulationScratch,
};
use crate::vehicle::behavior::{idm_act, NeighbourSearch, Others};
use crate::vehicle::collision::{handle_collisions_with, CollisionRules};
use crate::vehicle::controller::{ego_act, MetaAction};
use crate::vehicle::{dynamics, kinematics};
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
    /// The conflict table and the reservations of [`YieldingRule::FirstComeFirstServed`]
    /// (episode state: [`World::clear_traffic_state`] forgets the reservations).
    pub conflict_zone: ConflictZone,
}

/// What happened in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameReport {
    /// Whether the right-of-way rules were enforced in this frame.
    pub regulation_ran: bool,
}

/// `a.handle_collisions(b)` for the pair (i, j) under the world's collision quirks: with
/// `collision_early_crash` off, a push and a crash only when the bodies overlap now.
fn collide_pair(vehicles: &mut [Vehicle], i: usize, j: usize, dt: f64, quirks: &Quirks) {
    let rules = CollisionRules {
        precheck_first_speed_only: quirks.collision_precheck_first_speed_only,
        early_crash: quirks.collision_early_crash,
    };
    handle_collisions_with(vehicles, i, j, dt, rules);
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
            // `Vehicle.act()` without an action keeps the command it holds.
            VehicleKind::Commanded | VehicleKind::Bicycle => {}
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
        match params.regulation.yielding {
            YieldingRule::HighwayEnv => enforce_road_rules(
                vehicles,
                network,
                &params.regulation,
                &params.quirks,
                &mut scratch.regulation,
            ),
            YieldingRule::FirstComeFirstServed => enforce_first_come_first_served(
                vehicles,
                network,
                &params.regulation,
                &params.quirks,
                &mut scratch.regulation,
                &mut scratch.conflict_zone,
                clock.road_steps,
                params.regulation_period_steps() as f64 * dt,
            ),
        }
    }
    let hold_when_yielding = params.regulation.yielding == YieldingRule::FirstComeFirstServed;
    for v in vehicles.iter_mut() {
        if v.kind == VehicleKind::Idm {
            // IDMVehicle.step advances the MOBIL clock before moving.
            v.timer_s += dt;
        }
        if v.kind == VehicleKind::Bicycle {
            dynamics::step(v, dt, network);
        } else {
            kinematics::step(v, dt, network);
        }
        if v.is_yielding && v.speed < 0.0 && hold_when_yielding {
            // IDM towards a target speed of 0 overshoots below 0 and back every frame; a
            // waiting vehicle then rolls back and forth and its steering, divided by the
            // tiny speed, turns it into the vehicle beside it. Under the reservation rule
            // a yielding vehicle does not roll backwards.
            v.speed = 0.0;
        }
    }
    for i in 0..vehicles.len() {
        for j in i + 1..vehicles.len() {
            collide_pair(vehicles, i, j, dt, &params.quirks);
        }
    }
    regulation_ran
}

/// One simulation frame (see the module docs). `commands` = (index in `vehicles`,
/// meta-action) of each controlled vehicle that gets one, applied in that order before the
/// decisions (highway-env's `MultiAgentAction.act` goes through its agents in order); pass
/// them on the first frame of a policy step only, as [`policy_step`] does.
pub fn step_frame(
    network: &RoadNetwork,
    vehicles: &mut [Vehicle],
    clock: &mut SimClock,
    params: &SimParams,
    scratch: &mut Scratch,
    commands: &[(usize, MetaAction)],
) -> FrameReport {
    for &(ego, action) in commands {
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
/// meta-actions go to their vehicles on the frame where env_steps is a multiple of the
/// frames per step (highway-env's test). `on_frame` sees the state after each frame.
#[allow(clippy::too_many_arguments)]
pub fn policy_step(
    network: &RoadNetwork,
    vehicles: &mut [Vehicle],
    clock: &mut SimClock,
    params: &SimParams,
    scratch: &mut Scratch,
    commands: &[(usize, MetaAction)],
    mut on_frame: impl FnMut(&[Vehicle], &SimClock, FrameReport),
) {
    clock.time_s += 1.0 / f64::from(params.policy_frequency_hz);
    let frames = params.frames_per_policy_step();
    for _ in 0..frames {
        let now: &[(usize, MetaAction)] = if clock.env_steps.is_multiple_of(frames) {
            commands
        } else {
            &[]
        };
        let report = step_frame(network, vehicles, clock, params, scratch, now);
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
        let keep = v.is_ego() || (v.has_route && !is_leaving(v, network));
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
            command.as_slice(),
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
        self.policy_step_commands(command.as_slice(), on_frame);
    }

    /// One policy step with a meta-action for each of several controlled vehicles
    /// ((index in `vehicles`, meta-action), applied in that order), calling `on_frame` after
    /// every frame.
    pub fn policy_step_commands(
        &mut self,
        commands: &[(usize, MetaAction)],
        on_frame: impl FnMut(&[Vehicle], &SimClock, FrameReport),
    ) {
        policy_step(
            &self.network,
            &mut self.vehicles,
            &mut self.clock,
            &self.params,
            &mut self.scratch,
            commands,
            on_frame,
        );
    }

    /// Forget the traffic state kept outside the vehicles (the box reservations), for a new
    /// episode in this world: vehicle ids are reused.
    pub fn clear_traffic_state(&mut self) {
        self.scratch.conflict_zone.clear_requests();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::controller::plan_route_to;
    use crate::vehicle::{IdmParams, VehicleParams};

    fn node(net: &RoadNetwork, name: &str) -> crate::road::network::NodeId {
        net.node_id(name).unwrap()
    }

    /// An IDM vehicle at s on `(from, to, 0)` heading for `dest`.
    fn idm_on(
        net: &RoadNetwork,
        id: u32,
        from: &str,
        to: &str,
        s: f64,
        speed: f64,
        dest: &str,
    ) -> Vehicle {
        let lane = net.lane(net.lane_index(from, to, 0).unwrap());
        let mut v = Vehicle::idm(
            id,
            net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            speed,
            None,
            IdmParams::INTERSECTION,
        );
        plan_route_to(&mut v, net, node(net, dest), None);
        v
    }

    fn ego_on(net: &RoadNetwork, id: u32, from: &str, to: &str, s: f64, dest: &str) -> Vehicle {
        let lane = net.lane(net.lane_index(from, to, 0).unwrap());
        let mut v = Vehicle::ego(
            id,
            net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            9.0,
            None,
            &[0.0, 4.5, 9.0],
            VehicleParams::HIGHWAY_ENV,
        );
        plan_route_to(&mut v, net, node(net, dest), None);
        v
    }

    fn busy_world(quirks: Quirks) -> World {
        let net = RoadNetwork::intersection(1);
        let mut vehicles = vec![
            idm_on(&net, 0, "o1", "ir1", 80.0, 8.0, "o3"),
            idm_on(&net, 1, "o3", "ir3", 85.0, 8.5, "o0"),
            idm_on(&net, 2, "o2", "ir2", 90.0, 7.5, "o1"),
            idm_on(&net, 3, "o1", "ir1", 60.0, 9.0, "o2"),
        ];
        vehicles.push(ego_on(&net, 9, "o0", "ir0", 70.0, "o1"));
        let mut world = World::new(
            net,
            SimParams {
                quirks,
                ..SimParams::default()
            },
        )
        .unwrap();
        world.vehicles = vehicles;
        world
    }

    #[test]
    fn params_defaults_and_validation() {
        let p = SimParams::default();
        p.validate().unwrap();
        assert_eq!(p.frames_per_policy_step(), 15);
        assert_eq!(p.regulation_period_steps(), 7);
        assert_eq!(p.dt_s(), 1.0 / 15.0);
        let bad = SimParams {
            policy_frequency_hz: 0,
            ..p
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("policy_frequency_hz"));
        let bad = SimParams {
            policy_frequency_hz: 30,
            ..p
        };
        assert!(bad.validate().is_err());
        let bad = SimParams {
            simulation_frequency_hz: 0,
            ..p
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("simulation_frequency_hz"));
        let mut bad = p;
        bad.regulation.frequency_hz = -1.0;
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("frequency_hz"));
        assert_eq!(
            SimParams {
                policy_frequency_hz: 5,
                ..p
            }
            .frames_per_policy_step(),
            3
        );
    }

    #[test]
    fn stepping_is_deterministic_and_counts_frames() {
        for quirks in [Quirks::highway_env_1_12(), Quirks::default()] {
            let mut a = busy_world(quirks);
            let mut b = busy_world(quirks);
            let (mut regulation_frames, mut yielding) = (0, 0);
            for k in 0..8 {
                let action = Some(MetaAction::ALL[k % 5]);
                a.policy_step_with(action, |vehicles, _, r| {
                    regulation_frames += u32::from(r.regulation_ran);
                    yielding += vehicles.iter().filter(|v| v.is_yielding).count();
                });
                b.policy_step(action);
            }
            assert!(yielding > 0, "the scene has right-of-way conflicts");
            assert_eq!(a.vehicles, b.vehicles);
            assert_eq!(a.clock, b.clock);
            assert_eq!(a.clock.env_steps, 120);
            assert_eq!(a.clock.road_steps, 120);
            assert_eq!(a.clock.time_s, 8.0);
            assert_eq!(regulation_frames, 120 / 7);
            assert!(a
                .vehicles
                .iter()
                .all(|v| v.position.is_finite() && v.speed.is_finite()));
        }
    }

    #[test]
    fn quirks_change_the_traffic() {
        let mut a = busy_world(Quirks::highway_env_1_12());
        let mut b = busy_world(Quirks::default());
        for _ in 0..6 {
            a.policy_step(Some(MetaAction::Idle));
            b.policy_step(Some(MetaAction::Idle));
        }
        assert_ne!(a.vehicles, b.vehicles);
    }

    #[test]
    fn uturn_after_the_exit_only_with_the_quirk() {
        for (quirk, want_to) in [(true, "ir1"), (false, "o1")] {
            let quirks = Quirks {
                uturn_after_exit: quirk,
                ..Quirks::default()
            };
            let net = RoadNetwork::intersection(1);
            let mut ego = ego_on(&net, 0, "il1", "o1", 98.0, "o1");
            ego.route.clear();
            ego.route.push(ego.lane_index.to_route_entry());
            ego_act(&mut ego, &net, None, &quirks);
            assert_eq!(
                net.node_name(ego.target_lane_index.to),
                want_to,
                "quirk {quirk}"
            );
            if !quirk {
                assert_eq!(ego.route.len(), 1, "the exhausted route is kept");
                assert!(
                    ego.action.steering_rad.abs() < 1e-9,
                    "steers along the exit"
                );
            }
        }
    }

    #[test]
    fn swept_contact_crashes_early_only_with_the_quirk() {
        let net = RoadNetwork::intersection(1);
        // Nose to tail, 5.05 m apart (0.05 m gap), the follower 3 m/s faster: the swept
        // test sees contact within one step, the bodies do not touch yet.
        let lane = net.lane(net.lane_index("o1", "ir1", 0).unwrap());
        let make = |id, s: f64, speed| {
            Vehicle::idm(
                id,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                speed,
                None,
                IdmParams::INTERSECTION,
            )
        };
        for quirk in [true, false] {
            let quirks = Quirks {
                collision_early_crash: quirk,
                ..Quirks::default()
            };
            let mut vehicles = vec![make(0, 50.0, 10.0), make(1, 55.05, 7.0)];
            collide_pair(&mut vehicles, 0, 1, 1.0 / 15.0, &quirks);
            assert_eq!(vehicles[0].impact.is_some(), quirk, "quirk {quirk}: impact");
            assert!(!vehicles[0].crashed && !vehicles[1].crashed);
            // Overlapping bodies crash in both modes.
            let mut vehicles = vec![make(0, 50.0, 10.0), make(1, 54.0, 7.0)];
            collide_pair(&mut vehicles, 0, 1, 1.0 / 15.0, &quirks);
            assert!(vehicles[0].crashed && vehicles[1].crashed);
        }
    }

    #[test]
    fn arrival_and_clean_up() {
        let net = RoadNetwork::intersection(1);
        let any = Quirks::highway_env_1_12();
        let strict = Quirks::default();
        // The ego heads for o1 but is 30 m down the east exit.
        let mut ego = ego_on(&net, 0, "o0", "ir0", 10.0, "o1");
        let exit = net.lane(net.lane_index("il3", "o3", 0).unwrap());
        ego.position = exit.position(30.0, 0.0);
        ego.heading = exit.heading_at(30.0);
        ego.lane_index = net.lane_index("il3", "o3", 0).unwrap();
        assert!(has_arrived(&ego, &net, ARRIVAL_EXIT_DISTANCE_M, &any));
        assert!(!has_arrived(&ego, &net, ARRIVAL_EXIT_DISTANCE_M, &strict));
        let mut on_destination = ego_on(&net, 1, "il1", "o1", 30.0, "o1");
        on_destination.route.truncate(1);
        assert!(has_arrived(
            &on_destination,
            &net,
            ARRIVAL_EXIT_DISTANCE_M,
            &strict
        ));
        on_destination.position = net.lane(on_destination.lane_index).position(20.0, 0.0);
        assert!(!has_arrived(
            &on_destination,
            &net,
            ARRIVAL_EXIT_DISTANCE_M,
            &any
        ));

        let mut world = World::new(net, SimParams::default()).unwrap();
        let leaving = idm_on(&world.network, 5, "il2", "o2", 81.0, 8.0, "o2");
        let staying = idm_on(&world.network, 6, "il2", "o2", 79.0, 8.0, "o2");
        let mut routeless = idm_on(&world.network, 7, "o1", "ir1", 30.0, 8.0, "o3");
        routeless.has_route = false;
        routeless.route.clear();
        let mut ego_leaving = ego_on(&world.network, 8, "il2", "o2", 90.0, "o2");
        ego_leaving.route.truncate(1);
        world.vehicles = vec![leaving, staying, routeless, ego_leaving];
        let mut removed = Vec::new();
        world.remove_leaving_vehicles(&mut removed);
        assert_eq!(removed, vec![5, 7]);
        let ids: Vec<u32> = world.vehicles.iter().map(|v| v.id).collect();
        assert_eq!(ids, vec![6, 8]);
        assert_eq!(world.ego_index(), Some(1));
        assert_eq!(world.index_of(6), Some(0));
        assert!(world.vehicle(5).is_none());
    }
}
