//! Right of way at the unsignalized box (highway-env's `RegulatedRoad`).
//!
//! Every `regulation period` road steps (int((1/dt)/frequency) = 7 at 15 Hz and 2 Hz), the
//! road releases the vehicles that were yielding, predicts every vehicle along its route at
//! constant speed for 11 instants (0.25 s … 2.75 s), and for every pair i < j in list order
//! whose predicted boxes (1.5 L × 0.9 W) overlap at the same instant makes the one with
//! the lower lane priority (or, on a tie, the one behind) yield: target speed 0. The ego
//! (an MDP vehicle) never yields. [`enforce_first_come_first_served`] keeps this rule for
//! the pairs with the ego only and reserves the box among the other vehicles instead
//! ([`crate::road::conflict_zone`]).

use crate::math::Vec2;
use crate::quirks::Quirks;
use crate::road::conflict_zone::{ConflictZone, YieldingRule};
use crate::road::network::{LaneIndex, RoadNetwork};
use crate::vehicle::collision::{rotated_rectangles_intersect, RotatedRect};
use crate::vehicle::controller::predict_along_route;
use crate::vehicle::kinematics::predict_constant_steering;
use crate::vehicle::{Vehicle, VehicleKind};
use serde::{Deserialize, Serialize};

/// Largest number of prediction instants a [`RegulationParams`] may ask for.
pub const MAX_PREDICTION_SAMPLES: usize = 64;

/// Parameters of the regulation (highway-env's `RegulatedRoad` class constants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegulationParams {
    /// How often the rules are enforced (Hz). Default 2 (`REGULATION_FREQUENCY`).
    pub frequency_hz: f64,
    /// How long a vehicle yields (s), counted in enforcement ticks ×frequency. Default 0:
    /// released at the next tick (`YIELD_DURATION`).
    pub yield_duration_s: f64,
    /// Prediction horizon (s), exclusive. Default 3.
    pub horizon_s: f64,
    /// Prediction time step (s); instants are step, 2·step, … < horizon. Default 0.25.
    pub prediction_step_s: f64,
    /// Box of the conflict test: length = this × vehicle length. Default 1.5.
    pub conflict_length_factor: f64,
    /// Box of the conflict test: width = this × vehicle width. Default 0.9.
    pub conflict_width_factor: f64,
    /// How surrounding vehicles give way to each other. Default highway-env's rule; the
    /// first-come-first-served reservation of the box is [`enforce_first_come_first_served`].
    pub yielding: YieldingRule,
}

impl Default for RegulationParams {
    fn default() -> Self {
        RegulationParams {
            frequency_hz: 2.0,
            yield_duration_s: 0.0,
            horizon_s: 3.0,
            prediction_step_s: 0.25,
            conflict_length_factor: 1.5,
            conflict_width_factor: 0.9,
            yielding: YieldingRule::HighwayEnv,
        }
    }
}

/// A [`RegulationParams`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("regulation parameters: {field} = {value}: {expected}")]
pub struct RegulationParamsError {
    pub field: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

impl RegulationParams {
    pub fn validate(&self) -> Result<(), RegulationParamsError> {
        let err = |field, value, expected| {
            Err(RegulationParamsError {
                field,
                value,
                expected,
            })
        };
        if !(self.frequency_hz.is_finite() && self.frequency_hz > 0.0) {
            return err("frequency_hz", self.frequency_hz, "a positive number of Hz");
        }
        if !(self.yield_duration_s.is_finite() && self.yield_duration_s >= 0.0) {
            return err(
                "yield_duration_s",
                self.yield_duration_s,
                "a finite number of seconds >= 0",
            );
        }
        if !(self.prediction_step_s.is_finite() && self.prediction_step_s > 0.0) {
            return err(
                "prediction_step_s",
                self.prediction_step_s,
                "a positive number of seconds",
            );
        }
        if !(self.horizon_s.is_finite() && self.horizon_s >= 0.0) {
            return err(
                "horizon_s",
                self.horizon_s,
                "a finite number of seconds >= 0",
            );
        }
        if self.sample_count() > MAX_PREDICTION_SAMPLES {
            return err(
                "horizon_s",
                self.horizon_s,
                "at most 64 prediction steps in the horizon",
            );
        }
        for (field, value) in [
            ("conflict_length_factor", self.conflict_length_factor),
            ("conflict_width_factor", self.conflict_width_factor),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return err(field, value, "a positive factor");
            }
        }
        Ok(())
    }

