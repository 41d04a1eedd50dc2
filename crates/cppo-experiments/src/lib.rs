//! # cppo-experiments
//!
//! The paper's experiments on top of the task (`cppo-env`) and the trainer (`cppo-ppo`):
//!
//! * [`task_vec_env`]: the task as the trainer's batched environment;
//! * [`curriculum`]: the stages of Algorithm 1 (budgets, promotion, stage-decaying clipping
//!   ε) and the stage switch; [`bandit`]: the automatic curriculum of `acppo` (an Exp3
//!   bandit over traffic levels);
//! * [`experiment_config`] and [`method`]: typed run configs, the CPPO curriculum and the
//!   PPO₁ / PPO₂ baselines;
//! * [`training_run`]: the curriculum loop (Algorithm 1) with per-stage policies π1, π2, π3,
//!   validation, checkpoints and bit-identical resume; [`policy_selection`] keeps the best
//!   validation checkpoint beside the last and names the one to ship; [`run_dir`] (the run directory's
//!   layout, state files and checkpoint swap), [`run_logs`] (the metrics CSVs) and
//!   [`run_progress`] (a bar on a terminal, plain lines in logs);
//! * [`evaluation`]: the evaluation protocol (drivers, reserved seeds); [`eval_report`]: outcome
//!   rates with Wilson intervals per N_sv, as Markdown, CSV, JSON; [`batch_evaluation`] plays a
//!   policy's episodes side by side with batched inference;
//! * [`reproduce`]: trains every method for K seeds, evaluates them and the rule-based
//!   driver, and writes the report, figures and `results.json`.
//!
//! Data flow: [`ExperimentConfig`] → [`training_run::train`] → run directory (CSVs, `pi*/`)
//! → [`evaluation::evaluate_driver`] → [`reproduce`] → `report.md`, `results.json`, figures.

pub mod bandit;
pub mod batch_evaluation;
pub mod curriculum;
pub mod error;
pub mod eval_report;
pub mod evaluation;
pub mod experiment_config;
pub mod figures;
pub mod method;
pub mod multi_agent_evaluation;
pub mod multi_agent_vec_env;
pub mod paper;
pub mod policy_selection;
pub mod report;
pub mod reproduce;
pub mod reproduce_config;
pub mod reproduce_outcome;
pub mod results;
pub mod run_dir;
pub mod run_logs;
pub mod run_progress;
pub mod task_vec_env;
pub mod training_run;

pub use curriculum::{CurriculumConfig, StageClip, StageConfig};
pub use error::ExperimentError;
pub use evaluation::{evaluate_driver, DriverSpec, EvalReport, EvalRow, PolicyDriver};
pub use experiment_config::ExperimentConfig;
pub use method::Method;
pub use reproduce::{reproduce, ReproduceConfig, ReproduceOptions, ReproduceOutcome};
pub use task_vec_env::TaskVecEnv;
pub use training_run::{resume, train, NoObserver, RunObserver, RunOptions, RunSummary};
