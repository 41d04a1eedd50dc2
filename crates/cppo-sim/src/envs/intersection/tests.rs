use super::*;
use crate::action::ActionKind;
use crate::math::Vec2;
use crate::observation::Feature;
use crate::quirks::Quirks;
use crate::vehicle::controller::plan_route_to;
use crate::vehicle::IdmParams;

fn dist(a: Vec2, b: Vec2) -> f64 {
    (a - b).norm()
}

fn env(cfg: IntersectionConfig) -> (IntersectionEnv, Vec<f32>) {
    let env = IntersectionEnv::new(cfg).unwrap();
    let obs = vec![0.0; env.obs_dim()];
    (env, obs)
}

/// A draw source that replays fixed values (then repeats the last ones).
#[derive(Debug, Default)]
struct Script {
    uniforms: Vec<f64>,
    normals: Vec<f64>,
    arms: Vec<[u8; 2]>,
    ranged: Vec<f64>,
    integers: Vec<u32>,
}

fn next<T: Copy>(v: &mut Vec<T>, fallback: T) -> T {
    if v.is_empty() {
        fallback
    } else {
        v.remove(0)
    }
}

impl IntersectionDraws for Script {
    fn uniform(&mut self) -> f64 {
        next(&mut self.uniforms, 2.0)
    }
    fn uniform_in(&mut self, low: f64, _high: f64) -> f64 {
        next(&mut self.ranged, low)
    }
    fn standard_normal(&mut self) -> f64 {
        next(&mut self.normals, 0.0)
    }
    fn two_distinct_arms(&mut self) -> [u8; 2] {
        next(&mut self.arms, [1, 3])
    }
    fn integer_in(&mut self, low: u32, _high: u32) -> u32 {
        next(&mut self.integers, low)
    }
}

#[test]
fn reward_formula_with_arrival_override_and_on_road_factor() {
    let net = RoadNetwork::intersection(1);
    let p = IntersectionConfig::default().reward_params();
    let q = Quirks::highway_env_1_12();
    let place = |from: &str, to: &str, s: f64, speed: f64| {
        let lane = net.lane(net.lane_index(from, to, 0).unwrap());
        Vehicle::ego(
            0,
            &net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            speed,
            None,
            &DEFAULT_TARGET_SPEEDS_MPS,
            VehicleParams::HIGHWAY_ENV,
        )
    };
    // Approach, 8 m/s: high speed 0.5.
    let v = place("o0", "ir0", 50.0, 8.0);
    let r = highway_env_intersection_reward(&p, &v, &net, &q);
    assert_eq!(r.components.high_speed_reward, 0.5);
    assert_eq!(r.reward, 0.5);
    assert!(!r.terminated && r.on_road && !r.arrived);
    // Crashed at 10 m/s: −5 + 1.
    let mut v = place("o0", "ir0", 50.0, 10.0);
    v.crashed = true;
    let r = highway_env_intersection_reward(&p, &v, &net, &q);
    assert_eq!(r.reward, -4.0);
    assert!(r.terminated && r.agent_terminated);
    // Arrived (s ≥ 25 on an exit) after a crash: the arrival reward overrides.
    let mut v = place("il1", "o1", 30.0, 2.0);
    v.crashed = true;
    let r = highway_env_intersection_reward(&p, &v, &net, &q);
    assert!(r.arrived);
    assert_eq!(r.reward, 1.0);
    let v = place("il1", "o1", 20.0, 9.0);
    assert!(!highway_env_intersection_reward(&p, &v, &net, &q).arrived);
    // Off the road: the reward is multiplied by 0; terminal only with offroad_terminal.
    let mut v = place("o0", "ir0", 50.0, 9.0);
    v.position.x += 3.0;
    let r = highway_env_intersection_reward(&p, &v, &net, &q);
    assert!(!r.on_road);
    assert_eq!(r.reward, 0.0);
    assert!(!r.terminated);
    let off = IntersectionRewardParams {
        offroad_terminal: true,
        ..p
    };
    assert!(highway_env_intersection_reward(&off, &v, &net, &q).terminated);
    // Normalised: (R + 5) / 6.
    let norm = IntersectionRewardParams {
        normalize_reward: true,
        ..p
    };
    let v = place("o0", "ir0", 50.0, 8.0);
    let r = highway_env_intersection_reward(&norm, &v, &net, &q);
    assert!((r.reward - 5.5 / 6.0).abs() < 1e-15);
}

