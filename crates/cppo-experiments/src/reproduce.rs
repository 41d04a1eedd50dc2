//! One command for the paper: train CPPO, PPO₁ and PPO₂ for K seeds, time and evaluate each,
//! evaluate the rule-based driver, and write the report, figures, CSVs and `results.json`.
//!
//! Output directory:
//!
//! | path | contents |
//! |---|---|
//! | `report.md` | Tables II and III beside the paper's (on the trained task and on highway-env's dynamics), full evaluation, curriculum, figures |
//! | `results.json` | every figure, schema in [`crate::results`] |
//! | `reward_curves.png`, `.svg`, `.csv` | smoothed episode reward vs episode, stage switches marked |
//! | `success_rate.png`, `.svg` | success rate vs N_sv with 95 % Wilson intervals |
//! | `eval.csv`, `eval.md` | pooled evaluation of every method and the rule-based driver |
//! | `eval_highway_env.csv`, `.md` | the same on highway-env's dynamics |
//! | `<method>/seed<k>/` | a training run (see [`crate::training_run`]) and its `eval.{md,csv,json}` |
//! | `<method>/seed<k>/highway_env/eval.{md,csv,json}` | its final policy on highway-env's dynamics |
//! | `rule/eval.{md,csv,json}`, `rule/highway_env/eval.*` | the rule-based driver (both) |
//! | `reproduce.toml` | the resolved reproduction settings |
//!
//! Every method and the rule-based driver is evaluated twice, with the same policy and the
//! same evaluation seeds: on the task it trained on, and on highway-env 1.12.1's dynamics
//! ([`on_highway_env_dynamics`]).
//!
//! A reproduction that was interrupted continues where it stopped when run again with the
//! same output directory: finished runs are reused and unfinished ones resumed.

use crate::error::ExperimentError;
use crate::evaluation::{
    evaluate_driver, policy_task_config, DriverSpec, EvalReport, EvalRow, EVAL_CSV_HEADER,
};
use crate::experiment_config::ExperimentConfig;
use crate::figures::{
    curves_csv, read_csv_column, reward_series, write_reward_curves, write_success_rates,
};
use crate::method::Method;
use crate::results::{pool_reports, MethodResult, ResultRow, Results};
use crate::training_run::{
    has_resumable_checkpoint, read_summary, resume, train, NoObserver, RunOptions, RunSummary,
    EPISODES_CSV, EXPERIMENT_FILE, SUMMARY_FILE,
};
use cppo_env::config::{TaskConfig, MAX_SURROUNDING_VEHICLES};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Subdirectory of a run (and of `rule/`) with the evaluation on highway-env's dynamics.
pub const HIGHWAY_ENV_DIR: &str = "highway_env";

/// `task` on highway-env 1.12.1's dynamics: the dynamics keys of
/// [`TaskConfig::highway_env`] (`configs/highway_env.toml`), everything else of `task`.
///
/// Taken from the preset, because they make the world move as highway-env's does:
/// `simulation.quirks` (every highway-env bug on: traffic, right of way, collisions),
/// `traffic.tow_crashed_after_s = inf` (wrecks stay until the episode ends) and
/// `ego.max_accel_mps2 = inf` (highway-env's MDPVehicle has no acceleration bound).
///
/// Kept from `task`: the observation, which the policy was trained on (its length and the
/// meaning of every feature must stay those of training, or the policy cannot act); the
/// scenario, frequencies, time-out and goal rule, which define what success is (the preset
/// has the defaults there too); and the reward, which no outcome rate depends on (so the mean
/// return stays the trained task's).
pub fn on_highway_env_dynamics(task: &TaskConfig) -> TaskConfig {
    let he = TaskConfig::highway_env();
    let mut t = task.clone();
    t.simulation.quirks = he.simulation.quirks;
    t.traffic.tow_crashed_after_s = he.traffic.tow_crashed_after_s;
    t.ego.max_accel_mps2 = he.ego.max_accel_mps2;
    t
}

/// Final evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalSettings {
    /// Episodes per vehicle count. Default 200 (the paper's).
    pub episodes: usize,
    /// Vehicle counts. Default 0..=6 (the paper's Fig. 4).
    pub vehicles: Vec<u32>,
    /// Evaluation seed (disjoint from training seeds). Default 0.
    pub seed: u64,
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            episodes: 200,
            vehicles: (0..=6).collect(),
            seed: 0,
        }
    }
}

