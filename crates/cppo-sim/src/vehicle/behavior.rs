//! IDM longitudinal control, MOBIL lane changes and the neighbour search of the road
//! (highway-env's `vehicle/behavior.py` and `Road.neighbour_vehicles`).
//!
//! Functions take the road network, the vehicle that decides and the other vehicles of the
//! road explicitly. The other vehicles are an [`Others`] view: the road's vehicle list with
//! the deciding vehicle taken out, so the deciding vehicle can be mutated in place while
//! the others are read (the road acts vehicle by vehicle in list order, each decision
//! seeing the decisions already taken this frame, exactly as highway-env's `Road.act`).
//!
//! Constants: A = `comfort_acc_max_mps2`, b = −`comfort_acc_min_mps2`, s0 =
//! `distance_wanted_m`, T = `time_wanted_s`, δ = `delta`. Gaps are centre to centre.

use crate::math::not_zero;
use crate::quirks::Quirks;
use crate::road::lane::{Lane, LaneGeometry};
use crate::road::network::{LaneIndex, RoadNetwork};
use crate::vehicle::controller::{follow_road_checked, steering_control};
use crate::vehicle::{IdmParams, Vehicle, VehicleKind};

/// Margin (m) beyond the half lane width inside which another vehicle counts as being on
/// the searched lane (`neighbour_vehicles` uses `on_lane(margin=1)`).
pub const NEIGHBOUR_LANE_MARGIN_M: f64 = 1.0;
/// MOBIL only considers a lane change when the speed is at least this (m/s).
pub const MOBIL_MIN_SPEED_MPS: f64 = 1.0;

/// How the neighbour search looks for front and rear vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourSearch {
    /// Only the searched lane itself (highway-env default, intersection-v0).
    #[default]
    SingleLane,
    /// Also the lanes connected to its end and start (`neighbour_vehicles_connected_lanes`,
    /// intersection-v2), with their s shifted into the searched lane's frame.
    ConnectedLanes,
}

/// The road's vehicles seen from one of them: the list with that vehicle taken out.
/// Indices are positions in the full list.
#[derive(Debug, Clone, Copy)]
pub struct Others<'a> {
    before: &'a [Vehicle],
    after: &'a [Vehicle],
}

impl<'a> Others<'a> {
    /// The vehicles of `before` (indices 0..k) and `after` (indices k+1..), where k is the
    /// index of the vehicle taken out.
    pub fn new(before: &'a [Vehicle], after: &'a [Vehicle]) -> Self {
        Others { before, after }
    }

    /// Every vehicle of `vehicles` but the one at `index`.
    pub fn excluding(vehicles: &'a [Vehicle], index: usize) -> Self {
        let index = index.min(vehicles.len());
        let after = vehicles.get(index + 1..).unwrap_or(&[]);
        Others {
            before: &vehicles[..index],
            after,
        }
    }

    /// Index of the vehicle taken out.
    #[inline]
    pub fn gap_index(&self) -> usize {
        self.before.len()
    }

    /// (full-list index, vehicle), in list order.
    #[inline]
    pub fn iter(&self) -> impl Iterator<Item = (usize, &'a Vehicle)> + 'a {
        let k = self.before.len();
        self.before.iter().enumerate().chain(
            self.after
                .iter()
                .enumerate()
                .map(move |(j, v)| (j + k + 1, v)),
        )
    }

    /// The vehicle at full-list index `index` (not the one taken out).
    #[inline]
    pub fn get(&self, index: usize) -> &'a Vehicle {
        let k = self.before.len();
        if index < k {
            &self.before[index]
        } else {
            &self.after[index - k - 1]
        }
    }
}

/// Front and rear neighbours found by [`neighbour_vehicles`] (full-list indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Neighbours {
    pub front: Option<usize>,
    pub rear: Option<usize>,
}

