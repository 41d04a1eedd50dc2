//! Lanes: straight segments and circular arcs, with highway-env's lane geometry
//! (`road/lane.py`): position, local coordinates, heading, width and the on-lane,
//! reachability, after-end and distance tests.
//!
//! Lane-local frame: `s` is the longitudinal coordinate (m) along the lane, `r` the
//! lateral one (m), positive on the driver's **right** (the world frame is y-down).

use crate::math::{wrap_to_pi, Vec2};
use serde::{Deserialize, Serialize};

/// Default lane width (m), `AbstractLane.DEFAULT_WIDTH`.
pub const DEFAULT_LANE_WIDTH_M: f64 = 4.0;
/// Vehicle length (m) that the lane tests use as a margin, `AbstractLane.VEHICLE_LENGTH`.
pub const LANE_TEST_VEHICLE_LENGTH_M: f64 = 5.0;
/// Default speed limit of every intersection lane (m/s).
pub const DEFAULT_SPEED_LIMIT_MPS: f64 = 10.0;

/// Visual line type of a lane edge. Purely cosmetic: no dynamics read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LineType {
    #[default]
    None,
    Striped,
    Continuous,
    ContinuousLine,
}

impl LineType {
    /// highway-env's integer code (0 none, 1 striped, 2 continuous, 3 continuous_line).
    pub fn code(self) -> u8 {
        match self {
            LineType::None => 0,
            LineType::Striped => 1,
            LineType::Continuous => 2,
            LineType::ContinuousLine => 3,
        }
    }

    pub fn from_code(code: u8) -> Option<LineType> {
        Some(match code {
            0 => LineType::None,
            1 => LineType::Striped,
            2 => LineType::Continuous,
            3 => LineType::ContinuousLine,
            _ => return None,
        })
    }
}

/// The geometric shape of a lane centre line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum LaneGeometry {
    /// A straight segment from `start` to `end` (m).
    Straight { start: Vec2, end: Vec2 },
    /// A circular arc: centre (m), radius (m), start and end phases (rad, not wrapped),
    /// and whether the arc runs clockwise on screen (increasing phase).
    Circular {
        center: Vec2,
        radius: f64,
        start_phase: f64,
        end_phase: f64,
        clockwise: bool,
    },
}

/// One lane with its cached derived quantities.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    pub geometry: LaneGeometry,
    /// Lane width (m), constant along the lane.
    pub width_m: f64,
    /// Line types of the left (r = −w/2) and right (r = +w/2) edges.
    pub line_types: [LineType; 2],
    /// Right-of-way priority: the vehicle on the lower-priority lane yields.
    pub priority: i32,
    /// Speed limit (m/s); IDM targets are clipped to it.
    pub speed_limit_mps: f64,
    /// A forbidden lane is never reachable (lane changes onto it are refused).
    pub forbidden: bool,
    /// Length of the centre line (m).
    pub length_m: f64,
    // Cached for straight lanes: unit direction, lateral unit vector, heading (rad).
    direction: Vec2,
    direction_lateral: Vec2,
    heading: f64,
    /// +1 for a clockwise arc, −1 otherwise (unused for straight lanes).
    arc_direction: f64,
}

impl Lane {
    /// A straight lane from `start` to `end` (m).
    pub fn straight(start: Vec2, end: Vec2, width_m: f64, line_types: [LineType; 2]) -> Lane {
        let d = end - start;
        let length = d.norm();
        // highway-env divides the difference by the length: (end - start) / length.
        let direction = Vec2::new(d.x / length, d.y / length);
        let heading = direction.y.atan2(direction.x);
        let direction_lateral = Vec2::new(-direction.y, direction.x);
        Lane {
            geometry: LaneGeometry::Straight { start, end },
            width_m,
            line_types,
            priority: 0,
            speed_limit_mps: DEFAULT_SPEED_LIMIT_MPS,
            forbidden: false,
            length_m: length,
            direction,
            direction_lateral,
            heading,
            arc_direction: 1.0,
        }
    }

    /// A circular lane (see [`LaneGeometry::Circular`]).
    pub fn circular(
        center: Vec2,
        radius: f64,
        start_phase: f64,
        end_phase: f64,
        clockwise: bool,
        width_m: f64,
        line_types: [LineType; 2],
    ) -> Lane {
        let dir = if clockwise { 1.0 } else { -1.0 };
        let length = radius * (end_phase - start_phase) * dir;
        Lane {
            geometry: LaneGeometry::Circular {
                center,
                radius,
                start_phase,
                end_phase,
                clockwise,
            },
            width_m,
            line_types,
            priority: 0,
            speed_limit_mps: DEFAULT_SPEED_LIMIT_MPS,
            forbidden: false,
            length_m: length,
            direction: Vec2::ZERO,
            direction_lateral: Vec2::ZERO,
            heading: 0.0,
            arc_direction: dir,
        }
    }

