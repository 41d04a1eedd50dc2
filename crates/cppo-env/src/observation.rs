//! The state matrix the policy sees, and its exact description.
//!
//! Layout of one observation (`f32`, row-major, flattened), with K = `vehicles_count` and
//! F = 6 (+1 with `presence`):
//!
//! ```text
//! obs[0 .. K·F]          state matrix S_t, K rows × F columns
//!   row 0                the ego, absolute coordinates
//!   rows 1 .. K          surrounding vehicles within `perception_distance_m`, nearest first
//!                        (Euclidean centre distance to the ego; ties keep the world's vehicle
//!                        order), then all-zero padding rows
//!   columns              [presence]? x, y, vx, vy, sin h, cos h
//!                        x, y ÷ position_range_m; vx, vy ÷ velocity_range_mps (vx = v cos h,
//!                        vy = v sin h, world frame with y down); with `relative`, rows ≥ 1
//!                        hold x − x_ego, y − y_ego, vx − vx_ego, vy − vy_ego before scaling;
//!                        with `clip`, every scaled value is clipped to [−1, 1] (sin, cos are
//!                        not scaled); presence is 1 for a real row, 0 for padding
//! obs[K·F ..]            with `goal_features`: one-hot goal exit [west, north, east], then
//!                        one-hot goal lane id [0 .. lanes_per_direction)
//! obs[last]              with `time_feature`: the fraction of the episode's time left,
//!                        1 at the start, 0 at the time-out
//! ```
//!
//! [`ObservationSpec`] is the same description as data; it is written as JSON beside every
//! saved policy so that an outside program can rebuild an observation from a vehicle list.

use crate::config::{Exit, ObservationConfig};
use cppo_sim::math::Vec2;
use serde::{Deserialize, Serialize};

/// Columns of one row of the state matrix, without the optional presence column.
pub const KINEMATIC_FEATURES: [&str; 6] = ["x", "y", "vx", "vy", "sin_h", "cos_h"];

/// What the observation of one vehicle is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservedVehicle {
    /// Centre (m, world frame).
    pub position: Vec2,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Signed speed along the heading (m/s).
    pub speed_mps: f64,
}

/// The goal the ego must reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Goal {
    pub exit: Exit,
    pub lane: u8,
}

/// Machine-readable description of the observation layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationSpec {
    /// Total length of the flat observation.
    pub dim: usize,
    /// [rows, columns] of the state matrix.
    pub matrix_shape: [usize; 2],
    /// Column names of the matrix.
    pub columns: Vec<String>,
    /// Names of the features after the matrix.
    pub extra_features: Vec<String>,
    pub row_order: String,
    pub relative: bool,
    pub clip: bool,
    pub position_range_m: f64,
    pub velocity_range_mps: f64,
    pub perception_distance_m: f64,
    pub frame: String,
    pub padding: String,
}

/// Builds observations for one configuration; holds a scratch buffer so that building one
/// does not allocate.
#[derive(Debug, Clone)]
pub struct ObservationBuilder {
    cfg: ObservationConfig,
    lanes_per_direction: usize,
    columns: usize,
    order: Vec<(f64, usize)>,
}

impl ObservationBuilder {
    pub fn new(cfg: &ObservationConfig, lanes_per_direction: usize) -> Self {
        ObservationBuilder {
            cfg: cfg.clone(),
            lanes_per_direction,
            columns: KINEMATIC_FEATURES.len() + cfg.presence as usize,
            order: Vec::with_capacity(64),
        }
    }

    /// Length of the flat observation.
    pub fn dim(&self) -> usize {
        self.cfg.vehicles_count * self.columns + self.goal_dim()
    }

    fn goal_dim(&self) -> usize {
        let goal = if self.cfg.goal_features {
            Exit::ALL.len() + self.lanes_per_direction
        } else {
            0
        };
        goal + self.cfg.time_feature as usize
    }

