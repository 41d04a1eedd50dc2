//! highway-env 1.12.1's dynamical bicycle, `BicycleVehicle` (`vehicle/dynamics.py`): the ego
//! of `ContinuousAction` / `DiscreteAction` with `dynamical: True` (intersection-v1).
//!
//! The state is (x, y, ψ, v, v_lat, r): the pose, the longitudinal speed, the lateral speed
//! and the yaw rate. Tyre forces are linear in the slip angles (cornering stiffness
//! `FRICTION_FRONT` / `FRICTION_REAR`, Rajamani 2011 ch. 2, eqs. 2.21–2.28); below 1 m/s they
//! are replaced by a damping of v_lat and r. One step is highway-env's single RK4 step of
//! `dt` over that derivative, with the command held constant.
//!
//! Operation order follows numpy's: the body-to-world rotation `R @ [v, v_lat]` goes to
//! OpenBLAS's dgemv, which rounds each row as `fma(R[i,0], v, R[i,1]·v_lat)` (as in
//! `road/intersection.rs`); RK4's combination is `state + (dt/6)·(((f1 + 2 f2) + 2 f3) + f4)`.
//!
//! Where highway-env's class differs from the kinematic `Vehicle`:
//! * a pending collision impact is never applied (its `step` does not read `impact`), so a
//!   collision only sets `crashed` when the bodies overlap;
//! * `clip_actions` also clips the steering to ±π/2 and the yaw rate to ±2π rad/s (the
//!   latter is state: it is written back before the integration);
//! * its velocity everywhere else (observations, collisions' swept test) is `v·(cos ψ,
//!   sin ψ)`, the lateral speed left out, as `Vehicle.velocity` has it.

use crate::math::{fused_mul_add, Vec2};
use crate::road::network::RoadNetwork;
use crate::vehicle::kinematics::{clip_action, predict_constant_steering_with, update_lane};
use crate::vehicle::{LowLevelAction, Vehicle, VehicleKind, VehicleParams};

/// `BicycleVehicle.MASS` (kg).
pub const MASS_KG: f64 = 1.0;
/// `Vehicle.LENGTH`, the class constant the bicycle's geometry is derived from (m).
const CLASS_LENGTH_M: f64 = 5.0;
/// `Vehicle.WIDTH` (m).
const CLASS_WIDTH_M: f64 = 2.0;
/// Distance from the centre of mass to the front axle, `LENGTH / 2` (m).
pub const LENGTH_A_M: f64 = CLASS_LENGTH_M / 2.0;
/// Distance from the centre of mass to the rear axle, `LENGTH / 2` (m).
pub const LENGTH_B_M: f64 = CLASS_LENGTH_M / 2.0;
/// Cornering stiffness of the front and rear tyres, `15 · MASS` (N/rad).
pub const FRICTION_FRONT_N: f64 = 15.0 * MASS_KG;
pub const FRICTION_REAR_N: f64 = 15.0 * MASS_KG;
/// Bound on the yaw rate, `2π` (rad/s).
pub const MAX_ANGULAR_SPEED_RADPS: f64 = 2.0 * std::f64::consts::PI;
/// Bound on the steering angle that the linearisation needs, `π/2` (rad).
pub const MAX_STEERING_RAD: f64 = std::f64::consts::PI / 2.0;
/// Below this |v| (m/s) the tyre model gives way to the low-speed damping.
pub const LOW_SPEED_MPS: f64 = 1.0;

/// `INERTIA_Z = 1/12 · MASS · (LENGTH² + WIDTH²)` (kg·m²), in Python's operation order.
#[inline]
pub fn inertia_z_kgm2() -> f64 {
    1.0 / 12.0 * MASS_KG * (CLASS_LENGTH_M.powi(2) + CLASS_WIDTH_M.powi(2))
}

/// The state vector of `BicycleVehicle.state`: x, y, ψ, v, v_lat, r.
pub type BicycleState = [f64; 6];