/// Reward-curve smoothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlotSettings {
    /// Savitzky–Golay window (episodes, odd). Default 2001 (4 % of the default 50,000 episodes).
    pub savgol_window: usize,
    /// Savitzky–Golay polynomial order (< window). Default 3.
    pub savgol_order: usize,
}

impl Default for PlotSettings {
    fn default() -> Self {
        PlotSettings {
            savgol_window: 2001,
            savgol_order: 3,
        }
    }
}

/// Settings of a reproduction (`reproduce.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReproduceConfig {
    /// Seeds per method (K). Default 1.
    pub seeds: usize,
    /// Seed k of every method trains with `first_seed + k`. Default 0.
    pub first_seed: u64,
    /// Final evaluation.
    pub eval: EvalSettings,
    /// Figures.
    pub plot: PlotSettings,
    /// Validation success rates (%) for the time-to-success table. Default [70, 80, 90].
    pub time_to_success_pct: Vec<f64>,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        ReproduceConfig {
            seeds: 1,
            first_seed: 0,
            eval: EvalSettings::default(),
            plot: PlotSettings::default(),
            time_to_success_pct: vec![70.0, 80.0, 90.0],
        }
    }
}

impl ReproduceConfig {
    /// The CI setting: 10 evaluation episodes per count and a short smoothing window.
    pub fn quick() -> ReproduceConfig {
        ReproduceConfig {
            eval: EvalSettings {
                episodes: 10,
                ..EvalSettings::default()
            },
            plot: PlotSettings {
                savgol_window: 11,
                savgol_order: 2,
            },
            ..ReproduceConfig::default()
        }
    }

    /// Reads and validates a settings file; errors name the file and the field.
    pub fn from_toml_file(path: &Path) -> Result<ReproduceConfig, ExperimentError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ExperimentError::config(&origin, format!("cannot read: {e}")))?;
        let cfg: ReproduceConfig = cppo_io::toml_error::parse(&text)
            .map_err(|e| ExperimentError::config(&origin, e.to_string()))?;
        cfg.validate()
            .map_err(|m| ExperimentError::config(&origin, m))?;
        Ok(cfg)
    }

    /// Checks every field; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.seeds == 0 {
            return Err("field `seeds`: expected at least 1, got 0".into());
        }
        if self.eval.episodes == 0 {
            return Err("field `eval.episodes`: expected at least 1, got 0".into());
        }
        if self.eval.vehicles.is_empty() {
            return Err("field `eval.vehicles`: expected a non-empty list".into());
        }
        if let Some(n) = self
            .eval
            .vehicles
            .iter()
            .find(|&&n| n > MAX_SURROUNDING_VEHICLES)
        {
            return Err(format!(
                "field `eval.vehicles`: expected counts <= {MAX_SURROUNDING_VEHICLES}, got {n}"
            ));
        }
        let p = &self.plot;
        if p.savgol_window < 3 || p.savgol_window.is_multiple_of(2) {
            return Err(format!(
                "field `plot.savgol_window`: expected an odd number >= 3, got {}",
                p.savgol_window
            ));
        }
        if p.savgol_order >= p.savgol_window {
            return Err(format!(
                "field `plot.savgol_order`: expected less than the window {}, got {}",
                p.savgol_window, p.savgol_order
            ));
        }
        if let Some(t) = self
            .time_to_success_pct
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0 && **t <= 100.0))
        {
            return Err(format!(
                "field `time_to_success_pct`: expected rates in (0, 100], got {t}"
            ));
        }
        Ok(())
    }
}

/// One seed of one method.
#[derive(Debug, Clone)]
pub struct SeedRun {
    /// Training seed.
    pub seed: u64,
    /// Run directory.
    pub dir: PathBuf,
    /// The run's summary.
    pub summary: RunSummary,
    /// Evaluation of its final policy on the trained task.
    pub eval: EvalReport,
    /// The same policy and seeds on highway-env's dynamics ([`on_highway_env_dynamics`]).
    pub eval_highway_env: EvalReport,
    /// Whether the run was already finished in the output directory and was reused.
    pub reused: bool,
}

/// All seeds of one method.
#[derive(Debug, Clone)]
pub struct MethodOutcome {
    /// The method.
    pub method: Method,
    /// Its configuration (seed of the first run).
    pub config: ExperimentConfig,
    /// One entry per seed.
    pub runs: Vec<SeedRun>,
    /// The seeds' evaluations on the trained task pooled.
    pub pooled: Vec<EvalRow>,
    /// The seeds' evaluations on highway-env's dynamics pooled.
    pub pooled_highway_env: Vec<EvalRow>,
}

