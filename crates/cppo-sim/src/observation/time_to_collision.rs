//! highway-env's TimeToCollision observation (`TimeToCollisionObservation`,
//! `"TimeToCollision"`) and the grid it is cut from (`finite_mdp.compute_ttc_grid`),
//! written into a caller's `&mut [f32]` without allocating once the scratch has grown.
//!
//! The grid, speeds × lanes × time cells, holds for every target speed of the observer
//! (an `MDPVehicle`), every lane of its road and every time step of the horizon whether
//! the observer, driving that speed in that lane, is predicted to meet another vehicle
//! then: 1 for a centre-to-centre meeting, 0.5 for a bumper-to-bumper one. Every other
//! vehicle keeps its speed and lane; distances are measured along the observer's current
//! lane, speeds projected on the observer's heading, and only vehicles whose road is
//! connected to the observer's within 3 roads along its route count.
//!
//! The observation is the 3 × 3 × time block centred on the observer's (speed index,
//! lane id), row-major: rows are speeds (index − 1, index, index + 1), columns lanes
//! (id − 1, id, id + 1), then time. Lanes beyond the road read 1 (highway-env pads the
//! lane axis with ones); speeds beyond the range repeat the slowest or fastest row
//! (highway-env pads the speed axis by repeating its edge rows). Values are 0, 0.5 or 1,
//! so the float64 grid converts to f32 exactly.
//!
//! Time cells: `compute_ttc_grid` has `int(horizon / (1 / policy_frequency))` of them, and
//! so has every observation highway-env returns. Its `observe` without a road uses
//! `int(horizon · policy_frequency)` instead, which is one more for some horizons and
//! frequencies (horizon 10 s at 91, 93 or 99 Hz, 0.7 s or 0.3 s at 10 Hz, …). That road-less
//! shape only exists inside the env's constructor, which defines the observation space
//! before the road exists and then resets and redefines it from a real observation, so
//! the space users see matches the observations. [`TimeToCollisionConfig::shape`] is the
//! observation's shape; [`TimeToCollisionConfig::declared_time_cells`] gives the road-less
//! count.

use crate::math::not_zero;
use crate::road::network::RoadNetwork;
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// Most time cells a [`TimeToCollisionConfig`] may give.
pub const MAX_TTC_TIME_CELLS: usize = 10_000;
/// Speeds and lanes around the observer's that the observation keeps (`obs_speeds`,
/// `obs_lanes`).
pub const TTC_OBSERVED_SPEEDS: usize = 3;
pub const TTC_OBSERVED_LANES: usize = 3;
/// `is_connected_road` depth of `compute_ttc_grid` (roads along the route).
pub const TTC_CONNECTION_DEPTH: u32 = 3;

/// Configuration of the TimeToCollision observation (highway-env's key, with its unit;
/// the default is the class default). The time step is the env's policy period, passed
/// to the functions that need it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeToCollisionConfig {
    /// Prediction horizon (s) (`horizon`). Default 10.
    pub horizon_s: f64,
}

impl Default for TimeToCollisionConfig {
    fn default() -> Self {
        TimeToCollisionConfig { horizon_s: 10.0 }
    }
}

/// A [`TimeToCollisionConfig`] field (or the policy frequency it is used with) out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("time-to-collision observation: {field}: {expected}")]
pub struct TimeToCollisionConfigError {
    pub field: &'static str,
    pub expected: String,
}

/// Python's `int(x)` of a float, truncated toward zero, as a cell count (negative and
/// NaN give 0, huge values saturate; validated configs stay far from both).
#[inline]
fn py_int_cells(x: f64) -> usize {
    x.trunc() as usize
}

impl TimeToCollisionConfig {
    /// Duration of one time cell (s): `1 / policy_frequency`.
    pub fn time_quantization_s(policy_frequency_hz: u32) -> f64 {
        1.0 / f64::from(policy_frequency_hz)
    }

    /// Time cells of the grid and of every observation: `int(horizon / (1 / f))`.
    pub fn time_cells(&self, policy_frequency_hz: u32) -> usize {
        py_int_cells(self.horizon_s / Self::time_quantization_s(policy_frequency_hz))
    }

