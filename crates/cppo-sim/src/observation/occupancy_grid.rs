//! highway-env's OccupancyGrid observation (`OccupancyGridObservation.observe` with
//! `fill_road_layer_by_lanes`), written into a caller's `&mut [f32]` without allocating
//! once its scratch has grown.
//!
//! Layout: numpy's C order of highway-env's `(features, nx, ny)` grid, the value of layer
//! `l` in cell (i, j) at `l·nx·ny + i·ny + j`. Cell i covers the observer-relative
//! x ∈ [x_min + i·step_x, x_min + (i + 1)·step_x), cell j the same along y, in world axes or
//! (`align_to_vehicle_axes`) in the observer's axes.
//!
//! What highway-env computes, and this module with it, operation for operation:
//! * Every road vehicle is observed, the observer included, without a distance cut. Its
//!   values are `Vehicle.to_dict(observer)`: x, y, vx, vy relative to the observer, cos_d
//!   and sin_d the real ones (`to_dict` defaults to `observe_intentions = True`).
//! * Every feature with a range is mapped from it to [−1, 1] (`utils.lmap`); with no
//!   `features_range` (or an empty one) only vx and vy have one, ±80 m/s. The cell comes from
//!   x and y mapped back from [−1, 1] when they have a range: the round trip is not exact,
//!   and cells at a boundary follow it.
//! * Vehicles are written from the last of the road's list to the first, so the earliest
//!   one wins a shared cell.
//! * An `on_road` layer gets 1 in the cell of every waypoint of every lane, lanes in graph
//!   order: `np.arange(s0 − 100, s0 + 100, min(step)).clip(0, L)`, s0 the observer's
//!   longitudinal coordinate on that lane.
//! * The grid starts as NaN; `clip` clamps to [−1, 1] (NaN stays); `as_image` maps to
//!   `uint8((clip(v) + 1) / 2 · 255)`; NaN (a cell nothing wrote) becomes 0 last.

use crate::math::{fused_mul_add, lmap, Vec2};
use crate::observation::kinematics::{feature_value, Feature};
use crate::road::network::RoadNetwork;
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Most cells along one axis.
pub const MAX_GRID_CELLS_PER_AXIS: usize = 4096;
/// Most layers.
pub const MAX_GRID_FEATURES: usize = 64;
/// Smallest cell (m). The road layer places 200 m / min(step) waypoints on every lane, so a
/// step near zero would stall an observation (highway-env would stall too).
pub const MIN_GRID_STEP_M: f64 = 0.01;
/// `fill_road_layer_by_lanes`'s `lane_perception_distance` (m): waypoints from 100 m before
/// to 100 m after the observer's projection on each lane.
pub const LANE_PERCEPTION_DISTANCE_M: f64 = 100.0;
/// The default vx, vy range: ±2 · `Vehicle.MAX_SPEED` (m/s).
const DEFAULT_SPEED_RANGE_MPS: [f64; 2] = [-80.0, 80.0];

const FEATURE_COUNT: usize = Feature::ALL.len();

/// Configuration of the OccupancyGrid observation: highway-env's keys with units in the
/// names, and the class defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OccupancyGridConfig {
    /// Layers, in order. Default presence, vx, vy, on_road.
    pub features: Vec<Feature>,
    /// `grid_size`: [[x_min, x_max], [y_min, y_max]] relative to the observer (m).
    /// Default ±27.5 m on both axes.
    pub grid_size_m: [[f64; 2]; 2],
    /// `grid_step`: cell size along x and y (m). Default [5, 5] (an 11 × 11 grid).
    pub grid_step_m: [f64; 2],
    /// [min, max] per feature, mapped to [−1, 1]. `None` or empty: vx, vy ∈ ±80 m/s. A
    /// non-empty map replaces those defaults (vx, vy then stay raw unless listed).
    pub features_range: Option<BTreeMap<Feature, [f64; 2]>>,
    /// Must be false: highway-env raises NotImplementedError for absolute grids.
    pub absolute: bool,
    /// Cells in the observer's frame (x forward, y to its right) instead of world axes.
    pub align_to_vehicle_axes: bool,
    /// Clamp values to [−1, 1]. Default true.
    pub clip: bool,
    /// Values as uint8 image levels 0..=255 (written as f32).
    pub as_image: bool,
}

