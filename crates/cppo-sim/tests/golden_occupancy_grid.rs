//! The OccupancyGrid observation against highway-env 1.12.1 itself:
//! `tests/golden/observations/occupancy_seed*.json`, recorded by
//! `tools/highway_env/record_occupancy_fixtures.py` on seeded intersection-v0 episodes under
//! random actions, and `occupancy_probes_seed0.json`: scenes with the vehicles moved onto
//! cell boundaries where a 1-ULP error flips the cell (they pin the fused rotation and the
//! x, y normalisation round trip, which the episodes alone never reach). Every recorded
//! scene is rebuilt from the recorded vehicle states, and the grid of each of the four
//! recorded configs (the class defaults; aligned to the ego's axes with x, y normalised and
//! recovered; a uint8 image of 2 m cells; every feature unclipped on an off-centre grid of
//! unequal steps) must equal highway-env's bit for bit: no tolerance anywhere.

mod common;

use common::*;
use cppo_sim::math::Vec2;
use cppo_sim::observation::occupancy_grid::{
    observe_occupancy_grid, OccupancyGridConfig, OccupancyGridScratch,
};
use cppo_sim::observation::Feature;
use cppo_sim::road::network::RoadNetwork;
use cppo_sim::vehicle::{IdmParams, Vehicle, VehicleParams};
use serde_json::Value;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Counts the allocations of the current thread while `COUNTING` is set (thread-local, so
/// the other tests of this binary running beside it do not count).
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_allocation() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn fixture_paths() -> Vec<PathBuf> {
    let dir = golden_dir().join("observations");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("occupancy_") && n.ends_with(".json"))
        })
        .collect();
    paths.sort();
    paths
}

/// highway-env's observation config dict → ours (the keys it does not name keep the class
/// defaults, as in highway-env).
fn config_of(v: &Value) -> OccupancyGridConfig {
    let mut cfg = OccupancyGridConfig::default();
    for (key, value) in v.as_object().expect("config object") {
        match key.as_str() {
            "type" => assert_eq!(str_of(value), "OccupancyGrid"),
            "shape" => {}
            "features" => {
                cfg.features = array_of(value)
                    .iter()
                    .map(|n| Feature::from_name(str_of(n)).unwrap_or_else(|| panic!("{n}")))
                    .collect()
            }
            "grid_size" => {
                let rows = array_of(value);
                cfg.grid_size_m = [0, 1].map(|a| {
                    let r = f64s_of(&rows[a]);
                    [r[0], r[1]]
                });
            }
            "grid_step" => {
                let s = f64s_of(value);
                cfg.grid_step_m = [s[0], s[1]];
            }
            "features_range" => {
                let ranges: BTreeMap<Feature, [f64; 2]> = value
                    .as_object()
                    .expect("features_range object")
                    .iter()
                    .map(|(name, r)| {
                        let r = f64s_of(r);
                        (
                            Feature::from_name(name).expect("feature name"),
                            [r[0], r[1]],
                        )
                    })
                    .collect();
                cfg.features_range = Some(ranges);
            }
            "absolute" => cfg.absolute = bool_of(value),
            "align_to_vehicle_axes" => cfg.align_to_vehicle_axes = bool_of(value),
            "clip" => cfg.clip = bool_of(value),
            "as_image" => cfg.as_image = bool_of(value),
            other => panic!("config key {other:?} not handled"),
        }
    }
    cfg.validate().expect("valid config");
    cfg
}

/// The recorded road vehicles, in `road.vehicles` order.
fn vehicles_of(network: &RoadNetwork, step: &Value) -> Vec<Vehicle> {
    array_of(&step["vehicles"])
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let position = vec2_of(&r["position"]);
            let (heading, speed) = (f64_of(&r["heading"]), f64_of(&r["speed"]));
            let mut v = match str_of(&r["class"]) {
                "IDMVehicle" => Vehicle::idm(
                    k as u32,
                    network,
                    position,
                    heading,
                    speed,
                    None,
                    IdmParams::INTERSECTION,
                ),
                "MDPVehicle" => {
                    let mut v = Vehicle::ego(
                        k as u32,
                        network,
                        position,
                        heading,
                        speed,
                        None,
                        &f64s_of(&r["target_speeds"]),
                        VehicleParams::HIGHWAY_ENV,
                    );
                    v.speed_index = usize_of(&r["speed_index"]);
                    v.target_speed = v.target_speeds[v.speed_index];
                    v
                }
                other => panic!("vehicle class {other}"),
            };
            // The recorded lane, not the constructor's closest-lane search.
            v.lane_index = lane_index_of(network, &r["lane_index"]);
            v.route = route_of(network, &r["route"]);
            v.has_route = !r["route"].is_null();
            v.crashed = bool_of(&r["crashed"]);
            v
        })
        .collect()
}

/// A sparse recorded grid (`[value, [cells]]` groups per layer, +0.0 left out) made dense.
fn dense_of(layers: &Value, shape: [usize; 3]) -> Vec<f32> {
    let cells = shape[1] * shape[2];
    let layers = array_of(layers);
    assert_eq!(layers.len(), shape[0], "layers");
    let mut out = vec![0.0f32; shape[0] * cells];
    for (l, groups) in layers.iter().enumerate() {
        for group in array_of(groups) {
            let g = array_of(group);
            // float32 values written as doubles: exact.
            let value = f64_of(&g[0]) as f32;
            for cell in array_of(&g[1]) {
                let cell = usize_of(cell);
                assert!(cell < cells, "cell {cell} out of the grid");
                out[l * cells + cell] = value;
            }
        }
    }
    out
}

