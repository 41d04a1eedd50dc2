//! The four-way intersection builder: highway-env's `IntersectionEnv._make_road`,
//! generalised to N lanes per direction (two-lane spec §3). N = 1 is the stock
//! intersection-v0 network, double for double.
//!
//! Corner c (0 south, 1 west, 2 north, 3 east) is corner 0 rotated by θ = 90°·c. The
//! rotation reproduces numpy's arithmetic exactly: `cos`/`sin` of `radians(90·c)` (so
//! cos 90° = 6.1e-17, not 0), and row i of `R @ x` as `fma(R[i,0], x0, R[i,1]·x1)`, which
//! is how numpy's matmul evaluates a 2×2 by 2 product on the machine that recorded the
//! goldens.

use crate::math::Vec2;
use crate::road::lane::{Lane, LineType, DEFAULT_LANE_WIDTH_M, DEFAULT_SPEED_LIMIT_MPS};
use crate::road::network::{RoadNetwork, MAX_LANES_PER_ROAD};
use serde::{Deserialize, Serialize};

/// Dimensions of the intersection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntersectionGeometry {
    /// Lanes per direction on the approach, straight and exit roads. Default 1 (stock
    /// intersection-v0); the CPPO layout uses 2. Turn roads always have one lane.
    pub lanes_per_direction: usize,
    /// Lane width (m). Default 4 (`AbstractLane.DEFAULT_WIDTH`).
    pub lane_width_m: f64,
    /// Radius of the right-turn arc (m). Default 9 (= default width + 5; it does not follow
    /// a changed width by itself).
    pub right_turn_radius_m: f64,
    /// Length of the approach and exit roads (m). Default 100.
    pub access_length_m: f64,
    /// Speed limit of every lane (m/s). Default 10.
    pub speed_limit_mps: f64,
}

impl Default for IntersectionGeometry {
    fn default() -> Self {
        IntersectionGeometry {
            lanes_per_direction: 1,
            lane_width_m: DEFAULT_LANE_WIDTH_M,
            right_turn_radius_m: DEFAULT_LANE_WIDTH_M + 5.0,
            access_length_m: 100.0,
            speed_limit_mps: DEFAULT_SPEED_LIMIT_MPS,
        }
    }
}

/// An [`IntersectionGeometry`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("intersection geometry: {field} = {value}: {expected}")]
pub struct GeometryError {
    pub field: &'static str,
    pub value: String,
    pub expected: &'static str,
}

impl IntersectionGeometry {
    /// The CPPO two-lanes-per-direction layout with the stock dimensions.
    pub fn two_lane() -> Self {
        IntersectionGeometry {
            lanes_per_direction: 2,
            ..Default::default()
        }
    }

    pub fn validate(&self) -> Result<(), GeometryError> {
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(GeometryError {
                    field,
                    value: value.to_string(),
                    expected: "expected a finite number > 0",
                })
            }
        };
        if !(1..=MAX_LANES_PER_ROAD).contains(&self.lanes_per_direction) {
            return Err(GeometryError {
                field: "lanes_per_direction",
                value: self.lanes_per_direction.to_string(),
                expected: "expected 1 to 256",
            });
        }
        positive("lane_width_m", self.lane_width_m)?;
        positive("right_turn_radius_m", self.right_turn_radius_m)?;
        positive("access_length_m", self.access_length_m)?;
        positive("speed_limit_mps", self.speed_limit_mps)?;
        if self.right_turn_radius_m <= self.lane_width_m / 2.0 {
            return Err(GeometryError {
                field: "right_turn_radius_m",
                value: self.right_turn_radius_m.to_string(),
                expected: "expected more than half the lane width (the arc's inner edge)",
            });
        }
        Ok(())
    }

    /// Validates, then builds.
    pub fn build(&self) -> Result<RoadNetwork, GeometryError> {
        self.validate()?;
        Ok(build_intersection(self))
    }
}

/// numpy's `rotation @ v` with `rotation = [[cos θ, −sin θ], [sin θ, cos θ]]`.
#[derive(Debug, Clone, Copy)]
struct Rotation {
    cos: f64,
    sin: f64,
}

impl Rotation {
    fn quarter_turns(c: usize) -> Self {
        let angle = (90.0 * c as f64).to_radians();
        Rotation {
            cos: angle.cos(),
            sin: angle.sin(),
        }
    }

    fn apply(self, x: f64, y: f64) -> Vec2 {
        Vec2::new(
            self.cos.mul_add(x, -self.sin * y),
            self.sin.mul_add(x, self.cos * y),
        )
    }
}

