//! Colours of the figures: the Okabe–Ito palette, which stays distinguishable under the
//! common colour-vision deficiencies, ordered so that the first colours also differ in
//! lightness (print in grey) and yellow, weak on white, comes last.

use plotters::style::RGBColor;

/// Series colours in the order they are handed out; series beyond the eighth reuse them.
pub const SERIES_COLORS: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0xF0, 0xE4, 0x42), // yellow
];

/// Colour of the `index`-th series.
pub fn series_color(index: usize) -> RGBColor {
    SERIES_COLORS[index % SERIES_COLORS.len()]
}

/// Page background.
pub const BACKGROUND: RGBColor = RGBColor(0xFF, 0xFF, 0xFF);
/// Axes, ticks and text.
pub const INK: RGBColor = RGBColor(0x1A, 0x1A, 0x1A);
/// Stage-switch markers: a neutral grey that no series uses.
pub const MARKER: RGBColor = RGBColor(0x60, 0x60, 0x60);
/// Major grid lines.
pub const GRID: RGBColor = RGBColor(0xDD, 0xDD, 0xDD);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_distinct_and_differ_from_the_neutrals() {
        for (i, a) in SERIES_COLORS.iter().enumerate() {
            for b in &SERIES_COLORS[i + 1..] {
                assert_ne!(a, b);
            }
            for neutral in [BACKGROUND, INK, MARKER, GRID] {
                assert_ne!(*a, neutral);
            }
        }
        assert_eq!(series_color(8), series_color(0));
    }
}
