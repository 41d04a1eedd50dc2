//! # cppo-render
//!
//! Top-down pictures of intersection episodes, drawn from plain data (a [`Scene`]):
//! lane surfaces, markings by line type, the central box, vehicles as rotated rectangles
//! with a heading cue (ego green, others blue, crashed red, as the paper's Fig. 3), the
//! ego's goal lane in translucent orange with a flag on it, trails and a text overlay in
//! DejaVu Sans (the plots' typeface).
//!
//! Outputs: PNG / RGBA frames ([`render_png`], [`render_rgba`], [`FrameRenderer`]),
//! animated GIF ([`GifEncoder`]), SVG ([`render_svg`]) and one-row multi-panel figures
//! ([`render_panels`], [`render_panels_svg`]). Headless and deterministic: the same input
//! gives the same bytes.
//!
//! A leaf crate: it reads `cppo-sim`'s road types; nothing depends on it but programs.

pub mod atomic_write;
pub mod color;
pub mod display_list;
pub mod error;
pub mod font;
pub mod frame;
pub mod gif_encoder;
pub mod legend;
pub mod options;
pub mod panels;
pub mod raster;
pub mod road_layer;
pub mod scene;
pub mod svg;
pub mod vehicle_layer;
pub mod viewport;

pub use atomic_write::write_atomic;
pub use error::{RenderError, Result};
pub use frame::viewport_for;
pub use gif_encoder::{render_gif, GifEncoder, GifOptions};
pub use options::RenderOptions;
pub use panels::{
    render_panels, render_panels_svg, save_panels_png, save_panels_svg, timestep_captions,
    PanelOptions,
};
pub use raster::{render_png, render_rgba, save_png, FrameRenderer};
pub use scene::{Overlay, Role, Scene, Trail, VehicleSprite};
pub use svg::{render_svg, save_svg};
pub use viewport::Viewport;
