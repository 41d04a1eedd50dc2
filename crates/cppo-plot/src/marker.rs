//! Point markers of distinct shapes, so that series differ by more than colour (print in grey,
//! colour-vision deficiencies).

use plotters::element::{Drawable, PointCollection};
use plotters::style::ShapeStyle;
use plotters_backend::{BackendCoord, DrawingBackend, DrawingErrorKind};

/// Marker shape; series take them in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    Circle,
    Square,
    Triangle,
    Diamond,
}

impl MarkerShape {
    const ALL: [MarkerShape; 4] = [Self::Circle, Self::Square, Self::Triangle, Self::Diamond];

    /// Shape of the `index`-th series.
    pub fn for_series(index: usize) -> Self {
        Self::ALL[index % Self::ALL.len()]
    }
}

/// A filled marker of `radius_px` centred on `at`.
pub struct PointMarker<Coord> {
    at: Coord,
    shape: MarkerShape,
    radius_px: i32,
    style: ShapeStyle,
}

impl<Coord> PointMarker<Coord> {
    pub fn new(at: Coord, shape: MarkerShape, radius_px: i32, style: ShapeStyle) -> Self {
        Self {
            at,
            shape,
            radius_px,
            style,
        }
    }
}

impl<'a, Coord> PointCollection<'a, Coord> for &'a PointMarker<Coord> {
    type Point = &'a Coord;
    type IntoIter = std::iter::Once<&'a Coord>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<Coord, DB: DrawingBackend> Drawable<DB> for PointMarker<Coord> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = points.next() else {
            return Ok(());
        };
        let r = self.radius_px;
        match self.shape {
            MarkerShape::Circle => backend.draw_circle((x, y), r as u32, &self.style, true),
            // Squares and diamonds of equal area to the circle look equally heavy.
            MarkerShape::Square => {
                let h = (f64::from(r) * 0.886).round() as i32;
                backend.draw_rect((x - h, y - h), (x + h, y + h), &self.style, true)
            }
            MarkerShape::Triangle => {
                let h = (f64::from(r) * 1.3).round() as i32;
                let base = (f64::from(h) * 0.866).round() as i32;
                backend.fill_polygon(
                    [(x, y - h), (x + base, y + h / 2), (x - base, y + h / 2)],
                    &self.style,
                )
            }
            MarkerShape::Diamond => {
                let h = (f64::from(r) * 1.25).round() as i32;
                backend.fill_polygon(
                    [(x, y - h), (x + h, y), (x, y + h), (x - h, y)],
                    &self.style,
                )
            }
        }
    }
}
