//! One training run: the curriculum loop (Algorithm 1 of the paper) over the stages of
//! [`crate::curriculum`], with validation, per-stage policies, checkpoints and
//! bit-identical resume. The run directory's layout and checkpoint swap are in
//! [`crate::run_dir`], the metrics files in [`crate::run_logs`], the progress display in
//! [`crate::run_progress`].

use crate::bandit::BanditState;
use crate::batch_evaluation::evaluate_policy;
pub use crate::curriculum::StageEndReason;
use crate::curriculum::{PromotionWindow, StageConfig};
use crate::error::ExperimentError;
use crate::evaluation::POLICY_TASK_FILE;
use crate::experiment_config::ExperimentConfig;
use crate::multi_agent_evaluation::{evaluate_multi_agent, MultiAgentCell};
use crate::policy_selection::{self, ShipPolicy, BEST_POLICY_DIR};
use crate::run_dir::{
    read_run_state, recover_checkpoint, save_run_checkpoint, truncate_csv, CsvRows,
};
// The run directory's names and types, under the paths callers have used.
pub(crate) use crate::run_dir::write_text;
pub use crate::run_dir::{
    has_resumable_checkpoint, read_summary, stage_policy_dir, RunState, RunSummary, StageSummary,
    BANDIT_CSV, CHECKPOINT_DIR, CHECKPOINT_OLD_DIR, CHECKPOINT_TMP_DIR, EPISODES_CSV,
    EXPERIMENT_FILE, RUN_STATE_FILE, SUMMARY_FILE, TASK_FILE, UPDATES_CSV, VALIDATION_CSV,
};
use crate::run_logs::Logs;
pub use crate::run_logs::ValidationPoint;
use crate::run_progress::{Progress, Status};
use crate::task_vec_env::TaskVecEnv;
use cppo_ppo::{load_trainer, Policy, Trainer, UpdateReport, VecEnv};
use std::path::Path;
use std::time::Instant;

/// Hooks into a run (tests use them to check the curriculum's carry-over).
pub trait RunObserver {
    /// Called when stage `stage` (0-based) starts, after the carry-over resets.
    fn stage_started(&mut self, _stage: usize, _trainer: &Trainer) {}
    /// Called after every update.
    fn update_done(&mut self, _trainer: &Trainer, _report: &UpdateReport) {}
    /// Asked after every update: `true` stops the run after saving a checkpoint, as
    /// `stop_after_updates` does (an interrupt from Python uses it); the run can be resumed.
    fn stop_requested(&mut self) -> bool {
        false
    }
}

/// An observer that does nothing.
pub struct NoObserver;

impl RunObserver for NoObserver {}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Show progress on stderr: a bar on a terminal, otherwise a plain line every few
    /// seconds (`run_progress`).
    pub progress: bool,
    /// Stop (after saving a checkpoint) once this many updates are done in total; the run can
    /// then be resumed. `None` = run to the end.
    pub stop_after_updates: Option<u64>,
}

fn stage_env(cfg: &ExperimentConfig, stage: &StageConfig) -> Result<TaskVecEnv, ExperimentError> {
    TaskVecEnv::new(&stage.task(&cfg.task), cfg.ppo.num_envs)
        .map_err(|e| ExperimentError::config(EXPERIMENT_FILE, format!("task: {e}")))
}

