//! Running whole episodes with a [`Driver`], and outcome rates over many of them.
//!
//! Episode k of an evaluation seeded with `seed` is reset with
//! `episode_seed(seed, EVAL_STREAM, k)`: a stream disjoint (with overwhelming probability)
//! from the training streams, which use env indices below 2^32. Episodes run in parallel;
//! the results are collected in episode order, so they do not depend on the thread count.

use crate::driver::Driver;
use crate::env::{EnvError, TaskEnv};
use crate::episode_stats::EpisodeStats;
use crate::outcome::Outcome;
use crate::seeding::episode_seed;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The env index reserved for evaluation streams in [`episode_seed`].
pub const EVAL_STREAM: u64 = 0xE7A1_0000_0000_0000;

/// Play one episode from `seed` to its end.
pub fn run_episode(
    env: &mut TaskEnv,
    driver: &mut dyn Driver,
    seed: u64,
) -> Result<EpisodeStats, EnvError> {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(seed, &mut obs)?;
    driver.reset(seed);
    let n_sv = env.world().vehicles.len() as u32 - 1;
    let mut ret = 0.0;
    loop {
        let action = driver.act(env, &obs);
        let info = env.step(action, &mut obs)?;
        ret += info.reward;
        if let Some(outcome) = info.outcome {
            return Ok(EpisodeStats {
                env_index: 0,
                seed,
                episode_return: ret,
                length: env.steps(),
                outcome,
                n_car: info.n_car,
                n_sv,
                time_s: info.time_s,
            });
        }
    }
}

/// Outcome counts and rates of a set of episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutcomeSummary {
    pub episodes: usize,
    pub success: usize,
    pub collision: usize,
    pub timeout: usize,
    pub offroad: usize,
    /// Mean episode time of the successful episodes (s), None without success.
    pub mean_time_to_goal_s: Option<f64>,
    pub mean_return: f64,
}

impl OutcomeSummary {
    pub fn from_episodes(eps: &[EpisodeStats]) -> OutcomeSummary {
        let count = |o: Outcome| eps.iter().filter(|e| e.outcome == o).count();
        let succ: Vec<f64> = eps
            .iter()
            .filter(|e| e.outcome == Outcome::Success)
            .map(|e| e.time_s)
            .collect();
        OutcomeSummary {
            episodes: eps.len(),
            success: count(Outcome::Success),
            collision: count(Outcome::Collision),
            timeout: count(Outcome::Timeout),
            offroad: count(Outcome::Offroad),
            mean_time_to_goal_s: (!succ.is_empty())
                .then(|| succ.iter().sum::<f64>() / succ.len() as f64),
            mean_return: if eps.is_empty() {
                0.0
            } else {
                eps.iter().map(|e| e.episode_return).sum::<f64>() / eps.len() as f64
            },
        }
    }

    /// Rate of an outcome in percent (0 without episodes).
    pub fn percent(&self, o: Outcome) -> f64 {
        if self.episodes == 0 {
            return 0.0;
        }
        let n = match o {
            Outcome::Success => self.success,
            Outcome::Collision => self.collision,
            Outcome::Timeout => self.timeout,
            Outcome::Offroad => self.offroad,
        };
        100.0 * n as f64 / self.episodes as f64
    }
}

/// 95 % Wilson score interval (in percent) of `k` successes out of `n` trials; (0, 0)
/// without trials. `z` = 1.959964 for 95 %.
pub fn wilson_interval_pct(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 0.0);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = Z * Z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = Z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    // The interval always holds the rate itself: at k = 0 or k = n the closed form rounds a
    // few ulps off (an upper bound of 99.99999999999999 % for 30 of 30, a lower bound of
    // 6.9e-16 % for 0 of 30), so those ends are the exact 0 and 100.
    let rate = 100.0 * p;
    let lo = if k == 0 {
        0.0
    } else {
        (100.0 * (centre - half)).min(rate)
    };
    let hi = if k == n {
        100.0
    } else {
        (100.0 * (centre + half)).max(rate)
    };
    (lo.max(0.0), hi.min(100.0))
}

/// Play `episodes` episodes on copies of `env` with fresh drivers from `make_driver`, with exactly `n_sv`
/// surrounding vehicles (or the config's count when `None`).
pub fn evaluate<D: Driver>(
    env: &TaskEnv,
    make_driver: impl Fn() -> D + Sync,
    n_sv: Option<u32>,
    episodes: usize,
    seed: u64,
) -> Result<Vec<EpisodeStats>, EnvError> {
    let eps = evaluate_with_traffic_crashes(env, make_driver, n_sv, episodes, seed)?;
    Ok(eps.into_iter().map(|(e, _)| e).collect())
}

