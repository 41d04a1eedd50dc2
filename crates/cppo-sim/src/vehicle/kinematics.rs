//! The kinematic bicycle model of highway-env's `Vehicle` (`vehicle/kinematics.py`):
//! action clipping, one explicit-Euler step, the closest-lane update and the on-road test.
//!
//! The reference point is the centre of the body, half-way between the axles, so the slip
//! angle is β = atan(½·tan δ) and the yaw rate is v·sin β / (L/2).

use crate::math::{py_mod, Vec2};
use crate::road::network::RoadNetwork;
use crate::vehicle::{IdmParams, LowLevelAction, Vehicle, VehicleKind, VehicleParams};

/// What one step applied: the command after [`clip_action`] and the slip angle β (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    pub applied_action: LowLevelAction,
    pub beta_rad: f64,
}

/// highway-env's `clip_actions`: a crashed vehicle gets steering 0 and acceleration
/// −speed (so its speed decays by the factor 1 − dt per step); beyond the speed guard
/// (`params.max_speed_mps` / `min_speed_mps`, ±40) the acceleration is limited so that one
/// unit-time step would bring the speed back to the bound. Steering is not limited here.
pub fn clip_action(v: &Vehicle) -> LowLevelAction {
    let mut a = v.action;
    if v.crashed {
        a.steering_rad = 0.0;
        a.acceleration_mps2 = -v.speed;
    }
    if v.speed > v.params.max_speed_mps {
        a.acceleration_mps2 = py_min(a.acceleration_mps2, v.params.max_speed_mps - v.speed);
    } else if v.speed < v.params.min_speed_mps {
        a.acceleration_mps2 = py_max(a.acceleration_mps2, v.params.min_speed_mps - v.speed);
    }
    a
}

