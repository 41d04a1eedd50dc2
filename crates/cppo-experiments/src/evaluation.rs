//! Evaluation of a driver (a saved policy, the rule-based or the random driver) at a list of
//! surrounding-vehicle counts, on evaluation seeds disjoint from every training seed
//! (`cppo_env::evaluate` with its `EVAL_STREAM`): which driver, the task a policy was trained
//! on, and the episodes played with one driver per episode ([`evaluate_with`]) or, for a
//! policy, with batched inference (`batch_evaluation.rs`). The report (outcome rates, 95 %
//! Wilson intervals, the mean time to goal, as a Markdown table, CSV and JSON) is
//! `eval_report.rs`'s.

use crate::batch_evaluation::evaluate_policy;
use crate::error::ExperimentError;
use crate::eval_report::report_from_episodes;
use crate::task_vec_env::TaskVecEnv;
use cppo_env::config::TaskConfig;
use cppo_env::driver::{Driver, RandomDriver, RuleDriver};
use cppo_env::env::TaskEnv;
use cppo_env::evaluate::evaluate;
use cppo_ppo::Policy;
use std::path::{Path, PathBuf};

// The report has its own home; re-exported under the paths callers have used.
pub use crate::eval_report::{csv_field, EpisodeFailure, EvalReport, EvalRow, EVAL_CSV_HEADER};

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
    // The shapes of one agent's rows: the same with any number of controlled vehicles.
    let mut one_agent = task.clone();
    one_agent.scenario.controlled_vehicles = 1;
    let env = TaskVecEnv::new(&one_agent, 1)
        .map_err(|e| ExperimentError::config("task", e.to_string()))?;
    policy.check_env(&env)?;
    Ok(policy)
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
    use crate::batch_evaluation::tests::fresh_policy;
    use crate::batch_evaluation::{
        evaluate_batch_policy, evaluate_policy_in_blocks, EVAL_BLOCK_EPISODES,
    };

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

    /// A fresh actor's logits lie within about 0.01 of each other, so a row whose bits
    /// differed from its lone forward pass would soon pick another action.
    #[test]
    fn blocks_of_any_size_give_the_report_of_one_driver_per_episode() {
        let task = TaskConfig::default();
        for seed in [1, 2] {
            let policy = fresh_policy(&task, seed);
            let one_by_one = evaluate_with(
                &task,
                || PolicyDriver::new(policy.clone(), "p"),
                &[0, 3],
                23,
                4,
                "p",
            )
            .unwrap();
            for block in [1, 4, EVAL_BLOCK_EPISODES, 23, 64] {
                let blocked =
                    evaluate_policy_in_blocks(&policy, &task, &[0, 3], 23, 4, "p", block).unwrap();
                assert_eq!(blocked, one_by_one, "blocks of {block}, policy seed {seed}");
            }
            let mut batch_policy = policy.clone();
            let batched = evaluate_batch_policy(
                &task,
                |obs, rows, actions| -> Result<(), ()> {
                    batch_policy.greedy_actions(obs, rows, actions);
                    Ok(())
                },
                &[0, 3],
                23,
                4,
                "p",
            )
            .unwrap();
            assert_eq!(batched, one_by_one, "policy seed {seed}");
        }
    }
}
