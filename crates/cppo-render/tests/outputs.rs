//! PNG, GIF, SVG and panel outputs: determinism, frame counts, decodability, edge cases
//! and error reporting.

#[path = "support/synthetic_episode.rs"]
mod synthetic_episode;

use cppo_render::gif_encoder::render_gif;
use cppo_render::{color, font, legend};
use cppo_render::{
    render_panels, render_panels_svg, render_png, render_rgba, render_svg, timestep_captions,
    GifEncoder, GifOptions, PanelOptions, RenderError, RenderOptions, Role, Scene, VehicleSprite,
};
use cppo_sim::math::Vec2;
use cppo_sim::road::network::{LaneIndex, NodeId, RoadNetwork};

fn small() -> RenderOptions {
    RenderOptions {
        width_px: 200,
        height_px: 160,
        scale_px_per_m: 2.0,
        ..Default::default()
    }
}

/// Decodes a GIF into full RGB canvases, one per frame (frames drawn onto the canvas
/// as the encoder's `Keep` disposal says), plus the loop setting.
fn decode_gif(bytes: &[u8]) -> (u16, u16, Vec<Vec<u8>>, gif::Repeat, Vec<u16>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(bytes).unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    let palette = decoder.global_palette().unwrap().to_vec();
    let mut canvas = vec![0u8; w as usize * h as usize * 3];
    let mut frames = Vec::new();
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.dispose, gif::DisposalMethod::Keep);
        for row in 0..frame.height as usize {
            for col in 0..frame.width as usize {
                let index = frame.buffer[row * frame.width as usize + col];
                if Some(index) == frame.transparent {
                    continue;
                }
                let index = index as usize;
                let k = ((frame.top as usize + row) * w as usize + frame.left as usize + col) * 3;
                canvas[k..k + 3].copy_from_slice(&palette[index * 3..index * 3 + 3]);
            }
        }
        delays.push(frame.delay);
        frames.push(canvas.clone());
    }
    (w, h, frames, decoder.repeat(), delays)
}

#[test]
fn same_scene_gives_identical_bytes() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 30);
    let opts = RenderOptions::default();
    assert_eq!(
        render_png(&scenes[20], &opts).unwrap(),
        render_png(&scenes[20], &opts).unwrap()
    );
    assert_eq!(
        render_svg(&scenes[20], &opts).unwrap(),
        render_svg(&scenes[20], &opts).unwrap()
    );
    let gif_opts = GifOptions::default();
    assert_eq!(
        render_gif(&scenes, &small(), &gif_opts).unwrap(),
        render_gif(&scenes, &small(), &gif_opts).unwrap()
    );
    // And a different frame is a different picture.
    assert_ne!(
        render_png(&scenes[20], &opts).unwrap(),
        render_png(&scenes[21], &opts).unwrap()
    );
    assert_ne!(
        render_svg(&scenes[20], &opts).unwrap(),
        render_svg(&scenes[21], &opts).unwrap()
    );
}

#[test]
fn png_decodes_to_the_rgba_frame() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 10);
    let opts = small();
    let png = render_png(&scenes[5], &opts).unwrap();
    let decoded = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (200, 160));
    assert_eq!(decoded.data(), &render_rgba(&scenes[5], &opts).unwrap()[..]);
}

