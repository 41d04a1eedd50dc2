//! Lane-following control of highway-env's `ControlledVehicle` and `MDPVehicle`
//! (`vehicle/controller.py`): the cascaded steering controller, the proportional speed
//! controller, meta-actions, discrete target speeds, route planning, the ego's `act`
//! (with the U-turn-after-exit guard, [`ego_act`]) and the constant-speed route prediction
//! used by the regulation.
//!
//! Nothing here allocates: routes are edited in place and predictions are written into
//! caller-provided buffers.

use crate::math::{not_zero, wrap_to_pi, Vec2};
use crate::quirks::Quirks;
use crate::road::network::{LaneIndex, NodeId, RoadNetwork, RouteEntry};
use crate::vehicle::kinematics::python_or;
use crate::vehicle::{IdmParams, LowLevelAction, Vehicle, VehicleKind, VehicleParams};
use std::f64::consts::FRAC_PI_4;

/// Target-speed change of FASTER / SLOWER for a plain `ControlledVehicle` (m/s).
/// `MDPVehicle` uses its discrete target speeds instead.
pub const DELTA_SPEED_MPS: f64 = 5.0;

/// `MDPVehicle.DEFAULT_TARGET_SPEEDS` (m/s), used when no target speeds are given.
pub const DEFAULT_TARGET_SPEEDS_MPS: [f64; 3] = [20.0, 25.0, 30.0];

/// Bound of the heading correction the lateral controller may ask for (rad).
pub const MAX_HEADING_COMMAND_RAD: f64 = FRAC_PI_4;

/// highway-env's discrete meta-actions, numbered as `DiscreteMetaAction` with lateral and
/// longitudinal actions both enabled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MetaAction {
    LaneLeft = 0,
    Idle = 1,
    LaneRight = 2,
    Faster = 3,
    Slower = 4,
}

impl MetaAction {
    /// All actions in index order.
    pub const ALL: [MetaAction; 5] = [
        MetaAction::LaneLeft,
        MetaAction::Idle,
        MetaAction::LaneRight,
        MetaAction::Faster,
        MetaAction::Slower,
    ];

    /// The action of a `Discrete(5)` index, None when out of range.
    pub fn from_index(index: u8) -> Option<MetaAction> {
        MetaAction::ALL.get(usize::from(index)).copied()
    }

    pub fn index(self) -> u8 {
        self as u8
    }

    /// highway-env's name ("LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER").
    pub fn name(self) -> &'static str {
        match self {
            MetaAction::LaneLeft => "LANE_LEFT",
            MetaAction::Idle => "IDLE",
            MetaAction::LaneRight => "LANE_RIGHT",
            MetaAction::Faster => "FASTER",
            MetaAction::Slower => "SLOWER",
        }
    }

    pub fn from_name(name: &str) -> Option<MetaAction> {
        MetaAction::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// Every intermediate of [`steering_control`], named as in highway-env's source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringTrace {
    /// (s, r) of the position on the target lane (m).
    pub lane_coords: (f64, f64),
    /// Look-ahead abscissa s + v·τ_pursuit (m).
    pub lane_next_coords: f64,
    /// Lane heading at the look-ahead abscissa (rad).
    pub lane_future_heading: f64,
    /// −KP_lateral·r (m/s).
    pub lateral_speed_command: f64,
    /// asin(clip(u / nz(v), −1, 1)) (rad).
    pub heading_command: f64,
    /// Lane heading + clip(heading command, ±π/4) (rad).
    pub heading_ref: f64,
    /// KP_heading·wrap(ψ_ref − ψ) (rad/s).
    pub heading_rate_command: f64,
    /// asin(clip((L/2) / nz(v)·ω, −1, 1)) (rad).
    pub slip_angle: f64,
    /// atan(2·tan β) clipped to ±`max_steering_rad` (rad).
    pub steering_angle: f64,
}

