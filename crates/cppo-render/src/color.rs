//! Colours of the drawing. The vehicle colours are highway-env's (`graphics.py`), which the
//! paper's Fig. 3 uses: ego green, surrounding vehicles blue, crashed vehicles red.

/// An sRGB colour with straight (not premultiplied) alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgba {
    pub r: u8,
    pub g: u8,
    pub b: u8,
    pub a: u8,
}

impl Rgba {
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba { r, g, b, a: 255 }
    }

    pub const fn with_alpha(self, a: u8) -> Rgba {
        Rgba { a, ..self }
    }

    pub const fn is_opaque(self) -> bool {
        self.a == 255
    }

    /// The colour scaled towards black by `factor` in [0, 1] (1 keeps it).
    pub fn darker(self, factor: f32) -> Rgba {
        let f = factor.clamp(0.0, 1.0);
        let scale = |c: u8| (c as f32 * f).round() as u8;
        Rgba {
            r: scale(self.r),
            g: scale(self.g),
            b: scale(self.b),
            a: self.a,
        }
    }

    /// `self` (with its alpha) composited over the opaque colour `below`.
    pub fn over(self, below: Rgba) -> Rgba {
        let a = self.a as f32 / 255.0;
        let mix = |top: u8, bottom: u8| (top as f32 * a + bottom as f32 * (1.0 - a)).round() as u8;
        Rgba::rgb(
            mix(self.r, below.r),
            mix(self.g, below.g),
            mix(self.b, below.b),
        )
    }

    /// The colour drawn with coverage `a` (0–255) over the opaque `below`, in the integer
    /// arithmetic of the text rasteriser (so that both give the same bytes).
    pub fn blend_over(self, below: Rgba, a: u8) -> Rgba {
        let a = a as u32;
        let mix =
            |top: u8, bottom: u8| ((top as u32 * a + bottom as u32 * (255 - a) + 127) / 255) as u8;
        Rgba::rgb(
            mix(self.r, below.r),
            mix(self.g, below.g),
            mix(self.b, below.b),
        )
    }

    /// `#rrggbb` (alpha left out; SVG gets it as an opacity attribute).
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }

    pub fn opacity(self) -> f32 {
        self.a as f32 / 255.0
    }
}

/// Off-road ground: a muted green, so that lane surfaces stand out.
pub const BACKGROUND: Rgba = Rgba::rgb(196, 214, 178);
/// Lane surface and the central box (highway-env's `GREY`).
pub const ROAD: Rgba = Rgba::rgb(100, 100, 100);
/// Striped and continuous lane markings (highway-env's `WHITE`).
pub const MARKING: Rgba = Rgba::rgb(255, 255, 255);
/// `continuous_line` markings: a yellowish white, to tell them from plain continuous lines.
pub const MARKING_LINE: Rgba = Rgba::rgb(250, 220, 90);
/// The ego vehicle (highway-env's `EGO_COLOR` = `GREEN`).
pub const EGO: Rgba = Rgba::rgb(50, 200, 0);
/// Surrounding vehicles (highway-env's `BLUE`).
pub const OTHER: Rgba = Rgba::rgb(100, 200, 255);
/// Crashed vehicles (highway-env's `RED`).
pub const CRASHED: Rgba = Rgba::rgb(255, 100, 100);
/// Vehicle outlines.
pub const OUTLINE: Rgba = Rgba::rgb(40, 40, 40);
/// How much darker a vehicle's windshield band (the heading cue) is than its body.
pub const WINDSHIELD_DARKEN: f32 = 0.55;
/// The goal: an orange no vehicle has (Okabe–Ito orange), so that it cannot be read as a
/// second ego car.
pub const GOAL: Rgba = Rgba::rgb(230, 159, 0);
/// The goal-lane highlight: the goal colour, translucent.
pub const GOAL_BAND: Rgba = GOAL.with_alpha(80);
/// The flag pole at the goal and the goal band's outline.
pub const GOAL_POLE: Rgba = Rgba::rgb(40, 40, 40);
/// Overlay box fill and border, and all text.
pub const OVERLAY_FILL: Rgba = Rgba::rgb(250, 250, 245);
pub const OVERLAY_BORDER: Rgba = Rgba::rgb(60, 60, 60);
pub const TEXT: Rgba = Rgba::rgb(20, 20, 20);
/// Background of multi-panel figures (paper white).
pub const FIGURE_BACKGROUND: Rgba = Rgba::rgb(255, 255, 255);
/// Trails are drawn in the role colour darkened by this factor.
pub const TRAIL_DARKEN: f32 = 0.7;

/// The opaque colours a frame is made of, translucent ones composited over what they
/// cover. The GIF palette starts with these so that they come out exactly.
pub fn exact_frame_colors() -> Vec<Rgba> {
    let mut colors = vec![
        BACKGROUND,
        ROAD,
        MARKING,
        MARKING_LINE,
        EGO,
        OTHER,
        CRASHED,
        EGO.darker(WINDSHIELD_DARKEN),
        OTHER.darker(WINDSHIELD_DARKEN),
        CRASHED.darker(WINDSHIELD_DARKEN),
        EGO.darker(TRAIL_DARKEN),
        OTHER.darker(TRAIL_DARKEN),
        CRASHED.darker(TRAIL_DARKEN),
        OUTLINE,
        GOAL,
        GOAL_POLE,
        OVERLAY_FILL,
        OVERLAY_BORDER,
        TEXT,
        FIGURE_BACKGROUND,
    ];
    for below in [ROAD, MARKING, MARKING_LINE] {
        colors.push(GOAL_BAND.over(below));
    }
    // Anti-aliased text on the overlay box: every coverage step the text rasteriser
    // produces, so that GIF captions keep their smooth edges exactly.
    for level in 1..crate::font::COVERAGE_LEVELS {
        colors.push(TEXT.blend_over(OVERLAY_FILL, crate::font::coverage_of_level(level)));
    }
    let mut unique = Vec::with_capacity(colors.len());
    for c in colors {
        if !unique.contains(&c) {
            unique.push(c);
        }
    }
    unique
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_blends_by_alpha() {
        assert_eq!(EGO.over(ROAD), EGO);
        assert_eq!(EGO.with_alpha(0).over(ROAD), ROAD);
        let half = Rgba::rgb(200, 0, 100)
            .with_alpha(128)
            .over(Rgba::rgb(0, 200, 100));
        assert_eq!((half.r, half.g, half.b), (100, 100, 100));
    }

    #[test]
    fn exact_colors_are_unique_and_opaque() {
        let colors = exact_frame_colors();
        assert!(colors.iter().all(|c| c.is_opaque()));
        for (i, a) in colors.iter().enumerate() {
            assert!(!colors[i + 1..].contains(a));
        }
    }
}