#[test]
fn same_seed_same_episode_other_seed_other_episode() {
    let (mut e, mut obs) = env(IntersectionConfig::default());
    let run = |e: &mut IntersectionEnv, obs: &mut Vec<f32>, seed| {
        e.reset(seed, obs).unwrap();
        let mut trace = vec![obs.clone()];
        let mut infos = Vec::new();
        let mut t = 0u32;
        while e.is_running() {
            infos.push(e.step(t % 3, obs).unwrap());
            trace.push(obs.clone());
            t += 1;
        }
        (trace, infos, e.world().vehicles.clone())
    };
    let a = run(&mut e, &mut obs, 5);
    let b = run(&mut e, &mut obs, 5);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    let c = run(&mut e, &mut obs, 6);
    assert_ne!(a.0, c.0);
}

#[test]
fn errors_before_reset_bad_action_bad_buffer() {
    let (mut e, mut obs) = env(IntersectionConfig::default());
    assert_eq!(e.step(1, &mut obs), Err(IntersectionEnvError::NotRunning));
    let mut short = vec![0.0; 3];
    assert_eq!(
        e.reset(1, &mut short),
        Err(IntersectionEnvError::BadBuffer {
            got: 3,
            expected: 105
        })
    );
    e.reset(1, &mut obs).unwrap();
    let err = e.step(3, &mut obs).unwrap_err();
    assert_eq!(err, IntersectionEnvError::BadAction(3, 3));
    assert_eq!(err.to_string(), "action 3 is out of range: expected 0..3");
    assert_eq!(
        e.step(u32::MAX, &mut obs),
        Err(IntersectionEnvError::BadAction(u32::MAX, 3))
    );
    assert!(matches!(
        e.step(1, &mut short),
        Err(IntersectionEnvError::BadBuffer { got: 3, .. })
    ));
    // Refused calls leave the episode untouched.
    assert_eq!(e.time_s(), 0.0);
    assert!(e.step(1, &mut obs).is_ok());
}

/// Regression: the initial spawns once used `config.spawn_probability`; highway-env's
/// `_make_vehicles` calls `_spawn_vehicle` with its default 0.6 (seen as different resets
/// from highway-env's with `spawn_probability = 0.9`).
#[test]
fn initial_spawns_ignore_spawn_probability() {
    let counts = |p: f64| -> Vec<usize> {
        let (mut e, mut obs) = env(IntersectionConfig {
            spawn_probability: p,
            ..Default::default()
        });
        (0..20)
            .map(|seed| {
                e.reset(seed, &mut obs).unwrap();
                e.world().vehicles.len()
            })
            .collect()
    };
    let default = counts(0.6);
    assert_eq!(counts(0.0), default);
    assert_eq!(counts(1.0), default);
    assert!(default.iter().all(|&n| n > 1), "{default:?}");
}

#[test]
fn truncated_after_13_steps_then_not_running() {
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        spawn_probability: 0.0,
        destination: Some("o2".into()),
        ..Default::default()
    });
    // SLOWER to a stop on an empty road: never arrives, never crashes.
    e.reset(3, &mut obs).unwrap();
    for k in 1..=13 {
        let info = e.step(0, &mut obs).unwrap();
        assert_eq!(info.time_s, k as f64);
        assert!(!info.terminated);
        assert_eq!(info.truncated, k == 13, "step {k}");
    }
    assert!(!e.is_running());
    assert_eq!(e.step(1, &mut obs), Err(IntersectionEnvError::NotRunning));
}

