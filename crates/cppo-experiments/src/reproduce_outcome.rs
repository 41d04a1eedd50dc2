//! What a reproduction produced (the runs, their evaluations, `results.json`), as the
//! report reads it: a module of its own so that the report and the reproduction do not
//! import each other.

use crate::error::ExperimentError;
use crate::eval_report::{EvalReport, EvalRow};
use crate::experiment_config::ExperimentConfig;
use crate::figures::read_csv_column;
use crate::method::Method;
use crate::reproduce_config::ReproduceConfig;
use crate::results::Results;
use crate::training_run::RunSummary;
use std::path::{Path, PathBuf};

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