/// [`steering_control`] with all its intermediates (spec §4.5).
pub fn steering_control_trace(
    v: &Vehicle,
    network: &RoadNetwork,
    target: LaneIndex,
) -> SteeringTrace {
    let p = &v.params;
    let kp_lateral = 1.0 / p.tau_lateral_s;
    let kp_heading = 1.0 / p.tau_heading_s;
    let lane = network.lane(target);
    let lane_coords = lane.local_coordinates(v.position);
    let lane_next_coords = lane_coords.0 + v.speed * p.tau_pursuit_s;
    let lane_future_heading = lane.heading_at(lane_next_coords);

    // Lateral position → lateral speed → heading reference.
    let lateral_speed_command = -kp_lateral * lane_coords.1;
    let heading_command = (lateral_speed_command / not_zero(v.speed))
        .clamp(-1.0, 1.0)
        .asin();
    let heading_ref = lane_future_heading
        + heading_command.clamp(-MAX_HEADING_COMMAND_RAD, MAX_HEADING_COMMAND_RAD);
    // Heading → heading rate → slip angle → steering angle.
    let heading_rate_command = kp_heading * wrap_to_pi(heading_ref - v.heading);
    let slip_angle = (p.length_m / 2.0 / not_zero(v.speed) * heading_rate_command)
        .clamp(-1.0, 1.0)
        .asin();
    let steering_angle = (2.0 * slip_angle.tan())
        .atan()
        .clamp(-p.max_steering_rad, p.max_steering_rad);
    SteeringTrace {
        lane_coords,
        lane_next_coords,
        lane_future_heading,
        lateral_speed_command,
        heading_command,
        heading_ref,
        heading_rate_command,
        slip_angle,
        steering_angle,
    }
}

/// Steering angle (rad) that makes the vehicle follow the centre line of `target`:
/// lateral offset → lateral speed → heading reference (looking τ_pursuit ahead) → heading
/// rate → slip angle → steering, clipped to ±`v.params.max_steering_rad`.
pub fn steering_control(v: &Vehicle, network: &RoadNetwork, target: LaneIndex) -> f64 {
    steering_control_trace(v, network, target).steering_angle
}

/// Proportional speed control: (target − v)/τ_acc (m/s²), **not clipped** (spec §4.6).
pub fn speed_control(v: &Vehicle, target_speed_mps: f64) -> f64 {
    1.0 / v.params.tau_acc_s * (target_speed_mps - v.speed)
}

/// `MDPVehicle.speed_to_index`: the index of the nearest of the (uniformly spaced) target
/// speeds, round((v − S₀)/(S_last − S₀)·(N − 1)) with ties to even, clipped to [0, N − 1].
/// With fewer than two target speeds the index is 0.
pub fn speed_to_index(target_speeds_mps: &[f64], speed_mps: f64) -> usize {
    let n = target_speeds_mps.len();
    if n < 2 {
        return 0;
    }
    let (first, last) = (target_speeds_mps[0], target_speeds_mps[n - 1]);
    let x = (speed_mps - first) / (last - first);
    let index = (x * (n - 1) as f64)
        .round_ties_even()
        .clamp(0.0, (n - 1) as f64);
    // NaN (e.g. equal first and last speeds) saturates to 0.
    index as usize
}

/// `MDPVehicle.index_to_speed` (m/s). `index` must be < `target_speeds_mps.len()`.
pub fn index_to_speed(target_speeds_mps: &[f64], index: usize) -> f64 {
    target_speeds_mps[index]
}

/// `follow_road`: once the position is past the end of the target lane (s > L − 2.5), the
/// target becomes the next lane along the route (popping the route head it matches).
pub fn follow_road(v: &mut Vehicle, network: &RoadNetwork) {
    if network.lane(v.target_lane_index).after_end(v.position) {
        v.target_lane_index = network.next_lane(v.target_lane_index, &mut v.route, v.position);
    }
}

/// The side lane `step` ids away (−1 left, +1 right) on the target lane's road, clipped to
/// the road, if it is reachable from the position (ControlledVehicle's lane-change rule).
fn lane_change_target(v: &Vehicle, network: &RoadNetwork, step: i32) -> Option<LaneIndex> {
    let t = v.target_lane_index;
    let count = network.lanes_count(t.from, t.to) as i32;
    let id = (i32::from(t.id) + step).clamp(0, (count - 1).max(0));
    let candidate = LaneIndex { id: id as u8, ..t };
    network
        .lane(candidate)
        .is_reachable_from(v.position)
        .then_some(candidate)
}