#[test]
fn gif_has_one_frame_per_scene_and_matches_the_frames() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 12);
    let opts = small();
    let gif_opts = GifOptions {
        frame_delay_ms: 70,
        last_frame_delay_ms: 2000,
        loop_forever: true,
    };
    let mut encoder = GifEncoder::new(&opts, &gif_opts).unwrap();
    for scene in &scenes {
        encoder.push_scene(scene).unwrap();
    }
    // An unchanged frame is still a frame.
    encoder.push_scene(&scenes[11]).unwrap();
    assert_eq!(encoder.frame_count(), 13);
    let bytes = encoder.finish().unwrap();
    let (w, h, frames, repeat, delays) = decode_gif(&bytes);
    assert_eq!((w, h), (200, 160));
    assert_eq!(frames.len(), 13);
    assert_eq!(repeat, gif::Repeat::Infinite);
    assert_eq!(delays[0], 7);
    assert_eq!(delays[12], 200);
    let palette_colors = color::exact_frame_colors();
    for (k, scene) in scenes
        .iter()
        .chain(std::iter::once(&scenes[11]))
        .enumerate()
    {
        let rgba = render_rgba(scene, &opts).unwrap();
        let mut exact = 0;
        for (i, px) in rgba.chunks_exact(4).enumerate() {
            let got = &frames[k][i * 3..i * 3 + 3];
            // Drawing colours come out exactly; anti-aliased mixtures within the palette step.
            let is_exact = palette_colors.iter().any(|c| [c.r, c.g, c.b] == px[..3]);
            if is_exact {
                assert_eq!(got, &px[..3], "frame {k} pixel {i}");
                exact += 1;
            } else {
                for c in 0..3 {
                    assert!(
                        (got[c] as i32 - px[c] as i32).abs() <= 40,
                        "frame {k} pixel {i}: {got:?} vs {px:?}"
                    );
                }
            }
        }
        assert!(
            exact * 10 > rgba.len() / 4 * 9,
            "frame {k}: only {exact} exact pixels"
        );
    }
}

#[test]
fn gif_plays_once_when_asked_and_rejects_wrong_sized_frames() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 2);
    let bytes = render_gif(
        &scenes,
        &small(),
        &GifOptions {
            loop_forever: false,
            ..Default::default()
        },
    )
    .unwrap();
    let (_, _, frames, repeat, _) = decode_gif(&bytes);
    assert_eq!(frames.len(), 2);
    assert_eq!(repeat, gif::Repeat::Finite(0));
    let mut encoder = GifEncoder::new(&small(), &GifOptions::default()).unwrap();
    let err = encoder.push_rgba(&[0u8; 12]).unwrap_err();
    assert!(
        matches!(
            err,
            RenderError::FrameSize {
                expected: 128_000,
                got: 12,
                ..
            }
        ),
        "{err}"
    );
    encoder
        .push_rgba(&render_rgba(&scenes[0], &small()).unwrap())
        .unwrap();
    assert_eq!(encoder.frame_count(), 1);
}

