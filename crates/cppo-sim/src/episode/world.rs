//! The [`World`] of a recorded episode's `initial_state`: the network of its config, every
//! vehicle's full state in road order, the clocks. Used by the conformance replay and by the
//! stock environment's `reset_from_recording`, so it lives with the episode format rather than
//! with either of them.

use super::{build_network, vehicle_from_state, EpisodeError, EpisodeFile};
use crate::quirks::Quirks;
use crate::road::network::LaneIndex;
use crate::road::regulation::RegulationParams;
use crate::vehicle::behavior::NeighbourSearch;
use crate::world::{SimParams, World};
use std::path::Path;

/// Rebuild the world of `initial_state` (vehicles in road order) with the given quirks
/// ([`Quirks::highway_env_1_12`] reproduces the recording).
pub fn initial_world(
    file: &EpisodeFile,
    path: &Path,
    quirks: Quirks,
) -> Result<World, EpisodeError> {
    let invalid = |field: String, expected: &str| EpisodeError::Invalid {
        path: path.to_path_buf(),
        field,
        expected: expected.to_string(),
    };
    let network = build_network(&file.config, path)?;
    let init = &file.initial_state;
    let c = &file.config;
    let connected = c.neighbour_vehicles_connected_lanes
        || init
            .road
            .neighbour_vehicles_connected_lanes
            .unwrap_or(false);
    let params = SimParams {
        simulation_frequency_hz: c.simulation_frequency,
        policy_frequency_hz: c.policy_frequency,
        regulate: true,
        regulation: RegulationParams {
            frequency_hz: init.road.regulation_frequency,
            yield_duration_s: init.road.yield_duration,
            ..RegulationParams::default()
        },
        neighbour_search: if connected {
            NeighbourSearch::ConnectedLanes
        } else {
            NeighbourSearch::SingleLane
        },
        quirks,
    };
    let mut world =
        World::new(network, params).map_err(|e| invalid("config".into(), &e.to_string()))?;
    if let Some(period) = init.road.regulation_period_steps {
        if period != world.params.regulation_period_steps() {
            return Err(invalid(
                "initial_state.road.regulation_period_steps".into(),
                &format!(
                    "int(1/dt/REGULATION_FREQUENCY) = {}",
                    world.params.regulation_period_steps()
                ),
            ));
        }
    }
    world.clock.road_steps = init.road.steps;
    world.clock.env_steps = init.env.steps;
    world.clock.time_s = init.env.time;

    let mut seen = std::collections::HashSet::new();
    for (k, id) in init.vehicle_order.iter().enumerate() {
        if !seen.insert(*id) {
            return Err(invalid(
                format!("initial_state.vehicle_order[{k}]"),
                "distinct vehicle ids",
            ));
        }
    }
    if init.vehicles.len() != init.vehicle_order.len() {
        return Err(invalid(
            "initial_state.vehicles".into(),
            &format!(
                "one state per id of vehicle_order ({} ids)",
                init.vehicle_order.len()
            ),
        ));
    }
    for &id in &init.vehicle_order {
        let (k, state) = init
            .vehicles
            .iter()
            .enumerate()
            .find(|(_, s)| s.id == id)
            .ok_or_else(|| {
                invalid(
                    "initial_state.vehicles".into(),
                    &format!("a state for vehicle id {id}"),
                )
            })?;
        let field = format!("initial_state.vehicles[{k}]");
        let v = vehicle_from_state(state, &world.network, path, &field)?;
        // The recorded lane must be the closest lane (up to exact junction ties).
        let closest = world
            .network
            .closest_lane_index(v.position, Some(v.heading));
        if closest != v.lane_index {
            let d = |l: LaneIndex| {
                world
                    .network
                    .lane(l)
                    .distance_with_heading(v.position, Some(v.heading), 1.0)
            };
            if (d(v.lane_index) - d(closest)).abs() > 1e-6 {
                return Err(invalid(
                    format!("{field}.lane_index"),
                    &format!(
                        "the closest lane of the position ({})",
                        world.network.describe_lane_index(closest)
                    ),
                ));
            }
        }
        if v.is_ego() != (id == init.ego_id) {
            return Err(invalid(
                format!("{field}.class"),
                "MDPVehicle for the ego and only for the ego",
            ));
        }
        world.vehicles.push(v);
    }
    if !seen.contains(&init.ego_id) {
        return Err(invalid(
            "initial_state.ego_id".into(),
            "the id of a vehicle of vehicle_order",
        ));
    }
    Ok(world)
}
