//! Assembly of one update's [`UpdateMetrics`] row from its finished episodes, the minibatch
//! steps' statistics and the wall-clock timings.

use crate::metrics::{EpisodeRecord, UpdateMetrics};
use crate::update::{LearnStats, StepSizes};
use crate::vec_env::EnvDescription;

/// Counters after the update, as the row reports them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowCounters {
    pub update: u64,
    pub global_step: u64,
    pub stage: usize,
    pub episodes_total: u64,
    /// Environment steps of this update (the batch).
    pub batch: u64,
}

/// Wall-clock seconds of the update.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Timings {
    /// Since the trainer was created or loaded.
    pub since_start_s: f64,
    pub rollout_s: f64,
    pub update_s: f64,
    /// Rollout and update together.
    pub total_s: f64,
}

/// The metrics row of an update.
pub(crate) fn update_metrics(
    counters: RowCounters,
    episodes: &[EpisodeRecord],
    env: Option<&EnvDescription>,
    sizes: StepSizes,
    learn: &LearnStats,
    explained_variance: f64,
    time: Timings,
) -> UpdateMetrics {
    let n_ep = episodes.len() as f64;
    let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| {
        if episodes.is_empty() {
            f64::NAN
        } else {
            episodes.iter().map(f).sum::<f64>() / n_ep
        }
    };
    let outcome_rates = match env.and_then(|d| d.outcome.as_ref()) {
        Some(outcome) => (0..outcome.names.len())
            .map(|code| {
                mean(&|e: &EpisodeRecord| {
                    let v = e.info.get(outcome.info_index).copied().unwrap_or(f64::NAN);
                    if v == code as f64 {
                        1.0
                    } else {
                        0.0
                    }
                })
            })
            .collect(),
        None => Vec::new(),
    };
    UpdateMetrics {
        update: counters.update,
        global_step: counters.global_step,
        stage: counters.stage,
        episodes_total: counters.episodes_total,
        episodes_finished: episodes.len() as u64,
        episode_return_mean: mean(&|e| e.episode_return),
        episode_length_mean: mean(&|e| e.length as f64),
        outcome_rates,
        clip_epsilon: sizes.clip_epsilon,
        actor_lr: sizes.actor_lr,
        critic_lr: sizes.critic_lr,
        policy_loss: learn.policy_loss,
        value_loss: learn.value_loss,
        entropy: learn.entropy,
        approx_kl: learn.approx_kl,
        clip_fraction: learn.clip_fraction,
        explained_variance,
        actor_grad_norm: learn.actor_grad_norm,
        critic_grad_norm: learn.critic_grad_norm,
        epochs_completed: learn.epochs_completed,
        gradient_steps: learn.gradient_steps,
        early_stopped: learn.early_stopped,
        wall_time_s: time.since_start_s,
        wall_rollout_s: time.rollout_s,
        wall_update_s: time.update_s,
        wall_sps: counters.batch as f64 / time.total_s.max(1e-12),
    }
}
