//! Simulator invariants over random scenarios, seeds and action sequences, checked after the
//! reset and after every step of whole episodes of `TaskEnv`:
//!
//! * no NaN or infinite number in any vehicle's state, command, or the observation;
//! * every speed within the ±40 m/s guard of `clip_actions` (`VehicleParams::max_speed_mps`);
//! * the ego's speed within [min, max] of its target speeds and start speeds (see
//!   [`ego_speed_bounds`] for why there is no overshoot);
//! * every vehicle on its lane, which is the closest lane, with margin
//!   [`ON_LANE_MARGIN_M`], unless it has crashed, (the ego) ended the episode off the
//!   road, or (an IDM vehicle) has reversed: highway-env's IDM brakes below zero speed
//!   when it yields close behind a stopped vehicle (the IDM acceleration is negative at
//!   v = 0 and nothing stops the integration there), and its lane-following steering,
//!   made for forward motion, then swerves it sideways (up to 3 m seen). About one
//!   episode in five has a vehicle reverse; cppo-sim reproduces this faithfully (it is
//!   not one of the quirk switches), so the test excuses such vehicles rather than hide
//!   a simulator change in a test;
//! * the ego is never removed, removed vehicles never come back, and only vehicles that
//!   were on an exit road (or entering one) are removed;
//! * an episode is a pure function of (config, seed, actions): a fresh environment and one
//!   reused after another episode give bit-identical states.
//!
//! Cases: 64 scenarios by default (whole episodes, a few seconds); `PROPTEST_CASES=N` runs
//! more.

#[path = "../../cppo-sim/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use cppo_env::config::{CountRange, LaneChoice, TaskConfig};
use cppo_env::env::{TaskEnv, EGO_ID};
use cppo_env::outcome::Outcome;
use cppo_sim::vehicle::kinematics::on_road;
use cppo_sim::vehicle::Vehicle;
use fuzz_support::{cases, config};
use proptest::prelude::*;
use std::collections::HashSet;

/// Extra lateral distance (m) beyond half the lane width allowed by the on-lane test.
///
/// Between two parallel lanes the closest one is within half a lane width, so a vehicle
/// changing lanes needs no margin; what does is the lateral controller's lag in the turns
/// (it steers towards the lane with τ_lateral = 0.6 s under a steering bound). The largest
/// excess over 20 000 random episodes (`PROPTEST_CASES=5000`, four episodes per case) was
/// 0.14 m; 0.5 m leaves room without making the test toothless (a vehicle drifting onto
/// the next lane is 2+ m off, one on the opposite carriageway 4+ m).
const ON_LANE_MARGIN_M: f64 = 0.5;
/// The `clip_actions` speed guard of every vehicle (m/s).
const SPEED_GUARD_MPS: f64 = 40.0;
/// Rounding slack of the speed bounds (m/s).
const SPEED_EPS_MPS: f64 = 1e-9;

/// A random but valid task: lanes, traffic, speeds, frequencies.
fn task() -> impl Strategy<Value = TaskConfig> {
    (
        1usize..=3,
        0u32..=10,
        any::<bool>(),
        prop::sample::select(vec![(15u32, 5u32), (15, 1), (15, 15), (10, 2), (30, 5)]),
        prop::sample::select(vec![
            vec![0.0, 4.5, 9.0],
            vec![0.0, 5.0, 10.0, 15.0, 20.0],
            vec![2.0, 30.0],
        ]),
        (0.0f64..15.0, 0.0f64..5.0),
        (0.5f64..12.0, 0.0f64..6.0),
        (10.0f64..30.0, any::<bool>()),
    )
        .prop_map(
            |(lanes, n_sv, behind, (sim_hz, pol_hz), speeds, ego_v, traffic_v, (dur, fixed))| {
                let mut c = TaskConfig::default();
                c.scenario.lanes_per_direction = lanes;
                c.traffic.vehicles = if fixed {
                    CountRange::Fixed(n_sv)
                } else {
                    CountRange::Range { min: 0, max: n_sv }
                };
                c.traffic.spawn_behind_ego = behind;
                c.simulation.simulation_frequency_hz = sim_hz;
                c.simulation.policy_frequency_hz = pol_hz;
                c.simulation.duration_s = dur;
                c.ego.target_speeds_mps = speeds;
                c.ego.start_speed_range_mps = [ego_v.0, ego_v.0 + ego_v.1];
                c.traffic.speed_range_mps = [traffic_v.0, traffic_v.0 + traffic_v.1];
                c.ego.start_lane = LaneChoice::RANDOM;
                c.validate().expect("generated configs are valid");
                c
            },
        )
}

