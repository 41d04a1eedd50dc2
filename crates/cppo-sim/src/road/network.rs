//! The lane graph (highway-env's `RoadNetwork`): lanes keyed by (from, to, id) in
//! insertion order, closest-lane search, next-lane selection along a route, shortest
//! path, side lanes and route look-ahead.
//!
//! highway-env stores the graph as `dict[from][to] -> list[Lane]` and iterates it in
//! first-insertion order of `from`, then of `to` within `from`, then by lane id. That
//! order breaks ties in the closest-lane search and in `next_lane`, so it is kept here
//! exactly: [`RoadNetwork::lanes`] yields lanes in that graph order, which need not be
//! the order in which [`RoadNetwork::add_lane`] was called.
//!
//! The file format (save / load) lives in [`crate::road::file`].

use crate::math::Vec2;
use crate::road::lane::Lane;
use crate::road::lane_grid::LaneGrid;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, OnceLock};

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

impl LaneIndex {
    pub const fn new(from: NodeId, to: NodeId, id: u8) -> Self {
        LaneIndex { from, to, id }
    }

    /// This lane as a route entry with its concrete id.
    pub const fn to_route_entry(self) -> RouteEntry {
        RouteEntry {
            from: self.from,
            to: self.to,
            id: Some(self.id),
        }
    }
}

impl From<LaneIndex> for RouteEntry {
    fn from(index: LaneIndex) -> Self {
        index.to_route_entry()
    }
}

/// Most nodes a network can hold ([`NodeId`] is a `u16`).
pub const MAX_NODES: usize = u16::MAX as usize + 1;
/// Most lanes one road can hold (lane ids are `u8`).
pub const MAX_LANES_PER_ROAD: usize = u8::MAX as usize + 1;

/// One road (from → to): a contiguous run of lanes in the graph-ordered lane array.
#[derive(Debug, Clone)]
struct Road {
    to: NodeId,
    /// Position of lane id 0 in [`RoadNetwork::lanes`].
    first: usize,
    count: usize,
}

/// Name-derived facts about a node, cached so the per-step exit test compares no strings.
#[derive(Debug, Clone, Copy, Default)]
struct NodeFlags {
    /// The name contains "il" (an inner-left node: exit lanes start there).
    contains_il: bool,
    /// The name contains "o" (an outer node: exit lanes end there).
    contains_o: bool,
}

/// The lane graph. Lanes are stored flat in graph order (see the module docs), with a
/// per-node list of outgoing roads for O(out-degree) lookup.
#[derive(Debug, Clone, Default)]
pub struct RoadNetwork {
    node_names: Vec<String>,
    node_lookup: HashMap<String, NodeId>,
    node_flags: Vec<NodeFlags>,
    /// Outgoing roads of each node, in first-insertion order of the to-node.
    roads_from: Vec<Vec<Road>>,
    /// Nodes that have outgoing roads, in first-insertion order (highway-env's `graph` keys).
    from_order: Vec<NodeId>,
    /// Every lane, in graph order.
    lanes: Vec<Lane>,
    /// The key of each lane of `lanes`.
    lane_keys: Vec<LaneIndex>,
    /// Closest-lane search grid, built on first use and dropped by `add_lane` (`None`
    /// inside: no grid possible, scan instead). The lazy cell itself is shared between
    /// clones, so a clone made before the first search (an evaluation template copied per
    /// thread or per episode) never builds a second grid: whichever copy searches first
    /// builds it for all of them. `add_lane` gives the changed network a cell of its own.
    grid: Arc<OnceLock<Option<LaneGrid>>>,
}

impl RoadNetwork {
    pub fn new() -> Self {
        Self::default()
    }

    /// The id of `name`, created if new.
    ///
    /// # Panics
    /// When the network already holds [`MAX_NODES`] nodes (file loading checks this first).
    pub fn intern(&mut self, name: &str) -> NodeId {
        if let Some(&id) = self.node_lookup.get(name) {
            return id;
        }
        assert!(
            self.node_names.len() < MAX_NODES,
            "road network: more than {MAX_NODES} nodes"
        );
        let id = NodeId(self.node_names.len() as u16);
        self.node_names.push(name.to_owned());
        self.node_lookup.insert(name.to_owned(), id);
        self.node_flags.push(NodeFlags {
            contains_il: name.contains("il"),
            contains_o: name.contains('o'),
        });
        self.roads_from.push(Vec::new());
        id
    }

    pub fn node_id(&self, name: &str) -> Option<NodeId> {
        self.node_lookup.get(name).copied()
    }

    /// # Panics
    /// When `id` was not made by this network.
    pub fn node_name(&self, id: NodeId) -> &str {
        &self.node_names[id.0 as usize]
    }

    /// Every node name, indexed by [`NodeId`].
    pub fn node_names(&self) -> &[String] {
        &self.node_names
    }