    /// Number of prediction instants (`np.arange(step, horizon, step)`: 11 by default).
    pub fn sample_count(&self) -> usize {
        let n = ((self.horizon_s - self.prediction_step_s) / self.prediction_step_s).ceil();
        if n.is_finite() && n > 0.0 {
            (n as usize).min(MAX_PREDICTION_SAMPLES + 1)
        } else {
            0
        }
    }

    /// Prediction instant k (s): step + k·step, as numpy's `arange` computes it.
    #[inline]
    pub fn sample_time(&self, k: usize) -> f64 {
        self.prediction_step_s + k as f64 * self.prediction_step_s
    }

    /// Road steps between enforcements: int(1 / dt / frequency) (7 at 15 Hz, 2 Hz), ≥ 1.
    pub fn period_steps(&self, dt_s: f64) -> u64 {
        let p = 1.0 / dt_s / self.frequency_hz;
        if p.is_finite() && p >= 1.0 {
            p as u64
        } else {
            1
        }
    }
}

/// Reusable buffers of the regulation (prediction instants, predicted poses).
#[derive(Debug, Clone, Default)]
pub struct RegulationScratch {
    /// The prediction instants (s).
    times: Vec<f64>,
    /// `times.len()` poses per vehicle, vehicle-major.
    poses: Vec<(Vec2, f64)>,
}

impl RegulationScratch {
    /// Room for the predictions of `vehicles` vehicles under `params`, so that the
    /// regulation does not allocate with up to that many vehicles.
    pub fn reserve(&mut self, vehicles: usize, params: &RegulationParams) {
        let n = params.sample_count();
        self.times.reserve(n.saturating_sub(self.times.len()));
        self.poses
            .reserve(vehicles.saturating_mul(n).saturating_sub(self.poses.len()));
    }

    /// Fill `times` with the instants of `params` (no allocation once grown).
    fn prepare_times(&mut self, params: &RegulationParams) {
        let n = params.sample_count();
        self.times.clear();
        self.times.extend((0..n).map(|k| params.sample_time(k)));
    }
}

/// The lane whose priority counts for `v`: its closest lane (quirk) or the lane it follows.
#[inline]
fn priority_lane(v: &Vehicle, quirks: &Quirks) -> LaneIndex {
    if quirks.priority_from_closest_lane {
        v.lane_index
    } else {
        v.target_lane_index
    }
}

/// `respect_priorities(v1, v2)`: the vehicle that must yield — the one on the lower-priority
/// lane, or on a tie the one behind (`v1` if v1's forward distance to v2 exceeds v2's to v1).
/// Returns `true` when `v1` yields, `false` when `v2` does.
pub fn first_must_yield(
    v1: &Vehicle,
    v2: &Vehicle,
    network: &RoadNetwork,
    quirks: &Quirks,
) -> bool {
    let p1 = network.lane(priority_lane(v1, quirks)).priority;
    let p2 = network.lane(priority_lane(v2, quirks)).priority;
    if p1 != p2 {
        return p1 < p2;
    }
    let front_1 = v1.direction().dot(v2.position - v1.position);
    let front_2 = v2.direction().dot(v1.position - v2.position);
    front_1 > front_2
}

/// Conflict test on precomputed poses of two vehicles (`is_conflict_possible`): some instant
/// at which the centres are within v1's length and the enlarged boxes overlap.
pub fn poses_conflict(
    v1: &Vehicle,
    poses_1: &[(Vec2, f64)],
    v2: &Vehicle,
    poses_2: &[(Vec2, f64)],
    params: &RegulationParams,
    quirks: &Quirks,
) -> bool {
    let (lf, wf) = (params.conflict_length_factor, params.conflict_width_factor);
    for (&(p1, h1), &(p2, h2)) in poses_1.iter().zip(poses_2) {
        if (p2 - p1).norm() > v1.params.length_m {
            continue;
        }
        let r1 = RotatedRect {
            center: p1,
            length_m: lf * v1.params.length_m,
            width_m: wf * v1.params.width_m,
            angle_rad: h1,
        };
        let r2 = RotatedRect {
            center: p2,
            length_m: lf * v2.params.length_m,
            width_m: wf * v2.params.width_m,
            angle_rad: h2,
        };
        if rotated_rectangles_intersect(&r1, &r2, quirks.regulation_rectangle_plus_angle) {
            return true;
        }
    }
    false
}

