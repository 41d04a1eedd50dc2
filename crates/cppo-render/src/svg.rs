//! The vector back end: the same display list written as SVG. Coordinates are printed
//! with two decimals (a hundredth of a pixel), so output is deterministic and compact.
//! Text names DejaVu Sans, the typeface of the raster pictures, and is stretched to the
//! width the raster layout gives it, so the layout holds with a fallback font too.

use crate::color::Rgba;
use crate::display_list::{DisplayList, Item};
use crate::error::Result;
use crate::font;
use crate::frame::build_frame;
use crate::options::RenderOptions;
use crate::scene::Scene;
use std::fmt::Write;

fn fill_attrs(out: &mut String, attr: &str, c: Rgba) {
    let _ = write!(out, " {attr}=\"{}\"", c.hex());
    if !c.is_opaque() {
        let _ = write!(out, " {attr}-opacity=\"{:.3}\"", c.opacity());
    }
}

fn points_attr(out: &mut String, points: &[[f32; 2]]) {
    out.push_str(" points=\"");
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{:.2},{:.2}", p[0], p[1]);
    }
    out.push('"');
}

fn escape_xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => out.push('?'),
            c => out.push(c),
        }
    }
    out
}

/// One line of text as an SVG `<text>` element (top-left corner at x, y).
pub(crate) fn text_element(
    out: &mut String,
    text: &str,
    x: i32,
    y: i32,
    size_px: u32,
    color: Rgba,
) {
    let baseline = y + font::line_metrics(size_px).baseline_px as i32;
    let width = font::text_width_px(text, size_px);
    let _ = write!(
        out,
        "<text x=\"{x}\" y=\"{baseline}\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"{size_px}\" textLength=\"{width}\" lengthAdjust=\"spacingAndGlyphs\""
    );
    fill_attrs(out, "fill", color);
    let _ = writeln!(out, ">{}</text>", escape_xml(text));
}

/// Writes the items of `list` (and its background as a full-size rectangle).
pub fn write_list(out: &mut String, list: &DisplayList, width_px: u32, height_px: u32) {
    if let Some(bg) = list.background {
        let _ = write!(
            out,
            "<rect x=\"0\" y=\"0\" width=\"{width_px}\" height=\"{height_px}\""
        );
        fill_attrs(out, "fill", bg);
        out.push_str("/>\n");
    }
    for item in &list.items {
        match item {
            Item::Polygon { points, fill } => {
                out.push_str("<polygon");
                points_attr(out, list.points_of(points));
                fill_attrs(out, "fill", *fill);
                out.push_str("/>\n");
            }
            Item::Polyline {
                points,
                stroke,
                width_px,
                closed,
            } => {
                out.push_str(if *closed { "<polygon" } else { "<polyline" });
                points_attr(out, list.points_of(points));
                out.push_str(" fill=\"none\"");
                fill_attrs(out, "stroke", *stroke);
                let _ = writeln!(out, " stroke-width=\"{width_px:.2}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"/>");
            }
            Item::Rect {
                x,
                y,
                w,
                h,
                fill,
                border,
            } => {
                let _ = write!(
                    out,
                    "<rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\""
                );
                fill_attrs(out, "fill", *fill);
                out.push_str("/>\n");
                if let Some(b) = border {
                    // A 1 px border drawn inside the box, as the raster back end does.
                    let _ = write!(out, "<rect x=\"{}.5\" y=\"{}.5\" width=\"{}\" height=\"{}\" fill=\"none\" stroke-width=\"1\"", x, y, w.saturating_sub(1), h.saturating_sub(1));
                    fill_attrs(out, "stroke", *b);
                    out.push_str("/>\n");
                }
            }
            Item::Text {
                text,
                x,
                y,
                size_px,
                color,
            } => text_element(out, list.text_of(text), *x, *y, *size_px, *color),
        }
    }
}

pub(crate) fn svg_open(out: &mut String, width_px: u32, height_px: u32) {
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width_px}\" height=\"{height_px}\" viewBox=\"0 0 {width_px} {height_px}\">"
    );
}

/// The frame as an SVG document.
pub fn render_svg(scene: &Scene, opts: &RenderOptions) -> Result<String> {
    let mut list = DisplayList::default();
    build_frame(scene, opts, &mut list)?;
    let mut out = String::new();
    svg_open(&mut out, opts.width_px, opts.height_px);
    write_list(&mut out, &list, opts.width_px, opts.height_px);
    out.push_str("</svg>\n");
    Ok(out)
}

/// Renders the frame to an SVG file (written atomically).
pub fn save_svg(scene: &Scene, opts: &RenderOptions, path: &std::path::Path) -> Result<()> {
    crate::atomic_write::write_atomic(path, render_svg(scene, opts)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::{GOAL_BAND, ROAD, TEXT};

    #[test]
    fn items_become_elements() {
        let mut list = DisplayList::default();
        let s = list.begin();
        for (x, y) in [(0.0, 0.0), (10.0, 0.0), (0.0, 10.5)] {
            list.push_point(x, y);
        }
        list.polygon(s, GOAL_BAND);
        list.text("a<b", 2, 3, 16, TEXT);
        let mut out = String::new();
        write_list(&mut out, &list, 20, 20);
        assert!(out.contains("<polygon points=\"0.00,0.00 10.00,0.00 0.00,10.50\" fill=\"#e69f00\" fill-opacity=\"0.314\"/>"), "{out}");
        assert!(out.contains(">a&lt;b</text>"), "{out}");
        let baseline = 3 + font::line_metrics(16).baseline_px;
        assert!(out.contains(&format!("y=\"{baseline}\"")), "{out}");
        assert!(out.contains("font-family=\"DejaVu Sans"), "{out}");
        assert!(!out.contains(&ROAD.hex()));
    }
}
