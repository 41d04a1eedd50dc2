//! highway-env's Lidar observation (`LidarObservation`, `"LidarObservation"`), written into
//! a caller's `&mut [f32]` without allocating.
//!
//! Layout: `cells` rows × 2 columns (distance, relative speed), row-major. Row i is the
//! sector of directions centred on angle i·2π/cells (world frame, y down, so angles turn
//! clockwise on screen), around the observer's position. A row holds the distance (m) to
//! the nearest solid obstacle the ray of that sector hits and that obstacle's velocity
//! relative to the observer projected on the ray (m/s). A sector nothing reaches holds
//! `maximum_range_m` in **both** columns (numpy's `np.ones((cells, 2)) · range`), not a zero
//! speed. With `normalize` both columns are divided by `maximum_range_m`.
//!
//! numpy's dtypes are reproduced: the grid is float32 (`np.ones(…, float32) · range`), so
//! every stored value is rounded to f32 when it is written, the test `distance <= grid` compares
//! the f64 distance with the stored f32 value, and the normalisation is an f32 division by
//! the range rounded to f32. The intersection has no road objects, so only vehicles are
//! obstacles.

use crate::math::Vec2;
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Most cells a [`LidarConfig`] may ask for.
pub const MAX_LIDAR_CELLS: usize = 4096;

/// Configuration of the Lidar observation (highway-env's keys, with units; the defaults
/// are the class defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidarConfig {
    /// Angular sectors (rows) around the observer (`cells`). Default 16.
    pub cells: usize,
    /// Range of the rays (m) (`maximum_range`), also the value of an empty sector.
    /// Default 60.
    pub maximum_range_m: f64,
    /// Divide distances and speeds by `maximum_range_m`. Default true.
    pub normalize: bool,
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig {
            cells: 16,
            maximum_range_m: 60.0,
            normalize: true,
        }
    }
}

/// A [`LidarConfig`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("lidar observation: {field}: {expected}")]
pub struct LidarConfigError {
    pub field: &'static str,
    pub expected: String,
}

impl LidarConfig {
    /// Shape of the observation: `[cells, 2]`.
    pub fn shape(&self) -> [usize; 2] {
        [self.cells, 2]
    }

