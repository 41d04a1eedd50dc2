//! Pixels at known world points of the two-lane intersection have the expected colours.

use cppo_render::color::{self, Rgba};
use cppo_render::{
    render_rgba, viewport_for, Overlay, RenderOptions, Role, Scene, Trail, VehicleSprite,
};
use cppo_sim::math::Vec2;
use cppo_sim::road::network::RoadNetwork;
use std::f64::consts::FRAC_PI_2;

#[path = "support/synthetic_episode.rs"]
mod synthetic_episode;
use synthetic_episode::find_lane;

/// Reads the colour of the pixel that holds world point `p`.
fn color_at(scene: &Scene, opts: &RenderOptions, rgba: &[u8], p: Vec2) -> Rgba {
    let (x, y) = viewport_for(scene, opts)
        .pixel_of(p)
        .expect("point is on the picture");
    let k = (y as usize * opts.width_px as usize + x as usize) * 4;
    Rgba {
        r: rgba[k],
        g: rgba[k + 1],
        b: rgba[k + 2],
        a: rgba[k + 3],
    }
}

fn close(a: Rgba, b: Rgba, tolerance: i32) -> bool {
    (a.r as i32 - b.r as i32).abs() <= tolerance
        && (a.g as i32 - b.g as i32).abs() <= tolerance
        && (a.b as i32 - b.b as i32).abs() <= tolerance
}

/// 20 px/m, centred on the lower half of the junction so that markings are 6 px wide.
fn zoomed() -> RenderOptions {
    RenderOptions {
        scale_px_per_m: 20.0,
        center_m: Vec2::new(0.0, 12.0),
        ..Default::default()
    }
}

#[test]
fn road_markings_background_and_kerbs() {
    let network = RoadNetwork::intersection(2);
    let scene = Scene::new(&network);
    let opts = zoomed();
    let rgba = render_rgba(&scene, &opts).unwrap();
    let at = |x: f64, y: f64| color_at(&scene, &opts, &rgba, Vec2::new(x, y));
    // Middle of inbound lane 0 of the south approach.
    assert_eq!(at(2.0, 20.0), color::ROAD);
    // Its kerb-side edge (x = 8) is continuous.
    assert_eq!(at(8.0, 20.0), color::MARKING);
    assert_eq!(at(8.0, 24.3), color::MARKING);
    // Lane 1's left edge (x = 4) is striped: 3 m dashes every 4.33 m from s = 0 at y = 115.
    let s_dash = 115.0 - 4.33 * 22.0 - 1.5; // inside dash 22
    let s_gap = 115.0 - 4.33 * 22.0 - 3.6; // in the gap after it
    assert_eq!(at(4.0, s_dash), color::MARKING);
    assert_eq!(at(4.0, s_gap), color::ROAD);
    // Off the road: beyond the kerb line.
    assert_eq!(at(12.0, 24.0), color::BACKGROUND);
    // The kerb corner at (15, 15) is cut round (radius 7) ...
    assert_eq!(at(13.5, 13.5), color::BACKGROUND);
    // ... and the box is paved inside it.
    assert_eq!(at(9.0, 9.0), color::ROAD);
    assert_eq!(at(-9.0, 9.5), color::ROAD);
}

#[test]
fn vehicles_by_role_crash_and_heading() {
    let network = RoadNetwork::intersection(2);
    let mut scene = Scene::new(&network);
    // Ego heading north on inbound lane 0; a surrounding car and a crashed car beside it.
    scene.vehicles.push(VehicleSprite::new(
        0,
        Role::Ego,
        Vec2::new(2.0, 20.0),
        -FRAC_PI_2,
    ));
    scene.vehicles.push(VehicleSprite::new(
        1,
        Role::Other,
        Vec2::new(6.0, 20.0),
        -FRAC_PI_2,
    ));
    scene
        .vehicles
        .push(VehicleSprite::new(2, Role::Other, Vec2::new(-4.0, 10.0), 0.0).with_crashed(true));
    scene
        .vehicles
        .push(VehicleSprite::new(3, Role::Ego, Vec2::new(-4.0, 4.0), 0.0).with_crashed(true));
    let opts = zoomed();
    let rgba = render_rgba(&scene, &opts).unwrap();
    let at = |x: f64, y: f64| color_at(&scene, &opts, &rgba, Vec2::new(x, y));
    // Body behind the centre, windshield ahead of it (north is −y).
    assert_eq!(at(2.0, 21.0), color::EGO);
    assert_eq!(at(2.0, 18.9), color::EGO.darker(color::WINDSHIELD_DARKEN));
    assert_eq!(at(6.0, 21.0), color::OTHER);
    assert_eq!(at(-2.0, 10.0), color::CRASHED);
    assert_eq!(at(-6.0, 10.0), color::CRASHED);
    // A crashed ego is red as well.
    assert_eq!(at(-5.0, 4.0), color::CRASHED);
    // Outside the bodies the road shows again.
    assert_eq!(at(2.0, 23.5), color::ROAD);
}

#[test]
fn ego_is_drawn_on_top() {
    let network = RoadNetwork::intersection(2);
    let mut scene = Scene::new(&network);
    scene.vehicles.push(VehicleSprite::new(
        0,
        Role::Ego,
        Vec2::new(2.0, 20.0),
        -FRAC_PI_2,
    ));
    scene.vehicles.push(VehicleSprite::new(
        1,
        Role::Other,
        Vec2::new(2.0, 20.0),
        -FRAC_PI_2,
    ));
    let opts = zoomed();
    let rgba = render_rgba(&scene, &opts).unwrap();
    assert_eq!(
        color_at(&scene, &opts, &rgba, Vec2::new(2.0, 21.0)),
        color::EGO
    );
}

