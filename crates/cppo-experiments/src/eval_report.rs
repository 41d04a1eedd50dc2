//! The report of an evaluation: outcome rates per surrounding-vehicle count with 95 % Wilson
//! intervals and the mean time to goal, and the episodes that did not end in success, as a
//! Markdown table, CSV and JSON. Both protocols build it from the episodes they played:
//! `evaluation.rs` (one driver per episode) and `batch_evaluation.rs` (batched inference).

use crate::error::ExperimentError;
use cppo_env::batched::EpisodeStats;
use cppo_env::evaluate::{wilson_interval_pct, OutcomeSummary};
use cppo_env::outcome::Outcome;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Outcome rates at one vehicle count. Rates are percentages of `episodes` and sum to 100.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    /// Surrounding vehicles N_sv.
    pub n_sv: u32,
    /// Episodes played.
    pub episodes: usize,
    /// Success rate (%).
    pub success: f64,
    /// Collision rate (%).
    pub collision: f64,
    /// Time-out rate (%).
    pub timeout: f64,
    /// Off-road rate (%).
    pub offroad: f64,
    /// 95 % Wilson interval of the success rate (%).
    pub success_ci: [f64; 2],
    /// 95 % Wilson interval of the collision rate (%).
    pub collision_ci: [f64; 2],
    /// 95 % Wilson interval of the time-out rate (%).
    pub timeout_ci: [f64; 2],
    /// 95 % Wilson interval of the off-road rate (%).
    pub offroad_ci: [f64; 2],
    /// Mean episode time of the successful episodes (s); `None` without success.
    pub mean_time_to_goal_s: Option<f64>,
    /// Mean undiscounted episode return.
    pub mean_return: f64,
}

impl EvalRow {
    /// The row of `summary` at `n_sv`.
    pub fn from_summary(n_sv: u32, s: &OutcomeSummary) -> EvalRow {
        let ci = |k: usize| {
            let (lo, hi) = wilson_interval_pct(k, s.episodes);
            [lo, hi]
        };
        EvalRow {
            n_sv,
            episodes: s.episodes,
            success: s.percent(Outcome::Success),
            collision: s.percent(Outcome::Collision),
            timeout: s.percent(Outcome::Timeout),
            offroad: s.percent(Outcome::Offroad),
            success_ci: ci(s.success),
            collision_ci: ci(s.collision),
            timeout_ci: ci(s.timeout),
            offroad_ci: ci(s.offroad),
            mean_time_to_goal_s: s.mean_time_to_goal_s,
            mean_return: s.mean_return,
        }
    }

    /// Episode counts per outcome (success, collision, time-out, off-road).
    pub fn counts(&self) -> [usize; 4] {
        [self.success, self.collision, self.timeout, self.offroad]
            .map(|p| (p * self.episodes as f64 / 100.0).round() as usize)
    }

    /// The four rates rounded to `decimals` so that they still sum to exactly 100
    /// (largest-remainder rounding), for display.
    pub fn rounded_rates(&self, decimals: u32) -> [f64; 4] {
        let scale = 10f64.powi(decimals as i32);
        let units = (100.0 * scale).round() as i64;
        let raw = [self.success, self.collision, self.timeout, self.offroad].map(|p| p * scale);
        let mut floor = raw.map(|r| r.floor() as i64);
        let mut left = units - floor.iter().sum::<i64>();
        let mut order: Vec<usize> = (0..4).collect();
        order.sort_by(|&a, &b| {
            (raw[b] - raw[b].floor())
                .partial_cmp(&(raw[a] - raw[a].floor()))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for &i in order.iter().cycle().take(4) {
            if left <= 0 {
                break;
            }
            floor[i] += 1;
            left -= 1;
        }
        floor.map(|f| f as f64 / scale)
    }
}

/// Evaluation of one driver at several vehicle counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Driver label (`rule`, `random`, or the policy directory).
    pub driver: String,
    /// Evaluation seed.
    pub seed: u64,
    /// One row per vehicle count, in the order asked.
    pub rows: Vec<EvalRow>,
    /// Every episode that did not end in success, in row then episode order: each can be
    /// replayed with `cppo render --policy ... --vehicles N_SV --seed SEED`.
    #[serde(default)]
    pub failures: Vec<EpisodeFailure>,
}

/// An evaluation episode that did not end in success.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeFailure {
    /// Surrounding vehicles N_sv.
    pub n_sv: u32,
    /// Episode number within its row (0-based).
    pub episode: usize,
    /// The seed the episode was reset with (`cppo render --seed`).
    pub seed: u64,
    /// `collision`, `timeout` or `offroad`.
    pub outcome: Outcome,
    /// Episode time at the end (s).
    pub time_s: f64,
}

