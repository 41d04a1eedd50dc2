//! The road: lanes, the lane graph, the intersection builder and right-of-way regulation.

pub mod intersection;
pub mod lane;
pub mod network;
pub mod regulation;
