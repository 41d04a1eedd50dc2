//! Vehicles as rotated rectangles with a darker windshield band towards the front (the
//! heading cue), trails, and the goal: the goal lane highlighted and a flag on it.

use crate::color::{self, Rgba};
use crate::display_list::DisplayList;
use crate::road_layer::push_band;
use crate::scene::{Role, Trail, VehicleSprite};
use crate::viewport::Viewport;
use cppo_sim::math::Vec2;
use cppo_sim::road::lane::Lane;

/// Windshield band, as fractions of the body: from this far ahead of the centre ...
const WINDSHIELD_REAR_FRACTION: f64 = 0.12;
/// ... to this far ahead (length fractions), across this fraction of the width.
const WINDSHIELD_FRONT_FRACTION: f64 = 0.30;
const WINDSHIELD_WIDTH_FRACTION: f64 = 0.8;
/// Outline and trail widths (px).
pub const OUTLINE_WIDTH_PX: f32 = 1.0;
pub const TRAIL_WIDTH_PX: f32 = 2.0;
/// The goal flag (m, so that it scales with the view like the cars): pole height, and the
/// pennant's length and height at the top of the pole.
const FLAG_POLE_M: f64 = 4.5;
const FLAG_LENGTH_M: f64 = 3.2;
const FLAG_HEIGHT_M: f64 = 2.0;
/// Pole width (m), at least a pixel.
const FLAG_POLE_WIDTH_M: f64 = 0.35;

/// Body colour of a sprite.
pub fn body_color(role: Role, crashed: bool) -> Rgba {
    match (crashed, role) {
        (true, _) => color::CRASHED,
        (false, Role::Ego) => color::EGO,
        (false, Role::Other) => color::OTHER,
    }
}

/// Pushes the rectangle spanning local `[x0, x1] × [y0, y1]` (m; x forward, y to the
/// right) of a body at `center` with `heading`.
fn push_local_rect(
    list: &mut DisplayList,
    vp: &Viewport,
    center: Vec2,
    heading: f64,
    x: [f64; 2],
    y: [f64; 2],
) -> usize {
    let forward = Vec2::from_heading(heading);
    let right = Vec2::new(-forward.y, forward.x);
    let start = list.begin();
    for (lx, ly) in [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])] {
        let (px, py) = vp.world_to_px(center + forward * lx + right * ly);
        list.push_point(px, py);
    }
    start
}

/// A body with its windshield and outline.
fn push_body(
    list: &mut DisplayList,
    vp: &Viewport,
    center: Vec2,
    heading: f64,
    length_m: f64,
    width_m: f64,
    body: Rgba,
) {
    let (hl, hw) = (length_m / 2.0, width_m / 2.0);
    let start = push_local_rect(list, vp, center, heading, [-hl, hl], [-hw, hw]);
    list.polygon(start, body);
    let ww = hw * WINDSHIELD_WIDTH_FRACTION;
    let start = push_local_rect(
        list,
        vp,
        center,
        heading,
        [
            length_m * WINDSHIELD_REAR_FRACTION,
            length_m * WINDSHIELD_FRONT_FRACTION,
        ],
        [-ww, ww],
    );
    list.polygon(start, body.darker(color::WINDSHIELD_DARKEN));
    let start = push_local_rect(list, vp, center, heading, [-hl, hl], [-hw, hw]);
    list.polyline(start, color::OUTLINE, OUTLINE_WIDTH_PX, true);
}

pub fn push_vehicle(list: &mut DisplayList, vp: &Viewport, v: &VehicleSprite) {
    push_body(
        list,
        vp,
        v.position,
        v.heading_rad,
        v.length_m,
        v.width_m,
        body_color(v.role, v.crashed),
    );
}

pub fn push_trail(list: &mut DisplayList, vp: &Viewport, trail: &Trail) {
    let start = list.begin();
    for p in &trail.points_m {
        let (x, y) = vp.world_to_px(*p);
        list.push_point(x, y);
    }
    list.polyline(
        start,
        body_color(trail.role, false).darker(color::TRAIL_DARKEN),
        TRAIL_WIDTH_PX,
        false,
    );
}

/// The goal lane in translucent orange, and a flag standing at `marker_s_m` along it (kept
/// on the lane). The flag is upright in the picture whatever the lane's direction, and no
/// vehicle has its colour or shape.
pub fn push_goal(list: &mut DisplayList, vp: &Viewport, lane: &Lane, marker_s_m: f64, step_m: f64) {
    let half = lane.width_m / 2.0;
    push_band(
        list,
        vp,
        lane,
        0.0,
        lane.length_m,
        -half,
        half,
        step_m,
        color::GOAL_BAND,
    );
    let s = marker_s_m.clamp(0.0, lane.length_m.max(0.0));
    let (x, y) = vp.world_to_px(lane.position(s, 0.0));
    push_flag(list, x, y, vp.scale_px_per_m);
}

/// A flag whose pole stands on picture point (x, y) (px), sized at `px_per_m`.
pub fn push_flag(list: &mut DisplayList, x: f64, y: f64, px_per_m: f64) {
    let pole = FLAG_POLE_M * px_per_m;
    let (length, height) = (FLAG_LENGTH_M * px_per_m, FLAG_HEIGHT_M * px_per_m);
    let start = list.begin();
    for (px, py) in [
        (x, y - pole),
        (x + length, y - pole + height / 2.0),
        (x, y - pole + height),
    ] {
        list.push_point(px, py);
    }
    list.polygon(start, color::GOAL);
    let start = list.begin();
    for (px, py) in [
        (x, y - pole),
        (x + length, y - pole + height / 2.0),
        (x, y - pole + height),
    ] {
        list.push_point(px, py);
    }
    list.polyline(start, color::GOAL_POLE, OUTLINE_WIDTH_PX, true);
    let start = list.begin();
    list.push_point(x, y);
    list.push_point(x, y - pole);
    list.polyline(
        start,
        color::GOAL_POLE,
        (FLAG_POLE_WIDTH_M * px_per_m).max(1.0) as f32,
        false,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::display_list::Item;

    #[test]
    fn crashed_beats_role_colour() {
        assert_eq!(body_color(Role::Ego, false), color::EGO);
        assert_eq!(body_color(Role::Other, false), color::OTHER);
        assert_eq!(body_color(Role::Ego, true), color::CRASHED);
        assert_eq!(body_color(Role::Other, true), color::CRASHED);
    }

    #[test]
    fn windshield_sits_towards_the_heading() {
        let vp = Viewport {
            center_m: Vec2::ZERO,
            scale_px_per_m: 10.0,
            width_px: 200,
            height_px: 200,
        };
        let mut list = DisplayList::default();
        // Heading north (−y): the windshield must be above (smaller y than) the centre.
        push_vehicle(
            &mut list,
            &vp,
            &VehicleSprite::new(1, Role::Ego, Vec2::ZERO, -std::f64::consts::FRAC_PI_2),
        );
        let Item::Polygon { points, .. } = &list.items[1] else {
            panic!("expected the windshield polygon")
        };
        assert!(list.points_of(points).iter().all(|p| p[1] < 100.0));
        assert_eq!(list.items.len(), 3);
    }
}
