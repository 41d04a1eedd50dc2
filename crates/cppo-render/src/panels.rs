//! One-row multi-panel figures with captions under each panel, like the paper's Fig. 3
//! ("(a) Timestep t=5", ...), and a legend row saying what the colours and the flag mean,
//! as PNG or SVG.

use crate::color;
use crate::display_list::DisplayList;
use crate::error::{RenderError, Result};
use crate::font;
use crate::frame::build_frame;
use crate::legend::{fitted_font_px, legend_height_px, push_legend};
use crate::options::{invalid, RenderOptions, MAX_FONT_PX, MAX_SIDE_PX, MIN_FONT_PX};
use crate::raster::{draw_list, encode_png, new_pixmap, FrameRenderer};
use crate::scene::Scene;
use crate::svg::{svg_open, text_element, write_list};
use std::fmt::Write;
use std::path::Path;
use tiny_skia::{PixmapPaint, Transform};

/// Layout of a panel figure. Every panel is drawn with the frame's `RenderOptions`.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelOptions {
    /// Space around and between panels (px). Default 12.
    pub gap_px: u32,
    /// Space between a panel and its caption (px). Default 8.
    pub caption_gap_px: u32,
    /// Size of the captions (px, DejaVu Sans em size). Default 26.
    pub caption_font_px: u32,
    /// Draw a thin frame around each panel. Default true.
    pub panel_border: bool,
    /// Draw a legend row under the captions (ego, other vehicles, crashed, goal). Default
    /// true.
    pub legend: bool,
}

impl Default for PanelOptions {
    fn default() -> Self {
        PanelOptions {
            gap_px: 12,
            caption_gap_px: 8,
            caption_font_px: 26,
            panel_border: true,
            legend: true,
        }
    }
}

impl PanelOptions {
    pub fn validate(&self) -> Result<()> {
        if self.gap_px > 1000 {
            return Err(invalid("PanelOptions", "gap_px", "0..=1000", self.gap_px));
        }
        if self.caption_gap_px > 1000 {
            return Err(invalid(
                "PanelOptions",
                "caption_gap_px",
                "0..=1000",
                self.caption_gap_px,
            ));
        }
        if !(MIN_FONT_PX..=MAX_FONT_PX).contains(&self.caption_font_px) {
            return Err(invalid(
                "PanelOptions",
                "caption_font_px",
                "6..=128",
                self.caption_font_px,
            ));
        }
        Ok(())
    }
}

/// Captions "(a) Timestep t=5", "(b) Timestep t=25", ... for the given policy steps.
pub fn timestep_captions(steps: &[usize]) -> Vec<String> {
    steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            let letter = if i < 26 {
                ((b'a' + i as u8) as char).to_string()
            } else {
                (i + 1).to_string()
            };
            format!("({letter}) Timestep t={step}")
        })
        .collect()
}

/// Where everything goes in the figure (px).
struct Layout {
    width: u32,
    height: u32,
    panel_w: u32,
    panel_h: u32,
    gap: u32,
    caption_y: i32,
    /// Top of the legend row, when there is one.
    legend_y: Option<i32>,
}

impl Layout {
    fn new(n: usize, opts: &RenderOptions, panel: &PanelOptions) -> Result<Layout> {
        let gap = panel.gap_px;
        let width = n as u64 * opts.width_px as u64 + (n as u64 + 1) * gap as u64;
        let caption_h = font::text_height_px(panel.caption_font_px);
        let caption_y = gap + opts.height_px + panel.caption_gap_px;
        let legend_font = legend_font_px(panel, width.min(u32::MAX as u64) as u32);
        let (legend_y, legend_h) = if panel.legend {
            let y = caption_y + caption_h + panel.caption_gap_px;
            (
                Some(y as i32),
                panel.caption_gap_px + legend_height_px(legend_font),
            )
        } else {
            (None, 0)
        };
        let height = 2 * gap + opts.height_px + panel.caption_gap_px + caption_h + legend_h;
        if width > MAX_SIDE_PX as u64 * 4 || height > MAX_SIDE_PX {
            return Err(invalid(
                "RenderOptions",
                "width_px",
                "a panel figure of at most 32768 px wide",
                format!("{width} px for {n} panels"),
            ));
        }
        Ok(Layout {
            width: width as u32,
            height,
            panel_w: opts.width_px,
            panel_h: opts.height_px,
            gap,
            caption_y: caption_y as i32,
            legend_y,
        })
    }

