//! Training curves (episode reward vs episode): one line per method, optional min–max bands
//! over seeds, and dashed vertical lines at the curriculum's stage switches.

use crate::error::{PlotError, Result};
use crate::figure::{
    axis_ticks, check_finite, check_len, check_magnitude, draw_error, draw_frame, format_tick,
    fraction, min_max, padded_range, render_png, render_svg, validate_canvas, write_pair, Layout,
    Occupancy, DEFAULT_HEIGHT_PX, DEFAULT_WIDTH_PX,
};
use crate::palette::{series_color, GRID, INK, MARKER};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// At most this many labelled ticks per axis (plotters picks round steps below it).
const X_TICK_COUNT: usize = 9;
const Y_TICK_COUNT: usize = 7;

/// One curve of a line plot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text (an empty name leaves the series out of the legend).
    pub name: String,
    /// Abscissae (e.g. episode index).
    pub x: Vec<f64>,
    /// Ordinates (e.g. smoothed episode reward), as long as `x`.
    pub y: Vec<f64>,
    /// Optional `(min, max)` envelope drawn as a translucent band, each as long as `x`.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
}

/// Labels and size of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveOptions {
    /// Figure title above the plot (empty: no title). Default empty.
    pub title: String,
    /// Horizontal axis label. Default empty.
    pub x_label: String,
    /// Vertical axis label. Default empty.
    pub y_label: String,
    /// Canvas width in pixels (PNG pixels, SVG user units). Default 1000.
    pub width_px: u32,
    /// Canvas height in pixels. Default 600.
    pub height_px: u32,
    /// Dashed vertical lines with a label at the top, e.g. curriculum stage switches
    /// `(2000.0, "stage 2")`. Default none.
    pub vertical_markers: Vec<(f64, String)>,
    /// A second, narrower panel to the right of the main plot showing the first episodes
    /// only, with its own y range (e.g. a curriculum's short first stages, a few per cent of
    /// the x range). Default none.
    pub zoom: Option<ZoomPanel>,
}

/// The zoomed panel of a line plot: x from the data's start to `x_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoomPanel {
    /// Right end of the zoomed x range (greater than the smallest x).
    pub x_max: f64,
    /// Caption above the panel (empty: none).
    pub title: String,
}

/// Share of the width the main plot keeps when there is a zoomed panel.
const MAIN_PANEL_FRACTION: f64 = 0.66;

impl Default for CurveOptions {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            width_px: DEFAULT_WIDTH_PX,
            height_px: DEFAULT_HEIGHT_PX,
            vertical_markers: Vec::new(),
            zoom: None,
        }
    }
}

impl CurveOptions {
    /// Checks the canvas size and the marker positions, naming the bad field.
    pub fn validate(&self) -> Result<()> {
        validate_canvas("CurveOptions", self.width_px, self.height_px)?;
        for (i, (x, label)) in self.vertical_markers.iter().enumerate() {
            if !x.is_finite() {
                return Err(PlotError::InvalidOptions(format!(
                    "CurveOptions.vertical_markers[{i}] ('{label}') is at x = {x}, expected a finite number"
                )));
            }
        }
        if let Some(zoom) = &self.zoom {
            if !zoom.x_max.is_finite() {
                return Err(PlotError::InvalidOptions(format!(
                    "CurveOptions.zoom.x_max = {}, expected a finite number",
                    zoom.x_max
                )));
            }
        }
        Ok(())
    }
}

impl Series {
    /// Checks lengths, finiteness and band order, naming the series and field.
    pub fn validate(&self) -> Result<()> {
        const KIND: &str = "series";
        let name = self.name.as_str();
        if self.x.is_empty() {
            return Err(PlotError::InvalidData(format!(
                "{KIND} '{name}' has no points"
            )));
        }
        check_len(KIND, name, "y", self.y.len(), self.x.len())?;
        check_finite(KIND, name, "x", &self.x)?;
        check_finite(KIND, name, "y", &self.y)?;
        if let Some((low, high)) = &self.band {
            check_len(KIND, name, "band.0 (min)", low.len(), self.x.len())?;
            check_len(KIND, name, "band.1 (max)", high.len(), self.x.len())?;
            check_finite(KIND, name, "band.0 (min)", low)?;
            check_finite(KIND, name, "band.1 (max)", high)?;
            if let Some(i) = low.iter().zip(high).position(|(l, h)| l > h) {
                return Err(PlotError::InvalidData(format!(
                    "{KIND} '{name}': band min {} exceeds band max {} at index {i}",
                    low[i], high[i]
                )));
            }
        }
        Ok(())
    }
}

/// Data extent of the figure, axes padded for breathing room; the zoomed panel's own.
struct Axes {
    x: (f64, f64),
    y: (f64, f64),
    zoom: Option<((f64, f64), (f64, f64))>,
}

