//! Vehicles as plain data, and the functions that move them.
//!
//! One [`Vehicle`] struct covers every vehicle class of the intersection: the IDM/MOBIL
//! traffic (`IDMVehicle`) and the controlled ego (`MDPVehicle`, or a plain `Vehicle` under
//! low-level commands). Which logic drives it is
//! given by [`VehicleKind`]; all the state any of those classes reads is here, so a world
//! step receives everything it touches explicitly.
//!
//! * [`kinematics`]: the kinematic bicycle model (`Vehicle.step`) and the on-road test.
//! * [`collision`]: rotated-rectangle collisions with impact push (`handle_collisions`).
//! * [`controller`]: lane-following steering and speed controllers and meta-actions.
//! * [`behavior`]: IDM longitudinal model and MOBIL lane changes.

pub mod behavior;
pub mod collision;
pub mod controller;
pub mod dynamics;
pub mod kinematics;

use crate::math::Vec2;
use crate::road::network::{LaneIndex, RouteEntry};
use serde::{Deserialize, Serialize};

/// Which highway-env class this vehicle behaves as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum VehicleKind {
    /// `IDMVehicle`: IDM longitudinal control, MOBIL lane changes, yields at the box.
    Idm,
    /// `MDPVehicle`: the controlled ego, driven by discrete meta-actions. Never yields.
    Mdp,
    /// highway-env's plain `Vehicle`: the controlled ego of `ContinuousAction` /
    /// `DiscreteAction` (`dynamical: False`), driven by low-level commands that it holds
    /// between decisions. No route, no controller; never yields.
    Commanded,
    /// highway-env's `BicycleVehicle`: the controlled ego of `ContinuousAction` /
    /// `DiscreteAction` with `dynamical: True`, a dynamical bicycle with tyre slip integrated
    /// by RK4 ([`dynamics`]). Commanded like [`VehicleKind::Commanded`].
    Bicycle,
}

/// Physical and controller parameters of one vehicle (highway-env's class constants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleParams {
    /// Body length (m). Default 5.
    pub length_m: f64,
    /// Body width (m). Default 2.
    pub width_m: f64,
    /// Speed guard (m/s): acceleration is limited so the speed stays ≤ this. Default 40.
    pub max_speed_mps: f64,
    /// Speed guard (m/s) for reversing. Default −40.
    pub min_speed_mps: f64,
    /// Steering limit of the lane-following controller (rad). highway-env: π/3; CPPO ego: π/4.
    pub max_steering_rad: f64,
    /// Bound on |acceleration command| (m/s²). highway-env's ego: unbounded (`f64::INFINITY`);
    /// CPPO ego: 8. IDM vehicles are clipped by [`IdmParams::acc_max_mps2`] instead.
    pub max_accel_mps2: f64,
    /// Speed-control time constant (s), KP_A = 1/τ. Default 0.6.
    pub tau_acc_s: f64,
    /// Heading-control time constant (s), KP_HEADING = 1/τ. Default 0.2.
    pub tau_heading_s: f64,
    /// Lateral-control time constant (s), KP_LATERAL = 1/τ. Default 0.6.
    pub tau_lateral_s: f64,
    /// Look-ahead time of the lane heading (s). Default 0.5·τ_heading = 0.1.
    pub tau_pursuit_s: f64,
}

impl VehicleParams {
    /// highway-env 1.12.1's `ControlledVehicle` constants.
    pub const HIGHWAY_ENV: VehicleParams = VehicleParams {
        length_m: 5.0,
        width_m: 2.0,
        max_speed_mps: 40.0,
        min_speed_mps: -40.0,
        // `np.pi / 3` rounds 1 ULP below the correctly rounded FRAC_PI_3; saturated
        // steering commands then match highway-env bit for bit.
        max_steering_rad: std::f64::consts::PI / 3.0,
        max_accel_mps2: f64::INFINITY,
        tau_acc_s: 0.6,
        tau_heading_s: 0.2,
        tau_lateral_s: 0.6,
        tau_pursuit_s: 0.1,
    };

    /// Diagonal of the body (m), used by the collision pre-check.
    pub fn diagonal_m(&self) -> f64 {
        (self.length_m * self.length_m + self.width_m * self.width_m).sqrt()
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams::HIGHWAY_ENV
    }
}

/// IDM and MOBIL constants of one vehicle (highway-env's `IDMVehicle` class constants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IdmParams {
    /// Hard clip of the IDM acceleration (m/s²). Default 6.
    pub acc_max_mps2: f64,
    /// IDM maximum (comfort) acceleration A (m/s²). Stock 3; intersection 6.
    pub comfort_acc_max_mps2: f64,
    /// IDM comfortable deceleration, negative (m/s²). Stock −5; intersection −3.
    pub comfort_acc_min_mps2: f64,
    /// Jam distance s0 (m), centre to centre. Stock 10; intersection 7.
    pub distance_wanted_m: f64,
    /// Desired time headway T (s). Default 1.5.
    pub time_wanted_s: f64,
    /// Velocity exponent δ (randomized per vehicle in [3.5, 4.5]). Default 4.
    pub delta: f64,
    /// MOBIL politeness factor. Default 0.
    pub politeness: f64,
    /// MOBIL minimum acceleration gain to change lane (m/s²). Default 0.2.
    pub lane_change_min_acc_gain_mps2: f64,
    /// MOBIL maximum braking imposed on the new follower (m/s², positive). Default 2.
    pub lane_change_max_braking_imposed_mps2: f64,
    /// Minimum time between two MOBIL decisions (s). Default 1.
    pub lane_change_delay_s: f64,
}

