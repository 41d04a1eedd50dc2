//! World → pixel → world is the identity, and the mapping is y-down with no flip.

use cppo_render::Viewport;
use cppo_sim::math::Vec2;
use proptest::prelude::*;

proptest! {
    #[test]
    fn world_pixel_round_trip(
        cx in -500.0f64..500.0, cy in -500.0f64..500.0,
        scale in 0.1f64..50.0,
        w in 1u32..4000, h in 1u32..4000,
        x in -1000.0f64..1000.0, y in -1000.0f64..1000.0,
    ) {
        let vp = Viewport { center_m: Vec2::new(cx, cy), scale_px_per_m: scale, width_px: w, height_px: h };
        let (px, py) = vp.world_to_px(Vec2::new(x, y));
        let back = vp.px_to_world(px, py);
        prop_assert!((back.x - x).abs() <= 1e-9 * (1.0 + x.abs() + cx.abs()));
        prop_assert!((back.y - y).abs() <= 1e-9 * (1.0 + y.abs() + cy.abs()));
        // Moving down the world moves down the picture by `scale` px per metre.
        let (_, py2) = vp.world_to_px(Vec2::new(x, y + 1.0));
        prop_assert!((py2 - py - scale).abs() < 1e-9 * (1.0 + py.abs()));
        // A point inside the picture lands in the pixel that contains it.
        if let Some((i, j)) = vp.pixel_of(Vec2::new(x, y)) {
            prop_assert!((i as f64) <= px && px < i as f64 + 1.0);
            prop_assert!((j as f64) <= py && py < j as f64 + 1.0);
        }
    }
}

#[test]
fn centre_of_the_picture_is_the_view_centre() {
    let vp = Viewport {
        center_m: Vec2::new(-30.0, 12.0),
        scale_px_per_m: 5.0,
        width_px: 600,
        height_px: 600,
    };
    assert_eq!(vp.pixel_of(Vec2::new(-30.0, 12.0)), Some((300, 300)));
    assert_eq!(vp.pixel_of(Vec2::new(-30.0 - 60.0, 12.0)), Some((0, 300)));
    assert_eq!(vp.pixel_of(Vec2::new(-30.0 + 60.0, 12.0)), None);
}
