//! The raster back end: a display list drawn with tiny-skia (anti-aliased fills and
//! strokes; boxes on whole pixels; anti-aliased text from cached glyph bitmaps), then read
//! out as RGBA or PNG.

use crate::color::Rgba;
use crate::display_list::{DisplayList, Item};
use crate::error::{RenderError, Result};
use crate::font;
use crate::frame::{build_road, build_traffic, road_key, viewport_for};
use crate::options::RenderOptions;
use crate::scene::Scene;
use tiny_skia::{
    FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, PremultipliedColorU8, Rect, Stroke,
    Transform,
};

/// Draws `list` onto `pixmap` (first filled with the list's background, if any).
pub fn draw_list(pixmap: &mut Pixmap, list: &DisplayList) {
    if let Some(bg) = list.background {
        pixmap.fill(tiny_skia::Color::from_rgba8(bg.r, bg.g, bg.b, bg.a));
    }
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let mut builder = PathBuilder::new();
    for item in &list.items {
        match item {
            Item::Polygon { points, fill } => {
                trace(&mut builder, list.points_of(points), true);
                if let Some(path) = std::mem::take(&mut builder).finish() {
                    set_color(&mut paint, *fill);
                    pixmap.fill_path(
                        &path,
                        &paint,
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                    builder = path.clear();
                }
            }
            Item::Polyline {
                points,
                stroke,
                width_px,
                closed,
            } => {
                trace(&mut builder, list.points_of(points), *closed);
                if let Some(path) = std::mem::take(&mut builder).finish() {
                    set_color(&mut paint, *stroke);
                    let style = Stroke {
                        width: *width_px,
                        line_cap: LineCap::Round,
                        line_join: LineJoin::Round,
                        ..Stroke::default()
                    };
                    pixmap.stroke_path(&path, &paint, &style, Transform::identity(), None);
                    builder = path.clear();
                }
            }
            Item::Rect {
                x,
                y,
                w,
                h,
                fill,
                border,
            } => {
                fill_pixel_rect(pixmap, *x, *y, *w, *h, *fill);
                if let Some(b) = border {
                    fill_pixel_rect(pixmap, *x, *y, *w, 1, *b);
                    fill_pixel_rect(pixmap, *x, *y + *h as i32 - 1, *w, 1, *b);
                    fill_pixel_rect(pixmap, *x, *y, 1, *h, *b);
                    fill_pixel_rect(pixmap, *x + *w as i32 - 1, *y, 1, *h, *b);
                }
            }
            Item::Text {
                text,
                x,
                y,
                size_px,
                color,
            } => draw_text(pixmap, list.text_of(text), *x, *y, *size_px, *color),
        }
    }
}

/// Blends `text` onto the picture, each glyph pixel by its coverage (source-over on the
/// premultiplied pixels, in integers so that every machine gets the same bytes; on an opaque
/// pixel this is [`Rgba::blend_over`]).
fn draw_text(pixmap: &mut Pixmap, text: &str, x: i32, y: i32, size_px: u32, c: Rgba) {
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let pixels = pixmap.pixels_mut();
    font::for_each_covered_pixel(text, size_px, |dx, dy, coverage| {
        let (px, py) = (x + dx, y + dy);
        if px < 0 || py < 0 || px >= w || py >= h {
            return;
        }
        let a = (coverage as u32 * c.a as u32 + 127) / 255;
        let keep = 255 - a;
        let dst = &mut pixels[(py * w + px) as usize];
        let mix = |src: u8, below: u8| ((src as u32 * a + below as u32 * keep + 127) / 255) as u8;
        let alpha = ((255 * a + dst.alpha() as u32 * keep + 127) / 255) as u8;
        // Each colour channel is at most its alpha before and after (src ≤ 255, below ≤ its
        // alpha), so the pixel stays a valid premultiplied colour.
        if let Some(p) = PremultipliedColorU8::from_rgba(
            mix(c.r, dst.red()).min(alpha),
            mix(c.g, dst.green()).min(alpha),
            mix(c.b, dst.blue()).min(alpha),
            alpha,
        ) {
            *dst = p;
        }
    });
}

fn trace(builder: &mut PathBuilder, points: &[[f32; 2]], close: bool) {
    if let Some((first, rest)) = points.split_first() {
        builder.move_to(first[0], first[1]);
        for p in rest {
            builder.line_to(p[0], p[1]);
        }
        if close {
            builder.close();
        }
    }
}

fn set_color(paint: &mut Paint, c: Rgba) {
    paint.set_color_rgba8(c.r, c.g, c.b, c.a);
}

/// Fills whole pixels, clipped to the picture; opaque colours are written directly.
fn fill_pixel_rect(pixmap: &mut Pixmap, x: i32, y: i32, w: u32, h: u32, c: Rgba) {
    let (pw, ph) = (pixmap.width() as i64, pixmap.height() as i64);
    let (x0, y0) = ((x as i64).clamp(0, pw), (y as i64).clamp(0, ph));
    let (x1, y1) = (
        (x as i64 + w as i64).clamp(0, pw),
        (y as i64 + h as i64).clamp(0, ph),
    );
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    if c.is_opaque() {
        let px = PremultipliedColorU8::from_rgba(c.r, c.g, c.b, 255)
            .expect("an opaque colour is a valid premultiplied colour");
        let pixels = pixmap.pixels_mut();
        for row in y0..y1 {
            pixels[(row * pw + x0) as usize..(row * pw + x1) as usize].fill(px);
        }
    } else if let Some(rect) =
        Rect::from_xywh(x0 as f32, y0 as f32, (x1 - x0) as f32, (y1 - y0) as f32)
    {
        let mut paint = Paint {
            anti_alias: false,
            ..Paint::default()
        };
        set_color(&mut paint, c);
        pixmap.fill_rect(rect, &paint, Transform::identity(), None);
    }
}

/// Allocates a picture of the given size.
pub(crate) fn new_pixmap(width_px: u32, height_px: u32) -> Result<Pixmap> {
    Pixmap::new(width_px, height_px).ok_or_else(|| RenderError::InvalidOption {
        options: "RenderOptions",
        field: "width_px/height_px",
        expected: "a picture size tiny-skia can allocate",
        got: format!("{width_px}x{height_px}"),
    })
}

/// Straight-alpha RGBA bytes of a pixmap (row-major, 4 bytes per pixel).
pub fn pixmap_rgba(pixmap: &Pixmap) -> Vec<u8> {
    let mut out = Vec::with_capacity(pixmap.data().len());
    for p in pixmap.pixels() {
        let c = p.demultiply();
        out.extend_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
    }
    out
}

pub(crate) fn encode_png(pixmap: &Pixmap) -> Result<Vec<u8>> {
    pixmap
        .encode_png()
        .map_err(|e| RenderError::Png(e.to_string()))
}

/// Renders frames into one reusable picture. The road is drawn once and kept while the
/// network and the view stay the same (checked bit for bit on every frame), so an
/// episode costs one road plus the traffic of each frame. The result is byte-identical
/// to drawing the whole display list at once.
#[derive(Debug, Clone)]
pub struct FrameRenderer {
    opts: RenderOptions,
    pixmap: Pixmap,
    road: Pixmap,
    road_key: Vec<u64>,
    next_key: Vec<u64>,
    road_valid: bool,
    list: DisplayList,
}

impl FrameRenderer {
    pub fn new(opts: &RenderOptions) -> Result<FrameRenderer> {
        opts.validate()?;
        Ok(FrameRenderer {
            opts: opts.clone(),
            pixmap: new_pixmap(opts.width_px, opts.height_px)?,
            road: new_pixmap(opts.width_px, opts.height_px)?,
            road_key: Vec::new(),
            next_key: Vec::new(),
            road_valid: false,
            list: DisplayList::default(),
        })
    }

    pub fn options(&self) -> &RenderOptions {
        &self.opts
    }

    /// Draws `scene` and returns the picture (opaque: the background covers it all, so
    /// its premultiplied bytes are also straight RGBA).
    pub fn render(&mut self, scene: &Scene) -> Result<&Pixmap> {
        scene.validate()?;
        let vp = viewport_for(scene, &self.opts);
        road_key(scene.network, &vp, &self.opts, &mut self.next_key);
        if !self.road_valid || self.next_key != self.road_key {
            self.list.clear();
            build_road(scene.network, &vp, &self.opts, &mut self.list);
            draw_list(&mut self.road, &self.list);
            std::mem::swap(&mut self.road_key, &mut self.next_key);
            self.road_valid = true;
        }
        self.pixmap.data_mut().copy_from_slice(self.road.data());
        self.list.clear();
        build_traffic(scene, &vp, &self.opts, &mut self.list);
        draw_list(&mut self.pixmap, &self.list);
        Ok(&self.pixmap)
    }
}

/// The frame as straight-alpha RGBA bytes, `width_px × height_px × 4`, row-major.
pub fn render_rgba(scene: &Scene, opts: &RenderOptions) -> Result<Vec<u8>> {
    let mut renderer = FrameRenderer::new(opts)?;
    Ok(pixmap_rgba(renderer.render(scene)?))
}

/// The frame as PNG bytes.
pub fn render_png(scene: &Scene, opts: &RenderOptions) -> Result<Vec<u8>> {
    let mut renderer = FrameRenderer::new(opts)?;
    encode_png(renderer.render(scene)?)
}

/// Renders the frame to a PNG file (written atomically).
pub fn save_png(scene: &Scene, opts: &RenderOptions, path: &std::path::Path) -> Result<()> {
    crate::atomic_write::write_atomic(path, &render_png(scene, opts)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::{BACKGROUND, TEXT};

    #[test]
    fn rects_land_on_whole_pixels_and_clip() {
        let mut pixmap = Pixmap::new(20, 10).unwrap();
        let mut list = DisplayList {
            background: Some(BACKGROUND),
            ..Default::default()
        };
        list.rect(15, 5, 100, 100, TEXT, None);
        draw_list(&mut pixmap, &list);
        let rgba = pixmap_rgba(&pixmap);
        let at = |x: usize, y: usize| &rgba[(y * 20 + x) * 4..(y * 20 + x) * 4 + 3];
        assert_eq!(at(19, 9), &[TEXT.r, TEXT.g, TEXT.b]);
        assert_eq!(at(15, 5), &[TEXT.r, TEXT.g, TEXT.b]);
        assert_eq!(at(14, 9), &[BACKGROUND.r, BACKGROUND.g, BACKGROUND.b]);
    }

    #[test]
    fn caption_text_inks_its_box_and_nothing_else() {
        let (w, h) = (220, 40);
        let mut pixmap = Pixmap::new(w, h).unwrap();
        let mut list = DisplayList {
            background: Some(BACKGROUND),
            ..Default::default()
        };
        let (x, y, size) = (10, 5, 20);
        list.text("(a) Timestep t=5", x, y, size, TEXT);
        draw_list(&mut pixmap, &list);
        let rgba = pixmap_rgba(&pixmap);
        let (tw, th) = (
            font::text_width_px("(a) Timestep t=5", size) as i32,
            font::text_height_px(size) as i32,
        );
        let mut inside = 0;
        for py in 0..h as i32 {
            for px in 0..w as i32 {
                let k = ((py * w as i32 + px) * 4) as usize;
                let pixel = &rgba[k..k + 4];
                let is_background = pixel == [BACKGROUND.r, BACKGROUND.g, BACKGROUND.b, 255];
                let in_box = (x - 1..=x + tw).contains(&px) && (y..=y + th).contains(&py);
                if !in_box {
                    assert!(is_background, "ink outside the text box at {px},{py}");
                } else if pixel[..3] == [TEXT.r, TEXT.g, TEXT.b] {
                    inside += 1;
                }
                assert_eq!(pixel[3], 255, "the picture stays opaque");
            }
        }
        assert!(inside > 80, "{inside} fully inked pixels in the caption");
        // Drawing again gives the same bytes.
        let mut again = Pixmap::new(w, h).unwrap();
        draw_list(&mut again, &list);
        assert_eq!(again.data(), pixmap.data());
    }
}