    /// Time cells of highway-env's road-less observation, `int(horizon · f)`, the space
    /// its constructor declares before its own first reset (see the module docs).
    pub fn declared_time_cells(&self, policy_frequency_hz: u32) -> usize {
        py_int_cells(self.horizon_s * f64::from(policy_frequency_hz))
    }

    /// Shape of the observation: `[3 speeds, 3 lanes, time cells]`.
    pub fn shape(&self, policy_frequency_hz: u32) -> [usize; 3] {
        [
            TTC_OBSERVED_SPEEDS,
            TTC_OBSERVED_LANES,
            self.time_cells(policy_frequency_hz),
        ]
    }

    /// Length of the output buffer.
    pub fn len(&self, policy_frequency_hz: u32) -> usize {
        self.shape(policy_frequency_hz).iter().product()
    }

    /// Checks the horizon and that it gives 1 to [`MAX_TTC_TIME_CELLS`] time cells at
    /// `policy_frequency_hz`.
    pub fn validate(&self, policy_frequency_hz: u32) -> Result<(), TimeToCollisionConfigError> {
        let err = |field, expected: String| Err(TimeToCollisionConfigError { field, expected });
        if !(self.horizon_s.is_finite() && self.horizon_s > 0.0) {
            return err("horizon_s", "a finite horizon > 0 s".to_string());
        }
        if policy_frequency_hz == 0 {
            return err("policy_frequency_hz", "a frequency >= 1 Hz".to_string());
        }
        let cells = self.time_cells(policy_frequency_hz);
        if cells == 0 || cells > MAX_TTC_TIME_CELLS {
            return err(
                "horizon_s",
                format!(
                    "1 to {MAX_TTC_TIME_CELLS} time cells of 1/{policy_frequency_hz} s \
                     (int(horizon / period) is {cells})"
                ),
            );
        }
        Ok(())
    }
}

/// Reusable buffers of [`observe_time_to_collision`] and [`compute_ttc_grid`].
#[derive(Debug, Clone, Default)]
pub struct TimeToCollisionScratch {
    /// The grid, speeds × lanes × time, row-major.
    grid: Vec<f64>,
    /// Per vehicle, `is_connected_road` of its lane once asked (it depends on nothing the
    /// speed and collision-point loops change).
    connected: Vec<Option<bool>>,
}

impl TimeToCollisionScratch {
    /// Buffers for scenes of up to `vehicles` vehicles and grids of up to `grid_cells`
    /// cells (speeds × lanes × time); no allocation below that.
    pub fn with_capacity(vehicles: usize, grid_cells: usize) -> Self {
        TimeToCollisionScratch {
            grid: Vec::with_capacity(grid_cells),
            connected: Vec::with_capacity(vehicles),
        }
    }

    /// The grid of the last [`compute_ttc_grid`] (or observation), speeds × lanes × time.
    pub fn grid(&self) -> &[f64] {
        &self.grid
    }
}

