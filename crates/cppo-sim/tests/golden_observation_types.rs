//! The TimeToCollision and Lidar observations against highway-env 1.12.1's own, recorded by
//! `tools/highway_env/record_observation_fixtures.py` in `tests/golden/observations/`:
//! every step of seeded intersection-v0 episodes, the scene rebuilt from the recorded
//! vehicle states (as the env observed it, before its clean-up and spawn), every recorded
//! config of the type compared value for value.
//!
//! Both are compared exactly. TimeToCollision values are 0, 0.5 or 1, so any difference
//! would be a different decision, not rounding. Lidar values are float32 in highway-env
//! and here: a difference of 1 f64 ULP (the recording machine's numpy evaluates `np.dot` and
//! `norm` on 2-vectors without a fused multiply-add, `Vec2::dot` and `Vec2::norm` with one,
//! see `tests/golden/README.md`) survives the rounding to f32 only when the f64 value lies
//! within an ULP of a float32 rounding boundary, about 1 in 2^29 values, so exact equality
//! is expected and checked.

mod common;

use common::*;
use cppo_sim::math::Vec2;
use cppo_sim::observation::lidar::{observe_lidar, LidarConfig};
use cppo_sim::observation::time_to_collision::{
    observe_time_to_collision, TimeToCollisionConfig, TimeToCollisionScratch, TTC_CONNECTION_DEPTH,
};
use cppo_sim::road::network::RoadNetwork;
use cppo_sim::vehicle::{IdmParams, Vehicle, VehicleParams};
use serde_json::Value;

const FORMAT: &str = "highway-env-observation-golden/1";

fn fixture(name: &str) -> Value {
    let doc = load_json(&golden_dir().join("observations").join(name));
    assert_eq!(str_of(&doc["format"]), FORMAT, "{name}: format");
    assert_eq!(
        str_of(&doc["highway_env"]),
        "1.12.1",
        "{name}: highway-env version"
    );
    assert_eq!(str_of(&doc["env"]), "intersection-v0");
    let fields: Vec<&str> = array_of(&doc["vehicle_fields"])
        .iter()
        .map(str_of)
        .collect();
    assert_eq!(
        fields,
        [
            "class",
            "x",
            "y",
            "heading",
            "speed",
            "lane_index",
            "route",
            "crashed",
            "solid"
        ],
        "{name}: vehicle row layout"
    );
    assert_eq!(f64s_of(&doc["vehicle_size_m"]), [5.0, 2.0]);
    doc
}

/// The recorded scene of one step, and the index of `env.vehicle` in it.
fn scene(network: &RoadNetwork, step: &Value, what: &str) -> (Vec<Vehicle>, usize) {
    let ego = usize_of(&step["ego"]);
    let target_speeds = f64s_of(&step["target_speeds"]);
    let vehicles = array_of(&step["vehicles"])
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let row = array_of(row);
            let position = Vec2::new(f64_of(&row[1]), f64_of(&row[2]));
            let (heading, speed) = (f64_of(&row[3]), f64_of(&row[4]));
            let mut v = match str_of(&row[0]) {
                "MDPVehicle" => Vehicle::ego(
                    k as u32,
                    network,
                    position,
                    heading,
                    speed,
                    None,
                    &target_speeds,
                    VehicleParams::HIGHWAY_ENV,
                ),
                "IDMVehicle" => Vehicle::idm(
                    k as u32,
                    network,
                    position,
                    heading,
                    speed,
                    None,
                    IdmParams::INTERSECTION,
                ),
                other => panic!("{what}: vehicle {k}: unexpected class {other}"),
            };
            // The constructors derive these; highway-env's values are the recorded ones.
            v.lane_index = lane_index_of(network, &row[5]);
            v.route = route_of(network, &row[6]);
            v.has_route = !row[6].is_null();
            v.crashed = bool_of_int(&row[7]);
            v.solid = bool_of_int(&row[8]);
            if k == ego {
                assert!(v.is_ego(), "{what}: env.vehicle is an MDPVehicle");
                assert_eq!(v.target_speeds, target_speeds);
                v.speed_index = usize_of(&step["speed_index"]);
            }
            v
        })
        .collect();
    (vehicles, ego)
}

fn bool_of_int(v: &Value) -> bool {
    match usize_of(v) {
        0 => false,
        1 => true,
        other => panic!("expected 0 or 1, got {other}"),
    }
}

/// A nested array in C order, flattened.
fn flatten(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(items) => items.iter().for_each(|x| flatten(x, out)),
        x => out.push(f64_of(x)),
    }
}

