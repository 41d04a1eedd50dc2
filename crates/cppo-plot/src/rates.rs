//! Success rate vs traffic density: one line with markers per method and a vertical interval
//! bar (e.g. a 95 % Wilson interval) at each point. The y axis is fitted to the data (every
//! interval whole, a little margin), so that methods between 93 and 100 % are not squeezed
//! into the top twentieth of a 0–100 % axis.

use crate::error::{PlotError, Result};
use crate::figure::{
    axis_ticks, check_finite, check_len, check_magnitude, draw_error, draw_frame, flat_half_width,
    format_tick, fraction, is_resolvable_span, min_max, render_png, render_svg, validate_canvas,
    write_pair, Layout, Occupancy, DEFAULT_HEIGHT_PX, DEFAULT_WIDTH_PX,
};
use crate::marker::{MarkerShape, PointMarker};
use crate::palette::{series_color, GRID, INK};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Slack allowed when checking `0 <= low <= rate <= high <= 100` (percent), for values that
/// went through a round trip in text.
const RATE_TOLERANCE_PCT: f64 = 1e-9;
/// Widest y axis (percent): a little beyond 0–100 so that markers at the limits stay whole.
const Y_AXIS_LIMITS_PCT: (f64, f64) = (-3.0, 103.0);
/// Margin beyond the lowest and highest interval bound, as a fraction of their span ...
const Y_MARGIN_FRACTION: f64 = 0.08;
/// ... and at least this much (percent), room for a marker's radius at 100 %.
const Y_MIN_MARGIN_PCT: f64 = 1.0;
/// Narrowest y axis (percent): a difference of a fraction of a percent is not blown up to
/// fill the plot.
const Y_MIN_SPAN_PCT: f64 = 5.0;
/// At most this many y ticks (plotters picks round steps below it).
const Y_TICK_COUNT: usize = 7;

/// The y axis (percent) for interval bounds spanning `[low, high]`: the bounds with a
/// margin, at least `Y_MIN_SPAN_PCT` wide (widened downwards first, since rates crowd at
/// 100 %), within −3..103. Every bound lies inside the range.
pub fn fit_rate_axis(low: f64, high: f64) -> (f64, f64) {
    let (limit_lo, limit_hi) = Y_AXIS_LIMITS_PCT;
    let (mut lo, mut hi) = (low.min(high), low.max(high));
    if hi - lo < Y_MIN_SPAN_PCT {
        lo = (hi - Y_MIN_SPAN_PCT).max(0.0);
        hi = lo + Y_MIN_SPAN_PCT;
    }
    let margin = ((hi - lo) * Y_MARGIN_FRACTION).max(Y_MIN_MARGIN_PCT);
    ((lo - margin).max(limit_lo), (hi + margin).min(limit_hi))
}

/// One method's rates with their interval bounds, all in percent.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RateSeries {
    /// Legend text (an empty name leaves the series out of the legend).
    pub name: String,
    /// Abscissae, e.g. the number of surrounding vehicles N_sv.
    pub x: Vec<f64>,
    /// Rate at each x (percent, 0..=100).
    pub rate_pct: Vec<f64>,
    /// Lower interval bound at each x (percent, ≤ rate).
    pub low_pct: Vec<f64>,
    /// Upper interval bound at each x (percent, ≥ rate).
    pub high_pct: Vec<f64>,
}

/// Labels and size of a rate plot.
#[derive(Debug, Clone, PartialEq)]
pub struct RateOptions {
    /// Figure title above the plot (empty: no title). Default empty.
    pub title: String,
    /// Horizontal axis label. Default empty.
    pub x_label: String,
    /// Vertical axis label. Default empty.
    pub y_label: String,
    /// Canvas width in pixels. Default 1000.
    pub width_px: u32,
    /// Canvas height in pixels. Default 600.
    pub height_px: u32,
}

impl Default for RateOptions {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            width_px: DEFAULT_WIDTH_PX,
            height_px: DEFAULT_HEIGHT_PX,
        }
    }
}

impl RateOptions {
    /// Checks the canvas size, naming the bad field.
    pub fn validate(&self) -> Result<()> {
        validate_canvas("RateOptions", self.width_px, self.height_px)
    }
}