#[test]
fn gif_file_is_written_atomically() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 3);
    let dir = std::env::temp_dir().join(format!("cppo-render-gif-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("episode.gif");
    let mut encoder = GifEncoder::new(&small(), &GifOptions::default()).unwrap();
    for scene in &scenes {
        encoder.push_scene(scene).unwrap();
    }
    encoder.finish_to_file(&path).unwrap();
    let (_, _, frames, _, _) = decode_gif(&std::fs::read(&path).unwrap());
    assert_eq!(frames.len(), 3);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no temporary file left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_road_and_twenty_vehicles_both_render() {
    let network = RoadNetwork::intersection(2);
    let opts = RenderOptions::default();
    let empty = Scene::new(&network);
    let rgba = render_rgba(&empty, &opts).unwrap();
    assert_eq!(rgba.len(), 600 * 600 * 4);
    let count = |rgba: &[u8], c: color::Rgba| {
        rgba.chunks_exact(4)
            .filter(|p| p[..3] == [c.r, c.g, c.b])
            .count()
    };
    assert_eq!(count(&rgba, color::EGO), 0);
    assert_eq!(count(&rgba, color::OTHER), 0);
    assert!(count(&rgba, color::ROAD) > 50_000);
    assert!(count(&rgba, color::BACKGROUND) > 100_000);
    assert!(render_svg(&empty, &opts).unwrap().contains("</svg>"));

    // Twenty vehicles spread over the inbound lanes, one of them the ego.
    let mut crowded = Scene::new(&network);
    let inbound: Vec<_> = network
        .lanes()
        .filter(|(i, _)| network.node_name(i.from).starts_with('o'))
        .map(|(_, l)| l)
        .collect();
    for k in 0..20u32 {
        let lane = inbound[k as usize % inbound.len()];
        let s = 60.0 + 12.0 * (k as usize / inbound.len()) as f64;
        let role = if k == 0 { Role::Ego } else { Role::Other };
        crowded.vehicles.push(VehicleSprite::new(
            k,
            role,
            lane.position(s, 0.0),
            lane.heading_at(s),
        ));
    }
    let rgba = render_rgba(&crowded, &opts).unwrap();
    let vp = cppo_render::viewport_for(&crowded, &opts);
    for v in &crowded.vehicles {
        // The rear half of every body shows its colour.
        let rear = v.position - 1.5 * Vec2::from_heading(v.heading_rad);
        let (x, y) = vp.pixel_of(rear).unwrap();
        let k = (y as usize * 600 + x as usize) * 4;
        let want = if v.role == Role::Ego {
            color::EGO
        } else {
            color::OTHER
        };
        assert_eq!(
            &rgba[k..k + 3],
            &[want.r, want.g, want.b],
            "vehicle {}",
            v.id
        );
    }
    let svg = render_svg(&crowded, &opts).unwrap();
    assert_eq!(
        svg.matches(&format!("fill=\"{}\"", color::OTHER.hex()))
            .count(),
        19
    );
    assert_eq!(
        svg.matches(&format!("fill=\"{}\"", color::EGO.hex()))
            .count(),
        1
    );
}

#[test]
fn panels_make_one_captioned_row() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 60);
    let steps = [5, 25, 35, 55];
    let picked: Vec<Scene> = steps.iter().map(|&s| scenes[s].clone()).collect();
    let captions = timestep_captions(&steps);
    let opts = small();
    let panel = PanelOptions::default();
    let png = render_panels(&picked, &captions, &opts, &panel).unwrap();
    assert_eq!(
        png,
        render_panels(&picked, &captions, &opts, &panel).unwrap()
    );
    let figure = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!(figure.width(), 4 * 200 + 5 * 12);
    let caption_h = font::text_height_px(panel.caption_font_px) as usize;
    let legend_font = legend::fitted_font_px(figure.width(), panel.caption_font_px * 4 / 5, 6);
    let legend_h = legend::legend_height_px(legend_font) as usize;
    assert_eq!(
        figure.height() as usize,
        2 * 12 + 160 + 8 + caption_h + 8 + legend_h
    );
    // Each panel is the frame itself, pixel for pixel.
    let frame = render_rgba(&picked[2], &opts).unwrap();
    let x0 = 12 + 2 * (200 + 12);
    for row in [0usize, 80, 159] {
        let fig_k = ((12 + row) * figure.width() as usize + x0) * 4;
        assert_eq!(
            &figure.data()[fig_k..fig_k + 200 * 4],
            &frame[row * 800..row * 800 + 800]
        );
    }
    // Caption text sits below each panel.
    let text = color::TEXT;
    let caption_rows = (12 + 160 + 8)..(12 + 160 + 8 + caption_h);
    for p in 0..4 {
        let xs = (12 + p * 212)..(12 + p * 212 + 200);
        let ink = caption_rows
            .clone()
            .flat_map(|y| xs.clone().map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let k = (y * figure.width() as usize + x) * 4;
                figure.data()[k..k + 3] == [text.r, text.g, text.b]
            });
        assert!(ink.count() > 100, "panel {p} has no caption");
    }
    let svg = render_panels_svg(&picked, &captions, &opts, &panel).unwrap();
    assert_eq!(svg.matches("<svg x=").count(), 4);
    assert!(svg.contains(">(c) Timestep t=35</text>"));
    assert!(svg.contains(">ego vehicle</text>") && svg.contains(">crashed</text>"));
}

