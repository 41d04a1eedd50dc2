//! Drivers: anything that picks the ego's meta-action. Learned policies, the rule-based
//! reference driver and the random driver all implement [`Driver`], so every evaluation
//! can show them side by side.

use crate::env::{TaskEnv, NUM_ACTIONS};
use crate::spawn::{goal_movement, Movement};
use cppo_sim::road::network::{LaneIndex, RoadNetwork};
use cppo_sim::vehicle::controller::MetaAction;
use cppo_sim::vehicle::Vehicle;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// Picks the ego's action from the environment (full state) and its observation.
pub trait Driver {
    /// Called at every reset with the episode's seed (for drivers with randomness).
    fn reset(&mut self, _seed: u64) {}
    /// The action (0..5) for the current state.
    fn act(&mut self, env: &TaskEnv, obs: &[f32]) -> u32;
    fn name(&self) -> String;
}

/// Uniformly random actions.
#[derive(Debug, Clone)]
pub struct RandomDriver {
    rng: Pcg64Mcg,
}

impl RandomDriver {
    pub fn new() -> Self {
        RandomDriver {
            rng: Pcg64Mcg::seed_from_u64(0),
        }
    }
}

impl Default for RandomDriver {
    fn default() -> Self {
        Self::new()
    }
}

impl Driver for RandomDriver {
    fn reset(&mut self, seed: u64) {
        // A stream of its own, so that the driver never perturbs the scenario draws.
        self.rng = Pcg64Mcg::seed_from_u64(seed ^ 0x5EED_D21E_u64);
    }

    fn act(&mut self, _env: &TaskEnv, _obs: &[f32]) -> u32 {
        self.rng.gen_range(0..NUM_ACTIONS as u32)
    }

    fn name(&self) -> String {
        "random".into()
    }
}

/// Parameters of the rule-based driver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RuleDriverParams {
    /// Safety margin (s): go only if no other vehicle's box occupancy window comes within
    /// this of the ego's. Default 1.5.
    pub time_gap_s: f64,
    /// Distance before the stop line (m) from which the driver checks for conflicts.
    /// Default 35.
    pub decision_distance_m: f64,
    /// Distance before the stop line (m) under which a waiting ego stops (target 0) rather
    /// than creeping. Default 14.
    pub stop_distance_m: f64,
    /// Lowest speed assumed for the ego's time to reach and clear the box (m/s). Default 7.
    pub clearing_speed_mps: f64,
    /// Length added to the ego's path through the box (m). Default 6.
    pub clearing_margin_m: f64,
    /// A vehicle within this distance ahead of the ego (m) makes it slow down. Default 10.
    pub follow_distance_m: f64,
}

impl Default for RuleDriverParams {
    fn default() -> Self {
        RuleDriverParams {
            time_gap_s: 1.5,
            decision_distance_m: 35.0,
            stop_distance_m: 14.0,
            clearing_speed_mps: 7.0,
            clearing_margin_m: 6.0,
            follow_distance_m: 10.0,
        }
    }
}

/// Path length through the box assumed for other vehicles (m): about the longest
/// movement (a left turn, 27 m, or straight, 30 m) plus a body length.
const BOX_PATH_M: f64 = 35.0;
/// A vehicle slower than this on its approach is taken to be waiting at its line (m/s).
const WAITING_SPEED_MPS: f64 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Segment {
    Approach,
    Junction,
    Exit,
    Unknown,
}

/// The rule-based reference driver: keep (or reach) the lane the movement needs, creep
/// towards the stop line, cross when no conflicting vehicle reaches the box within the time
/// needed to clear it plus a gap, follow at a distance, and reach the goal lane on the exit.
#[derive(Debug, Clone, Default)]
pub struct RuleDriver {
    pub params: RuleDriverParams,
}

fn segment(network: &RoadNetwork, li: LaneIndex) -> Segment {
    let from = network.node_name(li.from);
    let to = network.node_name(li.to);
    if from.starts_with('o') && to.starts_with("ir") {
        Segment::Approach
    } else if from.starts_with("ir") {
        Segment::Junction
    } else if network.is_exit_lane(li) {
        Segment::Exit
    } else {
        Segment::Unknown
    }
}

fn arm_of(name: &str) -> Option<u8> {
    name.chars()
        .last()
        .and_then(|c| c.to_digit(10))
        .map(|d| d as u8)
}

impl RuleDriver {
    pub fn new(params: RuleDriverParams) -> Self {
        RuleDriver { params }
    }