/// `compute_ttc_grid(env, time_quantization, horizon, vehicle=observer)` into
/// `scratch.grid()`; returns its shape `[speeds, lanes, time]`.
///
/// Operation for operation as highway-env: for each target speed, each other vehicle of
/// a different speed and the collision points (0, cost 1), (∓(L_other + L_obs)/2, cost
/// 0.5), `ttc = (s_other − s_obs + m) / not_zero(speed − v_other · (d_other · d_obs))` on
/// the observer's lane; negative times are skipped, and both `int(ttc / Δt)` and
/// `ceil(ttc / Δt)` cells are raised to the cost, in the other vehicle's lane when its
/// road has as many lanes as the observer's, in every lane otherwise.
///
/// highway-env takes the lane count from `env.vehicle`, the first controlled vehicle; here
/// it is the observer's, the same vehicle in single-agent envs. A NaN time (non-finite
/// positions) is skipped, where Python's `int(nan)` raises.
///
/// # Panics
/// If `observer` is out of range, has no target speeds (it must be an `MDPVehicle`;
/// highway-env raises `AttributeError`), or its lane is not in `network`.
pub fn compute_ttc_grid(
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    time_quantization_s: f64,
    horizon_s: f64,
    scratch: &mut TimeToCollisionScratch,
) -> [usize; 3] {
    assert!(observer < vehicles.len(), "observer index out of range");
    let ego = &vehicles[observer];
    assert!(
        !ego.target_speeds.is_empty(),
        "time-to-collision observer without target speeds (not an MDPVehicle)"
    );
    let speeds = ego.target_speeds.len();
    let lanes = network.all_side_lanes(ego.lane_index).count();
    let times = py_int_cells(horizon_s / time_quantization_s);
    let grid = &mut scratch.grid;
    grid.clear();
    grid.resize(speeds * lanes * times, 0.0);
    let connected = &mut scratch.connected;
    connected.clear();
    connected.resize(vehicles.len(), None);

    let ego_lane = network.lane(ego.lane_index);
    let ego_s = ego_lane.local_coordinates(ego.position).0;
    let ego_direction = ego.direction();
    for (speed_index, &ego_speed) in ego.target_speeds.iter().enumerate() {
        for (k, other) in vehicles.iter().enumerate() {
            if k == observer || ego_speed == other.speed {
                continue;
            }
            let margin = other.params.length_m / 2.0 + ego.params.length_m / 2.0;
            for (m, cost) in [(0.0, 1.0), (-margin, 0.5), (margin, 0.5)] {
                // `vehicle.lane_distance_to(other) + m`, on the observer's lane.
                let distance = ego_lane.local_coordinates(other.position).0 - ego_s + m;
                let other_projected_speed = other.speed * other.direction().dot(ego_direction);
                let time_to_collision = distance / not_zero(ego_speed - other_projected_speed);
                if time_to_collision.is_nan() || time_to_collision < 0.0 {
                    continue;
                }
                // Pure, so asked once per vehicle, when a time first needs it.
                let is_connected = *connected[k].get_or_insert_with(|| {
                    network.is_connected_road(
                        ego.lane_index,
                        other.lane_index,
                        &ego.route,
                        false,
                        TTC_CONNECTION_DEPTH,
                    )
                });
                if !is_connected {
                    continue;
                }
                // Same lane count: the other's lane; else every lane (its future lane is
                // uncertain).
                let lane_range = if network.all_side_lanes(other.lane_index).count() == lanes {
                    let id = other.lane_index.id as usize;
                    id..id + 1
                } else {
                    0..lanes
                };
                let t = time_to_collision / time_quantization_s;
                for time in [t.trunc(), t.ceil()] {
                    if time >= 0.0 && time < times as f64 {
                        let time = time as usize;
                        for lane in lane_range.clone() {
                            let cell = &mut grid[(speed_index * lanes + lane) * times + time];
                            // np.maximum; no NaN can reach it (the costs are 0.5 and 1).
                            *cell = cell.max(cost);
                        }
                    }
                }
            }
        }
    }
    [speeds, lanes, times]
}

