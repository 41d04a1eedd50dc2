//! A recorded vehicle state as a [`Vehicle`]: every field assigned after construction.

use crate::math::Vec2;
use crate::road::network::RoadNetwork;
use crate::vehicle::{IdmParams, LowLevelAction, Vehicle, VehicleKind, VehicleParams};
use std::path::Path;

use super::{lane_of, route_entry_of, EpisodeError, VehicleState};

fn finite(x: f64) -> bool {
    x.is_finite()
}

/// Turn a recorded vehicle state into a [`Vehicle`]; `field` is the JSON path of the state
/// (for messages). Every field is assigned after construction, so recorded zeros stay zeros
/// (highway-env's constructors read 0 as "missing").
pub fn vehicle_from_state(
    state: &VehicleState,
    network: &RoadNetwork,
    path: &Path,
    field: &str,
) -> Result<Vehicle, EpisodeError> {
    let bad =
        |sub: &str, expected: &str| EpisodeError::invalid(path, format!("{field}.{sub}"), expected);
    let kind = match state.class.as_str() {
        "IDMVehicle" => VehicleKind::Idm,
        "MDPVehicle" => VehicleKind::Mdp,
        "Vehicle" => VehicleKind::Commanded,
        "BicycleVehicle" => VehicleKind::Bicycle,
        _ => {
            return Err(bad(
                "class",
                "\"IDMVehicle\", \"MDPVehicle\", \"Vehicle\" or \"BicycleVehicle\"",
            ))
        }
    };
    let position = Vec2::new(state.position[0], state.position[1]);
    if !position.is_finite() {
        return Err(bad("position", "finite coordinates"));
    }
    if !finite(state.heading) {
        return Err(bad("heading", "a finite heading"));
    }
    if !finite(state.speed) {
        return Err(bad("speed", "a finite speed"));
    }
    if !finite(state.target_speed) {
        return Err(bad("target_speed", "a finite speed"));
    }
    let lane_index = lane_of(network, &state.lane_index)
        .ok_or_else(|| bad("lane_index", "a lane of the network"))?;
    let target_lane_index = lane_of(network, &state.target_lane_index)
        .ok_or_else(|| bad("target_lane_index", "a lane of the network"))?;
    let c = &state.constants;
    let kp_ok = |kp: f64, tau: f64| (kp - 1.0 / tau).abs() <= 1e-12 * kp.abs().max(1.0);
    for (name, value) in [
        ("LENGTH", c.LENGTH),
        ("WIDTH", c.WIDTH),
        ("TAU_ACC", c.TAU_ACC),
        ("TAU_HEADING", c.TAU_HEADING),
        ("TAU_LATERAL", c.TAU_LATERAL),
        ("MAX_STEERING_ANGLE", c.MAX_STEERING_ANGLE),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(bad(&format!("constants.{name}"), "a positive number"));
        }
    }
    if !(c.MAX_SPEED.is_finite() && c.MIN_SPEED.is_finite() && c.TAU_PURSUIT.is_finite()) {
        return Err(bad(
            "constants",
            "finite MAX_SPEED, MIN_SPEED and TAU_PURSUIT",
        ));
    }
    if !kp_ok(c.KP_A, c.TAU_ACC)
        || !kp_ok(c.KP_HEADING, c.TAU_HEADING)
        || !kp_ok(c.KP_LATERAL, c.TAU_LATERAL)
    {
        return Err(bad(
            "constants",
            "KP_A, KP_HEADING, KP_LATERAL equal to 1/TAU of the same name",
        ));
    }
    let params = VehicleParams {
        length_m: c.LENGTH,
        width_m: c.WIDTH,
        max_speed_mps: c.MAX_SPEED,
        min_speed_mps: c.MIN_SPEED,
        max_steering_rad: c.MAX_STEERING_ANGLE,
        max_accel_mps2: f64::INFINITY,
        tau_acc_s: c.TAU_ACC,
        tau_heading_s: c.TAU_HEADING,
        tau_lateral_s: c.TAU_LATERAL,
        tau_pursuit_s: c.TAU_PURSUIT,
    };
    let d = IdmParams::INTERSECTION;
    let idm = IdmParams {
        acc_max_mps2: c.ACC_MAX.unwrap_or(d.acc_max_mps2),
        comfort_acc_max_mps2: c.COMFORT_ACC_MAX.unwrap_or(d.comfort_acc_max_mps2),
        comfort_acc_min_mps2: c.COMFORT_ACC_MIN.unwrap_or(d.comfort_acc_min_mps2),
        distance_wanted_m: c.DISTANCE_WANTED.unwrap_or(d.distance_wanted_m),
        time_wanted_s: c.TIME_WANTED.unwrap_or(d.time_wanted_s),
        delta: state.DELTA.or(c.DELTA).unwrap_or(d.delta),
        politeness: c.POLITENESS.unwrap_or(d.politeness),
        lane_change_min_acc_gain_mps2: c
            .LANE_CHANGE_MIN_ACC_GAIN
            .unwrap_or(d.lane_change_min_acc_gain_mps2),
        lane_change_max_braking_imposed_mps2: c
            .LANE_CHANGE_MAX_BRAKING_IMPOSED
            .unwrap_or(d.lane_change_max_braking_imposed_mps2),
        lane_change_delay_s: c.LANE_CHANGE_DELAY.unwrap_or(d.lane_change_delay_s),
    };
    let idm_values = [
        idm.acc_max_mps2,
        idm.comfort_acc_max_mps2,
        idm.comfort_acc_min_mps2,
        idm.distance_wanted_m,
        idm.time_wanted_s,
        idm.delta,
        idm.politeness,
        idm.lane_change_min_acc_gain_mps2,
        idm.lane_change_max_braking_imposed_mps2,
        idm.lane_change_delay_s,
    ];
    if idm_values.iter().any(|x| !x.is_finite()) {
        return Err(bad("constants", "finite IDM constants and DELTA"));
    }
    if idm.acc_max_mps2 < 0.0 {
        // The IDM clips its acceleration to ±ACC_MAX.
        return Err(bad("constants.ACC_MAX", "a number >= 0"));
    }
    let mut v = Vehicle::new(
        state.id,
        kind,
        network,
        position,
        state.heading,
        state.speed,
        params,
        idm,
    );
    v.lane_index = lane_index;
    v.target_lane_index = target_lane_index;
    v.target_speed = state.target_speed;
    v.target_speed_before_yield = state.target_speed;
    v.action = LowLevelAction {
        steering_rad: state.action.steering,
        acceleration_mps2: state.action.acceleration,
    };
    if !(v.action.steering_rad.is_finite() && v.action.acceleration_mps2.is_finite()) {
        return Err(bad("action", "a finite steering and acceleration"));
    }
    v.crashed = state.crashed;
    v.hit = state.hit;
    v.impact = match state.impact {
        Some([x, y]) if x.is_finite() && y.is_finite() => Some(Vec2::new(x, y)),
        Some(_) => return Err(bad("impact", "finite coordinates or null")),
        None => None,
    };
    v.collidable = state.collidable;
    v.solid = state.solid;
    v.check_collisions = state.check_collisions;
    v.route.clear();
    v.has_route = state.route.is_some();
    if let Some(route) = &state.route {
        for (k, entry) in route.iter().enumerate() {
            let e = route_entry_of(network, entry).ok_or_else(|| {
                bad(
                    &format!("route[{k}]"),
                    "a road of the network (and a lane id on it)",
                )
            })?;
            v.route.push(e);
        }
    }
    v.is_yielding = state.is_yielding;
    v.yield_timer = state.yield_timer.unwrap_or(0.0);
    if !v.yield_timer.is_finite() {
        return Err(bad("yield_timer", "a finite number or null"));
    }
    match kind {
        VehicleKind::Idm => {
            v.timer_s = state
                .timer
                .ok_or_else(|| bad("timer", "the MOBIL timer of an IDM vehicle"))?;
            if !v.timer_s.is_finite() {
                return Err(bad("timer", "a finite number of seconds"));
            }
            v.enable_lane_change = state.enable_lane_change.unwrap_or(true);
        }
        VehicleKind::Mdp => {
            let speeds = state
                .target_speeds
                .as_ref()
                .ok_or_else(|| bad("target_speeds", "the ego's list of target speeds"))?;
            if speeds.is_empty() || speeds.iter().any(|s| !s.is_finite()) {
                return Err(bad("target_speeds", "a non-empty list of finite speeds"));
            }
            let index = state
                .speed_index
                .ok_or_else(|| bad("speed_index", "the ego's speed index"))?;
            if index >= speeds.len() {
                return Err(bad("speed_index", "an index into target_speeds"));
            }
            v.target_speeds.clear();
            v.target_speeds.extend_from_slice(speeds);
            v.speed_index = index;
            v.enable_lane_change = false;
        }
        // A plain `Vehicle` has no target speed (MOBIL reads 0) and no controller state.
        VehicleKind::Commanded => {
            v.target_speed = 0.0;
            v.enable_lane_change = false;
        }
        VehicleKind::Bicycle => {
            v.target_speed = 0.0;
            v.enable_lane_change = false;
            v.lateral_speed_mps = state.lateral_speed.unwrap_or(0.0);
            v.yaw_rate_radps = state.yaw_rate.unwrap_or(0.0);
            if !(v.lateral_speed_mps.is_finite() && v.yaw_rate_radps.is_finite()) {
                return Err(bad("lateral_speed", "a finite lateral speed and yaw rate"));
            }
        }
    }
    Ok(v)
}
