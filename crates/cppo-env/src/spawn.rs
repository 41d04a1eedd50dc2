//! Where the ego and the surrounding vehicles start, as plain data.
//!
//! Every random draw of a reset happens here, in a fixed order, from the episode's own
//! generator, so an episode is a pure function of (config, seed):
//!
//! 1. ego: start lane (if random), start position s, start speed, goal exit, goal lane;
//! 2. N_sv (if a range);
//! 3. per surrounding vehicle: arm, movement, lane (straight only: drawn), speed, arrival
//!    offset, IDM δ; then up to [`MAX_PLACEMENT_TRIES`] re-draws of arm/movement/lane if
//!    its lane is full.
//!
//! Surrounding vehicles come from the west, north and east arms (and, when configured, the
//! south arm behind the ego). Lanes are consistent with the movement: left turns from lane
//! 0 (next to the median), right turns from the kerb lane N−1, straight on from any lane.
//! Each is placed on its approach so that, at its start speed, it would reach the stop line
//! `arrival_offset` seconds after the ego would at its own: the vehicles actually meet the
//! ego in the box rather than passing long before or after it.

use crate::config::{CountRange, Exit, LaneChoice, TaskConfig, YieldingRule};
use crate::observation::Goal;
use cppo_sim::road::conflict_zone::min_spawn_distance_m;
use cppo_sim::road::regulation::RegulationParams;
use cppo_sim::vehicle::{IdmParams, VehicleParams};
use rand::Rng;

/// Length of every approach road (m); the stop line is at s = this.
pub const APPROACH_LENGTH_M: f64 = 100.0;
/// Vehicles are never placed closer than this to the stop line (m), so none starts in the
/// box.
pub const MIN_DISTANCE_TO_STOP_LINE_M: f64 = 5.0;
/// Re-draws of arm / movement / lane for a vehicle whose lane has no free spot.
pub const MAX_PLACEMENT_TRIES: usize = 16;

/// A turning movement through the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Movement {
    Right,
    Straight,
    Left,
}

impl Movement {
    /// Exit arm reached from `arm` (0 south, 1 west, 2 north, 3 east; right-hand traffic in
    /// the y-down frame: right → arm − 1, straight → arm + 2, left → arm + 1).
    pub fn exit_arm(self, arm: u8) -> u8 {
        match self {
            Movement::Right => (arm + 3) % 4,
            Movement::Straight => (arm + 2) % 4,
            Movement::Left => (arm + 1) % 4,
        }
    }

    /// The movement from `arm` to `exit`.
    pub fn between(arm: u8, exit: u8) -> Option<Movement> {
        match (exit + 4 - arm) % 4 {
            3 => Some(Movement::Right),
            2 => Some(Movement::Straight),
            1 => Some(Movement::Left),
            _ => None,
        }
    }
}

/// The ego's start and goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoSpawn {
    /// Lane id on the south approach `o0 → ir0`.
    pub lane: u8,
    /// Longitudinal position on the approach (m).
    pub s_m: f64,
    pub speed_mps: f64,
    pub goal: Goal,
}

/// One surrounding vehicle's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleSpawn {
    /// Approach arm (0 south, 1 west, 2 north, 3 east).
    pub arm: u8,
    pub lane: u8,
    pub movement: Movement,
    /// Longitudinal position on the approach `o{arm} → ir{arm}` (m).
    pub s_m: f64,
    /// Start speed, also its IDM target speed (m/s).
    pub speed_mps: f64,
    /// IDM velocity exponent δ.
    pub delta: f64,
}

/// The full start of an episode.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scenario {
    pub ego: Option<EgoSpawn>,
    pub vehicles: Vec<VehicleSpawn>,
}

fn draw_lane(rng: &mut impl Rng, choice: LaneChoice, n_lanes: u8) -> u8 {
    match choice {
        LaneChoice::Fixed(l) => l,
        LaneChoice::Random(_) => rng.gen_range(0..n_lanes),
    }
}

fn draw_in(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    if r[0] == r[1] {
        // Still draw, so that the number of draws does not depend on the config values.
        let _: f64 = rng.gen();
        r[0]
    } else {
        rng.gen_range(r[0]..r[1])
    }
}