    /// Appends `lane` to road `from → to` (created if new); its id is the number of lanes
    /// the road had before, as in highway-env's `add_lane`.
    ///
    /// # Panics
    /// When the road already has [`MAX_LANES_PER_ROAD`] lanes (file loading checks this).
    pub fn add_lane(&mut self, from: &str, to: &str, lane: Lane) -> LaneIndex {
        let from_id = self.intern(from);
        let to_id = self.intern(to);
        let from_roads = &self.roads_from[from_id.0 as usize];
        let existing = from_roads.iter().position(|road| road.to == to_id);
        // Where the lane goes in graph order: after the road's last lane; a new road goes
        // after the from-node's last road, or at the very end for a new from-node.
        let (position, id) = match existing {
            Some(k) => {
                let road = &from_roads[k];
                assert!(
                    road.count < MAX_LANES_PER_ROAD,
                    "road network: road {from} -> {to} has more than {MAX_LANES_PER_ROAD} lanes"
                );
                (road.first + road.count, road.count)
            }
            None => match from_roads.last() {
                Some(last) => (last.first + last.count, 0),
                None => (self.lanes.len(), 0),
            },
        };
        let index = LaneIndex::new(from_id, to_id, id as u8);
        for road in self.roads_from.iter_mut().flatten() {
            if road.first >= position {
                road.first += 1;
            }
        }
        let from_roads = &mut self.roads_from[from_id.0 as usize];
        match existing {
            Some(k) => from_roads[k].count += 1,
            None => {
                if from_roads.is_empty() {
                    self.from_order.push(from_id);
                }
                from_roads.push(Road {
                    to: to_id,
                    first: position,
                    count: 1,
                });
            }
        }
        self.lanes.insert(position, lane);
        self.lane_keys.insert(position, index);
        self.grid = Arc::default();
        index
    }

    #[inline]
    fn road(&self, from: NodeId, to: NodeId) -> Option<&Road> {
        self.roads_from
            .get(from.0 as usize)?
            .iter()
            .find(|road| road.to == to)
    }

    /// Position of `index` in the graph-ordered lane array.
    #[inline]
    fn flat_position(&self, index: LaneIndex) -> Option<usize> {
        let road = self.road(index.from, index.to)?;
        let id = index.id as usize;
        (id < road.count).then_some(road.first + id)
    }

    /// The lane at `index`.
    ///
    /// # Panics
    /// When no such lane exists; use [`RoadNetwork::get_lane`] for unchecked input.
    #[inline]
    pub fn lane(&self, index: LaneIndex) -> &Lane {
        match self.flat_position(index) {
            Some(k) => &self.lanes[k],
            None => panic!("road network: no lane {}", self.describe_lane_index(index)),
        }
    }

    #[inline]
    pub fn get_lane(&self, index: LaneIndex) -> Option<&Lane> {
        self.flat_position(index).map(|k| &self.lanes[k])
    }

    /// The index of lane `id` of road `from → to`, if it exists.
    pub fn lane_index(&self, from: &str, to: &str, id: u8) -> Option<LaneIndex> {
        let index = LaneIndex::new(self.node_id(from)?, self.node_id(to)?, id);
        self.flat_position(index).map(|_| index)
    }

    /// Number of lanes of road `from → to`; 0 if there is no such road.
    #[inline]
    pub fn lanes_count(&self, from: NodeId, to: NodeId) -> usize {
        self.road(from, to).map_or(0, |road| road.count)
    }

