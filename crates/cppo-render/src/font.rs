//! Text in the pictures: DejaVu Sans, the typeface of the plots (`cppo-plot`), from the same
//! embedded file (the `dejavu` crate), rasterised with `ab_glyph` (the rasteriser plotters
//! uses for the plots). No system font is read, so pictures come out byte-identical
//! everywhere.
//!
//! Glyphs are rasterised once per (glyph, size, quarter-pixel offset) and kept in a
//! per-thread cache: a GIF draws the same few dozen glyphs on every frame.

use ab_glyph::{point, Font, FontRef, GlyphId, PxScale, ScaleFont};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::OnceLock;

/// Pen positions are rounded to this many steps per pixel before a glyph is looked up in
/// the cache: fine enough for even spacing, coarse enough for few cache entries.
const SUBPIXEL_STEPS: f32 = 4.0;

/// Glyph coverage is rounded to this many steps (plus none): smooth enough at caption
/// sizes, and few enough that the GIF palette holds every text-over-box shade exactly.
pub const COVERAGE_LEVELS: u32 = 8;

/// The coverage byte (0–255) of coverage step `level` (0..=COVERAGE_LEVELS).
pub const fn coverage_of_level(level: u32) -> u8 {
    ((level * 255 + COVERAGE_LEVELS / 2) / COVERAGE_LEVELS) as u8
}

/// The embedded DejaVu Sans Regular.
pub fn face() -> &'static FontRef<'static> {
    static FACE: OnceLock<FontRef<'static>> = OnceLock::new();
    FACE.get_or_init(|| {
        FontRef::try_from_slice(dejavu::sans::regular())
            .expect("the embedded DejaVu Sans is a valid TrueType font")
    })
}

/// Vertical metrics of one text size (px, y down from the top of a line).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineMetrics {
    /// From the top of the line to the baseline (whole pixels).
    pub baseline_px: u32,
    /// Height of a line: ascender to descender (whole pixels).
    pub height_px: u32,
}

/// Line metrics of text of `size_px` (the font's em size in pixels).
pub fn line_metrics(size_px: u32) -> LineMetrics {
    let scaled = face().as_scaled(PxScale::from(size_px as f32));
    let ascent = scaled.ascent().ceil();
    let descent = (-scaled.descent()).ceil();
    LineMetrics {
        baseline_px: ascent as u32,
        height_px: (ascent + descent) as u32,
    }
}

/// Height (px) of a one-line text of `size_px`.
pub fn text_height_px(size_px: u32) -> u32 {
    line_metrics(size_px).height_px
}

/// Calls `f(glyph, pen_x)` for every character, with kerning; returns the advance width.
fn layout(text: &str, size_px: u32, mut f: impl FnMut(GlyphId, f32)) -> f32 {
    let scaled = face().as_scaled(PxScale::from(size_px as f32));
    let mut pen = 0.0f32;
    let mut previous: Option<GlyphId> = None;
    for c in text.chars() {
        let c = if c.is_control() { '?' } else { c };
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, id);
        }
        f(id, pen);
        pen += scaled.h_advance(id);
        previous = Some(id);
    }
    pen
}

/// Width (px, rounded up) of a one-line text of `size_px`.
pub fn text_width_px(text: &str, size_px: u32) -> u32 {
    layout(text, size_px, |_, _| {}).ceil() as u32
}

/// A rasterised glyph: coverage (0–255) over a box placed relative to the pen on the
/// baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct GlyphBitmap {
    pub left: i32,
    pub top: i32,
    pub width: u32,
    pub height: u32,
    pub coverage: Vec<u8>,
}

fn rasterise(id: GlyphId, size_px: u32, subpixel: u8) -> GlyphBitmap {
    let glyph = id.with_scale_and_position(
        PxScale::from(size_px as f32),
        point(subpixel as f32 / SUBPIXEL_STEPS, 0.0),
    );
    let Some(outlined) = face().outline_glyph(glyph) else {
        // A glyph without an outline (the space) draws nothing.
        return GlyphBitmap {
            left: 0,
            top: 0,
            width: 0,
            height: 0,
            coverage: Vec::new(),
        };
    };
    let bounds = outlined.px_bounds();
    let (width, height) = (bounds.width() as u32, bounds.height() as u32);
    let mut coverage = vec![0u8; width as usize * height as usize];
    outlined.draw(|x, y, c| {
        if x < width && y < height {
            let level = (c.clamp(0.0, 1.0) * COVERAGE_LEVELS as f32).round() as u32;
            coverage[(y * width + x) as usize] = coverage_of_level(level);
        }
    });
    GlyphBitmap {
        left: bounds.min.x as i32,
        top: bounds.min.y as i32,
        width,
        height,
        coverage,
    }
}