/// `v.predict_trajectory_constant_speed(times)`: along the route for highway-env's
/// `ControlledVehicle`s (IDM traffic, `MDPVehicle`), by the kinematic model under constant
/// steering for a plain commanded `Vehicle`, by RK4 steps under constant steering for a
/// `BicycleVehicle`.
fn predict(
    v: &Vehicle,
    network: &RoadNetwork,
    times_s: &[f64],
    out: &mut [(Vec2, f64)],
    quirks: &Quirks,
) {
    if v.kind == VehicleKind::Commanded {
        predict_constant_steering(v, times_s, out);
    } else if v.kind == VehicleKind::Bicycle {
        crate::vehicle::dynamics::predict_constant_steering(v, times_s, out);
    } else {
        predict_along_route(v, network, times_s, out, quirks.route_prediction_jump);
    }
}

/// `is_conflict_possible(v1, v2)` computed from scratch (allocates two small buffers; the
/// world step uses [`enforce_road_rules`], which predicts every vehicle once).
pub fn is_conflict_possible(
    v1: &Vehicle,
    v2: &Vehicle,
    network: &RoadNetwork,
    params: &RegulationParams,
    quirks: &Quirks,
) -> bool {
    let n = params.sample_count();
    let times: Vec<f64> = (0..n).map(|k| params.sample_time(k)).collect();
    let mut a = vec![(Vec2::ZERO, 0.0); n];
    let mut b = vec![(Vec2::ZERO, 0.0); n];
    predict(v1, network, &times, &mut a, quirks);
    predict(v2, network, &times, &mut b, quirks);
    poses_conflict(v1, &a, v2, &b, params, quirks)
}

/// Release the yielding vehicles whose yield time is over: target speed back to the lane
/// speed limit (quirk `yield_release_to_speed_limit`) or to the speed they wanted before.
fn release_yielding(
    vehicles: &mut [Vehicle],
    network: &RoadNetwork,
    params: &RegulationParams,
    quirks: &Quirks,
) {
    let release_ticks = params.yield_duration_s * params.frequency_hz;
    for v in vehicles.iter_mut().filter(|v| v.is_yielding) {
        if v.yield_timer >= release_ticks {
            v.target_speed = if quirks.yield_release_to_speed_limit {
                network.lane(v.lane_index).speed_limit_mps
            } else {
                v.target_speed_before_yield
            };
            v.is_yielding = false;
        } else {
            v.yield_timer += 1.0;
        }
    }
}

/// Make `v` yield (IDM vehicles only; a controlled ego is never stopped).
fn make_yield(v: &mut Vehicle) {
    if v.kind != VehicleKind::Idm {
        return;
    }
    if !v.is_yielding {
        v.target_speed_before_yield = v.target_speed;
    }
    v.target_speed = 0.0;
    v.is_yielding = true;
    v.yield_timer = 0.0;
}

/// `RegulatedRoad.enforce_road_rules()`: release, then resolve every predicted conflict in
/// pair order. Allocation-free once `scratch` has grown to the vehicle count.
pub fn enforce_road_rules(
    vehicles: &mut [Vehicle],
    network: &RoadNetwork,
    params: &RegulationParams,
    quirks: &Quirks,
    scratch: &mut RegulationScratch,
) {
    release_yielding(vehicles, network, params, quirks);
    resolve_conflicts(vehicles, network, params, quirks, scratch, |_, _| true);
}

/// The regulation with first-come-first-served reservation of the box among surrounding
/// vehicles ([`crate::road::conflict_zone`]): release, highway-env's rule for the pairs
/// with a controlled vehicle (the ego) only, then the reservation. `tick` is the road
/// step, `period_s` the time to the next enforcement.
#[allow(clippy::too_many_arguments)]
pub fn enforce_first_come_first_served(
    vehicles: &mut [Vehicle],
    network: &RoadNetwork,
    params: &RegulationParams,
    quirks: &Quirks,
    scratch: &mut RegulationScratch,
    zone: &mut ConflictZone,
    tick: u64,
    period_s: f64,
) {
    release_yielding(vehicles, network, params, quirks);
    resolve_conflicts(vehicles, network, params, quirks, scratch, |a, b| {
        a.kind != VehicleKind::Idm || b.kind != VehicleKind::Idm
    });
    zone.enforce(vehicles, network, tick, period_s, make_yield);
}