impl IdmParams {
    /// highway-env's stock `IDMVehicle` class constants.
    pub const STOCK: IdmParams = IdmParams {
        acc_max_mps2: 6.0,
        comfort_acc_max_mps2: 3.0,
        comfort_acc_min_mps2: -5.0,
        distance_wanted_m: 10.0,
        time_wanted_s: 1.5,
        delta: 4.0,
        politeness: 0.0,
        lane_change_min_acc_gain_mps2: 0.2,
        lane_change_max_braking_imposed_mps2: 2.0,
        lane_change_delay_s: 1.0,
    };

    /// The constants `IntersectionEnv` writes on the class at every reset
    /// (DISTANCE_WANTED 7, COMFORT_ACC_MAX 6, COMFORT_ACC_MIN −3).
    pub const INTERSECTION: IdmParams = IdmParams {
        comfort_acc_max_mps2: 6.0,
        comfort_acc_min_mps2: -3.0,
        distance_wanted_m: 7.0,
        ..IdmParams::STOCK
    };
}

impl Default for IdmParams {
    fn default() -> Self {
        IdmParams::INTERSECTION
    }
}

/// Low-level command held by a vehicle between decisions.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LowLevelAction {
    /// Front-wheel steering angle δ (rad).
    pub steering_rad: f64,
    /// Longitudinal acceleration a (m/s²).
    pub acceleration_mps2: f64,
}

/// The full state of one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Stable identifier (spawn order), reported in recordings.
    pub id: u32,
    pub kind: VehicleKind,
    /// Centre of the body (m, world frame).
    pub position: Vec2,
    /// Heading (rad, not wrapped).
    pub heading: f64,
    /// Signed speed along the heading (m/s).
    pub speed: f64,
    /// [`VehicleKind::Bicycle`] only: lateral speed in the body frame (m/s) and yaw rate
    /// (rad/s); 0 for the kinematic classes.
    pub lateral_speed_mps: f64,
    pub yaw_rate_radps: f64,
    /// Last low-level command (overwritten by `act()` before it is used).
    pub action: LowLevelAction,
    pub crashed: bool,
    /// Whether the vehicle was hit (cosmetic in highway-env).
    pub hit: bool,
    /// Pending collision displacement, applied (and `crashed` set) at the next step (m).
    pub impact: Option<Vec2>,
    /// Whether this vehicle takes part in collisions at all.
    pub collidable: bool,
    /// Whether collisions push it (impact) rather than only flag it.
    pub solid: bool,
    /// Whether collisions are checked for it.
    pub check_collisions: bool,
    /// Closest lane (§2.4 of the spec), updated after every step.
    pub lane_index: LaneIndex,
    /// Lane followed by the steering controller.
    pub target_lane_index: LaneIndex,
    /// Speed set-point (m/s).
    pub target_speed: f64,
    /// Remaining route (entries already passed are popped). Empty = no route.
    pub route: Vec<RouteEntry>,
    /// Whether `plan_route_to` ever produced a route (highway-env's `route is None`
    /// distinction: the clean-up removes vehicles whose route is None).
    pub has_route: bool,
    /// Set by the intersection regulation when this vehicle must yield.
    pub is_yielding: bool,
    pub yield_timer: f64,
    /// Target speed (m/s) when the current yield began; the corrected regulation restores it
    /// on release (highway-env sets the lane speed limit instead: quirk
    /// `yield_release_to_speed_limit`).
    pub target_speed_before_yield: f64,
    /// MOBIL clock (s): decisions happen when it exceeds the lane-change delay.
    pub timer_s: f64,
    pub enable_lane_change: bool,
    /// Ego only: the discrete target speeds (m/s) of the meta-actions, and the current index.
    pub target_speeds: Vec<f64>,
    pub speed_index: usize,
    pub params: VehicleParams,
    pub idm: IdmParams,
}

impl Vehicle {
    /// Velocity vector v·(cos ψ, sin ψ) (m/s), without the slip angle, as everywhere in
    /// highway-env except the position update.
    #[inline]
    pub fn velocity(&self) -> Vec2 {
        Vec2::from_heading(self.heading) * self.speed
    }

    /// Unit heading vector.
    #[inline]
    pub fn direction(&self) -> Vec2 {
        Vec2::from_heading(self.heading)
    }

    /// Whether this is a controlled vehicle (an `MDPVehicle`, a commanded `Vehicle` or a
    /// `BicycleVehicle`).
    pub fn is_ego(&self) -> bool {
        self.kind != VehicleKind::Idm
    }
}
