//! highway-env's Kinematics observation (`KinematicObservation.observe`), written into a
//! caller's `&mut [f32]` without allocating.
//!
//! Layout: `vehicles_count` rows × `features.len()` columns, row-major. Row 0 is the
//! observer, always in absolute coordinates. The next rows are the other vehicles closer
//! than `perception_distance_m`, without those more than 10 m behind unless `see_behind`,
//! in the configured order, at most `vehicles_count − 1`. With `absolute = false`, x, y,
//! vx, vy of those rows are relative to the observer. With `normalize`, every feature that
//! has a range is mapped linearly from [min, max] to [−1, 1] (and clipped to it with
//! `clip`). Missing rows are zeros (presence 0). Values are computed in f64 and rounded to
//! f32 at the end, as numpy's `astype(float32)` does.
//!
//! Order: "sorted" follows highway-env (quirk `observation_lane_axis_order`): stable sort
//! by |s_other − s_observer| on the observer's current lane, the behind cut on the same
//! axis; the corrected order sorts by Euclidean distance and cuts along the observer's
//! heading. "unsorted" keeps the road's list order.

use crate::math::{lmap, wrap_to_pi, Vec2};
use crate::quirks::Quirks;
use crate::road::lane::DEFAULT_LANE_WIDTH_M;
use crate::road::network::{LaneIndex, RoadNetwork};
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// highway-env's `PERCEPTION_DISTANCE` = 5 · MAX_SPEED (m).
pub const DEFAULT_PERCEPTION_DISTANCE_M: f64 = 200.0;
/// Vehicles more than this far behind the observer (m, 2 · LENGTH) are not observed
/// unless `see_behind`.
pub const BEHIND_CUT_M: f64 = 10.0;

/// One column of the observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    /// 1 for a vehicle row, 0 for padding.
    Presence,
    /// Centre x, y (m, world frame, y down).
    X,
    Y,
    /// Velocity v·(cos ψ, sin ψ) (m/s).
    Vx,
    Vy,
    /// Heading ψ (rad, not wrapped).
    Heading,
    /// cos ψ, sin ψ.
    CosH,
    SinH,
    /// Unit vector to the end of the last lane of the route (zero without a route; zero
    /// for other vehicles unless `observe_intentions`).
    CosD,
    SinD,
    /// Lane offset on the closest lane: s (m), r (m), wrap(ψ − lane heading) (rad).
    LongOff,
    LatOff,
    AngOff,
    /// OccupancyGrid only: 1 in the cells a lane waypoint falls in. Not a vehicle feature
    /// (`Vehicle.to_dict` has no such key): highway-env's Kinematics raises a KeyError on it,
    /// so [`KinematicsConfig::validate`] rejects it.
    OnRoad,
}

impl Feature {
    /// highway-env's name of the feature.
    pub fn name(self) -> &'static str {
        match self {
            Feature::Presence => "presence",
            Feature::X => "x",
            Feature::Y => "y",
            Feature::Vx => "vx",
            Feature::Vy => "vy",
            Feature::Heading => "heading",
            Feature::CosH => "cos_h",
            Feature::SinH => "sin_h",
            Feature::CosD => "cos_d",
            Feature::SinD => "sin_d",
            Feature::LongOff => "long_off",
            Feature::LatOff => "lat_off",
            Feature::AngOff => "ang_off",
            Feature::OnRoad => "on_road",
        }
    }

    /// The feature of a highway-env name.
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::ALL.iter().copied().find(|f| f.name() == name)
    }

    pub const ALL: [Feature; 14] = [
        Feature::Presence,
        Feature::X,
        Feature::Y,
        Feature::Vx,
        Feature::Vy,
        Feature::Heading,
        Feature::CosH,
        Feature::SinH,
        Feature::CosD,
        Feature::SinD,
        Feature::LongOff,
        Feature::LatOff,
        Feature::AngOff,
        Feature::OnRoad,
    ];

    /// Whether `absolute = false` makes this feature relative to the observer.
    pub(crate) fn is_relative(self) -> bool {
        matches!(self, Feature::X | Feature::Y | Feature::Vx | Feature::Vy)
    }
}

/// Which vehicles come first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationOrder {
    /// Nearest first (see the module docs for the distance).
    #[default]
    Sorted,
    /// The road's vehicle list order.
    Unsorted,
}