/// Draw the number of surrounding vehicles.
pub fn draw_count(rng: &mut impl Rng, count: CountRange) -> u32 {
    let (lo, hi) = count.bounds();
    if lo == hi {
        lo
    } else {
        rng.gen_range(lo..=hi)
    }
}

/// Draw the ego's start and goal.
pub fn draw_ego(rng: &mut impl Rng, cfg: &TaskConfig) -> EgoSpawn {
    let n = cfg.scenario.lanes_per_direction as u8;
    let e = &cfg.ego;
    let lane = draw_lane(rng, e.start_lane, n);
    let s_m = draw_in(rng, e.start_s_range_m);
    let speed_mps = draw_in(rng, e.start_speed_range_mps);
    let exit = e.goal_exits[rng.gen_range(0..e.goal_exits.len())];
    let goal_lane = draw_lane(rng, e.goal_lane, n);
    EgoSpawn {
        lane,
        s_m,
        speed_mps,
        goal: Goal {
            exit,
            lane: goal_lane,
        },
    }
}

/// Whether a vehicle at `s_m` on (arm, lane) keeps `min_spacing_m` from every placed one,
/// the ego included.
fn is_free(scn: &Scenario, arm: u8, lane: u8, s_m: f64, min_spacing_m: f64) -> bool {
    let ego_clash = scn
        .ego
        .is_some_and(|e| arm == 0 && e.lane == lane && (e.s_m - s_m).abs() < min_spacing_m);
    !ego_clash
        && scn
            .vehicles
            .iter()
            .all(|v| !(v.arm == arm && v.lane == lane && (v.s_m - s_m).abs() < min_spacing_m))
}

/// Nearest free spot to `s_m` on (arm, lane) within [0, max_s], searching outwards in
/// steps of the spacing; `None` if the lane is full.
fn free_spot(scn: &Scenario, arm: u8, lane: u8, s_m: f64, max_s: f64, spacing: f64) -> Option<f64> {
    let s_m = s_m.clamp(0.0, max_s);
    let steps = (APPROACH_LENGTH_M / spacing).ceil() as i32 + 1;
    for k in 0..=steps {
        for sign in [-1.0, 1.0] {
            let s = s_m + sign * k as f64 * spacing;
            if (0.0..=max_s).contains(&s) && is_free(scn, arm, lane, s, spacing) {
                return Some(s);
            }
            if k == 0 {
                break;
            }
        }
    }
    None
}

/// With the `first_come_first_served` yielding rule, how far before the box a surrounding
/// vehicle at `speed_mps` must start (m) for the rule to be able to stop it (0 with
/// highway-env's rule: the spawn is then unchanged). Only the limit of the placement
/// changes, not the random draws.
fn reservation_clearance_m(cfg: &TaskConfig, speed_mps: f64) -> f64 {
    if cfg.traffic.yielding != YieldingRule::FirstComeFirstServed {
        return 0.0;
    }
    let dt = 1.0 / f64::from(cfg.simulation.simulation_frequency_hz);
    let period_s = RegulationParams::default().period_steps(dt) as f64 * dt;
    min_spawn_distance_m(
        speed_mps,
        &IdmParams::INTERSECTION,
        VehicleParams::HIGHWAY_ENV.length_m,
        period_s,
    )
}

