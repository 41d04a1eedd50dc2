//! Rendering speed on an episode-sized sequence: 100 frames of the synthetic two-lane
//! episode at 600 × 600. Run with `cargo bench -p cppo-render --bench render`.
//! Target: a whole episode (60–200 frames) to GIF well under a second.

#[path = "../tests/support/synthetic_episode.rs"]
mod synthetic_episode;

use cppo_render::{render_png, render_svg, FrameRenderer, GifEncoder, GifOptions, RenderOptions};
use cppo_sim::road::network::RoadNetwork;
use std::time::Instant;

const FRAMES: usize = 100;
const REPEATS: usize = 3;

/// Best wall time (ms) of `REPEATS` runs of `f`, which returns a byte count to keep the
/// work observable.
fn best_ms(mut f: impl FnMut() -> usize) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut bytes = 0;
    for _ in 0..REPEATS {
        let start = Instant::now();
        bytes = std::hint::black_box(f());
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
    }
    (best, bytes)
}

fn main() {
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, FRAMES);
    let opts = RenderOptions::default();
    let report = |name: &str, (ms, bytes): (f64, usize)| {
        println!(
            "{name:<28} {:>8.2} ms/frame {:>9.1} ms total ({FRAMES} frames) {:>10} bytes",
            ms / FRAMES as f64,
            ms,
            bytes
        );
    };
    report(
        "raster only (FrameRenderer)",
        best_ms(|| {
            let mut renderer = FrameRenderer::new(&opts).unwrap();
            scenes
                .iter()
                .map(|s| renderer.render(s).unwrap().data()[0] as usize)
                .sum()
        }),
    );
    report(
        "episode to GIF",
        best_ms(|| {
            let mut gif = GifEncoder::new(&opts, &GifOptions::default()).unwrap();
            for s in &scenes {
                gif.push_scene(s).unwrap();
            }
            gif.finish().unwrap().len()
        }),
    );
    report(
        "PNG per frame",
        best_ms(|| {
            scenes
                .iter()
                .map(|s| render_png(s, &opts).unwrap().len())
                .sum()
        }),
    );
    report(
        "SVG per frame",
        best_ms(|| {
            scenes
                .iter()
                .map(|s| render_svg(s, &opts).unwrap().len())
                .sum()
        }),
    );
}
