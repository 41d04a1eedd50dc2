//! `results.json`: every figure of a reproduction, keyed by method.
//!
//! ```json
//! {
//!   "cppo":        { "train_seconds": 201.5, "policy": "/abs/out/cppo/seed0/pi3",
//!                    "eval": [ { "n_sv": 0, "episodes": 200, "success": 100.0,
//!                                "collision": 0.0, "timeout": 0.0, "offroad": 0.0 }, ... ],
//!                    "eval_highway_env": [ { "n_sv": 0, ... }, ... ] },
//!   "ppo_eps0.15": { ... }, "ppo_eps0.25": { ... },
//!   "rule":        { "train_seconds": 0.0, "policy": "rule", "eval": [ ... ],
//!                    "eval_highway_env": [ ... ] }
//! }
//! ```
//!
//! Every method is evaluated twice, with the same policy and the same evaluation seeds:
//!
//! * `eval`: on the task it trained on (the rule-based driver: on CPPO's task);
//! * `eval_highway_env`: on highway-env 1.12.1's dynamics, the trained task with the dynamics
//!   keys of [`cppo_env::config::TaskConfig::highway_env`] (see
//!   [`crate::reproduce::on_highway_env_dynamics`]: every simulator quirk on, wrecks kept,
//!   the ego's acceleration unbounded) and the trained task's own observation (so that the
//!   policy's input keeps its meaning) and reward (which no outcome rate depends on).
//!
//! `eval` keeps its meaning and its rows their keys, so a reader of the older file (without
//! `eval_highway_env`) reads the same figures; a missing `eval_highway_env` reads as empty.
//!
//! Rates are percentages of `episodes` and sum to 100 per row. With K seeds,
//! `train_seconds` is the mean over seeds, `eval` pools the K evaluations (episodes = K·E) and
//! `policy` is the first seed's final policy (every seed's is under `<method>/seed<k>/`).

use crate::eval_report::{EvalReport, EvalRow};
use cppo_env::evaluate::OutcomeSummary;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One row of a method's evaluation in `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResultRow {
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
}

impl From<&EvalRow> for ResultRow {
    fn from(r: &EvalRow) -> Self {
        ResultRow {
            n_sv: r.n_sv,
            episodes: r.episodes,
            success: r.success,
            collision: r.collision,
            timeout: r.timeout,
            offroad: r.offroad,
        }
    }
}

/// One method's entry in `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodResult {
    /// Training wall-clock seconds (mean over seeds; 0 for the rule-based driver).
    pub train_seconds: f64,
    /// The saved policy's directory (usable with `cppo eval --policy`), or `rule`.
    pub policy: String,
    /// Evaluation rows on the trained task, one per N_sv.
    pub eval: Vec<ResultRow>,
    /// Evaluation rows on highway-env's dynamics (same policy, same seeds), one per N_sv;
    /// empty in files written before it existed.
    #[serde(default)]
    pub eval_highway_env: Vec<ResultRow>,
}

/// The field of [`MethodResult`] that holds the evaluation on `dynamics`: `"task"` →
/// `eval`, `"highway_env"` → `eval_highway_env`.
pub const EVAL_FIELDS: [(&str, &str); 2] = [("task", "eval"), ("highway_env", "eval_highway_env")];

/// The whole file: method name → result.
pub type Results = BTreeMap<String, MethodResult>;