impl MethodOutcome {
    /// Mean training seconds over seeds.
    pub fn mean_train_seconds(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| r.summary.train_seconds)
            .sum::<f64>()
            / self.runs.len().max(1) as f64
    }
}

/// What a reproduction produced.
#[derive(Debug, Clone)]
pub struct ReproduceOutcome {
    /// Output directory.
    pub out: PathBuf,
    /// Settings.
    pub config: ReproduceConfig,
    /// Whether the methods ran with their quick budgets.
    pub quick: bool,
    /// The three methods.
    pub methods: Vec<MethodOutcome>,
    /// The rule-based driver's evaluation (on the first method's task).
    pub rule: EvalReport,
    /// The rule-based driver on that task with highway-env's dynamics.
    pub rule_highway_env: EvalReport,
    /// The contents of `results.json`.
    pub results: Results,
    /// Wall-clock seconds of the whole reproduction so far.
    pub wall_seconds: f64,
}

/// Writes the demo (GIF and panels) for the final CPPO policy: called with the output
/// directory and that policy's directory before `report.md` is written, so that the report
/// links `demo.gif` / `demo_panels.png` when they exist.
pub type DemoWriter<'a> = &'a dyn Fn(&Path, &Path) -> Result<(), String>;

/// How to run a reproduction.
#[derive(Clone, Copy, Default)]
pub struct ReproduceOptions<'a> {
    /// Progress bars (only on a terminal).
    pub progress: bool,
    /// One status line per step on stderr.
    pub log: bool,
    /// Optional demo writer.
    pub demo: Option<DemoWriter<'a>>,
}

/// The built-in methods (`quick` = their tiny budgets).
pub fn built_in_methods(quick: bool) -> Vec<(Method, ExperimentConfig)> {
    Method::ALL
        .into_iter()
        .map(|m| (m, if quick { m.quick_config() } else { m.config() }))
        .collect()
}

fn write(path: &Path, text: &str) -> Result<(), ExperimentError> {
    crate::training_run::write_text(path, text)
}

/// Trains `cfg` into `dir`, or reuses / resumes the run already there.
fn run_or_reuse(
    cfg: &ExperimentConfig,
    dir: &Path,
    progress: bool,
) -> Result<RunSummary, ExperimentError> {
    let opts = RunOptions {
        progress,
        stop_after_updates: None,
    };
    let stored = dir.join(EXPERIMENT_FILE);
    if stored.exists() {
        let prev = ExperimentConfig::from_toml_file(&stored)?;
        if prev != *cfg {
            return Err(ExperimentError::config(
                dir.display().to_string(),
                "holds a run of another configuration; choose another --out",
            ));
        }
        if dir.join(SUMMARY_FILE).exists() {
            return read_summary(dir);
        }
        if has_resumable_checkpoint(dir) {
            return resume(dir, &opts, &mut NoObserver);
        }
        // Interrupted before its first checkpoint: start again.
        std::fs::remove_dir_all(dir).map_err(ExperimentError::io(dir))?;
    }
    train(cfg, dir, &opts, &mut NoObserver)
}