#[test]
fn ego_start_follows_make_vehicles() {
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        ..Default::default()
    });
    let net = RoadNetwork::intersection(1);
    let lane = net.lane(net.lane_index("o0", "ir0", 0).unwrap());
    for z in [-1.5, 0.0, 0.7] {
        // No initial spawns; the challenger is rejected by its uniform (2 > 1).
        let mut script = Script {
            normals: vec![z],
            ..Default::default()
        };
        e.reset_with_draws(&mut script, &mut obs).unwrap();
        let ego = e.ego().unwrap();
        assert_eq!(e.world().vehicles.len(), 1);
        let (s, r) = lane.local_coordinates(ego.position);
        assert!((s - (65.0 + 5.0 * z)).abs() < 1e-12 && r.abs() < 1e-12);
        assert_eq!(ego.heading, lane.heading_at(60.0));
        assert_eq!(ego.speed, 10.0);
        assert_eq!(ego.speed_index, 2);
        assert_eq!(ego.target_speed, 9.0);
        assert_eq!(ego.kind, VehicleKind::Mdp);
        let names: Vec<&str> = ego.route.iter().map(|r| net.node_name(r.to)).collect();
        assert_eq!(names, ["ir0", "il1", "o1"]);
        assert_eq!(e.world().clock.road_steps, 45);
        assert_eq!(e.world().clock.env_steps, 0);
        assert_eq!(e.time_s(), 0.0);
        assert_eq!(obs[0], 1.0);
    }
    // Without a destination the ego's exit is "o" + integers(1, 4), drawn before the
    // position.
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        destination: None,
        ..Default::default()
    });
    for k in 1..=3u32 {
        let mut script = Script {
            integers: vec![k],
            normals: vec![0.0],
            ..Default::default()
        };
        e.reset_with_draws(&mut script, &mut obs).unwrap();
        let last = e.ego().unwrap().route.last().unwrap().to;
        assert_eq!(e.world().network.node_name(last), format!("o{k}"));
    }
    let mut seen = [false; 4];
    for seed in 0..40 {
        e.reset(seed, &mut obs).unwrap();
        let last = e.ego().unwrap().route.last().unwrap().to;
        let name = e.world().network.node_name(last);
        seen[usize::from(name.as_bytes()[1] - b'0')] = true;
    }
    assert_eq!(seen, [false, true, true, true]);
}

#[test]
fn spawn_places_on_the_approach_and_rejects_within_15_m() {
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        ..Default::default()
    });
    e.reset_with_draws(&mut Script::default(), &mut obs)
        .unwrap();
    let net = e.world().network.clone();
    let mut traffic = Traffic {
        next_id: 10,
        ..Default::default()
    };
    let args = SpawnArgs {
        longitudinal_m: 0.0,
        position_deviation_m: 1.0,
        speed_deviation_mps: 1.0,
        probability: 0.6,
        go_straight: false,
    };
    let mut world = e.world.clone();
    // u = 0.7 > 0.6: nothing drawn after the uniform.
    let mut script = Script {
        uniforms: vec![0.7],
        ..Default::default()
    };
    assert_eq!(
        spawn_vehicle(&mut world, &mut traffic, &mut script, args),
        None
    );
    assert_eq!(world.vehicles.len(), 1);
    // u = 0.6 passes (u > p is the rejection); arms (2, 0), s = 5 + 0.5, v = 8 − 0.25.
    let mut script = Script {
        uniforms: vec![0.6],
        arms: vec![[2, 0]],
        normals: vec![0.5, -0.25],
        ranged: vec![3.9],
        ..Default::default()
    };
    assert_eq!(
        spawn_vehicle(&mut world, &mut traffic, &mut script, args),
        Some(10)
    );
    let v = world.vehicles.last().unwrap();
    let lane_index = net.lane_index("o2", "ir2", 0).unwrap();
    assert_eq!(v.lane_index, lane_index);
    let (s, _) = net.lane(lane_index).local_coordinates(v.position);
    assert!((s - 5.5).abs() < 1e-12);
    assert_eq!(v.speed, 7.75);
    assert_eq!(v.target_speed, 7.75);
    assert_eq!(v.idm.delta, 3.9);
    assert_eq!(v.idm.distance_wanted_m, 7.0);
    assert_eq!(v.kind, VehicleKind::Idm);
    assert_eq!(net.node_name(v.route.last().unwrap().to), "o0");
    assert!(script.ranged.is_empty() && script.normals.is_empty());
    // Same arm, 10 m further: within 15 m of the last one → discarded before δ.
    let mut script = Script {
        uniforms: vec![0.0],
        arms: vec![[2, 1]],
        normals: vec![10.0, 0.0],
        ranged: vec![4.4],
        ..Default::default()
    };
    assert_eq!(
        spawn_vehicle(&mut world, &mut traffic, &mut script, args),
        None
    );
    assert_eq!(
        script.ranged,
        vec![4.4],
        "δ is not drawn for a rejected spawn"
    );
    // 16 m further: accepted, id 11. Straight on overrides the second arm.
    let mut script = Script {
        uniforms: vec![0.0],
        arms: vec![[2, 1]],
        normals: vec![16.0, 0.0],
        ..Default::default()
    };
    let straight = SpawnArgs {
        go_straight: true,
        ..args
    };
    assert_eq!(
        spawn_vehicle(&mut world, &mut traffic, &mut script, straight),
        Some(11)
    );
    let v = world.vehicles.last().unwrap();
    assert_eq!(net.node_name(v.route.last().unwrap().to), "o0");
    assert!(dist(v.position, world.vehicles[1].position) >= 15.0);
}