#[test]
fn panel_legend_shows_every_colour_and_can_be_left_out() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 10);
    let steps = [1, 3, 6, 9];
    let picked: Vec<Scene> = steps.iter().map(|&s| scenes[s].clone()).collect();
    let captions = timestep_captions(&steps);
    let opts = small();
    let panel = PanelOptions::default();
    let png = render_panels(&picked, &captions, &opts, &panel).unwrap();
    let figure = tiny_skia::Pixmap::decode_png(&png).unwrap();
    let legend_top = 12 + 160 + 8 + font::text_height_px(panel.caption_font_px) as usize + 8;
    let w = figure.width() as usize;
    let legend_rows: Vec<&[u8]> = (legend_top..figure.height() as usize - 12)
        .flat_map(|y| (0..w).map(move |x| (y * w + x) * 4))
        .map(|k| &figure.data()[k..k + 3])
        .collect();
    for c in [
        color::EGO,
        color::OTHER,
        color::CRASHED,
        color::GOAL,
        color::TEXT,
    ] {
        let n = legend_rows
            .iter()
            .filter(|p| **p == [c.r, c.g, c.b])
            .count();
        assert!(n >= 5, "legend has {n} pixels of {c:?}");
    }
    let bare = PanelOptions {
        legend: false,
        ..panel
    };
    let png = render_panels(&picked, &captions, &opts, &bare).unwrap();
    let plain = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!(plain.height() as usize, legend_top - 8 + 12);
    let svg = render_panels_svg(&picked, &captions, &opts, &bare).unwrap();
    assert!(!svg.contains("ego vehicle"));
}

#[test]
fn bad_input_is_reported_not_panicked_on() {
    let network = RoadNetwork::intersection(2);
    let mut scene = Scene::new(&network);
    scene.vehicles.push(VehicleSprite::new(
        0,
        Role::Other,
        Vec2::new(f64::NAN, 0.0),
        0.0,
    ));
    let err = render_png(&scene, &RenderOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("vehicles[0].position"), "{err}");

    let mut scene = Scene::new(&network);
    scene.goal_lane = Some(LaneIndex {
        from: NodeId(900),
        to: NodeId(901),
        id: 0,
    });
    let err = render_svg(&scene, &RenderOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("goal_lane"), "{err}");

    let scene = Scene::new(&network);
    let err = render_png(
        &scene,
        &RenderOptions {
            width_px: 0,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("RenderOptions.width_px"), "{err}");

    let err = render_panels(
        &[scene.clone(), scene.clone()],
        &["only one".to_string()],
        &small(),
        &PanelOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            RenderError::CaptionCount {
                scenes: 2,
                captions: 1
            }
        ),
        "{err}"
    );
    let err = render_panels(&[], &[], &small(), &PanelOptions::default()).unwrap_err();
    assert!(matches!(err, RenderError::NoPanels), "{err}");
    let err = GifEncoder::new(
        &small(),
        &GifOptions {
            last_frame_delay_ms: 1_000_000,
            ..Default::default()
        },
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("last_frame_delay_ms"), "{err}");
}

#[test]
fn cached_road_gives_the_same_pixels_as_one_pass_drawing() {
    let two = RoadNetwork::intersection(2);
    let one = RoadNetwork::intersection(1);
    let two_lane = synthetic_episode::episode(&two, 8);
    let mut renderer = cppo_render::FrameRenderer::new(&small()).unwrap();
    let one_pass = |scene: &Scene, opts: &RenderOptions| {
        let mut list = cppo_render::display_list::DisplayList::default();
        cppo_render::frame::build_frame(scene, opts, &mut list).unwrap();
        let mut pixmap = tiny_skia::Pixmap::new(opts.width_px, opts.height_px).unwrap();
        cppo_render::raster::draw_list(&mut pixmap, &list);
        pixmap.data().to_vec()
    };
    // Same network frame after frame, then another network, then back.
    let empty_one = Scene::new(&one);
    for scene in two_lane
        .iter()
        .take(3)
        .chain([&empty_one])
        .chain(two_lane.iter().skip(3))
    {
        assert_eq!(
            renderer.render(scene).unwrap().data(),
            &one_pass(scene, &small())[..]
        );
    }
    // A moving view (following the ego) redraws the road every frame.
    let follow = RenderOptions {
        follow_ego: true,
        ..small()
    };
    let mut renderer = cppo_render::FrameRenderer::new(&follow).unwrap();
    for scene in &two_lane {
        assert_eq!(
            renderer.render(scene).unwrap().data(),
            &one_pass(scene, &follow)[..]
        );
    }
}
