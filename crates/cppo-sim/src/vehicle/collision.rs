//! Collisions between vehicles (highway-env's `objects.py` and `utils.py`).
//!
//! Two tests live here:
//!
//! * the **physical** collision test of `Road.step`: a separating-axis test (SAT) on the
//!   body rectangles, swept by the relative displacement over one step, which yields a
//!   minimum translation that pushes the bodies apart ([`are_polygons_intersecting`],
//!   [`is_colliding`], [`handle_collisions`]);
//! * the **regulation**'s conflict test: do two rotated rectangles have a test point of one
//!   inside the other ([`rotated_rectangles_intersect`]). highway-env rotates the points by
//!   +angle instead of −angle there; both versions are available.
//!
//! Everything is allocation-free: polygons are fixed arrays.

use crate::math::Vec2;
use crate::vehicle::Vehicle;

/// A vehicle body as highway-env builds it: the 4 corners
/// (−L/2, −W/2), (−L/2, +W/2), (+L/2, +W/2), (+L/2, −W/2) rotated by the heading and moved
/// to the centre, followed by the first corner again (so consecutive pairs are the edges).
pub type Polygon = [Vec2; 5];

/// Result of the separating-axis test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SatResult {
    /// The bodies overlap now (touching counts as overlap).
    pub intersecting: bool,
    /// The bodies overlap once A is swept by the relative displacement (A − B) of one step.
    pub will_intersect: bool,
    /// When `will_intersect`: the minimum translation of A out of B (m), i.e. the smallest
    /// |interval gap| over the tested axes times that axis, oriented from B's centre to A's.
    /// The spherical pre-check of [`is_colliding`] reports `Some(0, 0)` as highway-env does.
    pub translation: Option<Vec2>,
}

impl SatResult {
    /// What the spherical pre-check of [`is_colliding`] returns when the bodies are far apart.
    pub const FAR_APART: SatResult = SatResult {
        intersecting: false,
        will_intersect: false,
        translation: Some(Vec2::ZERO),
    };
}

/// Rotate the body-frame point (x, y) by the heading whose cosine and sine are `c`, `s`.
#[inline]
fn rotate(c: f64, s: f64, x: f64, y: f64) -> Vec2 {
    Vec2::new(c * x - s * y, s * x + c * y)
}

/// The body polygon of a `length_m` × `width_m` rectangle centred on `position`, rotated by
/// `heading` (rad). See [`Polygon`] for the corner order.
pub fn rectangle_polygon(position: Vec2, heading: f64, length_m: f64, width_m: f64) -> Polygon {
    let (hl, hw) = (length_m / 2.0, width_m / 2.0);
    let (c, s) = (heading.cos(), heading.sin());
    let p0 = rotate(c, s, -hl, -hw) + position;
    [
        p0,
        rotate(c, s, -hl, hw) + position,
        rotate(c, s, hl, hw) + position,
        rotate(c, s, hl, -hw) + position,
        p0,
    ]
}

/// The body polygon of a vehicle (its position, heading, length and width).
pub fn vehicle_polygon(v: &Vehicle) -> Polygon {
    rectangle_polygon(v.position, v.heading, v.params.length_m, v.params.width_m)
}

/// Projection interval [min, max] of a polygon on an axis. The repeated first point changes
/// nothing, but highway-env projects all 5, so do we.
#[inline]
fn project_polygon(polygon: &Polygon, axis: Vec2) -> (f64, f64) {
    let mut min_p = polygon[0].dot(axis);
    let mut max_p = min_p;
    for p in &polygon[1..] {
        let projected = p.dot(axis);
        if projected < min_p {
            min_p = projected;
        }
        if projected > max_p {
            max_p = projected;
        }
    }
    (min_p, max_p)
}

/// Gap between [min_a, max_a] and [min_b, max_b]: positive when separated, negative when
/// they overlap (highway-env's `interval_distance`, including its choice of side).
#[inline]
fn interval_distance(min_a: f64, max_a: f64, min_b: f64, max_b: f64) -> f64 {
    if min_a < min_b {
        min_b - max_a
    } else {
        min_a - max_b
    }
}

/// Mean of the 4 distinct corners, computed as numpy's `a[:-1].mean(axis=0)`.
#[inline]
fn polygon_centre(p: &Polygon) -> Vec2 {
    let sum = ((p[0] + p[1]) + p[2]) + p[3];
    Vec2::new(sum.x / 4.0, sum.y / 4.0)
}

