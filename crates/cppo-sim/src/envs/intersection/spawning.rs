//! How intersection-v0 fills its road: the random draws in highway-env's order,
//! `_spawn_vehicle`, the route cache and recycled route buffers, and the clean-up around the
//! ego (`_make_vehicles`' last loop).

use crate::numpy_random::Generator;
use crate::road::network::{LaneIndex, NodeId, RoadNetwork, RouteEntry};
use crate::vehicle::{IdmParams, Vehicle};
use crate::world::World;

/// Spawned vehicles start this far beyond `longitudinal` on their approach (m).
pub const SPAWN_OFFSET_M: f64 = 5.0;
/// Mean start speed of a spawned vehicle (m/s).
pub const SPAWN_SPEED_MPS: f64 = 8.0;
/// A spawn is discarded when another vehicle's centre is closer than this (m).
pub const SPAWN_SPACING_M: f64 = 15.0;
/// Probability of each initial spawn attempt: `_make_vehicles` calls `_spawn_vehicle`
/// without `spawn_probability`, so its default 0.6 holds whatever the config says.
pub const INITIAL_SPAWN_PROBABILITY: f64 = 0.6;
/// Range of the initial spawn positions: `linspace(0, this, n)` (m).
pub const INITIAL_SPAWN_SPAN_M: f64 = 80.0;
/// Warm-up before the challenger and the ego (s).
pub const WARM_UP_S: u32 = 3;
/// The challenger's `longitudinal` (m) and position deviation (m).
pub const CHALLENGER_LONGITUDINAL_M: f64 = 60.0;
pub const CHALLENGER_POSITION_DEVIATION_M: f64 = 0.1;
/// The ego starts at s = this + scale·N(1, 1) on `o0 → ir0`, heading of the lane here (m).
pub const EGO_LONGITUDINAL_M: f64 = 60.0;
pub const EGO_LONGITUDINAL_SCALE_M: f64 = 5.0;
/// Vehicles closer than this to the ego are removed after it is placed (m).
pub const EGO_CLEARANCE_M: f64 = 20.0;
/// `IDMVehicle.DELTA_RANGE`, drawn by `randomize_behavior`.
pub const DELTA_RANGE: [f64; 2] = [3.5, 4.5];

/// The random draws of highway-env's intersection env, named after the numpy calls they
/// stand for. Values out of range are tolerated (arms are taken mod 4, non-finite numbers
/// count as 0, integers are clamped), so a scripted source cannot make the env panic.
pub trait IntersectionDraws {
    /// `np_random.uniform()`: in [0, 1).
    fn uniform(&mut self) -> f64;
    /// `np_random.uniform(low, high)`.
    fn uniform_in(&mut self, low: f64, high: f64) -> f64;
    /// `np_random.normal()`: a standard normal number.
    fn standard_normal(&mut self) -> f64;
    /// `np_random.choice(range(4), size=2, replace=False)`: two distinct arms.
    fn two_distinct_arms(&mut self) -> [u8; 2];
    /// `np_random.integers(low, high)`: in [low, high).
    fn integer_in(&mut self, low: u32, high: u32) -> u32;
}

/// numpy's own draws, as highway-env makes them through `np_random`.
impl IntersectionDraws for Generator {
    fn uniform(&mut self) -> f64 {
        self.random()
    }

    fn uniform_in(&mut self, low: f64, high: f64) -> f64 {
        // numpy refuses only a non-finite range; the env's ranges are constants.
        Generator::uniform(self, low, high).unwrap_or(low)
    }

    fn standard_normal(&mut self) -> f64 {
        Generator::standard_normal(self)
    }

    fn two_distinct_arms(&mut self) -> [u8; 2] {
        let mut arms = [0usize; 2];
        self.choice_without_replacement_into(4, &mut arms)
            .expect("2 of 4 is a valid choice");
        [arms[0] as u8, arms[1] as u8]
    }

    fn integer_in(&mut self, low: u32, high: u32) -> u32 {
        self.integers(i64::from(low), i64::from(high))
            .map_or(low, |v| v as u32)
    }
}

pub(super) fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// One cached `plan_route_to` result.
#[derive(Debug, Clone)]
pub(super) struct CachedRoute {
    from: LaneIndex,
    destination: NodeId,
    route: Vec<RouteEntry>,
}

/// The traffic bookkeeping: ids, route cache, recycled route buffers.
#[derive(Debug, Clone, Default)]
pub(super) struct Traffic {
    pub(super) next_id: u32,
    pub(super) routes: Vec<CachedRoute>,
    pub(super) spare_routes: Vec<Vec<RouteEntry>>,
}

/// Vehicles the env's buffers are sized for up front, and route buffers allocated up front
/// (spawned vehicles reuse them; routes have 3 entries).
pub(super) const PREALLOCATED_ROUTES: usize = 64;
pub(super) const ROUTE_CAPACITY: usize = 8;

impl Traffic {
    /// Route buffers and the routes of every spawn lane to every exit, ready before the
    /// first step.
    pub(super) fn new(network: &RoadNetwork) -> Self {
        let mut routes = Vec::new();
        for from in 0..4 {
            let Some(lane) = network.lane_index(OUTER_NODES[from], ENTRY_NODES[from], 0) else {
                continue;
            };
            for to in OUTER_NODES {
                if let Some(destination) = network.node_id(to) {
                    routes.push(CachedRoute {
                        from: lane,
                        destination,
                        route: network.plan_route(lane, destination, None),
                    });
                }
            }
        }
        Traffic {
            next_id: 0,
            routes,
            spare_routes: {
                let mut pool = Vec::with_capacity(PREALLOCATED_ROUTES);
                pool.resize_with(PREALLOCATED_ROUTES, || Vec::with_capacity(ROUTE_CAPACITY));
                pool
            },
        }
    }