/// Regression: the port once skipped the vehicle after a removed one (Python's
/// remove-while-iterating), but highway-env 1.12.1 iterates over a copy; seeds 28, 33,
/// 39, 45 and 49 of intersection-v0 kept a vehicle 5 m ahead of the ego.
#[test]
fn clean_up_near_the_ego_removes_every_close_vehicle() {
    let net = RoadNetwork::intersection(1);
    let lane = net.lane(net.lane_index("o0", "ir0", 0).unwrap());
    let at = |id, s: f64| {
        Vehicle::idm(
            id,
            &net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            8.0,
            None,
            IdmParams::INTERSECTION,
        )
    };
    let mut ego = at(9, 60.0);
    ego.kind = VehicleKind::Mdp;
    // 1 and 2 are both close and adjacent in the list: both go. 4 is close too, after a
    // far one: removed.
    let mut vehicles = vec![
        at(0, 0.0),
        at(1, 50.0),
        at(2, 70.0),
        at(3, 10.0),
        at(4, 45.0),
        ego,
    ];
    let mut removed = Vec::new();
    remove_near_ego(&mut vehicles, 9, &mut removed);
    let ids: Vec<u32> = vehicles.iter().map(|v| v.id).collect();
    assert_eq!(ids, vec![0, 3, 9]);
    let gone: Vec<u32> = removed.iter().map(|v| v.id).collect();
    assert_eq!(gone, vec![1, 2, 4]);
}

#[test]
fn end_of_step_spawn_and_clear_vehicles() {
    // p = 1: every step appends a vehicle unless the 15 m test rejects it.
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        spawn_probability: 1.0,
        ..Default::default()
    });
    let mut spawned = 0;
    for seed in 0..6 {
        e.reset(seed, &mut obs).unwrap();
        while e.is_running() {
            let before: Vec<u32> = e.world().vehicles.iter().map(|v| v.id).collect();
            let next_id = e.traffic.next_id;
            e.step(1, &mut obs).unwrap();
            let after = &e.world().vehicles;
            let new: Vec<&Vehicle> = after.iter().filter(|v| v.id >= next_id).collect();
            assert!(new.len() <= 1);
            for v in &new {
                spawned += 1;
                assert!(!before.contains(&v.id));
                assert_eq!(v.id, after.last().unwrap().id, "appended last");
                let li = v.lane_index;
                let name = |n| e.world().network.node_name(n).to_string();
                assert!(name(li.from).starts_with('o') && name(li.to).starts_with("ir"));
                let (s, _) = e.world().network.lane(li).local_coordinates(v.position);
                assert!((s - 5.0).abs() < 6.0, "s = {s}");
                assert!((v.speed - 8.0).abs() < 6.0);
                assert!((3.5..4.5).contains(&v.idm.delta));
                for w in after.iter().filter(|w| w.id != v.id) {
                    assert!(dist(w.position, v.position) >= 15.0);
                }
            }
        }
    }
    assert!(spawned >= 20, "{spawned} spawns in 6 episodes at p = 1");

    // _clear_vehicles: a non-ego vehicle at s ≥ 80 on an exit lane goes, one at 79
    // stays; a vehicle without a route goes; the ego stays.
    let (mut e, mut obs) = env(IntersectionConfig {
        initial_vehicle_count: 0,
        spawn_probability: 0.0,
        ..Default::default()
    });
    e.reset(0, &mut obs).unwrap();
    let net = e.world.network.clone();
    let exit = net.lane_index("il2", "o2", 0).unwrap();
    let lane = net.lane(exit);
    let mk = |id, s: f64| {
        let mut v = Vehicle::idm(
            id,
            &net,
            lane.position(s, 0.0),
            lane.heading_at(s),
            0.0,
            None,
            IdmParams::INTERSECTION,
        );
        plan_route_to(&mut v, &net, net.node_id("o2").unwrap(), None);
        v
    };
    let mut routeless = mk(52, 30.0);
    routeless.has_route = false;
    routeless.route.clear();
    e.world.vehicles.insert(0, mk(50, 81.0));
    e.world.vehicles.insert(1, mk(51, 75.0));
    e.world.vehicles.insert(2, routeless);
    e.step(1, &mut obs).unwrap();
    assert_eq!(e.removed_last_step(), &[50, 52]);
    assert!(e.world().vehicle(51).is_some() && e.ego().is_some());
    // Removed at the end of the step: the returned observation still shows them.
    let rows = obs.chunks(7).filter(|r| r[0] == 1.0).count();
    assert!(rows >= 2);
}