/// Configuration of the Kinematics observation (highway-env's keys; defaults are the
/// class defaults, [`KinematicsConfig::intersection`] is intersection-v0's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KinematicsConfig {
    /// Columns, in order. Class default: presence, x, y, vx, vy.
    pub features: Vec<Feature>,
    /// Rows, observer included. Class default 5; intersection 15.
    pub vehicles_count: usize,
    /// [min, max] per feature for the normalisation; `None` = highway-env's defaults
    /// (x ±200 m, y ±4 m × lanes of the observer's road, vx, vy ±80 m/s).
    pub features_range: Option<Vec<(Feature, [f64; 2])>>,
    /// Absolute coordinates for every row (else x, y, vx, vy of other rows are relative).
    pub absolute: bool,
    pub order: ObservationOrder,
    pub normalize: bool,
    pub clip: bool,
    /// Also observe vehicles more than 10 m behind.
    pub see_behind: bool,
    /// Give the destination direction of other vehicles (cos_d, sin_d).
    pub observe_intentions: bool,
    /// Only vehicles closer than this (m) are observed. Default 200.
    pub perception_distance_m: f64,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        KinematicsConfig {
            features: vec![
                Feature::Presence,
                Feature::X,
                Feature::Y,
                Feature::Vx,
                Feature::Vy,
            ],
            vehicles_count: 5,
            features_range: None,
            absolute: false,
            order: ObservationOrder::Sorted,
            normalize: true,
            clip: true,
            see_behind: false,
            observe_intentions: false,
            perception_distance_m: DEFAULT_PERCEPTION_DISTANCE_M,
        }
    }
}

/// A [`KinematicsConfig`] field out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("kinematics observation: {field}: {expected}")]
pub struct ObservationConfigError {
    pub field: &'static str,
    pub expected: String,
}

impl KinematicsConfig {
    /// intersection-v0's observation: 15 rows of presence, x, y, vx, vy, cos_h, sin_h,
    /// absolute, x, y ∈ ±100 m, vx, vy ∈ ±20 m/s.
    pub fn intersection() -> Self {
        KinematicsConfig {
            features: vec![
                Feature::Presence,
                Feature::X,
                Feature::Y,
                Feature::Vx,
                Feature::Vy,
                Feature::CosH,
                Feature::SinH,
            ],
            vehicles_count: 15,
            features_range: Some(vec![
                (Feature::X, [-100.0, 100.0]),
                (Feature::Y, [-100.0, 100.0]),
                (Feature::Vx, [-20.0, 20.0]),
                (Feature::Vy, [-20.0, 20.0]),
            ]),
            absolute: true,
            ..KinematicsConfig::default()
        }
    }