#[test]
fn goal_lane_is_translucent_orange_with_a_flag() {
    let network = RoadNetwork::intersection(2);
    let mut scene = Scene::new(&network);
    scene.goal_lane = Some(find_lane(&network, "il1", "o1", 0));
    let opts = RenderOptions {
        scale_px_per_m: 10.0,
        center_m: Vec2::new(-30.0, 0.0),
        ..Default::default()
    };
    let rgba = render_rgba(&scene, &opts).unwrap();
    let at = |x: f64, y: f64| color_at(&scene, &opts, &rgba, Vec2::new(x, y));
    let band = color::GOAL_BAND.over(color::ROAD);
    assert!(
        close(at(-55.0, -2.0), band, 2),
        "{:?} vs {band:?}",
        at(-55.0, -2.0)
    );
    // The flag at s = 25 m: its pole stands at x = −15 − 25 = −40 and rises 4.5 m up the
    // picture; the pennant flies to the right of its top. Nothing at the foot looks like a
    // car: the lane there is just the band.
    assert_eq!(at(-39.0, -5.5), color::GOAL);
    assert_eq!(at(-40.0, -4.0), color::GOAL_POLE);
    assert!(close(at(-38.0, -2.0), band, 2), "{:?}", at(-38.0, -2.0));
    assert_ne!(at(-39.0, -5.5), color::EGO);
    // The opposite lane of the same road is not highlighted.
    assert_eq!(at(-55.0, -6.0), color::ROAD);
    // Without show_goal, nothing.
    let plain = RenderOptions {
        show_goal: false,
        ..opts.clone()
    };
    let rgba = render_rgba(&scene, &plain).unwrap();
    assert_eq!(
        color_at(&scene, &plain, &rgba, Vec2::new(-55.0, -2.0)),
        color::ROAD
    );
}

#[test]
fn trails_overlay_and_follow_ego() {
    let network = RoadNetwork::intersection(2);
    let mut scene = Scene::new(&network);
    scene.vehicles.push(VehicleSprite::new(
        0,
        Role::Ego,
        Vec2::new(-40.0, -2.0),
        std::f64::consts::PI,
    ));
    scene.trails.push(Trail {
        role: Role::Ego,
        points_m: vec![Vec2::new(2.0, 30.0), Vec2::new(2.0, 50.0)],
    });
    scene.overlay = Some(Overlay {
        time_s: 1.5,
        speed_mps: 4.5,
        action: "SLOWER".into(),
        outcome: Some("crashed".into()),
    });
    let opts = RenderOptions::default();
    let rgba = render_rgba(&scene, &opts).unwrap();
    let trail = color::EGO.darker(color::TRAIL_DARKEN);
    assert_eq!(color_at(&scene, &opts, &rgba, Vec2::new(2.0, 40.0)), trail);
    // The overlay box sits in the top-left corner: its fill just inside the border.
    let px = |x: usize, y: usize| &rgba[(y * 600 + x) * 4..(y * 600 + x) * 4 + 3];
    assert_eq!(
        px(10, 10),
        &[
            color::OVERLAY_FILL.r,
            color::OVERLAY_FILL.g,
            color::OVERLAY_FILL.b
        ]
    );
    assert_eq!(
        px(8, 8),
        &[
            color::OVERLAY_BORDER.r,
            color::OVERLAY_BORDER.g,
            color::OVERLAY_BORDER.b
        ]
    );
    // Some text pixels inside the box.
    let text_pixels = (14..60)
        .flat_map(|y| (14..100).map(move |x| (x, y)))
        .filter(|&(x, y)| px(x, y) == [color::TEXT.r, color::TEXT.g, color::TEXT.b])
        .count();
    assert!(text_pixels > 50, "{text_pixels} text pixels");
    // Without the layers, neither trail nor box.
    let bare = RenderOptions {
        show_trails: false,
        show_overlay: false,
        ..opts.clone()
    };
    let rgba2 = render_rgba(&scene, &bare).unwrap();
    assert_eq!(
        color_at(&scene, &bare, &rgba2, Vec2::new(2.0, 40.0)),
        color::ROAD
    );
    assert_ne!(
        &rgba2[(10 * 600 + 10) * 4..(10 * 600 + 10) * 4 + 3],
        px(10, 10)
    );
    // Following the ego puts it at the picture centre (its body just behind the centre).
    let follow = RenderOptions {
        follow_ego: true,
        show_overlay: false,
        ..opts
    };
    let rgba3 = render_rgba(&scene, &follow).unwrap();
    let k = (300 * 600 + 305) * 4;
    assert_eq!(
        &rgba3[k..k + 3],
        &[color::EGO.r, color::EGO.g, color::EGO.b]
    );
}

#[test]
fn stock_one_lane_layout_renders_too() {
    let network = RoadNetwork::intersection(1);
    let scene = Scene::new(&network);
    let opts = RenderOptions {
        scale_px_per_m: 20.0,
        center_m: Vec2::new(0.0, 12.0),
        ..Default::default()
    };
    let rgba = render_rgba(&scene, &opts).unwrap();
    let at = |x: f64, y: f64| color_at(&scene, &opts, &rgba, Vec2::new(x, y));
    assert_eq!(at(2.0, 20.0), color::ROAD);
    assert_eq!(at(4.0, 20.0), color::MARKING);
    assert_eq!(at(8.0, 20.0), color::BACKGROUND);
}
