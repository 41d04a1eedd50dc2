//! Rollout collection: `rollout_steps` batched steps of every env copy, one batched forward
//! pass of each network per step (all copies together), actions sampled from the policy,
//! truncated episodes bootstrapped from their final observation, then GAE.

use crate::config::PpoConfig;
use crate::error::PpoError;
use crate::metrics::EpisodeRecord;
use crate::network::PolicyValueNet;
use crate::ppo_loss::log_softmax;
use crate::rollout::RolloutBuffer;
use crate::vec_env::{StepBuffers, VecEnv};
use rand::Rng;
use rand_pcg::Pcg64;

/// Where the rollout sits in the run (for its episode records).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RolloutAt {
    /// 1-based index of the update the rollout belongs to.
    pub update: u64,
    /// Environment steps before the rollout.
    pub global_step: u64,
    /// Curriculum stage.
    pub stage: usize,
}

/// Per-step buffers of the rollout (allocated once per trainer).
#[derive(Clone, Debug)]
pub(crate) struct RolloutCollector {
    step_buf: StepBuffers,
    logits: Vec<f32>,
    values: Vec<f32>,
    log_probs_row: Vec<f64>,
    actions: Vec<u32>,
    boot_obs: Vec<f32>,
    boot_rows: Vec<usize>,
    boot_values: Vec<f32>,
}

impl RolloutCollector {
    /// Buffers for `num_envs` copies, `obs_dim` observations and `num_actions` actions.
    pub fn new(num_envs: usize, obs_dim: usize, num_actions: usize) -> Self {
        let (n, d, a) = (num_envs, obs_dim, num_actions);
        Self {
            step_buf: StepBuffers::new(n, d, 0),
            logits: vec![0.0; n * a],
            values: vec![0.0; n],
            log_probs_row: vec![0.0; a],
            actions: vec![0; n],
            boot_obs: vec![0.0; n * d],
            boot_rows: Vec::with_capacity(n),
            boot_values: vec![0.0; n],
        }
    }

    /// Fills `rollout` (GAE included) by stepping `env` from `next_obs` (updated to the
    /// observation after the rollout); returns the episodes that finished, in order.
    #[allow(clippy::too_many_arguments)]
    pub fn collect<N: PolicyValueNet, E: VecEnv + ?Sized>(
        &mut self,
        net: &mut N,
        rng: &mut Pcg64,
        env: &mut E,
        rollout: &mut RolloutBuffer,
        next_obs: &mut [f32],
        cfg: &PpoConfig,
        at: RolloutAt,
    ) -> Result<Vec<EpisodeRecord>, PpoError> {
        let n = cfg.num_envs;
        let d = net.obs_dim();
        let a = net.num_actions();
        let info_dim = env.episode_info_dim();
        if self.step_buf.info_dim() != info_dim {
            self.step_buf = StepBuffers::new(n, d, info_dim);
        }
        let gamma = cfg.gamma;
        let mut episodes = Vec::new();
        for t in 0..cfg.rollout_steps {
            let base = t * n;
            rollout.obs[base * d..(base + n) * d].copy_from_slice(next_obs);
            net.actor_forward(next_obs, n, &mut self.logits);
            net.critic_forward(next_obs, n, &mut self.values);
            for i in 0..n {
                log_softmax(&self.logits[i * a..(i + 1) * a], &mut self.log_probs_row);
                let action = sample_categorical(&self.log_probs_row, rng.gen::<f64>());
                self.actions[i] = action as u32;
                rollout.actions[base + i] = action as u32;
                rollout.log_probs[base + i] = self.log_probs_row[action] as f32;
                rollout.values[base + i] = self.values[i];
            }
            env.step(&self.actions, &mut self.step_buf)?;
            let sb = &self.step_buf;
            self.boot_rows.clear();
            for i in 0..n {
                rollout.rewards[base + i] = sb.rewards[i];
                let ended = sb.terminated[i] || sb.truncated[i];
                rollout.dones[base + i] = if ended { 1.0 } else { 0.0 };
                if cfg.bootstrap_truncated && sb.truncated[i] && !sb.terminated[i] {
                    let row = self.boot_rows.len();
                    self.boot_obs[row * d..(row + 1) * d]
                        .copy_from_slice(&sb.final_obs[i * d..(i + 1) * d]);
                    self.boot_rows.push(i);
                }
            }
            if !self.boot_rows.is_empty() {
                let rows = self.boot_rows.len();
                net.critic_forward(&self.boot_obs[..rows * d], rows, &mut self.boot_values);
                for (j, &i) in self.boot_rows.iter().enumerate() {
                    rollout.rewards[base + i] += gamma * self.boot_values[j];
                }
            }
            let step_now = at.global_step + ((t + 1) * n) as u64;
            for (k, e) in sb.episodes().iter().enumerate() {
                episodes.push(EpisodeRecord {
                    update: at.update,
                    global_step: step_now,
                    stage: at.stage,
                    env_index: e.env_index,
                    episode_return: e.episode_return,
                    length: e.length,
                    info: sb.episode_info(k).to_vec(),
                });
            }
            next_obs.copy_from_slice(&sb.obs);
        }
        net.critic_forward(next_obs, n, &mut self.values);
        rollout.compute_gae(&self.values, cfg.gamma, cfg.gae_lambda);
        Ok(episodes)
    }
}

/// Index drawn from the distribution `exp(log_probs)` by inverse CDF with `u ∈ [0, 1)`.
pub(crate) fn sample_categorical(log_probs: &[f64], u: f64) -> usize {
    let mut cumulative = 0.0;
    for (k, lp) in log_probs.iter().enumerate() {
        cumulative += lp.exp();
        if u < cumulative {
            return k;
        }
    }
    // Rounding can leave the total slightly below 1; the last action takes the remainder.
    log_probs.len() - 1
}

/// `1 − Var(y − ŷ) / Var(y)` (population variances), NaN when Var(y) = 0.
pub(crate) fn explained_variance(predicted: &[f32], target: &[f32]) -> f64 {
    let n = target.len() as f64;
    let mean_y = target.iter().map(|&v| v as f64).sum::<f64>() / n;
    let var_y = target
        .iter()
        .map(|&v| (v as f64 - mean_y).powi(2))
        .sum::<f64>()
        / n;
    // Two passes over the differences without storing them (no allocation per update).
    let diff = || {
        target
            .iter()
            .zip(predicted)
            .map(|(&y, &p)| y as f64 - p as f64)
    };
    let mean_d = diff().sum::<f64>() / n;
    let var_d = diff().map(|v| (v - mean_d).powi(2)).sum::<f64>() / n;
    if var_y == 0.0 {
        f64::NAN
    } else {
        1.0 - var_d / var_y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_follows_the_cdf() {
        let lp: Vec<f64> = [0.2f64, 0.5, 0.3].iter().map(|p| p.ln()).collect();
        assert_eq!(sample_categorical(&lp, 0.0), 0);
        assert_eq!(sample_categorical(&lp, 0.19), 0);
        assert_eq!(sample_categorical(&lp, 0.21), 1);
        assert_eq!(sample_categorical(&lp, 0.69), 1);
        assert_eq!(sample_categorical(&lp, 0.71), 2);
        assert_eq!(sample_categorical(&lp, 0.999_999_999), 2);
    }

    #[test]
    fn explained_variance_of_perfect_and_constant_predictions() {
        let y = [1.0f32, 2.0, 3.0];
        assert_eq!(explained_variance(&y, &y), 1.0);
        assert_eq!(explained_variance(&[2.0; 3], &y), 0.0);
        assert!(explained_variance(&y, &[1.0; 3]).is_nan());
    }
}