#[test]
fn time_to_collision_matches_highway_env() {
    let doc = fixture("time_to_collision.json");
    let network = RoadNetwork::intersection(1);
    let configs: Vec<(String, TimeToCollisionConfig)> = doc["configs"]
        .as_object()
        .expect("configs")
        .iter()
        .map(|(name, c)| {
            assert_eq!(str_of(&c["type"]), "TimeToCollision");
            let horizon_s = c.get("horizon").map_or(10.0, f64_of);
            (name.clone(), TimeToCollisionConfig { horizon_s })
        })
        .collect();
    let mut scratch = TimeToCollisionScratch::default();
    let (mut steps, mut cells, mut hits, mut connections) = (0, 0, 0, 0);
    let mut frequencies = Vec::new();
    for (e, episode) in array_of(&doc["episodes"]).iter().enumerate() {
        let frequency = usize_of(&episode["env_config"]["policy_frequency"]) as u32;
        frequencies.push(frequency);
        for (s, step) in array_of(&episode["steps"]).iter().enumerate() {
            let what = format!(
                "episode {e} (seed {}, {frequency} Hz) step {s}",
                episode["seed"]
            );
            let (vehicles, ego) = scene(&network, step, &what);
            for (k, want) in array_of(&step["connected"]).iter().enumerate() {
                if k == ego {
                    assert!(want.is_null());
                    continue;
                }
                let got = network.is_connected_road(
                    vehicles[ego].lane_index,
                    vehicles[k].lane_index,
                    &vehicles[ego].route,
                    false,
                    TTC_CONNECTION_DEPTH,
                );
                assert_eq!(got, bool_of_int(want), "{what}: is_connected_road of {k}");
                connections += usize::from(got);
            }
            for (name, cfg) in &configs {
                cfg.validate(frequency).expect("valid config");
                let mut want = Vec::new();
                flatten(&step["observations"][name], &mut want);
                assert_eq!(want.len(), cfg.len(frequency), "{what} {name}: length");
                let mut out = vec![f32::NAN; cfg.len(frequency)];
                observe_time_to_collision(
                    cfg,
                    &network,
                    &vehicles,
                    ego,
                    frequency,
                    &mut scratch,
                    &mut out,
                );
                let times = cfg.time_cells(frequency);
                for (i, (&g, &w)) in out.iter().zip(&want).enumerate() {
                    let (row, column, t) = (i / (3 * times), (i / times) % 3, i % times);
                    assert_eq!(
                        f64::from(g),
                        w,
                        "{what} {name}: cell [{row}][{column}][{t}]"
                    );
                    // Non-padding cells that predict a meeting.
                    hits += usize::from(column == 1 && w > 0.0);
                }
                cells += out.len();
            }
            steps += 1;
        }
    }
    frequencies.dedup();
    assert_eq!(frequencies, [1, 2], "both policy frequencies recorded");
    assert!(steps >= 60, "{steps} steps");
    assert!(
        hits >= 100,
        "only {hits} predicted meetings in {cells} cells"
    );
    assert!(connections >= 100, "only {connections} connected vehicles");

    // The observation's time cells, and highway-env's road-less count where they differ.
    for check in array_of(&doc["shape_checks"]) {
        let cfg = TimeToCollisionConfig {
            horizon_s: f64_of(&check["horizon"]),
        };
        let frequency = usize_of(&check["policy_frequency"]) as u32;
        let shape: Vec<usize> = cfg.shape(frequency).to_vec();
        let want: Vec<usize> = array_of(&check["observation"])
            .iter()
            .map(usize_of)
            .collect();
        assert_eq!(shape, want, "{check}: observation shape");
        let space: Vec<usize> = array_of(&check["space_after_make"])
            .iter()
            .map(usize_of)
            .collect();
        assert_eq!(shape, space, "{check}: space after gym.make");
        let road_less = array_of(&check["road_less_observation"]);
        assert_eq!(
            cfg.declared_time_cells(frequency),
            usize_of(&road_less[2]),
            "{check}: road-less time cells"
        );
    }
}

#[test]
fn lidar_matches_highway_env_exactly() {
    let doc = fixture("lidar.json");
    let network = RoadNetwork::intersection(1);
    let configs: Vec<(String, LidarConfig)> = doc["configs"]
        .as_object()
        .expect("configs")
        .iter()
        .map(|(name, c)| {
            assert_eq!(str_of(&c["type"]), "LidarObservation");
            let d = LidarConfig::default();
            let cfg = LidarConfig {
                cells: c.get("cells").map_or(d.cells, usize_of),
                maximum_range_m: c.get("maximum_range").map_or(d.maximum_range_m, f64_of),
                normalize: c.get("normalize").map_or(d.normalize, |v| {
                    v.as_bool().expect("normalize is a boolean")
                }),
            };
            cfg.validate().expect("valid config");
            (name.clone(), cfg)
        })
        .collect();
    assert!(configs.iter().any(|(_, c)| !c.normalize));
    assert!(configs.iter().any(|(_, c)| c.normalize));
    let (mut steps, mut values, mut seen) = (0, 0, 0);
    for (e, episode) in array_of(&doc["episodes"]).iter().enumerate() {
        for (s, step) in array_of(&episode["steps"]).iter().enumerate() {
            let what = format!("episode {e} (seed {}) step {s}", episode["seed"]);
            let (vehicles, ego) = scene(&network, step, &what);
            for (name, cfg) in &configs {
                let mut want = Vec::new();
                flatten(&step["observations"][name], &mut want);
                assert_eq!(want.len(), cfg.len(), "{what} {name}: length");
                let mut out = vec![f32::NAN; cfg.len()];
                observe_lidar(cfg, &vehicles, ego, &mut out);
                let empty = if cfg.normalize {
                    1.0
                } else {
                    cfg.maximum_range_m as f32
                };
                for (i, (&g, &w)) in out.iter().zip(&want).enumerate() {
                    // The recorder wrote each float32 as a decimal that reads back to it.
                    let w = w as f32;
                    assert_eq!(
                        g.to_bits(),
                        w.to_bits(),
                        "{what} {name}: sector {} column {}: got {g:e}, want {w:e}",
                        i / 2,
                        i % 2
                    );
                    seen += usize::from(i % 2 == 0 && w != empty);
                }
                values += out.len();
            }
            steps += 1;
        }
    }
    assert!(steps >= 40, "{steps} steps");
    assert!(
        seen >= 200,
        "only {seen} of {values} values see an obstacle"
    );
}