/// Starts a new run of `cfg` in `out` (created; must not already hold a run).
pub fn train(
    cfg: &ExperimentConfig,
    out: &Path,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, ExperimentError> {
    let cfg = cfg.clone().validated("<config>")?;
    if has_resumable_checkpoint(out) || out.join(SUMMARY_FILE).exists() {
        return Err(ExperimentError::config(
            out.display().to_string(),
            "already holds a training run; resume it with --resume or choose another --out",
        ));
    }
    std::fs::create_dir_all(out).map_err(ExperimentError::io(out))?;
    write_text(&out.join(EXPERIMENT_FILE), &cfg.to_toml_string())?;
    let last = cfg.curriculum.stages.last().expect("validated");
    write_text(&out.join(TASK_FILE), &last.task(&cfg.task).to_toml_string())?;

    let env = stage_env(&cfg, &cfg.curriculum.stages[0])?;
    let mut trainer = Trainer::new(cfg.trainer_config(), env.obs_dim(), env.num_actions())?;
    trainer.begin_stage(0);
    let logs = Logs::open(out, &cfg, &env, false)?;
    let state = RunState {
        updates: 0,
        stage: 0,
        episodes_total: 0,
        episodes_in_stage: 0,
        recent_outcomes: Vec::new(),
        stages_done: Vec::new(),
        wall_train_s: 0.0,
        wall_validation_s: 0.0,
        rows: CsvRows::default(),
        finished: false,
        best: None,
        bandit: cfg.curriculum.bandit.as_ref().map(BanditState::new),
    };
    observer.stage_started(0, &trainer);
    run_loop(&cfg, out, trainer, env, logs, state, opts, observer)
}

/// Continues the run in `out` from its last checkpoint; the result is bit-identical to a run
/// that was never interrupted (apart from `wall_*` columns).
pub fn resume(
    out: &Path,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, ExperimentError> {
    let cfg_path = out.join(EXPERIMENT_FILE);
    if !cfg_path.exists() {
        return Err(ExperimentError::config(
            out.display().to_string(),
            format!("not a training run directory (no {EXPERIMENT_FILE})"),
        ));
    }
    let cfg = ExperimentConfig::from_toml_file(&cfg_path)?;
    if !recover_checkpoint(out)? {
        // Interrupted before its first checkpoint: nothing to continue, start again.
        return train(&cfg, out, opts, observer);
    }
    let ckpt = out.join(CHECKPOINT_DIR);
    let state_path = ckpt.join(RUN_STATE_FILE);
    let state = read_run_state(&ckpt)?;
    let mut loaded = load_trainer(&ckpt)?;
    if loaded.meta.counters.updates != state.updates {
        return Err(ExperimentError::config(
            state_path.display().to_string(),
            format!(
                "records {} updates but the checkpoint has {} (interrupted while saving?)",
                state.updates, loaded.meta.counters.updates
            ),
        ));
    }
    if state.stage >= cfg.curriculum.stages.len() {
        return Err(ExperimentError::config(
            state_path.display().to_string(),
            format!(
                "field `stage`: {} is beyond the curriculum's stages",
                state.stage
            ),
        ));
    }
    let mut env = stage_env(&cfg, &cfg.curriculum.stages[state.stage])?;
    loaded.resume_env(&ckpt, &mut env)?;
    truncate_csv(&out.join(EPISODES_CSV), state.rows.episodes)?;
    truncate_csv(&out.join(UPDATES_CSV), state.rows.updates)?;
    truncate_csv(&out.join(VALIDATION_CSV), state.rows.validation)?;
    if cfg.curriculum.bandit.is_some() {
        truncate_csv(&out.join(BANDIT_CSV), state.rows.bandit)?;
    }
    let logs = Logs::open(out, &cfg, &env, true)?;
    run_loop(&cfg, out, loaded.trainer, env, logs, state, opts, observer)
}

#[allow(clippy::too_many_arguments)]
fn run_loop(
    cfg: &ExperimentConfig,
    out: &Path,
    mut trainer: Trainer,
    mut env: TaskVecEnv,
    mut logs: Logs,
    mut state: RunState,
    opts: &RunOptions,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, ExperimentError> {
    let stages = &cfg.curriculum.stages;
    let by_episodes = cfg.total_episodes().is_some();
    let position = |state: &RunState, trainer: &Trainer| {
        if by_episodes {
            state.episodes_total
        } else {
            trainer.counters().global_step
        }
    };
    let start = (position(&state, &trainer), trainer.counters().global_step);
    let mut progress = Progress::new(cfg, opts.progress, start);
    let mut last_status: Option<Status> = None;
    let mut recent = PromotionWindow::from_codes(&state.recent_outcomes);
    let mut last_validation: Option<f64> = None;
    let stage_start_episode = |state: &RunState| state.episodes_total - state.episodes_in_stage;

    while !state.finished {
        if opts.stop_after_updates.is_some_and(|n| state.updates >= n) {
            break;
        }
        let clock = Instant::now();
        let stage_cfg = &stages[state.stage];
        let steps_in_stage = trainer.counters().step_in_stage;
        let eps = stage_cfg.epsilon(state.episodes_in_stage, steps_in_stage);
        let bandit = cfg.curriculum.bandit.as_ref().zip(state.bandit.as_mut());
        if let Some((b, s)) = bandit {
            env.set_vehicle_range(Some(s.choose(b, cfg.seed, state.updates + 1)));
        }
        let report = trainer.collect_and_update(&mut env, eps)?;
        state.updates = trainer.counters().updates;
        let bandit = cfg.curriculum.bandit.as_ref().zip(state.bandit.as_mut());
        if let Some((b, s)) = bandit {
            let step = s.learn(b, state.updates, &report.episodes);
            logs.bandit(&mut state.rows, &step)?;
        }
        for e in &report.episodes {
            state.episodes_total += 1;
            state.episodes_in_stage += 1;
            logs.episode(&mut state.rows, state.episodes_total, e)?;
            recent.record(stage_cfg, e.info[0] as u8);
        }
        observer.update_done(&trainer, &report);
        let steps_in_stage = trainer.counters().step_in_stage;
        let stage_end = stage_cfg.end(state.episodes_in_stage, steps_in_stage, &recent);
        let stage_over = stage_end.is_some();
        state.wall_train_s += clock.elapsed().as_secs_f64();
        logs.update(
            &mut state.rows,
            &report.metrics,
            state.episodes_in_stage,
            state.wall_train_s,
        )?;

        let clock = Instant::now();
        if let Some(end_reason) = stage_end {
            let dir = out.join(stage_policy_dir(state.stage));
            trainer.save_checkpoint(&dir, Some(&env))?;
            write_text(
                &dir.join(POLICY_TASK_FILE),
                &env.task_config().to_toml_string(),
            )?;
            write_text(&dir.join(EXPERIMENT_FILE), &cfg.to_toml_string())?;
            state.stages_done.push(StageSummary {
                name: stage_cfg.name.clone(),
                vehicles: stage_cfg.vehicles,
                start_episode: stage_start_episode(&state),
                end_episode: state.episodes_total,
                env_steps: steps_in_stage,
                end_reason,
                wall_train_s: state.wall_train_s + clock.elapsed().as_secs_f64(),
                policy: stage_policy_dir(state.stage),
            });
        }
        state.wall_train_s += clock.elapsed().as_secs_f64();

        let due = cfg.validation.every_updates > 0
            && (stage_over || state.updates.is_multiple_of(cfg.validation.every_updates));
        if due {
            let clock = Instant::now();
            let point = validate(cfg, &trainer, &state)?;
            logs.validation(&mut state.rows, &point)?;
            last_validation = Some(point.success);
            if let Some(best) =
                policy_selection::consider(cfg, out, &trainer, &env, &point, state.best.as_ref())?
            {
                state.best = Some(best);
            }
            state.wall_validation_s += clock.elapsed().as_secs_f64();
        }

        let clock = Instant::now();
        if stage_over {
            if state.stage + 1 == stages.len() {
                state.finished = true;
            } else {
                state.stage += 1;
                state.episodes_in_stage = 0;
                recent.clear();
                cfg.curriculum.switch_stage(&mut trainer, state.stage);
                env = stage_env(cfg, &stages[state.stage])?;
                observer.stage_started(state.stage, &trainer);
            }
        }
        let stopping = opts.stop_after_updates.is_some_and(|n| state.updates >= n)
            || (!state.finished && observer.stop_requested());
        let checkpoint_due = stage_over
            || stopping
            || (cfg.checkpoint_every_updates > 0
                && state.updates.is_multiple_of(cfg.checkpoint_every_updates));
        if checkpoint_due {
            logs.flush()?;
            state.recent_outcomes = recent.codes();
            save_run_checkpoint(out, &trainer, &env, &state)?;
        }
        state.wall_train_s += clock.elapsed().as_secs_f64();

        let status = Status {
            position: position(&state, &trainer),
            global_step: trainer.counters().global_step,
            stage: state.stage,
            stages: stages.len(),
            success: report
                .metrics
                .outcome_rates
                .first()
                .copied()
                .unwrap_or(f64::NAN),
            validation: last_validation,
        };
        progress.update(&status);
        last_status = Some(status);
        if stopping {
            break;
        }
    }
    progress.finish(last_status.as_ref());
    logs.flush()?;

    let resolve = |name: &str| {
        let dir = out.join(name);
        std::fs::canonicalize(&dir).unwrap_or(dir)
    };
    let final_policy = resolve(&stage_policy_dir(stages.len() - 1));
    let best_policy = state.best.as_ref().map(|_| resolve(BEST_POLICY_DIR));
    let shipped_policy = match (cfg.validation.ship, &best_policy) {
        (ShipPolicy::Best, Some(best)) => best.clone(),
        _ => final_policy.clone(),
    };
    let summary = RunSummary {
        method: cfg.method.clone(),
        seed: cfg.seed,
        completed: state.finished,
        train_seconds: state.wall_train_s,
        validation_seconds: state.wall_validation_s,
        episodes: state.episodes_total,
        env_steps: trainer.counters().global_step,
        updates: state.updates,
        stages: state.stages_done.clone(),
        final_policy,
        best_policy,
        best_validation: state.best.clone(),
        shipped_policy,
    };
    if state.finished {
        let json = serde_json::to_string_pretty(&summary).expect("a RunSummary always serializes");
        write_text(&out.join(SUMMARY_FILE), &json)?;
    }
    Ok(summary)
}

/// Greedy evaluation of the trainer's current policy on the validation seeds.
fn validate(
    cfg: &ExperimentConfig,
    trainer: &Trainer,
    state: &RunState,
) -> Result<ValidationPoint, ExperimentError> {
    let v = &cfg.validation;
    let agents = cfg.task.scenario.controlled_vehicles;
    if agents > 1 {
        return validate_multi_agent(cfg, trainer, state, agents);
    }
    let policy = Policy::from_trainer(trainer);
    let rep = evaluate_policy(
        &policy,
        &cfg.task,
        &v.vehicles,
        v.episodes,
        v.seed,
        "validation",
    )?;
    let n = rep.rows.len() as f64;
    let mean = |f: fn(&crate::eval_report::EvalRow) -> f64| rep.rows.iter().map(f).sum::<f64>() / n;
    Ok(ValidationPoint {
        update: state.updates,
        global_step: trainer.counters().global_step,
        episodes_total: state.episodes_total,
        stage: state.stage,
        success: mean(|r| r.success),
        collision: mean(|r| r.collision),
        timeout: mean(|r| r.timeout),
        offroad: mean(|r| r.offroad),
        success_by_n_sv: rep.rows.iter().map(|r| r.success).collect(),
        wall_train_s: state.wall_train_s,
    })
}

/// Validation of a multi-agent run: the policy drives all `agents` vehicles; its success is
/// the share of episodes in which every vehicle arrives (what the run is for), the other rates
/// are the agents'.
fn validate_multi_agent(
    cfg: &ExperimentConfig,
    trainer: &Trainer,
    state: &RunState,
    agents: usize,
) -> Result<ValidationPoint, ExperimentError> {
    let v = &cfg.validation;
    let mut policy = Policy::from_trainer(trainer);
    let rep = evaluate_multi_agent(
        &mut policy,
        &cfg.task,
        &[agents],
        &v.vehicles,
        v.episodes,
        v.seed,
    )
    .map_err(|e| ExperimentError::config(EXPERIMENT_FILE, e.to_string()))?;
    let n = rep.cells.len().max(1) as f64;
    let agent_pct =
        |c: &MultiAgentCell, k: usize| 100.0 * k as f64 / (c.episodes * c.agents).max(1) as f64;
    let mean = |f: &dyn Fn(&MultiAgentCell) -> f64| rep.cells.iter().map(f).sum::<f64>() / n;
    Ok(ValidationPoint {
        update: state.updates,
        global_step: trainer.counters().global_step,
        episodes_total: state.episodes_total,
        stage: state.stage,
        success: mean(&|c| c.all_arrived_pct),
        collision: mean(&|c| agent_pct(c, c.agent_collision)),
        timeout: mean(&|c| agent_pct(c, c.agent_timeout)),
        offroad: mean(&|c| agent_pct(c, c.agent_offroad)),
        success_by_n_sv: rep.cells.iter().map(|c| c.all_arrived_pct).collect(),
        wall_train_s: state.wall_train_s,
    })
}