/// CSV header of [`EvalReport::to_csv`].
pub const EVAL_CSV_HEADER: &str = "driver,n_sv,episodes,success,collision,timeout,offroad,\
success_lo,success_hi,collision_lo,collision_hi,timeout_lo,timeout_hi,offroad_lo,offroad_hi,\
mean_time_to_goal_s,mean_return";

impl EvalReport {
    /// A Markdown table: rates with their 95 % intervals and the mean time to goal.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| N_sv | episodes | success % (95 % CI) | collision % (95 % CI) | time-out % (95 % CI) | off-road % (95 % CI) | mean time to goal (s) |"
        );
        let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|");
        for r in &self.rows {
            let rates = r.rounded_rates(1);
            let cis = [r.success_ci, r.collision_ci, r.timeout_ci, r.offroad_ci];
            let _ = write!(s, "| {} | {} |", r.n_sv, r.episodes);
            for (rate, ci) in rates.iter().zip(cis) {
                let _ = write!(s, " {rate:.1} ({:.1}–{:.1}) |", ci[0], ci[1]);
            }
            let t = r
                .mean_time_to_goal_s
                .map_or("–".to_string(), |t| format!("{t:.2}"));
            let _ = writeln!(s, " {t} |");
        }
        s
    }

    /// CSV rows (with [`EVAL_CSV_HEADER`] first when `header`).
    pub fn to_csv(&self, header: bool) -> String {
        let mut s = String::new();
        if header {
            s.push_str(EVAL_CSV_HEADER);
            s.push('\n');
        }
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                csv_field(&self.driver),
                r.n_sv,
                r.episodes,
                r.success,
                r.collision,
                r.timeout,
                r.offroad,
                r.success_ci[0],
                r.success_ci[1],
                r.collision_ci[0],
                r.collision_ci[1],
                r.timeout_ci[0],
                r.timeout_ci[1],
                r.offroad_ci[0],
                r.offroad_ci[1],
                r.mean_time_to_goal_s
                    .map_or(String::new(), |t| t.to_string()),
                r.mean_return
            );
        }
        s
    }

    /// The failed episodes as a Markdown list, each with the command that renders it.
    pub fn failures_markdown(&self, policy_arg: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "{} failed episodes:\n", self.failures.len());
        for f in &self.failures {
            let _ = writeln!(
                s,
                "- N_sv {} episode {}: {} at {:.1} s — `cppo render --policy {policy_arg} --vehicles {} --seed {} --out failure.gif`",
                f.n_sv,
                f.episode,
                f.outcome.name(),
                f.time_s,
                f.n_sv,
                f.seed
            );
        }
        s
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an EvalReport always serializes")
    }

    /// Writes `eval.md`, `eval.csv` and `eval.json` into `dir`.
    pub fn write_files(&self, dir: &Path) -> Result<(), ExperimentError> {
        std::fs::create_dir_all(dir).map_err(ExperimentError::io(dir))?;
        for (name, text) in [
            ("eval.md", self.to_markdown()),
            ("eval.csv", self.to_csv(true)),
            ("eval.json", self.to_json()),
        ] {
            let path = dir.join(name);
            crate::run_dir::write_text(&path, &text)?;
        }
        Ok(())
    }
}

/// Quotes a CSV field that needs it (`cppo_io::csv_table::field`, the `csv` crate's rules,
/// so a reader unquotes it).
pub fn csv_field(s: &str) -> String {
    cppo_io::csv_table::field(s)
}

/// The report of the episodes played at each vehicle count (`per_count[i]` at `vehicles[i]`,
/// in episode order).
pub(crate) fn report_from_episodes(
    label: &str,
    seed: u64,
    vehicles: &[u32],
    per_count: &[Vec<EpisodeStats>],
) -> EvalReport {
    let mut rows = Vec::with_capacity(vehicles.len());
    let mut failures = Vec::new();
    for (&n, eps) in vehicles.iter().zip(per_count) {
        rows.push(EvalRow::from_summary(
            n,
            &OutcomeSummary::from_episodes(eps),
        ));
        failures.extend(
            eps.iter()
                .enumerate()
                .filter(|(_, e)| e.outcome != Outcome::Success)
                .map(|(k, e)| EpisodeFailure {
                    n_sv: n,
                    episode: k,
                    seed: e.seed,
                    outcome: e.outcome,
                    time_s: e.time_s,
                }),
        );
    }
    EvalReport {
        driver: label.to_string(),
        seed,
        rows,
        failures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounded_rates_sum_to_exactly_100() {
        let summary = OutcomeSummary {
            episodes: 3,
            success: 1,
            collision: 1,
            timeout: 1,
            offroad: 0,
            mean_time_to_goal_s: Some(9.0),
            mean_return: 0.0,
        };
        let row = EvalRow::from_summary(2, &summary);
        let r = row.rounded_rates(1);
        assert_eq!(
            r.iter().map(|x| (x * 10.0).round() as i64).sum::<i64>(),
            1000
        );
        assert_eq!(row.counts(), [1, 1, 1, 0]);
    }
}
