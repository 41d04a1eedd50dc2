//! The legend of a snapshot figure: one row of swatches drawn with the frame's own shapes
//! (a car of each colour, the goal lane with its flag), each followed by what it means.

use crate::color;
use crate::display_list::DisplayList;
use crate::font;
use crate::scene::{Role, VehicleSprite};
use crate::vehicle_layer::{push_flag, push_vehicle};
use crate::viewport::Viewport;
use cppo_sim::math::Vec2;

/// What a legend entry shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swatch {
    Vehicle { role: Role, crashed: bool },
    Goal,
}

/// The entries, in the order they are drawn.
pub const LEGEND_ENTRIES: [(Swatch, &str); 4] = [
    (
        Swatch::Vehicle {
            role: Role::Ego,
            crashed: false,
        },
        "ego vehicle",
    ),
    (
        Swatch::Vehicle {
            role: Role::Other,
            crashed: false,
        },
        "other vehicles",
    ),
    (
        Swatch::Vehicle {
            role: Role::Ego,
            crashed: true,
        },
        "crashed",
    ),
    (Swatch::Goal, "goal lane and flag"),
];

/// Swatch width and the gaps, as multiples of the text size.
const SWATCH_EM: f64 = 1.8;
const LABEL_GAP_EM: f64 = 0.4;
const ENTRY_GAP_EM: f64 = 1.5;
/// Height of the goal-lane piece in a swatch, in text sizes.
const GOAL_BAND_HEIGHT_EM: f64 = 0.7;
/// The flag's pole is this tall (m) in the frames; the legend draws its swatches at the
/// scale where the pole fills the row, whatever the frames' scale, so they stay legible
/// (a car is then about 1.2 text sizes long).
const FLAG_POLE_M: f64 = 4.5;

/// Height (px) of the legend row for text of `font_px`.
pub fn legend_height_px(font_px: u32) -> u32 {
    font::text_height_px(font_px)
}

/// Widths (px) of each entry (swatch, gap, label) at `font_px`.
fn entry_widths(font_px: u32) -> Vec<f64> {
    let em = font_px as f64;
    LEGEND_ENTRIES
        .iter()
        .map(|(_, label)| {
            SWATCH_EM * em + LABEL_GAP_EM * em + font::text_width_px(label, font_px) as f64
        })
        .collect()
}

fn total_width(widths: &[f64], font_px: u32) -> f64 {
    widths.iter().sum::<f64>() + ENTRY_GAP_EM * font_px as f64 * (widths.len() - 1) as f64
}

/// The largest text size up to `font_px` (and at least `min_px`) at which the legend fits a
/// figure `figure_width_px` wide with a text size of margin on both sides.
pub fn fitted_font_px(figure_width_px: u32, font_px: u32, min_px: u32) -> u32 {
    let mut size = font_px;
    while size > min_px {
        let room = figure_width_px as f64 - 2.0 * size as f64;
        if total_width(&entry_widths(size), size) <= room {
            break;
        }
        size -= 1;
    }
    size
}

/// Appends the legend, centred in a figure `figure_width_px` wide, its row's top at `y`.
pub fn push_legend(list: &mut DisplayList, figure_width_px: u32, y: i32, font_px: u32) {
    let em = font_px as f64;
    let row_h = legend_height_px(font_px) as f64;
    let scale = row_h / FLAG_POLE_M;
    let swatch_w = SWATCH_EM * em;
    let widths = entry_widths(font_px);
    let total = total_width(&widths, font_px);
    let mut x = ((figure_width_px as f64 - total) / 2.0).max(0.0).round();
    let mid_y = y as f64 + row_h / 2.0;
    // A viewport with the world origin at the figure's (0, 0) corner: world metres are
    // picture pixels divided by the scale.
    let vp = Viewport {
        center_m: Vec2::ZERO,
        scale_px_per_m: scale,
        width_px: 0,
        height_px: 0,
    };
    for ((swatch, label), width) in LEGEND_ENTRIES.iter().zip(&widths) {
        let cx = x + swatch_w / 2.0;
        match *swatch {
            Swatch::Vehicle { role, crashed } => {
                let at = Vec2::new(cx / scale, mid_y / scale);
                push_vehicle(
                    list,
                    &vp,
                    &VehicleSprite::new(0, role, at, 0.0).with_crashed(crashed),
                );
            }
            Swatch::Goal => {
                let band_h = GOAL_BAND_HEIGHT_EM * em;
                let top = (mid_y - band_h / 2.0).round() as i32;
                let left = x.round() as i32;
                list.rect(
                    left,
                    top,
                    swatch_w.round() as u32,
                    band_h.round() as u32,
                    color::GOAL_BAND.over(color::ROAD),
                    None,
                );
                // The pole stands on the bottom of the row, so the pennant stays inside it.
                push_flag(list, cx, y as f64 + row_h, scale);
            }
        }
        let text_x = (x + swatch_w + LABEL_GAP_EM * em).round() as i32;
        list.text(label, text_x, y, font_px, color::TEXT);
        x += width + ENTRY_GAP_EM * em;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::display_list::Item;

    #[test]
    fn every_entry_has_its_swatch_and_label() {
        let mut list = DisplayList::default();
        push_legend(&mut list, 1200, 10, 20);
        let texts: Vec<&str> = list
            .items
            .iter()
            .filter_map(|item| match item {
                Item::Text { text, .. } => Some(list.text_of(text)),
                _ => None,
            })
            .collect();
        assert_eq!(
            texts,
            [
                "ego vehicle",
                "other vehicles",
                "crashed",
                "goal lane and flag"
            ]
        );
        let fills: Vec<color::Rgba> = list
            .items
            .iter()
            .filter_map(|item| match item {
                Item::Polygon { fill, .. } => Some(*fill),
                Item::Rect { fill, .. } => Some(*fill),
                _ => None,
            })
            .collect();
        for c in [color::EGO, color::OTHER, color::CRASHED, color::GOAL] {
            assert!(fills.contains(&c), "no swatch of {c:?}");
        }
        // A narrow figure gets smaller text, down to the floor.
        assert_eq!(fitted_font_px(5000, 20, 6), 20);
        let narrow = fitted_font_px(400, 20, 6);
        assert!((6..20).contains(&narrow), "{narrow}");
        assert!(total_width(&entry_widths(narrow), narrow) <= 400.0 - 2.0 * narrow as f64);
        assert_eq!(fitted_font_px(50, 20, 6), 6);
        // Inside the figure, on the row.
        for p in &list.points {
            assert!(p[0] >= 0.0 && p[0] <= 1200.0, "{p:?}");
            assert!(p[1] >= 10.0 - 1.0 && p[1] <= 10.0 + 25.0, "{p:?}");
        }
    }
}