    /// `plan_route_to(destination)` for `v`, into a recycled buffer.
    pub(super) fn plan_route(
        &mut self,
        v: &mut Vehicle,
        network: &RoadNetwork,
        destination: NodeId,
    ) {
        let k = match self
            .routes
            .iter()
            .position(|c| c.from == v.lane_index && c.destination == destination)
        {
            Some(k) => k,
            None => {
                self.routes.push(CachedRoute {
                    from: v.lane_index,
                    destination,
                    route: network.plan_route(v.lane_index, destination, None),
                });
                self.routes.len() - 1
            }
        };
        let mut route = self.spare_routes.pop().unwrap_or_default();
        route.clear();
        route.extend_from_slice(&self.routes[k].route);
        v.route = route;
        v.has_route = true;
    }

    /// Keep `v`'s route buffer for a later spawn (the pool never grows past its initial
    /// capacity, so this never reallocates; extra buffers are freed).
    pub(super) fn recycle(&mut self, v: &mut Vehicle) {
        let route = std::mem::take(&mut v.route);
        if route.capacity() > 0 && self.spare_routes.len() < self.spare_routes.capacity() {
            self.spare_routes.push(route);
        }
    }
}

/// The arguments of `_spawn_vehicle`.
#[derive(Debug, Clone, Copy)]
pub(super) struct SpawnArgs {
    pub(super) longitudinal_m: f64,
    pub(super) position_deviation_m: f64,
    pub(super) speed_deviation_mps: f64,
    pub(super) probability: f64,
    pub(super) go_straight: bool,
}

/// `IntersectionEnv._spawn_vehicle` (spec §6.4); returns the id of the appended vehicle.
pub(super) fn spawn_vehicle(
    world: &mut World,
    traffic: &mut Traffic,
    draws: &mut dyn IntersectionDraws,
    args: SpawnArgs,
) -> Option<u32> {
    if draws.uniform() > args.probability {
        return None;
    }
    let [a, b] = draws.two_distinct_arms();
    let r0 = a % 4;
    let r1 = if args.go_straight {
        (r0 + 2) % 4
    } else {
        b % 4
    };
    let network = &world.network;
    let lane_index = network.lane_index(
        OUTER_NODES[usize::from(r0)],
        ENTRY_NODES[usize::from(r0)],
        0,
    )?;
    let lane = network.lane(lane_index);
    let s = args.longitudinal_m
        + SPAWN_OFFSET_M
        + finite_or_zero(draws.standard_normal()) * args.position_deviation_m;
    let speed =
        SPAWN_SPEED_MPS + finite_or_zero(draws.standard_normal()) * args.speed_deviation_mps;
    let position = lane.position(s, 0.0);
    if !(position.is_finite() && speed.is_finite()) {
        return None;
    }
    if world
        .vehicles
        .iter()
        .any(|v| (v.position - position).norm() < SPAWN_SPACING_M)
    {
        return None;
    }
    let mut v = Vehicle::idm(
        traffic.next_id,
        network,
        position,
        lane.heading_at(s),
        speed,
        None,
        IdmParams::INTERSECTION,
    );
    let destination = network.node_id(OUTER_NODES[usize::from(r1)])?;
    traffic.plan_route(&mut v, network, destination);
    // randomize_behavior
    let delta = draws.uniform_in(DELTA_RANGE[0], DELTA_RANGE[1]);
    v.idm.delta = if delta.is_finite() {
        delta
    } else {
        IdmParams::INTERSECTION.delta
    };
    let id = v.id;
    traffic.next_id = traffic.next_id.saturating_add(1);
    world.vehicles.push(v);
    Some(id)
}

/// Node names of the arms: outer ends `o0` … `o3`, box entries `ir0` … `ir3`.
pub(super) const OUTER_NODES: [&str; 4] = ["o0", "o1", "o2", "o3"];
pub(super) const ENTRY_NODES: [&str; 4] = ["ir0", "ir1", "ir2", "ir3"];

/// Remove every uncontrolled vehicle closer than [`EGO_CLEARANCE_M`] to the controlled
/// vehicle `ego_id` (highway-env's `v not in self.controlled_vehicles`), keeping the order of
/// the others. highway-env 1.12.1 iterates over a copy of the list
/// (`for v in self.road.vehicles.copy(): ... self.road.vehicles.remove(v)`), so every close
/// vehicle goes, also one right after another removed one. The removed vehicles are appended
/// to `removed`.
pub(super) fn remove_near_ego(
    vehicles: &mut Vec<Vehicle>,
    ego_id: u32,
    removed: &mut Vec<Vehicle>,
) {
    let Some(ego_position) = vehicles.iter().find(|v| v.id == ego_id).map(|v| v.position) else {
        return;
    };
    let mut i = 0;
    while i < vehicles.len() {
        let v = &vehicles[i];
        if !v.is_ego() && (v.position - ego_position).norm() < EGO_CLEARANCE_M {
            removed.push(vehicles.remove(i));
        } else {
            i += 1;
        }
    }
}

/// Room in the world's buffers for [`PREALLOCATED_ROUTES`] vehicles.
pub(super) fn reserve_world(world: &mut World) {
    let extra = PREALLOCATED_ROUTES.saturating_sub(world.vehicles.len());
    world.vehicles.reserve(extra);
    world
        .scratch
        .regulation
        .reserve(PREALLOCATED_ROUTES, &world.params.regulation);
}
