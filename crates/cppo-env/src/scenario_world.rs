//! The task's simulated world: the intersection network and simulation parameters of a
//! config, and the vehicles of a drawn [`Scenario`] placed on it (the surrounding vehicles
//! with their IDM parameters and routes, then the ego with its actuator limits and its route
//! to the goal lane).

use crate::config::{ConfigError, EgoConfig, TaskConfig};
use crate::observation::Goal;
use crate::spawn::Scenario;
use cppo_sim::road::intersection::IntersectionGeometry;
use cppo_sim::road::network::{NodeId, RoadNetwork};
use cppo_sim::road::regulation::RegulationParams;
use cppo_sim::vehicle::controller::plan_route_to;
use cppo_sim::vehicle::{IdmParams, Vehicle, VehicleParams};
use cppo_sim::world::{SimParams, World};

/// Id of the ego in the world (surrounding vehicles are 1..=N_sv).
pub const EGO_ID: u32 = 0;

/// Node `name` of the task's network.
pub(crate) fn node(network: &RoadNetwork, name: &str) -> NodeId {
    network
        .node_id(name)
        .unwrap_or_else(|| panic!("the intersection builder always creates node {name}"))
}

/// The world of a (validated) config before any episode: the intersection with
/// `scenario.lanes_per_direction` lanes and the simulation parameters, without vehicles;
/// with the half size of the intersection's box (m).
pub(crate) fn empty_world(cfg: &TaskConfig) -> Result<(World, f64), ConfigError> {
    let geometry = IntersectionGeometry {
        lanes_per_direction: cfg.scenario.lanes_per_direction,
        ..IntersectionGeometry::default()
    };
    let network = geometry.build().map_err(|e| ConfigError::Invalid {
        field: format!("scenario.{}", e.field),
        expected: e.expected.to_string(),
        got: e.value.clone(),
    })?;
    let box_half_size_m = geometry.right_turn_radius_m
        + (cfg.scenario.lanes_per_direction as f64 - 0.5) * geometry.lane_width_m;
    let params = SimParams {
        simulation_frequency_hz: cfg.simulation.simulation_frequency_hz,
        policy_frequency_hz: cfg.simulation.policy_frequency_hz,
        regulation: RegulationParams {
            yielding: cfg.traffic.yielding,
            ..RegulationParams::default()
        },
        quirks: cfg.simulation.quirks,
        ..SimParams::default()
    };
    let world = World::new(network, params).map_err(|e| ConfigError::Invalid {
        field: "simulation".into(),
        expected: "valid simulation parameters".into(),
        got: e.to_string(),
    })?;
    Ok((world, box_half_size_m))
}

/// Replaces the vehicles of `world` by those of `scenario` (its clock and traffic state
/// reset): the surrounding vehicles with ids 1..=N_sv, then the ego (`ego`'s actuator limits
/// and target speeds) with [`EGO_ID`]. Returns the ego's goal and the nodes of its exit road.
pub(crate) fn place_scenario(
    w: &mut World,
    scenario: &Scenario,
    ego_cfg: &EgoConfig,
) -> (Goal, (NodeId, NodeId)) {
    w.vehicles.clear();
    w.clock = Default::default();
    w.clear_traffic_state();
    let net = &w.network;
    for (k, spawn) in scenario.vehicles.iter().enumerate() {
        let lane_index = net
            .lane_index(
                &format!("o{}", spawn.arm),
                &format!("ir{}", spawn.arm),
                spawn.lane,
            )
            .expect("spawn lanes exist");
        let lane = net.lane(lane_index);
        let idm = IdmParams {
            delta: spawn.delta,
            ..IdmParams::INTERSECTION
        };
        let mut v = Vehicle::idm(
            k as u32 + 1,
            net,
            lane.position(spawn.s_m, 0.0),
            lane.heading_at(spawn.s_m),
            spawn.speed_mps,
            Some(spawn.speed_mps),
            idm,
        );
        let exit = node(net, &format!("o{}", spawn.movement.exit_arm(spawn.arm)));
        plan_route_to(&mut v, net, exit, None);
        w.vehicles.push(v);
    }
    let ego = scenario.ego.expect("draw_scenario always places the ego");
    let goal_nodes = place_ego(w, EGO_ID, 0, &ego, ego_cfg);
    (ego.goal, goal_nodes)
}

/// Appends a controlled vehicle `id` drawn as the ego is (`spawn`, `ego_cfg`'s actuator limits
/// and target speeds) on approach `arm`, its goal exit turned by `arm` quarter turns, with its
/// route to the goal lane. Returns the nodes of its goal exit road.
pub(crate) fn place_ego(
    w: &mut World,
    id: u32,
    arm: u8,
    spawn: &crate::spawn::EgoSpawn,
    ego_cfg: &EgoConfig,
) -> (NodeId, NodeId) {
    let net = &w.network;
    let lane_index = net
        .lane_index(&format!("o{arm}"), &format!("ir{arm}"), spawn.lane)
        .expect("approach lanes exist");
    let lane = net.lane(lane_index);
    let params = VehicleParams {
        max_steering_rad: ego_cfg.max_steering_deg.to_radians(),
        max_accel_mps2: ego_cfg.max_accel_mps2,
        ..VehicleParams::HIGHWAY_ENV
    };
    let mut v = Vehicle::ego(
        id,
        net,
        lane.position(spawn.s_m, 0.0),
        lane.heading_at(spawn.s_m),
        spawn.speed_mps,
        None,
        &ego_cfg.target_speeds_mps,
        params,
    );
    let exit_arm = (spawn.goal.exit.arm() + arm) % 4;
    let goal_nodes = (
        node(net, &format!("il{exit_arm}")),
        node(net, &format!("o{exit_arm}")),
    );
    plan_route_to(&mut v, net, goal_nodes.1, Some(spawn.goal.lane));
    // highway-env appends the ego after the traffic; the order matters for collisions.
    w.vehicles.push(v);
    goal_nodes
}
