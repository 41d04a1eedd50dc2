//! Vertical text alignment for the PNG backend.
//!
//! plotters' `ab_glyph` renderer puts the baseline half a font size below the top of a layout
//! box that is only `size / 1.24` tall, so centred text (tick labels, legend) sits about a
//! fifth of the font size too high and top-anchored text overlaps its anchor. This wrapper
//! moves each text along its own "down" direction (rotated labels included) so that with
//! DejaVu Sans the digits and capitals are centred on, hang from or stand on their anchor, as
//! the SVG renderer places them. Every other call passes straight through.

use plotters_backend::text_anchor::VPos;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// DejaVu Sans em as a fraction of plotters' font size: ab_glyph scales the font so that
/// ascent − descent (0.928 + 0.236 em) spans the size.
const EM_PER_SIZE: f64 = 1.0 / (0.928_222_656_25 + 0.235_839_843_75);
/// Height of capitals (and nearly of digits) in em.
const CAP_HEIGHT_EM: f64 = 0.729;
/// Depth of descenders in em.
const DESCENT_EM: f64 = 0.235_839_843_75;
/// Where ab_glyph puts the baseline below the layout-box top, as a fraction of the size.
const AB_GLYPH_BASELINE: f64 = 0.5;
/// Height of plotters' estimated layout box, as a fraction of the size.
const LAYOUT_BOX: f64 = 1.0 / 1.24;

/// How far (fraction of the font size) to move text down for each vertical anchor.
fn downward_shift(v_pos: VPos) -> f64 {
    match v_pos {
        // Baseline one cap height below the anchor: capitals hang from it.
        VPos::Top => CAP_HEIGHT_EM * EM_PER_SIZE - AB_GLYPH_BASELINE,
        // Capitals and digits centred on the anchor.
        VPos::Center => 0.5 * CAP_HEIGHT_EM * EM_PER_SIZE - (AB_GLYPH_BASELINE - 0.5 * LAYOUT_BOX),
        // Descenders rest on the anchor.
        VPos::Bottom => -DESCENT_EM * EM_PER_SIZE - (AB_GLYPH_BASELINE - LAYOUT_BOX),
    }
}

/// A drawing backend whose text is re-aligned as described in the module docs.
pub struct BaselineCorrected<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for BaselineCorrected<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let down = (downward_shift(style.anchor().v_pos) * style.size()).round() as i32;
        let (dx, dy) = style.transform().transform(0, down);
        self.0.draw_text(text, style, (pos.0 + dx, pos.1 + dy))
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.0.estimate_text_size(text, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifts_are_small_and_downward() {
        for v_pos in [VPos::Top, VPos::Center, VPos::Bottom] {
            let shift = downward_shift(v_pos);
            assert!(shift > 0.0 && shift < 0.3, "{shift}");
        }
    }
}
