//! Evaluation of a driver (a saved policy, the rule-based or the random driver) at a list of
//! surrounding-vehicle counts, on evaluation seeds disjoint from every training seed
//! (`cppo_env::evaluate` with its `EVAL_STREAM`), with outcome rates, 95 % Wilson intervals
//! and the mean time to goal, as a Markdown table, CSV and JSON.

use crate::batch_evaluation::evaluate_policy;
use crate::error::ExperimentError;
use crate::task_vec_env::TaskVecEnv;
use cppo_env::batched::EpisodeStats;
use cppo_env::config::TaskConfig;
use cppo_env::driver::{Driver, RandomDriver, RuleDriver};
use cppo_env::env::TaskEnv;
use cppo_env::evaluate::{evaluate, wilson_interval_pct, OutcomeSummary};
use cppo_env::outcome::Outcome;
use cppo_ppo::Policy;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// File in a policy directory holding the task config the policy was trained on.
pub const POLICY_TASK_FILE: &str = "task.toml";

/// A learned policy as a [`Driver`]: the greedy action of the actor network.
#[derive(Debug, Clone)]
pub struct PolicyDriver {
    policy: Policy,
    name: String,
}

impl PolicyDriver {
    /// Wraps `policy`, labelled `name`.
    pub fn new(policy: Policy, name: impl Into<String>) -> Self {
        PolicyDriver {
            policy,
            name: name.into(),
        }
    }
}

impl Driver for PolicyDriver {
    fn act(&mut self, _env: &TaskEnv, obs: &[f32]) -> u32 {
        self.policy.act(obs)
    }

    fn name(&self) -> String {
        self.name.clone()
    }
}

/// Which driver to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub enum DriverSpec {
    /// The rule-based reference driver.
    Rule,
    /// Uniformly random actions.
    Random,
    /// A saved policy (a checkpoint directory).
    Policy(PathBuf),
}

impl DriverSpec {
    /// `rule`, `random`, or a policy directory.
    pub fn parse(s: &str) -> DriverSpec {
        match s {
            "rule" => DriverSpec::Rule,
            "random" => DriverSpec::Random,
            dir => DriverSpec::Policy(PathBuf::from(dir)),
        }
    }

    /// Label in tables.
    pub fn label(&self) -> String {
        match self {
            DriverSpec::Rule => "rule".into(),
            DriverSpec::Random => "random".into(),
            DriverSpec::Policy(p) => p.display().to_string(),
        }
    }
}

/// The task a policy directory was trained on: its `task.toml`, else the task recorded in
/// `checkpoint.json`, else the default task.
pub fn policy_task_config(dir: &Path) -> Result<TaskConfig, ExperimentError> {
    let file = dir.join(POLICY_TASK_FILE);
    if file.exists() {
        return TaskConfig::from_toml_file(&file)
            .map_err(|e| ExperimentError::task(e, &file.display().to_string()));
    }
    let meta = cppo_ppo::read_meta(dir)?;
    match meta.env.as_ref().map(|e| &e.extra["task"]) {
        Some(task) if task.is_object() => serde_json::from_value(task.clone()).map_err(|e| {
            ExperimentError::config(
                dir.join(cppo_ppo::checkpoint::META_FILE)
                    .display()
                    .to_string(),
                format!("field `env.extra.task`: not a task config: {e}"),
            )
        }),
        _ => Ok(TaskConfig::default()),
    }
}

