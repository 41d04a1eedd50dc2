//! Errors of the rendering crate. Bad input is reported, never panicked on.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A field of an options struct is out of range.
    #[error("invalid option `{options}.{field}`: expected {expected}, got {got}")]
    InvalidOption {
        options: &'static str,
        field: &'static str,
        expected: &'static str,
        got: String,
    },
    /// A scene holds a value that cannot be drawn (a non-finite position, a lane index
    /// the network does not have, ...).
    #[error("invalid scene: `{field}`: expected {expected}, got {got}")]
    InvalidScene {
        field: String,
        expected: &'static str,
        got: String,
    },
    /// `render_panels` got a different number of captions than scenes.
    #[error(
        "panel figure: {scenes} scenes but {captions} captions (expected one caption per scene)"
    )]
    CaptionCount { scenes: usize, captions: usize },
    /// `render_panels` got no scene at all.
    #[error("panel figure: expected at least one scene, got none")]
    NoPanels,
    /// An RGBA frame handed to the GIF encoder has the wrong size.
    #[error("GIF frame: expected {expected} bytes ({width}x{height} RGBA), got {got}")]
    FrameSize {
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },
    #[error("PNG encoding failed: {0}")]
    Png(String),
    #[error("GIF encoding failed: {0}")]
    Gif(#[from] gif::EncodingError),
    #[error("could not write `{path}`: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, RenderError>;
