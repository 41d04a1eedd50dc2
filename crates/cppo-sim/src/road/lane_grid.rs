//! A uniform grid over the network that makes the closest-lane search touch only the few
//! lanes that can win, while returning exactly what the full scan returns.
//!
//! For each cell with centre c and half-diagonal h, and each lane k:
//! * a lower bound `lb_k` of the lane's distance anywhere in the cell. The distance is at
//!   least the Euclidean distance to the centre line (straight lane: |r| + outside-s is an
//!   L1 norm of a vector whose L2 norm is that distance) or to the full circle (arc:
//!   |r| = |ρ − |p − C||), and those are 1-Lipschitz, so `lb_k = dist_k(c) − h`;
//! * an upper bound `U` of the minimum distance anywhere in the cell, for any heading:
//!   for a straight lane the L1 part is ≤ √2 × its L2 distance ≤ √2 (dist_k(c) + h), and
//!   the heading term is ≤ π.
//!
//! A lane can be the minimum somewhere in the cell only if `lb_k ≤ U`. To keep the grid
//! small, a cell keeps only the lanes with `lb_k ≤ min(U, T)` ([`CANDIDATE_CUTOFF_M`] = T),
//! sorted by `lb_k`. A query evaluates them in that order and stops at the first `lb_k`
//! above the best value found (ties go to the lane first in graph order). If the best value
//! is above T, a dropped lane might have won, and the query reports "unknown" so that the
//! caller scans every lane (a point more than T from every lane, or heading far off).
//! Bounds are widened by [`BOUND_MARGIN_M`] so that rounding can never make them wrong.

use crate::math::Vec2;
use crate::road::lane::{Lane, LaneGeometry};

/// Safety margin on every bound (m), far above the rounding error of distances ≤ 1e4 m.
const BOUND_MARGIN_M: f64 = 1e-6;
/// Candidates whose lower bound exceeds this are not stored (m); see the module docs.
const CANDIDATE_CUTOFF_M: f64 = 8.0;
/// Resolution of the stored lower bounds (m); they are rounded down to it.
const BOUND_QUANTUM_M: f64 = 0.01;
/// Preferred cell size (m).
const CELL_SIZE_M: f64 = 2.0;
/// Most cells per axis; large networks get coarser cells instead of more memory.
const MAX_CELLS_PER_AXIS: usize = 256;
/// Space around the lanes' bounding box that the grid still covers (m).
const GRID_PADDING_M: f64 = 10.0;

/// One candidate of a cell: the lane's position in graph order and its lower bound in
/// units of [`BOUND_QUANTUM_M`], rounded down.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    lower_bound_quanta: u16,
    lane: u16,
}

#[derive(Clone)]
pub(crate) struct LaneGrid {
    origin: Vec2,
    inv_cell_m: f64,
    nx: usize,
    ny: usize,
    /// Candidates of cell (i, j) are `candidates[cell_start[j·nx + i]..cell_start[j·nx + i + 1]]`.
    cell_start: Vec<u32>,
    candidates: Vec<Candidate>,
}

/// A summary: the cell table is thousands of entries.
impl std::fmt::Debug for LaneGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LaneGrid")
            .field("origin", &self.origin)
            .field("cell_m", &(1.0 / self.inv_cell_m))
            .field("cells", &(self.nx, self.ny))
            .field("candidates", &self.candidates.len())
            .finish()
    }
}

/// Euclidean distance from `p` to the centre line of a straight lane, or to the whole
/// circle of an arc (both ≤ what [`Lane::distance_lower_bound`] gives at `p`).
fn euclidean_bound(lane: &Lane, p: Vec2) -> f64 {
    match lane.geometry {
        LaneGeometry::Straight { start, end } => {
            let d = end - start;
            let t = ((p - start).dot(d) / d.dot(d)).clamp(0.0, 1.0);
            (p - (start + d * t)).norm()
        }
        LaneGeometry::Circular { center, radius, .. } => (radius - (p - center).norm()).abs(),
    }
}