/// `derivative_func(t, state)` under a constant command (steering δ_f, acceleration).
pub fn derivative(state: &BicycleState, command: LowLevelAction) -> BicycleState {
    let [_, _, heading, speed, lateral_speed, yaw_rate] = *state;
    let inertia_z = inertia_z_kgm2();
    let delta_f = command.steering_rad;
    let theta_vf = (lateral_speed + LENGTH_A_M * yaw_rate).atan2(speed); // (2.27)
    let theta_vr = (lateral_speed - LENGTH_B_M * yaw_rate).atan2(speed); // (2.28)
    let mut f_yf = 2.0 * FRICTION_FRONT_N * (delta_f - theta_vf); // (2.25)
    let mut f_yr = 2.0 * FRICTION_REAR_N * (0.0 - theta_vr); // (2.26), δ_r = 0
    if speed.abs() < LOW_SPEED_MPS {
        f_yf = -MASS_KG * lateral_speed - inertia_z / LENGTH_A_M * yaw_rate;
        f_yr = -MASS_KG * lateral_speed + inertia_z / LENGTH_A_M * yaw_rate;
    }
    let d_lateral_speed = 1.0 / MASS_KG * (f_yf + f_yr) - yaw_rate * speed; // (2.21)
    let d_yaw_rate = 1.0 / inertia_z * (LENGTH_A_M * f_yf - LENGTH_B_M * f_yr); // (2.22)
    let (s, c) = heading.sin_cos();
    [
        fused_mul_add(c, speed, -s * lateral_speed),
        fused_mul_add(s, speed, c * lateral_speed),
        yaw_rate,
        command.acceleration_mps2,
        d_lateral_speed,
        d_yaw_rate,
    ]
}

/// `a + k·b`, elementwise, as numpy's `a + (b * k)`.
#[inline]
fn add_scaled(a: &BicycleState, b: &BicycleState, k: f64) -> BicycleState {
    std::array::from_fn(|i| a[i] + b[i] * k)
}

/// highway-env's `rk4(func, state, dt)`: one fourth-order Runge–Kutta step.
pub fn rk4_step(state: &BicycleState, command: LowLevelAction, dt: f64) -> BicycleState {
    let f1 = derivative(state, command);
    let f2 = derivative(&add_scaled(state, &f1, dt / 2.0), command);
    let f3 = derivative(&add_scaled(state, &f2, dt / 2.0), command);
    let f4 = derivative(&add_scaled(state, &f3, dt), command);
    let k = dt / 6.0;
    std::array::from_fn(|i| state[i] + k * (f1[i] + 2.0 * f2[i] + 2.0 * f3[i] + f4[i]))
}

/// `BicycleVehicle.clip_actions`: the kinematic vehicle's clipping ([`clip_action`]), the
/// steering limited to ±π/2, and the yaw rate limited to ±2π rad/s (written to `v`).
pub fn clip_actions(v: &mut Vehicle) -> LowLevelAction {
    let mut action = clip_action(v);
    action.steering_rad = action
        .steering_rad
        .clamp(-MAX_STEERING_RAD, MAX_STEERING_RAD);
    v.yaw_rate_radps = v
        .yaw_rate_radps
        .clamp(-MAX_ANGULAR_SPEED_RADPS, MAX_ANGULAR_SPEED_RADPS);
    action
}

/// `BicycleVehicle.step(dt)` without the closest-lane update: clip, one RK4 step, the new
/// state written back. The clipped command is stored in `v.action`, as highway-env does.
pub fn step_body(v: &mut Vehicle, dt: f64) {
    let action = clip_actions(v);
    v.action = action;
    // highway-env's BicycleVehicle never reads `impact`: a push is not applied.
    v.impact = None;
    let state = [
        v.position.x,
        v.position.y,
        v.heading,
        v.speed,
        v.lateral_speed_mps,
        v.yaw_rate_radps,
    ];
    let [x, y, heading, speed, lateral_speed, yaw_rate] = rk4_step(&state, action, dt);
    v.position = Vec2::new(x, y);
    v.heading = heading;
    v.speed = speed;
    v.lateral_speed_mps = lateral_speed;
    v.yaw_rate_radps = yaw_rate;
}

/// `BicycleVehicle.step(dt)`: [`step_body`], then `on_state_update` (the closest lane).
pub fn step(v: &mut Vehicle, dt: f64, network: &RoadNetwork) {
    step_body(v, dt);
    update_lane(v, network);
}

/// `predict_trajectory_constant_speed(times)` of a `BicycleVehicle` (the inherited
/// `Vehicle` method, prediction type `"constant_steering"`): a copy holds its steering with
/// zero acceleration and takes RK4 steps of the differences of `times_s`; the pose after each
/// goes to `out`.
pub fn predict_constant_steering(v: &Vehicle, times_s: &[f64], out: &mut [(Vec2, f64)]) {
    predict_constant_steering_with(v, times_s, out, step_body);
}