/// [`evaluate`], each episode with the number of surrounding vehicles that crashed into
/// each other ([`TaskEnv::surrounding_crashes`]): highway-env's regulation lets them, the
/// `first_come_first_served` yielding rule should not.
pub fn evaluate_with_traffic_crashes<D: Driver>(
    env: &TaskEnv,
    make_driver: impl Fn() -> D + Sync,
    n_sv: Option<u32>,
    episodes: usize,
    seed: u64,
) -> Result<Vec<(EpisodeStats, usize)>, EnvError> {
    let mut template = env.clone();
    template.set_vehicle_count(n_sv);
    (0..episodes)
        .into_par_iter()
        .map_init(
            || (template.clone(), make_driver()),
            |(env, driver), k| {
                let stats = run_episode(env, driver, episode_seed(seed, EVAL_STREAM, k as u64))?;
                Ok((stats, env.surrounding_crashes()))
            },
        )
        .collect()
}

/// Share of `episodes` (%) in which surrounding vehicles crashed into each other.
pub fn traffic_crash_percent(episodes: &[(EpisodeStats, usize)]) -> f64 {
    if episodes.is_empty() {
        return 0.0;
    }
    let crashed = episodes.iter().filter(|(_, n)| *n > 0).count();
    100.0 * crashed as f64 / episodes.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TaskConfig;
    use crate::driver::{RandomDriver, RuleDriver};

    #[test]
    fn evaluation_is_deterministic_and_rates_sum_to_100() {
        let env = TaskEnv::new(TaskConfig::default()).unwrap();
        let a = evaluate(&env, RuleDriver::default, Some(3), 24, 5).unwrap();
        let b = evaluate(&env, RuleDriver::default, Some(3), 24, 5).unwrap();
        assert_eq!(a, b);
        let s = OutcomeSummary::from_episodes(&a);
        let total: f64 = Outcome::ALL.iter().map(|&o| s.percent(o)).sum();
        assert!((total - 100.0).abs() < 1e-9);
        assert!(a.iter().all(|e| e.n_sv == 3));
    }

    /// The bug: with highway-env's regulation two surrounding vehicles crash into each
    /// other in the box (about 15 % of episodes at N_sv = 6); first-come-first-served
    /// reservation of the box prevents it, and changes nothing else when it is off.
    #[test]
    fn regression_two_surrounding_vehicles_crashing_in_the_box() {
        use crate::config::YieldingRule;
        let count = |yielding| {
            let mut cfg = TaskConfig::default();
            cfg.traffic.yielding = yielding;
            let env = TaskEnv::new(cfg).unwrap();
            let eps =
                evaluate_with_traffic_crashes(&env, RuleDriver::default, Some(8), 60, 3).unwrap();
            eps.iter().filter(|(_, n)| *n > 0).count()
        };
        let stock = count(YieldingRule::HighwayEnv);
        assert!(stock > 0, "highway-env's regulation lets traffic crash");
        assert_eq!(count(YieldingRule::FirstComeFirstServed), 0);
        let env = TaskEnv::new(TaskConfig::default()).unwrap();
        let plain = evaluate(&env, RuleDriver::default, Some(8), 60, 3).unwrap();
        let with =
            evaluate_with_traffic_crashes(&env, RuleDriver::default, Some(8), 60, 3).unwrap();
        assert_eq!(plain, with.into_iter().map(|(e, _)| e).collect::<Vec<_>>());
    }

    #[test]
    fn wilson_interval_of_all_or_nothing_has_exact_ends() {
        for n in 1..500 {
            let (lo, hi) = wilson_interval_pct(n, n);
            assert_eq!(hi, 100.0, "{n} of {n}");
            assert!(lo < 100.0);
            let (lo, hi) = wilson_interval_pct(0, n);
            assert_eq!(lo, 0.0, "0 of {n}");
            assert!(hi > 0.0);
            for k in 0..=n.min(20) {
                let (lo, hi) = wilson_interval_pct(k, n);
                let rate = 100.0 * k as f64 / n as f64;
                assert!(lo <= rate && rate <= hi, "{k} of {n}: {lo} {rate} {hi}");
            }
        }
    }

    #[test]
    fn wilson_interval_matches_published_values() {
        // 8 of 10: (49.0 %, 94.3 %); 0 of 200: (0, 1.88 %); 200 of 200: (98.12 %, 100 %).
        let (lo, hi) = wilson_interval_pct(8, 10);
        assert!(
            (lo - 49.02).abs() < 0.01 && (hi - 94.33).abs() < 0.01,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval_pct(0, 200);
        assert!(lo.abs() < 1e-9 && (hi - 1.884).abs() < 0.01, "{lo} {hi}");
        let (lo, hi) = wilson_interval_pct(200, 200);
        assert!(
            (lo - 98.116).abs() < 0.01 && (hi - 100.0).abs() < 1e-9,
            "{lo} {hi}"
        );
        assert_eq!(wilson_interval_pct(0, 0), (0.0, 0.0));
    }

    #[test]
    fn rule_driver_beats_random_driver() {
        let env = TaskEnv::new(TaskConfig::default()).unwrap();
        let rule = OutcomeSummary::from_episodes(
            &evaluate(&env, RuleDriver::default, Some(2), 60, 1).unwrap(),
        );
        let random = OutcomeSummary::from_episodes(
            &evaluate(&env, RandomDriver::new, Some(2), 60, 1).unwrap(),
        );
        assert!(
            rule.success > random.success,
            "rule {rule:?} random {random:?}"
        );
    }
}
