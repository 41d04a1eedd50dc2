//! One frame: the scene turned into a display list, layer by layer (box, lanes, markings,
//! goal, trails, vehicles with the ego on top, overlay). The road layers are split from
//! the traffic layers so that a renderer can draw the road once per episode.

use crate::color;
use crate::display_list::DisplayList;
use crate::error::Result;
use crate::font;
use crate::options::RenderOptions;
use crate::road_layer::{push_central_box, push_lane_markings, push_lane_surfaces};
use crate::scene::{Overlay, Role, Scene};
use crate::vehicle_layer::{push_goal, push_trail, push_vehicle};
use crate::viewport::Viewport;
use cppo_sim::road::lane::{Lane, LaneGeometry};
use cppo_sim::road::network::RoadNetwork;

/// Overlay box position (px from the top-left corner) and inner padding (px).
const OVERLAY_MARGIN_PX: i32 = 8;
const OVERLAY_PADDING_PX: i32 = 6;
/// Gap between overlay lines, as a fraction of the text size.
const OVERLAY_LINE_GAP_FRACTION: f64 = 0.2;

/// The picture's mapping for a scene: centred on the ego when `follow_ego` and there is
/// one, on `center_m` otherwise.
pub fn viewport_for(scene: &Scene, opts: &RenderOptions) -> Viewport {
    let center_m = match (opts.follow_ego, scene.ego()) {
        (true, Some(ego)) => ego.position,
        _ => opts.center_m,
    };
    Viewport {
        center_m,
        scale_px_per_m: opts.scale_px_per_m,
        width_px: opts.width_px,
        height_px: opts.height_px,
    }
}

/// Fills `list` with the frame of `scene` (cleared first). Validates both inputs.
pub fn build_frame(
    scene: &Scene,
    opts: &RenderOptions,
    list: &mut DisplayList,
) -> Result<Viewport> {
    opts.validate()?;
    scene.validate()?;
    list.clear();
    let vp = viewport_for(scene, opts);
    build_road(scene.network, &vp, opts, list);
    build_traffic(scene, &vp, opts, list);
    Ok(vp)
}

/// The static layers, which depend only on the network and the view: background,
/// central box, lane surfaces, markings. Appends to `list`.
pub fn build_road(
    network: &RoadNetwork,
    vp: &Viewport,
    opts: &RenderOptions,
    list: &mut DisplayList,
) {
    list.background = Some(color::BACKGROUND);
    let lanes: Vec<&Lane> = network.lanes().map(|(_, lane)| lane).collect();
    push_central_box(list, vp, &lanes, opts.arc_step_m);
    push_lane_surfaces(list, vp, &lanes, opts.arc_step_m);
    push_lane_markings(list, vp, &lanes, opts.arc_step_m);
}

/// The layers that change from frame to frame: goal, trails, vehicles (ego on top),
/// overlay. Appends to `list`.
pub fn build_traffic(scene: &Scene, vp: &Viewport, opts: &RenderOptions, list: &mut DisplayList) {
    if opts.show_goal {
        if let Some(goal) = scene.goal() {
            push_goal(list, vp, goal, opts.goal_marker_s_m, opts.arc_step_m);
        }
    }
    if opts.show_trails {
        for trail in &scene.trails {
            push_trail(list, vp, trail);
        }
    }
    for v in scene.vehicles.iter().filter(|v| v.role != Role::Ego) {
        push_vehicle(list, vp, v);
    }
    for v in scene.vehicles.iter().filter(|v| v.role == Role::Ego) {
        push_vehicle(list, vp, v);
    }
    if opts.show_overlay {
        if let Some(overlay) = &scene.overlay {
            push_overlay(list, overlay, opts.overlay_font_px);
        }
    }
}

/// Everything the static layers are drawn from, as bits: two equal keys give the same
/// road picture (the view and the geometry, widths and line types of every lane).
pub fn road_key(network: &RoadNetwork, vp: &Viewport, opts: &RenderOptions, key: &mut Vec<u64>) {
    key.clear();
    key.extend([
        vp.center_m.x.to_bits(),
        vp.center_m.y.to_bits(),
        vp.scale_px_per_m.to_bits(),
        opts.arc_step_m.to_bits(),
    ]);
    key.push((vp.width_px as u64) << 32 | vp.height_px as u64);
    for (_, lane) in network.lanes() {
        match lane.geometry {
            LaneGeometry::Straight { start, end } => key.extend([
                0,
                start.x.to_bits(),
                start.y.to_bits(),
                end.x.to_bits(),
                end.y.to_bits(),
            ]),
            LaneGeometry::Circular {
                center,
                radius,
                start_phase,
                end_phase,
                clockwise,
            } => key.extend([
                1 + clockwise as u64,
                center.x.to_bits(),
                center.y.to_bits(),
                radius.to_bits(),
                start_phase.to_bits(),
                end_phase.to_bits(),
            ]),
        }
        key.extend([
            lane.width_m.to_bits(),
            (lane.line_types[0].code() as u64) << 8 | lane.line_types[1].code() as u64,
        ]);
    }
}

/// The text box in the top-left corner.
pub fn push_overlay(list: &mut DisplayList, overlay: &Overlay, size_px: u32) {
    let lines = overlay.lines();
    let gap = (size_px as f64 * OVERLAY_LINE_GAP_FRACTION).round() as i32;
    let line_height = font::text_height_px(size_px) as i32 + gap;
    let text_w = lines
        .iter()
        .map(|l| font::text_width_px(l, size_px))
        .max()
        .unwrap_or(0) as i32;
    let text_h = lines.len() as i32 * line_height - gap;
    let (x, y) = (OVERLAY_MARGIN_PX, OVERLAY_MARGIN_PX);
    list.rect(
        x,
        y,
        (text_w + 2 * OVERLAY_PADDING_PX) as u32,
        (text_h + 2 * OVERLAY_PADDING_PX) as u32,
        color::OVERLAY_FILL,
        Some(color::OVERLAY_BORDER),
    );
    for (i, line) in lines.iter().enumerate() {
        list.text(
            line,
            x + OVERLAY_PADDING_PX,
            y + OVERLAY_PADDING_PX + i as i32 * line_height,
            size_px,
            color::TEXT,
        );
    }
}