/// Runs the reproduction into `out`.
pub fn reproduce(
    out: &Path,
    cfg: &ReproduceConfig,
    methods: &[(Method, ExperimentConfig)],
    quick: bool,
    opts: &ReproduceOptions<'_>,
) -> Result<ReproduceOutcome, ExperimentError> {
    cfg.validate()
        .map_err(|m| ExperimentError::config("reproduce settings", m))?;
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(ExperimentError::io(out))?;
    let out = std::fs::canonicalize(out).map_err(ExperimentError::io(out))?;
    write(
        &out.join("reproduce.toml"),
        &toml::to_string_pretty(cfg).expect("a ReproduceConfig always serializes"),
    )?;
    let log = |msg: String| {
        if opts.log {
            eprintln!("[{:>6.1} s] {msg}", start.elapsed().as_secs_f64());
        }
    };
    let ev = &cfg.eval;
    let mut outcomes = Vec::new();
    for (method, base) in methods {
        let mut runs = Vec::new();
        for k in 0..cfg.seeds {
            let seed = cfg.first_seed + k as u64;
            let run_cfg = ExperimentConfig {
                seed,
                ..base.clone()
            }
            .validated(&format!("built-in {} config", method.name()))?;
            let dir = out.join(method.name()).join(format!("seed{k}"));
            log(format!(
                "training {} (seed {seed}) into {}",
                method.name(),
                dir.display()
            ));
            let reused = dir.join(SUMMARY_FILE).exists();
            let summary = run_or_reuse(&run_cfg, &dir, opts.progress)?;
            log(format!(
                "{} seed {seed}: {:.1} s of training, {} episodes, {} steps",
                method.name(),
                summary.train_seconds,
                summary.episodes,
                summary.env_steps
            ));
            let eval = evaluate_driver(
                &DriverSpec::Policy(summary.final_policy.clone()),
                None,
                &ev.vehicles,
                ev.episodes,
                ev.seed,
            )?;
            eval.write_files(&dir)?;
            let he_task = on_highway_env_dynamics(&policy_task_config(&summary.final_policy)?);
            let eval_highway_env = evaluate_driver(
                &DriverSpec::Policy(summary.final_policy.clone()),
                Some(&he_task),
                &ev.vehicles,
                ev.episodes,
                ev.seed,
            )?;
            eval_highway_env.write_files(&dir.join(HIGHWAY_ENV_DIR))?;
            runs.push(SeedRun {
                seed,
                dir,
                summary,
                eval,
                eval_highway_env,
                reused,
            });
        }
        let pooled = pool_reports(&runs.iter().map(|r| r.eval.clone()).collect::<Vec<_>>());
        let pooled_highway_env = pool_reports(
            &runs
                .iter()
                .map(|r| r.eval_highway_env.clone())
                .collect::<Vec<_>>(),
        );
        outcomes.push(MethodOutcome {
            method: *method,
            config: base.clone(),
            runs,
            pooled,
            pooled_highway_env,
        });
    }
    log("evaluating the rule-based driver".into());
    let task = methods
        .first()
        .map(|(_, c)| c.task.clone())
        .unwrap_or_default();
    let rule = evaluate_driver(
        &DriverSpec::Rule,
        Some(&task),
        &ev.vehicles,
        ev.episodes,
        ev.seed,
    )?;
    rule.write_files(&out.join("rule"))?;
    log("evaluating the rule-based driver on highway-env's dynamics".into());
    let rule_highway_env = evaluate_driver(
        &DriverSpec::Rule,
        Some(&on_highway_env_dynamics(&task)),
        &ev.vehicles,
        ev.episodes,
        ev.seed,
    )?;
    rule_highway_env.write_files(&out.join("rule").join(HIGHWAY_ENV_DIR))?;

    // Pooled evaluation of everything, on each dynamics.
    let (csv, md) = pooled_tables(&outcomes, |m| &m.pooled, &rule, ev.seed);
    write(&out.join("eval.csv"), &csv)?;
    write(&out.join("eval.md"), &md)?;
    let (csv, md) = pooled_tables(
        &outcomes,
        |m| &m.pooled_highway_env,
        &rule_highway_env,
        ev.seed,
    );
    write(&out.join("eval_highway_env.csv"), &csv)?;
    write(&out.join("eval_highway_env.md"), &md)?;

    log("drawing figures".into());
    let mut series = Vec::new();
    for m in &outcomes {
        let runs: Vec<Vec<f64>> = m
            .runs
            .iter()
            .map(|r| read_csv_column(&r.dir.join(EPISODES_CSV), "episode_return"))
            .collect::<Result<_, _>>()?;
        series.push(reward_series(
            m.method.paper_label(),
            &runs,
            cfg.plot.savgol_window,
            cfg.plot.savgol_order,
        )?);
    }
    let switches: Vec<(f64, String)> = outcomes
        .iter()
        .find(|m| m.method == Method::Cppo)
        .and_then(|m| m.runs.first())
        .map(|r| {
            r.summary
                .stages
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, s)| (s.start_episode as f64, format!("stage {}", i + 1)))
                .collect()
        })
        .unwrap_or_default();
    write_reward_curves(&out, &series, &switches)?;
    write(&out.join("reward_curves.csv"), &curves_csv(&series))?;
    let mut rates: Vec<(String, Vec<EvalRow>)> = outcomes
        .iter()
        .map(|m| (m.method.paper_label().to_string(), m.pooled.clone()))
        .collect();
    rates.push(("rule-based driver".into(), rule.rows.clone()));
    write_success_rates(&out, &rates)?;

    let mut results = Results::new();
    for m in &outcomes {
        results.insert(
            m.method.name().into(),
            MethodResult {
                train_seconds: m.mean_train_seconds(),
                policy: m
                    .runs
                    .first()
                    .map(|r| r.summary.final_policy.display().to_string())
                    .unwrap_or_default(),
                eval: m.pooled.iter().map(ResultRow::from).collect(),
                eval_highway_env: m.pooled_highway_env.iter().map(ResultRow::from).collect(),
            },
        );
    }
    results.insert(
        "rule".into(),
        MethodResult {
            train_seconds: 0.0,
            policy: "rule".into(),
            eval: rule.rows.iter().map(ResultRow::from).collect(),
            eval_highway_env: rule_highway_env.rows.iter().map(ResultRow::from).collect(),
        },
    );
    write(
        &out.join("results.json"),
        &serde_json::to_string_pretty(&results).expect("results always serialize"),
    )?;

    if let (Some(demo), Some(policy)) = (
        opts.demo,
        outcomes
            .iter()
            .find(|m| m.method == Method::Cppo)
            .and_then(|m| m.runs.first())
            .map(|r| r.summary.final_policy.clone()),
    ) {
        log("writing the demo".into());
        if let Err(e) = demo(&out, &policy) {
            log(format!("demo not written: {e}"));
        }
    }

    let outcome = ReproduceOutcome {
        out: out.clone(),
        config: cfg.clone(),
        quick,
        methods: outcomes,
        rule,
        rule_highway_env,
        results,
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    crate::report::write_report(&outcome)?;
    log(format!(
        "report written to {}",
        out.join("report.md").display()
    ));
    Ok(outcome)
}