/// Separating-axis test of two convex polygons with swept displacements (highway-env's
/// `utils.are_polygons_intersecting`).
///
/// The 4 edge normals of A then of B are tested. On each axis both polygons are projected;
/// a positive gap clears `intersecting`. A's interval is then extended by the projection of
/// `displacement_a − displacement_b` (m, over the step) and the gap recomputed; a positive
/// gap clears `will_intersect`. The axis of smallest |swept gap| gives the translation.
pub fn are_polygons_intersecting(
    a: &Polygon,
    b: &Polygon,
    displacement_a: Vec2,
    displacement_b: Vec2,
) -> SatResult {
    let mut intersecting = true;
    let mut will_intersect = true;
    let mut min_distance = f64::INFINITY;
    let mut translation_axis: Option<Vec2> = None;
    let relative_displacement = displacement_a - displacement_b;
    'polygons: for polygon in [a, b] {
        for k in 0..4 {
            let (p1, p2) = (polygon[k], polygon[k + 1]);
            let raw = Vec2::new(-p2.y + p1.y, p2.x - p1.x);
            let norm = raw.norm();
            let normal = Vec2::new(raw.x / norm, raw.y / norm);
            let (mut min_a, mut max_a) = project_polygon(a, normal);
            let (min_b, max_b) = project_polygon(b, normal);

            if interval_distance(min_a, max_a, min_b, max_b) > 0.0 {
                intersecting = false;
            }

            let velocity_projection = normal.dot(relative_displacement);
            if velocity_projection < 0.0 {
                min_a += velocity_projection;
            } else {
                max_a += velocity_projection;
            }

            let distance = interval_distance(min_a, max_a, min_b, max_b);
            if distance > 0.0 {
                will_intersect = false;
            }
            if !intersecting && !will_intersect {
                // highway-env only leaves the inner loop, but once both flags are false the
                // remaining axes can change nothing that is reported.
                break 'polygons;
            }
            if distance.abs() < min_distance {
                min_distance = distance.abs();
                let d = polygon_centre(a) - polygon_centre(b);
                translation_axis = Some(if d.dot(normal) > 0.0 { normal } else { -normal });
            }
        }
    }
    let translation = if will_intersect {
        translation_axis.map(|axis| axis * min_distance)
    } else {
        None
    };
    SatResult {
        intersecting,
        will_intersect,
        translation,
    }
}

/// Collision test of two vehicles over one step of `dt` seconds (`RoadObject._is_colliding`).
///
/// A spherical pre-check first: the bodies cannot touch if the centre distance exceeds the
/// mean diagonal plus the distance covered in `dt`. highway-env covers only
/// `a.speed · dt` (signed, the first vehicle's speed only: quirk §10.10), which misses fast
/// vehicles B approaching a slow A; `precheck_first_speed_only = false` uses the correct
/// bound `(|a.speed| + |b.speed|) · dt`. Then the swept SAT test with displacements
/// velocity · dt (velocity without the slip angle).
pub fn is_colliding(
    a: &Vehicle,
    b: &Vehicle,
    dt: f64,
    precheck_first_speed_only: bool,
) -> SatResult {
    let reach_m = if precheck_first_speed_only {
        a.speed * dt
    } else {
        (a.speed.abs() + b.speed.abs()) * dt
    };
    let mean_diagonal_m = (a.params.diagonal_m() + b.params.diagonal_m()) / 2.0;
    if (b.position - a.position).norm() > mean_diagonal_m + reach_m {
        return SatResult::FAR_APART;
    }
    are_polygons_intersecting(
        &vehicle_polygon(a),
        &vehicle_polygon(b),
        a.velocity() * dt,
        b.velocity() * dt,
    )
}

/// Which of highway-env's collision quirks to reproduce (spec §10.10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CollisionRules {
    /// The pre-check allows only the first vehicle's (signed) speed·dt, instead of
    /// (|v_a| + |v_b|)·dt. See [`is_colliding`].
    pub precheck_first_speed_only: bool,
    /// A contact predicted by the swept test stores the push (and so crashes both at their
    /// next step) even when the bodies do not overlap now; corrected: push only bodies that
    /// overlap now.
    pub early_crash: bool,
}

impl CollisionRules {
    /// highway-env 1.12.1: both quirks on (what the goldens need).
    pub const HIGHWAY_ENV: CollisionRules = CollisionRules {
        precheck_first_speed_only: true,
        early_crash: true,
    };
    /// Both quirks off.
    pub const CORRECTED: CollisionRules = CollisionRules {
        precheck_first_speed_only: false,
        early_crash: false,
    };
}

