//! The reward, as named terms weighted by config.
//!
//! The paper (section III-C) defines
//! r = r_succ(T, N_car) + r_colli(v, N_car) + r_TO + r_OfR + r_LC + r_l,
//! plus a density-dependent speed term ("when there are few vehicles on the road,
//! acceleration is rewarded, and vice versa"), but gives no constants. Ours, with the
//! weights of [`RewardConfig`] (defaults in brackets):
//!
//! | term | formula | why |
//! |---|---|---|
//! | `success` r_succ | on success: max(success_min, success + success_per_car·N_car − success_per_s·T) [1.0, 0.1, 0.02, 0.5] | finishing sooner and in denser traffic pays more, as the paper's remark says; the floor keeps a slow success better than any failure |
//! | `collision` r_colli | on collision: −(collision + collision_per_mps·v + collision_per_car·N_car) [2.0, 1.0, 0.5] | a crash at 9 m/s costs ~12, at walking pace ~3: far more than a delayed success, and braking pays even when the crash cannot be avoided |
//! | `timeout` r_TO | on time-out: −timeout [1.0] | waiting forever is a failure, but milder than a crash |
//! | `offroad` r_OfR | on leaving the road: −offroad [5.0] | leaving the road is as bad as a slow crash (against −1 over 3 training seeds: 96.2 vs 95.0 % success at N_sv = 6, off-road 0.3 vs 0.5 % over N_sv = 0..6) |
//! | `lane_change` r_LC | per LANE_LEFT / LANE_RIGHT decision: −lane_change [0] | free: a left turn from the kerb lane needs one, and nothing should discourage it |
//! | `survival` r_l | per decision that does not end in a failure: +survival [0] | off: it paid for waiting forever |
//! | `speed` | per decision: speed·ρ·clip(v / speed_ref, 0, 1), ρ = clip(1 − n / dense_traffic_vehicles, −1, 1) with n the vehicles now in the central area [0.05, 9 m/s, 6] | speed is rewarded on an empty box and penalised only when it is crowded |
//!
//! With the paper's discount 0.9 per decision (1 Hz decisions by default) only the next ~10
//! decisions matter, so the terminal terms are sized to dominate the per-decision ones
//! (0.05 per decision at most). docs/EXPERIMENTS.md gives the runs behind these weights.
//!
//! N_car is the largest number of surrounding vehicles seen inside the central area (the
//! box enlarged by `central_area_margin_m`) so far in the episode.
//!
//! The `highway_env` kind reproduces highway-env's intersection reward instead:
//! R = −5·crashed + clip((v − 7)/2, 0, 1) + arrived, replaced by 1 when arrived, times on_road
//! (reported as `collision`, `speed` and `success`).

use crate::config::{RewardConfig, RewardKind};
use crate::outcome::Outcome;
use serde::{Deserialize, Serialize};

/// The reward of one decision, term by term.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    pub success: f64,
    pub collision: f64,
    pub timeout: f64,
    pub offroad: f64,
    pub lane_change: f64,
    pub survival: f64,
    pub speed: f64,
}

impl RewardTerms {
    pub const NAMES: [&'static str; 7] = [
        "success",
        "collision",
        "timeout",
        "offroad",
        "lane_change",
        "survival",
        "speed",
    ];

    /// The scalar reward: the sum of the terms.
    pub fn total(&self) -> f64 {
        self.success
            + self.collision
            + self.timeout
            + self.offroad
            + self.lane_change
            + self.survival
            + self.speed
    }

    pub fn as_array(&self) -> [f64; 7] {
        [
            self.success,
            self.collision,
            self.timeout,
            self.offroad,
            self.lane_change,
            self.survival,
            self.speed,
        ]
    }
}

/// What the reward of one decision depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs {
    /// The outcome if this decision ended the episode.
    pub outcome: Option<Outcome>,
    /// Episode time after this decision (s).
    pub time_s: f64,
    /// N_car so far.
    pub n_car: u32,
    /// Surrounding vehicles in the central area now.
    pub n_central_now: u32,
    /// Ego speed after the decision (m/s).
    pub ego_speed_mps: f64,
    /// Whether the decision was LANE_LEFT or LANE_RIGHT.
    pub lane_change_action: bool,
    /// highway-env's reward only: ego crashed, arrived on any exit, on the road.
    pub crashed: bool,
    pub arrived_any_exit: bool,
    pub on_road: bool,
}

/// The reward terms of one decision.
pub fn reward(cfg: &RewardConfig, x: &RewardInputs) -> RewardTerms {
    match cfg.kind {
        RewardKind::Cppo => cppo_reward(cfg, x),
        RewardKind::HighwayEnv => highway_env_reward(x),
    }
}