/// `ControlledVehicle.act(action)` (spec §4.4): follow the road, apply the meta-action
/// (FASTER/SLOWER: target speed ± 5; LANE_LEFT/RIGHT: neighbouring lane of the target road
/// if reachable; IDLE / None: nothing), then store the low-level command: steering clipped
/// to ±`max_steering_rad`, acceleration clipped to ±`max_accel_mps2` (unbounded in
/// highway-env).
pub fn controlled_act(v: &mut Vehicle, network: &RoadNetwork, action: Option<MetaAction>) {
    follow_road(v, network);
    match action {
        Some(MetaAction::Faster) => v.target_speed += DELTA_SPEED_MPS,
        Some(MetaAction::Slower) => v.target_speed -= DELTA_SPEED_MPS,
        Some(MetaAction::LaneRight) => {
            if let Some(l) = lane_change_target(v, network, 1) {
                v.target_lane_index = l;
            }
        }
        Some(MetaAction::LaneLeft) => {
            if let Some(l) = lane_change_target(v, network, -1) {
                v.target_lane_index = l;
            }
        }
        Some(MetaAction::Idle) | None => {}
    }
    let max_steering = v.params.max_steering_rad;
    let max_accel = v.params.max_accel_mps2;
    v.action = LowLevelAction {
        steering_rad: steering_control(v, network, v.target_lane_index)
            .clamp(-max_steering, max_steering),
        acceleration_mps2: speed_control(v, v.target_speed).clamp(-max_accel, max_accel),
    };
}

/// `MDPVehicle.act(action)`: FASTER / SLOWER set the speed index to
/// speed_to_index(**current speed**) ± 1 (clipped) and the target speed to that discrete
/// speed, then act without a meta-action; other actions go to [`controlled_act`].
pub fn mdp_act(v: &mut Vehicle, network: &RoadNetwork, action: Option<MetaAction>) {
    let step: i64 = match action {
        Some(MetaAction::Faster) => 1,
        Some(MetaAction::Slower) => -1,
        _ => return controlled_act(v, network, action),
    };
    let n = v.target_speeds.len();
    if n > 0 {
        let index = speed_to_index(&v.target_speeds, v.speed) as i64 + step;
        v.speed_index = index.clamp(0, n as i64 - 1) as usize;
        v.target_speed = index_to_speed(&v.target_speeds, v.speed_index);
    }
    controlled_act(v, network, None);
}

/// Whether `follow_road` must be skipped because it would turn an exhausted route at the
/// end of an exit lane into a U-turn (only when the quirk `uturn_after_exit` is off).
pub fn route_ends_on_exit(v: &Vehicle, network: &RoadNetwork) -> bool {
    let t = v.target_lane_index;
    if !network.is_exit_lane(t) {
        return false;
    }
    match v.route.as_slice() {
        [] => true,
        [only] => only.from == t.from && only.to == t.to,
        _ => false,
    }
}

/// `follow_road`, with the U-turn after an exit suppressed unless the quirk is on.
pub fn follow_road_checked(v: &mut Vehicle, network: &RoadNetwork, quirks: &Quirks) {
    if !quirks.uturn_after_exit && route_ends_on_exit(v, network) {
        return;
    }
    follow_road(v, network);
}