/// Bounds of the ego's speed. The speed controller is a first-order lag,
/// v ← v + (v_target − v)·dt/τ_acc with dt/τ_acc = (1/f_sim)/0.6 < 1 for f_sim ≥ 10 Hz,
/// further slowed by the acceleration bound, so the speed moves monotonically towards
/// the target and never overshoots it; a crashed vehicle brakes geometrically towards 0.
/// The speed therefore stays between the smallest and largest of the start speed and the
/// target speeds.
fn ego_speed_bounds(c: &TaskConfig) -> (f64, f64) {
    let t = &c.ego.target_speeds_mps;
    let lo = t[0].min(c.ego.start_speed_range_mps[0]).min(0.0);
    let hi = t[t.len() - 1].max(c.ego.start_speed_range_mps[1]);
    (lo - SPEED_EPS_MPS, hi + SPEED_EPS_MPS)
}

fn finite_state(v: &Vehicle) -> bool {
    v.position.is_finite()
        && v.heading.is_finite()
        && v.speed.is_finite()
        && v.target_speed.is_finite()
        && v.action.steering_rad.is_finite()
        && v.action.acceleration_mps2.is_finite()
}

/// Checks the state invariants; `offroad_end` excuses the ego's lane test on the step that
/// ends the episode with the ego off the road.
fn check_state(
    env: &TaskEnv,
    obs: &[f32],
    offroad_end: bool,
    reversed: &mut HashSet<u32>,
) -> Result<(), String> {
    if let Some(k) = obs.iter().position(|x| !x.is_finite()) {
        return Err(format!("observation[{k}] = {}", obs[k]));
    }
    let (lo, hi) = ego_speed_bounds(env.config());
    let world = env.world();
    let net = &world.network;
    let egos = world.vehicles.iter().filter(|v| v.id == EGO_ID).count();
    if egos != 1 {
        return Err(format!("{egos} egos in the world"));
    }
    for v in &world.vehicles {
        if !finite_state(v) {
            return Err(format!("vehicle {} has a non-finite state: {v:?}", v.id));
        }
        if v.speed.abs() > SPEED_GUARD_MPS + SPEED_EPS_MPS {
            return Err(format!("vehicle {} at {} m/s", v.id, v.speed));
        }
        if v.id == EGO_ID && !(lo..=hi).contains(&v.speed) {
            return Err(format!("ego at {} m/s outside [{lo}, {hi}]", v.speed));
        }
        if v.speed < 0.0 {
            reversed.insert(v.id);
        }
        if v.crashed || (v.id == EGO_ID && offroad_end) || reversed.contains(&v.id) {
            continue;
        }
        let closest = net.closest_lane_index(v.position, Some(v.heading));
        if closest != v.lane_index {
            return Err(format!(
                "vehicle {} is on {} but closest to {}",
                v.id,
                net.describe_lane_index(v.lane_index),
                net.describe_lane_index(closest)
            ));
        }
        let lane = net.lane(v.lane_index);
        if !lane.on_lane(v.position, ON_LANE_MARGIN_M) {
            let (s, r) = lane.local_coordinates(v.position);
            return Err(format!(
                "vehicle {} off its lane {}: s = {s} of {}, r = {r} (half width {})",
                v.id,
                net.describe_lane_index(v.lane_index),
                lane.length_m,
                lane.width_m / 2.0
            ));
        }
    }
    Ok(())
}

