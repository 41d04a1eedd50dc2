//! First-come-first-served reservation of the box: a yielding rule under which surrounding
//! vehicles never drive into each other (the `first_come_first_served` [`YieldingRule`]).
//!
//! highway-env's regulation ([`crate::road::regulation`]) only makes the vehicle on the
//! lower-priority lane yield, for one regulation period, to a conflict it predicts at
//! constant speed 2.75 s ahead. A vehicle that yields inside the box stops in the path of
//! the other one, a vehicle released while stopped is predicted not to move and drives into
//! crossing traffic, and at N_sv = 6 two surrounding vehicles crash into each other in about
//! 15 % of episodes. Here, among surrounding vehicles:
//!
//! 1. Each box lane (`ir* → il*`) conflicts with every other box lane whose vehicles' bodies
//!    could overlap anywhere along the two paths, including one vehicle length before the
//!    box (a vehicle waiting at the entry) and one after it (a vehicle leaving it): two
//!    paths that cross, merge or diverge conflict; the same lane does not (IDM follows).
//!    As MOBIL may change lanes within a road of the box, conflicts are taken by road: the
//!    lanes of two roads conflict when any of their lanes do, and the lanes of one road
//!    conflict with each other.
//! 2. A vehicle **requests** the box when its front is within [`REQUEST_DISTANCE_M`] of
//!    the box entry (or within the distance it needs to stop, if larger). Requests are
//!    ordered by the regulation tick at which they were made, then by distance to the entry
//!    (nearer first), then by id.
//! 3. A vehicle may enter only once every earlier request on a conflicting lane has
//!    **cleared** the box (its rear [`CLEAR_LENGTHS`] vehicle lengths down the exit lane, far
//!    enough that a lane change there cannot cut into a vehicle leaving the box, or the vehicle
//!    gone). Until then it yields (target speed 0, as highway-env's yielding) as soon as
//!    it is within its stopping distance of the entry. A vehicle has entered once its front
//!    passes the entry while nobody blocks it, and is then never stopped by this rule.
//!
//! The order is total and a vehicle only waits for earlier ones, so there is no deadlock,
//! and two vehicles on conflicting lanes are never in the box together. Wrecks keep their
//! reservation, so nobody drives into them. The ego takes no part in the order (it never
//! waits), but while it is in the box no surrounding vehicle enters a conflicting lane;
//! otherwise pairs with the ego are left to highway-env's rule (a surrounding vehicle
//! yields to it by lane priority).

use crate::math::Vec2;
use crate::road::network::{LaneIndex, RoadNetwork, RouteEntry};
use crate::vehicle::collision::{rotated_rectangles_intersect, RotatedRect};
use crate::vehicle::{IdmParams, Vehicle, VehicleKind};
use serde::{Deserialize, Serialize};

/// How surrounding vehicles give way to each other at the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YieldingRule {
    /// highway-env's `RegulatedRoad`: the lower-priority vehicle of a predicted conflict
    /// yields for one regulation period (the default; surrounding vehicles may crash).
    #[default]
    HighwayEnv,
    /// First-come-first-served reservation of conflicting box lanes (this module) among
    /// surrounding vehicles; highway-env's rule between a surrounding vehicle and the ego.
    FirstComeFirstServed,
}

