//! What both kinds of figure share: canvas checks, paper-style sizes, rendering one drawing
//! routine to PNG bytes and to an SVG string, tick formatting, axis ranges and legend placement.

use crate::baseline_fix::BaselineCorrected;
use crate::error::{PlotError, Result};
use crate::font::{self, FONT_FAMILY};
use crate::palette::{BACKGROUND, INK};
use crate::png_encode::encode_rgb_png;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::TextStyle;
use std::path::Path;

/// Smallest canvas on which labels, ticks and legend still fit (pixels).
pub const MIN_WIDTH_PX: u32 = 320;
/// Smallest canvas height (pixels).
pub const MIN_HEIGHT_PX: u32 = 200;
/// Largest canvas side (pixels); keeps the RGB buffer below ~200 MB.
pub const MAX_SIDE_PX: u32 = 8192;

/// Default canvas width (pixels).
pub const DEFAULT_WIDTH_PX: u32 = 1000;
/// Default canvas height (pixels).
pub const DEFAULT_HEIGHT_PX: u32 = 600;

/// Checks the canvas size, naming the options struct in the message.
pub fn validate_canvas(options: &str, width_px: u32, height_px: u32) -> Result<()> {
    let bad = |field: &str, value: u32, min: u32| {
        PlotError::InvalidOptions(format!(
            "{options}.{field} = {value} px, expected {min}..={MAX_SIDE_PX}"
        ))
    };
    if !(MIN_WIDTH_PX..=MAX_SIDE_PX).contains(&width_px) {
        return Err(bad("width_px", width_px, MIN_WIDTH_PX));
    }
    if !(MIN_HEIGHT_PX..=MAX_SIDE_PX).contains(&height_px) {
        return Err(bad("height_px", height_px, MIN_HEIGHT_PX));
    }
    Ok(())
}

/// Rejects NaN and infinities, naming the series, field and index.
pub fn check_finite(series_kind: &str, name: &str, field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(PlotError::InvalidData(format!(
            "{series_kind} '{name}': {field}[{i}] = {}, expected a finite number",
            values[i]
        ))),
        None => Ok(()),
    }
}

/// Rejects a field whose length differs from `x`.
pub fn check_len(
    series_kind: &str,
    name: &str,
    field: &str,
    len: usize,
    x_len: usize,
) -> Result<()> {
    if len == x_len {
        Ok(())
    } else {
        Err(PlotError::InvalidData(format!(
            "{series_kind} '{name}': {field} has {len} values but x has {x_len}"
        )))
    }
}

/// Pixel sizes of a figure, scaled from the 1000 × 600 design so text stays proportionate.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub width_px: u32,
    pub height_px: u32,
    scale: f64,
}

impl Layout {
    pub fn new(width_px: u32, height_px: u32) -> Self {
        let scale = (f64::from(width_px) / f64::from(DEFAULT_WIDTH_PX))
            .min(f64::from(height_px) / f64::from(DEFAULT_HEIGHT_PX));
        Self {
            width_px,
            height_px,
            scale,
        }
    }

    /// The same sizes for a part of the canvas `width_px` wide (one panel of several).
    pub fn with_width(&self, width_px: u32) -> Self {
        Self { width_px, ..*self }
    }

    /// `design_px` at the 1000 × 600 design, scaled to this canvas (at least 1).
    pub fn px(&self, design_px: f64) -> i32 {
        ((design_px * self.scale).round() as i32).max(1)
    }

    pub fn px_u32(&self, design_px: f64) -> u32 {
        self.px(design_px) as u32
    }

