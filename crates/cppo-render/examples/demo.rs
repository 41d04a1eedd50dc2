//! Renders the synthetic demo episode: `cargo run -p cppo-render --example demo -- OUT_DIR`
//! writes frame.png, closeup.png, frame.svg, episode.gif, panels.png and panels.svg.

#[path = "../tests/support/synthetic_episode.rs"]
mod synthetic_episode;

use cppo_render::{
    render_png, render_svg, save_panels_png, save_panels_svg, timestep_captions, GifEncoder,
    GifOptions, PanelOptions, RenderOptions,
};
use cppo_sim::road::network::RoadNetwork;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/render-demo".into()),
    );
    std::fs::create_dir_all(&out)?;
    let network = RoadNetwork::intersection(2);
    let scenes = synthetic_episode::episode(&network, 100);
    let opts = RenderOptions::default();
    cppo_render::write_atomic(&out.join("frame.png"), &render_png(&scenes[40], &opts)?)?;
    cppo_render::write_atomic(
        &out.join("frame.svg"),
        render_svg(&scenes[40], &opts)?.as_bytes(),
    )?;
    let closeup = RenderOptions {
        scale_px_per_m: 12.0,
        follow_ego: true,
        ..opts.clone()
    };
    cppo_render::write_atomic(
        &out.join("closeup.png"),
        &render_png(&scenes[60], &closeup)?,
    )?;
    let mut gif = GifEncoder::new(
        &opts,
        &GifOptions {
            frame_delay_ms: 67,
            ..Default::default()
        },
    )?;
    for scene in &scenes {
        gif.push_scene(scene)?;
    }
    gif.finish_to_file(&out.join("episode.gif"))?;
    let steps = [5, 25, 35, 55];
    let picked: Vec<_> = steps.iter().map(|&s| scenes[s].clone()).collect();
    let captions = timestep_captions(&steps);
    save_panels_png(
        &picked,
        &captions,
        &opts,
        &PanelOptions::default(),
        &out.join("panels.png"),
    )?;
    save_panels_svg(
        &picked,
        &captions,
        &opts,
        &PanelOptions::default(),
        &out.join("panels.svg"),
    )?;
    println!("wrote {}", out.display());
    Ok(())
}