    /// Length of the output buffer: rows × columns.
    pub fn len(&self) -> usize {
        self.vehicles_count * self.features.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn validate(&self) -> Result<(), ObservationConfigError> {
        let err = |field, expected: &str| {
            Err(ObservationConfigError {
                field,
                expected: expected.to_string(),
            })
        };
        if self.features.is_empty() {
            return err("features", "at least one feature");
        }
        if self.features.contains(&Feature::OnRoad) {
            return err(
                "features",
                "vehicle features only (on_road is an OccupancyGrid layer)",
            );
        }
        if self.vehicles_count == 0 {
            return err("vehicles_count", "at least 1 (the observer's row)");
        }
        if self.perception_distance_m.is_nan() || self.perception_distance_m < 0.0 {
            return err("perception_distance_m", "a distance >= 0 m");
        }
        if let Some(ranges) = &self.features_range {
            for (f, [lo, hi]) in ranges {
                if !(lo.is_finite() && hi.is_finite() && lo != hi) {
                    return Err(ObservationConfigError {
                        field: "features_range",
                        expected: format!("finite, distinct [min, max] for {}", f.name()),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Reusable buffers of [`observe`].
#[derive(Debug, Clone, Default)]
pub struct ObservationScratch {
    /// (sort key, vehicle index) of the observed candidates.
    candidates: Vec<(f64, usize)>,
}

impl ObservationScratch {
    /// Buffers for scenes of up to `vehicles` vehicles (no allocation below that).
    pub fn with_capacity(vehicles: usize) -> Self {
        ObservationScratch {
            candidates: Vec::with_capacity(vehicles),
        }
    }
}

/// Feature value of `v` before normalisation; `with_intentions` gives cos_d, sin_d.
pub(crate) fn feature_value(
    f: Feature,
    v: &Vehicle,
    network: &RoadNetwork,
    with_intentions: bool,
) -> f64 {
    match f {
        Feature::Presence => 1.0,
        Feature::X => v.position.x,
        Feature::Y => v.position.y,
        Feature::Vx => v.velocity().x,
        Feature::Vy => v.velocity().y,
        Feature::Heading => v.heading,
        Feature::CosH => v.direction().x,
        Feature::SinH => v.direction().y,
        Feature::CosD | Feature::SinD => {
            if !with_intentions {
                return 0.0;
            }
            let d = destination_direction(v, network);
            if f == Feature::CosD {
                d.x
            } else {
                d.y
            }
        }
        Feature::LongOff | Feature::LatOff | Feature::AngOff => {
            let lane = network.lane(v.lane_index);
            let (s, r) = lane.local_coordinates(v.position);
            match f {
                Feature::LongOff => s,
                Feature::LatOff => r,
                _ => wrap_to_pi(v.heading - lane.heading_at(s)),
            }
        }
        // No vehicle has this key; validated configs never ask for it.
        Feature::OnRoad => f64::NAN,
    }
}

/// Unit vector from the position to the end of the last lane of the route (id None → 0);
/// zero without a route or at the destination.
pub fn destination_direction(v: &Vehicle, network: &RoadNetwork) -> Vec2 {
    let Some(last) = v.route.last() else {
        return Vec2::ZERO;
    };
    let index = LaneIndex::new(last.from, last.to, last.id.unwrap_or(0));
    let Some(lane) = network.get_lane(index) else {
        return Vec2::ZERO;
    };
    let d = lane.position(lane.length_m, 0.0) - v.position;
    if d.x != 0.0 || d.y != 0.0 {
        let n = d.norm();
        Vec2::new(d.x / n, d.y / n)
    } else {
        Vec2::ZERO
    }
}

/// The normalisation range of feature `f`, if it has one.
fn range_of(
    config: &KinematicsConfig,
    f: Feature,
    network: &RoadNetwork,
    observer: &Vehicle,
) -> Option<[f64; 2]> {
    match &config.features_range {
        Some(ranges) => ranges.iter().find(|(g, _)| *g == f).map(|(_, r)| *r),
        None => {
            const MAX_SPEED_MPS: f64 = 40.0;
            let lanes =
                network.lanes_count(observer.lane_index.from, observer.lane_index.to) as f64;
            match f {
                Feature::X => Some([-5.0 * MAX_SPEED_MPS, 5.0 * MAX_SPEED_MPS]),
                Feature::Y => Some([-DEFAULT_LANE_WIDTH_M * lanes, DEFAULT_LANE_WIDTH_M * lanes]),
                Feature::Vx | Feature::Vy => Some([-2.0 * MAX_SPEED_MPS, 2.0 * MAX_SPEED_MPS]),
                _ => None,
            }
        }
    }
}

/// Stable insertion sort by key (allocation-free; the candidate lists are short).
fn stable_sort_by_key(items: &mut [(f64, usize)]) {
    for i in 1..items.len() {
        let mut j = i;
        while j > 0 && items[j - 1].0 > items[j].0 {
            items.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Select the observed vehicles into `scratch.candidates` (indices in order).
fn select(
    config: &KinematicsConfig,
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    quirks: &Quirks,
    scratch: &mut ObservationScratch,
) {
    let ego = &vehicles[observer];
    let lane = network.lane(ego.lane_index);
    let s_ego = lane.local_coordinates(ego.position).0;
    let direction = ego.direction();
    let cands = &mut scratch.candidates;
    cands.clear();
    for (k, v) in vehicles.iter().enumerate() {
        if k == observer {
            continue;
        }
        let offset = v.position - ego.position;
        let distance = offset.norm();
        // NaN distances are never observed (highway-env's `<` is false for them).
        if distance.partial_cmp(&config.perception_distance_m) != Some(std::cmp::Ordering::Less) {
            continue;
        }
        let (ahead, key) = if quirks.observation_lane_axis_order {
            let d = lane.local_coordinates(v.position).0 - s_ego;
            (d, d.abs())
        } else {
            (direction.dot(offset), distance)
        };
        if !config.see_behind
            && ahead.partial_cmp(&-BEHIND_CUT_M) != Some(std::cmp::Ordering::Greater)
        {
            continue;
        }
        cands.push((key, k));
    }
    if config.order == ObservationOrder::Sorted {
        stable_sort_by_key(cands);
    }
    cands.truncate(config.vehicles_count.saturating_sub(1));
}

/// Write the observation of `vehicles[observer]` into `out` (length
/// [`KinematicsConfig::len`]); returns the number of vehicle rows (observer included).
///
/// # Panics
/// If `out` has the wrong length or `observer` is out of range (programming errors).
pub fn observe(
    config: &KinematicsConfig,
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    quirks: &Quirks,
    scratch: &mut ObservationScratch,
    out: &mut [f32],
) -> usize {
    assert_eq!(out.len(), config.len(), "observation buffer length");
    assert!(observer < vehicles.len(), "observer index out of range");
    select(config, network, vehicles, observer, quirks, scratch);
    let ego = &vehicles[observer];
    let columns = config.features.len();
    let rows = 1 + scratch.candidates.len();
    out.fill(0.0);
    for row in 0..rows {
        let (v, is_ego) = if row == 0 {
            (ego, true)
        } else {
            (&vehicles[scratch.candidates[row - 1].1], false)
        };
        let with_intentions = is_ego || config.observe_intentions;
        for (c, &f) in config.features.iter().enumerate() {
            let mut value = feature_value(f, v, network, with_intentions);
            if !is_ego && !config.absolute && f.is_relative() {
                value -= feature_value(f, ego, network, true);
            }
            if config.normalize {
                if let Some(range) = range_of(config, f, network, ego) {
                    value = lmap(value, range, [-1.0, 1.0]);
                    if config.clip {
                        value = value.clamp(-1.0, 1.0);
                    }
                }
            }
            out[row * columns + c] = value as f32;
        }
    }
    rows
}

/// The indices of the vehicles [`observe`] puts in rows 1.. (for tests and debugging).
pub fn observed_indices(
    config: &KinematicsConfig,
    network: &RoadNetwork,
    vehicles: &[Vehicle],
    observer: usize,
    quirks: &Quirks,
    scratch: &mut ObservationScratch,
) -> Vec<usize> {
    select(config, network, vehicles, observer, quirks, scratch);
    scratch.candidates.iter().map(|&(_, k)| k).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::test_scene::car;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn insertion_sort_is_the_stable_sort(keys in prop::collection::vec(0u8..6, 0..40)) {
            let mut items: Vec<(f64, usize)> = keys.iter().enumerate().map(|(i, &k)| (f64::from(k), i)).collect();
            let mut want = items.clone();
            want.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
            stable_sort_by_key(&mut items);
            prop_assert_eq!(items, want);
        }
    }

    #[test]
    fn rows_padding_relative_and_cut() {
        let net = RoadNetwork::intersection(1);
        let up = -std::f64::consts::FRAC_PI_2;
        let vehicles = vec![
            car(&net, 0, 2.0, 30.0, up, 8.0),  // 20 m ahead of the ego
            car(&net, 1, 2.0, 62.0, up, 8.0),  // 12 m behind: cut
            car(&net, 2, 2.0, 55.0, up, 8.0),  // 5 m behind: kept
            car(&net, 3, 2.0, 50.0, up, 10.0), // the ego
            car(&net, 4, 2.0, 300.0, up, 8.0), // beyond 200 m
        ];
        let mut config = KinematicsConfig::intersection();
        config.vehicles_count = 4;
        let mut scratch = ObservationScratch::default();
        let quirks = Quirks::highway_env_1_12();
        assert_eq!(
            observed_indices(&config, &net, &vehicles, 3, &quirks, &mut scratch),
            vec![2, 0]
        );
        let mut out = vec![9.0f32; config.len()];
        let rows = observe(&config, &net, &vehicles, 3, &quirks, &mut scratch, &mut out);
        assert_eq!(rows, 3);
        // Ego row: presence, x/100, y/100, vx/20, vy/20, cos, sin.
        assert_eq!(out[0], 1.0);
        assert!((out[2] - 0.5).abs() < 1e-7 && (out[4] + 0.5).abs() < 1e-7);
        assert!(out[3 * 7..].iter().all(|&x| x == 0.0), "padding row");
        // Relative, raw: the kept vehicle 5 m behind.
        config.absolute = false;
        config.normalize = false;
        observe(&config, &net, &vehicles, 3, &quirks, &mut scratch, &mut out);
        assert!(
            (out[7 + 2] - 5.0).abs() < 1e-6,
            "y relative to the ego: {}",
            out[9]
        );
        assert!(
            (out[7 + 4] - 2.0).abs() < 1e-6,
            "vy relative: ego −10, other −8"
        );
        assert!((out[2] - 50.0).abs() < 1e-6, "the ego row stays absolute");
        // see_behind keeps the vehicle 12 m behind.
        config.see_behind = true;
        assert_eq!(
            observed_indices(&config, &net, &vehicles, 3, &quirks, &mut scratch),
            vec![2, 1, 0]
        );
        // Default ranges without features_range: x ±200.
        config.features_range = None;
        config.normalize = true;
        config.absolute = true;
        observe(&config, &net, &vehicles, 3, &quirks, &mut scratch, &mut out);
        assert!((out[1] - 0.01).abs() < 1e-7);
    }

    #[test]
    fn features_by_name_and_validation() {
        for f in Feature::ALL {
            assert_eq!(Feature::from_name(f.name()), Some(f));
        }
        assert_eq!(Feature::from_name("speed"), None);
        KinematicsConfig::intersection().validate().unwrap();
        let bad = KinematicsConfig {
            vehicles_count: 0,
            ..KinematicsConfig::intersection()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("vehicles_count"));
        let bad = KinematicsConfig {
            features_range: Some(vec![(Feature::X, [1.0, 1.0])]),
            ..KinematicsConfig::intersection()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("x"));
        // highway-env's Kinematics fails with a KeyError on on_road.
        let mut bad = KinematicsConfig::intersection();
        bad.features.push(Feature::OnRoad);
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("features: vehicle features only"));
    }
}