    /// Length of the output buffer.
    pub fn len(&self) -> usize {
        self.cells * 2
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Angular width of one sector (rad): `2π / cells`.
    pub fn sector_rad(&self) -> f64 {
        2.0 * PI / self.cells as f64
    }

    pub fn validate(&self) -> Result<(), LidarConfigError> {
        let err = |field, expected: &str| {
            Err(LidarConfigError {
                field,
                expected: expected.to_string(),
            })
        };
        if self.cells == 0 || self.cells > MAX_LIDAR_CELLS {
            return err("cells", &format!("1 to {MAX_LIDAR_CELLS} sectors"));
        }
        // The range is stored in the f32 grid, so it must stay finite there too.
        let r = self.maximum_range_m;
        if !(r.is_finite() && r > 0.0 && (r as f32).is_finite()) {
            return err("maximum_range_m", "a finite range > 0 m (finite as f32)");
        }
        Ok(())
    }
}

/// `utils.rect_corners(center, length, width, angle)`: the corners (−l/2, −w/2),
/// (−l/2, w/2), (l/2, w/2), (l/2, −w/2) rotated by `angle` and moved to `center`. numpy's
/// `rotation @ corners.T` rounds each product on its own (no fused multiply-add), checked
/// against highway-env.
pub fn rect_corners(center: Vec2, length_m: f64, width_m: f64, angle_rad: f64) -> [Vec2; 4] {
    let (hl, hw) = (length_m / 2.0, width_m / 2.0);
    let (c, s) = (angle_rad.cos(), angle_rad.sin());
    [(-hl, -hw), (-hl, hw), (hl, hw), (hl, -hw)]
        .map(|(x, y)| Vec2::new(c * x - s * y + center.x, s * x + c * y + center.y))
}

/// `utils.interval_distance`: negative when [min_a, max_a] and [min_b, max_b] overlap.
#[inline]
fn interval_distance(min_a: f64, max_a: f64, min_b: f64, max_b: f64) -> f64 {
    if min_a < min_b {
        min_b - max_a
    } else {
        min_a - max_b
    }
}

/// Python's `max(a, b)`: `a` unless `b > a`.
#[inline]
fn py_max(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// `utils.distance_to_rect([r, q], rect)`: the distance from `r` to where the segment
/// r→q enters the rectangle `rect` = [A, B, C, D] (slab test on the edges AB and AD), or
/// infinity when it misses. Divisions by a zero projection give ±∞ or NaN as in numpy
/// (`errstate(divide="ignore", invalid="ignore")`), and NaN comparisons fail the same way.
pub fn distance_to_rect(r: Vec2, q: Vec2, rect: &[Vec2; 4]) -> f64 {
    let [a, b, _, d] = *rect;
    let (u, v) = (b - a, d - a);
    let (nu, nv) = (u.norm(), v.norm());
    let (u, v) = (Vec2::new(u.x / nu, u.y / nu), Vec2::new(v.x / nv, v.y / nv));
    let rq = q - r;
    let rqu = rq.dot(u);
    let rqv = rq.dot(v);
    let mut interval_1 = [(a - r).dot(u) / rqu, (b - r).dot(u) / rqu];
    let mut interval_2 = [(a - r).dot(v) / rqv, (d - r).dot(v) / rqv];
    // `interval if rqu >= 0 else reversed(interval)`: NaN reverses too.
    if rqu.is_nan() || rqu < 0.0 {
        interval_1.swap(0, 1);
    }
    if rqv.is_nan() || rqv < 0.0 {
        interval_2.swap(0, 1);
    }
    if interval_distance(interval_1[0], interval_1[1], interval_2[0], interval_2[1]) <= 0.0
        && interval_distance(0.0, 1.0, interval_1[0], interval_1[1]) <= 0.0
        && interval_distance(0.0, 1.0, interval_2[0], interval_2[1]) <= 0.0
    {
        py_max(interval_1[0], interval_2[0]) * rq.norm()
    } else {
        f64::INFINITY
    }
}

/// `position_to_angle`: bearing of `position` from `origin`, shifted by half a sector so
/// that sector i is centred on angle i·sector.
#[inline]
fn position_to_angle(position: Vec2, origin: Vec2, sector: f64) -> f64 {
    (position.y - origin.y).atan2(position.x - origin.x) + sector / 2.0
}

/// `angle_to_index`: `int(floor(angle / sector)) % cells`, Python's non-negative modulo.
#[inline]
fn angle_to_index(angle: f64, sector: f64, cells: usize) -> usize {
    ((angle / sector).floor() as i64).rem_euclid(cells as i64) as usize
}

/// `index_to_direction`: unit vector of angle index·sector.
#[inline]
fn index_to_direction(index: usize, sector: f64) -> Vec2 {
    Vec2::from_heading(index as f64 * sector)
}

/// Store (distance, relative speed along `direction`) in row `index` when the distance
/// is not beyond what the row holds (f64 against the stored f32, as numpy compares).
#[inline]
fn offer(
    out: &mut [f32],
    index: usize,
    distance: f64,
    direction: Vec2,
    obstacle: &Vehicle,
    origin_velocity: Vec2,
) {
    if distance <= f64::from(out[2 * index]) {
        let velocity = (obstacle.velocity() - origin_velocity).dot(direction);
        out[2 * index] = distance as f32;
        out[2 * index + 1] = velocity as f32;
    }
}

/// Write the Lidar observation of `vehicles[observer]` into `out` (length
/// [`LidarConfig::len`]), `LidarObservation.observe` operation for operation.
///
/// Per solid obstacle within range, in list order: the sector of its centre gets the
/// centre distance minus half the obstacle's width, then every sector between the
/// bearings of its corners gets the exact ray–rectangle distance. Corner bearings that
/// straddle ±π swap ends; when the first and last sector are the same (or the ends are
/// reversed) highway-env walks the whole circle from `start`, visiting `start` twice, and
/// so does this.
///
/// Consequences kept from highway-env: the centre sector keeps the centre estimate when
/// its ray misses the body (a car seen corner-on), and an observer that overlaps another
/// body gets negative distances (the slab test measures back to where the ray's line
/// enters the body, behind the origin).
///
/// # Panics
/// If `out` has the wrong length, `observer` is out of range or `cfg.cells` is 0
/// (programming errors; [`LidarConfig::validate`] rejects 0).
pub fn observe_lidar(cfg: &LidarConfig, vehicles: &[Vehicle], observer: usize, out: &mut [f32]) {
    assert_eq!(out.len(), cfg.len(), "lidar observation buffer length");
    assert!(observer < vehicles.len(), "observer index out of range");
    assert!(cfg.cells > 0, "lidar observation with 0 cells");
    let cells = cfg.cells;
    let sector = cfg.sector_rad();
    let range = cfg.maximum_range_m;
    let range_f32 = range as f32;
    out.fill(range_f32);
    let ego = &vehicles[observer];
    let origin = ego.position;
    let origin_velocity = ego.velocity();
    for (k, obstacle) in vehicles.iter().enumerate() {
        if k == observer || !obstacle.solid {
            continue;
        }
        let center_distance = (obstacle.position - origin).norm();
        if center_distance > range {
            continue;
        }
        let center_index = angle_to_index(
            position_to_angle(obstacle.position, origin, sector),
            sector,
            cells,
        );
        let distance = center_distance - obstacle.params.width_m / 2.0;
        let direction = index_to_direction(center_index, sector);
        offer(
            out,
            center_index,
            distance,
            direction,
            obstacle,
            origin_velocity,
        );

        let corners = rect_corners(
            obstacle.position,
            obstacle.params.length_m,
            obstacle.params.width_m,
            obstacle.heading,
        );
        let angles = corners.map(|c| position_to_angle(c, origin, sector));
        // Python's min / max: the first extreme wins.
        let (mut min_angle, mut max_angle) = (angles[0], angles[0]);
        for &a in &angles[1..] {
            if a < min_angle {
                min_angle = a;
            }
            if a > max_angle {
                max_angle = a;
            }
        }
        if min_angle < -PI / 2.0 && PI / 2.0 < max_angle {
            (min_angle, max_angle) = (max_angle, min_angle + 2.0 * PI);
        }
        let start = angle_to_index(min_angle, sector, cells);
        let end = angle_to_index(max_angle, sector, cells);
        let mut trace = |index: usize| {
            let direction = index_to_direction(index, sector);
            let q = origin + range * direction;
            let distance = distance_to_rect(origin, q, &corners);
            offer(out, index, distance, direction, obstacle, origin_velocity);
        };
        if start < end {
            (start..=end).for_each(&mut trace);
        } else {
            (start..cells).chain(0..=end).for_each(&mut trace);
        }
    }
    if cfg.normalize {
        for x in out.iter_mut() {
            *x /= range_f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::test_scene::{car, ego};
    use crate::road::network::RoadNetwork;
    use proptest::prelude::*;

    #[test]
    fn rect_corners_in_highway_env_order() {
        let c = rect_corners(Vec2::new(10.0, 20.0), 5.0, 2.0, 0.0);
        assert_eq!(
            c,
            [
                Vec2::new(7.5, 19.0),
                Vec2::new(7.5, 21.0),
                Vec2::new(12.5, 21.0),
                Vec2::new(12.5, 19.0),
            ]
        );
    }

    #[test]
    fn ray_hits_the_near_face_and_misses_beside() {
        let rect = rect_corners(Vec2::new(10.0, 0.0), 5.0, 2.0, 0.0);
        let r = Vec2::ZERO;
        assert_eq!(distance_to_rect(r, Vec2::new(60.0, 0.0), &rect), 7.5);
        assert_eq!(
            distance_to_rect(r, Vec2::new(0.0, 60.0), &rect),
            f64::INFINITY
        );
        // Too short to reach the rectangle.
        assert_eq!(
            distance_to_rect(r, Vec2::new(5.0, 0.0), &rect),
            f64::INFINITY
        );
        // Pointing away.
        assert_eq!(
            distance_to_rect(r, Vec2::new(-60.0, 0.0), &rect),
            f64::INFINITY
        );
    }

    #[test]
    fn one_car_ahead_fills_its_sectors() {
        let net = RoadNetwork::intersection(1);
        // Ego heading east at 5 m/s; a car 20 m east, heading west at 3 m/s.
        let vehicles = vec![
            ego(&net, 0.0, 0.0, 0.0, 5.0),
            car(&net, 1, 20.0, 0.0, PI, 3.0),
        ];
        let cfg = LidarConfig {
            normalize: false,
            ..LidarConfig::default()
        };
        let mut out = vec![0.0f32; cfg.len()];
        observe_lidar(&cfg, &vehicles, 0, &mut out);
        // Sector 0 (east): the rear face at 17.5 m, closing at 8 m/s.
        assert_eq!(out[0], 17.5);
        assert_eq!(out[1], -8.0);
        for i in 1..16 {
            assert_eq!(out[2 * i], 60.0, "sector {i} is empty");
            // numpy's init fills both columns with the range.
            assert_eq!(out[2 * i + 1], 60.0, "sector {i} keeps the init value");
        }
        let cfg = LidarConfig::default();
        observe_lidar(&cfg, &vehicles, 0, &mut out);
        assert_eq!(out[0], 17.5f32 / 60.0f32);
        assert_eq!(out[3], 1.0);
    }

    /// Expected values printed by highway-env 1.12.1's `LidarObservation` on the same scenes.
    #[test]
    fn centre_estimate_stays_when_no_ray_hits() {
        // cells = 4: a car at bearing 37°, in sector 0, that neither the 0° nor the 90° ray
        // hits. Sector 0 keeps the centre estimate 20 − 1 m, the others keep the init value
        // in both columns.
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![
            ego(&net, 0.0, 0.0, 0.0, 0.0),
            car(&net, 1, 16.0, 12.0, 0.0, 0.0),
        ];
        let cfg = LidarConfig {
            cells: 4,
            normalize: false,
            ..LidarConfig::default()
        };
        let mut out = vec![0.0f32; cfg.len()];
        observe_lidar(&cfg, &vehicles, 0, &mut out);
        assert_eq!(out, [19.0, 0.0, 60.0, 60.0, 60.0, 60.0, 60.0, 60.0]);
    }

    #[test]
    fn an_observer_inside_a_body_sees_negative_distances() {
        // The slab test measures back to where the ray line enters the body, behind the
        // origin, and highway-env keeps that negative distance. The corner bearings straddle
        // ±π, so only sectors 7..=9 are traced, and sector 0 gets the centre estimate.
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![
            ego(&net, 0.0, 0.0, 0.0, 0.0),
            car(&net, 1, 0.5, 0.0, 0.0, 0.0),
        ];
        let cfg = LidarConfig {
            normalize: false,
            ..LidarConfig::default()
        };
        let mut out = vec![0.0f32; cfg.len()];
        observe_lidar(&cfg, &vehicles, 0, &mut out);
        let mut want = [60.0f32; 32];
        for (i, d) in [(0, -0.5), (7, -2.613126), (8, -3.0), (9, -2.613126)] {
            want[2 * i] = d;
            want[2 * i + 1] = 0.0;
        }
        assert_eq!(out, want);
    }

    #[test]
    fn validation_names_the_field() {
        LidarConfig::default().validate().unwrap();
        let bad = LidarConfig {
            cells: 0,
            ..LidarConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "cells");
        let bad = LidarConfig {
            cells: MAX_LIDAR_CELLS + 1,
            ..LidarConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "cells");
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e39] {
            let bad = LidarConfig {
                maximum_range_m: r,
                ..LidarConfig::default()
            };
            assert_eq!(bad.validate().unwrap_err().field, "maximum_range_m");
        }
        let cfg: LidarConfig = serde_json::from_str(r#"{"cells": 32}"#).unwrap();
        assert_eq!(cfg.shape(), [32, 2]);
        assert_eq!(cfg.maximum_range_m, 60.0);
        assert!(serde_json::from_str::<LidarConfig>(r#"{"range": 3}"#).is_err());
    }

    proptest! {
        /// Outside every other body, distances lie in [0, range] and relative speeds are
        /// bounded by the two speeds; with normalisation, distances lie in [0, 1].
        #[test]
        fn distances_within_range(
            others in prop::collection::vec(
                (-70.0..70.0f64, -70.0..70.0f64, -4.0..4.0f64, 0.0..10.0f64), 0..12),
            ego_heading in -4.0..4.0f64,
            ego_speed in 0.0..10.0f64,
            cells in 1usize..64,
            range in 5.0..80.0f64,
            normalize in any::<bool>(),
        ) {
            let net = RoadNetwork::intersection(1);
            let mut vehicles = vec![ego(&net, 0.0, 0.0, ego_heading, ego_speed)];
            for (k, &(x, y, h, v)) in others.iter().enumerate() {
                // Keep the observer outside the other bodies (half-diagonal < 2.7 m).
                if x.hypot(y) > 6.0 {
                    vehicles.push(car(&net, k as u32, x, y, h, v));
                }
            }
            let cfg = LidarConfig { cells, maximum_range_m: range, normalize };
            prop_assert!(cfg.validate().is_ok());
            let mut out = vec![0.0f32; cfg.len()];
            observe_lidar(&cfg, &vehicles, 0, &mut out);
            let scale = if normalize { 1.0 } else { range as f32 };
            for i in 0..cells {
                let (d, s) = (out[2 * i], out[2 * i + 1]);
                prop_assert!(d >= 0.0 && d <= scale, "sector {}: distance {}", i, d);
                if d < scale {
                    prop_assert!(f64::from(s.abs()) <= 20.0 * f64::from(scale) / range + 1e-4);
                } else {
                    prop_assert!(s == d || s.abs() <= 20.0, "sector {}: speed {}", i, s);
                }
            }
        }
    }
}
