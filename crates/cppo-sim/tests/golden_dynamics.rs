//! Dynamical-bicycle goldens (`tests/golden/unit/bicycle.json`, recorded by
//! `tools/highway_env/record_bicycle.py`): highway-env's `BicycleVehicle`, intersection-v1's
//! ego, under 40 s of random continuous control per episode, frame by frame. Each decision's
//! float32 action is mapped by `ContinuousAction` (checked against the recorded command), then
//! 15 frames of `BicycleVehicle.step(1/15)` are compared with the recorded states within the
//! golden README's tolerances, and the closest lane exactly.

mod common;

use common::*;
use cppo_sim::action::ContinuousActionConfig;
use cppo_sim::math::Vec2;
use cppo_sim::road::network::RoadNetwork;
use cppo_sim::vehicle::dynamics::{self, inertia_z_kgm2};
use cppo_sim::vehicle::{Vehicle, VehicleParams};
use serde_json::Value;

const POSITION_TOL_M: f64 = 1e-6;
const HEADING_TOL_RAD: f64 = 1e-7;
const SPEED_TOL_MPS: f64 = 1e-7;
/// The lateral speed and yaw rate have no golden tolerance of their own: the speed's.
const LATERAL_TOL: f64 = 1e-7;

fn bicycle(network: &RoadNetwork, state: &[Value]) -> Vehicle {
    let mut v = Vehicle::bicycle(
        0,
        network,
        Vec2::new(f64_of(&state[0]), f64_of(&state[1])),
        f64_of(&state[2]),
        f64_of(&state[3]),
        VehicleParams::HIGHWAY_ENV,
    );
    v.lateral_speed_mps = f64_of(&state[4]);
    v.yaw_rate_radps = f64_of(&state[5]);
    v
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

#[test]
fn constants_are_highway_envs() {
    let golden = golden_unit("bicycle.json");
    let c = &golden["constants"];
    assert_eq!(f64_of(&c["MASS"]), dynamics::MASS_KG);
    assert_eq!(f64_of(&c["LENGTH_A"]), dynamics::LENGTH_A_M);
    assert_eq!(f64_of(&c["LENGTH_B"]), dynamics::LENGTH_B_M);
    assert_eq!(f64_of(&c["INERTIA_Z"]), inertia_z_kgm2());
    assert_eq!(f64_of(&c["FRICTION_FRONT"]), dynamics::FRICTION_FRONT_N);
    assert_eq!(f64_of(&c["FRICTION_REAR"]), dynamics::FRICTION_REAR_N);
    assert_eq!(
        f64_of(&c["MAX_ANGULAR_SPEED"]),
        dynamics::MAX_ANGULAR_SPEED_RADPS
    );
}

#[test]
fn random_continuous_control_matches_highway_env_frame_by_frame() {
    let golden = golden_unit("bicycle.json");
    let network = network_named("stock");
    let c = &golden["constants"];
    let dt = 1.0 / f64_of(&c["simulation_frequency"]);
    let range = |key: &str| {
        let r = f64s_of(&c[key]);
        [r[0], r[1]]
    };
    let actions = ContinuousActionConfig {
        acceleration_range_mps2: range("acceleration_range"),
        steering_range_rad: range("steering_range"),
        ..ContinuousActionConfig::default()
    };
    let mut frames_checked = 0;
    let mut seconds = 0.0;
    for episode in array_of(&golden["episodes"]) {
        let seed = usize_of(&episode["seed"]);
        let initial = &episode["initial"];
        let mut v = bicycle(&network, array_of(&initial["state"]));
        assert_eq!(
            v.lane_index,
            lane_index_of(&network, &initial["lane"]),
            "seed {seed}: initial lane"
        );
        for (k, decision) in array_of(&episode["decisions"]).iter().enumerate() {
            let action = f64s_of(&decision["action"]);
            let command = actions.command(&action, true);
            let want = &decision["command"];
            assert_eq!(
                command.acceleration_mps2,
                f64_of(&want["acceleration"]),
                "seed {seed} decision {k}: acceleration"
            );
            assert_eq!(
                command.steering_rad,
                f64_of(&want["steering"]),
                "seed {seed} decision {k}: steering"
            );
            v.action = command;
            for (f, frame) in array_of(&decision["frames"]).iter().enumerate() {
                dynamics::step(&mut v, dt, &network);
                let s = array_of(&frame["state"]);
                let at = format!("seed {seed} decision {k} frame {f}");
                let d = (v.position - Vec2::new(f64_of(&s[0]), f64_of(&s[1]))).norm();
                assert!(d <= POSITION_TOL_M, "{at}: position off by {d} m");
                assert!(
                    (v.heading - f64_of(&s[2])).abs() <= HEADING_TOL_RAD,
                    "{at}: heading {} vs {}",
                    v.heading,
                    f64_of(&s[2])
                );
                assert!(
                    (v.speed - f64_of(&s[3])).abs() <= SPEED_TOL_MPS,
                    "{at}: speed"
                );
                assert!(
                    relative(v.lateral_speed_mps, f64_of(&s[4])) <= LATERAL_TOL,
                    "{at}: lateral speed {} vs {}",
                    v.lateral_speed_mps,
                    f64_of(&s[4])
                );
                assert!(
                    relative(v.yaw_rate_radps, f64_of(&s[5])) <= LATERAL_TOL,
                    "{at}: yaw rate {} vs {}",
                    v.yaw_rate_radps,
                    f64_of(&s[5])
                );
                assert_eq!(v.crashed, bool_of(&s[6]), "{at}: crashed");
                assert_eq!(
                    v.lane_index,
                    lane_index_of(&network, &frame["lane"]),
                    "{at}: closest lane"
                );
                frames_checked += 1;
            }
            seconds += 1.0;
        }
    }
    assert!(frames_checked >= 6 * 600, "{frames_checked} frames");
    assert!(seconds >= 6.0 * 30.0);
}