impl Vehicle {
    /// `BicycleVehicle(road, position, heading, speed)`: the ego of `dynamical: True`, at
    /// rest laterally (v_lat = r = 0). Like a plain `Vehicle` it has no route, no controller
    /// and no `target_speed` (MOBIL reads 0).
    pub fn bicycle(
        id: u32,
        network: &RoadNetwork,
        position: Vec2,
        heading: f64,
        speed: f64,
        params: VehicleParams,
    ) -> Vehicle {
        // A plain `Vehicle` with the dynamical state (which starts at rest laterally).
        let mut v = Vehicle::commanded(id, network, position, heading, speed, params);
        v.kind = VehicleKind::Bicycle;
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::lane::{Lane, LineType};

    fn straight_road() -> RoadNetwork {
        let mut n = RoadNetwork::new();
        let lane = Lane::straight(
            Vec2::new(0.0, 0.0),
            Vec2::new(200.0, 0.0),
            4.0,
            [LineType::None; 2],
        );
        n.add_lane("a", "b", lane);
        n
    }

    fn bicycle_at(speed: f64) -> Vehicle {
        Vehicle::bicycle(
            0,
            &straight_road(),
            Vec2::new(10.0, 0.0),
            0.0,
            speed,
            VehicleParams::HIGHWAY_ENV,
        )
    }

    #[test]
    fn constants_are_highway_envs() {
        assert_eq!(inertia_z_kgm2(), 1.0 / 12.0 * 29.0);
        assert_eq!(LENGTH_A_M, 2.5);
        assert_eq!(FRICTION_FRONT_N, 15.0);
    }

    #[test]
    fn straight_command_integrates_exactly() {
        // No steering, no lateral motion: x advances by v·dt + a·dt²/2, RK4 being exact.
        let mut v = bicycle_at(8.0);
        v.action = LowLevelAction {
            steering_rad: 0.0,
            acceleration_mps2: 2.0,
        };
        step(&mut v, 0.5, &straight_road());
        assert!((v.position.x - (10.0 + 4.0 + 0.25)).abs() < 1e-12);
        assert_eq!(v.position.y, 0.0);
        assert_eq!(v.lateral_speed_mps, 0.0);
        assert_eq!(v.yaw_rate_radps, 0.0);
        assert!((v.speed - 9.0).abs() < 1e-12);
    }

    #[test]
    fn steering_turns_and_slips() {
        let mut v = bicycle_at(8.0);
        v.action = LowLevelAction {
            steering_rad: 0.3,
            acceleration_mps2: 0.0,
        };
        for _ in 0..15 {
            step(&mut v, 1.0 / 15.0, &straight_road());
        }
        assert!(v.heading > 0.0, "a left steer turns towards +ψ");
        assert!(v.yaw_rate_radps > 0.0);
        assert!(v.lateral_speed_mps != 0.0, "the tyres slip");
    }

    #[test]
    fn clipping_bounds_steering_and_yaw_rate() {
        let mut v = bicycle_at(8.0);
        v.action.steering_rad = 3.0;
        v.yaw_rate_radps = -100.0;
        let a = clip_actions(&mut v);
        assert_eq!(a.steering_rad, MAX_STEERING_RAD);
        assert_eq!(v.yaw_rate_radps, -MAX_ANGULAR_SPEED_RADPS);
    }

    #[test]
    fn low_speed_damps_lateral_motion() {
        let mut v = bicycle_at(0.0);
        v.lateral_speed_mps = 0.5;
        v.yaw_rate_radps = 0.2;
        let before = v.lateral_speed_mps.abs() + v.yaw_rate_radps.abs();
        step(&mut v, 1.0 / 15.0, &straight_road());
        assert!(v.lateral_speed_mps.abs() + v.yaw_rate_radps.abs() < before);
    }

    #[test]
    fn impact_is_not_applied() {
        let mut v = bicycle_at(5.0);
        v.impact = Some(Vec2::new(0.0, 3.0));
        step(&mut v, 0.1, &straight_road());
        assert!(!v.crashed);
        assert_eq!(v.position.y, 0.0);
        assert_eq!(v.impact, None);
    }

    #[test]
    fn crashed_bicycle_brakes_to_a_stop() {
        let mut v = bicycle_at(6.0);
        v.crashed = true;
        v.action.acceleration_mps2 = 5.0;
        step(&mut v, 0.1, &straight_road());
        assert!(v.speed < 6.0);
    }
}