/// Builds the intersection road network, lanes in highway-env's insertion order: for
/// each corner c, inbound lanes, right turn, left turn, straight lanes, then the exit
/// lanes of corner (c − 1) mod 4. Call [`IntersectionGeometry::validate`] first (or use
/// [`IntersectionGeometry::build`]): invalid dimensions give a degenerate network.
pub fn build_intersection(geometry: &IntersectionGeometry) -> RoadNetwork {
    use LineType::{Continuous as C, None as N, Striped as S};
    let n = geometry.lanes_per_direction;
    let w = geometry.lane_width_m;
    let right_radius = geometry.right_turn_radius_m;
    let left_radius = right_radius + n as f64 * w;
    // Distance from the centre to the stop line; for N = 1: right radius + w/2.
    let outer = right_radius + (n as f64 - 0.5) * w;
    let access = geometry.access_length_m;
    let limit = geometry.speed_limit_mps;
    let offset = |k: usize| w / 2.0 + k as f64 * w;
    let last = n - 1;

    let mut net = RoadNetwork::new();
    for corner in 0..4usize {
        let angle = (90.0 * corner as f64).to_radians();
        let priority = if corner % 2 == 1 { 3 } else { 1 };
        let rot = Rotation::quarter_turns(corner);
        let (o, ir) = (format!("o{corner}"), format!("ir{corner}"));
        let right_exit = (corner + 3) % 4;
        let il = |c: usize| format!("il{c}");
        let lane = |l: Lane, p: i32| l.with_priority(p).with_speed_limit(limit);

        for k in 0..n {
            let start = rot.apply(offset(k), access + outer);
            let end = rot.apply(offset(k), outer);
            let lines = [S, if k == last { C } else { N }];
            net.add_lane(
                &o,
                &ir,
                lane(Lane::straight(start, end, w, lines), priority),
            );
        }
        let right = Lane::circular(
            rot.apply(outer, outer),
            right_radius,
            angle + 180f64.to_radians(),
            angle + 270f64.to_radians(),
            true,
            w,
            [N, C],
        );
        net.add_lane(&ir, &il(right_exit), lane(right, priority));
        let left = Lane::circular(
            rot.apply(-left_radius + w / 2.0, left_radius - w / 2.0),
            left_radius,
            angle + 0f64.to_radians(),
            angle + (-90f64).to_radians(),
            false,
            w,
            [N, N],
        );
        net.add_lane(&ir, &il((corner + 1) % 4), lane(left, priority - 1));
        for k in 0..n {
            let start = rot.apply(offset(k), outer);
            let end = rot.apply(offset(k), -outer);
            let straight = Lane::straight(start, end, w, [S, N]);
            net.add_lane(&ir, &il((corner + 2) % 4), lane(straight, priority));
        }
        for k in 0..n {
            // highway-env builds the flipped points and then goes end -> start.
            let far = rot.apply(access + outer, offset(k));
            let near = rot.apply(outer, offset(k));
            let lines = [if k == 0 { N } else { S }, if k == last { C } else { N }];
            let exit = Lane::straight(near, far, w, lines);
            net.add_lane(
                &il(right_exit),
                &format!("o{right_exit}"),
                lane(exit, priority),
            );
        }
    }
    net
}

impl RoadNetwork {
    /// The intersection with the stock dimensions and `lanes_per_direction` lanes.
    ///
    /// # Panics
    /// When `lanes_per_direction` is 0 or above 256; use [`IntersectionGeometry::build`]
    /// for unchecked input.
    pub fn intersection(lanes_per_direction: usize) -> RoadNetwork {
        let geometry = IntersectionGeometry {
            lanes_per_direction,
            ..Default::default()
        };
        match geometry.build() {
            Ok(net) => net,
            Err(e) => panic!("{e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn stock_layout_has_twenty_lanes_in_spec_order() {
        let net = RoadNetwork::intersection(1);
        assert_eq!(net.lane_count_total(), 20);
        let names: Vec<String> = net
            .lanes()
            .map(|(k, _)| format!("{}>{}", net.node_name(k.from), net.node_name(k.to)))
            .collect();
        assert_eq!(
            names[..5],
            ["o0>ir0", "ir0>il3", "ir0>il1", "ir0>il2", "il3>o3"]
        );
        assert_eq!(names[19], "il2>o2");
        let left = net.lane(net.lane_index("ir0", "il1", 0).unwrap());
        assert_eq!(left.priority, 0);
        assert!((left.length_m - 13.0 * PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn two_lane_layout_has_thirty_two_lanes() {
        let net = RoadNetwork::intersection(2);
        assert_eq!(net.lane_count_total(), 32);
        let ir0 = net.node_id("ir0").unwrap();
        let il2 = net.node_id("il2").unwrap();
        assert_eq!(net.lanes_count(ir0, il2), 2);
        let straight = net.lane(net.lane_index("ir0", "il2", 1).unwrap());
        assert_eq!(straight.length_m, 30.0);
    }

    #[test]
    fn rotation_carries_numpy_residues() {
        let v = Rotation::quarter_turns(2).apply(2.0, 11.0);
        assert_eq!(v, Vec2::new(-2.0000000000000013, -11.0));
    }

    #[test]
    fn validate_names_the_bad_field() {
        let bad = IntersectionGeometry {
            lane_width_m: -1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "lane_width_m");
        let bad = IntersectionGeometry {
            lanes_per_direction: 0,
            ..Default::default()
        };
        assert_eq!(bad.build().unwrap_err().field, "lanes_per_direction");
        let bad = IntersectionGeometry {
            speed_limit_mps: f64::NAN,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "speed_limit_mps");
        assert!(IntersectionGeometry::two_lane().validate().is_ok());
    }
}
