//! Rollout collection: `rollout_steps` steps of every env copy, actions sampled from the
//! policy, truncated episodes bootstrapped from their final observation, then GAE.
//!
//! The copies are split into fixed groups of `rollout_group_envs` consecutive copies
//! ([`PpoConfig::rollout_group_envs`]) where the env
//! allows it ([`VecEnv::groups`]); a group's whole rollout (batched inference of its copies,
//! sampling from its own generator, its env steps, GAE) runs as one task on the rayon pool.
//! So a rollout is one parallel phase instead of one per step, and the inference runs in
//! parallel too. An env that cannot be split is one group, stepped as a whole. The groups do not
//! depend on the thread count, nor do the results.

use crate::config::PpoConfig;
use crate::error::PpoError;
use crate::metrics::EpisodeRecord;
use crate::network::PolicyValueNet;
use crate::ppo_loss::log_softmax;
use crate::rollout::{RolloutBuffer, RolloutGroupMut};
use crate::vec_env::{EnvError, EnvGroup, StepBuffers, VecEnv};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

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

/// Per-step buffers of one group's rollout (allocated once per trainer).
#[derive(Clone, Debug)]
struct GroupCollector<S> {
    net_scratch: S,
    step_buf: StepBuffers,
    logits: Vec<f32>,
    values: Vec<f32>,
    log_probs_row: Vec<f64>,
    actions: Vec<u32>,
    boot_obs: Vec<f32>,
    boot_rows: Vec<usize>,
    boot_values: Vec<f32>,
    episodes: Vec<EpisodeRecord>,
}

/// The rollout's buffers, one set per group.
#[derive(Clone, Debug)]
pub(crate) struct RolloutCollector<S> {
    groups: Vec<GroupCollector<S>>,
}

/// What a group's rollout reads: the network, the config, where the rollout sits, the batch size.
struct Shared<'a, N> {
    net: &'a N,
    cfg: &'a PpoConfig,
    at: RolloutAt,
    num_envs: usize,
}

impl<S: Send> RolloutCollector<S> {
    /// No buffers yet (they are sized at the first rollout).
    pub fn new() -> Self {
        Self { groups: Vec::new() }
    }

    /// Fills `rollout` (GAE included) by stepping `env` from `next_obs` (updated to the
    /// observation after the rollout); returns the episodes that finished, ordered by step and
    /// then by copy.
    #[allow(clippy::too_many_arguments)]
    pub fn collect<N, E>(
        &mut self,
        net: &N,
        rng: &mut Pcg64,
        env: &mut E,
        rollout: &mut RolloutBuffer,
        next_obs: &mut [f32],
        cfg: &PpoConfig,
        at: RolloutAt,
    ) -> Result<Vec<EpisodeRecord>, PpoError>
    where
        N: PolicyValueNet<Scratch = S>,
        E: VecEnv + ?Sized,
    {
        let n = cfg.num_envs;
        let d = net.obs_dim();
        let info_dim = env.episode_info_dim();
        let shared = Shared {
            net,
            cfg,
            at,
            num_envs: n,
        };
        let group_envs = cfg.rollout_group_envs;
        let split = match env.groups(group_envs) {
            Some(mut env_groups) => {
                let sizes: Vec<usize> = env_groups.iter().map(|g| g.num_envs()).collect();
                check_groups(&env_groups, n, group_envs)?;
                self.ensure_groups(net, &sizes, info_dim);
                // One seed per group, drawn in order before the parallel phase.
                let seeds: Vec<u64> = sizes.iter().map(|_| rng.gen()).collect();
                env_groups
                    .par_iter_mut()
                    .zip(self.groups.par_iter_mut())
                    .zip(rollout.groups_mut(group_envs))
                    .zip(next_obs.par_chunks_mut(group_envs * d))
                    .zip(seeds)
                    .try_for_each(|((((env_group, collector), mut rows), obs), seed)| {
                        collector.collect(&shared, &mut **env_group, &mut rows, obs, seed)
                    })?;
                true
            }
            None => false,
        };
        if !split {
            self.ensure_groups(net, &[n], info_dim);
            let seed = rng.gen();
            let mut rows = rollout.groups_mut(n);
            let mut whole = WholeBatch { env, num_envs: n };
            self.groups[0].collect(&shared, &mut whole, &mut rows[0], next_obs, seed)?;
        }
        let mut episodes: Vec<EpisodeRecord> = Vec::new();
        for g in &mut self.groups {
            episodes.append(&mut g.episodes);
        }
        // The groups' records interleaved as one batch would have reported them (stable).
        episodes.sort_by_key(|e| (e.global_step, e.env_index));
        Ok(episodes)
    }

    /// One group collector per group size in `sizes` (kept when the sizes are unchanged).
    fn ensure_groups<N: PolicyValueNet<Scratch = S>>(
        &mut self,
        net: &N,
        sizes: &[usize],
        info_dim: usize,
    ) {
        let fits = self.groups.len() == sizes.len()
            && self
                .groups
                .iter()
                .zip(sizes)
                .all(|(g, &m)| g.actions.len() == m && g.step_buf.info_dim() == info_dim);
        if !fits {
            self.groups = sizes
                .iter()
                .map(|&m| GroupCollector::new(net, m, info_dim))
                .collect();
        }
    }
}

