//! The road: lanes, the lane graph, the intersection builder and right-of-way regulation.

pub mod file;
pub mod intersection;
pub mod lane;
mod lane_grid;
pub mod network;
pub mod regulation;