/// The ego's `MDPVehicle.act(action)`, with the U-turn after an exit suppressed unless the
/// quirk `uturn_after_exit` is on: when the route is exhausted at the end of an exit lane,
/// the step onto the next road is undone and the steering recomputed for the exit lane (a
/// lane-change meta-action given in that very frame is then dropped).
pub fn ego_act(
    v: &mut Vehicle,
    network: &RoadNetwork,
    action: Option<MetaAction>,
    quirks: &Quirks,
) {
    let freeze = !quirks.uturn_after_exit
        && route_ends_on_exit(v, network)
        && network.lane(v.target_lane_index).after_end(v.position);
    if !freeze {
        mdp_act(v, network, action);
        return;
    }
    let target = v.target_lane_index;
    let head = v.route.first().copied();
    mdp_act(v, network, action);
    if v.target_lane_index.from != target.from || v.target_lane_index.to != target.to {
        v.target_lane_index = target;
        if let (Some(h), true) = (head, v.route.is_empty()) {
            v.route.push(h);
        }
        let max_steer = v.params.max_steering_rad;
        v.action.steering_rad = steering_control(v, network, target).clamp(-max_steer, max_steer);
    }
}

/// `DiscreteMetaAction.get_available_actions` with lateral and longitudinal actions, as a
/// mask indexed by [`MetaAction::index`]: IDLE always; LANE_LEFT / LANE_RIGHT when a side
/// lane of the **current** lane with a smaller / larger id is reachable; FASTER when the
/// speed index is below the top; SLOWER when it is above 0.
pub fn available_actions(v: &Vehicle, network: &RoadNetwork) -> [bool; 5] {
    let mut mask = [false; 5];
    mask[MetaAction::Idle as usize] = true;
    let current = v.lane_index;
    for side in network.side_lanes(current) {
        if !network.lane(side).is_reachable_from(v.position) {
            continue;
        }
        if side.id < current.id {
            mask[MetaAction::LaneLeft as usize] = true;
        }
        if side.id > current.id {
            mask[MetaAction::LaneRight as usize] = true;
        }
    }
    if v.speed_index + 1 < v.target_speeds.len() {
        mask[MetaAction::Faster as usize] = true;
    }
    if v.speed_index > 0 {
        mask[MetaAction::Slower as usize] = true;
    }
    mask
}

/// `plan_route_to(destination)`: the route from the current lane to `destination` (first
/// entry = the current lane with its id, then the shortest path's roads, with lane ids
/// chosen by the network when `goal_lane` is given, else None); only the current lane when
/// there is no path. Sets `has_route`.
pub fn plan_route_to(
    v: &mut Vehicle,
    network: &RoadNetwork,
    destination: NodeId,
    goal_lane: Option<u8>,
) {
    v.route = network.plan_route(v.lane_index, destination, goal_lane);
    v.has_route = true;
}

/// `predict_trajectory_constant_speed` (spec §4.8): the pose (position, heading) at each
/// time of `times_s`, moving at constant speed on the centre line along the route (or the
/// current lane when there is none). `out` must be at least as long as `times_s`.
///
/// With `route_prediction_jump` (highway-env, spec §10.4) the start abscissa is measured on
/// the **current** (closest) lane and applied to the route head, even when `follow_road`
/// has already moved the head to the next road; the prediction then jumps ~L ahead for the
/// last 2.5 m of a lane. Corrected (`false`): if the head is the road after the current
/// lane the walk starts on the current lane; if it is another road, the abscissa is
/// measured on the head's lane.
pub fn predict_along_route(
    v: &Vehicle,
    network: &RoadNetwork,
    times_s: &[f64],
    out: &mut [(Vec2, f64)],
    route_prediction_jump: bool,
) {
    assert!(
        out.len() >= times_s.len(),
        "prediction buffer shorter than the times"
    );
    let current = v.lane_index;
    let current_lane = network.lane(current);
    let (s_current, _) = current_lane.local_coordinates(v.position);
    let fallback = [current.to_route_entry()];
    let route: &[RouteEntry] = if v.route.is_empty() {
        &fallback
    } else {
        &v.route
    };
    let head = route[0];
    let on_head_road = head.from == current.from && head.to == current.to;
    let poses = out.iter_mut().zip(times_s);
    if route_prediction_jump || on_head_road {
        for (pose, &t) in poses {
            *pose =
                network.position_heading_along_route(route, s_current + v.speed * t, 0.0, current);
        }
    } else if head.from == current.to {
        // The head is the next road: walk the current lane first, as if it were prepended.
        let length = current_lane.length_m;
        for (pose, &t) in poses {
            let s = s_current + v.speed * t;
            *pose = if s > length {
                network.position_heading_along_route(route, s - length, 0.0, current)
            } else {
                (current_lane.position(s, 0.0), current_lane.heading_at(s))
            };
        }
    } else {
        // Id resolution of `position_heading_along_route` for the head entry.
        let count = network.lanes_count(head.from, head.to);
        let id = head.id.unwrap_or(if usize::from(current.id) < count {
            current.id
        } else {
            0
        });
        let head_lane = network
            .get_lane(LaneIndex {
                from: head.from,
                to: head.to,
                id,
            })
            .or_else(|| {
                network.get_lane(LaneIndex {
                    from: head.from,
                    to: head.to,
                    id: 0,
                })
            })
            .unwrap_or(current_lane);
        let (s_head, _) = head_lane.local_coordinates(v.position);
        for (pose, &t) in poses {
            *pose = network.position_heading_along_route(route, s_head + v.speed * t, 0.0, current);
        }
    }
}