    pub fn spec(&self) -> ObservationSpec {
        let mut columns: Vec<String> = Vec::new();
        if self.cfg.presence {
            columns.push("presence".into());
        }
        columns.extend(KINEMATIC_FEATURES.iter().map(|s| s.to_string()));
        let mut extra = Vec::new();
        if self.cfg.goal_features {
            extra.extend(["goal_exit_west", "goal_exit_north", "goal_exit_east"].map(String::from));
            extra.extend((0..self.lanes_per_direction).map(|k| format!("goal_lane_{k}")));
        }
        if self.cfg.time_feature {
            extra.push("time_left_fraction".into());
        }
        ObservationSpec {
            dim: self.dim(),
            matrix_shape: [self.cfg.vehicles_count, self.columns],
            columns,
            extra_features: extra,
            row_order: "row 0 the ego; then other vehicles within perception_distance_m sorted by \
                        Euclidean centre distance to the ego (stable), at most rows-1"
                .into(),
            relative: self.cfg.relative,
            clip: self.cfg.clip,
            position_range_m: self.cfg.position_range_m,
            velocity_range_mps: self.cfg.velocity_range_mps,
            perception_distance_m: self.cfg.perception_distance_m,
            frame: "highway-env screen frame: x right, y down; heading atan2(dy, dx); vx = v cos h, \
                    vy = v sin h; x, y scaled by 1/position_range_m, vx, vy by 1/velocity_range_mps, \
                    relative to the ego for rows >= 1 when relative"
                .into(),
            padding: "all-zero rows".into(),
        }
    }

    /// Write the observation of `ego` among `others` into `out` (`out.len() == dim()`);
    /// `time_left_fraction` (1 at the start of the episode, 0 at its time-out) is used with
    /// `time_feature` only.
    pub fn build(
        &mut self,
        ego: ObservedVehicle,
        others: &[ObservedVehicle],
        goal: Goal,
        time_left_fraction: f64,
        out: &mut [f32],
    ) {
        debug_assert_eq!(out.len(), self.dim());
        out.fill(0.0);
        let c = &self.cfg;
        self.order.clear();
        for (k, v) in others.iter().enumerate() {
            let d = (v.position - ego.position).norm();
            if d < c.perception_distance_m {
                self.order.push((d, k));
            }
        }
        // A stable sort: equal distances keep the world's vehicle order.
        self.order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let columns = self.columns;
        let rows = c.vehicles_count;
        Self::write_row(c, &mut out[0..columns], ego, Vec2::ZERO, Vec2::ZERO);
        let (origin, v_origin) = if c.relative {
            (
                ego.position,
                Vec2::from_heading(ego.heading_rad) * ego.speed_mps,
            )
        } else {
            (Vec2::ZERO, Vec2::ZERO)
        };
        for (row, &(_, k)) in self.order.iter().take(rows.saturating_sub(1)).enumerate() {
            let start = (row + 1) * columns;
            Self::write_row(
                c,
                &mut out[start..start + columns],
                others[k],
                origin,
                v_origin,
            );
        }
        if c.goal_features {
            let base = rows * columns;
            out[base + goal.exit.ordinal()] = 1.0;
            let lane = (goal.lane as usize).min(self.lanes_per_direction - 1);
            out[base + Exit::ALL.len() + lane] = 1.0;
        }
        if c.time_feature {
            out[out.len() - 1] = time_left_fraction.clamp(0.0, 1.0) as f32;
        }
    }