/// `Road.neighbour_vehicles(vehicle, lane_index)`: the closest vehicle ahead (s_v ≥ s) and
/// behind (s_v < s) of `position` along `lane_index`, among the vehicles that lie on that
/// lane with a 1 m margin. On exact ties the last candidate seen wins for the front and the
/// first for the rear (highway-env's comparisons).
pub fn neighbour_vehicles(
    network: &RoadNetwork,
    lane_index: LaneIndex,
    position: crate::math::Vec2,
    others: Others<'_>,
    search: NeighbourSearch,
) -> Neighbours {
    let lane = network.lane(lane_index);
    let s = lane.local_coordinates(position).0;
    let mut front: Option<(f64, usize)> = None;
    let mut rear: Option<(f64, usize)> = None;
    let mut consider = |s_v: f64, k: usize| {
        if s <= s_v && front.is_none_or(|(sf, _)| s_v <= sf) {
            front = Some((s_v, k));
        }
        if s_v < s && rear.is_none_or(|(sr, _)| s_v > sr) {
            rear = Some((s_v, k));
        }
    };
    match search {
        NeighbourSearch::SingleLane => {
            for (k, v) in others.iter() {
                if !may_be_on_lane(lane, v.position) {
                    continue;
                }
                let (s_v, r_v) = lane.local_coordinates(v.position);
                if lane.on_lane_local(s_v, r_v, NEIGHBOUR_LANE_MARGIN_M) {
                    consider(s_v, k);
                }
            }
        }
        NeighbourSearch::ConnectedLanes => {
            let candidates = ConnectedLanes::of(network, lane_index, lane);
            for (k, v) in others.iter() {
                if let Some(s_v) = candidates.s_of(v.position) {
                    consider(s_v, k);
                }
            }
        }
    }
    Neighbours {
        front: front.map(|(_, k)| k),
        rear: rear.map(|(_, k)| k),
    }
}

/// Cheap exact pre-test of the neighbour search on an arc: |r| = |radius − |p − centre||
/// must not exceed w/2 + margin (the same |r| that `local_coordinates` computes), which
/// rejects most vehicles without the `atan2` of the full local coordinates.
#[inline]
fn may_be_on_lane(lane: &Lane, p: crate::math::Vec2) -> bool {
    match lane.geometry {
        LaneGeometry::Circular { center, radius, .. } => {
            (radius - (p - center).norm()).abs() <= lane.width_m / 2.0 + NEIGHBOUR_LANE_MARGIN_M
        }
        LaneGeometry::Straight { .. } => true,
    }
}

/// Most lanes a connected-lanes search looks at: the lane, its next lanes and its previous
/// ones (at most 4 + 4 on the intersection; more are ignored).
const MAX_CONNECTED_LANES: usize = 12;

/// The lanes of a connected-lanes search, each with the offset that expresses its s in the
/// searched lane's frame: [searched lane (0), next lanes (same id, else id 0; +L), previous
/// lanes (−L_prev)], in highway-env's graph order. Found once per search, not per vehicle.
struct ConnectedLanes<'a> {
    lanes: [Option<(&'a Lane, f64)>; MAX_CONNECTED_LANES],
}

impl<'a> ConnectedLanes<'a> {
    fn of(network: &'a RoadNetwork, index: LaneIndex, lane: &'a Lane) -> Self {
        let mut lanes = [None; MAX_CONNECTED_LANES];
        let mut n = 0;
        let mut push = |l: &'a Lane, offset: f64| {
            if n < MAX_CONNECTED_LANES {
                lanes[n] = Some((l, offset));
                n += 1;
            }
        };
        push(lane, 0.0);
        let pick = |from, to| {
            let count = network.lanes_count(from, to);
            if count == 0 {
                None
            } else {
                let id = if (index.id as usize) < count {
                    index.id
                } else {
                    0
                };
                network.get_lane(LaneIndex::new(from, to, id))
            }
        };
        for next_to in network.outgoing(index.to) {
            if let Some(next) = pick(index.to, next_to) {
                push(next, lane.length_m);
            }
        }
        for &from in network.from_nodes() {
            if network.lanes_count(from, index.from) == 0 {
                continue;
            }
            if let Some(prev) = pick(from, index.from) {
                push(prev, -prev.length_m);
            }
        }
        ConnectedLanes { lanes }
    }

    /// A vehicle's s on the first of the lanes on which it lies with the 1 m margin, in the
    /// searched lane's frame (`None`: on none of them).
    fn s_of(&self, p: crate::math::Vec2) -> Option<f64> {
        self.lanes.iter().map_while(|c| *c).find_map(|(l, offset)| {
            if !may_be_on_lane(l, p) {
                return None;
            }
            let (s_v, r_v) = l.local_coordinates(p);
            l.on_lane_local(s_v, r_v, NEIGHBOUR_LANE_MARGIN_M)
                .then_some(s_v + offset)
        })
    }
}

