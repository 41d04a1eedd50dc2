//! The world-to-picture mapping. Both frames are y-down (highway-env's world frame is its
//! screen frame), so the mapping is a scale and a shift with no flip.

use cppo_sim::math::Vec2;

/// Maps world metres to picture pixels. Pixel (i, j) covers `[i, i+1) × [j, j+1)`; its
/// centre is at `(i + 0.5, j + 0.5)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// World point (m) at the picture centre.
    pub center_m: Vec2,
    /// Scale (px per m).
    pub scale_px_per_m: f64,
    pub width_px: u32,
    pub height_px: u32,
}

impl Viewport {
    /// Picture coordinates (px) of a world point (m).
    #[inline]
    pub fn world_to_px(&self, p: Vec2) -> (f64, f64) {
        (
            (p.x - self.center_m.x) * self.scale_px_per_m + self.width_px as f64 / 2.0,
            (p.y - self.center_m.y) * self.scale_px_per_m + self.height_px as f64 / 2.0,
        )
    }

    /// World point (m) of picture coordinates (px); the inverse of [`Viewport::world_to_px`].
    #[inline]
    pub fn px_to_world(&self, px: f64, py: f64) -> Vec2 {
        Vec2::new(
            (px - self.width_px as f64 / 2.0) / self.scale_px_per_m + self.center_m.x,
            (py - self.height_px as f64 / 2.0) / self.scale_px_per_m + self.center_m.y,
        )
    }

    /// The pixel (column, row) holding a world point, or `None` when it is off the picture.
    pub fn pixel_of(&self, p: Vec2) -> Option<(u32, u32)> {
        let (x, y) = self.world_to_px(p);
        let inside = x >= 0.0 && y >= 0.0 && x < self.width_px as f64 && y < self.height_px as f64;
        inside.then(|| (x.floor() as u32, y.floor() as u32))
    }

    /// World rectangle (m) the picture shows: (min corner, max corner).
    pub fn world_bounds(&self) -> (Vec2, Vec2) {
        (
            self.px_to_world(0.0, 0.0),
            self.px_to_world(self.width_px as f64, self.height_px as f64),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_maps_to_picture_middle() {
        let v = Viewport {
            center_m: Vec2::new(3.0, -2.0),
            scale_px_per_m: 5.0,
            width_px: 600,
            height_px: 400,
        };
        assert_eq!(v.world_to_px(Vec2::new(3.0, -2.0)), (300.0, 200.0));
        // y-down: a point further down the world is further down the picture.
        assert_eq!(v.world_to_px(Vec2::new(4.0, 0.0)), (305.0, 210.0));
        assert_eq!(v.pixel_of(Vec2::new(100.0, 0.0)), None);
        let (lo, hi) = v.world_bounds();
        assert_eq!((lo, hi), (Vec2::new(-57.0, -42.0), Vec2::new(63.0, 38.0)));
    }
}