#[test]
fn occupancy_lane_order_is_highway_envs_graph_order() {
    let network = RoadNetwork::intersection(1);
    let ours: Vec<(String, String, u8)> = network
        .lanes()
        .map(|(k, _)| {
            (
                network.node_name(k.from).to_string(),
                network.node_name(k.to).to_string(),
                k.id,
            )
        })
        .collect();
    for path in fixture_paths() {
        let golden = load_json(&path);
        let theirs: Vec<(String, String, u8)> = array_of(&golden["lane_order"])
            .iter()
            .map(|l| {
                let l = array_of(l);
                (
                    str_of(&l[0]).to_string(),
                    str_of(&l[1]).to_string(),
                    usize_of(&l[2]) as u8,
                )
            })
            .collect();
        assert_eq!(ours, theirs, "{}", path.display());
    }
}

#[test]
fn occupancy_grids_match_highway_env_bit_for_bit() {
    let network = RoadNetwork::intersection(1);
    let paths = fixture_paths();
    assert!(paths.len() >= 3, "fixtures: {paths:?}");
    let mut scratch = OccupancyGridScratch::default();
    let (mut grids, mut nonzero, mut shared_cells) = (0usize, 0usize, 0usize);
    for path in &paths {
        let golden = load_json(path);
        assert_eq!(str_of(&golden["highway_env_version"]), "1.12.1");
        let configs: Vec<(String, OccupancyGridConfig, [usize; 3])> = golden["configs"]
            .as_object()
            .expect("configs")
            .iter()
            .map(|(name, c)| {
                let cfg = config_of(c);
                let s = f64s_of(&c["shape"]);
                let shape = [s[0] as usize, s[1] as usize, s[2] as usize];
                assert_eq!(cfg.shape(), shape, "{name}: shape");
                (name.clone(), cfg, shape)
            })
            .collect();
        for (k, step) in array_of(&golden["steps"]).iter().enumerate() {
            let vehicles = vehicles_of(&network, step);
            let observer = usize_of(&step["observer"]);
            assert!(vehicles[observer].is_ego());
            for (name, cfg, shape) in &configs {
                let want = dense_of(&step["grids"][name.as_str()], *shape);
                let mut got = vec![f32::NAN; cfg.len()];
                observe_occupancy_grid(cfg, &network, &vehicles, observer, &mut scratch, &mut got);
                let cells = shape[1] * shape[2];
                let diffs: Vec<String> = got
                    .iter()
                    .zip(&want)
                    .enumerate()
                    .filter(|(_, (g, w))| g.to_bits() != w.to_bits())
                    .map(|(i, (g, w))| {
                        let (l, c) = (i / cells, i % cells);
                        format!(
                            "{} ({}, {}): got {g:e}, want {w:e}",
                            cfg.features[l].name(),
                            c / shape[2],
                            c % shape[2]
                        )
                    })
                    .collect();
                assert!(
                    diffs.is_empty(),
                    "{} step {k} config {name}: {} cells differ, first {:?}",
                    path.display(),
                    diffs.len(),
                    &diffs[..diffs.len().min(5)]
                );
                grids += 1;
                nonzero += want.iter().filter(|v| **v != 0.0).count();
            }
            // How often two vehicles fall in one default cell (the first of the road's
            // list wins there), so that the fixtures are known to exercise it.
            let pos: Vec<Vec2> = vehicles.iter().map(|v| v.position).collect();
            let cell = |p: Vec2| {
                let r = p - pos[observer];
                let c = (((r.x + 27.5) / 5.0).floor(), ((r.y + 27.5) / 5.0).floor());
                ((0.0..11.0).contains(&c.0) && (0.0..11.0).contains(&c.1)).then_some(c)
            };
            for a in 0..pos.len() {
                shared_cells += (a + 1..pos.len())
                    .filter(|&b| cell(pos[a]).is_some() && cell(pos[a]) == cell(pos[b]))
                    .count();
            }
        }
    }
    assert!(grids >= 36, "{grids} grids checked");
    assert!(nonzero > 1000, "{nonzero} non-zero cells checked");
    eprintln!("{grids} grids, {nonzero} non-zero cells, {shared_cells} shared default cells");
}

#[test]
fn occupancy_grid_does_not_allocate_once_the_scratch_has_grown() {
    let network = RoadNetwork::intersection(1);
    let golden = load_json(&fixture_paths()[0]);
    let configs: Vec<OccupancyGridConfig> = golden["configs"]
        .as_object()
        .expect("configs")
        .values()
        .map(config_of)
        .collect();
    let scenes: Vec<(Vec<Vehicle>, usize)> = array_of(&golden["steps"])
        .iter()
        .map(|step| (vehicles_of(&network, step), usize_of(&step["observer"])))
        .collect();
    let mut outs: Vec<Vec<f32>> = configs.iter().map(|c| vec![0.0; c.len()]).collect();
    let mut scratch = OccupancyGridScratch::default();
    for counted in [false, true] {
        COUNTING.with(|c| c.set(counted));
        for (vehicles, observer) in &scenes {
            for (cfg, out) in configs.iter().zip(outs.iter_mut()) {
                observe_occupancy_grid(cfg, &network, vehicles, *observer, &mut scratch, out);
            }
        }
        COUNTING.with(|c| c.set(false));
    }
    assert_eq!(ALLOCATIONS.with(Cell::get), 0);
}