/// IDM desired gap d* = s0 + v·T + v·Δv/(2√(A·b)) (m), with Δv the closing speed: the
/// velocity difference projected on the ego's direction (`projected`) or the plain speed
/// difference. `floored` applies Treiber's max(0, ·) to the dynamic part (highway-env does
/// not: quirk `idm_desired_gap_unfloored`).
pub fn desired_gap(
    idm: &IdmParams,
    ego: &Vehicle,
    front: &Vehicle,
    projected: bool,
    floored: bool,
) -> f64 {
    let d0 = idm.distance_wanted_m;
    let tau = idm.time_wanted_s;
    let ab = -idm.comfort_acc_max_mps2 * idm.comfort_acc_min_mps2;
    let dv = if projected {
        (ego.velocity() - front.velocity()).dot(ego.direction())
    } else {
        ego.speed - front.speed
    };
    if floored {
        d0 + (ego.speed * tau + ego.speed * dv / (2.0 * ab.sqrt())).max(0.0)
    } else {
        d0 + ego.speed * tau + ego.speed * dv / (2.0 * ab.sqrt())
    }
}

/// IDM acceleration (m/s², not clipped) of `ego` behind `front`, with the constants `idm`
/// (those of the vehicle doing the computation), the speed limit of `ego_lane` (the ego's
/// closest lane) and the gap measured along `gap_lane`:
/// a = A·(1 − (max(v, 0)/|nz(v0)|)^δ) − A·(d*/nz(d))², v0 = target speed clipped to
/// [0, speed limit].
pub fn idm_acceleration(
    idm: &IdmParams,
    ego: &Vehicle,
    ego_lane: &Lane,
    front: Option<&Vehicle>,
    gap_lane: &Lane,
    floored_gap: bool,
) -> f64 {
    let v0 = ego.target_speed.clamp(0.0, ego_lane.speed_limit_mps);
    let a_max = idm.comfort_acc_max_mps2;
    let mut acceleration =
        a_max * (1.0 - (ego.speed.max(0.0) / not_zero(v0).abs()).powf(idm.delta));
    if let Some(front) = front {
        let d = gap_lane.local_coordinates(front.position).0
            - gap_lane.local_coordinates(ego.position).0;
        let ratio = desired_gap(idm, ego, front, true, floored_gap) / not_zero(d);
        acceleration -= a_max * (ratio * ratio);
    }
    acceleration
}

/// `IDMVehicle.acceleration(ego_vehicle=ego, front_vehicle=front)` as highway-env calls it:
/// speed limit and gap on the ego's closest lane. 0 without an ego (MOBIL's missing rear).
pub fn acceleration(
    idm: &IdmParams,
    network: &RoadNetwork,
    ego: Option<&Vehicle>,
    front: Option<&Vehicle>,
    quirks: &Quirks,
) -> f64 {
    let Some(ego) = ego else { return 0.0 };
    let lane = network.lane(ego.lane_index);
    idm_acceleration(
        idm,
        ego,
        lane,
        front,
        lane,
        !quirks.idm_desired_gap_unfloored,
    )
}

/// The IDM constants used to evaluate `subject` when `decider` reasons about it (MOBIL).
#[inline]
fn params_for<'v>(
    decider: &'v Vehicle,
    subject: Option<&'v Vehicle>,
    quirks: &Quirks,
) -> &'v IdmParams {
    match subject {
        Some(s) if !quirks.mobil_uses_own_idm_params => &s.idm,
        _ => &decider.idm,
    }
}