    pub fn text(&self, design_px: f64) -> TextStyle<'static> {
        (FONT_FAMILY, f64::from(self.px(design_px)))
            .into_font()
            .color(&INK)
    }

    pub fn title_font(&self) -> TextStyle<'static> {
        self.text(26.0)
    }
    pub fn axis_label_font(&self) -> TextStyle<'static> {
        self.text(22.0)
    }
    pub fn tick_font(&self) -> TextStyle<'static> {
        self.text(18.0)
    }
    pub fn legend_font(&self) -> TextStyle<'static> {
        self.text(18.0)
    }
    pub fn annotation_font(&self) -> TextStyle<'static> {
        self.text(16.0)
    }
    pub fn margin(&self) -> u32 {
        self.px_u32(14.0)
    }
    pub fn margin_right(&self) -> u32 {
        self.px_u32(34.0)
    }
    pub fn x_label_area(&self) -> u32 {
        self.px_u32(62.0)
    }
    /// Design width reserved beside the plot before the tick labels are known (legend
    /// placement only).
    fn y_label_area_estimate(&self) -> u32 {
        self.px_u32(80.0)
    }

    /// Width of the y label area: the widest of `ticks` (formatted like the axis), the tick
    /// mark and gap, and the rotated axis label if there is one. Needs the font registered.
    pub fn y_label_area(&self, ticks: &[f64], has_axis_label: bool) -> u32 {
        let font = self.tick_font();
        let widest = ticks
            .iter()
            .filter_map(|t| font.font.box_size(&format_tick(*t)).ok())
            .map(|(w, _)| w)
            .max()
            .unwrap_or(0);
        let axis_label = if has_axis_label { self.px_u32(34.0) } else { 0 };
        widest + self.px_u32(16.0) + axis_label
    }
    pub fn line_width(&self) -> u32 {
        self.px_u32(2.5)
    }

    /// Rough plotting-area size (pixels) for legend placement, before plotters lays it out.
    fn plot_area_px(&self, has_title: bool) -> (f64, f64) {
        let title = if has_title {
            2.0 * self.px(26.0) as f64
        } else {
            0.0
        };
        let w = f64::from(self.width_px)
            - f64::from(self.y_label_area_estimate() + self.margin() + self.margin_right());
        let h =
            f64::from(self.height_px) - f64::from(self.x_label_area() + 2 * self.margin()) - title;
        (w.max(1.0), h.max(1.0))
    }
}

