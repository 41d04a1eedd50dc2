//! The static road: the central box, lane surfaces and lane markings by line type.
//! Lane geometry is only ever read through `Lane::position` and friends, so straight and
//! circular lanes (and any future lane shape) are drawn the same way.

use crate::color::{Rgba, BACKGROUND, MARKING, MARKING_LINE, ROAD};
use crate::display_list::DisplayList;
use crate::viewport::Viewport;
use cppo_sim::math::Vec2;
use cppo_sim::road::lane::{Lane, LaneGeometry, LineType};

/// highway-env's `LineType` drawing constants (`road/graphics.py`), in metres.
pub const STRIPE_SPACING_M: f64 = 4.33;
pub const STRIPE_LENGTH_M: f64 = 3.0;
pub const STRIPE_WIDTH_M: f64 = 0.3;
/// Markings are never drawn thinner than this (px), so they survive small scales.
pub const MIN_MARKING_WIDTH_PX: f64 = 1.0;
/// Lane surfaces are grown by this much (px) on every side so that neighbouring lanes
/// overlap and no anti-aliasing seam of background shows between them.
pub const SURFACE_OVERLAP_PX: f64 = 0.5;
/// Points on a kerb corner circle.
const KERB_CIRCLE_POINTS: usize = 64;

/// Pushes the lane-local band `s ∈ [s0, s1]`, `r ∈ [r0, r1]` as a filled polygon.
/// Arcs are cut into chords of at most `step_m` along the centre line. Bands wholly
/// outside the picture are left out.
#[allow(clippy::too_many_arguments)]
pub fn push_band(
    list: &mut DisplayList,
    vp: &Viewport,
    lane: &Lane,
    s0: f64,
    s1: f64,
    r0: f64,
    r1: f64,
    step_m: f64,
    fill: Rgba,
) {
    let segments = match lane.geometry {
        LaneGeometry::Straight { .. } => 1,
        LaneGeometry::Circular { .. } => ((s1 - s0).abs() / step_m).ceil().max(1.0) as usize,
    };
    let start = list.begin();
    let at = |i: usize| s0 + (s1 - s0) * i as f64 / segments as f64;
    for i in 0..=segments {
        let (x, y) = vp.world_to_px(lane.position(at(i), r0));
        list.push_point(x, y);
    }
    for i in (0..=segments).rev() {
        let (x, y) = vp.world_to_px(lane.position(at(i), r1));
        list.push_point(x, y);
    }
    if outside_picture(&list.points[start..], vp) {
        list.points.truncate(start);
    } else {
        list.polygon(start, fill);
    }
}

/// Whether the bounding box of `points` (px) misses the picture.
fn outside_picture(points: &[[f32; 2]], vp: &Viewport) -> bool {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    );
    for p in points {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    x1 < -1.0 || y1 < -1.0 || x0 > vp.width_px as f32 + 1.0 || y0 > vp.height_px as f32 + 1.0
}

/// The central box: the square spanned by the turning lanes, with the kerb corners cut
/// round along the inner edge of each right turn (the clockwise arcs in the y-down
/// frame). Drawn under the lanes, it fills the junction without seams.
pub fn push_central_box(list: &mut DisplayList, vp: &Viewport, lanes: &[&Lane], step_m: f64) {
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let mut any_arc = false;
    for lane in lanes.iter().filter(|l| l.is_circular()) {
        any_arc = true;
        let half = lane.width_m / 2.0;
        let n = (lane.length_m / step_m).ceil().max(1.0) as usize;
        for i in 0..=n {
            let s = lane.length_m * i as f64 / n as f64;
            for r in [-half, half] {
                let p = lane.position(s, r);
                lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
                hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
            }
        }
    }
    if !any_arc {
        return;
    }
    let start = list.begin();
    for p in [lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)] {
        let (x, y) = vp.world_to_px(p);
        list.push_point(x, y);
    }
    list.polygon(start, ROAD);
    for lane in lanes {
        if let LaneGeometry::Circular {
            center,
            radius,
            clockwise: true,
            ..
        } = lane.geometry
        {
            let kerb_radius = radius - lane.width_m / 2.0;
            if kerb_radius <= 0.0 {
                continue;
            }
            let start = list.begin();
            for i in 0..KERB_CIRCLE_POINTS {
                let phi = std::f64::consts::TAU * i as f64 / KERB_CIRCLE_POINTS as f64;
                let (x, y) = vp.world_to_px(center + kerb_radius * Vec2::new(phi.cos(), phi.sin()));
                list.push_point(x, y);
            }
            list.polygon(start, BACKGROUND);
        }
    }
}