type CacheKey = (u16, u32, u8);

thread_local! {
    static CACHE: RefCell<HashMap<CacheKey, Rc<GlyphBitmap>>> = RefCell::new(HashMap::new());
}

fn cached_glyph(id: GlyphId, size_px: u32, subpixel: u8) -> Rc<GlyphBitmap> {
    CACHE.with(|cache| {
        cache
            .borrow_mut()
            .entry((id.0, size_px, subpixel))
            .or_insert_with(|| Rc::new(rasterise(id, size_px, subpixel)))
            .clone()
    })
}

/// Calls `f(x, y, coverage)` for every covered pixel of `text` of `size_px` whose line has
/// its top-left corner at the origin (px; `x` can be negative for overhanging glyphs).
pub fn for_each_covered_pixel(text: &str, size_px: u32, mut f: impl FnMut(i32, i32, u8)) {
    let baseline = line_metrics(size_px).baseline_px as i32;
    layout(text, size_px, |id, pen| {
        let steps = (pen * SUBPIXEL_STEPS).round() as i64;
        let whole = steps.div_euclid(SUBPIXEL_STEPS as i64) as i32;
        let subpixel = steps.rem_euclid(SUBPIXEL_STEPS as i64) as u8;
        let glyph = cached_glyph(id, size_px, subpixel);
        for row in 0..glyph.height {
            for column in 0..glyph.width {
                let c = glyph.coverage[(row * glyph.width + column) as usize];
                if c > 0 {
                    f(
                        whole + glyph.left + column as i32,
                        baseline + glyph.top + row as i32,
                        c,
                    );
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_grow_with_size_and_text() {
        assert_eq!(text_width_px("", 16), 0);
        assert!(text_width_px("ab", 16) > text_width_px("a", 16));
        assert!(text_width_px("ab", 32) >= 2 * text_width_px("ab", 16) - 1);
        let m = line_metrics(20);
        assert!(m.baseline_px < m.height_px && m.height_px >= 20, "{m:?}");
        // DejaVu Sans is proportional: an 'i' is narrower than an 'm'.
        assert!(text_width_px("i", 20) < text_width_px("m", 20));
    }

    #[test]
    fn ink_stays_inside_the_line_box() {
        let (size, text) = (18, "(a) Timestep t=5, Wg|");
        let (w, h) = (
            text_width_px(text, size) as i32,
            text_height_px(size) as i32,
        );
        let mut count = 0;
        for_each_covered_pixel(text, size, |x, y, _| {
            assert!(
                (-2..w + 2).contains(&x) && (0..h + 1).contains(&y),
                "{x},{y}"
            );
            count += 1;
        });
        assert!(count > 100, "{count} covered pixels");
        let mut spaces = 0;
        for_each_covered_pixel("   ", size, |_, _, _| spaces += 1);
        assert_eq!(spaces, 0);
    }

    #[test]
    fn rasterising_is_deterministic_and_cached() {
        let collect = || {
            let mut v = Vec::new();
            for_each_covered_pixel("t=12 success 97.5 %", 16, |x, y, c| v.push((x, y, c)));
            v
        };
        let first = collect();
        assert_eq!(first, collect());
        let levels: Vec<u8> = (0..=COVERAGE_LEVELS).map(coverage_of_level).collect();
        assert!(first.iter().all(|(_, _, c)| levels.contains(c)));
        assert_eq!((levels[0], levels[COVERAGE_LEVELS as usize]), (0, 255));
        let fresh = rasterise(face().glyph_id('t'), 16, 0);
        assert_eq!(*cached_glyph(face().glyph_id('t'), 16, 0), fresh);
    }

    #[test]
    fn non_ascii_text_is_drawn() {
        // The plots' labels use ε and subscripts; DejaVu Sans has them.
        let mut ink = 0;
        for_each_covered_pixel("ε₁", 20, |_, _, _| ink += 1);
        assert!(ink > 20);
    }
}