    /// Every lane with its index, in graph order.
    pub fn lanes(&self) -> impl Iterator<Item = (LaneIndex, &Lane)> + '_ {
        self.lane_keys.iter().copied().zip(self.lanes.iter())
    }

    pub fn lane_count_total(&self) -> usize {
        self.lanes.len()
    }

    /// `"from->to#id"`, for messages.
    pub fn describe_lane_index(&self, index: LaneIndex) -> String {
        let name = |n: NodeId| {
            self.node_names
                .get(n.0 as usize)
                .map_or_else(|| format!("<node {}>", n.0), Clone::clone)
        };
        format!("{}->{}#{}", name(index.from), name(index.to), index.id)
    }

    /// highway-env's `get_closest_lane_index`: the first lane (graph order) minimising
    /// [`Lane::distance_with_heading`] with heading weight 1, like `np.argmin` (a NaN
    /// distance wins, as in numpy).
    ///
    /// Exact, but fast: a grid built on first use (see `lane_grid.rs`) lists for each
    /// cell the few lanes that can win there, and only those are evaluated. Outside the
    /// grid the lane with the smallest [`Lane::distance_lower_bound`] seeds a pruned scan.
    /// No allocation after the first call.
    ///
    /// # Panics
    /// On a network without lanes (files with no lanes are refused on load).
    pub fn closest_lane_index(&self, position: Vec2, heading: Option<f64>) -> LaneIndex {
        assert!(
            !self.lanes.is_empty(),
            "closest lane of an empty road network"
        );
        if !position.is_finite() || heading.is_some_and(|h| !h.is_finite()) {
            return self.closest_lane_exhaustive(position, heading);
        }
        let grid = self.grid.get_or_init(|| LaneGrid::build(&self.lanes));
        if let Some(k) = grid
            .as_ref()
            .and_then(|g| g.closest(&self.lanes, position, heading))
        {
            return self.lane_keys[k];
        }
        self.closest_lane_scan(position, heading)
    }

    /// Heap bytes of the closest-lane grid (0 before the first search), for memory reports.
    pub fn search_grid_bytes(&self) -> usize {
        self.grid
            .get()
            .and_then(|g| g.as_ref())
            .map_or(0, |g| g.heap_bytes())
    }

    /// The closest-lane search without the grid: the lane with the smallest lower bound
    /// seeds the bound, and only lanes whose lower bound does not exceed the best value
    /// so far are evaluated in full. `position` and `heading` must be finite.
    fn closest_lane_scan(&self, position: Vec2, heading: Option<f64>) -> LaneIndex {
        let mut seed = 0;
        let mut seed_bound = f64::INFINITY;
        for (k, lane) in self.lanes.iter().enumerate() {
            let bound = lane.distance_lower_bound(position);
            if bound < seed_bound {
                seed_bound = bound;
                seed = k;
            }
        }
        let seed_value = self.lanes[seed].distance_with_heading(position, heading, 1.0);
        // Invariant: `limit` is a distance some lane attains, so it is ≥ the minimum m; a
        // lane attaining m has lower bound ≤ m ≤ limit and is never skipped, and the
        // strict `<` in graph order keeps the first of them.
        let mut best_value = f64::INFINITY;
        let mut best_k = seed;
        for (k, lane) in self.lanes.iter().enumerate() {
            let limit = best_value.min(seed_value);
            let value = if k == seed {
                seed_value
            } else {
                if lane.distance_lower_bound(position) > limit {
                    continue;
                }
                lane.distance_with_heading(position, heading, 1.0)
            };
            if value < best_value {
                best_value = value;
                best_k = k;
            }
        }
        self.lane_keys[best_k]
    }

    /// Every lane evaluated, `np.argmin` semantics (the first NaN wins).
    fn closest_lane_exhaustive(&self, position: Vec2, heading: Option<f64>) -> LaneIndex {
        let mut best_value = f64::INFINITY;
        let mut best_k = 0;
        for (k, lane) in self.lanes.iter().enumerate() {
            let value = lane.distance_with_heading(position, heading, 1.0);
            if value.is_nan() {
                return self.lane_keys[k];
            }
            if value < best_value {
                best_value = value;
                best_k = k;
            }
        }
        self.lane_keys[best_k]
    }

    /// highway-env's `next_lane` (spec §2.5): the lane to follow once `current` ends.
    /// Pops `route[0]` in place when it is the current road, exactly like Python.
    ///
    /// Deviation for robustness (Python raises): a route head naming a road that does not
    /// exist is treated like a route that does not continue from here, and a wanted id
    /// that does not exist on the next road is treated as `None`.
    pub fn next_lane(
        &self,
        current: LaneIndex,
        route: &mut Vec<RouteEntry>,
        position: Vec2,
    ) -> LaneIndex {
        let (from, to, id) = (current.from, current.to, current.id);
        let mut next: Option<(NodeId, Option<u8>)> = None;
        if !route.is_empty() {
            if route[0].from == from && route[0].to == to {
                route.remove(0);
            }
            if let Some(head) = route.first() {
                if head.from == to && self.lanes_count(to, head.to) > 0 {
                    next = Some((head.to, head.id));
                }
            }
        }
        let Some(current_lane) = self.get_lane(current) else {
            return current;
        };
        let (s, _) = current_lane.local_coordinates(position);
        let projected = current_lane.position(s, 0.0);
        let current_count = self.lanes_count(from, to);
        match next {
            Some((next_to, wanted_id)) => {
                let (next_id, _) = self.next_lane_given_next_road(
                    current_count,
                    id,
                    to,
                    next_to,
                    wanted_id,
                    projected,
                );
                LaneIndex::new(to, next_to, next_id)
            }
            None => {
                let mut choice: Option<(NodeId, u8, f64)> = None;
                for road in self.roads_from.get(to.0 as usize).into_iter().flatten() {
                    let (next_id, distance) = self.next_lane_given_next_road(
                        current_count,
                        id,
                        to,
                        road.to,
                        None,
                        projected,
                    );
                    // Python's `min`: the first minimum (a later NaN never replaces).
                    let better = match choice {
                        None => true,
                        Some((_, _, best)) => distance < best,
                    };
                    if better {
                        choice = Some((road.to, next_id, distance));
                    }
                }
                match choice {
                    Some((next_to, next_id, _)) => LaneIndex::new(to, next_to, next_id),
                    None => current,
                }
            }
        }
    }

    /// highway-env's `next_lane_given_next_road`: keep the lane id (or take the wanted
    /// one) when both roads have as many lanes, else the lane closest to `projected`.
    /// Returns the id and its distance to `projected`. `next_to` must be a road from `to`.
    fn next_lane_given_next_road(
        &self,
        current_count: usize,
        current_id: u8,
        to: NodeId,
        next_to: NodeId,
        wanted_id: Option<u8>,
        projected: Vec2,
    ) -> (u8, f64) {
        let road = self.road(to, next_to).expect("next road exists");
        let lanes = &self.lanes[road.first..road.first + road.count];
        let next_id = if current_count == road.count {
            match wanted_id {
                Some(k) if (k as usize) < road.count => k,
                _ => current_id,
            }
        } else {
            let mut best_id = 0;
            let mut best = lanes[0].distance(projected);
            for (k, lane) in lanes.iter().enumerate().skip(1) {
                let d = lane.distance(projected);
                if d < best {
                    best = d;
                    best_id = k;
                }
            }
            best_id as u8
        };
        // With equal counts the id can only be out of range if the caller's index was
        // invalid; take lane 0 rather than panic.
        let next_id = if (next_id as usize) < road.count {
            next_id
        } else {
            0
        };
        (next_id, lanes[next_id as usize].distance(projected))
    }

    /// highway-env's `shortest_path` (first path of `bfs_paths`): breadth-first search
    /// expanding neighbours in sorted *name* order; `[]` when there is no path, when
    /// `start == goal`, or when `start` has no outgoing road.
    ///
    /// Python enumerates every simple path breadth-first and returns the first one that
    /// reaches `goal`; that path is always made of nodes at their BFS distance, so a BFS
    /// with a visited set (first discovery wins) returns the same path in O(V + E).
    pub fn shortest_path(&self, start: NodeId, goal: NodeId) -> Vec<NodeId> {
        let node_count = self.node_names.len();
        if start.0 as usize >= node_count || self.outgoing(start).next().is_none() {
            return Vec::new();
        }
        let mut parent: Vec<Option<NodeId>> = vec![None; node_count];
        let mut visited = vec![false; node_count];
        visited[start.0 as usize] = true;
        let mut queue = VecDeque::from([start]);
        let mut neighbours: Vec<NodeId> = Vec::new();
        while let Some(node) = queue.pop_front() {
            neighbours.clear();
            neighbours.extend(self.outgoing(node));
            neighbours.sort_by(|a, b| self.node_name(*a).cmp(self.node_name(*b)));
            for &next in &neighbours {
                if visited[next.0 as usize] {
                    continue;
                }
                visited[next.0 as usize] = true;
                parent[next.0 as usize] = Some(node);
                if next == goal {
                    let mut path = vec![goal];
                    let mut at = node;
                    path.push(at);
                    while let Some(p) = parent[at.0 as usize] {
                        path.push(p);
                        at = p;
                    }
                    path.reverse();
                    return path;
                }
                // Python only queues nodes that have outgoing roads.
                if self.outgoing(next).next().is_some() {
                    queue.push_back(next);
                }
            }
        }
        Vec::new()
    }

    /// `ControlledVehicle.plan_route_to`: `[current]` followed by one entry per road of
    /// the shortest path from `current.to` to `destination`, with id `None`; just
    /// `[current]` when there is no path.
    ///
    /// CPPO extension: with `goal_lane = Some(k)` the last entry (the exit road) gets
    /// id `Some(k)`; `None` is stock highway-env.
    pub fn plan_route(
        &self,
        current: LaneIndex,
        destination: NodeId,
        goal_lane: Option<u8>,
    ) -> Vec<RouteEntry> {
        let path = self.shortest_path(current.to, destination);
        let mut route = Vec::with_capacity(path.len().max(1));
        route.push(current.to_route_entry());
        route.extend(path.windows(2).map(|pair| RouteEntry {
            from: pair[0],
            to: pair[1],
            id: None,
        }));
        if path.len() >= 2 {
            if let Some(last) = route.last_mut() {
                last.id = goal_lane;
            }
        }
        route
    }

    /// highway-env's `side_lanes`: id − 1 then id + 1, those that exist.
    pub fn side_lanes(&self, index: LaneIndex) -> impl Iterator<Item = LaneIndex> {
        let count = self.lanes_count(index.from, index.to);
        let id = index.id as usize;
        let left = (id > 0 && id <= count).then(|| LaneIndex {
            id: index.id - 1,
            ..index
        });
        let right = (id + 1 < count).then(|| LaneIndex {
            id: index.id + 1,
            ..index
        });
        left.into_iter().chain(right)
    }

    /// highway-env's `all_side_lanes`: every lane of the road of `index`, ids 0, 1, …
    /// (`index.id` itself included). Empty for a road that does not exist (Python raises).
    pub fn all_side_lanes(&self, index: LaneIndex) -> impl Iterator<Item = LaneIndex> {
        let count = self.lanes_count(index.from, index.to);
        (0..count).map(move |id| LaneIndex {
            id: id as u8,
            ..index
        })
    }

    /// highway-env's `is_connected_road`: whether `lane_index_2` is on, or leads to, the
    /// road of `lane_index_1` or one of the roads within `depth` roads of it, following
    /// `route` where it continues from lane 1 and every outgoing road where it does not.
    /// `same_lane` also asks for equal lane ids. An empty `route` is Python's `None`.
    ///
    /// Literal recursion, as in Python: when the route is followed, its entry (whose id may
    /// be `None`) becomes lane 1, so with `same_lane` a `None` id matches no lane.
    pub fn is_connected_road(
        &self,
        lane_index_1: LaneIndex,
        lane_index_2: LaneIndex,
        route: &[RouteEntry],
        same_lane: bool,
        depth: u32,
    ) -> bool {
        self.is_connected_entry(
            lane_index_1.to_route_entry(),
            lane_index_2,
            route,
            same_lane,
            depth,
        )
    }

    fn is_connected_entry(
        &self,
        lane_1: RouteEntry,
        lane_2: LaneIndex,
        route: &[RouteEntry],
        same_lane: bool,
        depth: u32,
    ) -> bool {
        let ids_match = !same_lane || lane_1.id == Some(lane_2.id);
        // is_same_road(lane_2, lane_1) or is_leading_to_road(lane_2, lane_1).
        if (lane_2.from == lane_1.from && lane_2.to == lane_1.to || lane_2.to == lane_1.from)
            && ids_match
        {
            return true;
        }
        if depth == 0 {
            return false;
        }
        match route.first() {
            // The route starts on lane 1's road: skip that entry.
            Some(head) if head.from == lane_1.from && head.to == lane_1.to => {
                self.is_connected_entry(lane_1, lane_2, &route[1..], same_lane, depth)
            }
            // The route continues from lane 1's road: follow it.
            Some(head) if head.from == lane_1.to => {
                self.is_connected_entry(*head, lane_2, &route[1..], same_lane, depth - 1)
            }
            // Every road leaving the end of lane 1's road, with lane 1's id.
            _ => self.outgoing(lane_1.to).any(|next| {
                let entry = RouteEntry {
                    from: lane_1.to,
                    to: next,
                    id: lane_1.id,
                };
                self.is_connected_entry(entry, lane_2, route, same_lane, depth - 1)
            }),
        }
    }

    /// highway-env's `position_heading_along_route` with the two-lane fix (two-lane spec
    /// §4): a `None` id becomes `current.id` if that id exists on the *route* road, else 0.
    /// While more than one entry remains and `s` exceeds the entry's lane length, subtract
    /// it and move on. Returns `position(s, r)` and `heading_at(s)` of the lane reached.
    ///
    /// Robustness (Python raises): an entry whose road or id does not exist stops the walk
    /// and the look-ahead falls back to lane 0 of that road, or to the current lane.
    pub fn position_heading_along_route(
        &self,
        route: &[RouteEntry],
        s: f64,
        r: f64,
        current: LaneIndex,
    ) -> (Vec2, f64) {
        let resolve = |entry: &RouteEntry| -> Option<&Lane> {
            let count = self.lanes_count(entry.from, entry.to);
            let id = match entry.id {
                Some(k) => k,
                None if (current.id as usize) < count => current.id,
                None => 0,
            };
            self.get_lane(LaneIndex::new(entry.from, entry.to, id))
                .or_else(|| self.get_lane(LaneIndex::new(entry.from, entry.to, 0)))
        };
        let fallback = || self.get_lane(current).unwrap_or(&self.lanes[0]);
        let mut s = s;
        let mut rest = route;
        let mut lane = rest.first().and_then(resolve).unwrap_or_else(fallback);
        while rest.len() > 1 && s > lane.length_m {
            let Some(next) = resolve(&rest[1]) else { break };
            s -= lane.length_m;
            rest = &rest[1..];
            lane = next;
        }
        (lane.position(s, r), lane.heading_at(s))
    }

    /// To-nodes of the roads leaving `node`, in insertion order (`graph[node].keys()`).
    pub fn outgoing(&self, node: NodeId) -> impl Iterator<Item = NodeId> + '_ {
        self.roads_from
            .get(node.0 as usize)
            .into_iter()
            .flatten()
            .map(|road| road.to)
    }

    /// Nodes with outgoing roads, in first-insertion order (highway-env's `graph` keys).
    pub fn from_nodes(&self) -> &[NodeId] {
        &self.from_order
    }

    /// highway-env's exit-lane test of `has_arrived` and `_clear_vehicles`: the from-name
    /// contains "il" and the to-name contains "o".
    #[inline]
    pub fn is_exit_lane(&self, index: LaneIndex) -> bool {
        let flags = |n: NodeId| {
            self.node_flags
                .get(n.0 as usize)
                .copied()
                .unwrap_or_default()
        };
        flags(index.from).contains_il && flags(index.to).contains_o
    }
}

