//! The road: lanes, the lane graph, the intersection builder, right-of-way regulation and
//! the first-come-first-served reservation of the box.

pub mod conflict_zone;
pub mod file;
pub mod intersection;
pub mod lane;
mod lane_grid;
pub mod network;
pub mod regulation;
