//! The drawing as a list of picture-space primitives. The scene is turned into this list
//! once; the raster (PNG/GIF) and vector (SVG) back ends draw the same list, so the two
//! outputs show the same picture. Points and text live in shared buffers, so a list can
//! be cleared and refilled for each frame without allocating.

use crate::color::Rgba;
use std::ops::Range;

/// One primitive. Coordinates are picture pixels (y down).
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A filled closed polygon (non-zero winding), anti-aliased.
    Polygon { points: Range<usize>, fill: Rgba },
    /// A stroked polyline (closed when `closed`), round joins and caps.
    Polyline {
        points: Range<usize>,
        stroke: Rgba,
        width_px: f32,
        closed: bool,
    },
    /// An axis-aligned rectangle on whole pixels (text boxes), with an optional border.
    Rect {
        x: i32,
        y: i32,
        w: u32,
        h: u32,
        fill: Rgba,
        border: Option<Rgba>,
    },
    /// One line of DejaVu Sans text of `size_px`; (x, y) is the top-left corner of its
    /// line box (px).
    Text {
        text: Range<usize>,
        x: i32,
        y: i32,
        size_px: u32,
        color: Rgba,
    },
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct DisplayList {
    pub items: Vec<Item>,
    pub points: Vec<[f32; 2]>,
    pub text: String,
    /// Colour the whole picture starts with.
    pub background: Option<Rgba>,
}

impl DisplayList {
    pub fn clear(&mut self) {
        self.items.clear();
        self.points.clear();
        self.text.clear();
        self.background = None;
    }

    /// Starts a run of points; finish it with [`DisplayList::polygon`] or
    /// [`DisplayList::polyline`].
    pub fn begin(&self) -> usize {
        self.points.len()
    }

    #[inline]
    pub fn push_point(&mut self, x: f64, y: f64) {
        self.points.push([x as f32, y as f32]);
    }

    /// Closes the points pushed since `start` into a filled polygon (dropped when it has
    /// fewer than three points).
    pub fn polygon(&mut self, start: usize, fill: Rgba) {
        let points = start..self.points.len();
        if points.len() >= 3 {
            self.items.push(Item::Polygon { points, fill });
        } else {
            self.points.truncate(start);
        }
    }

    /// Turns the points pushed since `start` into a stroked polyline (dropped when it has
    /// fewer than two points).
    pub fn polyline(&mut self, start: usize, stroke: Rgba, width_px: f32, closed: bool) {
        let points = start..self.points.len();
        if points.len() >= 2 {
            self.items.push(Item::Polyline {
                points,
                stroke,
                width_px,
                closed,
            });
        } else {
            self.points.truncate(start);
        }
    }

    pub fn rect(&mut self, x: i32, y: i32, w: u32, h: u32, fill: Rgba, border: Option<Rgba>) {
        self.items.push(Item::Rect {
            x,
            y,
            w,
            h,
            fill,
            border,
        });
    }

    pub fn text(&mut self, text: &str, x: i32, y: i32, size_px: u32, color: Rgba) {
        let start = self.text.len();
        self.text.push_str(text);
        self.items.push(Item::Text {
            text: start..self.text.len(),
            x,
            y,
            size_px,
            color,
        });
    }

    pub fn points_of(&self, range: &Range<usize>) -> &[[f32; 2]] {
        &self.points[range.clone()]
    }

    pub fn text_of(&self, range: &Range<usize>) -> &str {
        &self.text[range.clone()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ROAD;

    #[test]
    fn degenerate_shapes_are_dropped_with_their_points() {
        let mut list = DisplayList::default();
        let s = list.begin();
        list.push_point(0.0, 0.0);
        list.push_point(1.0, 0.0);
        list.polygon(s, ROAD);
        assert!(list.items.is_empty() && list.points.is_empty());
        let s = list.begin();
        list.push_point(0.0, 0.0);
        list.polyline(s, ROAD, 1.0, false);
        assert!(list.items.is_empty() && list.points.is_empty());
        let s = list.begin();
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)] {
            list.push_point(x, y);
        }
        list.polygon(s, ROAD);
        assert_eq!(
            list.items,
            vec![Item::Polygon {
                points: 0..3,
                fill: ROAD
            }]
        );
        list.clear();
        assert!(list.items.is_empty() && list.points.is_empty() && list.text.is_empty());
    }
}