/// Two networks are equal when they hold the same lanes, under the same names, in the
/// same graph order (node ids and unused node names do not matter).
impl PartialEq for RoadNetwork {
    fn eq(&self, other: &Self) -> bool {
        self.lanes.len() == other.lanes.len()
            && self.lanes().zip(other.lanes()).all(|((ia, la), (ib, lb))| {
                self.node_name(ia.from) == other.node_name(ib.from)
                    && self.node_name(ia.to) == other.node_name(ib.to)
                    && ia.id == ib.id
                    && la == lb
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::lane::LineType;
    use proptest::prelude::*;

    fn straight(x0: f64, y0: f64, x1: f64, y1: f64) -> Lane {
        Lane::straight(
            Vec2::new(x0, y0),
            Vec2::new(x1, y1),
            4.0,
            [LineType::None; 2],
        )
    }

    /// The stock intersection, for tests that need a realistic graph.
    fn stock() -> RoadNetwork {
        crate::road::intersection::build_intersection(&Default::default())
    }

    #[test]
    fn clones_made_before_the_first_search_share_one_grid() {
        let template = stock();
        let copies: Vec<RoadNetwork> = (0..4).map(|_| template.clone()).collect();
        assert_eq!(template.search_grid_bytes(), 0);
        let p = Vec2::new(3.0, -40.0);
        let want = copies[2].closest_lane_index(p, Some(1.0));
        // Built once, by the copy that searched, for the template and every other copy.
        assert!(template.search_grid_bytes() > 0);
        assert!(copies.iter().all(|c| Arc::ptr_eq(&c.grid, &template.grid)));
        assert_eq!(template.closest_lane_index(p, Some(1.0)), want);
        assert_eq!(template.closest_lane_exhaustive(p, Some(1.0)), want);
        // A changed network gets a cell of its own; the others keep the shared grid.
        let mut changed = copies[0].clone();
        changed.add_lane("x", "y", straight(500.0, 0.0, 600.0, 0.0));
        assert_eq!(changed.search_grid_bytes(), 0);
        assert!(!Arc::ptr_eq(&changed.grid, &template.grid));
        assert!(copies[0].search_grid_bytes() > 0);
        let far = Vec2::new(550.0, 1.0);
        assert_eq!(
            changed.closest_lane_index(far, None),
            changed.closest_lane_exhaustive(far, None)
        );
        assert_ne!(
            changed.closest_lane_index(far, None),
            template.closest_lane_index(far, None)
        );
    }

    #[test]
    fn graph_order_groups_by_from_then_to_not_by_insertion() {
        let mut net = RoadNetwork::new();
        let a_b0 = net.add_lane("a", "b", straight(0.0, 0.0, 10.0, 0.0));
        let b_c0 = net.add_lane("b", "c", straight(10.0, 0.0, 20.0, 0.0));
        let a_b1 = net.add_lane("a", "b", straight(0.0, 4.0, 10.0, 4.0));
        let a_d0 = net.add_lane("a", "d", straight(0.0, 0.0, 0.0, 10.0));
        assert_eq!((a_b0.id, a_b1.id, b_c0.id, a_d0.id), (0, 1, 0, 0));
        let order: Vec<LaneIndex> = net.lanes().map(|(k, _)| k).collect();
        assert_eq!(order, vec![a_b0, a_b1, a_d0, b_c0]);
        for (k, lane) in net.lanes() {
            assert_eq!(net.lane(k), lane);
        }
        assert_eq!(net.lanes_count(a_b0.from, a_b0.to), 2);
        assert_eq!(net.lanes_count(b_c0.to, a_b0.from), 0);
        assert_eq!(net.lane_index("a", "b", 1), Some(a_b1));
        assert_eq!(net.lane_index("a", "b", 2), None);
        assert_eq!(net.lane_index("a", "x", 0), None);
        let from_a: Vec<&str> = net.outgoing(a_b0.from).map(|n| net.node_name(n)).collect();
        assert_eq!(from_a, ["b", "d"]);
        assert_eq!(net.side_lanes(a_b0).collect::<Vec<_>>(), vec![a_b1]);
        assert_eq!(net.side_lanes(a_b1).collect::<Vec<_>>(), vec![a_b0]);
        assert_eq!(net.side_lanes(b_c0).count(), 0);
    }

    #[test]
    fn all_side_lanes_lists_the_whole_road() {
        let net = RoadNetwork::intersection(2);
        let inbound = net.lane_index("o0", "ir0", 1).unwrap();
        let ids: Vec<u8> = net.all_side_lanes(inbound).map(|k| k.id).collect();
        assert_eq!(ids, [0, 1]);
        assert!(net
            .all_side_lanes(inbound)
            .all(|k| (k.from, k.to) == (inbound.from, inbound.to)));
        let turn = net.lane_index("ir0", "il3", 0).unwrap();
        assert_eq!(net.all_side_lanes(turn).collect::<Vec<_>>(), vec![turn]);
        let missing = LaneIndex::new(inbound.to, inbound.from, 0);
        assert_eq!(net.all_side_lanes(missing).count(), 0);
    }

    /// Expected values printed by highway-env 1.12.1's `RoadNetwork.is_connected_road` on
    /// intersection-v0's network: (lane 1, lane 2, route, depth, result, same_lane result).
    #[test]
    fn is_connected_road_matches_highway_env() {
        let net = stock();
        let lane = |f: &str, t: &str| net.lane_index(f, t, 0).unwrap();
        let entry = |f: &str, t: &str| RouteEntry {
            id: None,
            ..lane(f, t).to_route_entry()
        };
        let to_o1 = [entry("o0", "ir0"), entry("ir0", "il1"), entry("il1", "o1")];
        let to_o2 = [entry("o0", "ir0"), entry("ir0", "il2")];
        let o0 = lane("o0", "ir0");
        type Case<'a> = (LaneIndex, LaneIndex, &'a [RouteEntry], u32, bool, bool);
        let cases: [Case; 12] = [
            (o0, lane("il1", "o1"), &to_o1, 3, true, false),
            (o0, lane("il1", "o1"), &[], 3, true, true),
            (o0, lane("il1", "o1"), &[], 2, true, true),
            (o0, lane("o1", "ir1"), &[], 3, true, true),
            (o0, lane("ir1", "il0"), &to_o1, 3, false, false),
            (o0, lane("ir2", "il1"), &to_o1, 3, true, false),
            (o0, lane("ir2", "il1"), &to_o1, 1, false, false),
            (o0, lane("o2", "ir2"), &to_o1, 3, false, false),
            (o0, lane("il2", "o2"), &to_o1, 3, false, false),
            (o0, lane("il2", "o2"), &to_o2, 3, true, false),
            (
                o0,
                lane("il2", "o2"),
                &[entry("ir0", "il1")],
                3,
                false,
                false,
            ),
            (
                lane("ir0", "il1"),
                lane("o1", "ir1"),
                &[lane("ir0", "il1").to_route_entry()],
                3,
                true,
                true,
            ),
        ];
        for (k, (l1, l2, route, depth, want, want_same)) in cases.into_iter().enumerate() {
            assert_eq!(
                net.is_connected_road(l1, l2, route, false, depth),
                want,
                "case {k}"
            );
            assert_eq!(
                net.is_connected_road(l1, l2, route, true, depth),
                want_same,
                "case {k}, same_lane"
            );
        }
        // Depth 0 only looks at the road itself and the roads leading into it.
        let turn = lane("ir0", "il1");
        assert!(net.is_connected_road(o0, o0, &[], false, 0));
        assert!(net.is_connected_road(turn, o0, &[], false, 0));
        assert!(!net.is_connected_road(turn, lane("il1", "o1"), &[], false, 0));
        assert!(net.is_connected_road(turn, lane("il1", "o1"), &[], false, 1));
    }

    #[test]
    fn exit_lane_test_reads_node_names() {
        let net = stock();
        let exit = net.lane_index("il3", "o3", 0).unwrap();
        let inbound = net.lane_index("o0", "ir0", 0).unwrap();
        let turn = net.lane_index("ir0", "il3", 0).unwrap();
        assert!(net.is_exit_lane(exit));
        assert!(!net.is_exit_lane(inbound));
        assert!(!net.is_exit_lane(turn));
    }

    #[test]
    fn next_lane_without_outgoing_road_keeps_current() {
        let mut net = RoadNetwork::new();
        let a_b = net.add_lane("a", "b", straight(0.0, 0.0, 10.0, 0.0));
        assert_eq!(
            net.next_lane(a_b, &mut Vec::new(), Vec2::new(9.0, 0.0)),
            a_b
        );
    }

    #[test]
    fn plan_route_goal_lane_sets_only_the_exit_entry() {
        let net = stock();
        let start = net.lane_index("o0", "ir0", 0).unwrap();
        let o1 = net.node_id("o1").unwrap();
        let stock_route = net.plan_route(start, o1, None);
        let route = net.plan_route(start, o1, Some(1));
        assert_eq!(route.len(), 3);
        assert_eq!(route[..2], stock_route[..2]);
        assert_eq!(route[2].id, Some(1));
        assert_eq!(stock_route[2].id, None);
        // No path (start == goal is never a path in highway-env's BFS): only [current].
        let ir0 = net.node_id("ir0").unwrap();
        assert_eq!(
            net.plan_route(start, ir0, Some(1)),
            vec![start.to_route_entry()]
        );
    }

    #[test]
    fn route_look_ahead_walks_over_lane_ends() {
        let net = stock();
        let start = net.lane_index("o0", "ir0", 0).unwrap();
        let route = net.plan_route(start, net.node_id("o2").unwrap(), None);
        // 100 m inbound + 22 m straight: s = 130 is 8 m along the north exit.
        let (p, h) = net.position_heading_along_route(&route, 130.0, 0.0, start);
        let exit = net.lane(net.lane_index("il2", "o2", 0).unwrap());
        let want = exit.position(8.0, 0.0);
        assert!((p - want).norm() < 1e-9, "{p:?} vs {want:?}");
        assert!((h - exit.heading_at(8.0)).abs() < 1e-12);
        // The last entry extrapolates past its end.
        let (p, _) = net.position_heading_along_route(&route, 300.0, 0.0, start);
        assert!((p - exit.position(178.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn closest_lane_breaks_exact_ties_at_junctions_in_graph_order() {
        // Lane ends meet exactly, so distances tie there; the first lane must win.
        let mut ties = 0;
        for n in [1, 2] {
            let net = RoadNetwork::intersection(n);
            for (_, lane) in net.lanes() {
                for s in [0.0, lane.length_m] {
                    for r in [0.0, -2.0, 2.0] {
                        let p = lane.position(s, r);
                        for h in [
                            None,
                            Some(lane.heading_at(s)),
                            Some(lane.heading_at(s) + 0.5),
                        ] {
                            let want = net.closest_lane_exhaustive(p, h);
                            assert_eq!(net.closest_lane_index(p, h), want, "{p:?} {h:?}");
                            assert_eq!(net.closest_lane_scan(p, h), want, "{p:?} {h:?}");
                            let best = net.lane(want).distance_with_heading(p, h, 1.0);
                            let tied = net
                                .lanes()
                                .filter(|(_, l)| l.distance_with_heading(p, h, 1.0) == best)
                                .count();
                            ties += (tied > 1) as usize;
                        }
                    }
                }
            }
        }
        assert!(ties > 50, "only {ties} exact ties exercised");
    }

    /// highway-env's `bfs_paths` literally: breadth-first over every simple path.
    fn python_bfs(net: &RoadNetwork, start: NodeId, goal: NodeId) -> Vec<NodeId> {
        if net.outgoing(start).next().is_none() {
            return Vec::new();
        }
        let mut queue = VecDeque::from([(start, vec![start])]);
        while let Some((node, path)) = queue.pop_front() {
            let mut next: Vec<NodeId> = net.outgoing(node).filter(|n| !path.contains(n)).collect();
            next.sort_by(|a, b| net.node_name(*a).cmp(net.node_name(*b)));
            for n in next {
                let mut longer = path.clone();
                longer.push(n);
                if n == goal {
                    return longer;
                } else if net.outgoing(n).next().is_some() {
                    queue.push_back((n, longer));
                }
            }
        }
        Vec::new()
    }

    proptest! {
        #[test]
        fn shortest_path_equals_pythons_path_enumeration(
            edges in proptest::collection::vec((0u8..7, 0u8..7), 1..18),
            start in 0u8..7,
            goal in 0u8..7,
        ) {
            let mut net = RoadNetwork::new();
            // Names whose sorted order differs from the id order.
            let name = |k: u8| format!("n{}", (k * 5) % 7);
            for (a, b) in &edges {
                net.add_lane(&name(*a), &name(*b), straight(0.0, 0.0, 1.0, 0.0));
            }
            let start = net.intern(&name(start));
            let goal = net.intern(&name(goal));
            prop_assert_eq!(net.shortest_path(start, goal), python_bfs(&net, start, goal));
        }

        #[test]
        fn straight_lane_local_coordinates_invert_position(
            lane_k in 0usize..20, x in -150.0..150.0f64, y in -150.0..150.0f64,
        ) {
            let net = stock();
            let (_, lane) = net.lanes().nth(lane_k).unwrap();
            let p = Vec2::new(x, y);
            let (s, r) = lane.local_coordinates(p);
            let q = lane.position(s, r);
            if !lane.is_circular() {
                prop_assert!((q - p).norm() <= 1e-9, "{:?} -> ({}, {}) -> {:?}", p, s, r, q);
            } else if (p - lane.position(s, 0.0)).norm() > 1e-6 {
                // On an arc the inverse holds away from the centre (ρ − r > 0).
                prop_assert!((q - p).norm() <= 1e-9);
            }
        }

        #[test]
        fn closest_lane_is_the_first_exhaustive_minimum(
            x in -130.0..130.0f64, y in -130.0..130.0f64,
            heading in proptest::option::of(-7.0..7.0f64),
            two_lane in any::<bool>(),
        ) {
            let net = RoadNetwork::intersection(if two_lane { 2 } else { 1 });
            let p = Vec2::new(x, y);
            let got = net.closest_lane_index(p, heading);
            // Reference: every distance, first minimum.
            let mut best = (f64::INFINITY, None);
            for (k, lane) in net.lanes() {
                let d = lane.distance_with_heading(p, heading, 1.0);
                if d < best.0 { best = (d, Some(k)); }
            }
            prop_assert_eq!(Some(got), best.1);
            prop_assert_eq!(net.closest_lane_scan(p, heading), got);
        }

        #[test]
        fn closest_lane_handles_far_and_non_finite_input(
            x in -1e4..1e4f64, y in -1e4..1e4f64, bad in 0usize..4,
        ) {
            let net = RoadNetwork::intersection(1);
            let p = Vec2::new(x, y);
            prop_assert_eq!(net.closest_lane_index(p, None), net.closest_lane_exhaustive(p, None));
            // numpy's argmin returns the first NaN: lane 0 here, as every distance is NaN.
            let (heading, point) = match bad {
                0 => (Some(f64::NAN), p),
                1 => (Some(f64::INFINITY), p),
                2 => (None, Vec2::new(f64::NAN, y)),
                _ => (Some(0.0), Vec2::new(x, f64::NAN)),
            };
            let first = net.lanes().next().unwrap().0;
            prop_assert_eq!(net.closest_lane_index(point, heading), first);
        }

        #[test]
        fn closest_lane_of_a_lane_point_is_that_lane_or_as_close(
            lane_k in 0usize..32, frac in 0.0..1.0f64, r in -1.9..1.9f64,
        ) {
            let net = RoadNetwork::intersection(2);
            let (k, lane) = net.lanes().nth(lane_k).unwrap();
            let s = frac * lane.length_m;
            let p = lane.position(s, r);
            let h = lane.heading_at(s);
            let got = net.closest_lane_index(p, Some(h));
            prop_assert_eq!(net.closest_lane_exhaustive(p, Some(h)), got);
            prop_assert_eq!(net.closest_lane_scan(p, Some(h)), got);
            let own = lane.distance_with_heading(p, Some(h), 1.0);
            let best = net.lane(got).distance_with_heading(p, Some(h), 1.0);
            prop_assert!(best <= own, "{:?} at {} beats own {:?} at {}", got, best, k, own);
        }
    }
}