    /// The time window (s from now) during which `v` occupies the box: `None` once it
    /// has passed it, is on the ego's own arm, or is crashed (a crashed vehicle is a
    /// static obstacle, handled by the follow test).
    fn box_window(network: &RoadNetwork, v: &Vehicle) -> Option<(f64, f64)> {
        if v.crashed {
            return None;
        }
        let li = v.lane_index;
        let lane = network.lane(li);
        let s = lane.local_coordinates(v.position).0;
        let speed = v.speed.max(0.5);
        match segment(network, li) {
            Segment::Approach => {
                if arm_of(network.node_name(li.from)) == Some(0) {
                    return None;
                }
                if v.speed < WAITING_SPEED_MPS {
                    // Waiting at its line (usually yielding to the ego): the regulation
                    // keeps it there while the ego's path conflicts with its own.
                    return None;
                }
                let t_in = (lane.length_m - s).max(0.0) / speed;
                Some((t_in, t_in + BOX_PATH_M / speed))
            }
            Segment::Junction => Some((0.0, (lane.length_m - s).max(0.0) / speed)),
            _ => None,
        }
    }

    fn speed_action(ego: &Vehicle, desired_index: usize) -> u32 {
        let current = cppo_sim::vehicle::controller::speed_to_index(&ego.target_speeds, ego.speed);
        let target = ego.speed_index;
        if desired_index > target || (desired_index > current && desired_index >= target) {
            MetaAction::Faster.index() as u32
        } else if desired_index < target {
            MetaAction::Slower.index() as u32
        } else {
            MetaAction::Idle.index() as u32
        }
    }

    /// Whether another vehicle is close ahead of the ego (in its heading direction).
    fn blocked_ahead(&self, env: &TaskEnv, ego: &Vehicle) -> bool {
        let dir = ego.direction();
        env.world().vehicles.iter().any(|v| {
            if v.id == ego.id {
                return false;
            }
            let d = v.position - ego.position;
            let ahead = d.dot(dir);
            let lateral = (d.x * dir.y - d.y * dir.x).abs();
            ahead > 0.0 && ahead < self.params.follow_distance_m && lateral < 2.5
        })
    }
}

impl Driver for RuleDriver {
    fn act(&mut self, env: &TaskEnv, _obs: &[f32]) -> u32 {
        let p = self.params;
        let network = &env.world().network;
        let ego = env.ego();
        let goal = env.goal();
        let top = ego.target_speeds.len() - 1;
        let movement = goal_movement(goal.exit);
        let li = ego.lane_index;
        match segment(network, li) {
            Segment::Approach => {
                let lane = network.lane(li);
                let d_line = lane.length_m - lane.local_coordinates(ego.position).0;
                let n_lanes = network.lanes_count(li.from, li.to) as u8;
                let wanted_lane = match movement {
                    Movement::Left => 0,
                    Movement::Right => n_lanes.saturating_sub(1),
                    Movement::Straight => goal.lane.min(n_lanes.saturating_sub(1)),
                };
                let target_lane = ego.target_lane_index.id;
                if d_line > 12.0 && target_lane != wanted_lane && !self.blocked_ahead(env, ego) {
                    return if wanted_lane < target_lane {
                        MetaAction::LaneLeft.index() as u32
                    } else {
                        MetaAction::LaneRight.index() as u32
                    };
                }
                if self.blocked_ahead(env, ego) {
                    return Self::speed_action(ego, 0);
                }
                if d_line > p.decision_distance_m {
                    return Self::speed_action(ego, top);
                }
                let path_m = match movement {
                    Movement::Left => 27.0,
                    Movement::Straight => 30.0,
                    Movement::Right => 14.0,
                } + p.clearing_margin_m;
                // The ego's box window at (at least) the clearing speed.
                let v_ego = ego.speed.max(p.clearing_speed_mps);
                let t_in = d_line / v_ego;
                let t_out = t_in + path_m / v_ego;
                let conflict = env.world().vehicles.iter().any(|v| {
                    v.id != ego.id
                        && Self::box_window(network, v).is_some_and(|(a, b)| {
                            a < t_out + p.time_gap_s && b > t_in - p.time_gap_s
                        })
                });
                if !conflict {
                    Self::speed_action(ego, top)
                } else if d_line < p.stop_distance_m {
                    Self::speed_action(ego, 0)
                } else {
                    Self::speed_action(ego, 1.min(top))
                }
            }
            Segment::Junction => {
                if self.blocked_ahead(env, ego) {
                    Self::speed_action(ego, 0)
                } else {
                    Self::speed_action(ego, top)
                }
            }
            Segment::Exit => {
                let target_lane = ego.target_lane_index.id;
                if target_lane != goal.lane {
                    if goal.lane < target_lane {
                        MetaAction::LaneLeft.index() as u32
                    } else {
                        MetaAction::LaneRight.index() as u32
                    }
                } else {
                    Self::speed_action(ego, top)
                }
            }
            Segment::Unknown => MetaAction::Idle.index() as u32,
        }
    }

    fn name(&self) -> String {
        "rule".into()
    }
}