/// Write the TimeToCollision observation of `vehicles[observer]` into `out` (length
/// [`TimeToCollisionConfig::len`] at `policy_frequency_hz`): the 3 × 3 × time block of
/// [`compute_ttc_grid`] around the observer's speed index and lane id (module docs).
///
/// One deviation, for a shape highway-env cannot keep: with a single target speed its
/// `np.repeat` padding yields only 2 speed rows; here all 3 rows repeat that speed. A
/// `speed_index` past the range (an `MDPVehicle` clips it) reads the fastest row.
///
/// # Panics
/// If `out` has the wrong length, plus the panics of [`compute_ttc_grid`].
pub fn observe_time_to_collision(
    cfg: &TimeToCollisionConfig,
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    policy_frequency_hz: u32,
    scratch: &mut TimeToCollisionScratch,
    out: &mut [f32],
) {
    assert_eq!(
        out.len(),
        cfg.len(policy_frequency_hz),
        "time-to-collision observation buffer length"
    );
    let [speeds, lanes, times] = compute_ttc_grid(
        network,
        vehicles,
        observer,
        TimeToCollisionConfig::time_quantization_s(policy_frequency_hz),
        cfg.horizon_s,
        scratch,
    );
    debug_assert_eq!(times, cfg.time_cells(policy_frequency_hz));
    let ego = &vehicles[observer];
    let grid = &scratch.grid;
    let lane_id = ego.lane_index.id as usize;
    for row in 0..TTC_OBSERVED_SPEEDS {
        // Padded row speeds + speed_index − 1 + row maps back to this clamped grid row.
        let speed = (ego.speed_index + row)
            .saturating_sub(TTC_OBSERVED_SPEEDS / 2)
            .min(speeds - 1);
        for column in 0..TTC_OBSERVED_LANES {
            let lane = (lane_id + column).checked_sub(TTC_OBSERVED_LANES / 2);
            let target = &mut out[(row * TTC_OBSERVED_LANES + column) * times..][..times];
            match lane.filter(|&l| l < lanes) {
                Some(lane) => {
                    let source = &grid[(speed * lanes + lane) * times..][..times];
                    for (o, &g) in target.iter_mut().zip(source) {
                        *o = g as f32;
                    }
                }
                None => target.fill(1.0),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::observation::test_scene::car;
    use crate::vehicle::VehicleParams;
    use proptest::prelude::*;

    /// intersection-v0's ego on the south approach, heading north, route to o1.
    fn ego(net: &RoadNetwork, y: f64, speed: f64) -> Vehicle {
        let mut v = Vehicle::ego(
            0,
            net,
            Vec2::new(2.0, y),
            -std::f64::consts::FRAC_PI_2,
            speed,
            None,
            &[0.0, 4.5, 9.0],
            VehicleParams::HIGHWAY_ENV,
        );
        v.route = net.plan_route(v.lane_index, net.node_id("o1").unwrap(), None);
        v
    }

    fn cell(out: &[f32], times: usize, speed: usize, lane: usize, t: usize) -> f32 {
        out[(speed * 3 + lane) * times + t]
    }

    #[test]
    fn shapes_and_time_cells() {
        let cfg = TimeToCollisionConfig::default();
        assert_eq!(cfg.shape(1), [3, 3, 10]);
        assert_eq!(cfg.shape(2), [3, 3, 20]);
        assert_eq!(cfg.len(2), 180);
        // 10 / (1 / 93) truncates to 929, 10 · 93 is 930.
        assert_eq!(cfg.time_cells(93), 929);
        assert_eq!(cfg.declared_time_cells(93), 930);
        let short = TimeToCollisionConfig { horizon_s: 0.7 };
        assert_eq!(
            (short.time_cells(10), short.declared_time_cells(10)),
            (6, 7)
        );
    }

    #[test]
    fn validation_names_the_field() {
        TimeToCollisionConfig::default().validate(1).unwrap();
        for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let bad = TimeToCollisionConfig { horizon_s: h };
            assert_eq!(bad.validate(1).unwrap_err().field, "horizon_s");
        }
        let tiny = TimeToCollisionConfig { horizon_s: 0.4 };
        assert!(tiny.validate(1).unwrap_err().to_string().contains("is 0"));
        tiny.validate(5).unwrap();
        let long = TimeToCollisionConfig {
            horizon_s: 10_001.0,
        };
        assert_eq!(long.validate(1).unwrap_err().field, "horizon_s");
        assert_eq!(
            TimeToCollisionConfig::default()
                .validate(0)
                .unwrap_err()
                .field,
            "policy_frequency_hz"
        );
        let cfg: TimeToCollisionConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, TimeToCollisionConfig::default());
        assert!(serde_json::from_str::<TimeToCollisionConfig>(r#"{"horizon": 3}"#).is_err());
    }

    #[test]
    fn a_stopped_car_ahead_in_the_lane() {
        let net = RoadNetwork::intersection(1);
        // Ego at s = 50 on o0 → ir0 (y = 50), a stopped car 20 m ahead on the same lane.
        let vehicles = vec![
            ego(&net, 50.0, 4.5),
            car(&net, 1, 2.0, 30.0, -std::f64::consts::FRAC_PI_2, 0.0),
        ];
        assert_eq!(vehicles[0].speed_index, 1);
        assert_eq!(vehicles[1].lane_index, vehicles[0].lane_index);
        let cfg = TimeToCollisionConfig::default();
        let mut scratch = TimeToCollisionScratch::default();
        let mut out = vec![9.0f32; cfg.len(1)];
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 1, &mut scratch, &mut out);
        // Speed 0 (row 0): the car has the same speed, never meets. Speed 4.5 (row 1):
        // centre meeting at 20 / 4.5 = 4.44 s (cells 4, 5), bumpers at 15 / 4.5 = 3.33 s
        // (cells 3, 4) and 25 / 4.5 = 5.56 s (cells 5, 6). Speed 9 (row 2): 2.22 s (2, 3),
        // 1.67 s (1, 2), 2.78 s (2, 3).
        let grid = scratch.grid();
        assert_eq!(grid.len(), 3 * 10);
        let want_rows: [[f32; 10]; 3] = [
            [0.0; 10],
            [0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.0, 0.0],
            [0.0, 0.5, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        for (row, want_row) in want_rows.iter().enumerate() {
            for (t, &want) in want_row.iter().enumerate() {
                assert_eq!(cell(&out, 10, row, 1, t), want, "{row} {t}");
                // One lane per road: the side lanes are padding ones.
                assert_eq!(cell(&out, 10, row, 0, t), 1.0);
                assert_eq!(cell(&out, 10, row, 2, t), 1.0);
            }
        }
        // At the slowest speed index, row 0 repeats the slowest speed.
        let mut slow = vehicles.clone();
        slow[0].speed_index = 0;
        observe_time_to_collision(&cfg, &net, &slow, 0, 1, &mut scratch, &mut out);
        for (t, (&slowest, &next)) in want_rows[0].iter().zip(&want_rows[1]).enumerate() {
            assert_eq!(cell(&out, 10, 0, 1, t), slowest);
            assert_eq!(cell(&out, 10, 1, 1, t), slowest);
            assert_eq!(cell(&out, 10, 2, 1, t), next);
        }
        // At 2 Hz every time is doubled: the centre meeting at speed 9 is at cells 4, 5.
        let mut out2 = vec![0.0f32; cfg.len(2)];
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 2, &mut scratch, &mut out2);
        assert_eq!(cell(&out2, 20, 2, 1, 4), 1.0);
        assert_eq!(cell(&out2, 20, 2, 1, 6), 0.5);
        assert_eq!(cell(&out2, 20, 2, 1, 7), 0.0);
    }

    #[test]
    fn unconnected_and_behind_vehicles() {
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![
            ego(&net, 50.0, 9.0),
            // On the north approach (o2 → ir2), heading south towards the ego: its road
            // leads to neither o0 → ir0 nor the ego's route to o1.
            car(&net, 1, -2.0, -50.0, std::f64::consts::FRAC_PI_2, 9.0),
            // 20 m behind on the ego's lane, faster than every ego speed: it catches up.
            car(&net, 2, 2.0, 70.0, -std::f64::consts::FRAC_PI_2, 20.0),
        ];
        let cfg = TimeToCollisionConfig::default();
        let mut scratch = TimeToCollisionScratch::default();
        let mut out = vec![0.0f32; cfg.len(1)];
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 1, &mut scratch, &mut out);
        let grid = scratch.grid().to_vec();
        // Only the car behind counts. At speed 9: (−20 + m) / (9 − 20) for m = 0, −5, 5 is
        // 1.82 s (cells 1, 2, cost 1), 2.27 s (2, 3, 0.5) and 1.36 s (1, 2, 0.5). At speed 0
        // the centre time is exactly 1 s: int and ceil give the same cell.
        assert_eq!(
            &grid[20..30],
            &[0.0, 1.0, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            &grid[0..10],
            &[0.5, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        // Without the car behind, the grid is empty: the oncoming car is not connected.
        let two = &vehicles[..2];
        observe_time_to_collision(&cfg, &net, two, 0, 1, &mut scratch, &mut out);
        assert!(scratch.grid().iter().all(|&x| x == 0.0));
        assert!(!net.is_connected_road(
            two[0].lane_index,
            two[1].lane_index,
            &two[0].route,
            false,
            3
        ));
    }

    #[test]
    fn other_lane_counts_fill_every_lane() {
        // Two-lane layout: the ego on the 2-lane approach, a stopped car ahead on the
        // (single-lane) right turn it leads to. Different lane counts → every lane.
        let net = RoadNetwork::intersection(2);
        let start = net.lane_index("o0", "ir0", 1).unwrap();
        let lane = net.lane(start);
        let p = lane.position(lane.length_m - 2.0, 0.0);
        let mut e = Vehicle::ego(
            0,
            &net,
            p,
            lane.heading_at(0.0),
            4.5,
            None,
            &[0.0, 4.5, 9.0],
            VehicleParams::HIGHWAY_ENV,
        );
        e.lane_index = start;
        e.route = vec![start.to_route_entry()];
        let turn = net
            .outgoing(start.to)
            .map(|to| crate::road::network::LaneIndex::new(start.to, to, 0))
            .find(|&k| net.lanes_count(k.from, k.to) == 1)
            .expect("a single-lane turn from ir0");
        let tl = net.lane(turn);
        let mut other = car(&net, 1, 0.0, 0.0, tl.heading_at(5.0), 0.0);
        other.position = tl.position(5.0, 0.0);
        other.lane_index = turn;
        let vehicles = vec![e, other];
        let cfg = TimeToCollisionConfig::default();
        let mut scratch = TimeToCollisionScratch::default();
        let mut out = vec![0.0f32; cfg.len(1)];
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 1, &mut scratch, &mut out);
        let [speeds, lanes, times] = [3, 2, 10];
        let grid = scratch.grid();
        assert_eq!(grid.len(), speeds * lanes * times);
        let speed = 1;
        let row = |l: usize| &grid[(speed * lanes + l) * times..][..times];
        assert!(row(0).iter().any(|&x| x > 0.0));
        assert_eq!(row(0), row(1));
        // The ego is in lane 1 of 2: columns are lanes 0, 1 and padding.
        for t in 0..times {
            assert_eq!(cell(&out, times, 1, 0, t) as f64, row(0)[t]);
            assert_eq!(cell(&out, times, 1, 1, t) as f64, row(1)[t]);
            assert_eq!(cell(&out, times, 1, 2, t), 1.0);
        }
    }

    #[test]
    fn no_allocation_once_grown() {
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![
            ego(&net, 50.0, 4.5),
            car(&net, 1, 2.0, 30.0, -std::f64::consts::FRAC_PI_2, 0.0),
        ];
        let cfg = TimeToCollisionConfig::default();
        let mut scratch = TimeToCollisionScratch::with_capacity(2, 3 * 20);
        let (g, c) = (scratch.grid.as_ptr(), scratch.connected.as_ptr());
        let mut out = vec![0.0f32; cfg.len(2)];
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 2, &mut scratch, &mut out);
        observe_time_to_collision(&cfg, &net, &vehicles, 0, 1, &mut scratch, &mut out[..90]);
        assert_eq!((scratch.grid.as_ptr(), scratch.connected.as_ptr()), (g, c));
    }

    proptest! {
        /// Every observed value is 0, 0.5 or 1, and the padding columns are 1.
        #[test]
        fn values_are_costs(
            others in prop::collection::vec(
                (-60.0..60.0f64, -60.0..60.0f64, -4.0..4.0f64, 0.0..12.0f64), 0..10),
            ego_y in 12.0..100.0f64,
            speed_index in 0usize..3,
            frequency in 1u32..4,
        ) {
            let net = RoadNetwork::intersection(1);
            let mut e = ego(&net, ego_y, 4.5);
            e.speed_index = speed_index;
            let mut vehicles = vec![e];
            for (k, &(x, y, h, v)) in others.iter().enumerate() {
                vehicles.push(car(&net, k as u32 + 1, x, y, h, v));
            }
            let cfg = TimeToCollisionConfig::default();
            let mut scratch = TimeToCollisionScratch::default();
            let mut out = vec![0.0f32; cfg.len(frequency)];
            observe_time_to_collision(&cfg, &net, &vehicles, 0, frequency, &mut scratch, &mut out);
            let times = cfg.time_cells(frequency);
            for (i, &x) in out.iter().enumerate() {
                prop_assert!(x == 0.0 || x == 0.5 || x == 1.0, "cell {}: {}", i, x);
                let column = (i / times) % 3;
                if column != 1 {
                    prop_assert_eq!(x, 1.0);
                }
            }
        }
    }
}