/// Renders `draw` onto an RGB canvas and encodes it as PNG.
pub fn render_png(
    layout: &Layout,
    draw: impl FnOnce(&DrawingArea<BaselineCorrected<BitMapBackend<'_>>, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    font::ensure_registered()?;
    let (w, h) = (layout.width_px, layout.height_px);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root =
            BaselineCorrected(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area();
        root.fill(&BACKGROUND).map_err(draw_error)?;
        draw(&root)?;
        root.present().map_err(draw_error)?;
    }
    encode_rgb_png(&rgb, w, h)
}

/// Renders `draw` as an SVG document.
pub fn render_svg(
    layout: &Layout,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>,
) -> Result<String> {
    font::ensure_registered()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (layout.width_px, layout.height_px))
            .into_drawing_area();
        root.fill(&BACKGROUND).map_err(draw_error)?;
        draw(&root)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// Writes both renderings; nothing is written unless both rendered.
pub fn write_pair(png_path: &Path, png: &[u8], svg_path: &Path, svg: &str) -> Result<()> {
    crate::atomic_write::write_atomic(png_path, png)?;
    crate::atomic_write::write_atomic(svg_path, svg.as_bytes())
}

pub fn draw_error<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Tick text: integers without a decimal point, other values with at most four decimals,
/// very large or very small magnitudes in scientific notation (`1.5e7`).
pub fn format_tick(value: f64) -> String {
    const SCIENTIFIC_ABOVE: f64 = 1e6;
    const SCIENTIFIC_BELOW: f64 = 1e-4;
    let magnitude = value.abs();
    if magnitude >= SCIENTIFIC_ABOVE || (magnitude > 0.0 && magnitude < SCIENTIFIC_BELOW) {
        let text = format!("{value:.3e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let rounded = value.round();
    if (value - rounded).abs() <= 1e-9 * magnitude.max(1.0) {
        // `+ 0.0` turns -0 into 0.
        return format!("{:.0}", rounded + 0.0);
    }
    let text = format!("{value:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// Largest magnitude an axis may reach; beyond it plotters' tick search overflows.
pub const MAX_ABS_VALUE: f64 = 1e100;
/// Smallest span an axis resolves; narrower data is drawn as flat.
const MIN_SPAN: f64 = 1e-100;
/// Spans below this fraction of the values' magnitude are rounding noise: drawn as flat.
const MIN_RELATIVE_SPAN: f64 = 1e-9;

/// Rejects data too large for an axis, naming what it is.
pub fn check_magnitude(what: &str, lo: f64, hi: f64) -> Result<()> {
    let magnitude = lo.abs().max(hi.abs());
    if magnitude > MAX_ABS_VALUE {
        return Err(PlotError::InvalidData(format!(
            "{what} reach {magnitude:e}, beyond the plottable ±{MAX_ABS_VALUE:e}"
        )));
    }
    Ok(())
}

/// Whether an axis of `span` around values of `magnitude` can be drawn with distinct ticks.
pub fn is_resolvable_span(span: f64, magnitude: f64) -> bool {
    span.is_finite() && span > MIN_SPAN && span > magnitude * MIN_RELATIVE_SPAN
}

/// Width an axis opens to around (numerically) coinciding values of `magnitude`.
pub fn flat_half_width(magnitude: f64) -> f64 {
    (magnitude * 0.05).max(1.0)
}

/// `[lo, hi]` widened by `fraction` of its span on both sides; a (numerically) zero span
/// opens to ±5 % of the value, at least ±1.
pub fn padded_range(lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    let span = hi - lo;
    let magnitude = lo.abs().max(hi.abs());
    if !is_resolvable_span(span, magnitude) {
        let mid = 0.5 * (lo + hi);
        let half = flat_half_width(magnitude);
        return (mid - half, mid + half);
    }
    (lo - span * fraction, hi + span * fraction)
}

/// Minimum and maximum of all values (callers guarantee at least one finite value).
pub fn min_max<'a>(values: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        })
}

/// What the legend must avoid, in axis fractions (0..1, y up).
#[derive(Debug, Default)]
pub struct Occupancy {
    points: Vec<(f64, f64)>,
}

impl Occupancy {
    /// Adds a polyline, sampled densely so that segments crossing a corner count.
    pub fn add_polyline(&mut self, xy: impl IntoIterator<Item = (f64, f64)>) {
        const SAMPLES_PER_SEGMENT: usize = 16;
        let mut previous: Option<(f64, f64)> = None;
        for (x, y) in xy {
            if let Some((px, py)) = previous {
                for k in 1..=SAMPLES_PER_SEGMENT {
                    let t = k as f64 / SAMPLES_PER_SEGMENT as f64;
                    self.points.push((px + (x - px) * t, py + (y - py) * t));
                }
            } else {
                self.points.push((x, y));
            }
            previous = Some((x, y));
        }
    }

    pub fn add_point(&mut self, x: f64, y: f64) {
        self.points.push((x, y));
    }

    /// The corner whose legend-sized box covers the fewest points; ties go to the first of
    /// upper right, upper left, lower right, lower left.
    pub fn best_legend_corner(
        &self,
        layout: &Layout,
        has_title: bool,
        entries: &[&str],
    ) -> SeriesLabelPosition {
        let (plot_w, plot_h) = layout.plot_area_px(has_title);
        let font_px = f64::from(layout.px(18.0));
        let longest = entries.iter().map(|e| e.chars().count()).max().unwrap_or(0) as f64;
        // DejaVu Sans averages about 0.6 em per character; the fixed part covers the swatch,
        // the box padding, the legend's margin to the frame and some clearance.
        let box_w = ((longest * 0.6 * font_px + f64::from(layout.px(90.0))) / plot_w).min(1.0);
        let box_h =
            ((entries.len() as f64 * 1.4 * font_px + f64::from(layout.px(55.0))) / plot_h).min(1.0);
        let corners = [
            (
                SeriesLabelPosition::UpperRight,
                (1.0 - box_w, 1.0),
                (1.0 - box_h, 1.0),
            ),
            (
                SeriesLabelPosition::UpperLeft,
                (0.0, box_w),
                (1.0 - box_h, 1.0),
            ),
            (
                SeriesLabelPosition::LowerRight,
                (1.0 - box_w, 1.0),
                (0.0, box_h),
            ),
            (SeriesLabelPosition::LowerLeft, (0.0, box_w), (0.0, box_h)),
        ];
        let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
        for (position, (x0, x1), (y0, y1)) in corners {
            let covered = self
                .points
                .iter()
                .filter(|(x, y)| *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1)
                .count();
            if covered < best.1 {
                best = (position, covered);
            }
        }
        best.0
    }
}

/// The tick values plotters will label on a linear axis `[lo, hi]` asked for `count` labels.
pub fn axis_ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    use plotters::coord::ranged1d::{BoldPoints, Ranged};
    use plotters::coord::types::RangedCoordf64;
    RangedCoordf64::from(lo..hi).key_points(BoldPoints(count))
}

/// Axis fraction of `v` in `[lo, hi]`.
pub fn fraction(v: f64, lo: f64, hi: f64) -> f64 {
    (v - lo) / (hi - lo)
}

/// Draws a thin frame around the plotting area (plotters draws only the left and bottom axes).
pub fn draw_frame<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    area: &DrawingArea<DB, CT>,
) -> Result<()> {
    let frame = area.strip_coord_spec();
    let (w, h) = frame.dim_in_pixel();
    frame
        .draw(&Rectangle::new(
            [(0, 0), (w as i32 - 1, h as i32 - 1)],
            INK.stroke_width(1),
        ))
        .map_err(draw_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_like_a_paper() {
        assert_eq!(format_tick(1000.0), "1000");
        assert_eq!(format_tick(-0.0), "0");
        assert_eq!(format_tick(0.25), "0.25");
        assert_eq!(format_tick(-2.5), "-2.5");
        assert_eq!(format_tick(0.1 + 0.2), "0.3");
        assert_eq!(format_tick(15_000_000.0), "1.5e7");
        assert_eq!(format_tick(-2.5e-7), "-2.5e-7");
        assert_eq!(format_tick(999_999.0), "999999");
        assert_eq!(format_tick(-0.00001), "-1e-5");
    }

    #[test]
    fn degenerate_ranges_open_up() {
        assert_eq!(padded_range(3.0, 3.0, 0.05), (2.0, 4.0));
        let (lo, hi) = padded_range(1.0, 1.0 + 1e-15, 0.05);
        assert!(
            (lo - 0.0).abs() < 1e-12 && (hi - 2.0).abs() < 1e-12,
            "{lo} {hi}"
        );
        assert_eq!(padded_range(1e-300, 2e-300, 0.05), (-1.0, 1.0));
        assert_eq!(padded_range(0.0, 10.0, 0.1), (-1.0, 11.0));
    }

    #[test]
    fn legend_avoids_the_data() {
        let layout = Layout::new(1000, 600);
        let mut rising = Occupancy::default();
        rising.add_polyline([(0.0, 0.0), (1.0, 1.0)]);
        rising.add_polyline([(0.0, 0.05), (0.5, 0.95), (1.0, 1.0)]);
        let corner = rising.best_legend_corner(&layout, true, &["a", "b"]);
        assert!(matches!(
            corner,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));

        let mut falling = Occupancy::default();
        falling.add_polyline([(0.0, 1.0), (1.0, 0.0)]);
        let corner = falling.best_legend_corner(&layout, true, &["a"]);
        assert!(matches!(
            corner,
            SeriesLabelPosition::UpperRight | SeriesLabelPosition::LowerLeft
        ));
    }

    #[test]
    fn canvas_limits_name_the_field() {
        let err = validate_canvas("CurveOptions", 10, 600).unwrap_err();
        assert!(err.to_string().contains("CurveOptions.width_px = 10"));
        assert!(validate_canvas("RateOptions", 1000, 100_000).is_err());
        assert!(validate_canvas("RateOptions", 1000, 600).is_ok());
    }
}