/// MOBIL (`IDMVehicle.mobil`): whether `me` should change onto `candidate`.
pub fn mobil(
    me: &Vehicle,
    candidate: LaneIndex,
    others: Others<'_>,
    network: &RoadNetwork,
    search: NeighbourSearch,
    quirks: &Quirks,
) -> bool {
    let braking_limit = -me.idm.lane_change_max_braking_imposed_mps2;
    let get = |k: Option<usize>| k.map(|k| others.get(k));
    let accel = |ego: Option<&Vehicle>, front: Option<&Vehicle>| {
        acceleration(params_for(me, ego, quirks), network, ego, front, quirks)
    };
    // Is the manoeuvre unsafe for the new follower?
    let new = neighbour_vehicles(network, candidate, me.position, others, search);
    let (new_preceding, new_following) = (get(new.front), get(new.rear));
    let new_following_a = accel(new_following, new_preceding);
    let new_following_pred_a = accel(new_following, Some(me));
    if new_following_pred_a < braking_limit {
        return false;
    }
    let old = neighbour_vehicles(network, me.lane_index, me.position, others, search);
    let (old_preceding, old_following) = (get(old.front), get(old.rear));
    let self_pred_a = accel(Some(me), new_preceding);
    match me.route.first().and_then(|head| head.id) {
        Some(route_id) => {
            // A planned lane: only move towards it, and only if that is safe for me.
            let target = me.target_lane_index.id as i32;
            let towards = (candidate.id as i32 - target).signum();
            if towards != (route_id as i32 - target).signum() {
                return false;
            }
            if self_pred_a < braking_limit {
                return false;
            }
        }
        None => {
            let self_a = accel(Some(me), old_preceding);
            let old_following_a = accel(old_following, Some(me));
            let old_following_pred_a = accel(old_following, old_preceding);
            let jerk = self_pred_a - self_a
                + me.idm.politeness
                    * (new_following_pred_a - new_following_a + old_following_pred_a
                        - old_following_a);
            if jerk < me.idm.lane_change_min_acc_gain_mps2 {
                return false;
            }
        }
    }
    true
}

/// `IDMVehicle.change_lane_policy`: abort a lane change someone else is also making into
/// the same lane just ahead; otherwise, every `lane_change_delay_s` (MOBIL timer), move to
/// a reachable side lane that MOBIL accepts (later side lanes overwrite earlier ones).
pub fn change_lane_policy(
    me: &mut Vehicle,
    others: Others<'_>,
    network: &RoadNetwork,
    search: NeighbourSearch,
    quirks: &Quirks,
) {
    if me.lane_index != me.target_lane_index {
        let same_road = me.lane_index.from == me.target_lane_index.from
            && me.lane_index.to == me.target_lane_index.to;
        if same_road {
            let lane = network.lane(me.lane_index);
            let s_me = lane.local_coordinates(me.position).0;
            for (_, v) in others.iter() {
                if v.lane_index != me.target_lane_index
                    && v.target_lane_index == me.target_lane_index
                {
                    let d = lane.local_coordinates(v.position).0 - s_me;
                    let d_star =
                        desired_gap(&me.idm, me, v, true, !quirks.idm_desired_gap_unfloored);
                    if 0.0 < d && d < d_star {
                        me.target_lane_index = me.lane_index;
                        break;
                    }
                }
            }
        }
        return;
    }
    if me.idm.lane_change_delay_s >= me.timer_s {
        return;
    }
    me.timer_s = 0.0;
    let mut chosen = None;
    for candidate in network.side_lanes(me.lane_index) {
        if !network.lane(candidate).is_reachable_from(me.position) {
            continue;
        }
        if me.speed.abs() < MOBIL_MIN_SPEED_MPS {
            continue;
        }
        if mobil(me, candidate, others, network, search, quirks) {
            chosen = Some(candidate);
        }
    }
    if let Some(candidate) = chosen {
        me.target_lane_index = candidate;
    }
}