#[test]
fn initial_spawns_use_linspace_and_the_challenger_goes_straight() {
    let (mut e, mut obs) = env(IntersectionConfig::default());
    // Nine initial attempts all on arm 1 → 3 at s = 5 + 80·t/9 (every second one is
    // within 15 m of the previous), then the challenger (arms (2, x) → straight to o0).
    let mut script = Script {
        uniforms: vec![0.0; 10],
        arms: (0..9).map(|_| [1, 2]).chain([[2, 3]]).collect(),
        normals: vec![0.0; 20],
        ranged: vec![4.0; 10],
        ..Default::default()
    };
    e.reset_with_draws(&mut script, &mut obs).unwrap();
    let w = e.world();
    let ids: Vec<u32> = w.vehicles.iter().map(|v| v.id).collect();
    // t = 0, 2, 4, 6, 8 are kept (8.9 m apart is too close, 17.8 m is not); the ego is
    // at s ≈ 65 on arm 0, far from all; the challenger is id 5.
    assert_eq!(ids, vec![0, 1, 2, 3, 4, 5, 6]);
    let challenger = w.vehicle(5).unwrap();
    assert_eq!(
        w.network.node_name(challenger.route.last().unwrap().to),
        "o0"
    );
    assert_eq!(w.network.node_name(challenger.lane_index.from), "o2");
    assert_eq!(challenger.speed, 8.0);
    assert_eq!(e.ego().unwrap().id, 6);
    assert_eq!(w.vehicles.last().unwrap().id, 6, "the ego is appended last");
}

fn continuous_config(kind: ActionKind) -> IntersectionConfig {
    IntersectionConfig {
        initial_vehicle_count: 0,
        spawn_probability: 0.0,
        action: IntersectionActionConfig {
            kind,
            lateral: true,
            ..Default::default()
        },
        ..Default::default()
    }
}

#[test]
fn continuous_action_drives_a_plain_vehicle_without_a_route() {
    let (mut e, mut obs) = env(continuous_config(ActionKind::ContinuousAction));
    assert_eq!(e.num_actions(), 0);
    assert_eq!(e.continuous_action_size(), Some(2));
    assert!(e.action_names().is_empty());
    e.reset(3, &mut obs).unwrap();
    let ego = e.ego().unwrap();
    assert_eq!(ego.kind, VehicleKind::Commanded);
    assert!(ego.route.is_empty() && !ego.has_route);
    assert_eq!(ego.speed, 10.0);
    assert_eq!(
        e.step(0, &mut obs),
        Err(IntersectionEnvError::WrongActionType(
            "ContinuousAction",
            "call step_continuous"
        ))
    );
    assert!(matches!(
        e.step_continuous(&[1.0], false, &mut obs),
        Err(IntersectionEnvError::BadContinuousAction { expected: 2, .. })
    ));
    assert!(e
        .step_continuous(&[f64::NAN, 0.0], false, &mut obs)
        .is_err());
    // Full throttle, no steering: +5 m/s² for 1 s, straight on.
    let heading = e.ego().unwrap().heading;
    let info = e.step_continuous(&[1.0, 0.0], false, &mut obs).unwrap();
    let ego = e.ego().unwrap();
    assert!((ego.speed - 15.0).abs() < 1e-9, "{}", ego.speed);
    assert_eq!(ego.heading, heading);
    assert_eq!(info.speed_mps, ego.speed);
    // The command is held over the frames: a left turn keeps turning.
    e.step_continuous(&[0.0, 1.0], false, &mut obs).unwrap();
    assert!(e.ego().unwrap().heading != heading);
}