impl YieldingRule {
    /// The names a config accepts, in declaration order.
    pub const NAMES: [&'static str; 2] = ["highway_env", "first_come_first_served"];
}

/// A vehicle requests the box once its front is this close to the entry (m): at the
/// intersection's 6–10 m/s about 3–5 s ahead, well before it must decide to stop.
pub const REQUEST_DISTANCE_M: f64 = 30.0;
/// A vehicle has cleared the box once its rear is this many vehicle lengths down its exit
/// lane: MOBIL may change lanes there, across the lane a later vehicle leaves the box on.
pub const CLEAR_LENGTHS: f64 = 3.0;
/// Spacing of the path samples of the conflict table (m).
const SAMPLE_STEP_M: f64 = 0.5;
/// Bodies of the conflict table are enlarged by this factor (length and width), for the
/// lateral and longitudinal slack of the steering controller.
const BODY_MARGIN_FACTOR: f64 = 1.2;
/// Extra distance kept before the entry when stopping (m).
const STOP_MARGIN_M: f64 = 1.0;

/// Where a surrounding vehicle is with respect to the box.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    /// On an approach lane, `distance_m` from its front to the box entry, heading for
    /// box lane `lane` (an index into [`ConflictZone::box_lanes`]).
    Approaching { lane: usize, distance_m: f64 },
    /// On a box lane (front past the entry).
    Inside { lane: usize },
    /// Anywhere else (approach without a box lane ahead, exit lanes, off the graph).
    Elsewhere,
}

/// One request for the box.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Request {
    id: u32,
    /// Box lane (index into `box_lanes`); updated while approaching (a lane change may
    /// change it), fixed once inside.
    lane: usize,
    /// Regulation tick of the request (the world's road step).
    tick: u64,
    /// Distance to the entry at the request (m), the tie-break within a tick.
    distance_m: f64,
    /// The vehicle's front has passed the entry.
    entered: bool,
}

impl Request {
    fn before(&self, other: &Request) -> bool {
        (self.tick, self.distance_m, self.id) < (other.tick, other.distance_m, other.id)
    }
}

/// The conflict table of a network and the reservations of the current episode.
#[derive(Debug, Clone, Default)]
pub struct ConflictZone {
    /// Box lanes (`ir* → il*`) in graph order.
    box_lanes: Vec<LaneIndex>,
    /// `conflicts[a * n + b]`: vehicles on box lanes a and b may collide.
    conflicts: Vec<bool>,
    /// Lane count of the network the table was built for (0 = not built).
    built_for_lanes: usize,
    requests: Vec<Request>,
    /// Route copy for the look-ahead of `next_lane` (which pops in place).
    route: Vec<RouteEntry>,
    /// Box lanes of the controlled vehicles inside the box at this tick.
    controlled_inside: Vec<usize>,
}

/// Whether node `name` is an inner entry (`ir*`) / inner exit (`il*`) of the intersection.
fn is_box_lane(network: &RoadNetwork, index: LaneIndex) -> bool {
    network.node_name(index.from).starts_with("ir") && network.node_name(index.to).starts_with("il")
}

/// Sampled poses along box lane `index`, extended by `stub_m` straight before its start and
/// after its end.
fn path_poses(network: &RoadNetwork, index: LaneIndex, stub_m: f64) -> Vec<(Vec2, f64)> {
    let lane = network.lane(index);
    let mut out = Vec::new();
    let (h0, p0) = (lane.heading_at(0.0), lane.position(0.0, 0.0));
    let steps = (stub_m / SAMPLE_STEP_M).ceil() as usize;
    for k in (1..=steps).rev() {
        out.push((p0 - Vec2::from_heading(h0) * (k as f64 * SAMPLE_STEP_M), h0));
    }
    let n = (lane.length_m / SAMPLE_STEP_M).ceil() as usize;
    for k in 0..=n {
        let s = (k as f64 * SAMPLE_STEP_M).min(lane.length_m);
        out.push((lane.position(s, 0.0), lane.heading_at(s)));
    }
    let (h1, p1) = (
        lane.heading_at(lane.length_m),
        lane.position(lane.length_m, 0.0),
    );
    for k in 1..=steps {
        out.push((p1 + Vec2::from_heading(h1) * (k as f64 * SAMPLE_STEP_M), h1));
    }
    out
}

