//! Simulation speed on the recorded episodes: rebuilds each episode's initial world and
//! plays its actions again and again (world frames only, then with the observation and the
//! leaving-vehicle clean-up of every policy step), single-threaded.
//!
//! `cargo run --release -p cppo-sim --example replay_speed [seconds per measurement]`

use cppo_sim::conformance::initial_world;
use cppo_sim::episode::{load_episode, meta_action_names};
use cppo_sim::observation::{observe, ObservationScratch};
use cppo_sim::quirks::Quirks;
use cppo_sim::vehicle::controller::MetaAction;
use std::time::Instant;

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(2.0, |s| s.parse().expect("seconds"));
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/golden/episodes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("episodes")
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| n != "index.json"))
        .collect();
    files.sort();
    let episodes: Vec<_> = files
        .iter()
        .map(|p| {
            let f = load_episode(p).expect("episode");
            let names = meta_action_names(f.config.action.lateral, f.config.action.longitudinal);
            let actions: Vec<MetaAction> = f
                .actions
                .iter()
                .map(|&a| MetaAction::from_name(names[a as usize]).unwrap())
                .collect();
            let world = initial_world(&f, p, Quirks::highway_env_1_12()).expect("world");
            let obs_config = f.config.observation.to_kinematics_config();
            (world, actions, obs_config)
        })
        .collect();
    for with_observation in [false, true] {
        let mut frames = 0u64;
        let mut vehicle_frames = 0u64;
        let mut obs_scratch = ObservationScratch::default();
        let mut obs = vec![0.0f32; 15 * 7];
        let mut removed = Vec::new();
        let start = Instant::now();
        while start.elapsed().as_secs_f64() < seconds {
            for (initial, actions, obs_config) in &episodes {
                let mut world = initial.clone();
                for &a in actions {
                    world.policy_step(Some(a));
                    frames += world.params.frames_per_policy_step();
                    vehicle_frames +=
                        world.params.frames_per_policy_step() * world.vehicles.len() as u64;
                    if with_observation {
                        let ego = world.ego_index().unwrap();
                        obs.resize(obs_config.len(), 0.0);
                        observe(
                            obs_config,
                            &world.network,
                            &world.vehicles,
                            ego,
                            &world.params.quirks,
                            &mut obs_scratch,
                            &mut obs,
                        );
                        removed.clear();
                        world.remove_leaving_vehicles(&mut removed);
                    }
                }
            }
        }
        let t = start.elapsed().as_secs_f64();
        println!(
            "{}: {:.0} frames/s, {:.0} agent steps/s (15 frames), {:.1} vehicles per frame on average",
            if with_observation { "frames + observation + clean-up" } else { "world frames only" },
            frames as f64 / t,
            frames as f64 / t / 15.0,
            vehicle_frames as f64 / frames as f64
        );
    }
}