fn cppo_reward(cfg: &RewardConfig, x: &RewardInputs) -> RewardTerms {
    let n_car = x.n_car as f64;
    let mut t = RewardTerms::default();
    match x.outcome {
        Some(Outcome::Success) => {
            t.success = (cfg.success + cfg.success_per_car * n_car - cfg.success_per_s * x.time_s)
                .max(cfg.success_min);
        }
        Some(Outcome::Collision) => {
            t.collision = -(cfg.collision
                + cfg.collision_per_mps * x.ego_speed_mps.abs()
                + cfg.collision_per_car * n_car);
        }
        Some(Outcome::Timeout) => t.timeout = -cfg.timeout,
        Some(Outcome::Offroad) => t.offroad = -cfg.offroad,
        None => {}
    }
    if x.lane_change_action {
        t.lane_change = -cfg.lane_change;
    }
    if !matches!(x.outcome, Some(Outcome::Collision) | Some(Outcome::Offroad)) {
        t.survival = cfg.survival;
    }
    let density = (1.0 - x.n_central_now as f64 / cfg.dense_traffic_vehicles).clamp(-1.0, 1.0);
    let speed_fraction = (x.ego_speed_mps / cfg.speed_ref_mps).clamp(0.0, 1.0);
    t.speed = cfg.speed * density * speed_fraction;
    t
}

/// highway-env 1.12.1 `IntersectionEnv._reward` for one controlled vehicle.
fn highway_env_reward(x: &RewardInputs) -> RewardTerms {
    const COLLISION_REWARD: f64 = -5.0;
    const HIGH_SPEED_REWARD: f64 = 1.0;
    const ARRIVED_REWARD: f64 = 1.0;
    const SPEED_RANGE_MPS: [f64; 2] = [7.0, 9.0];
    let high_speed = ((x.ego_speed_mps - SPEED_RANGE_MPS[0])
        / (SPEED_RANGE_MPS[1] - SPEED_RANGE_MPS[0]))
        .clamp(0.0, 1.0);
    let on_road = if x.on_road { 1.0 } else { 0.0 };
    let mut t = RewardTerms::default();
    if x.arrived_any_exit {
        t.success = ARRIVED_REWARD * on_road;
    } else {
        t.collision = COLLISION_REWARD * (x.crashed as u8 as f64) * on_road;
        t.speed = HIGH_SPEED_REWARD * high_speed * on_road;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> RewardInputs {
        RewardInputs {
            outcome: None,
            time_s: 5.0,
            n_car: 2,
            n_central_now: 0,
            ego_speed_mps: 9.0,
            lane_change_action: false,
            crashed: false,
            arrived_any_exit: false,
            on_road: true,
        }
    }

    #[test]
    fn success_grows_with_traffic_and_shrinks_with_time() {
        let cfg = RewardConfig::default();
        let mut x = inputs();
        x.outcome = Some(Outcome::Success);
        let base = reward(&cfg, &x).success;
        x.n_car = 4;
        assert!(reward(&cfg, &x).success > base);
        x.n_car = 2;
        x.time_s = 15.0;
        assert!(reward(&cfg, &x).success < base);
        x.time_s = 1e6;
        assert_eq!(reward(&cfg, &x).success, cfg.success_min);
    }

    #[test]
    fn collision_penalty_grows_with_speed_and_traffic() {
        let cfg = RewardConfig::default();
        let mut x = inputs();
        x.outcome = Some(Outcome::Collision);
        let slow = {
            x.ego_speed_mps = 2.0;
            reward(&cfg, &x).collision
        };
        x.ego_speed_mps = 9.0;
        let fast = reward(&cfg, &x).collision;
        assert!(fast < slow && slow < 0.0);
        x.n_car = 5;
        assert!(reward(&cfg, &x).collision < fast);
        assert_eq!(reward(&cfg, &x).survival, 0.0);
    }

    #[test]
    fn speed_term_changes_sign_with_density() {
        let cfg = RewardConfig::default();
        let mut x = inputs();
        assert!(reward(&cfg, &x).speed > 0.0);
        x.n_central_now = (2.0 * cfg.dense_traffic_vehicles) as u32;
        assert!(reward(&cfg, &x).speed < 0.0);
        x.n_central_now = cfg.dense_traffic_vehicles as u32;
        assert_eq!(reward(&cfg, &x).speed, 0.0);
    }

    #[test]
    fn total_is_the_sum_of_terms() {
        let cfg = RewardConfig::default();
        let mut x = inputs();
        x.lane_change_action = true;
        x.outcome = Some(Outcome::Timeout);
        let t = reward(&cfg, &x);
        assert!((t.total() - t.as_array().iter().sum::<f64>()).abs() < 1e-15);
        assert_eq!(t.lane_change, -cfg.lane_change);
        assert_eq!(t.timeout, -cfg.timeout);
    }

    #[test]
    fn highway_env_reward_matches_its_formula() {
        let cfg = RewardConfig {
            kind: RewardKind::HighwayEnv,
            ..RewardConfig::default()
        };
        let mut x = inputs();
        x.ego_speed_mps = 8.0;
        assert!((reward(&cfg, &x).total() - 0.5).abs() < 1e-12);
        x.crashed = true;
        assert!((reward(&cfg, &x).total() - (-4.5)).abs() < 1e-12);
        x.arrived_any_exit = true;
        assert_eq!(reward(&cfg, &x).total(), 1.0);
        x.on_road = false;
        assert_eq!(reward(&cfg, &x).total(), 0.0);
    }
}