impl<S> GroupCollector<S> {
    fn new<N: PolicyValueNet<Scratch = S>>(net: &N, m: usize, info_dim: usize) -> Self {
        let (d, a) = (net.obs_dim(), net.num_actions());
        Self {
            net_scratch: net.new_scratch(),
            step_buf: StepBuffers::new(m, d, info_dim),
            logits: vec![0.0; m * a],
            values: vec![0.0; m],
            log_probs_row: vec![0.0; a],
            actions: vec![0; m],
            boot_obs: vec![0.0; m * d],
            boot_rows: Vec::with_capacity(m),
            boot_values: vec![0.0; m],
            episodes: Vec::new(),
        }
    }

    /// The whole rollout of one group: `obs` holds its copies' current observations (updated
    /// to those after the rollout), `rows` its block of the rollout buffer; actions are sampled
    /// from a generator seeded with `seed`.
    fn collect<N, G>(
        &mut self,
        shared: &Shared<'_, N>,
        env: &mut G,
        rows: &mut RolloutGroupMut<'_>,
        obs: &mut [f32],
        seed: u64,
    ) -> Result<(), PpoError>
    where
        N: PolicyValueNet<Scratch = S>,
        G: EnvGroup + ?Sized,
    {
        let Shared {
            net,
            cfg,
            at,
            num_envs,
        } = *shared;
        let m = rows.num_envs;
        let steps = rows.steps;
        let d = net.obs_dim();
        let a = net.num_actions();
        let gamma = cfg.gamma;
        let mut rng = Pcg64::seed_from_u64(seed);
        self.episodes.clear();
        for t in 0..steps {
            for j in 0..m {
                let k = j * steps + t;
                rows.obs[k * d..(k + 1) * d].copy_from_slice(&obs[j * d..(j + 1) * d]);
            }
            net.actor_forward_with(&mut self.net_scratch, obs, m, &mut self.logits);
            net.critic_forward_with(&mut self.net_scratch, obs, m, &mut self.values);
            for j in 0..m {
                let k = j * steps + t;
                log_softmax(&self.logits[j * a..(j + 1) * a], &mut self.log_probs_row);
                let action = sample_categorical(&self.log_probs_row, rng.gen::<f64>());
                self.actions[j] = action as u32;
                rows.actions[k] = action as u32;
                rows.log_probs[k] = self.log_probs_row[action] as f32;
                rows.values[k] = self.values[j];
            }
            env.step(&self.actions, &mut self.step_buf)?;
            let sb = &self.step_buf;
            self.boot_rows.clear();
            for j in 0..m {
                let k = j * steps + t;
                rows.rewards[k] = sb.rewards[j];
                let ended = sb.terminated[j] || sb.truncated[j];
                rows.dones[k] = if ended { 1.0 } else { 0.0 };
                if cfg.bootstrap_truncated && sb.truncated[j] && !sb.terminated[j] {
                    let row = self.boot_rows.len();
                    self.boot_obs[row * d..(row + 1) * d]
                        .copy_from_slice(&sb.final_obs[j * d..(j + 1) * d]);
                    self.boot_rows.push(j);
                }
            }
            if !self.boot_rows.is_empty() {
                let boot = self.boot_rows.len();
                net.critic_forward_with(
                    &mut self.net_scratch,
                    &self.boot_obs[..boot * d],
                    boot,
                    &mut self.boot_values,
                );
                for (b, &j) in self.boot_rows.iter().enumerate() {
                    rows.rewards[j * steps + t] += gamma * self.boot_values[b];
                }
            }
            let step_now = at.global_step + ((t + 1) * num_envs) as u64;
            for (k, e) in sb.episodes().iter().enumerate() {
                self.episodes.push(EpisodeRecord {
                    update: at.update,
                    global_step: step_now,
                    stage: at.stage,
                    env_index: e.env_index,
                    episode_return: e.episode_return,
                    length: e.length,
                    info: sb.episode_info(k).to_vec(),
                });
            }
            obs.copy_from_slice(&sb.obs);
        }
        net.critic_forward_with(&mut self.net_scratch, obs, m, &mut self.values);
        rows.compute_gae(&self.values, cfg.gamma, cfg.gae_lambda);
        Ok(())
    }
}

/// Errors unless `groups` are the consecutive groups of `group_envs` copies of `num_envs` that
/// [`VecEnv::groups`] promises.
fn check_groups(
    groups: &[Box<dyn EnvGroup + Send + '_>],
    num_envs: usize,
    group_envs: usize,
) -> Result<(), EnvError> {
    let mut first = 0;
    for g in groups {
        let expected = group_envs.min(num_envs - first.min(num_envs));
        if g.first_env() != first || g.num_envs() != expected || expected == 0 {
            return Err(EnvError::new(format!(
                "the env's groups are not consecutive groups of {group_envs} copies: one covers \
                 copies {}..{}, expected {first}..{}",
                g.first_env(),
                g.first_env() + g.num_envs(),
                first + expected
            )));
        }
        first += expected;
    }
    if first != num_envs {
        return Err(EnvError::new(format!(
            "the env's groups cover {first} copies of {num_envs}"
        )));
    }
    Ok(())
}

/// An env that cannot be split, as the one group of its rollout.
struct WholeBatch<'a, E: ?Sized> {
    env: &'a mut E,
    num_envs: usize,
}

impl<E: VecEnv + ?Sized> EnvGroup for WholeBatch<'_, E> {
    fn first_env(&self) -> usize {
        0
    }

    fn num_envs(&self) -> usize {
        self.num_envs
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        self.env.step(actions, out)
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