/// IDM acceleration of `me` from the front vehicle on each searched lane, highway-env's
/// way (quirk `idm_front_on_closest_lane`: the closest lane, then the target lane if it
/// differs, gaps on the closest lane) or the corrected way (the target lane, plus the
/// closest lane during a lane change on the same road, each gap on its own lane).
pub fn idm_longitudinal(
    me: &Vehicle,
    others: Others<'_>,
    network: &RoadNetwork,
    search: NeighbourSearch,
    quirks: &Quirks,
) -> f64 {
    let floored = !quirks.idm_desired_gap_unfloored;
    let closest = me.lane_index;
    let target = me.target_lane_index;
    let closest_lane = network.lane(closest);
    let front_on = |lane_index: LaneIndex| {
        neighbour_vehicles(network, lane_index, me.position, others, search)
            .front
            .map(|k| others.get(k))
    };
    if quirks.idm_front_on_closest_lane {
        let mut acc = idm_acceleration(
            &me.idm,
            me,
            closest_lane,
            front_on(closest),
            closest_lane,
            floored,
        );
        if closest != target {
            let a = idm_acceleration(
                &me.idm,
                me,
                closest_lane,
                front_on(target),
                closest_lane,
                floored,
            );
            acc = acc.min(a);
        }
        acc
    } else {
        let target_lane = network.lane(target);
        let mut acc = idm_acceleration(
            &me.idm,
            me,
            closest_lane,
            front_on(target),
            target_lane,
            floored,
        );
        let changing_lane =
            closest != target && closest.from == target.from && closest.to == target.to;
        if changing_lane {
            let a = idm_acceleration(
                &me.idm,
                me,
                closest_lane,
                front_on(closest),
                closest_lane,
                floored,
            );
            acc = acc.min(a);
        }
        acc
    }
}

/// `IDMVehicle.act()` (spec §5.2) for `me`, the others being read-only: nothing if crashed;
/// follow the road; MOBIL (if lane changes are enabled); steering towards the target lane
/// clipped to ±max steering; IDM on the searched lanes, clipped to ±`acc_max_mps2`. The
/// command is stored in `me.action`.
pub fn idm_act(
    me: &mut Vehicle,
    others: Others<'_>,
    network: &RoadNetwork,
    search: NeighbourSearch,
    quirks: &Quirks,
) {
    if me.crashed {
        return;
    }
    follow_road_checked(me, network, quirks);
    if me.enable_lane_change {
        change_lane_policy(me, others, network, search, quirks);
    }
    let max_steer = me.params.max_steering_rad;
    let steering = steering_control(me, network, me.target_lane_index).clamp(-max_steer, max_steer);
    let acc_max = me.idm.acc_max_mps2;
    let acceleration =
        idm_longitudinal(me, others, network, search, quirks).clamp(-acc_max, acc_max);
    me.action.steering_rad = steering;
    me.action.acceleration_mps2 = acceleration;
}

