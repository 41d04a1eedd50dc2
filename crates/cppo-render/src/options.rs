//! Rendering options: picture size, world-to-pixel scale, view centre and which layers
//! are drawn.

use crate::error::{RenderError, Result};
use cppo_sim::math::Vec2;

/// Largest picture side accepted (px): keeps a typo from allocating gigabytes.
pub const MAX_SIDE_PX: u32 = 8192;
/// Text sizes accepted (px, the font's em size): below 6 px nothing is legible, above 128 px
/// a caption no longer fits a panel.
pub const MIN_FONT_PX: u32 = 6;
pub const MAX_FONT_PX: u32 = 128;

/// How one frame is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Picture width (px). Default 600, as highway-env's intersection viewer.
    pub width_px: u32,
    /// Picture height (px). Default 600.
    pub height_px: u32,
    /// World-to-picture scale (px per m). Default 5.0, which shows 120 m × 120 m at
    /// 600 × 600: the whole central box and the ego's spawn point 60–70 m up the approach.
    pub scale_px_per_m: f64,
    /// World point (m) at the picture centre when not following the ego. Default (0, 0),
    /// the middle of the intersection.
    pub center_m: Vec2,
    /// Centre the view on the ego vehicle when the scene has one. Default false.
    pub follow_ego: bool,
    /// Draw trajectory trails. Default true (a scene without trails draws none).
    pub show_trails: bool,
    /// Draw the text box with time, speed, action and outcome. Default true (a scene
    /// without an overlay draws none).
    pub show_overlay: bool,
    /// Highlight the ego's goal lane (translucent orange) and plant a flag on it. Default true.
    pub show_goal: bool,
    /// Longitudinal position (m) of the goal flag on the goal lane.
    /// Default 25.0, highway-env's arrival distance on an exit lane.
    pub goal_marker_s_m: f64,
    /// Size of the overlay text (px, DejaVu Sans em size). Default 16.
    pub overlay_font_px: u32,
    /// Longest chord (m) used to draw arcs as polygons. Default 0.5.
    pub arc_step_m: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width_px: 600,
            height_px: 600,
            scale_px_per_m: 5.0,
            center_m: Vec2::ZERO,
            follow_ego: false,
            show_trails: true,
            show_overlay: true,
            show_goal: true,
            goal_marker_s_m: 25.0,
            overlay_font_px: 16,
            arc_step_m: 0.5,
        }
    }
}

pub(crate) fn invalid(
    options: &'static str,
    field: &'static str,
    expected: &'static str,
    got: impl ToString,
) -> RenderError {
    RenderError::InvalidOption {
        options,
        field,
        expected,
        got: got.to_string(),
    }
}

impl RenderOptions {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let o = "RenderOptions";
        if self.width_px == 0 || self.width_px > MAX_SIDE_PX {
            return Err(invalid(o, "width_px", "1..=8192", self.width_px));
        }
        if self.height_px == 0 || self.height_px > MAX_SIDE_PX {
            return Err(invalid(o, "height_px", "1..=8192", self.height_px));
        }
        if !(self.scale_px_per_m.is_finite() && self.scale_px_per_m > 0.0) {
            return Err(invalid(
                o,
                "scale_px_per_m",
                "a finite number > 0",
                self.scale_px_per_m,
            ));
        }
        if !self.center_m.is_finite() {
            return Err(invalid(
                o,
                "center_m",
                "finite coordinates",
                format!("{:?}", self.center_m),
            ));
        }
        if !self.goal_marker_s_m.is_finite() {
            return Err(invalid(
                o,
                "goal_marker_s_m",
                "a finite number",
                self.goal_marker_s_m,
            ));
        }
        if !(MIN_FONT_PX..=MAX_FONT_PX).contains(&self.overlay_font_px) {
            return Err(invalid(
                o,
                "overlay_font_px",
                "6..=128",
                self.overlay_font_px,
            ));
        }
        if !(self.arc_step_m.is_finite() && self.arc_step_m >= 0.01) {
            return Err(invalid(
                o,
                "arc_step_m",
                "a finite number >= 0.01",
                self.arc_step_m,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        RenderOptions::default().validate().unwrap();
    }

    #[test]
    fn bad_fields_are_named() {
        let cases: Vec<(RenderOptions, &str)> = vec![
            (
                RenderOptions {
                    width_px: 0,
                    ..Default::default()
                },
                "width_px",
            ),
            (
                RenderOptions {
                    height_px: 100_000,
                    ..Default::default()
                },
                "height_px",
            ),
            (
                RenderOptions {
                    scale_px_per_m: f64::NAN,
                    ..Default::default()
                },
                "scale_px_per_m",
            ),
            (
                RenderOptions {
                    scale_px_per_m: -1.0,
                    ..Default::default()
                },
                "scale_px_per_m",
            ),
            (
                RenderOptions {
                    center_m: Vec2::new(f64::INFINITY, 0.0),
                    ..Default::default()
                },
                "center_m",
            ),
            (
                RenderOptions {
                    overlay_font_px: 0,
                    ..Default::default()
                },
                "overlay_font_px",
            ),
            (
                RenderOptions {
                    arc_step_m: 0.0,
                    ..Default::default()
                },
                "arc_step_m",
            ),
            (
                RenderOptions {
                    goal_marker_s_m: f64::NAN,
                    ..Default::default()
                },
                "goal_marker_s_m",
            ),
        ];
        for (opts, field) in cases {
            let err = opts.validate().unwrap_err().to_string();
            assert!(err.contains(field), "{err} should name {field}");
        }
    }
}
