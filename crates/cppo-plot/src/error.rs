//! The one error type of the crate: every bad input is reported, nothing panics.

use std::path::PathBuf;

/// What went wrong while smoothing, drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Savitzky–Golay window or polynomial order out of range.
    #[error("invalid Savitzky-Golay parameters: {0}")]
    InvalidFilter(String),
    /// Series data that cannot be drawn (names the series and field).
    #[error("invalid plot data: {0}")]
    InvalidData(String),
    /// Figure options that cannot be honoured (names the field).
    #[error("invalid plot options: {0}")]
    InvalidOptions(String),
    /// The output file could not be written.
    #[error("could not write {}: {source}", path.display())]
    Io {
        /// File that was being written.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// plotters reported a drawing failure.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// The embedded font could not be parsed (a build problem, not user input).
    #[error("the embedded DejaVu Sans font could not be registered with plotters")]
    Font,
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, PlotError>;