/// The y extent (values and bands) of the points with `x <= x_max`; `None` if there are none.
fn y_extent_up_to(series: &[Series], x_max: f64) -> Option<(f64, f64)> {
    let mut values = Vec::new();
    for s in series {
        for (i, x) in s.x.iter().enumerate() {
            if *x <= x_max {
                values.push(s.y[i]);
                if let Some((low, high)) = &s.band {
                    values.push(low[i]);
                    values.push(high[i]);
                }
            }
        }
    }
    (!values.is_empty()).then(|| min_max(&values))
}

fn validate_all(series: &[Series], opts: &CurveOptions) -> Result<Axes> {
    opts.validate()?;
    if series.is_empty() {
        return Err(PlotError::InvalidData(
            "no series to plot (the series list is empty)".into(),
        ));
    }
    for s in series {
        s.validate()?;
    }
    let (mut x_lo, mut x_hi) = min_max(series.iter().flat_map(|s| &s.x));
    for (x, _) in &opts.vertical_markers {
        x_lo = x_lo.min(*x);
        x_hi = x_hi.max(*x);
    }
    let (y_lo, y_hi) = min_max(series.iter().flat_map(|s| {
        let band = s.band.iter().flat_map(|(l, h)| l.iter().chain(h));
        s.y.iter().chain(band)
    }));
    check_magnitude("x values and vertical markers", x_lo, x_hi)?;
    check_magnitude("y values", y_lo, y_hi)?;
    // Lines run edge to edge in x, like most training-curve figures; y gets headroom.
    let x = padded_range(x_lo, x_hi, 0.0);
    let zoom = match &opts.zoom {
        None => None,
        Some(z) => {
            if z.x_max <= x_lo {
                return Err(PlotError::InvalidOptions(format!(
                    "CurveOptions.zoom.x_max = {}, expected more than the smallest x ({x_lo})",
                    z.x_max
                )));
            }
            let (lo, hi) = y_extent_up_to(series, z.x_max).unwrap_or((y_lo, y_hi));
            Some(((x_lo, z.x_max), padded_range(lo, hi, 0.06)))
        }
    };
    Ok(Axes {
        x,
        y: padded_range(y_lo, y_hi, 0.06),
        zoom,
    })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    series: &[Series],
    opts: &CurveOptions,
    axes: &Axes,
) -> Result<()> {
    let area = if opts.title.is_empty() {
        root.clone()
    } else {
        root.titled(&opts.title, layout.title_font())
            .map_err(draw_error)?
    };
    let Some((zoom_x, zoom_y)) = axes.zoom else {
        let main = Panel {
            x: axes.x,
            y: axes.y,
            legend: true,
            caption: "",
        };
        return draw_panel(&area, layout, series, opts, &main);
    };
    let main_w = (f64::from(layout.width_px) * MAIN_PANEL_FRACTION).round() as u32;
    let (left, right) = area.split_horizontally(main_w);
    let main = Panel {
        x: axes.x,
        y: axes.y,
        legend: true,
        caption: "",
    };
    draw_panel(&left, &layout.with_width(main_w), series, opts, &main)?;
    // The zoomed panel shows the points up to its right end only.
    let clipped: Vec<Series> = series
        .iter()
        .map(|s| {
            let n = s.x.iter().take_while(|x| **x <= zoom_x.1).count();
            Series {
                name: s.name.clone(),
                x: s.x[..n].to_vec(),
                y: s.y[..n].to_vec(),
                band: s
                    .band
                    .as_ref()
                    .map(|(low, high)| (low[..n].to_vec(), high[..n].to_vec())),
            }
        })
        .filter(|s| !s.x.is_empty())
        .collect();
    let caption = opts.zoom.as_ref().map_or("", |z| z.title.as_str());
    let zoomed = Panel {
        x: zoom_x,
        y: zoom_y,
        legend: false,
        caption,
    };
    draw_panel(
        &right,
        &layout.with_width(layout.width_px - main_w),
        &clipped,
        opts,
        &zoomed,
    )
}

/// One plotting panel: its axes, whether it carries the legend, and its caption.
struct Panel<'a> {
    x: (f64, f64),
    y: (f64, f64),
    legend: bool,
    caption: &'a str,
}

fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    series: &[Series],
    opts: &CurveOptions,
    panel: &Panel,
) -> Result<()> {
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(layout.margin())
        .margin_right(layout.margin_right())
        .x_label_area_size(layout.x_label_area());
    if !panel.caption.is_empty() {
        builder.caption(panel.caption, layout.axis_label_font());
    }
    let (x0, x1) = panel.x;
    let (y0, y1) = panel.y;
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
        .x_labels(X_TICK_COUNT)
        .y_labels(Y_TICK_COUNT)
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&|v| format_tick(*v))
        .draw()
        .map_err(draw_error)?;

    // Bands first, so that every line stays on top of every band.
    for (i, s) in series.iter().enumerate() {
        if let Some((low, high)) = &s.band {
            let outline: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(high)
                    .map(|(x, h)| (*x, *h))
                    .chain(s.x.iter().zip(low).rev().map(|(x, l)| (*x, *l)))
                    .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    series_color(i).mix(0.2).filled(),
                )))
                .map_err(draw_error)?;
        }
    }

    let marker_style = MARKER.stroke_width(layout.px_u32(1.5));
    // A label within this fraction of the x range of the previous one goes a line lower, so
    // that close switches (2,000 and 5,000 of 100,000 episodes) stay readable.
    const CLOSE_LABEL_FRACTION: f64 = 0.12;
    let mut label_row = 0.0;
    let mut previous_label_at: Option<f64> = None;
    for (x, label) in opts
        .vertical_markers
        .iter()
        .filter(|(x, _)| (x0..=x1).contains(x))
    {
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, y0), (*x, y1)],
                layout.px(9.0),
                layout.px(6.0),
                marker_style,
            ))
            .map_err(draw_error)?;
        // Labels near the right edge hang to the left of their line.
        let at = fraction(*x, x0, x1);
        let right_side = at < 0.85;
        let (dx, anchor) = if right_side {
            (layout.px(6.0), HPos::Left)
        } else {
            (-layout.px(6.0), HPos::Right)
        };
        label_row = match previous_label_at {
            Some(p) if (at - p).abs() < CLOSE_LABEL_FRACTION => label_row + 1.0,
            _ => 0.0,
        };
        previous_label_at = Some(at);
        let dy = layout.px(6.0 + 18.0 * label_row);
        let font = layout
            .annotation_font()
            .color(&MARKER)
            .pos(Pos::new(anchor, VPos::Top));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((*x, y1)) + Text::new(label.clone(), (dx, dy), font),
            ))
            .map_err(draw_error)?;
    }

    let width = layout.line_width();
    let swatch = layout.px(28.0);
    for (i, s) in series.iter().enumerate() {
        let style = series_color(i).stroke_width(width);
        let drawn = chart
            .draw_series(LineSeries::new(
                s.x.iter().copied().zip(s.y.iter().copied()),
                style,
            ))
            .map_err(draw_error)?;
        if !s.name.is_empty() {
            drawn
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + swatch, y)], style));
        }
    }

    draw_frame(chart.plotting_area())?;

    let names: Vec<&str> = series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    if panel.legend && !names.is_empty() {
        let corner = occupancy(series, opts, panel).best_legend_corner(
            layout,
            !panel.caption.is_empty(),
            &names,
        );
        chart
            .configure_series_labels()
            .position(corner)
            .margin(layout.px_u32(12.0))
            .legend_area_size(layout.px_u32(36.0))
            .label_font(layout.legend_font())
            .background_style(WHITE.mix(0.9))
            .border_style(INK.mix(0.5))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Where the data and the marker labels are, in axis fractions.
fn occupancy(series: &[Series], opts: &CurveOptions, panel: &Panel) -> Occupancy {
    let (x0, x1) = panel.x;
    let (y0, y1) = panel.y;
    let mut occupancy = Occupancy::default();
    let to_axes = |x: &f64, y: &f64| (fraction(*x, x0, x1), fraction(*y, y0, y1));
    for s in series {
        occupancy.add_polyline(s.x.iter().zip(&s.y).map(|(x, y)| to_axes(x, y)));
        if let Some((low, high)) = &s.band {
            occupancy.add_polyline(s.x.iter().zip(low).map(|(x, y)| to_axes(x, y)));
            occupancy.add_polyline(s.x.iter().zip(high).map(|(x, y)| to_axes(x, y)));
        }
    }
    for (x, _) in &opts.vertical_markers {
        let fx = fraction(*x, x0, x1);
        occupancy.add_polyline([(fx, 0.0), (fx, 1.0)]);
        for k in 0..8 {
            occupancy.add_point(fx + 0.015 * k as f64, 0.97);
        }
    }
    occupancy
}

/// The line plot as an SVG document (what [`plot_curves`] writes to its SVG path).
pub fn plot_curves_svg_string(series: &[Series], opts: &CurveOptions) -> Result<String> {
    let axes = validate_all(series, opts)?;
    let layout = Layout::new(opts.width_px, opts.height_px);
    render_svg(&layout, |root| draw(root, &layout, series, opts, &axes))
}

/// The line plot as PNG bytes (what [`plot_curves`] writes to its PNG path).
pub fn plot_curves_png_bytes(series: &[Series], opts: &CurveOptions) -> Result<Vec<u8>> {
    let axes = validate_all(series, opts)?;
    let layout = Layout::new(opts.width_px, opts.height_px);
    render_png(&layout, |root| draw(root, &layout, series, opts, &axes))
}

/// Draws the line plot and writes it to `png_path` and `svg_path`, each atomically; nothing is
/// written when the data or options are invalid.
pub fn plot_curves(
    png_path: &Path,
    svg_path: &Path,
    series: &[Series],
    opts: &CurveOptions,
) -> Result<()> {
    let png = plot_curves_png_bytes(series, opts)?;
    let svg = plot_curves_svg_string(series, opts)?;
    write_pair(png_path, &png, svg_path, &svg)
}