/// Pools evaluations of the same vehicle counts (e.g. of K seeds) into one row per count.
pub fn pool_reports(reports: &[EvalReport]) -> Vec<EvalRow> {
    let Some(first) = reports.first() else {
        return Vec::new();
    };
    first
        .rows
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let rows: Vec<&EvalRow> = reports.iter().filter_map(|r| r.rows.get(i)).collect();
            let mut s = OutcomeSummary {
                episodes: 0,
                success: 0,
                collision: 0,
                timeout: 0,
                offroad: 0,
                mean_time_to_goal_s: None,
                mean_return: 0.0,
            };
            let mut time_sum = 0.0;
            for r in &rows {
                let [succ, coll, to, off] = r.counts();
                s.episodes += r.episodes;
                s.success += succ;
                s.collision += coll;
                s.timeout += to;
                s.offroad += off;
                time_sum += r.mean_time_to_goal_s.unwrap_or(0.0) * succ as f64;
                s.mean_return += r.mean_return * r.episodes as f64;
            }
            if s.success > 0 {
                s.mean_time_to_goal_s = Some(time_sum / s.success as f64);
            }
            if s.episodes > 0 {
                s.mean_return /= s.episodes as f64;
            }
            EvalRow::from_summary(row.n_sv, &s)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(success: usize, collision: usize) -> EvalReport {
        let s = OutcomeSummary {
            episodes: 10,
            success,
            collision,
            timeout: 10 - success - collision,
            offroad: 0,
            mean_time_to_goal_s: Some(success as f64),
            mean_return: 1.0,
        };
        EvalReport {
            driver: "x".into(),
            seed: 0,
            rows: vec![EvalRow::from_summary(2, &s)],
            failures: Vec::new(),
        }
    }

    #[test]
    fn pooled_rows_add_counts() {
        let rows = pool_reports(&[report(8, 2), report(6, 1)]);
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].episodes, 20);
        assert_eq!(rows[0].counts(), [14, 3, 3, 0]);
        // (8·8 + 6·6) / 14
        assert!((rows[0].mean_time_to_goal_s.unwrap() - 100.0 / 14.0).abs() < 1e-12);
    }

    #[test]
    fn method_results_carry_both_evaluations_and_read_older_files() {
        let row = ResultRow::from(&report(8, 2).rows[0]);
        let m = MethodResult {
            train_seconds: 1.5,
            policy: "rule".into(),
            eval: vec![row.clone()],
            eval_highway_env: vec![ResultRow {
                success: 50.0,
                ..row.clone()
            }],
        };
        let v = serde_json::to_value(&m).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        keys.sort();
        assert_eq!(
            keys,
            ["eval", "eval_highway_env", "policy", "train_seconds"]
        );
        for (_, field) in EVAL_FIELDS {
            assert_eq!(v[field].as_array().unwrap().len(), 1, "{field}");
        }
        assert_eq!(v["eval_highway_env"][0]["success"].as_f64(), Some(50.0));
        let back: MethodResult = serde_json::from_value(v).unwrap();
        assert_eq!(back, m);
        // A file written before the highway-env evaluation existed still reads.
        let old = r#"{"train_seconds": 0.0, "policy": "rule", "eval": []}"#;
        let old: MethodResult = serde_json::from_str(old).unwrap();
        assert!(old.eval_highway_env.is_empty());
    }

    #[test]
    fn rows_serialise_with_exactly_the_schema_keys() {
        let row = ResultRow::from(&report(8, 2).rows[0]);
        let v = serde_json::to_value(&row).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        keys.sort();
        assert_eq!(
            keys,
            [
                "collision",
                "episodes",
                "n_sv",
                "offroad",
                "success",
                "timeout"
            ]
        );
    }

    #[test]
    fn zero_width_interval_ends_print_0_and_100_not_6_9e_16() {
        // All successes in every seed: the pooled interval ends on exactly 0 and 100 %, and
        // the tables and the JSON show 0 and 100, not 6.9e-16 or 99.99999999999999.
        let rows = pool_reports(&[report(10, 0), report(10, 0), report(10, 0)]);
        let r = &rows[0];
        assert_eq!(r.success_ci[1], 100.0);
        for ci in [r.collision_ci, r.timeout_ci, r.offroad_ci] {
            assert_eq!(ci[0], 0.0);
        }
        let rep = EvalReport {
            driver: "x".into(),
            seed: 0,
            rows: rows.clone(),
            failures: Vec::new(),
        };
        let md = rep.to_markdown();
        assert!(
            md.contains("100.0 (88.6–100.0)") && md.contains("0.0 (0.0–11.4)"),
            "{md}"
        );
        let json = serde_json::to_string(&rows).unwrap();
        assert!(!json.contains("e-") && !json.contains("99.9999"), "{json}");
    }
}