impl Default for OccupancyGridConfig {
    fn default() -> Self {
        OccupancyGridConfig {
            features: vec![Feature::Presence, Feature::Vx, Feature::Vy, Feature::OnRoad],
            grid_size_m: [[-27.5, 27.5], [-27.5, 27.5]],
            grid_step_m: [5.0, 5.0],
            features_range: None,
            absolute: false,
            align_to_vehicle_axes: false,
            clip: true,
            as_image: false,
        }
    }
}

/// An [`OccupancyGridConfig`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("occupancy grid observation: {field}: {expected}")]
pub struct OccupancyGridConfigError {
    pub field: String,
    pub expected: String,
}

impl OccupancyGridConfig {
    /// highway-env's `floor((max − min) / step)` along `axis`, before the cast to intp.
    fn cells_along(&self, axis: usize) -> f64 {
        let [lo, hi] = self.grid_size_m[axis];
        ((hi - lo) / self.grid_step_m[axis]).floor()
    }

    /// `[features, nx, ny]`, the shape of highway-env's grid (meaningful for a valid config).
    pub fn shape(&self) -> [usize; 3] {
        // The saturating cast maps what `validate` rejects (NaN, negative) to 0.
        [
            self.features.len(),
            self.cells_along(0) as usize,
            self.cells_along(1) as usize,
        ]
    }