/// `a.handle_collisions(b, dt)` for `a = vehicles[i]`, `b = vehicles[j]` (spec §3.3), with
/// highway-env's early crash (a predicted contact pushes) and the given pre-check rule.
/// See [`handle_collisions_with`].
pub fn handle_collisions(
    vehicles: &mut [Vehicle],
    i: usize,
    j: usize,
    dt: f64,
    precheck_first_speed_only: bool,
) {
    let rules = CollisionRules {
        precheck_first_speed_only,
        early_crash: true,
    };
    handle_collisions_with(vehicles, i, j, dt, rules);
}

/// `a.handle_collisions(b, dt)` for `a = vehicles[i]`, `b = vehicles[j]` (spec §3.3).
///
/// Skipped when i == j, when neither checks collisions, or when one is not collidable.
/// If the swept test predicts contact (with `rules.early_crash`; otherwise only if the
/// bodies overlap now) and both are solid, each gets half the minimum translation as a
/// pending impact (A: +½t, B: −½t), applied — and `crashed` set — at its next step. If
/// the bodies overlap now, both solid vehicles are crashed immediately; a non-solid one is
/// only marked `hit`.
pub fn handle_collisions_with(
    vehicles: &mut [Vehicle],
    i: usize,
    j: usize,
    dt: f64,
    rules: CollisionRules,
) {
    if i == j {
        return;
    }
    let (a, b) = if i < j {
        let (left, right) = vehicles.split_at_mut(j);
        (&mut left[i], &mut right[0])
    } else {
        let (left, right) = vehicles.split_at_mut(i);
        (&mut right[0], &mut left[j])
    };
    if !(a.check_collisions || b.check_collisions) || !(a.collidable && b.collidable) {
        return;
    }
    let result = is_colliding(a, b, dt, rules.precheck_first_speed_only);
    let both_solid = a.solid && b.solid;
    let push = if rules.early_crash {
        result.will_intersect
    } else {
        result.intersecting
    };
    if push && both_solid {
        if let Some(t) = result.translation {
            a.impact = Some(t * 0.5);
            b.impact = Some(-t * 0.5);
        }
    }
    if result.intersecting {
        if both_solid {
            a.crashed = true;
            b.crashed = true;
        }
        if !a.solid {
            a.hit = true;
        }
        if !b.solid {
            b.hit = true;
        }
    }
}

/// A rectangle for the regulation's conflict test: centre (m), length and width (m) and
/// orientation (rad) of its long side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotatedRect {
    pub center: Vec2,
    pub length_m: f64,
    pub width_m: f64,
    pub angle_rad: f64,
}

/// The 9 test points of a rectangle in highway-env's order (`rect_corners` with midpoints
/// and centre): the 4 corners, the centre, then the midpoints of the rear, front, left and
/// right edges.
pub fn rectangle_test_points(r: &RotatedRect) -> [Vec2; 9] {
    let (hl, hw) = (r.length_m / 2.0, r.width_m / 2.0);
    let (c, s) = (r.angle_rad.cos(), r.angle_rad.sin());
    let local = [
        (-hl, -hw),
        (-hl, hw),
        (hl, hw),
        (hl, -hw),
        (0.0, 0.0),
        (-hl, 0.0),
        (hl, 0.0),
        (0.0, -hw),
        (0.0, hw),
    ];
    local.map(|(x, y)| rotate(c, s, x, y) + r.center)
}

/// Whether `point` lies in the rectangle (edges included).
///
/// The point is brought into the rectangle's frame by rotating `point − centre` by −angle.
/// highway-env rotates by **+angle** (quirk §10.2), which is right only for angles that are
/// multiples of π/2: `plus_angle_quirk = true` reproduces it.
pub fn point_in_rotated_rectangle(point: Vec2, r: &RotatedRect, plus_angle_quirk: bool) -> bool {
    let angle = if plus_angle_quirk {
        r.angle_rad
    } else {
        -r.angle_rad
    };
    let (c, s) = (angle.cos(), angle.sin());
    let d = point - r.center;
    let ru = rotate(c, s, d.x, d.y);
    let (hl, hw) = (r.length_m / 2.0, r.width_m / 2.0);
    -hl <= ru.x && ru.x <= hl && -hw <= ru.y && ru.y <= hw
}

/// Whether a test point of `r1` lies inside `r2`.
pub fn has_corner_inside(r1: &RotatedRect, r2: &RotatedRect, plus_angle_quirk: bool) -> bool {
    rectangle_test_points(r1)
        .iter()
        .any(|&p| point_in_rotated_rectangle(p, r2, plus_angle_quirk))
}