/// Python's `min(a, b)`: `b` only if it is strictly smaller.
#[inline]
fn py_min(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// Python's `max(a, b)`: `b` only if it is strictly larger.
#[inline]
fn py_max(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// Slip angle β (rad) at the body centre for a front-wheel steering angle δ (rad).
#[inline]
pub fn slip_angle(steering_rad: f64) -> f64 {
    (0.5 * steering_rad.tan()).atan()
}

/// One explicit-Euler step of `dt` seconds **without** the closest-lane update (spec §3.2
/// steps 1–6). The clipped command is stored in `v.action`, as highway-env does.
///
/// The position moves with the old heading and speed along ψ + β; a pending impact is
/// then added and sets `crashed`; then the heading and the speed are integrated.
pub fn step_body(v: &mut Vehicle, dt: f64) -> StepOutcome {
    let action = clip_action(v);
    v.action = action;
    let beta = slip_angle(action.steering_rad);
    let course = v.heading + beta;
    let velocity = Vec2::new(v.speed * course.cos(), v.speed * course.sin());
    v.position += velocity * dt;
    if let Some(impact) = v.impact.take() {
        v.position += impact;
        v.crashed = true;
    }
    v.heading += v.speed * beta.sin() / (v.params.length_m / 2.0) * dt;
    v.speed += action.acceleration_mps2 * dt;
    StepOutcome {
        applied_action: action,
        beta_rad: beta,
    }
}

/// `Vehicle.predict_trajectory_constant_speed(times)` of a plain `Vehicle` (prediction type
/// `"constant_steering"`): a copy holds its steering with zero acceleration and is stepped by
/// the differences of `times_s` (`np.diff` with a leading 0); the lane updates of those steps
/// change no pose, so they are skipped. The pose after each step goes to `out`.
pub fn predict_constant_steering(v: &Vehicle, times_s: &[f64], out: &mut [(Vec2, f64)]) {
    predict_constant_steering_with(v, times_s, out, |copy, dt| {
        step_body(copy, dt);
    });
}

/// `Vehicle.predict_trajectory_constant_speed` with the class's own `step` (`step_body`: the
/// pose update without the lane update): a copy holding its steering at zero acceleration,
/// stepped by the differences of `times_s`.
pub fn predict_constant_steering_with(
    v: &Vehicle,
    times_s: &[f64],
    out: &mut [(Vec2, f64)],
    step_body: impl Fn(&mut Vehicle, f64),
) {
    let mut copy = v.clone();
    copy.action = LowLevelAction {
        steering_rad: v.action.steering_rad,
        acceleration_mps2: 0.0,
    };
    let mut previous_s = 0.0;
    for (pose, &t) in out.iter_mut().zip(times_s) {
        step_body(&mut copy, t - previous_s);
        previous_s = t;
        *pose = (copy.position, copy.heading);
    }
}

/// `Vehicle.step(dt)`: [`step_body`], then `lane_index` becomes the closest lane of the new
/// pose (spec §2.4, heading-weighted, first minimum in graph order).
pub fn step(v: &mut Vehicle, dt: f64, network: &RoadNetwork) -> StepOutcome {
    let outcome = step_body(v, dt);
    update_lane(v, network);
    outcome
}

/// `on_state_update`: set `lane_index` to the closest lane of the current pose.
#[inline]
pub fn update_lane(v: &mut Vehicle, network: &RoadNetwork) {
    v.lane_index = network.closest_lane_index(v.position, Some(v.heading));
}

/// `Vehicle.on_road` (spec §3.4): the position is on its current (closest) lane with
/// margin 0, i.e. |r| ≤ w/2 and −5 ≤ s < L + 5.
pub fn on_road(v: &Vehicle, network: &RoadNetwork) -> bool {
    network.lane(v.lane_index).on_lane(v.position, 0.0)
}

impl Vehicle {
    /// A vehicle as highway-env's constructors leave it (`RoadObject` / `Vehicle` /
    /// `ControlledVehicle.__init__` without target or route): `lane_index` is the closest
    /// lane of the pose, `target_lane_index = lane_index`, `target_speed = speed`, no route,
    /// no pending impact, not crashed, collidable and solid, command zero, not yielding.
    ///
    /// IDM-only fields (`timer_s`, `enable_lane_change`) and ego-only fields
    /// (`target_speeds`, `speed_index`) are neutral here; [`Vehicle::idm`] and
    /// [`Vehicle::ego`] set them.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: u32,
        kind: VehicleKind,
        network: &RoadNetwork,
        position: Vec2,
        heading: f64,
        speed: f64,
        params: VehicleParams,
        idm: IdmParams,
    ) -> Vehicle {
        let lane_index = network.closest_lane_index(position, Some(heading));
        Vehicle {
            id,
            kind,
            position,
            heading,
            speed,
            lateral_speed_mps: 0.0,
            yaw_rate_radps: 0.0,
            action: LowLevelAction::default(),
            crashed: false,
            hit: false,
            impact: None,
            collidable: true,
            solid: true,
            check_collisions: true,
            lane_index,
            target_lane_index: lane_index,
            target_speed: speed,
            route: Vec::new(),
            has_route: false,
            is_yielding: false,
            yield_timer: 0.0,
            target_speed_before_yield: speed,
            timer_s: 0.0,
            enable_lane_change: false,
            target_speeds: Vec::new(),
            speed_index: 0,
            params,
            idm,
        }
    }

    /// `IDMVehicle(road, position, heading, speed, target_speed=target_speed)`: the
    /// highway-env controller constants, the given IDM constants, lane changes enabled, and
    /// the MOBIL clock started at ((x + y)·π) mod `lane_change_delay_s` (floored modulo).
    ///
    /// A target speed of `None` **or exactly 0** falls back to the initial speed
    /// (highway-env's `target_speed or speed`); assign `target_speed` afterwards to set 0.
    pub fn idm(
        id: u32,
        network: &RoadNetwork,
        position: Vec2,
        heading: f64,
        speed: f64,
        target_speed: Option<f64>,
        idm: IdmParams,
    ) -> Vehicle {
        let mut v = Vehicle::new(
            id,
            VehicleKind::Idm,
            network,
            position,
            heading,
            speed,
            VehicleParams::HIGHWAY_ENV,
            idm,
        );
        v.target_speed = python_or(target_speed, speed);
        v.target_speed_before_yield = v.target_speed;
        v.enable_lane_change = true;
        v.timer_s = py_mod(
            (position.x + position.y) * std::f64::consts::PI,
            idm.lane_change_delay_s,
        );
        v
    }

    /// `Vehicle(road, position, heading, speed)`: the ego of `ContinuousAction` /
    /// `DiscreteAction`, a plain kinematic vehicle under low-level commands. It has no
    /// `target_speed` attribute, which MOBIL reads as 0 (`getattr(v, "target_speed", 0)`).
    pub fn commanded(
        id: u32,
        network: &RoadNetwork,
        position: Vec2,
        heading: f64,
        speed: f64,
        params: VehicleParams,
    ) -> Vehicle {
        let mut v = Vehicle::new(
            id,
            VehicleKind::Commanded,
            network,
            position,
            heading,
            speed,
            params,
            IdmParams::default(),
        );
        v.target_speed = 0.0;
        v.target_speed_before_yield = 0.0;
        v
    }
}

/// Python's `value or fallback` for an optional float: None and 0.0 are falsy.
#[inline]
pub(crate) fn python_or(value: Option<f64>, fallback: f64) -> f64 {
    match value {
        Some(x) if x != 0.0 => x,
        _ => fallback,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::lane::{Lane, LineType};

    /// One straight 100 m lane along +x.
    fn one_lane() -> RoadNetwork {
        let mut n = RoadNetwork::new();
        let lane = Lane::straight(
            Vec2::new(0.0, 0.0),
            Vec2::new(100.0, 0.0),
            4.0,
            [LineType::None; 2],
        );
        n.add_lane("a", "b", lane);
        n
    }

    fn bare(speed: f64, steering: f64, acc: f64) -> Vehicle {
        let mut v = Vehicle::idm(
            0,
            &one_lane(),
            Vec2::new(1.0, 2.0),
            0.3,
            speed,
            None,
            IdmParams::INTERSECTION,
        );
        v.action = LowLevelAction {
            steering_rad: steering,
            acceleration_mps2: acc,
        };
        v
    }

    #[test]
    fn crashed_vehicle_brakes_geometrically() {
        let mut v = bare(10.0, 0.4, 3.0);
        v.crashed = true;
        let out = step_body(&mut v, 0.1);
        assert_eq!(
            out.applied_action,
            LowLevelAction {
                steering_rad: 0.0,
                acceleration_mps2: -10.0
            }
        );
        assert_eq!(v.action, out.applied_action);
        assert!((v.speed - 9.0).abs() < 1e-12);
        assert_eq!(v.heading, 0.3);
    }

    #[test]
    fn speed_guard_limits_acceleration_only_beyond_bound() {
        let v = bare(41.0, 0.0, 5.0);
        assert_eq!(clip_action(&v).acceleration_mps2, -1.0);
        let v = bare(-42.0, 0.0, -5.0);
        assert_eq!(clip_action(&v).acceleration_mps2, 2.0);
        let v = bare(39.0, 0.7, 5.0);
        assert_eq!(clip_action(&v), v.action);
    }

    #[test]
    fn impact_is_applied_after_the_motion_and_crashes() {
        let mut v = bare(0.0, 0.0, 0.0);
        v.impact = Some(Vec2::new(0.5, -0.25));
        step_body(&mut v, 1.0 / 15.0);
        assert_eq!(v.position, Vec2::new(1.5, 1.75));
        assert!(v.crashed && v.impact.is_none());
    }

    #[test]
    fn straight_step_moves_along_heading() {
        let mut v = bare(6.0, 0.0, 1.5);
        step_body(&mut v, 0.5);
        assert!((v.position.x - (1.0 + 3.0 * 0.3f64.cos())).abs() < 1e-12);
        assert!((v.position.y - (2.0 + 3.0 * 0.3f64.sin())).abs() < 1e-12);
        assert_eq!(v.heading, 0.3);
        assert_eq!(v.speed, 6.75);
    }

    #[test]
    fn python_or_treats_zero_as_missing() {
        assert_eq!(python_or(Some(0.0), 7.0), 7.0);
        assert_eq!(python_or(None, 7.0), 7.0);
        assert_eq!(python_or(Some(3.0), 7.0), 3.0);
    }

    #[test]
    fn step_updates_lane_and_on_road() {
        let network = one_lane();
        let mut v = bare(10.0, 0.0, 0.0);
        v.position = Vec2::new(50.0, 1.9);
        v.heading = 0.0;
        step(&mut v, 0.1, &network);
        assert_eq!(v.lane_index, network.lane_index("a", "b", 0).unwrap());
        assert!(on_road(&v, &network));
        v.position.y = 2.1;
        assert!(!on_road(&v, &network));
    }

    #[test]
    fn idm_constructor_follows_highway_env() {
        let network = one_lane();
        let v = Vehicle::idm(
            3,
            &network,
            Vec2::new(10.0, 0.5),
            0.0,
            8.0,
            Some(0.0),
            IdmParams::INTERSECTION,
        );
        assert_eq!(v.target_speed, 8.0);
        assert_eq!(v.target_lane_index, v.lane_index);
        assert!(v.enable_lane_change && !v.has_route && v.route.is_empty());
        assert!((v.timer_s - crate::math::py_mod(10.5 * std::f64::consts::PI, 1.0)).abs() < 1e-15);
        let v = Vehicle::idm(
            3,
            &network,
            Vec2::new(-10.0, 0.5),
            0.0,
            8.0,
            Some(6.0),
            IdmParams::INTERSECTION,
        );
        assert_eq!(v.target_speed, 6.0);
        assert!((0.0..1.0).contains(&v.timer_s));
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn speed_beyond_the_guard_never_moves_away(
                speed in -80.0..80.0f64, acc in -100.0..100.0f64, dt in 0.001..1.0f64, crashed: bool
            ) {
                let mut v = bare(speed, 0.1, acc);
                v.crashed = crashed;
                step_body(&mut v, dt);
                let (max, min) = (v.params.max_speed_mps, v.params.min_speed_mps);
                if speed > max {
                    prop_assert!(v.speed <= speed);
                } else if speed < min {
                    prop_assert!(v.speed >= speed);
                }
                if crashed {
                    // Geometric decay towards 0, never past it.
                    prop_assert!(v.speed.abs() <= speed.abs() && v.speed * speed >= 0.0);
                }
            }

            #[test]
            fn finite_input_gives_finite_output(
                x in -1e3..1e3f64, y in -1e3..1e3f64, heading in -20.0..20.0f64,
                speed in -50.0..50.0f64, steering in -1.5..1.5f64, acc in -50.0..50.0f64,
                dt in 0.0..1.0f64, ix in -3.0..3.0f64, iy in -3.0..3.0f64, impact: bool
            ) {
                let network = one_lane();
                let mut v = bare(speed, steering, acc);
                v.position = Vec2::new(x, y);
                v.heading = heading;
                v.impact = impact.then_some(Vec2::new(ix, iy));
                let out = step(&mut v, dt, &network);
                prop_assert!(v.position.is_finite() && v.heading.is_finite() && v.speed.is_finite());
                prop_assert!(out.beta_rad.is_finite() && out.beta_rad.abs() < std::f64::consts::FRAC_PI_2);
                prop_assert_eq!(v.crashed, impact);
            }
        }
    }
}