    fn write_row(
        c: &ObservationConfig,
        out: &mut [f32],
        v: ObservedVehicle,
        origin: Vec2,
        v_origin: Vec2,
    ) {
        let scale = |x: f64, range: f64| {
            let y = x / range;
            if c.clip {
                y.clamp(-1.0, 1.0)
            } else {
                y
            }
        };
        let vel = Vec2::from_heading(v.heading_rad) * v.speed_mps - v_origin;
        let p = v.position - origin;
        let mut k = 0;
        if c.presence {
            out[0] = 1.0;
            k = 1;
        }
        out[k] = scale(p.x, c.position_range_m) as f32;
        out[k + 1] = scale(p.y, c.position_range_m) as f32;
        out[k + 2] = scale(vel.x, c.velocity_range_mps) as f32;
        out[k + 3] = scale(vel.y, c.velocity_range_mps) as f32;
        out[k + 4] = v.heading_rad.sin() as f32;
        out[k + 5] = v.heading_rad.cos() as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn veh(x: f64, y: f64, h: f64, v: f64) -> ObservedVehicle {
        ObservedVehicle {
            position: Vec2::new(x, y),
            heading_rad: h,
            speed_mps: v,
        }
    }

    #[test]
    fn rows_are_sorted_nearest_first_and_padded() {
        let cfg = ObservationConfig {
            vehicles_count: 4,
            position_range_m: 100.0,
            time_feature: false,
            ..ObservationConfig::default()
        };
        let mut b = ObservationBuilder::new(&cfg, 2);
        let mut out = vec![9.0; b.dim()];
        assert_eq!(b.dim(), 4 * 7 + 5);
        let ego = veh(2.0, 50.0, -std::f64::consts::FRAC_PI_2, 8.0);
        let others = [veh(2.0, 10.0, 0.0, 5.0), veh(6.0, 45.0, 0.0, 0.0)];
        b.build(
            ego,
            &others,
            Goal {
                exit: Exit::North,
                lane: 1,
            },
            0.25,
            &mut out,
        );
        // Ego row: presence, x, y absolute.
        assert_eq!(&out[0..3], &[1.0, 0.02, 0.5]);
        // Nearest other (dx = 4, dy = -5) comes first, relative.
        assert_eq!(out[7], 1.0);
        assert!((out[8] - 0.04).abs() < 1e-7 && (out[9] + 0.05).abs() < 1e-7);
        // Second other: dy = -40.
        assert!((out[16] + 0.4).abs() < 1e-7);
        // Padding row 3 is all zero.
        assert!(out[21..28].iter().all(|&v| v == 0.0));
        // Goal: north one-hot, lane 1.
        assert_eq!(&out[28..33], &[0.0, 1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn far_vehicles_are_not_observed_and_values_are_clipped() {
        let cfg = ObservationConfig {
            vehicles_count: 3,
            presence: false,
            goal_features: false,
            relative: false,
            position_range_m: 100.0,
            time_feature: false,
            ..ObservationConfig::default()
        };
        let mut b = ObservationBuilder::new(&cfg, 2);
        let mut out = vec![0.0; b.dim()];
        let ego = veh(0.0, 0.0, 0.0, 30.0);
        b.build(
            ego,
            &[veh(250.0, 0.0, 0.0, 1.0), veh(150.0, 0.0, 0.0, 1.0)],
            Goal {
                exit: Exit::West,
                lane: 0,
            },
            1.0,
            &mut out,
        );
        assert_eq!(out[2], 1.0, "vx 30/20 clipped");
        assert_eq!(out[6], 1.0, "x 150/100 clipped");
        assert!(
            out[12..18].iter().all(|&v| v == 0.0),
            "250 m is beyond perception"
        );
        assert_eq!(b.spec().matrix_shape, [3, 6]);
    }

    #[test]
    fn time_feature_is_the_last_value_and_clamped() {
        let cfg = ObservationConfig {
            vehicles_count: 2,
            time_feature: true,
            position_range_m: 100.0,
            ..ObservationConfig::default()
        };
        let mut b = ObservationBuilder::new(&cfg, 2);
        assert_eq!(b.dim(), 2 * 7 + 5 + 1);
        assert_eq!(
            b.spec().extra_features.last().map(String::as_str),
            Some("time_left_fraction")
        );
        let mut out = vec![0.0; b.dim()];
        let goal = Goal {
            exit: Exit::East,
            lane: 0,
        };
        for (left, want) in [(0.4, 0.4f32), (-0.5, 0.0), (1.5, 1.0)] {
            b.build(veh(0.0, 0.0, 0.0, 1.0), &[], goal, left, &mut out);
            assert_eq!(out[b.dim() - 1], want);
        }
        // The goal one-hot is unchanged by the extra column.
        assert_eq!(&out[14..19], &[0.0, 0.0, 1.0, 1.0, 0.0]);
    }
}