/// Whether bodies of `length_m` × `width_m` on the two sampled paths can overlap.
fn paths_conflict(a: &[(Vec2, f64)], b: &[(Vec2, f64)], length_m: f64, width_m: f64) -> bool {
    let (l, w) = (length_m * BODY_MARGIN_FACTOR, width_m * BODY_MARGIN_FACTOR);
    let reach = (l * l + w * w).sqrt();
    let rect = |(center, angle_rad): (Vec2, f64)| RotatedRect {
        center,
        length_m: l,
        width_m: w,
        angle_rad,
    };
    a.iter().any(|&pa| {
        b.iter().any(|&pb| {
            (pa.0 - pb.0).norm() <= reach
                && rotated_rectangles_intersect(&rect(pa), &rect(pb), false)
        })
    })
}

/// Distance (m) a vehicle at `speed` needs to stop before the entry, given that the rule is
/// only applied every `period_s`: it may accelerate at its IDM maximum for one more period,
/// then brakes at the IDM's hard clip.
pub fn stopping_distance_m(v: &Vehicle, period_s: f64) -> f64 {
    stopping_distance_at(v.speed, &v.idm, period_s)
}

/// [`stopping_distance_m`] of a vehicle at `speed` (m/s) with IDM constants `idm`.
pub fn stopping_distance_at(speed: f64, idm: &IdmParams, period_s: f64) -> f64 {
    let speed = speed.max(0.0);
    let accel = idm.comfort_acc_max_mps2.max(0.0);
    let brake = idm.acc_max_mps2.max(0.1);
    let top = speed + accel * period_s;
    speed * period_s + 0.5 * accel * period_s * period_s + top * top / (2.0 * brake) + STOP_MARGIN_M
}

/// Smallest distance (m) from a spawned vehicle's centre to the box entry at which the rule
/// can still stop it: half its length, one period driven before the first enforcement,
/// then [`stopping_distance_at`]. Closer, two vehicles spawned on conflicting lanes may
/// both be unable to stop.
pub fn min_spawn_distance_m(speed: f64, idm: &IdmParams, length_m: f64, period_s: f64) -> f64 {
    length_m / 2.0 + speed.max(0.0) * period_s + stopping_distance_at(speed, idm, period_s)
}

impl ConflictZone {
    /// Build the conflict table of `network` for bodies of `length_m` × `width_m` (once per
    /// network; called by [`ConflictZone::enforce`] when the network changed).
    pub fn build(&mut self, network: &RoadNetwork, length_m: f64, width_m: f64) {
        self.box_lanes = network
            .lanes()
            .map(|(k, _)| k)
            .filter(|&k| is_box_lane(network, k))
            .collect();
        let paths: Vec<_> = self
            .box_lanes
            .iter()
            .map(|&k| path_poses(network, k, length_m))
            .collect();
        let n = self.box_lanes.len();
        let mut lanes = vec![false; n * n];
        for a in 0..n {
            for b in a + 1..n {
                let c = paths_conflict(&paths[a], &paths[b], length_m, width_m);
                lanes[a * n + b] = c;
                lanes[b * n + a] = c;
            }
        }
        // MOBIL may change lanes inside the box (between the lanes of one road), so the
        // table is by road: two lanes conflict when any lanes of their roads do, and two
        // lanes of the same road conflict with each other.
        let road = |k: usize| (self.box_lanes[k].from, self.box_lanes[k].to);
        self.conflicts = vec![false; n * n];
        for a in 0..n {
            for b in 0..n {
                let same_road = road(a) == road(b);
                let c = (same_road && a != b)
                    || (0..n).any(|x| {
                        road(x) == road(a) && (0..n).any(|y| road(y) == road(b) && lanes[x * n + y])
                    });
                self.conflicts[a * n + b] = c;
            }
        }
        self.built_for_lanes = network.lane_count_total();
        self.requests.clear();
    }

    /// Whether vehicles on box lanes `a` and `b` may collide.
    pub fn lanes_conflict(&self, a: LaneIndex, b: LaneIndex) -> bool {
        let (Some(i), Some(j)) = (self.box_lane(a), self.box_lane(b)) else {
            return false;
        };
        self.conflicts[i * self.box_lanes.len() + j]
    }