    /// Builder-style setters for the regulation metadata.
    pub fn with_priority(mut self, priority: i32) -> Lane {
        self.priority = priority;
        self
    }

    pub fn with_speed_limit(mut self, speed_limit_mps: f64) -> Lane {
        self.speed_limit_mps = speed_limit_mps;
        self
    }

    pub fn with_forbidden(mut self, forbidden: bool) -> Lane {
        self.forbidden = forbidden;
        self
    }

    pub fn is_circular(&self) -> bool {
        matches!(self.geometry, LaneGeometry::Circular { .. })
    }

    /// World position of the lane-local point (s, r).
    #[inline]
    pub fn position(&self, s: f64, r: f64) -> Vec2 {
        match self.geometry {
            LaneGeometry::Straight { start, .. } => {
                start + self.direction * s + self.direction_lateral * r
            }
            LaneGeometry::Circular {
                center,
                radius,
                start_phase,
                ..
            } => {
                let dir = self.arc_direction;
                let phi = dir * s / radius + start_phase;
                center + (radius - r * dir) * Vec2::new(phi.cos(), phi.sin())
            }
        }
    }

    /// Lane-local coordinates (s, r) of a world point; s is not bounded to [0, L].
    #[inline]
    pub fn local_coordinates(&self, p: Vec2) -> (f64, f64) {
        match self.geometry {
            LaneGeometry::Straight { start, .. } => {
                let delta = p - start;
                (delta.dot(self.direction), delta.dot(self.direction_lateral))
            }
            LaneGeometry::Circular {
                center,
                radius,
                start_phase,
                ..
            } => {
                let dir = self.arc_direction;
                let delta = p - center;
                let phi = delta.y.atan2(delta.x);
                let phi = start_phase + wrap_to_pi(phi - start_phase);
                let rho = delta.norm();
                let s = dir * (phi - start_phase) * radius;
                let r = dir * (radius - rho);
                (s, r)
            }
        }
    }

    /// Heading (rad, not wrapped) of the centre line at s.
    #[inline]
    pub fn heading_at(&self, s: f64) -> f64 {
        match self.geometry {
            LaneGeometry::Straight { .. } => self.heading,
            LaneGeometry::Circular {
                radius,
                start_phase,
                ..
            } => {
                let dir = self.arc_direction;
                let phi = dir * s / radius + start_phase;
                phi + std::f64::consts::FRAC_PI_2 * dir
            }
        }
    }

    /// Lane width (m) at s (constant).
    #[inline]
    pub fn width_at(&self, _s: f64) -> f64 {
        self.width_m
    }

    /// `on_lane` with precomputed local coordinates.
    #[inline]
    pub fn on_lane_local(&self, s: f64, r: f64, margin_m: f64) -> bool {
        r.abs() <= self.width_at(s) / 2.0 + margin_m
            && -LANE_TEST_VEHICLE_LENGTH_M <= s
            && s < self.length_m + LANE_TEST_VEHICLE_LENGTH_M
    }

    /// Whether a point lies on the lane: |r| ≤ w/2 + margin and −5 ≤ s < L + 5.
    #[inline]
    pub fn on_lane(&self, p: Vec2, margin_m: f64) -> bool {
        let (s, r) = self.local_coordinates(p);
        self.on_lane_local(s, r, margin_m)
    }

    /// Whether a vehicle at `p` may change onto this lane: not forbidden, |r| ≤ 2w and
    /// 0 ≤ s < L + 5.
    #[inline]
    pub fn is_reachable_from(&self, p: Vec2) -> bool {
        if self.forbidden {
            return false;
        }
        let (s, r) = self.local_coordinates(p);
        r.abs() <= 2.0 * self.width_at(s)
            && 0.0 <= s
            && s < self.length_m + LANE_TEST_VEHICLE_LENGTH_M
    }

    /// Whether `p` is past the end of the lane minus half a vehicle: s > L − 2.5.
    #[inline]
    pub fn after_end(&self, p: Vec2) -> bool {
        let (s, _) = self.local_coordinates(p);
        s > self.length_m - LANE_TEST_VEHICLE_LENGTH_M / 2.0
    }