impl RateSeries {
    /// Checks lengths, finiteness and `0 <= low <= rate <= high <= 100`, naming the series
    /// and field.
    pub fn validate(&self) -> Result<()> {
        const KIND: &str = "rate series";
        let name = self.name.as_str();
        if self.x.is_empty() {
            return Err(PlotError::InvalidData(format!(
                "{KIND} '{name}' has no points"
            )));
        }
        let n = self.x.len();
        check_len(KIND, name, "rate_pct", self.rate_pct.len(), n)?;
        check_len(KIND, name, "low_pct", self.low_pct.len(), n)?;
        check_len(KIND, name, "high_pct", self.high_pct.len(), n)?;
        check_finite(KIND, name, "x", &self.x)?;
        check_finite(KIND, name, "rate_pct", &self.rate_pct)?;
        check_finite(KIND, name, "low_pct", &self.low_pct)?;
        check_finite(KIND, name, "high_pct", &self.high_pct)?;
        for i in 0..n {
            let (low, rate, high) = (self.low_pct[i], self.rate_pct[i], self.high_pct[i]);
            let t = RATE_TOLERANCE_PCT;
            if !(low >= -t && low <= rate + t && rate <= high + t && high <= 100.0 + t) {
                return Err(PlotError::InvalidData(format!(
                    "{KIND} '{name}' at x = {}: expected 0 <= low_pct <= rate_pct <= high_pct <= 100, \
                     got low {low}, rate {rate}, high {high} (index {i})",
                    self.x[i]
                )));
            }
        }
        Ok(())
    }
}

/// Horizontal layout: the x extent, how many ticks fit the data spacing, and how far apart
/// series are pushed so their interval bars do not hide each other.
struct Axes {
    x: (f64, f64),
    y: (f64, f64),
    tick_count: usize,
    dodge: f64,
}

fn validate_all(series: &[RateSeries], opts: &RateOptions) -> Result<Axes> {
    opts.validate()?;
    if series.is_empty() {
        return Err(PlotError::InvalidData(
            "no rate series to plot (the series list is empty)".into(),
        ));
    }
    for s in series {
        s.validate()?;
    }
    let mut ticks: Vec<f64> = series.iter().flat_map(|s| s.x.iter().copied()).collect();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    let (lo, hi) = min_max(&ticks);
    check_magnitude("x values", lo, hi)?;
    let magnitude = lo.abs().max(hi.abs());
    let spacing = ticks
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    // A single x, or xs too close to tell apart, get an axis of their own size.
    let spacing = if is_resolvable_span(spacing, magnitude) {
        spacing
    } else {
        2.0 * flat_half_width(magnitude)
    };
    // Offsets spread the series over at most a quarter of the gap between ticks.
    let dodge = if series.len() > 1 {
        spacing * (0.25 / (series.len() - 1) as f64).min(0.06)
    } else {
        0.0
    };
    // One tick per data spacing: plotters' "nice" steps then land on the N_sv values.
    let tick_count = (((hi - lo) / spacing).round() as usize + 1).clamp(2, 12);
    let (low, _) = min_max(series.iter().flat_map(|s| &s.low_pct));
    let (_, high) = min_max(series.iter().flat_map(|s| &s.high_pct));
    Ok(Axes {
        x: (lo - 0.5 * spacing, hi + 0.5 * spacing),
        y: fit_rate_axis(low, high),
        tick_count,
        dodge,
    })
}

impl Axes {
    fn offset(&self, index: usize, count: usize) -> f64 {
        (index as f64 - (count as f64 - 1.0) / 2.0) * self.dodge
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    series: &[RateSeries],
    opts: &RateOptions,
    axes: &Axes,
) -> Result<()> {
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(layout.margin())
        .margin_right(layout.margin_right())
        .x_label_area_size(layout.x_label_area());
    if !opts.title.is_empty() {
        builder.caption(&opts.title, layout.title_font());
    }
    let (x0, x1) = axes.x;
    let (y0, y1) = axes.y;
    builder.y_label_area_size(
        layout.y_label_area(&axis_ticks(y0, y1, Y_TICK_COUNT), !opts.y_label.is_empty()),
    );
    let mut chart = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_error)?;