/// Plays one episode, checking every state; returns its trace (every state, bit for bit).
fn play(env: &mut TaskEnv, seed: u64, actions: &[u8]) -> Result<Vec<String>, String> {
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs).map_err(|e| e.to_string())?;
    let mut reversed = HashSet::new();
    check_state(env, &obs, false, &mut reversed)?;
    let mut trace = vec![format!("{:?}{obs:?}", env.world().vehicles)];
    let mut gone: HashSet<u32> = HashSet::new();
    let mut k = 0;
    loop {
        let before: Vec<(u32, bool)> = env
            .world()
            .vehicles
            .iter()
            .map(|v| {
                // A vehicle may leave the world on an exit or as a towed wreck.
                (
                    v.id,
                    env.world().network.is_exit_lane(v.lane_index)
                        || is_entering_exit(env, v)
                        || v.crashed,
                )
            })
            .collect();
        let action = u32::from(actions[k % actions.len()] % 5);
        k += 1;
        let info = env.step(action, &mut obs).map_err(|e| e.to_string())?;
        // The step that ends an episode may leave the ego off the road even when an
        // earlier test wins (success is checked before off-road, and at 1 Hz the ego can
        // cross the goal line and the end of the map in one decision).
        let offroad_end = info.outcome == Some(Outcome::Offroad)
            || (info.outcome.is_some() && !on_road(env.ego(), &env.world().network));
        check_state(env, &obs, offroad_end, &mut reversed).map_err(|e| format!("step {k}: {e}"))?;
        if !info.reward.is_finite() {
            return Err(format!("step {k}: reward {}", info.reward));
        }
        let now: HashSet<u32> = env.world().vehicles.iter().map(|v| v.id).collect();
        for &(id, near_exit) in &before {
            if !now.contains(&id) {
                if id == EGO_ID {
                    return Err(format!("step {k}: the ego was removed"));
                }
                if !near_exit {
                    return Err(format!(
                        "step {k}: vehicle {id} removed away from an exit and not wrecked"
                    ));
                }
                gone.insert(id);
            }
        }
        if let Some(id) = now.iter().find(|id| gone.contains(id)) {
            return Err(format!("step {k}: removed vehicle {id} came back"));
        }
        trace.push(format!("{:?}{obs:?}{info:?}", env.world().vehicles));
        if info.outcome.is_some() {
            return Ok(trace);
        }
    }
}

/// Whether `v` is on a lane that leads into an exit road (it may reach the end of the exit
/// within one decision at 1 Hz).
fn is_entering_exit(env: &TaskEnv, v: &Vehicle) -> bool {
    let net = &env.world().network;
    net.lanes()
        .any(|(i, _)| i.from == v.lane_index.to && net.is_exit_lane(i))
}

proptest! {
    #![proptest_config(config(cases(64)))]

    #[test]
    fn invariants_hold_over_random_episodes(
        cfg in task(),
        seed in any::<u64>(),
        actions in proptest::collection::vec(any::<u8>(), 1..64),
        other_seed in any::<u64>(),
    ) {
        let mut env = TaskEnv::new(cfg.clone()).unwrap();
        let first = play(&mut env, seed, &actions).map_err(TestCaseError::fail)?;
        // The same env after another episode, and a fresh one: identical, bit for bit.
        play(&mut env, other_seed, &actions).map_err(TestCaseError::fail)?;
        let again = play(&mut env, seed, &actions).map_err(TestCaseError::fail)?;
        let fresh = play(&mut TaskEnv::new(cfg).unwrap(), seed, &actions)
            .map_err(TestCaseError::fail)?;
        prop_assert!(first == again, "a reused env diverged");
        prop_assert!(first == fresh, "a fresh env diverged");
    }
}