/// Grey lane surfaces, each grown by [`SURFACE_OVERLAP_PX`].
pub fn push_lane_surfaces(list: &mut DisplayList, vp: &Viewport, lanes: &[&Lane], step_m: f64) {
    let grow_m = SURFACE_OVERLAP_PX / vp.scale_px_per_m;
    for lane in lanes {
        let half = lane.width_m / 2.0 + grow_m;
        push_band(
            list,
            vp,
            lane,
            -grow_m,
            lane.length_m + grow_m,
            -half,
            half,
            step_m,
            ROAD,
        );
    }
}

/// Lane markings: striped edges as 3 m dashes every 4.33 m from the lane start,
/// continuous edges as one line over the whole lane (highway-env's drawing).
pub fn push_lane_markings(list: &mut DisplayList, vp: &Viewport, lanes: &[&Lane], step_m: f64) {
    let half_stripe_m = (STRIPE_WIDTH_M / 2.0).max(MIN_MARKING_WIDTH_PX / 2.0 / vp.scale_px_per_m);
    for lane in lanes {
        for (side, line_type) in lane.line_types.iter().enumerate() {
            let r = if side == 0 {
                -lane.width_m / 2.0
            } else {
                lane.width_m / 2.0
            };
            let (r0, r1) = (r - half_stripe_m, r + half_stripe_m);
            match line_type {
                LineType::None => {}
                LineType::Striped => {
                    let mut s = 0.0;
                    while s < lane.length_m {
                        let end = (s + STRIPE_LENGTH_M).min(lane.length_m);
                        push_band(list, vp, lane, s, end, r0, r1, step_m, MARKING);
                        s += STRIPE_SPACING_M;
                    }
                }
                LineType::Continuous => {
                    push_band(list, vp, lane, 0.0, lane.length_m, r0, r1, step_m, MARKING)
                }
                LineType::ContinuousLine => push_band(
                    list,
                    vp,
                    lane,
                    0.0,
                    lane.length_m,
                    r0,
                    r1,
                    step_m,
                    MARKING_LINE,
                ),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::display_list::Item;

    fn vp() -> Viewport {
        Viewport {
            center_m: Vec2::ZERO,
            scale_px_per_m: 5.0,
            width_px: 600,
            height_px: 600,
        }
    }

    #[test]
    fn straight_band_is_a_quad_and_arc_band_follows_the_arc() {
        let mut list = DisplayList::default();
        let straight = Lane::straight(
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            4.0,
            [LineType::None; 2],
        );
        push_band(&mut list, &vp(), &straight, 0.0, 10.0, -2.0, 2.0, 0.5, ROAD);
        assert_eq!(list.points.len(), 4);
        let arc = Lane::circular(
            Vec2::new(0.0, 0.0),
            9.0,
            0.0,
            std::f64::consts::FRAC_PI_2,
            true,
            4.0,
            [LineType::None; 2],
        );
        push_band(
            &mut list,
            &vp(),
            &arc,
            0.0,
            arc.length_m,
            -2.0,
            2.0,
            0.5,
            ROAD,
        );
        let Item::Polygon { points, .. } = &list.items[1] else {
            panic!("expected a polygon")
        };
        let segments = (arc.length_m / 0.5).ceil() as usize;
        assert_eq!(points.len(), 2 * (segments + 1));
        // Every point lies on the inner (7 m) or outer (11 m) circle.
        for p in list.points_of(points) {
            let r = (((p[0] - 300.0) / 5.0).powi(2) + ((p[1] - 300.0) / 5.0).powi(2)).sqrt();
            assert!(
                (r - 7.0).abs() < 1e-3 || (r - 11.0).abs() < 1e-3,
                "radius {r}"
            );
        }
    }

    #[test]
    fn bands_off_the_picture_are_dropped() {
        let mut list = DisplayList::default();
        let far = Lane::straight(
            Vec2::new(500.0, 0.0),
            Vec2::new(600.0, 0.0),
            4.0,
            [LineType::None; 2],
        );
        push_band(&mut list, &vp(), &far, 0.0, 100.0, -2.0, 2.0, 0.5, ROAD);
        assert!(list.items.is_empty() && list.points.is_empty());
    }

    #[test]
    fn striped_edges_get_highway_env_dashes() {
        let mut list = DisplayList::default();
        let lane = Lane::straight(
            Vec2::new(0.0, 0.0),
            Vec2::new(20.0, 0.0),
            4.0,
            [LineType::Striped, LineType::Continuous],
        );
        push_lane_markings(&mut list, &vp(), &[&lane], 0.5);
        // Dashes start at 0, 4.33, 8.66, 12.99, 17.32: five of them, then one continuous line.
        assert_eq!(list.items.len(), 6);
    }
}
