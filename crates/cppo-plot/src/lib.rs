//! Paper-style figures for the CPPO reproduction: Savitzky–Golay-smoothed reward curves with
//! curriculum stage switches (and an optional panel zoomed on the first episodes), and
//! success-rate plots with interval bars on an axis fitted to the data.
//!
//! A leaf crate: callers pass plain data. Figures are written as PNG and SVG, atomically and
//! byte-for-byte deterministically. Text is drawn with DejaVu Sans compiled into the binary,
//! so no system font or fontconfig is needed.
//!
//! ```
//! use cppo_plot::{plot_curves_svg_string, savgol_filter, CurveOptions, Series};
//!
//! let rewards: Vec<f64> = (0..100).map(|e| (e as f64 / 20.0).tanh() + 0.1 * (e % 3) as f64).collect();
//! let smoothed = savgol_filter(&rewards, 11, 3)?;
//! let series = [Series {
//!     name: "CPPO".into(),
//!     x: (0..100).map(f64::from).collect(),
//!     y: smoothed,
//!     band: None,
//! }];
//! let opts = CurveOptions {
//!     x_label: "Episode".into(),
//!     y_label: "Episode reward".into(),
//!     vertical_markers: vec![(40.0, "stage 2".into())],
//!     ..CurveOptions::default()
//! };
//! let svg = plot_curves_svg_string(&series, &opts)?;
//! assert!(svg.contains("stage 2"));
//! # Ok::<(), cppo_plot::PlotError>(())
//! ```

mod atomic_write;
mod baseline_fix;
mod curves;
mod error;
mod figure;
mod font;
mod marker;
mod palette;
mod png_encode;
mod rates;
mod savgol;

pub use curves::{
    plot_curves, plot_curves_png_bytes, plot_curves_svg_string, CurveOptions, Series, ZoomPanel,
};
pub use error::{PlotError, Result};
pub use figure::{DEFAULT_HEIGHT_PX, DEFAULT_WIDTH_PX, MAX_SIDE_PX, MIN_HEIGHT_PX, MIN_WIDTH_PX};
pub use marker::MarkerShape;
pub use palette::{series_color, SERIES_COLORS};
pub use plotters::style::RGBColor;
pub use rates::{
    fit_rate_axis, plot_rates, plot_rates_png_bytes, plot_rates_svg_string, RateOptions, RateSeries,
};
pub use savgol::{savgol_coefficients, savgol_filter};