/// Loads the policy in `dir` and checks it fits `task` (observation length, actions).
pub fn load_policy(dir: &Path, task: &TaskConfig) -> Result<Policy, ExperimentError> {
    if !dir.is_dir() {
        return Err(ExperimentError::config(
            dir.display().to_string(),
            "not a policy directory (expected `rule`, `random` or a directory with checkpoint.json)",
        ));
    }
    if !dir.join(cppo_ppo::checkpoint::META_FILE).exists()
        && dir.join(crate::run_dir::EXPERIMENT_FILE).exists()
    {
        let last = std::fs::read_dir(dir)
            .map_err(ExperimentError::io(dir))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter_map(|n| Some((crate::run_dir::parse_stage_policy_dir(&n)?, n)))
            .max()
            .map(|(_, n)| n);
        return Err(ExperimentError::config(
            dir.display().to_string(),
            match last {
                Some(pi) => format!(
                    "is a training run directory, not a policy; its last stage's policy is {}",
                    dir.join(pi).display()
                ),
                None => "is a training run directory without a saved policy yet".to_string(),
            },
        ));
    }
    let policy = Policy::load(dir)?;
    let env =
        TaskVecEnv::new(task, 1).map_err(|e| ExperimentError::config("task", e.to_string()))?;
    policy.check_env(&env)?;
    Ok(policy)
}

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

/// Plays `episodes` episodes per vehicle count with drivers from `make_driver`.
pub fn evaluate_with<D: Driver>(
    task: &TaskConfig,
    make_driver: impl Fn() -> D + Sync,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
    label: &str,
) -> Result<EvalReport, ExperimentError> {
    let env =
        TaskEnv::new(task.clone()).map_err(|e| ExperimentError::config("task", e.to_string()))?;
    let per_count = vehicles
        .iter()
        .map(|&n| {
            evaluate(&env, &make_driver, Some(n), episodes, seed)
                .map_err(|e| ExperimentError::Env(e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(report_from_episodes(label, seed, vehicles, &per_count))
}

/// Evaluates `spec` on `task` (for a policy: its own task unless `task` is given).
pub fn evaluate_driver(
    spec: &DriverSpec,
    task: Option<&TaskConfig>,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
) -> Result<EvalReport, ExperimentError> {
    let label = spec.label();
    match spec {
        DriverSpec::Rule => evaluate_with(
            task.unwrap_or(&TaskConfig::default()),
            RuleDriver::default,
            vehicles,
            episodes,
            seed,
            &label,
        ),
        DriverSpec::Random => evaluate_with(
            task.unwrap_or(&TaskConfig::default()),
            RandomDriver::new,
            vehicles,
            episodes,
            seed,
            &label,
        ),
        DriverSpec::Policy(dir) => {
            let task = match task {
                Some(t) => t.clone(),
                None => policy_task_config(dir)?,
            };
            let policy = load_policy(dir, &task)?;
            evaluate_policy(&policy, &task, vehicles, episodes, seed, &label)
        }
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

    #[test]
    fn rule_driver_report_has_every_format() {
        let rep = evaluate_driver(&DriverSpec::Rule, None, &[0, 3], 8, 1).unwrap();
        assert_eq!(rep.rows.len(), 2);
        for r in &rep.rows {
            assert!((r.success + r.collision + r.timeout + r.offroad - 100.0).abs() < 1e-9);
            assert!(r.success_ci[0] <= r.success && r.success <= r.success_ci[1]);
        }
        assert_eq!(rep.to_markdown().lines().count(), 4);
        let csv = rep.to_csv(true);
        assert_eq!(csv.lines().count(), 3);
        assert_eq!(
            csv.lines().nth(1).unwrap().split(',').count(),
            EVAL_CSV_HEADER.split(',').count()
        );
        let back: EvalReport = serde_json::from_str(&rep.to_json()).unwrap();
        assert_eq!(back, rep);
    }

    #[test]
    fn a_run_directory_points_to_its_policy() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(crate::run_dir::EXPERIMENT_FILE), "").unwrap();
        std::fs::create_dir(dir.path().join("pi1")).unwrap();
        std::fs::create_dir(dir.path().join("pi3")).unwrap();
        let err = load_policy(dir.path(), &TaskConfig::default()).unwrap_err();
        assert!(err.is_input() && err.to_string().contains("pi3"), "{err}");
    }

    #[test]
    fn missing_policy_directory_is_an_input_error() {
        let err =
            evaluate_driver(&DriverSpec::parse("/no/such/policy"), None, &[0], 1, 0).unwrap_err();
        assert!(err.is_input(), "{err}");
        assert!(err.to_string().contains("/no/such/policy"), "{err}");
    }
}