    chart
        .configure_mesh()
        .x_desc(opts.x_label.as_str())
        .y_desc(opts.y_label.as_str())
        .axis_desc_style(layout.axis_label_font())
        .label_style(layout.tick_font())
        .axis_style(INK.stroke_width(1))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .x_labels(axes.tick_count)
        .y_labels(Y_TICK_COUNT)
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&|v| format_tick(*v))
        .draw()
        .map_err(draw_error)?;

    let line_width = layout.line_width();
    let bar_width = layout.px_u32(1.8);
    let cap_half = layout.px(7.0);
    let radius = layout.px(6.0);
    let swatch = layout.px(32.0);
    let count = series.len();
    for (i, s) in series.iter().enumerate() {
        let color = series_color(i);
        let shape = MarkerShape::for_series(i);
        let dx = axes.offset(i, count);
        let xs: Vec<f64> = s.x.iter().map(|x| x + dx).collect();
        let bar_style = color.stroke_width(bar_width);
        for ((x, low), high) in xs.iter().zip(&s.low_pct).zip(&s.high_pct) {
            let x = *x;
            chart
                .draw_series([PathElement::new([(x, *low), (x, *high)], bar_style)])
                .map_err(draw_error)?;
            chart
                .draw_series([*low, *high].map(|y| {
                    EmptyElement::at((x, y))
                        + PathElement::new([(-cap_half, 0), (cap_half, 0)], bar_style)
                }))
                .map_err(draw_error)?;
        }
        let line_style = color.stroke_width(line_width);
        let drawn = chart
            .draw_series(LineSeries::new(
                xs.iter().copied().zip(s.rate_pct.iter().copied()),
                line_style,
            ))
            .map_err(draw_error)?;
        if !s.name.is_empty() {
            drawn.label(s.name.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new([(0, 0), (swatch, 0)], line_style)
                    + PointMarker::new((swatch / 2, 0), shape, radius, color.filled())
            });
        }
        chart
            .draw_series(
                xs.iter()
                    .zip(&s.rate_pct)
                    .map(|(x, y)| PointMarker::new((*x, *y), shape, radius, color.filled())),
            )
            .map_err(draw_error)?;
    }

    draw_frame(chart.plotting_area())?;

    let names: Vec<&str> = series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    if !names.is_empty() {
        let corner =
            occupancy(series, axes).best_legend_corner(layout, !opts.title.is_empty(), &names);
        chart
            .configure_series_labels()
            .position(corner)
            .margin(layout.px_u32(12.0))
            .legend_area_size(layout.px_u32(40.0))
            .label_font(layout.legend_font())
            .background_style(WHITE.mix(0.9))
            .border_style(INK.mix(0.5))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Where lines and interval bars are, in axis fractions.
fn occupancy(series: &[RateSeries], axes: &Axes) -> Occupancy {
    let (x0, x1) = axes.x;
    let (y0, y1) = axes.y;
    let mut occupancy = Occupancy::default();
    let count = series.len();
    for (i, s) in series.iter().enumerate() {
        let dx = axes.offset(i, count);
        let fx = |x: f64| fraction(x + dx, x0, x1);
        let fy = |y: f64| fraction(y, y0, y1);
        occupancy.add_polyline(s.x.iter().zip(&s.rate_pct).map(|(x, y)| (fx(*x), fy(*y))));
        for ((x, low), high) in s.x.iter().zip(&s.low_pct).zip(&s.high_pct) {
            occupancy.add_polyline([(fx(*x), fy(*low)), (fx(*x), fy(*high))]);
        }
    }
    occupancy
}

/// The rate plot as an SVG document (what [`plot_rates`] writes to its SVG path).
pub fn plot_rates_svg_string(series: &[RateSeries], opts: &RateOptions) -> Result<String> {
    let axes = validate_all(series, opts)?;
    let layout = Layout::new(opts.width_px, opts.height_px);
    render_svg(&layout, |root| draw(root, &layout, series, opts, &axes))
}

/// The rate plot as PNG bytes (what [`plot_rates`] writes to its PNG path).
pub fn plot_rates_png_bytes(series: &[RateSeries], opts: &RateOptions) -> Result<Vec<u8>> {
    let axes = validate_all(series, opts)?;
    let layout = Layout::new(opts.width_px, opts.height_px);
    render_png(&layout, |root| draw(root, &layout, series, opts, &axes))
}

/// Draws the rate plot and writes it to `png_path` and `svg_path`, each atomically; nothing is
/// written when the data or options are invalid.
pub fn plot_rates(
    png_path: &Path,
    svg_path: &Path,
    series: &[RateSeries],
    opts: &RateOptions,
) -> Result<()> {
    let png = plot_rates_png_bytes(series, opts)?;
    let svg = plot_rates_svg_string(series, opts)?;
    write_pair(png_path, &png, svg_path, &svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_axis_fits_the_intervals_with_a_margin() {
        // Methods between 93 and 100 %: the axis spans a little more than that.
        let (lo, hi) = fit_rate_axis(93.0, 100.0);
        assert!(lo < 93.0 && lo > 90.0, "{lo}");
        assert!(hi > 100.0 && hi <= 103.0, "{hi}");
        // Wide intervals still get the whole 0–100 range and no more.
        assert_eq!(fit_rate_axis(0.0, 100.0), (-3.0, 103.0));
        // A flat 100 % opens downwards to the minimum span.
        let (lo, hi) = fit_rate_axis(100.0, 100.0);
        assert!(lo <= 95.0 && hi > 100.0, "{lo} {hi}");
        // A flat 0 % opens upwards.
        let (lo, hi) = fit_rate_axis(0.0, 0.0);
        assert!(lo < 0.0 && hi >= 5.0, "{lo} {hi}");
    }

    #[test]
    fn no_interval_is_ever_cut_off() {
        for low in [0.0, 0.5, 12.0, 49.9, 93.0, 99.0, 100.0] {
            for high in [low, low + 0.1, low + 3.0, 100.0] {
                let high = f64::min(high, 100.0);
                let (lo, hi) = fit_rate_axis(low, high);
                assert!(lo < low && hi > high, "{low}..{high} -> {lo}..{hi}");
                assert!(hi - lo >= Y_MIN_SPAN_PCT, "{low}..{high} -> {lo}..{hi}");
            }
        }
    }
}