#[test]
fn continuous_speed_range_guards_the_speed() {
    let mut cfg = continuous_config(ActionKind::ContinuousAction);
    cfg.action.lateral = false;
    cfg.action.speed_range_mps = Some([0.0, 12.0]);
    let (mut e, mut obs) = env(cfg);
    e.reset(3, &mut obs).unwrap();
    for _ in 0..3 {
        e.step_continuous(&[1.0], false, &mut obs).unwrap();
    }
    let ego = e.ego().unwrap();
    assert_eq!(ego.params.max_speed_mps, 12.0);
    // Beyond the guard the acceleration becomes max − speed per second: the speed settles
    // just above 12 instead of reaching 25.
    assert!(ego.speed < 13.0, "{}", ego.speed);
}

#[test]
fn discrete_action_plays_the_grid_commands() {
    let (mut e, mut obs) = env(continuous_config(ActionKind::DiscreteAction));
    assert_eq!(e.num_actions(), 9);
    assert_eq!(e.continuous_action_size(), None);
    e.reset(3, &mut obs).unwrap();
    assert_eq!(e.ego().unwrap().kind, VehicleKind::Commanded);
    assert_eq!(
        e.step(9, &mut obs),
        Err(IntersectionEnvError::BadAction(9, 9))
    );
    // Action 7 = (acceleration +1 → 5 m/s², steering 0).
    e.step(7, &mut obs).unwrap();
    assert!((e.ego().unwrap().speed - 15.0).abs() < 1e-9);
    assert!(matches!(
        e.step_continuous(&[0.0, 0.0], false, &mut obs),
        Err(IntersectionEnvError::WrongActionType("DiscreteAction", _))
    ));
}

#[test]
fn every_observation_type_has_highway_envs_shape() {
    use crate::observation::ObservationKind;
    let with = |kind: ObservationKind, policy_frequency_hz: u32| {
        let mut cfg = IntersectionConfig {
            policy_frequency_hz,
            ..Default::default()
        };
        cfg.observation.kind = kind;
        if kind == ObservationKind::OccupancyGrid {
            cfg.observation.absolute = false;
            cfg.observation.features = vec![Feature::Presence, Feature::Vx, Feature::OnRoad];
        }
        cfg
    };
    for (kind, hz, shape) in [
        (ObservationKind::Kinematics, 1, vec![15, 7]),
        (ObservationKind::TimeToCollision, 1, vec![3, 3, 10]),
        (ObservationKind::TimeToCollision, 2, vec![3, 3, 20]),
        (ObservationKind::LidarObservation, 1, vec![16, 2]),
        (ObservationKind::OccupancyGrid, 1, vec![3, 11, 11]),
    ] {
        let cfg = with(kind, hz);
        assert_eq!(cfg.observation_shape(), shape, "{kind:?}");
        let (mut e, mut obs) = env(cfg);
        assert_eq!(e.obs_shape(), shape);
        e.reset(4, &mut obs).unwrap();
        for _ in 0..3 {
            if e.step(1, &mut obs).is_err() {
                break;
            }
        }
        assert!(obs.iter().all(|x| x.is_finite()), "{kind:?}");
    }
    let mut grid = with(ObservationKind::OccupancyGrid, 1);
    grid.observation.absolute = true;
    assert_eq!(grid.validate().unwrap_err().field, "observation.absolute");
    let mut ttc = with(ObservationKind::TimeToCollision, 1);
    ttc.action.kind = ActionKind::ContinuousAction;
    assert_eq!(ttc.validate().unwrap_err().field, "observation.type");
    let mut kin = IntersectionConfig::default();
    kin.observation.features.push(Feature::OnRoad);
    assert_eq!(kin.validate().unwrap_err().field, "observation.features");
}

fn multi_agent(agents: u32) -> (IntersectionEnv, Vec<f32>) {
    let e = IntersectionEnv::new(IntersectionConfig {
        controlled_vehicles: agents,
        ..Default::default()
    })
    .unwrap();
    let obs = vec![0.0; e.obs_buffer_len()];
    (e, obs)
}