/// Draw a whole scenario: the ego, then `n_sv` surrounding vehicles (or a count drawn from
/// the config when `n_sv` is `None`).
pub fn draw_scenario(rng: &mut impl Rng, cfg: &TaskConfig, n_sv: Option<u32>, out: &mut Scenario) {
    out.vehicles.clear();
    let ego = draw_ego(rng, cfg);
    out.ego = Some(ego);
    let n_sv = n_sv.unwrap_or_else(|| draw_count(rng, cfg.traffic.vehicles));
    let t = &cfg.traffic;
    let n_lanes = cfg.scenario.lanes_per_direction as u8;
    let ego_time_to_line_s = (APPROACH_LENGTH_M - ego.s_m) / ego.speed_mps.max(1.0);
    let max_s = APPROACH_LENGTH_M - MIN_DISTANCE_TO_STOP_LINE_M;
    for _ in 0..n_sv {
        let speed_mps = draw_in(rng, t.speed_range_mps);
        let offset_s = draw_in(rng, t.arrival_offset_range_s);
        let delta = draw_in(rng, t.delta_range);
        for _try in 0..MAX_PLACEMENT_TRIES {
            let arms: &[u8] = if t.spawn_behind_ego {
                &[0, 1, 2, 3]
            } else {
                &[1, 2, 3]
            };
            let arm = arms[rng.gen_range(0..arms.len())];
            let movement =
                [Movement::Right, Movement::Straight, Movement::Left][rng.gen_range(0..3)];
            let lane = match movement {
                Movement::Left => 0,
                Movement::Right => n_lanes - 1,
                Movement::Straight => rng.gen_range(0..n_lanes),
            };
            let wanted_s = if arm == 0 {
                // Behind the ego: it follows, starting at least one spacing back.
                ego.s_m - t.min_spacing_m - (offset_s - t.arrival_offset_range_s[0]) * speed_mps
            } else {
                APPROACH_LENGTH_M - speed_mps * (ego_time_to_line_s + offset_s).max(0.5)
            };
            let limit = if arm == 0 {
                (ego.s_m - t.min_spacing_m).max(0.0)
            } else {
                max_s.min(APPROACH_LENGTH_M - reservation_clearance_m(cfg, speed_mps))
            };
            if let Some(s_m) = free_spot(out, arm, lane, wanted_s, limit, t.min_spacing_m) {
                out.vehicles.push(VehicleSpawn {
                    arm,
                    lane,
                    movement,
                    s_m,
                    speed_mps,
                    delta,
                });
                break;
            }
        }
    }
}

/// The exit arm of a goal.
pub fn goal_arm(goal: Goal) -> u8 {
    goal.exit.arm()
}

/// The goal exit as seen from the ego's south approach.
pub fn goal_movement(exit: Exit) -> Movement {
    Movement::between(0, exit.arm()).expect("goal exits are never the south arm")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn movements_map_arms_like_highway_env() {
        // From the south (0): right → east (3), straight → north (2), left → west (1).
        assert_eq!(Movement::Right.exit_arm(0), 3);
        assert_eq!(Movement::Straight.exit_arm(0), 2);
        assert_eq!(Movement::Left.exit_arm(0), 1);
        for arm in 0..4 {
            for m in [Movement::Right, Movement::Straight, Movement::Left] {
                assert_eq!(Movement::between(arm, m.exit_arm(arm)), Some(m));
            }
        }
        assert_eq!(goal_movement(Exit::West), Movement::Left);
    }

    #[test]
    fn scenario_is_a_pure_function_of_the_seed() {
        let cfg = TaskConfig::default();
        let mut a = Scenario::default();
        let mut b = Scenario::default();
        draw_scenario(&mut Pcg64Mcg::seed_from_u64(7), &cfg, Some(6), &mut a);
        draw_scenario(&mut Pcg64Mcg::seed_from_u64(7), &cfg, Some(6), &mut b);
        assert_eq!(a, b);
        draw_scenario(&mut Pcg64Mcg::seed_from_u64(8), &cfg, Some(6), &mut b);
        assert_ne!(a, b);
    }

    #[test]
    fn exact_count_with_consistent_lanes_and_spacing() {
        let cfg = TaskConfig::default();
        let mut scn = Scenario::default();
        for seed in 0..200 {
            for n in [0u32, 1, 4, 8, 12] {
                draw_scenario(&mut Pcg64Mcg::seed_from_u64(seed), &cfg, Some(n), &mut scn);
                assert_eq!(scn.vehicles.len(), n as usize, "seed {seed}");
                for (i, v) in scn.vehicles.iter().enumerate() {
                    assert!(v.arm != 0);
                    assert!((0.0..=95.0).contains(&v.s_m));
                    match v.movement {
                        Movement::Left => assert_eq!(v.lane, 0),
                        Movement::Right => assert_eq!(v.lane, 1),
                        Movement::Straight => assert!(v.lane < 2),
                    }
                    for w in &scn.vehicles[..i] {
                        if w.arm == v.arm && w.lane == v.lane {
                            assert!((w.s_m - v.s_m).abs() >= cfg.traffic.min_spacing_m - 1e-9);
                        }
                    }
                }
            }
        }
    }
}