impl Vehicle {
    /// `MDPVehicle(road, position, heading, speed, target_speed=..., target_speeds=...)`:
    /// the controlled ego. The target speed (None **or exactly 0** → the initial speed, as
    /// highway-env's `target_speed or speed`) is quantised: `speed_index` =
    /// [`speed_to_index`] of it and `target_speed` = that discrete speed. An empty
    /// `target_speeds_mps` means highway-env's default [20, 25, 30].
    #[allow(clippy::too_many_arguments)]
    pub fn ego(
        id: u32,
        network: &RoadNetwork,
        position: Vec2,
        heading: f64,
        speed: f64,
        target_speed: Option<f64>,
        target_speeds_mps: &[f64],
        params: VehicleParams,
    ) -> Vehicle {
        let mut v = Vehicle::new(
            id,
            VehicleKind::Mdp,
            network,
            position,
            heading,
            speed,
            params,
            IdmParams::INTERSECTION,
        );
        v.target_speeds = if target_speeds_mps.is_empty() {
            DEFAULT_TARGET_SPEEDS_MPS.to_vec()
        } else {
            target_speeds_mps.to_vec()
        };
        let target = python_or(target_speed, speed);
        v.speed_index = speed_to_index(&v.target_speeds, target);
        v.target_speed = index_to_speed(&v.target_speeds, v.speed_index);
        v.target_speed_before_yield = v.target_speed;
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meta_action_indices_round_trip() {
        for (i, a) in MetaAction::ALL.iter().enumerate() {
            assert_eq!(MetaAction::from_index(i as u8), Some(*a));
            assert_eq!(a.index() as usize, i);
            assert_eq!(MetaAction::from_name(a.name()), Some(*a));
        }
        assert_eq!(MetaAction::from_index(5), None);
        assert_eq!(MetaAction::from_name("NOPE"), None);
    }

    #[test]
    fn speed_quantisation_rounds_half_to_even() {
        let s = [0.0, 4.5, 9.0];
        assert_eq!(speed_to_index(&s, 2.25), 0);
        assert_eq!(speed_to_index(&s, 6.75), 2);
        assert_eq!(speed_to_index(&s, 2.26), 1);
        assert_eq!(speed_to_index(&s, -3.0), 0);
        assert_eq!(speed_to_index(&s, 100.0), 2);
        assert_eq!(speed_to_index(&s, f64::NAN), 0);
        assert_eq!(speed_to_index(&[5.0], 7.0), 0);
        assert_eq!(index_to_speed(&s, 1), 4.5);
    }

    use crate::road::network::RoadNetwork;
    use std::f64::consts::FRAC_PI_4;

    const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

    fn lane(n: &RoadNetwork, from: &str, to: &str, id: u8) -> LaneIndex {
        n.lane_index(from, to, id).unwrap()
    }

    /// An ego at abscissa `s` of lane `l`, heading along it.
    fn ego_on(n: &RoadNetwork, l: LaneIndex, s: f64, speed: f64) -> Vehicle {
        let ln = n.lane(l);
        Vehicle::ego(
            7,
            n,
            ln.position(s, 0.0),
            ln.heading_at(s),
            speed,
            None,
            &SPEEDS,
            VehicleParams::HIGHWAY_ENV,
        )
    }

    #[test]
    fn ego_constructor_quantises_the_target_speed() {
        let n = RoadNetwork::intersection(1);
        let v = ego_on(&n, lane(&n, "o0", "ir0", 0), 60.0, 10.0);
        assert_eq!((v.speed_index, v.target_speed), (2, 9.0));
        assert_eq!(v.lane_index, lane(&n, "o0", "ir0", 0));
        assert_eq!(v.target_lane_index, v.lane_index);
        let p = n.lane(v.lane_index).position(60.0, 0.0);
        let v = Vehicle::ego(
            0,
            &n,
            p,
            -1.0,
            10.0,
            Some(0.0),
            &[],
            VehicleParams::HIGHWAY_ENV,
        );
        assert_eq!(v.target_speeds, DEFAULT_TARGET_SPEEDS_MPS.to_vec());
        assert_eq!((v.speed_index, v.target_speed), (0, 20.0));
    }

    #[test]
    fn available_actions_follow_side_lanes_and_speed_index() {
        let n = RoadNetwork::intersection(2);
        let mut v = ego_on(&n, lane(&n, "o0", "ir0", 0), 50.0, 9.0);
        // [LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER]
        assert_eq!(available_actions(&v, &n), [false, true, true, false, true]);
        v = ego_on(&n, lane(&n, "o0", "ir0", 1), 50.0, 0.0);
        v.speed_index = 0;
        assert_eq!(available_actions(&v, &n), [true, true, false, true, false]);
        let stock = RoadNetwork::intersection(1);
        let v = ego_on(&stock, lane(&stock, "o0", "ir0", 0), 50.0, 4.5);
        assert_eq!(
            available_actions(&v, &stock),
            [false, true, false, true, true]
        );
    }

    #[test]
    fn lane_change_and_actuator_limits() {
        let n = RoadNetwork::intersection(2);
        let mut v = ego_on(&n, lane(&n, "o0", "ir0", 0), 50.0, 10.0);
        v.params.max_steering_rad = FRAC_PI_4;
        v.params.max_accel_mps2 = 8.0;
        mdp_act(&mut v, &n, Some(MetaAction::LaneRight));
        assert_eq!(v.target_lane_index, lane(&n, "o0", "ir0", 1));
        // 4 m to the left of the new target: full lock, limited to 45°.
        assert_eq!(v.action.steering_rad, FRAC_PI_4);
        mdp_act(&mut v, &n, Some(MetaAction::Slower));
        // speed_to_index(10) = 2 → 1: target 4.5, P-control (4.5 − 10)/0.6 = −9.17 → −8.
        assert_eq!((v.speed_index, v.target_speed), (1, 4.5));
        assert_eq!(v.action.acceleration_mps2, -8.0);
        // LANE_RIGHT on the kerb lane is clipped to the same lane.
        mdp_act(&mut v, &n, Some(MetaAction::LaneRight));
        assert_eq!(v.target_lane_index, lane(&n, "o0", "ir0", 1));
        // A plain ControlledVehicle changes its target by ±5.
        controlled_act(&mut v, &n, Some(MetaAction::Faster));
        assert_eq!(v.target_speed, 9.5);
    }

    #[test]
    fn follow_road_switches_at_the_lane_end_and_pops_the_route() {
        let n = RoadNetwork::intersection(1);
        let mut v = ego_on(&n, lane(&n, "o0", "ir0", 0), 97.0, 9.0);
        plan_route_to(&mut v, &n, n.node_id("o1").unwrap(), None);
        assert!(v.has_route);
        let il1 = RouteEntry {
            from: n.node_id("ir0").unwrap(),
            to: n.node_id("il1").unwrap(),
            id: None,
        };
        assert_eq!(v.route.len(), 3);
        assert_eq!(v.route[1], il1);
        follow_road(&mut v, &n);
        assert_eq!(
            v.target_lane_index,
            lane(&n, "o0", "ir0", 0),
            "s = 97 is not past L − 2.5"
        );
        v.position = n.lane(v.lane_index).position(97.6, 0.0);
        follow_road(&mut v, &n);
        assert_eq!(v.target_lane_index, lane(&n, "ir0", "il1", 0));
        assert_eq!(v.route[0], il1);
    }

    #[test]
    fn route_prediction_with_and_without_the_jump() {
        let n = RoadNetwork::intersection(1);
        let mut v = ego_on(&n, lane(&n, "o0", "ir0", 0), 98.5, 10.0);
        plan_route_to(&mut v, &n, n.node_id("o1").unwrap(), None);
        let times = [0.25, 0.5];
        let mut out = [(Vec2::ZERO, 0.0); 2];
        // Mid-approach both agree: 2.5 m and 5 m further (the second on the turn).
        let far = {
            let mut w = v.clone();
            w.position = n.lane(w.lane_index).position(40.0, 0.0);
            w
        };
        let mut out2 = out;
        predict_along_route(&far, &n, &times, &mut out, true);
        predict_along_route(&far, &n, &times, &mut out2, false);
        assert_eq!(out, out2);
        assert!((out[0].0 - n.lane(v.lane_index).position(42.5, 0.0)).norm() < 1e-9);

        // Past after_end the route head is already the turn: highway-env measures s ≈ 98.5
        // on the approach and walks the turn with it, landing ~80 m down the exit.
        follow_road(&mut v, &n);
        assert_eq!(v.route[0].to, n.node_id("il1").unwrap());
        predict_along_route(&v, &n, &times, &mut out, true);
        assert!((out[0].0 - v.position).norm() > 50.0);
        predict_along_route(&v, &n, &times, &mut out, false);
        let turn = n.lane(lane(&n, "ir0", "il1", 0));
        assert!(
            (out[0].0 - turn.position(1.0, 0.0)).norm() < 1e-9,
            "{:?}",
            out[0]
        );
        assert!((out[1].0 - turn.position(3.5, 0.0)).norm() < 1e-9);
        assert!((out[1].1 - turn.heading_at(3.5)).abs() < 1e-12);
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn speed_index_is_the_nearest_speed(speed in -10.0..40.0f64, first in 0.0..20.0f64, gap in 0.5..10.0f64) {
                let speeds = [first, first + gap, first + 2.0 * gap, first + 3.0 * gap];
                let k = speed_to_index(&speeds, speed);
                prop_assert!(k < speeds.len());
                let best = speeds.iter().map(|s| (s - speed).abs()).fold(f64::INFINITY, f64::min);
                // Nearest up to rounding at exact midpoints.
                prop_assert!((speeds[k] - speed).abs() <= best + 1e-9 * gap);
            }

            #[test]
            fn commands_are_finite_and_within_limits(
                x in -120.0..120.0f64, y in -120.0..120.0f64, heading in -10.0..10.0f64,
                speed in -20.0..45.0f64, lanes in 1usize..3, target in 0usize..32, max_accel in 1.0..20.0f64
            ) {
                let n = RoadNetwork::intersection(lanes);
                let mut v = Vehicle::ego(0, &n, Vec2::new(x, y), heading, speed, None, &SPEEDS,
                    VehicleParams { max_steering_rad: FRAC_PI_4, max_accel_mps2: max_accel, ..VehicleParams::HIGHWAY_ENV });
                let (index, _) = n.lanes().nth(target % n.lane_count_total()).unwrap();
                v.target_lane_index = index;
                for a in MetaAction::ALL {
                    mdp_act(&mut v, &n, Some(a));
                    prop_assert!(v.action.steering_rad.abs() <= FRAC_PI_4);
                    prop_assert!(v.action.acceleration_mps2.abs() <= max_accel);
                    prop_assert!(v.action.steering_rad.is_finite() && v.action.acceleration_mps2.is_finite());
                }
            }
        }
    }
}
