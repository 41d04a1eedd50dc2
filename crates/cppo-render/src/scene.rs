//! What one frame shows, as plain data: the road network, vehicle sprites, the ego's goal
//! lane, trails and the text overlay. The renderer never sees simulator vehicles; the
//! caller copies what it wants drawn into these structs.

use crate::error::{RenderError, Result};
use cppo_sim::math::Vec2;
use cppo_sim::road::lane::Lane;
use cppo_sim::road::network::{LaneIndex, RoadNetwork};

/// highway-env's `Vehicle.LENGTH` (m), the default sprite length.
pub const DEFAULT_VEHICLE_LENGTH_M: f64 = 5.0;
/// highway-env's `Vehicle.WIDTH` (m), the default sprite width.
pub const DEFAULT_VEHICLE_WIDTH_M: f64 = 2.0;

/// Whose vehicle a sprite is; decides its colour (with [`VehicleSprite::crashed`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The controlled vehicle: green.
    Ego,
    /// A surrounding vehicle: blue.
    Other,
}

/// One vehicle to draw: a rotated rectangle centred at `position`.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSprite {
    /// Caller's identifier (kept for the caller; the drawing does not show it).
    pub id: u32,
    /// Centre of the body (m, world frame).
    pub position: Vec2,
    /// Heading (rad), `atan2(dy, dx)` in the y-down world frame.
    pub heading_rad: f64,
    /// Body length (m), default 5.
    pub length_m: f64,
    /// Body width (m), default 2.
    pub width_m: f64,
    pub role: Role,
    /// Crashed vehicles are drawn red whatever their role.
    pub crashed: bool,
}

impl VehicleSprite {
    /// A highway-env-sized (5 m × 2 m), not crashed vehicle.
    pub fn new(id: u32, role: Role, position: Vec2, heading_rad: f64) -> VehicleSprite {
        VehicleSprite {
            id,
            position,
            heading_rad,
            length_m: DEFAULT_VEHICLE_LENGTH_M,
            width_m: DEFAULT_VEHICLE_WIDTH_M,
            role,
            crashed: false,
        }
    }

    /// The same sprite, marked crashed.
    pub fn with_crashed(mut self, crashed: bool) -> VehicleSprite {
        self.crashed = crashed;
        self
    }
}

/// A polyline of past positions (m), oldest first, drawn in the role's colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Trail {
    pub role: Role,
    pub points_m: Vec<Vec2>,
}

/// The text box in the top-left corner.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Episode time (s).
    pub time_s: f64,
    /// Ego speed (m/s).
    pub speed_mps: f64,
    /// Last action, e.g. `"SLOWER"`.
    pub action: String,
    /// Outcome once known, e.g. `"arrived"`, `"crashed"`, `"timeout"`.
    pub outcome: Option<String>,
}

impl Overlay {
    /// The lines the box shows.
    pub fn lines(&self) -> Vec<String> {
        let mut lines = vec![
            format!("t = {:.1} s", self.time_s),
            format!("v = {:.1} m/s", self.speed_mps),
            format!("action: {}", self.action),
        ];
        if let Some(outcome) = &self.outcome {
            lines.push(format!("outcome: {outcome}"));
        }
        lines
    }
}

/// Everything one frame shows.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    pub network: &'a RoadNetwork,
    /// Drawn in order, except that ego vehicles are drawn last (on top).
    pub vehicles: Vec<VehicleSprite>,
    /// The ego's goal (exit) lane, highlighted when [`crate::RenderOptions::show_goal`].
    pub goal_lane: Option<LaneIndex>,
    pub trails: Vec<Trail>,
    pub overlay: Option<Overlay>,
}

impl<'a> Scene<'a> {
    /// An empty road.
    pub fn new(network: &'a RoadNetwork) -> Scene<'a> {
        Scene {
            network,
            vehicles: Vec::new(),
            goal_lane: None,
            trails: Vec::new(),
            overlay: None,
        }
    }

    /// The first ego vehicle, if any.
    pub fn ego(&self) -> Option<&VehicleSprite> {
        self.vehicles.iter().find(|v| v.role == Role::Ego)
    }

    /// The goal lane's geometry, if the scene has a goal and the network has that lane.
    pub fn goal(&self) -> Option<&'a Lane> {
        let goal = self.goal_lane?;
        self.network
            .lanes()
            .find(|(index, _)| *index == goal)
            .map(|(_, lane)| lane)
    }

    /// Checks that everything can be drawn; the error names the bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: String, expected: &'static str, got: String| RenderError::InvalidScene {
            field,
            expected,
            got,
        };
        for (i, v) in self.vehicles.iter().enumerate() {
            if !v.position.is_finite() {
                return Err(bad(
                    format!("vehicles[{i}].position"),
                    "finite coordinates",
                    format!("{:?}", v.position),
                ));
            }
            if !v.heading_rad.is_finite() {
                return Err(bad(
                    format!("vehicles[{i}].heading_rad"),
                    "a finite angle",
                    v.heading_rad.to_string(),
                ));
            }
            if !(v.length_m.is_finite() && v.length_m > 0.0) {
                return Err(bad(
                    format!("vehicles[{i}].length_m"),
                    "a finite length > 0",
                    v.length_m.to_string(),
                ));
            }
            if !(v.width_m.is_finite() && v.width_m > 0.0) {
                return Err(bad(
                    format!("vehicles[{i}].width_m"),
                    "a finite width > 0",
                    v.width_m.to_string(),
                ));
            }
        }
        for (i, t) in self.trails.iter().enumerate() {
            if let Some(j) = t.points_m.iter().position(|p| !p.is_finite()) {
                return Err(bad(
                    format!("trails[{i}].points_m[{j}]"),
                    "finite coordinates",
                    format!("{:?}", t.points_m[j]),
                ));
            }
        }
        if let Some(o) = &self.overlay {
            if !o.time_s.is_finite() {
                return Err(bad(
                    "overlay.time_s".into(),
                    "a finite time",
                    o.time_s.to_string(),
                ));
            }
            if !o.speed_mps.is_finite() {
                return Err(bad(
                    "overlay.speed_mps".into(),
                    "a finite speed",
                    o.speed_mps.to_string(),
                ));
            }
        }
        if let Some(goal) = self.goal_lane {
            if self.goal().is_none() {
                return Err(bad(
                    "goal_lane".into(),
                    "a lane of the scene's network",
                    format!("{goal:?}"),
                ));
            }
        }
        Ok(())
    }
}