    /// The box lanes, in graph order.
    pub fn box_lanes(&self) -> &[LaneIndex] {
        &self.box_lanes
    }

    /// Forget every reservation (a new episode: vehicle ids are reused).
    pub fn clear_requests(&mut self) {
        self.requests.clear();
    }

    /// Ids of the vehicles holding or waiting for the box, in request order.
    pub fn request_order(&self) -> impl Iterator<Item = u32> + '_ {
        let mut order: Vec<&Request> = self.requests.iter().collect();
        order.sort_by(|a, b| {
            if a.before(b) {
                std::cmp::Ordering::Less
            } else {
                std::cmp::Ordering::Greater
            }
        });
        order.into_iter().map(|r| r.id)
    }

    fn box_lane(&self, index: LaneIndex) -> Option<usize> {
        self.box_lanes.iter().position(|&k| k == index)
    }

    /// Where `v` is: the box lane it is on or heading for, and its distance to the entry.
    fn place(&mut self, v: &Vehicle, network: &RoadNetwork) -> Place {
        let front_m = v.params.length_m / 2.0;
        if let Some(k) = self.box_lane(v.lane_index) {
            return Place::Inside { lane: k };
        }
        if let Some(k) = self.box_lane(v.target_lane_index) {
            // follow_road switches the target 2.5 m before the end of the approach lane.
            let s = network
                .lane(v.target_lane_index)
                .local_coordinates(v.position)
                .0;
            return if s + front_m >= 0.0 {
                Place::Inside { lane: k }
            } else {
                Place::Approaching {
                    lane: k,
                    distance_m: -(s + front_m),
                }
            };
        }
        let approach = v.target_lane_index;
        if !network.node_name(approach.to).starts_with("ir") {
            return Place::Elsewhere;
        }
        self.route.clear();
        self.route.extend_from_slice(&v.route);
        let next = network.next_lane(approach, &mut self.route, v.position);
        let Some(k) = self.box_lane(next) else {
            return Place::Elsewhere;
        };
        let lane = network.lane(approach);
        let s = lane.local_coordinates(v.position).0;
        Place::Approaching {
            lane: k,
            distance_m: lane.length_m - s - front_m,
        }
    }

    /// Whether the vehicle of a request has left the box far enough for conflicting lanes
    /// to be used (its rear [`CLEAR_LENGTHS`] vehicle lengths down an exit lane), or is gone.
    fn cleared(&self, request: &Request, vehicles: &[Vehicle], network: &RoadNetwork) -> bool {
        let Some(v) = vehicles.iter().find(|v| v.id == request.id) else {
            return true;
        };
        if v.crashed {
            // A wreck in the box blocks the conflicting lanes; one before it does not.
            let in_box = |lane| self.box_lane(lane).is_some();
            return !(in_box(v.lane_index) || in_box(v.target_lane_index));
        }
        if !request.entered {
            return false;
        }
        let lane = v.lane_index;
        if !network.is_exit_lane(lane) {
            return false;
        }
        network.lane(lane).local_coordinates(v.position).0
            >= (CLEAR_LENGTHS + 0.5) * v.params.length_m
    }

    /// Apply the rule at a regulation tick: update the requests of the surrounding vehicles
    /// and make those that must wait yield (via `make_yield`). `tick` orders requests;
    /// `period_s` is the time until the next tick.
    pub fn enforce(
        &mut self,
        vehicles: &mut [Vehicle],
        network: &RoadNetwork,
        tick: u64,
        period_s: f64,
        mut make_yield: impl FnMut(&mut Vehicle),
    ) {
        if self.built_for_lanes != network.lane_count_total() {
            let v = crate::vehicle::VehicleParams::HIGHWAY_ENV;
            self.build(network, v.length_m, v.width_m);
        }
        // Where the vehicles with a request are now (entered the box, changed lanes).
        for k in 0..self.requests.len() {
            let r = self.requests[k];
            if r.entered {
                continue;
            }
            let Some(v) = vehicles.iter().find(|v| v.id == r.id) else {
                continue;
            };
            match self.place(v, network) {
                Place::Approaching { lane, .. } | Place::Inside { lane } => {
                    self.requests[k].lane = lane
                }
                Place::Elsewhere => {}
            }
        }
        // Drop the requests of vehicles that are gone or have cleared the box.
        let mut k = 0;
        while k < self.requests.len() {
            if self.cleared(&self.requests[k], vehicles, network) {
                self.requests.remove(k);
            } else {
                k += 1;
            }
        }
        // New requests, in list order.
        for v in vehicles.iter() {
            if v.kind != VehicleKind::Idm || self.requests.iter().any(|r| r.id == v.id) {
                continue;
            }
            let request = match self.place(v, network) {
                Place::Approaching { lane, distance_m } => {
                    let reach = REQUEST_DISTANCE_M.max(stopping_distance_m(v, period_s));
                    (distance_m <= reach).then_some(Request {
                        id: v.id,
                        lane,
                        tick,
                        distance_m,
                        entered: false,
                    })
                }
                // In the box without a request (spawned this close): first among this
                // tick's requests.
                Place::Inside { lane } => Some(Request {
                    id: v.id,
                    lane,
                    tick,
                    distance_m: f64::NEG_INFINITY,
                    entered: false,
                }),
                Place::Elsewhere => None,
            };
            self.requests.extend(request);
        }
        // Who must wait: an earlier, uncleared request on a conflicting lane. A vehicle
        // enters (and is never stopped again) only when its front passes the entry while
        // nobody blocks it; a waiting vehicle that creeps over the line (a yielding IDM
        // vehicle oscillates around speed 0) keeps waiting.
        let n = self.box_lanes.len();
        // A controlled vehicle (the ego) in the box holds its lane too: nobody may enter a
        // conflicting lane while it is there (it never waits: it is not in the order).
        self.controlled_inside.clear();
        for v in vehicles.iter().filter(|v| v.kind != VehicleKind::Idm) {
            if let Place::Inside { lane } = self.place(v, network) {
                self.controlled_inside.push(lane);
            }
        }
        for v in vehicles.iter_mut() {
            if v.kind != VehicleKind::Idm {
                continue;
            }
            let Some(k) = self.requests.iter().position(|r| r.id == v.id) else {
                continue;
            };
            let mine = self.requests[k];
            if mine.entered {
                continue;
            }
            let blocked = self
                .requests
                .iter()
                .any(|r| r.before(&mine) && self.conflicts[r.lane * n + mine.lane])
                || self
                    .controlled_inside
                    .iter()
                    .any(|&e| e == mine.lane || self.conflicts[e * n + mine.lane]);
            match self.place(v, network) {
                Place::Inside { .. } if !blocked => self.requests[k].entered = true,
                Place::Inside { .. } => make_yield(v),
                Place::Approaching { distance_m, .. }
                    if blocked && distance_m <= stopping_distance_m(v, period_s) =>
                {
                    make_yield(v)
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::controller::plan_route_to;
    use crate::vehicle::IdmParams;

    fn vehicle(net: &RoadNetwork, id: u32, arm: u8, s: f64, speed: f64, dest: u8) -> Vehicle {
        let lane = net.lane(
            net.lane_index(&format!("o{arm}"), &format!("ir{arm}"), 0)
                .unwrap(),
        );
        let mut v = Vehicle::idm(
            id,
            net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            speed,
            None,
            IdmParams::INTERSECTION,
        );
        plan_route_to(&mut v, net, net.node_id(&format!("o{dest}")).unwrap(), None);
        v
    }

    fn box_lane(net: &RoadNetwork, from: u8, to: u8) -> LaneIndex {
        net.lane_index(&format!("ir{from}"), &format!("il{to}"), 0)
            .unwrap()
    }

    #[test]
    fn crossing_merging_and_diverging_paths_conflict_parallel_ones_do_not() {
        let net = RoadNetwork::intersection(1);
        let mut zone = ConflictZone::default();
        zone.build(&net, 5.0, 2.0);
        assert_eq!(zone.box_lanes().len(), 12);
        // South → north straight crosses west → east straight (arm 1 to arm 3).
        assert!(zone.lanes_conflict(box_lane(&net, 0, 2), box_lane(&net, 1, 3)));
        // The opposite straights run side by side, 4 m apart.
        assert!(!zone.lanes_conflict(box_lane(&net, 0, 2), box_lane(&net, 2, 0)));
        // Two right turns from different arms never meet.
        assert!(!zone.lanes_conflict(box_lane(&net, 0, 3), box_lane(&net, 2, 1)));
        // Same entry, different movements (diverging), and the same exit (merging).
        assert!(zone.lanes_conflict(box_lane(&net, 0, 2), box_lane(&net, 0, 3)));
        assert!(zone.lanes_conflict(box_lane(&net, 1, 3), box_lane(&net, 0, 3)));
        // A lane does not conflict with itself (IDM keeps the gap).
        assert!(!zone.lanes_conflict(box_lane(&net, 0, 2), box_lane(&net, 0, 2)));
    }

    #[test]
    fn the_later_request_waits_until_the_earlier_clears_the_box() {
        let net = RoadNetwork::intersection(1);
        let mut zone = ConflictZone::default();
        let approach = net.lane(net.lane_index("o0", "ir0", 0).unwrap()).length_m;
        // Vehicle 1 (south → north) is nearer the box than vehicle 2 (west → east).
        let mut vehicles = vec![
            vehicle(&net, 2, 1, approach - 12.0, 8.0, 3),
            vehicle(&net, 1, 0, approach - 8.0, 8.0, 2),
        ];
        let mut yielded = Vec::new();
        zone.enforce(&mut vehicles, &net, 7, 7.0 / 15.0, |v| yielded.push(v.id));
        assert_eq!(zone.request_order().collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(yielded, vec![2], "the later request stops before the box");
        // Vehicle 1 goes through the box, then 20 m down its exit lane.
        let inside = box_lane(&net, 0, 2);
        vehicles[1].position = net.lane(inside).position(6.0, 0.0);
        vehicles[1].lane_index = inside;
        vehicles[1].target_lane_index = inside;
        yielded.clear();
        zone.enforce(&mut vehicles, &net, 14, 7.0 / 15.0, |v| yielded.push(v.id));
        assert_eq!(yielded, vec![2], "vehicle 1 is in the box");
        let exit = net.lane_index("il2", "o2", 0).unwrap();
        let lane = net.lane(exit);
        vehicles[1].position = lane.position(20.0, 0.0);
        vehicles[1].heading = lane.heading_at(20.0);
        vehicles[1].lane_index = exit;
        vehicles[1].target_lane_index = exit;
        yielded.clear();
        zone.enforce(&mut vehicles, &net, 21, 7.0 / 15.0, |v| yielded.push(v.id));
        assert!(yielded.is_empty(), "cleared: vehicle 2 may go");
        assert_eq!(zone.request_order().collect::<Vec<_>>(), vec![2]);
    }

    #[test]
    fn a_vehicle_far_from_the_entry_does_not_stop_yet_and_non_conflicting_ones_go() {
        let net = RoadNetwork::intersection(1);
        let mut zone = ConflictZone::default();
        let approach = net.lane(net.lane_index("o0", "ir0", 0).unwrap()).length_m;
        let mut vehicles = vec![
            vehicle(&net, 1, 0, approach - 6.0, 8.0, 2),
            // Crossing, requested but 25 m out: more than its stopping distance.
            vehicle(&net, 2, 1, approach - 27.0, 8.0, 3),
            // Opposite straight: no conflict with vehicle 1.
            vehicle(&net, 3, 2, approach - 7.0, 8.0, 0),
        ];
        assert!(stopping_distance_m(&vehicles[1], 7.0 / 15.0) < 25.0);
        let mut yielded = Vec::new();
        zone.enforce(&mut vehicles, &net, 7, 7.0 / 15.0, |v| yielded.push(v.id));
        assert_eq!(zone.request_order().count(), 3);
        assert!(yielded.is_empty(), "{yielded:?}");
        // Closer: now it must stop.
        let lane = net.lane(vehicles[1].lane_index);
        vehicles[1].position = lane.position(approach - 14.0, 0.0);
        zone.enforce(&mut vehicles, &net, 14, 7.0 / 15.0, |v| yielded.push(v.id));
        assert_eq!(yielded, vec![2]);
    }

    #[test]
    fn nobody_enters_a_lane_crossing_the_ego_in_the_box() {
        use crate::vehicle::VehicleParams;
        let net = RoadNetwork::intersection(1);
        let mut zone = ConflictZone::default();
        let approach = net.lane(net.lane_index("o1", "ir1", 0).unwrap()).length_m;
        let inside = box_lane(&net, 0, 2);
        let lane = net.lane(inside);
        let mut ego = Vehicle::ego(
            0,
            &net,
            lane.position(4.0, 0.0),
            lane.heading_at(4.0),
            5.0,
            None,
            &[0.0, 4.5, 9.0],
            VehicleParams::HIGHWAY_ENV,
        );
        plan_route_to(&mut ego, &net, net.node_id("o2").unwrap(), None);
        let mut vehicles = vec![vehicle(&net, 1, 1, approach - 8.0, 6.0, 3), ego];
        let mut yielded = Vec::new();
        zone.enforce(&mut vehicles, &net, 7, 7.0 / 15.0, |v| yielded.push(v.id));
        assert_eq!(yielded, vec![1]);
        assert_eq!(
            zone.request_order().collect::<Vec<_>>(),
            vec![1],
            "the ego never requests"
        );
        // The ego has left the box.
        vehicles.pop();
        yielded.clear();
        zone.enforce(&mut vehicles, &net, 14, 7.0 / 15.0, |v| yielded.push(v.id));
        assert!(yielded.is_empty());
    }

    #[test]
    fn a_wreck_in_the_box_keeps_its_reservation() {
        let net = RoadNetwork::intersection(1);
        let mut zone = ConflictZone::default();
        let approach = net.lane(net.lane_index("o0", "ir0", 0).unwrap()).length_m;
        let mut vehicles = vec![
            vehicle(&net, 1, 0, approach - 8.0, 8.0, 2),
            vehicle(&net, 2, 1, approach - 12.0, 8.0, 3),
        ];
        zone.enforce(&mut vehicles, &net, 7, 7.0 / 15.0, |_| {});
        // Vehicle 1 enters the box and is wrecked there.
        let inside = box_lane(&net, 0, 2);
        let lane = net.lane(inside);
        vehicles[0].position = lane.position(5.0, 0.0);
        vehicles[0].lane_index = inside;
        vehicles[0].target_lane_index = inside;
        vehicles[0].crashed = true;
        for tick in [14, 21, 28] {
            let mut yielded = Vec::new();
            zone.enforce(&mut vehicles, &net, tick, 7.0 / 15.0, |v| {
                yielded.push(v.id)
            });
            assert_eq!(yielded, vec![2], "tick {tick}");
        }
        // Towed away: the box is free.
        vehicles.remove(0);
        let mut yielded = Vec::new();
        zone.enforce(&mut vehicles, &net, 35, 7.0 / 15.0, |v| yielded.push(v.id));
        assert!(yielded.is_empty());
    }
}