/// [`idm_act`] for `vehicles[i]`, the rest of the list being the others. Does nothing for a
/// vehicle that is not an IDM vehicle.
pub fn idm_act_at(
    vehicles: &mut [Vehicle],
    i: usize,
    network: &RoadNetwork,
    search: NeighbourSearch,
    quirks: &Quirks,
) {
    let (before, rest) = vehicles.split_at_mut(i);
    let Some((me, after)) = rest.split_first_mut() else {
        return;
    };
    if me.kind != VehicleKind::Idm {
        return;
    }
    idm_act(me, Others::new(before, after), network, search, quirks);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use proptest::prelude::*;

    fn car(net: &RoadNetwork, id: u32, lane: (&str, &str, u8), s: f64, speed: f64) -> Vehicle {
        let l = net.lane(net.lane_index(lane.0, lane.1, lane.2).unwrap());
        Vehicle::idm(
            id,
            net,
            l.position(s, 0.0),
            l.heading_at(s),
            speed,
            None,
            IdmParams::INTERSECTION,
        )
    }

    proptest! {
        #[test]
        fn others_skip_exactly_the_taken_out_vehicle(n in 1usize..8, k in 0usize..8) {
            let net = RoadNetwork::intersection(1);
            let k = k % n;
            let vehicles: Vec<Vehicle> = (0..n).map(|i| car(&net, i as u32, ("o1", "ir1", 0), 10.0 * i as f64, 5.0)).collect();
            let others = Others::excluding(&vehicles, k);
            let ids: Vec<usize> = others.iter().map(|(i, v)| { assert_eq!(v.id as usize, i); i }).collect();
            let want: Vec<usize> = (0..n).filter(|&i| i != k).collect();
            prop_assert_eq!(&ids, &want);
            for i in want {
                prop_assert_eq!(others.get(i).id as usize, i);
            }
            prop_assert_eq!(others.gap_index(), k);
        }
    }

    #[test]
    fn neighbours_ties_and_margin() {
        let net = RoadNetwork::intersection(1);
        let lane = ("o1", "ir1", 0);
        let mut vehicles = vec![
            car(&net, 0, lane, 50.0, 8.0),
            car(&net, 1, lane, 60.0, 8.0),
            car(&net, 2, lane, 60.0, 8.0),
            car(&net, 3, lane, 40.0, 8.0),
            car(&net, 4, lane, 40.0, 8.0),
            car(&net, 5, lane, 55.0, 8.0),
        ];
        // Vehicle 5 sits 3.5 m to the side: outside the 1 m margin (|r| ≤ 3).
        vehicles[5].position += Vec2::new(0.0, 3.5);
        let index = net.lane_index(lane.0, lane.1, lane.2).unwrap();
        let n = neighbour_vehicles(
            &net,
            index,
            vehicles[0].position,
            Others::excluding(&vehicles, 0),
            NeighbourSearch::SingleLane,
        );
        // Front tie: the last seen wins; rear tie: the first seen wins.
        assert_eq!(
            n,
            Neighbours {
                front: Some(2),
                rear: Some(3)
            }
        );
    }

    #[test]
    fn desired_gap_floor() {
        let net = RoadNetwork::intersection(1);
        let slow = car(&net, 0, ("o1", "ir1", 0), 50.0, 1.0);
        let fast = car(&net, 1, ("o1", "ir1", 0), 60.0, 20.0);
        let idm = IdmParams::INTERSECTION;
        let raw = desired_gap(&idm, &slow, &fast, true, false);
        assert!(raw < idm.distance_wanted_m, "{raw}");
        assert_eq!(
            desired_gap(&idm, &slow, &fast, true, true),
            idm.distance_wanted_m
        );
    }

    #[test]
    fn mobil_leaves_a_blocked_lane_when_the_route_allows_it() {
        let net = RoadNetwork::intersection(2);
        // On the two-lane straight road (route head id None): a stopped car 12 m ahead.
        let mut me = car(&net, 0, ("ir1", "il3", 0), 2.0, 8.0);
        me.route = vec![crate::road::network::RouteEntry {
            from: me.lane_index.from,
            to: me.lane_index.to,
            id: None,
        }];
        me.has_route = true;
        me.timer_s = 1.5;
        let blocker = car(&net, 1, ("ir1", "il3", 0), 14.0, 0.0);
        let vehicles = vec![me.clone(), blocker];
        let quirks = Quirks::highway_env_1_12();
        change_lane_policy(
            &mut me,
            Others::excluding(&vehicles, 0),
            &net,
            NeighbourSearch::SingleLane,
            &quirks,
        );
        assert_eq!(me.target_lane_index.id, 1, "moves to the free lane");
        assert_eq!(me.timer_s, 0.0);
        // Not before the lane-change delay.
        let mut me2 = vehicles[0].clone();
        me2.timer_s = 0.5;
        change_lane_policy(
            &mut me2,
            Others::excluding(&vehicles, 0),
            &net,
            NeighbourSearch::SingleLane,
            &quirks,
        );
        assert_eq!(me2.target_lane_index.id, 0);
    }

    #[test]
    fn connected_lanes_see_across_the_stop_line() {
        let net = RoadNetwork::intersection(1);
        let me = car(&net, 0, ("o1", "ir1", 0), 96.0, 8.0);
        let ahead = car(&net, 1, ("ir1", "il3", 0), 6.0, 8.0);
        let vehicles = vec![me, ahead];
        let lane = vehicles[0].lane_index;
        let single = neighbour_vehicles(
            &net,
            lane,
            vehicles[0].position,
            Others::excluding(&vehicles, 0),
            NeighbourSearch::SingleLane,
        );
        assert_eq!(
            single.front, None,
            "6 m into the next lane is beyond L + 5 on this one"
        );
        let connected = neighbour_vehicles(
            &net,
            lane,
            vehicles[0].position,
            Others::excluding(&vehicles, 0),
            NeighbourSearch::ConnectedLanes,
        );
        assert_eq!(connected.front, Some(1));
    }
}