#[test]
fn each_controlled_vehicle_starts_on_its_own_approach() {
    let (mut e, mut obs) = multi_agent(3);
    assert_eq!(e.agent_count(), 3);
    assert_eq!(e.obs_buffer_len(), 3 * e.obs_dim());
    e.reset(4, &mut obs).unwrap();
    let ids = e.controlled_ids().to_vec();
    assert_eq!(ids.len(), 3);
    for (k, id) in ids.iter().enumerate() {
        let v = e.world().vehicle(*id).unwrap();
        assert_eq!(v.kind, VehicleKind::Mdp);
        let lane = e
            .world()
            .network
            .lane_index(OUTER_NODES[k], ENTRY_NODES[k], 0);
        assert_eq!(Some(v.lane_index), lane, "agent {k}");
        // `_make_vehicles` cleared the traffic around every one of them.
        for other in e.world().vehicles.iter().filter(|o| !o.is_ego()) {
            assert!(dist(other.position, v.position) >= EGO_CLEARANCE_M);
        }
    }
    // Each agent's block is its own view: the first row is the observer itself.
    let len = e.obs_dim();
    assert_ne!(obs[..len], obs[len..2 * len]);
}

#[test]
fn several_agents_step_together_and_aggregate_as_highway_env() {
    let (mut e, mut obs) = multi_agent(2);
    e.reset(9, &mut obs).unwrap();
    assert_eq!(
        e.step_agents(&[1, 1, 1], &mut obs),
        Err(IntersectionEnvError::BadAgentCount {
            got: 3,
            expected: 2
        })
    );
    assert!(e.step_agents(&[], &mut obs).is_err());
    assert_eq!(
        e.step_agents(&[1, 7], &mut obs),
        Err(IntersectionEnvError::BadAction(7, 3))
    );
    let info = e.step_agents(&[2, 0], &mut obs).unwrap();
    let a = [e.agent_info(0).unwrap(), e.agent_info(1).unwrap()];
    assert!(e.agent_info(2).is_none());
    assert_eq!(info.reward, (0.0 + a[0].reward + a[1].reward) / 2.0);
    assert_eq!(
        info.high_speed_reward,
        (0.0 + a[0].high_speed_reward + a[1].high_speed_reward) / 2.0
    );
    assert_eq!(info.speed_mps, a[0].speed_mps);
    assert_eq!(
        info.terminated,
        a[0].crashed || a[1].crashed || (a[0].arrived && a[1].arrived)
    );
}

#[test]
fn a_single_action_moves_only_the_first_controlled_vehicle() {
    // highway-env's single-agent action type acts on env.vehicle; the others keep their
    // target speed, as if they had chosen IDLE, and unlike a SLOWER of their own.
    let (mut a, mut obs_a) = multi_agent(2);
    let (mut b, mut obs_b) = multi_agent(2);
    let (mut c, mut obs_c) = multi_agent(2);
    for (e, obs) in [
        (&mut a, &mut obs_a),
        (&mut b, &mut obs_b),
        (&mut c, &mut obs_c),
    ] {
        e.reset(2, obs).unwrap();
    }
    a.step_agents(&[0], &mut obs_a).unwrap();
    b.step_agents(&[0, 1], &mut obs_b).unwrap();
    c.step_agents(&[0, 0], &mut obs_c).unwrap();
    assert_eq!(obs_a, obs_b);
    assert_ne!(obs_a, obs_c);
}

#[test]
fn dynamical_actions_drive_a_bicycle() {
    let mut cfg = continuous_config(ActionKind::ContinuousAction);
    cfg.action.dynamical = true;
    let (mut e, _) = env(cfg);
    let mut obs = vec![0.0; e.obs_buffer_len()];
    e.reset(5, &mut obs).unwrap();
    let ego = e.ego().unwrap();
    assert_eq!(ego.kind, VehicleKind::Bicycle);
    assert!(!ego.has_route);
    e.step_continuous(&[0.2, 0.9], false, &mut obs).unwrap();
    let ego = e.ego().unwrap();
    assert!(ego.yaw_rate_radps != 0.0 && ego.lateral_speed_mps != 0.0);
}

#[test]
fn controlled_vehicles_out_of_range_name_the_field() {
    for n in [0, MAX_CONTROLLED_VEHICLES + 1] {
        let err = IntersectionEnv::new(IntersectionConfig {
            controlled_vehicles: n,
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(err.field, "controlled_vehicles");
    }
}