/// The regulation's overlap test (`utils.rotated_rectangles_intersect`): some test point of
/// one rectangle (4 corners, centre, 4 edge midpoints) lies inside the other. It is not an
/// exact overlap test (two thin crossing rectangles can overlap with no test point inside).
pub fn rotated_rectangles_intersect(
    r1: &RotatedRect,
    r2: &RotatedRect,
    plus_angle_quirk: bool,
) -> bool {
    has_corner_inside(r1, r2, plus_angle_quirk) || has_corner_inside(r2, r1, plus_angle_quirk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    fn rect(x: f64, y: f64, l: f64, w: f64, a: f64) -> RotatedRect {
        RotatedRect {
            center: Vec2::new(x, y),
            length_m: l,
            width_m: w,
            angle_rad: a,
        }
    }

    #[test]
    fn polygon_corners_follow_highway_env_order() {
        let p = rectangle_polygon(Vec2::new(10.0, 20.0), FRAC_PI_2, 5.0, 2.0);
        // Rotated by +90° (y down): body x → world +y, body y → world −x.
        let want = [
            (11.0, 17.5),
            (9.0, 17.5),
            (9.0, 22.5),
            (11.0, 22.5),
            (11.0, 17.5),
        ];
        for (got, (x, y)) in p.iter().zip(want) {
            assert!(
                (got.x - x).abs() < 1e-12 && (got.y - y).abs() < 1e-12,
                "{got:?}"
            );
        }
    }

    #[test]
    fn touching_boxes_count_as_intersecting() {
        let a = rectangle_polygon(Vec2::new(0.0, 0.0), 0.0, 5.0, 2.0);
        let b = rectangle_polygon(Vec2::new(5.0, 0.0), 0.0, 5.0, 2.0);
        let r = are_polygons_intersecting(&a, &b, Vec2::ZERO, Vec2::ZERO);
        assert!(r.intersecting && r.will_intersect);
        assert_eq!(r.translation.map(|t| t.norm()), Some(0.0));
    }

    #[test]
    fn sweep_predicts_contact_and_pushes_a_away_from_b() {
        let a = rectangle_polygon(Vec2::new(0.0, 0.0), 0.0, 5.0, 2.0);
        let b = rectangle_polygon(Vec2::new(5.5, 0.0), 0.0, 5.0, 2.0);
        let r = are_polygons_intersecting(&a, &b, Vec2::new(1.0, 0.0), Vec2::ZERO);
        assert!(!r.intersecting && r.will_intersect);
        let t = r.translation.unwrap();
        // Swept A reaches 3.5 against B's 3.0: overlap 0.5, pushed towards −x (from B to A).
        assert!((t.x + 0.5).abs() < 1e-12 && t.y.abs() < 1e-12, "{t:?}");
        let far = are_polygons_intersecting(&a, &b, Vec2::new(0.4, 0.0), Vec2::ZERO);
        assert_eq!(
            far,
            SatResult {
                intersecting: false,
                will_intersect: false,
                translation: None
            }
        );
    }

    #[test]
    fn corrected_rotation_is_right_at_45_degrees() {
        // A 7.5 × 1.8 box at 45°: its long axis runs along (1, 1)/√2.
        let r = rect(0.0, 0.0, 7.5, 1.8, FRAC_PI_4);
        let on_axis = Vec2::new(2.5, 2.5); // 3.54 m along the long axis, inside.
        let off_axis = Vec2::new(2.5, -2.5); // 3.54 m across it, outside.
        assert!(point_in_rotated_rectangle(on_axis, &r, false));
        assert!(!point_in_rotated_rectangle(off_axis, &r, false));
        // highway-env's +angle rotation mirrors the box (spec §10.2).
        assert!(!point_in_rotated_rectangle(on_axis, &r, true));
        assert!(point_in_rotated_rectangle(off_axis, &r, true));
        // Both agree for axis-aligned boxes.
        for a in [0.0, FRAC_PI_2, std::f64::consts::PI] {
            let r = rect(1.0, 2.0, 7.5, 1.8, a);
            let p = Vec2::new(1.0 + 3.0 * a.cos(), 2.0 + 3.0 * a.sin());
            assert!(point_in_rotated_rectangle(p, &r, true));
            assert!(point_in_rotated_rectangle(p, &r, false));
        }
    }

    #[test]
    fn corrected_rectangles_test_detects_diagonal_overlap() {
        // Two parallel 45° boxes, the second 3 m further along the shared long axis: they
        // overlap, and the correct test says so; the quirk rotates them apart.
        let d = 3.0 / std::f64::consts::SQRT_2;
        let r1 = rect(0.0, 0.0, 7.5, 1.8, FRAC_PI_4);
        let r2 = rect(d, d, 7.5, 1.8, FRAC_PI_4);
        assert!(rotated_rectangles_intersect(&r1, &r2, false));
        let r3 = rect(d, -d, 7.5, 1.8, FRAC_PI_4); // 3 m to the side: apart.
        assert!(!rotated_rectangles_intersect(&r1, &r3, false));
        assert!(rotated_rectangles_intersect(&r1, &r3, true));
    }

    mod properties {
        use super::super::*;
        use proptest::prelude::*;

        fn arb_rect() -> impl Strategy<Value = (Vec2, f64, f64, f64)> {
            (
                -10.0..10.0f64,
                -10.0..10.0f64,
                -7.0..7.0f64,
                0.5..8.0f64,
                0.5..3.0f64,
            )
                .prop_map(|(x, y, h, l, w)| (Vec2::new(x, y), h, l, w))
        }

        proptest! {
            #[test]
            fn sat_intersecting_is_symmetric((ca, ha, la, wa) in arb_rect(), (cb, hb, lb, wb) in arb_rect()) {
                let a = rectangle_polygon(ca, ha, la, wa);
                let b = rectangle_polygon(cb, hb, lb, wb);
                let ab = are_polygons_intersecting(&a, &b, Vec2::ZERO, Vec2::ZERO);
                let ba = are_polygons_intersecting(&b, &a, Vec2::ZERO, Vec2::ZERO);
                prop_assert_eq!(ab.intersecting, ba.intersecting);
                // Without motion the swept test is the static one.
                prop_assert_eq!(ab.intersecting, ab.will_intersect);
                if let (Some(t1), Some(t2)) = (ab.translation, ba.translation) {
                    prop_assert!((t1.norm() - t2.norm()).abs() < 1e-9);
                }
            }

            #[test]
            fn sat_translation_separates_the_bodies(
                (ca, ha, la, wa) in arb_rect(), (offset, hb, lb, wb) in arb_rect()
            ) {
                // B within a few metres of A, so that most pairs overlap.
                let cb = ca + offset * 0.3;
                let a = rectangle_polygon(ca, ha, la, wa);
                let b = rectangle_polygon(cb, hb, lb, wb);
                let r = are_polygons_intersecting(&a, &b, Vec2::ZERO, Vec2::ZERO);
                prop_assume!(r.intersecting);
                let t = r.translation.expect("translation when intersecting");
                prop_assume!(t.norm() > 1e-3);
                // Pushing A by the minimum translation (plus 0.1 %) separates it from B.
                let moved = rectangle_polygon(ca + t * 1.001, ha, la, wa);
                let after = are_polygons_intersecting(&moved, &b, Vec2::ZERO, Vec2::ZERO);
                prop_assert!(!after.intersecting, "t = {:?}", t);
            }

            #[test]
            fn corrected_rectangle_test_is_symmetric_and_implies_overlap(
                (ca, ha, la, wa) in arb_rect(), (cb, hb, lb, wb) in arb_rect()
            ) {
                let r1 = RotatedRect { center: ca, length_m: la, width_m: wa, angle_rad: ha };
                let r2 = RotatedRect { center: cb, length_m: lb, width_m: wb, angle_rad: hb };
                let hit = rotated_rectangles_intersect(&r1, &r2, false);
                prop_assert_eq!(hit, rotated_rectangles_intersect(&r2, &r1, false));
                if hit {
                    let a = rectangle_polygon(ca, ha, la, wa);
                    let b = rectangle_polygon(cb, hb, lb, wb);
                    prop_assert!(are_polygons_intersecting(&a, &b, Vec2::ZERO, Vec2::ZERO).intersecting);
                }
            }

            #[test]
            fn test_points_of_a_rectangle_lie_in_it((c, h, l, w) in arb_rect()) {
                let r = RotatedRect { center: c, length_m: l, width_m: w, angle_rad: h };
                // Shrink slightly so corners are strictly inside despite rounding.
                let inner = RotatedRect { length_m: l * 0.999, width_m: w * 0.999, ..r };
                for p in rectangle_test_points(&inner) {
                    prop_assert!(point_in_rotated_rectangle(p, &r, false));
                }
            }
        }
    }
}