impl LaneGrid {
    /// Builds the grid over `lanes` (graph order). `None` when the lanes' extent is not
    /// finite or there are too many lanes for the compact entries (the caller then scans
    /// every lane).
    pub(crate) fn build(lanes: &[Lane]) -> Option<LaneGrid> {
        if lanes.is_empty() || lanes.len() > u16::MAX as usize {
            return None;
        }
        let (mut lo, mut hi) = (
            Vec2::new(f64::INFINITY, f64::INFINITY),
            Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        let mut include = |p: Vec2| {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        };
        for lane in lanes {
            match lane.geometry {
                LaneGeometry::Straight { start, end } => {
                    include(start);
                    include(end);
                }
                LaneGeometry::Circular { center, radius, .. } => {
                    include(center - Vec2::new(radius, radius));
                    include(center + Vec2::new(radius, radius));
                }
            }
        }
        let lo = lo - Vec2::new(GRID_PADDING_M, GRID_PADDING_M);
        let hi = hi + Vec2::new(GRID_PADDING_M, GRID_PADDING_M);
        let extent = (hi.x - lo.x).max(hi.y - lo.y);
        if !extent.is_finite() {
            return None;
        }
        let cell_m = CELL_SIZE_M.max(extent / MAX_CELLS_PER_AXIS as f64);
        let nx = (((hi.x - lo.x) / cell_m).ceil() as usize).max(1);
        let ny = (((hi.y - lo.y) / cell_m).ceil() as usize).max(1);
        let half_diagonal = cell_m * std::f64::consts::FRAC_1_SQRT_2;

        let mut cell_start = Vec::with_capacity(nx * ny + 1);
        let mut candidates = Vec::new();
        let mut cell: Vec<(f64, u32)> = Vec::with_capacity(lanes.len());
        for j in 0..ny {
            for i in 0..nx {
                cell_start.push(candidates.len() as u32);
                let c = lo + Vec2::new((i as f64 + 0.5) * cell_m, (j as f64 + 0.5) * cell_m);
                let mut upper = f64::INFINITY;
                cell.clear();
                for (k, lane) in lanes.iter().enumerate() {
                    let d = euclidean_bound(lane, c);
                    if !lane.is_circular() {
                        let u =
                            std::f64::consts::SQRT_2 * (d + half_diagonal) + std::f64::consts::PI;
                        upper = upper.min(u + BOUND_MARGIN_M);
                    }
                    cell.push(((d - half_diagonal - BOUND_MARGIN_M).max(0.0), k as u32));
                }
                let cutoff = upper.min(CANDIDATE_CUTOFF_M);
                cell.retain(|&(lb, _)| lb <= cutoff);
                // Stable: equal bounds stay in graph order.
                cell.sort_by(|a, b| a.0.total_cmp(&b.0));
                candidates.extend(cell.iter().map(|&(lb, lane)| Candidate {
                    // lb ≤ 8 m: at most 800 quanta.
                    lower_bound_quanta: (lb / BOUND_QUANTUM_M).floor() as u16,
                    lane: lane as u16,
                }));
            }
        }
        cell_start.push(candidates.len() as u32);
        Some(LaneGrid {
            origin: lo,
            inv_cell_m: 1.0 / cell_m,
            nx,
            ny,
            cell_start,
            candidates,
        })
    }

    /// The first lane (graph order) minimising `distance_with_heading(p, heading, 1)`, or
    /// `None` when the grid cannot tell (outside the grid, or the best distance is above
    /// the cutoff). `p` and `heading` must be finite.
    #[inline]
    pub(crate) fn closest(&self, lanes: &[Lane], p: Vec2, heading: Option<f64>) -> Option<usize> {
        let fx = (p.x - self.origin.x) * self.inv_cell_m;
        let fy = (p.y - self.origin.y) * self.inv_cell_m;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (i, j) = (fx as usize, fy as usize);
        if i >= self.nx || j >= self.ny {
            return None;
        }
        let cell = j * self.nx + i;
        let range = self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize;
        let mut best_value = f64::INFINITY;
        let mut best = usize::MAX;
        for candidate in &self.candidates[range] {
            // The margin of the bounds dwarfs the rounding of this product.
            if candidate.lower_bound_quanta as f64 * BOUND_QUANTUM_M > best_value {
                break;
            }
            let k = candidate.lane as usize;
            let lane = &lanes[k];
            if lane.distance_lower_bound(p) > best_value {
                continue;
            }
            let value = lane.distance_with_heading(p, heading, 1.0);
            if value < best_value || (value == best_value && k < best) {
                best_value = value;
                best = k;
            }
        }
        (best_value <= CANDIDATE_CUTOFF_M).then_some(best)
    }

    /// Heap bytes held, for memory reports.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.cell_start.capacity() * std::mem::size_of::<u32>()
            + self.candidates.capacity() * std::mem::size_of::<Candidate>()
    }
}
