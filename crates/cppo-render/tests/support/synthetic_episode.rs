//! A deterministic, made-up episode on the two-lane intersection for tests, the example
//! and the benchmark: vehicles glide along fixed lane routes at constant speeds (no
//! simulator involved), two of them crashed, the ego turning left with a trail and an
//! overlay.

#![allow(dead_code)]

use cppo_render::{Overlay, Role, Scene, Trail, VehicleSprite};
use cppo_sim::math::Vec2;
use cppo_sim::road::lane::Lane;
use cppo_sim::road::network::{LaneIndex, RoadNetwork};

/// highway-env's simulation step (s): 15 frames per second.
pub const FRAME_DT_S: f64 = 1.0 / 15.0;

/// The lane `from → to` number `id`, looked up by node names.
pub fn find_lane(network: &RoadNetwork, from: &str, to: &str, id: u8) -> LaneIndex {
    network
        .lanes()
        .map(|(index, _)| index)
        .find(|index| {
            network.node_name(index.from) == from
                && network.node_name(index.to) == to
                && index.id == id
        })
        .unwrap_or_else(|| panic!("no lane {from}->{to}#{id}"))
}

fn lane_of(network: &RoadNetwork, index: LaneIndex) -> &Lane {
    network
        .lanes()
        .find(|(i, _)| *i == index)
        .map(|(_, lane)| lane)
        .expect("lane exists")
}

/// Position and heading `s` metres along a route of lanes (clamped to its end).
pub fn along_route(network: &RoadNetwork, route: &[LaneIndex], mut s: f64) -> (Vec2, f64) {
    for (k, index) in route.iter().enumerate() {
        let lane = lane_of(network, *index);
        if s <= lane.length_m || k == route.len() - 1 {
            let s = s.min(lane.length_m);
            return (lane.position(s, 0.0), lane.heading_at(s));
        }
        s -= lane.length_m;
    }
    unreachable!("routes are never empty")
}

struct Mover {
    id: u32,
    role: Role,
    route: Vec<LaneIndex>,
    start_s_m: f64,
    speed_mps: f64,
}

fn movers(network: &RoadNetwork) -> Vec<Mover> {
    let l = |from: &str, to: &str, id: u8| find_lane(network, from, to, id);
    vec![
        Mover {
            id: 0,
            role: Role::Ego,
            route: vec![l("o0", "ir0", 0), l("ir0", "il1", 0), l("il1", "o1", 0)],
            start_s_m: 60.0,
            speed_mps: 8.0,
        },
        Mover {
            id: 1,
            role: Role::Other,
            route: vec![l("o1", "ir1", 0), l("ir1", "il3", 0), l("il3", "o3", 0)],
            start_s_m: 50.0,
            speed_mps: 9.0,
        },
        Mover {
            id: 2,
            role: Role::Other,
            route: vec![l("o2", "ir2", 1), l("ir2", "il0", 1), l("il0", "o0", 1)],
            start_s_m: 70.0,
            speed_mps: 7.0,
        },
        Mover {
            id: 3,
            role: Role::Other,
            route: vec![l("o3", "ir3", 1), l("ir3", "il2", 0), l("il2", "o2", 1)],
            start_s_m: 65.0,
            speed_mps: 6.0,
        },
        Mover {
            id: 4,
            role: Role::Other,
            route: vec![l("o1", "ir1", 1), l("ir1", "il3", 1), l("il3", "o3", 1)],
            start_s_m: 30.0,
            speed_mps: 8.5,
        },
        Mover {
            id: 5,
            role: Role::Other,
            route: vec![l("o3", "ir3", 0), l("ir3", "il1", 0), l("il1", "o1", 0)],
            start_s_m: 20.0,
            speed_mps: 9.0,
        },
    ]
}

/// Two crashed vehicles standing on the west approach.
fn crashed_pair(network: &RoadNetwork) -> Vec<VehicleSprite> {
    let lane = lane_of(network, find_lane(network, "o1", "ir1", 1));
    let (a, b) = (lane.position(70.0, 0.0), lane.position(74.6, -0.8));
    vec![
        VehicleSprite::new(10, Role::Other, a, lane.heading_at(70.0)).with_crashed(true),
        VehicleSprite::new(11, Role::Other, b, lane.heading_at(74.6) - 0.35).with_crashed(true),
    ]
}

/// `frames` scenes, one per simulation frame.
pub fn episode(network: &RoadNetwork, frames: usize) -> Vec<Scene<'_>> {
    let movers = movers(network);
    let crashed = crashed_pair(network);
    let goal = find_lane(network, "il1", "o1", 0);
    let mut ego_trail: Vec<Vec2> = Vec::new();
    let mut scenes = Vec::with_capacity(frames);
    for frame in 0..frames {
        let t = frame as f64 * FRAME_DT_S;
        let mut scene = Scene::new(network);
        scene.goal_lane = Some(goal);
        for m in &movers {
            let (position, heading) = along_route(network, &m.route, m.start_s_m + m.speed_mps * t);
            scene
                .vehicles
                .push(VehicleSprite::new(m.id, m.role, position, heading));
            if m.role == Role::Ego {
                ego_trail.push(position);
            }
        }
        scene.vehicles.extend(crashed.iter().cloned());
        scene.trails.push(Trail {
            role: Role::Ego,
            points_m: ego_trail.clone(),
        });
        let last = frame + 1 == frames;
        scene.overlay = Some(Overlay {
            time_s: t,
            speed_mps: 8.0,
            action: if (frame / 15) % 2 == 0 {
                "IDLE".into()
            } else {
                "FASTER".into()
            },
            outcome: last.then(|| "arrived".to_string()),
        });
        scenes.push(scene);
    }
    scenes
}