    /// Length of the output buffer: features × nx × ny.
    pub fn len(&self) -> usize {
        let [f, nx, ny] = self.shape();
        f.saturating_mul(nx).saturating_mul(ny)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn validate(&self) -> Result<(), OccupancyGridConfigError> {
        let err = |field: &str, expected: &str| {
            Err(OccupancyGridConfigError {
                field: field.to_string(),
                expected: expected.to_string(),
            })
        };
        if self.features.is_empty() || self.features.len() > MAX_GRID_FEATURES {
            return err("features", &format!("1 to {MAX_GRID_FEATURES} features"));
        }
        if self.absolute {
            return err(
                "absolute",
                "false (highway-env's OccupancyGrid raises NotImplementedError for absolute grids)",
            );
        }
        if !self.grid_size_m.iter().flatten().all(|x| x.is_finite()) {
            return err("grid_size_m", "finite bounds (m)");
        }
        if !self
            .grid_step_m
            .iter()
            .all(|&s| s.is_finite() && s >= MIN_GRID_STEP_M)
        {
            return err(
                "grid_step_m",
                &format!("finite steps of at least {MIN_GRID_STEP_M} m"),
            );
        }
        for axis in 0..2 {
            let n = self.cells_along(axis);
            if !(n >= 1.0 && n <= MAX_GRID_CELLS_PER_AXIS as f64) {
                return err(
                    "grid_size_m",
                    &format!(
                        "1 to {MAX_GRID_CELLS_PER_AXIS} cells along each axis ((max − min) / step)"
                    ),
                );
            }
        }
        if let Some(ranges) = &self.features_range {
            for (f, [lo, hi]) in ranges {
                if !(lo.is_finite() && hi.is_finite() && lo != hi) {
                    return err(
                        &format!("features_range.{}", f.name()),
                        "finite, distinct [min, max]",
                    );
                }
            }
        }
        Ok(())
    }

    /// The range of each feature (indexed by `Feature as usize`), defaults applied.
    fn ranges(&self) -> [Option<[f64; 2]>; FEATURE_COUNT] {
        let mut out = [None; FEATURE_COUNT];
        match &self.features_range {
            // highway-env's `if not self.features_range` replaces an empty dict too.
            Some(ranges) if !ranges.is_empty() => {
                for (&f, &range) in ranges {
                    out[f as usize] = Some(range);
                }
            }
            _ => {
                out[Feature::Vx as usize] = Some(DEFAULT_SPEED_RANGE_MPS);
                out[Feature::Vy as usize] = Some(DEFAULT_SPEED_RANGE_MPS);
            }
        }
        out
    }
}

/// Reusable buffers of [`observe_occupancy_grid`].
#[derive(Debug, Clone, Default)]
pub struct OccupancyGridScratch {
    /// highway-env's float64 grid, before the clip and the cast.
    grid: Vec<f64>,
}

impl OccupancyGridScratch {
    /// Buffers for grids of up to `len` values (no allocation below that).
    pub fn with_capacity(len: usize) -> Self {
        OccupancyGridScratch {
            grid: Vec::with_capacity(len),
        }
    }
}

/// The grid's placement around the observer (`pos_to_index`).
struct GridFrame {
    observer: Vec2,
    align: bool,
    cos: f64,
    sin: f64,
    min: [f64; 2],
    step: [f64; 2],
    nx: usize,
    ny: usize,
}

impl GridFrame {
    /// Flat cell index (i·ny + j) of an observer-relative position, if inside the grid.
    #[inline]
    fn cell(&self, x: f64, y: f64) -> Option<usize> {
        let (x, y) = if self.align {
            // `np.array([[c, s], [-s, c]]) @ position` goes to OpenBLAS's dgemv, which on
            // the recording machine (OpenBLAS 0.3.31, Haswell kernel) rounds each row as
            // fma(row[0], x, row[1]·y): measured on 20 000 random rotations, and pinned by
            // the boundary probes of the golden test.
            (
                fused_mul_add(self.cos, x, self.sin * y),
                fused_mul_add(-self.sin, x, self.cos * y),
            )
        } else {
            (x, y)
        };
        let i = ((x - self.min[0]) / self.step[0]).floor();
        let j = ((y - self.min[1]) / self.step[1]).floor();
        // NaN compares false: outside (highway-env's `int(nan)` would raise).
        if i >= 0.0 && i < self.nx as f64 && j >= 0.0 && j < self.ny as f64 {
            Some(i as usize * self.ny + j as usize)
        } else {
            None
        }
    }
}

/// Column `f` of `v.to_dict(observer)` after `normalize`.
#[inline]
fn vehicle_value(
    f: Feature,
    v: &Vehicle,
    observer: &Vehicle,
    network: &RoadNetwork,
    ranges: &[Option<[f64; 2]>; FEATURE_COUNT],
) -> f64 {
    let mut value = feature_value(f, v, network, true);
    if f.is_relative() {
        value -= feature_value(f, observer, network, true);
    }
    match ranges[f as usize] {
        Some(range) => lmap(value, range, [-1.0, 1.0]),
        None => value,
    }
}

/// numpy's `np.arange(start, stop, step)` of doubles, element by element.
struct Arange {
    start: f64,
    step: f64,
    /// `(start + step) − start`, the increment of the `fill` loop.
    delta: f64,
    len: usize,
}

impl Arange {
    /// The length is ceil((stop − start) / step) in floating point: 40 or 41 for a 200 m
    /// span of 5 m steps. An empty range for a NaN or infinite length (numpy raises there).
    #[inline]
    fn new(start: f64, stop: f64, step: f64) -> Arange {
        let len = ((stop - start) / step).ceil();
        let len = if len >= 1.0 && len.is_finite() {
            len as usize
        } else {
            0
        };
        Arange {
            start,
            step,
            delta: (start + step) - start,
            len,
        }
    }

