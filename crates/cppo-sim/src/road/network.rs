//! The lane graph (highway-env's `RoadNetwork`): lanes keyed by (from, to, id) in
//! insertion order, closest-lane search, next-lane selection along a route, shortest
//! path, side lanes and route look-ahead.
//!
//! (Types fixed here; the algorithms are being written.)

use crate::road::lane::Lane;
use serde::{Deserialize, Serialize};

/// Index of a node name in [`RoadNetwork::node_names`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NodeId(pub u16);

/// A lane's key (from node, to node, lane id within the road).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LaneIndex {
    pub from: NodeId,
    pub to: NodeId,
    pub id: u8,
}

/// One route entry: a road, with its lane id when it has been chosen (`None` = not yet).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RouteEntry {
    pub from: NodeId,
    pub to: NodeId,
    pub id: Option<u8>,
}