/// Make one vehicle of every predicted conflict between the pairs `(i, j)`, i < j, that
/// `pairs` selects yield (highway-env's pair order and `respect_priorities`).
fn resolve_conflicts(
    vehicles: &mut [Vehicle],
    network: &RoadNetwork,
    params: &RegulationParams,
    quirks: &Quirks,
    scratch: &mut RegulationScratch,
    pairs: impl Fn(&Vehicle, &Vehicle) -> bool,
) {
    scratch.prepare_times(params);
    let n = scratch.times.len();
    if n == 0 || vehicles.len() < 2 {
        return;
    }
    // Predictions depend on position, speed, lane and route only, none of which the
    // yielding decisions change, so each vehicle is predicted once.
    scratch.poses.resize(vehicles.len() * n, (Vec2::ZERO, 0.0));
    for (k, v) in vehicles.iter().enumerate() {
        let out = &mut scratch.poses[k * n..(k + 1) * n];
        predict(v, network, &scratch.times, out, quirks);
    }
    let poses = &scratch.poses;
    for i in 0..vehicles.len() - 1 {
        for j in i + 1..vehicles.len() {
            let (vi, vj) = (&vehicles[i], &vehicles[j]);
            if !pairs(vi, vj) {
                continue;
            }
            let conflict = poses_conflict(
                vi,
                &poses[i * n..(i + 1) * n],
                vj,
                &poses[j * n..(j + 1) * n],
                params,
                quirks,
            );
            if conflict {
                let yielder = if first_must_yield(vi, vj, network, quirks) {
                    i
                } else {
                    j
                };
                make_yield(&mut vehicles[yielder]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::controller::plan_route_to;
    use crate::vehicle::IdmParams;

    #[test]
    fn stock_constants() {
        let p = RegulationParams::default();
        p.validate().unwrap();
        assert_eq!(p.sample_count(), 11);
        assert_eq!(p.sample_time(0), 0.25);
        assert_eq!(p.sample_time(10), 2.75);
        assert_eq!(p.period_steps(1.0 / 15.0), 7);
        assert_eq!(p.period_steps(1.0 / 10.0), 5);
        let bad = RegulationParams {
            prediction_step_s: 0.0,
            ..p
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("prediction_step_s"));
        let bad = RegulationParams {
            horizon_s: 100.0,
            ..p
        };
        assert!(bad.validate().is_err());
    }

    /// A vertical (priority 1) and a horizontal (priority 3) vehicle about to cross.
    #[test]
    fn the_lower_priority_yields_and_is_released_next_tick() {
        let net = RoadNetwork::intersection(1);
        let make = |id, from: &str, to: &str, s: f64, dest: &str| {
            let lane = net.lane(net.lane_index(from, to, 0).unwrap());
            let mut v = Vehicle::idm(
                id,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                8.0,
                None,
                IdmParams::INTERSECTION,
            );
            plan_route_to(&mut v, &net, net.node_id(dest).unwrap(), None);
            v
        };
        for quirks in [Quirks::highway_env_1_12(), Quirks::default()] {
            let mut vehicles = vec![
                make(0, "o0", "ir0", 92.0, "o2"),
                make(1, "o1", "ir1", 92.0, "o3"),
            ];
            let params = RegulationParams::default();
            assert!(is_conflict_possible(
                &vehicles[0],
                &vehicles[1],
                &net,
                &params,
                &quirks
            ));
            assert!(first_must_yield(&vehicles[0], &vehicles[1], &net, &quirks));
            let mut scratch = RegulationScratch::default();
            enforce_road_rules(&mut vehicles, &net, &params, &quirks, &mut scratch);
            assert!(vehicles[0].is_yielding && vehicles[0].target_speed == 0.0);
            assert!(!vehicles[1].is_yielding);
            // Far apart: released at the next tick.
            vehicles[1].position = Vec2::new(-200.0, 2.0);
            enforce_road_rules(&mut vehicles, &net, &params, &quirks, &mut scratch);
            assert!(!vehicles[0].is_yielding);
            let want = if quirks.yield_release_to_speed_limit {
                10.0
            } else {
                8.0
            };
            assert_eq!(vehicles[0].target_speed, want);
        }
    }

    #[test]
    fn equal_priorities_make_the_one_behind_yield() {
        let net = RoadNetwork::intersection(1);
        let lane = net.lane(net.lane_index("o1", "ir1", 0).unwrap());
        let at = |s: f64| {
            Vehicle::idm(
                0,
                &net,
                lane.position(s, 0.0),
                lane.heading_at(s),
                8.0,
                None,
                IdmParams::INTERSECTION,
            )
        };
        let (behind, ahead) = (at(50.0), at(53.0));
        assert!(first_must_yield(&behind, &ahead, &net, &Quirks::default()));
        assert!(!first_must_yield(&ahead, &behind, &net, &Quirks::default()));
    }
}