    fn panel_x(&self, i: usize) -> i32 {
        (self.gap + i as u32 * (self.panel_w + self.gap)) as i32
    }

    fn caption_x(&self, i: usize, caption: &str, scale: u32) -> i32 {
        self.panel_x(i) + (self.panel_w as i32 - font::text_width_px(caption, scale) as i32) / 2
    }
}

/// The legend's text is a little smaller than the captions, and smaller still where the
/// figure is too narrow for the row.
fn legend_font_px(panel: &PanelOptions, figure_width_px: u32) -> u32 {
    let wanted = (panel.caption_font_px * 4 / 5).max(MIN_FONT_PX);
    fitted_font_px(figure_width_px, wanted, MIN_FONT_PX)
}

fn check_inputs(scenes: &[Scene], captions: &[String], panel: &PanelOptions) -> Result<()> {
    panel.validate()?;
    if scenes.is_empty() {
        return Err(RenderError::NoPanels);
    }
    if scenes.len() != captions.len() {
        return Err(RenderError::CaptionCount {
            scenes: scenes.len(),
            captions: captions.len(),
        });
    }
    Ok(())
}

/// The figure as PNG bytes: one row of panels, each with its caption centred below.
pub fn render_panels(
    scenes: &[Scene],
    captions: &[String],
    opts: &RenderOptions,
    panel: &PanelOptions,
) -> Result<Vec<u8>> {
    check_inputs(scenes, captions, panel)?;
    opts.validate()?;
    let layout = Layout::new(scenes.len(), opts, panel)?;
    let mut figure = new_pixmap(layout.width, layout.height)?;
    let mut overlay = DisplayList {
        background: Some(color::FIGURE_BACKGROUND),
        ..Default::default()
    };
    for (i, caption) in captions.iter().enumerate() {
        let x = layout.caption_x(i, caption, panel.caption_font_px);
        overlay.text(
            caption,
            x,
            layout.caption_y,
            panel.caption_font_px,
            color::TEXT,
        );
    }
    if let Some(y) = layout.legend_y {
        push_legend(
            &mut overlay,
            layout.width,
            y,
            legend_font_px(panel, layout.width),
        );
    }
    draw_list(&mut figure, &overlay);
    let mut renderer = FrameRenderer::new(opts)?;
    let mut borders = DisplayList::default();
    for (i, scene) in scenes.iter().enumerate() {
        let pixmap = renderer.render(scene)?;
        let (x, y) = (layout.panel_x(i), layout.gap as i32);
        figure.draw_pixmap(
            x,
            y,
            pixmap.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
        if panel.panel_border {
            borders.rect(
                x - 1,
                y - 1,
                layout.panel_w + 2,
                1,
                color::OVERLAY_BORDER,
                None,
            );
            borders.rect(
                x - 1,
                y + layout.panel_h as i32,
                layout.panel_w + 2,
                1,
                color::OVERLAY_BORDER,
                None,
            );
            borders.rect(
                x - 1,
                y - 1,
                1,
                layout.panel_h + 2,
                color::OVERLAY_BORDER,
                None,
            );
            borders.rect(
                x + layout.panel_w as i32,
                y - 1,
                1,
                layout.panel_h + 2,
                color::OVERLAY_BORDER,
                None,
            );
        }
    }
    draw_list(&mut figure, &borders);
    encode_png(&figure)
}

/// The same figure as an SVG document (each panel a nested, clipped `<svg>`).
pub fn render_panels_svg(
    scenes: &[Scene],
    captions: &[String],
    opts: &RenderOptions,
    panel: &PanelOptions,
) -> Result<String> {
    check_inputs(scenes, captions, panel)?;
    opts.validate()?;
    let layout = Layout::new(scenes.len(), opts, panel)?;
    let mut out = String::new();
    svg_open(&mut out, layout.width, layout.height);
    let bg = color::FIGURE_BACKGROUND;
    let _ = writeln!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
        layout.width,
        layout.height,
        bg.hex()
    );
    let mut list = DisplayList::default();
    for (i, (scene, caption)) in scenes.iter().zip(captions).enumerate() {
        build_frame(scene, opts, &mut list)?;
        let (x, y) = (layout.panel_x(i), layout.gap);
        let _ = writeln!(
            out,
            "<svg x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" overflow=\"hidden\">",
            w = layout.panel_w,
            h = layout.panel_h
        );
        write_list(&mut out, &list, layout.panel_w, layout.panel_h);
        out.push_str("</svg>\n");
        if panel.panel_border {
            let _ = writeln!(
                out,
                "<rect x=\"{}.5\" y=\"{}.5\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\"/>",
                x - 1,
                y as i32 - 1,
                layout.panel_w + 1,
                layout.panel_h + 1,
                color::OVERLAY_BORDER.hex()
            );
        }
        let cx = layout.caption_x(i, caption, panel.caption_font_px);
        text_element(
            &mut out,
            caption,
            cx,
            layout.caption_y,
            panel.caption_font_px,
            color::TEXT,
        );
    }
    if let Some(y) = layout.legend_y {
        let mut legend = DisplayList::default();
        push_legend(
            &mut legend,
            layout.width,
            y,
            legend_font_px(panel, layout.width),
        );
        write_list(&mut out, &legend, layout.width, layout.height);
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// [`render_panels`] written to a file (atomically).
pub fn save_panels_png(
    scenes: &[Scene],
    captions: &[String],
    opts: &RenderOptions,
    panel: &PanelOptions,
    path: &Path,
) -> Result<()> {
    crate::atomic_write::write_atomic(path, &render_panels(scenes, captions, opts, panel)?)
}

/// [`render_panels_svg`] written to a file (atomically).
pub fn save_panels_svg(
    scenes: &[Scene],
    captions: &[String],
    opts: &RenderOptions,
    panel: &PanelOptions,
    path: &Path,
) -> Result<()> {
    crate::atomic_write::write_atomic(
        path,
        render_panels_svg(scenes, captions, opts, panel)?.as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captions_follow_the_paper() {
        assert_eq!(
            timestep_captions(&[5, 25, 35, 55]),
            vec![
                "(a) Timestep t=5",
                "(b) Timestep t=25",
                "(c) Timestep t=35",
                "(d) Timestep t=55"
            ]
        );
    }

    #[test]
    fn layout_centres_captions_under_panels() {
        let opts = RenderOptions {
            width_px: 100,
            height_px: 80,
            ..Default::default()
        };
        let panel = PanelOptions {
            legend: false,
            ..Default::default()
        };
        let layout = Layout::new(3, &opts, &panel).unwrap();
        let caption_h = font::text_height_px(26);
        assert_eq!(layout.width, 3 * 100 + 4 * 12);
        assert_eq!(layout.height, 2 * 12 + 80 + 8 + caption_h);
        assert_eq!(layout.panel_x(2), 12 + 2 * 112);
        assert_eq!(layout.legend_y, None);
        let w = font::text_width_px("ab", 20) as i32;
        assert_eq!(layout.caption_x(0, "ab", 20), 12 + (100 - w) / 2);
        // The legend adds a row below the captions.
        let with_legend = Layout::new(3, &opts, &PanelOptions::default()).unwrap();
        assert_eq!(
            with_legend.legend_y,
            Some((12 + 80 + 8 + caption_h + 8) as i32)
        );
        assert_eq!(
            with_legend.height,
            layout.height
                + 8
                + legend_height_px(legend_font_px(&PanelOptions::default(), layout.width))
        );
    }
}