    /// L1-like distance: |r| + max(s − L, 0) + max(−s, 0).
    #[inline]
    pub fn distance(&self, p: Vec2) -> f64 {
        let (s, r) = self.local_coordinates(p);
        r.abs() + (s - self.length_m).max(0.0) + (0.0 - s).max(0.0)
    }

    /// [`Lane::distance`] plus `heading_weight` × |wrap(h − heading_at(s))| (rad added to m);
    /// without a heading it is the plain distance.
    #[inline]
    pub fn distance_with_heading(&self, p: Vec2, heading: Option<f64>, heading_weight: f64) -> f64 {
        let Some(h) = heading else {
            return self.distance(p);
        };
        let (s, r) = self.local_coordinates(p);
        let angle = self.local_angle(h, s).abs();
        r.abs() + (s - self.length_m).max(0.0) + (0.0 - s).max(0.0) + heading_weight * angle
    }

    /// A lower bound of [`Lane::distance_with_heading`] for every heading, without
    /// trigonometry: for a straight lane the partial sum |r| + max(s − L, 0) + max(−s, 0)
    /// (which is [`Lane::distance`] itself), for an arc |r| alone. It is computed with the
    /// very operations of the full distance, whose remaining terms are ≥ 0 and whose
    /// rounding is monotone, so `distance_lower_bound(p) <= distance_with_heading(p, h, w)`
    /// holds bit for bit (w ≥ 0). Lets the closest-lane search skip far lanes exactly.
    #[inline]
    pub fn distance_lower_bound(&self, p: Vec2) -> f64 {
        match self.geometry {
            LaneGeometry::Straight { .. } => self.distance(p),
            LaneGeometry::Circular { center, radius, .. } => {
                // `local_coordinates`' r, without the phase.
                let delta = p - center;
                (self.arc_direction * (radius - delta.norm())).abs()
            }
        }
    }

    /// Heading of `h` relative to the lane at s, wrapped to [−π, π).
    #[inline]
    pub fn local_angle(&self, h: f64, s: f64) -> f64 {
        wrap_to_pi(h - self.heading_at(s))
    }

    /// Unit direction of a straight lane (zero for arcs).
    pub fn straight_direction(&self) -> Vec2 {
        self.direction
    }

    /// Unit lateral direction (the driver's right) of a straight lane (zero for arcs).
    pub fn straight_direction_lateral(&self) -> Vec2 {
        self.direction_lateral
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn straight_lane_round_trips_local_coordinates() {
        let lane = Lane::straight(
            Vec2::new(2.0, 111.0),
            Vec2::new(2.0, 11.0),
            4.0,
            [LineType::Striped, LineType::Continuous],
        );
        assert_eq!(lane.length_m, 100.0);
        let p = lane.position(30.0, 1.5);
        let (s, r) = lane.local_coordinates(p);
        assert!((s - 30.0).abs() < 1e-12 && (r - 1.5).abs() < 1e-12);
        assert!((lane.heading_at(0.0) + PI / 2.0).abs() < 1e-12);
        // Lateral r > 0 is the driver's right: heading north (−y), right is +x.
        assert!(p.x > 2.0);
    }

    #[test]
    fn circular_lane_matches_spec_length_and_heading() {
        let lane = Lane::circular(
            Vec2::new(11.0, 11.0),
            9.0,
            PI,
            1.5 * PI,
            true,
            4.0,
            [LineType::None, LineType::Continuous],
        );
        assert!((lane.length_m - 9.0 * PI / 2.0).abs() < 1e-12);
        assert!((lane.heading_at(0.0) - 1.5 * PI).abs() < 1e-12);
        let p = lane.position(5.0, -0.5);
        let (s, r) = lane.local_coordinates(p);
        assert!((s - 5.0).abs() < 1e-9 && (r + 0.5).abs() < 1e-9);
    }

    #[test]
    fn lane_tests_use_vehicle_length_margins() {
        let lane = Lane::straight(
            Vec2::new(0.0, 0.0),
            Vec2::new(100.0, 0.0),
            4.0,
            [LineType::None; 2],
        );
        assert!(lane.on_lane(Vec2::new(-5.0, 0.0), 0.0));
        assert!(!lane.on_lane(Vec2::new(105.0, 0.0), 0.0));
        assert!(lane.after_end(Vec2::new(97.6, 0.0)));
        assert!(!lane.after_end(Vec2::new(97.5, 0.0)));
        assert!(lane.is_reachable_from(Vec2::new(10.0, 8.0)));
        assert!(!lane.is_reachable_from(Vec2::new(-0.1, 0.0)));
        assert_eq!(lane.distance(Vec2::new(110.0, -3.0)), 13.0);
    }
}