    /// Element k: `start`, `start + step`, then numpy's `fill`: `start + k·delta`.
    #[inline]
    fn get(&self, k: usize) -> f64 {
        match k {
            0 => self.start,
            1 => self.start + self.step,
            _ => self.start + k as f64 * self.delta,
        }
    }
}

/// `fill_road_layer_by_lanes` into one layer (`nx·ny` values).
fn fill_road_layer(network: &RoadNetwork, frame: &GridFrame, layer: &mut [f64]) {
    // `np.amin(self.grid_step)`.
    let spacing = frame.step[0].min(frame.step[1]);
    for (_, lane) in network.lanes() {
        let (origin, _) = lane.local_coordinates(frame.observer);
        let waypoints = Arange::new(
            origin - LANE_PERCEPTION_DISTANCE_M,
            origin + LANE_PERCEPTION_DISTANCE_M,
            spacing,
        );
        let mut previous = f64::NAN;
        for k in 0..waypoints.len {
            let s = waypoints.get(k);
            // `.clip(0, lane.length)`: numpy's min(max(s, 0), L).
            let s = if s > 0.0 { s } else { 0.0 };
            let s = if s < lane.length_m { s } else { lane.length_m };
            // The clip repeats 0 and L: the same waypoint, the same cell.
            if s == previous {
                continue;
            }
            previous = s;
            let p = lane.position(s, 0.0) - frame.observer;
            if let Some(cell) = frame.cell(p.x, p.y) {
                layer[cell] = 1.0;
            }
        }
    }
}

/// Write the OccupancyGrid observation of `vehicles[observer]` into `out` (length
/// [`OccupancyGridConfig::len`], C order feature × x-cell × y-cell), as highway-env's
/// `observe` returns it (float32; with `as_image`, the uint8 levels as f32). `cfg` must
/// be valid ([`OccupancyGridConfig::validate`]).
///
/// # Panics
/// If `out` has the wrong length or `observer` is out of range (programming errors).
pub fn observe_occupancy_grid(
    cfg: &OccupancyGridConfig,
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    scratch: &mut OccupancyGridScratch,
    out: &mut [f32],
) {
    let [_, nx, ny] = cfg.shape();
    assert_eq!(out.len(), cfg.len(), "occupancy grid buffer length");
    assert!(observer < vehicles.len(), "observer index out of range");
    let cells = nx * ny;
    let ego = &vehicles[observer];
    let frame = GridFrame {
        observer: ego.position,
        align: cfg.align_to_vehicle_axes,
        cos: ego.heading.cos(),
        sin: ego.heading.sin(),
        min: [cfg.grid_size_m[0][0], cfg.grid_size_m[1][0]],
        step: cfg.grid_step_m,
        nx,
        ny,
    };
    let ranges = cfg.ranges();
    let grid = &mut scratch.grid;
    grid.clear();
    grid.resize(out.len(), f64::NAN);

    // Vehicle layers. highway-env loops layers, then vehicles from the last; the cell of a
    // vehicle is the same in every layer, so one pass over the vehicles writes them all.
    if cfg.features.iter().any(|&f| f != Feature::OnRoad) {
        for v in vehicles.iter().rev() {
            let mut x = vehicle_value(Feature::X, v, ego, network, &ranges);
            let mut y = vehicle_value(Feature::Y, v, ego, network, &ranges);
            if let Some(range) = ranges[Feature::X as usize] {
                x = lmap(x, [-1.0, 1.0], range);
            }
            if let Some(range) = ranges[Feature::Y as usize] {
                y = lmap(y, [-1.0, 1.0], range);
            }
            let Some(cell) = frame.cell(x, y) else {
                continue;
            };
            for (layer, &f) in cfg.features.iter().enumerate() {
                if f != Feature::OnRoad {
                    grid[layer * cells + cell] = vehicle_value(f, v, ego, network, &ranges);
                }
            }
        }
    }

    // Road layers: every on_road layer is the same, so fill the first and copy it.
    let mut first_road_layer = None;
    for (layer, &f) in cfg.features.iter().enumerate() {
        if f != Feature::OnRoad {
            continue;
        }
        let range = layer * cells..(layer + 1) * cells;
        match first_road_layer {
            None => {
                fill_road_layer(network, &frame, &mut grid[range.clone()]);
                first_road_layer = Some(range.start);
            }
            Some(start) => grid.copy_within(start..start + cells, range.start),
        }
    }

    for (o, &g) in out.iter_mut().zip(grid.iter()) {
        let mut v = g;
        // `np.clip(obs, -1, 1)`; like f64::clamp it keeps NaN (and −0).
        if cfg.clip {
            v = v.clamp(-1.0, 1.0);
        }
        if cfg.as_image {
            // `.astype(np.uint8)` truncates; numpy casts the NaN of an empty cell to 0 on
            // x86-64 (with a RuntimeWarning), as Rust's saturating cast does.
            v = f64::from(((v.clamp(-1.0, 1.0) + 1.0) / 2.0 * 255.0) as u8);
        }
        // `np.nan_to_num(obs).astype(float32)`: ±inf becomes ±f64::MAX, which rounds back to
        // ±inf in float32, so only NaN changes.
        *o = if v.is_nan() { 0.0 } else { v as f32 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::test_scene::{car, ego};
    use proptest::prelude::*;

    fn observe(cfg: &OccupancyGridConfig, net: &RoadNetwork, vs: &[Vehicle], k: usize) -> Vec<f32> {
        let mut out = vec![f32::NAN; cfg.len()];
        let mut scratch = OccupancyGridScratch::default();
        observe_occupancy_grid(cfg, net, vs, k, &mut scratch, &mut out);
        out
    }

    const UP: f64 = -std::f64::consts::FRAC_PI_2;

    #[test]
    fn default_shape_cells_and_first_vehicle_wins() {
        let net = RoadNetwork::intersection(1);
        let cfg = OccupancyGridConfig::default();
        cfg.validate().unwrap();
        assert_eq!(cfg.shape(), [4, 11, 11]);
        let vehicles = vec![
            car(&net, 0, 2.0, 31.0, UP, 8.0), // 19 m ahead (y − 19): cell (5, 1)
            ego(&net, 2.0, 50.0, UP, 4.0),
            car(&net, 2, 3.0, 32.0, UP, 2.0), // the same cell as vehicle 0: loses
            car(&net, 3, 2.0, 80.0, UP, 8.0), // 30 m behind: outside
        ];
        let out = observe(&cfg, &net, &vehicles, 1);
        let at = |layer: usize, i: usize, j: usize| out[layer * 121 + i * 11 + j];
        // The observer at the centre cell; its own relative velocity is 0.
        assert_eq!(at(0, 5, 5), 1.0);
        assert_eq!(at(2, 5, 5), 0.0);
        // Vehicle 0 ((0, −19) relative) wins over vehicle 2: vy = (−8 + 4) / 80.
        assert_eq!(at(0, 5, 1), 1.0);
        let want = lmap(8.0 * UP.sin() - 4.0 * UP.sin(), [-80.0, 80.0], [-1.0, 1.0]);
        assert!(
            (f64::from(at(2, 5, 1)) - want).abs() < 1e-6,
            "{}",
            at(2, 5, 1)
        );
        assert_eq!(out[..121].iter().filter(|&&p| p == 1.0).count(), 2);
        // The road: the ego's inbound lane runs along x = 2 (cell i = 5) through the grid,
        // and a corner cell is off-road.
        assert!((0..11).all(|j| at(3, 5, j) == 1.0));
        assert_eq!(at(3, 0, 10), 0.0);
        assert!(out.iter().all(|v| (-1.0..=1.0).contains(v)));
    }

    #[test]
    fn aligned_ranged_image_and_unclipped() {
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![
            ego(&net, 2.0, 50.0, UP, 4.0),
            car(&net, 1, 2.0, 40.0, UP, 8.0), // 10 m ahead
        ];
        // In the ego's frame "ahead" is +x: cell i = 5 + 2, j = 5.
        let cfg = OccupancyGridConfig {
            align_to_vehicle_axes: true,
            features: vec![Feature::Presence, Feature::X, Feature::Y],
            features_range: Some(
                [(Feature::X, [-27.5, 27.5]), (Feature::Y, [-27.5, 27.5])]
                    .into_iter()
                    .collect(),
            ),
            ..OccupancyGridConfig::default()
        };
        let out = observe(&cfg, &net, &vehicles, 0);
        assert_eq!(out[7 * 11 + 5], 1.0);
        // y is normalised (world −10 m → −10/27.5) and vx is no longer (the map replaces
        // the defaults; not a layer here anyway).
        assert!((f64::from(out[2 * 121 + 7 * 11 + 5]) + 10.0 / 27.5).abs() < 1e-6);
        // As an image: presence 255, x = 0 → 127, empty cells 0.
        let image = OccupancyGridConfig {
            as_image: true,
            ..cfg.clone()
        };
        let out = observe(&image, &net, &vehicles, 0);
        assert_eq!(out[7 * 11 + 5], 255.0);
        assert_eq!(out[121 + 5 * 11 + 5], 127.0);
        assert_eq!(out[0], 0.0);
        // Unclipped raw vy: the other car moves 8 m/s up, the ego 4 m/s: −4 m/s relative.
        let raw = OccupancyGridConfig {
            features: vec![Feature::Vy],
            features_range: Some([(Feature::Heading, [-4.0, 4.0])].into_iter().collect()),
            clip: false,
            ..OccupancyGridConfig::default()
        };
        let out = observe(&raw, &net, &vehicles, 0);
        assert!((out[5 * 11 + 3] + 4.0).abs() < 1e-6, "{}", out[5 * 11 + 3]);
    }

    #[test]
    fn repeated_road_layers_match_and_scratch_is_reused() {
        let net = RoadNetwork::intersection(1);
        let vehicles = vec![ego(&net, -10.0, 2.0, 0.0, 5.0)];
        let cfg = OccupancyGridConfig {
            features: vec![Feature::OnRoad, Feature::Presence, Feature::OnRoad],
            grid_step_m: [2.0, 2.5],
            ..OccupancyGridConfig::default()
        };
        cfg.validate().unwrap();
        assert_eq!(cfg.shape(), [3, 27, 22]);
        let mut scratch = OccupancyGridScratch::with_capacity(cfg.len());
        let mut out = vec![0.0; cfg.len()];
        observe_occupancy_grid(&cfg, &net, &vehicles, 0, &mut scratch, &mut out);
        let cells = 27 * 22;
        assert_eq!(out[..cells], out[2 * cells..]);
        assert!(out[..cells].iter().filter(|&&v| v == 1.0).count() > 50);
        let capacity = scratch.grid.capacity();
        observe_occupancy_grid(&cfg, &net, &vehicles, 0, &mut scratch, &mut out);
        assert_eq!(scratch.grid.capacity(), capacity);
    }

    #[test]
    fn validation_names_the_field() {
        let field = |f: &dyn Fn(&mut OccupancyGridConfig)| {
            let mut c = OccupancyGridConfig::default();
            f(&mut c);
            c.validate().unwrap_err().field
        };
        assert_eq!(field(&|c| c.absolute = true), "absolute");
        assert_eq!(field(&|c| c.features.clear()), "features");
        assert_eq!(field(&|c| c.grid_step_m[1] = 0.0), "grid_step_m");
        assert_eq!(field(&|c| c.grid_step_m[0] = f64::NAN), "grid_step_m");
        assert_eq!(
            field(&|c| c.grid_size_m[0][1] = f64::INFINITY),
            "grid_size_m"
        );
        assert_eq!(field(&|c| c.grid_size_m[1] = [1.0, 0.0]), "grid_size_m");
        assert_eq!(field(&|c| c.grid_size_m[0] = [0.0, 4.0]), "grid_size_m"); // 0 cells
        assert_eq!(
            field(&|c| {
                c.grid_size_m[0] = [0.0, 4097.0];
                c.grid_step_m[0] = 1.0;
            }),
            "grid_size_m"
        );
        assert_eq!(
            field(&|c| c.features_range = Some([(Feature::Vx, [1.0, 1.0])].into())),
            "features_range.vx"
        );
        let json = r#"{"features": ["presence", "on_road"], "grid_step_m": [2, 2],
                       "features_range": {"x": [-10, 10]}}"#;
        let c: OccupancyGridConfig = serde_json::from_str(json).unwrap();
        c.validate().unwrap();
        assert_eq!(c.shape(), [2, 27, 27]);
        assert!(c.clip && !c.as_image);
        assert!(serde_json::from_str::<OccupancyGridConfig>(r#"{"grid_size": 1}"#).is_err());
        let back: OccupancyGridConfig =
            serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn arange_matches_numpy() {
        // np.arange(o - 100, o + 100, 5) for o = -156.8304428308679 (the span rounds to
        // 200.00000000000003: 41 elements) and o = 0.1 (40), values recorded from numpy.
        let o = -156.8304428308679;
        let a = Arange::new(o - 100.0, o + 100.0, 5.0);
        assert_eq!(a.len, 41);
        assert_eq!(a.get(0), -256.8304428308679);
        assert_eq!(a.get(1), -251.83044283086792);
        assert_eq!(a.get(2), -246.83044283086792);
        assert_eq!(a.get(40), -56.83044283086792);
        let a = Arange::new(0.1 - 100.0, 0.1 + 100.0, 5.0);
        assert_eq!((a.len, a.get(39)), (40, 95.1));
        assert_eq!(Arange::new(0.0, f64::NAN, 5.0).len, 0);
        assert_eq!(Arange::new(1.0, 0.0, 5.0).len, 0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn presence_is_binary_values_clipped_and_the_observer_is_present(
            ex in -60.0f64..60.0, ey in -60.0f64..60.0, eh in -4.0f64..4.0, es in 0.0f64..15.0,
            others in prop::collection::vec(
                (-80.0f64..80.0, -80.0f64..80.0, -4.0f64..4.0, -5.0f64..40.0), 0..8),
            align in any::<bool>(), as_image in any::<bool>(),
            step in (1.0f64..6.0, 1.0f64..6.0), lo in (-30.0f64..-0.5, -30.0f64..-0.5),
        ) {
            let net = RoadNetwork::intersection(1);
            let mut vehicles = vec![ego(&net, ex, ey, eh, es)];
            for (k, &(x, y, h, s)) in others.iter().enumerate() {
                vehicles.push(car(&net, k as u32, x, y, h, s));
            }
            let observer = vehicles.len() / 2;
            let cfg = OccupancyGridConfig {
                features: Feature::ALL.to_vec(),
                grid_size_m: [[lo.0, lo.0 + 40.0], [lo.1, lo.1 + 40.0]],
                grid_step_m: [step.0, step.1],
                features_range: Some([(Feature::X, [-40.0, 40.0]), (Feature::Vx, [-10.0, 10.0])].into()),
                align_to_vehicle_axes: align,
                as_image,
                ..OccupancyGridConfig::default()
            };
            cfg.validate().unwrap();
            let out = observe(&cfg, &net, &vehicles, observer);
            let [_, nx, ny] = cfg.shape();
            let cells = nx * ny;
            let (low, present) = if as_image { (0.0, 255.0) } else { (-1.0, 1.0) };
            prop_assert!(out.iter().all(|&v| (low..=present).contains(&v)));
            prop_assert!(out[..cells].iter().all(|&p| p == 0.0 || p == present));
            let road = &out[(Feature::ALL.len() - 1) * cells..];
            prop_assert!(road.iter().all(|&p| p == 0.0 || p == present));
            // The observer sits at relative (0, 0), inside every grid here (lo < 0 < lo + 40).
            let i = ((0.0 - lo.0) / step.0).floor() as usize;
            let j = ((0.0 - lo.1) / step.1).floor() as usize;
            prop_assert_eq!(out[i * ny + j], present);
        }
    }
}