/// `eval.csv` and `eval.md` of the pooled rows `rows(m)` of every method and of `rule`.
fn pooled_tables(
    outcomes: &[MethodOutcome],
    rows: impl Fn(&MethodOutcome) -> &Vec<EvalRow>,
    rule: &EvalReport,
    seed: u64,
) -> (String, String) {
    let mut csv = String::from(EVAL_CSV_HEADER);
    csv.push('\n');
    let mut md = String::new();
    for m in outcomes {
        let rep = EvalReport {
            driver: m.method.name().into(),
            seed,
            rows: rows(m).clone(),
            failures: Vec::new(),
        };
        csv.push_str(&rep.to_csv(false));
        md.push_str(&format!(
            "### {}\n\n{}\n",
            m.method.paper_label(),
            rep.to_markdown()
        ));
    }
    let rule_rep = EvalReport {
        driver: "rule".into(),
        ..rule.clone()
    };
    csv.push_str(&rule_rep.to_csv(false));
    md.push_str(&format!(
        "### rule-based driver\n\n{}\n",
        rule.to_markdown()
    ));
    (csv, md)
}

/// First training time (s) and episode at which the validation success rate reached
/// `threshold_pct`, from a run's `validation.csv`.
pub fn time_to_success(
    run_dir: &Path,
    threshold_pct: f64,
) -> Result<Option<(f64, u64)>, ExperimentError> {
    let path = run_dir.join(crate::training_run::VALIDATION_CSV);
    let success = read_csv_column(&path, "success")?;
    let wall = read_csv_column(&path, "wall_train_s")?;
    let episodes = read_csv_column(&path, "episodes_total")?;
    Ok(success
        .iter()
        .position(|&s| s >= threshold_pct - 1e-9)
        .map(|i| (wall[i], episodes[i] as u64)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn highway_env_dynamics_keep_the_trained_observation() {
        for name in TaskConfig::PRESETS {
            let trained = TaskConfig::preset(name).unwrap();
            let he = on_highway_env_dynamics(&trained);
            let preset = TaskConfig::highway_env();
            // The policy's input stays the trained task's.
            assert_eq!(he.observation, trained.observation, "{name}");
            assert_eq!(he.reward, trained.reward, "{name}");
            assert_eq!(he.scenario, trained.scenario, "{name}");
            // The dynamics are highway-env's.
            assert_eq!(he.simulation.quirks, preset.simulation.quirks, "{name}");
            assert_eq!(he.traffic.tow_crashed_after_s, f64::INFINITY, "{name}");
            assert_eq!(he.ego.max_accel_mps2, f64::INFINITY, "{name}");
            he.validate().unwrap();
        }
        // On CPPO's default task the result is the preset but for its reward.
        let mut he = on_highway_env_dynamics(&TaskConfig::default());
        he.reward = TaskConfig::highway_env().reward;
        assert_eq!(he, TaskConfig::highway_env());
    }
}
