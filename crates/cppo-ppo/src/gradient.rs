//! The data-parallel gradient of one PPO minibatch: the minibatch's rows are cut into chunks
//! of [`CHUNK_ROWS`] (a constant, not a function of the thread count), each chunk's forward
//! pass, losses and backward pass run as one task on the current rayon pool, and the chunks'
//! gradients and loss statistics are then summed in chunk order on the calling thread.
//!
//! Why it is bit-identical for any thread count: a chunk's result depends only on its rows and
//! the parameters (every matrix product runs on the task's own thread, see `matmul.rs`), and
//! the sum is always `chunk 0 + chunk 1 + …`, whichever thread computed which chunk.

use crate::config::PpoConfig;
use crate::network::PolicyValueNet;
use crate::ppo_loss::{policy_loss_and_grad_part, value_loss_and_grad_part, PolicyLossStats};
use crate::rollout::RolloutBuffer;
use rayon::prelude::*;

/// Rows per gradient chunk. 256 rows keep each matrix product large enough to run near the
/// kernel's speed (packing is amortised over 256 rows) while a 1,024-row minibatch still gives
/// 4 tasks, enough to keep 2 cores busy.
pub const CHUNK_ROWS: usize = 256;

/// One chunk's inputs, outputs and gradients (allocated once, reused every minibatch).
struct Chunk<S> {
    scratch: S,
    obs: Vec<f32>,
    actions: Vec<u32>,
    old_log_probs: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    old_values: Vec<f32>,
    logits: Vec<f32>,
    values: Vec<f32>,
    d_logits: Vec<f32>,
    d_values: Vec<f32>,
    log_probs_row: Vec<f64>,
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
    policy: PolicyLossStats,
    value_loss: f64,
}

/// Loss statistics of one minibatch (means over its rows).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MinibatchLosses {
    /// Clipped surrogate, entropy, approximate KL, clip fraction.
    pub policy: PolicyLossStats,
    /// `0.5 · mean((V − R)²)` (or its clipped form), before the coefficient.
    pub value_loss: f64,
}

/// Advantage normalisation of one minibatch: `(A − mean) / (std + 1e-8)`, mean and unbiased
/// std over the whole minibatch (as CleanRL / Stable-Baselines3), applied inside each chunk.
#[derive(Clone, Copy, Debug)]
pub struct AdvantageScale {
    mean: f64,
    denom: f64,
}

impl AdvantageScale {
    /// Mean and `std + 1e-8` of `x` (summed in order, in f64).
    pub fn of(x: impl Iterator<Item = f32> + Clone) -> Self {
        let n = x.clone().count() as f64;
        let mean = x.clone().map(|v| v as f64).sum::<f64>() / n;
        let var = x.map(|v| (v as f64 - mean).powi(2)).sum::<f64>() / (n - 1.0);
        Self {
            mean,
            denom: var.sqrt() + 1e-8,
        }
    }

    /// The normalised advantage.
    #[inline]
    pub fn apply(self, v: f32) -> f32 {
        ((v as f64 - self.mean) / self.denom) as f32
    }
}

/// Chunk buffers for minibatches of up to `minibatch_size` rows of one network.
pub(crate) struct MinibatchGradient<S> {
    chunks: Vec<Chunk<S>>,
}

impl<S: Send> MinibatchGradient<S> {
    /// Buffers for `net` and minibatches of `minibatch_size` rows.
    pub fn new<N: PolicyValueNet<Scratch = S>>(
        net: &N,
        minibatch_size: usize,
        actor_len: usize,
        critic_len: usize,
    ) -> Self {
        let (d, a) = (net.obs_dim(), net.num_actions());
        let chunks = (0..minibatch_size.div_ceil(CHUNK_ROWS))
            .map(|c| {
                let rows = CHUNK_ROWS.min(minibatch_size - c * CHUNK_ROWS);
                Chunk {
                    scratch: net.new_scratch(),
                    obs: vec![0.0; rows * d],
                    actions: vec![0; rows],
                    old_log_probs: vec![0.0; rows],
                    advantages: vec![0.0; rows],
                    returns: vec![0.0; rows],
                    old_values: vec![0.0; rows],
                    logits: vec![0.0; rows * a],
                    values: vec![0.0; rows],
                    d_logits: vec![0.0; rows * a],
                    d_values: vec![0.0; rows],
                    log_probs_row: vec![0.0; a],
                    actor_grads: vec![0.0; actor_len],
                    critic_grads: vec![0.0; critic_len],
                    policy: PolicyLossStats::default(),
                    value_loss: 0.0,
                }
            })
            .collect();
        Self { chunks }
    }

    /// Gradients of the PPO losses of the minibatch `rows` (indices into `rollout`) into
    /// `actor_grads` and `critic_grads` (overwritten), and the minibatch's loss statistics.
    /// `advantages` normalises the advantages (None: taken as they are).
    #[allow(clippy::too_many_arguments)]
    pub fn compute<N: PolicyValueNet<Scratch = S>>(
        &mut self,
        net: &N,
        rollout: &RolloutBuffer,
        rows: &[usize],
        advantages: Option<AdvantageScale>,
        clip_epsilon: f32,
        cfg: &PpoConfig,
        actor_grads: &mut [f32],
        critic_grads: &mut [f32],
    ) -> MinibatchLosses {
        assert_eq!(
            rows.len().div_ceil(CHUNK_ROWS),
            self.chunks.len(),
            "minibatch size fixed at construction"
        );
        let inv_rows = 1.0 / rows.len() as f64;
        let (d, a) = (net.obs_dim(), net.num_actions());
        self.chunks
            .par_iter_mut()
            .zip(rows.par_chunks(CHUNK_ROWS))
            .with_max_len(1)
            .for_each(|(c, idx)| {
                for (j, &k) in idx.iter().enumerate() {
                    if let Some(&ahead) = idx.get(j + PREFETCH_ROWS) {
                        prefetch(&rollout.obs[ahead * d..(ahead + 1) * d]);
                    }
                    copy_row(
                        &mut c.obs[j * d..(j + 1) * d],
                        &rollout.obs[k * d..(k + 1) * d],
                    );
                    c.actions[j] = rollout.actions[k];
                    c.old_log_probs[j] = rollout.log_probs[k];
                    let adv = rollout.advantages[k];
                    c.advantages[j] = advantages.map_or(adv, |s| s.apply(adv));
                    c.returns[j] = rollout.returns[k];
                    c.old_values[j] = rollout.values[k];
                }
                let m = idx.len();
                net.actor_forward_with(&mut c.scratch, &c.obs, m, &mut c.logits);
                c.policy = policy_loss_and_grad_part(
                    &c.logits,
                    a,
                    &c.actions,
                    &c.old_log_probs,
                    &c.advantages,
                    clip_epsilon,
                    cfg.entropy_coef,
                    inv_rows,
                    &mut c.d_logits,
                    &mut c.log_probs_row,
                );
                net.critic_forward_with(&mut c.scratch, &c.obs, m, &mut c.values);
                c.value_loss = value_loss_and_grad_part(
                    &c.values,
                    &c.returns,
                    &c.old_values,
                    cfg.value_clip,
                    cfg.value_loss_coef,
                    inv_rows,
                    &mut c.d_values,
                );
                net.actor_backward_with(&mut c.scratch, &c.obs, &c.d_logits, &mut c.actor_grads);
                net.critic_backward_with(&mut c.scratch, &c.obs, &c.d_values, &mut c.critic_grads);
            });
        // The fixed-order reduction.
        let mut losses = MinibatchLosses::default();
        actor_grads.copy_from_slice(&self.chunks[0].actor_grads);
        critic_grads.copy_from_slice(&self.chunks[0].critic_grads);
        for (i, c) in self.chunks.iter().enumerate() {
            if i > 0 {
                add_assign(actor_grads, &c.actor_grads);
                add_assign(critic_grads, &c.critic_grads);
            }
            let p = &mut losses.policy;
            p.policy_loss += c.policy.policy_loss;
            p.entropy += c.policy.entropy;
            p.approx_kl += c.policy.approx_kl;
            p.clip_fraction += c.policy.clip_fraction;
            losses.value_loss += c.value_loss;
        }
        losses
    }
}

/// How many rows ahead the gather asks for an observation row's cache lines.
const PREFETCH_ROWS: usize = 6;

/// Asks the CPU to bring `row`'s cache lines into L1 (a hint; no effect on results).
#[inline]
fn prefetch(row: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    for line in row.chunks(16) {
        // SAFETY: a prefetch never faults and reads nothing the program sees; the address
        // lies inside `row`.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                line.as_ptr().cast(),
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = row;
}

/// `dst = src` for one observation row, inlined: a `memcpy` call per 69-float row cost more
/// than the copy (3.6 % of a training run's samples, `perf record`).
#[inline]
fn copy_row(dst: &mut [f32], src: &[f32]) {
    let mut d = dst.chunks_exact_mut(8);
    let mut s = src.chunks_exact(8);
    for (a, b) in d.by_ref().zip(s.by_ref()) {
        a.copy_from_slice(b);
    }
    for (a, &b) in d.into_remainder().iter_mut().zip(s.remainder()) {
        *a = b;
    }
}

fn add_assign(sum: &mut [f32], x: &[f32]) {
    sum.iter_mut().zip(x).for_each(|(s, &v)| *s += v);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::activation::Activation;
    use crate::network::{MlpActorCritic, ParamGroup};
    use crate::ppo_loss::{log_softmax, policy_loss_and_grad, value_loss_and_grad};
    use rand::{Rng, SeedableRng};

    #[test]
    fn chunked_gradient_equals_the_whole_minibatch_gradient() {
        let (d, a, rows) = (7, 5, 640);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let mut net = MlpActorCritic::new(d, a, &[16], &[8], Activation::Tanh, &mut rng);
        let mut ro = RolloutBuffer::new(rows, 1, d);
        ro.obs
            .iter_mut()
            .for_each(|x| *x = rng.gen_range(-1.0..1.0));
        let mut lp = vec![0.0f64; a];
        let mut logits = vec![0.0f32; rows * a];
        net.actor_forward(&ro.obs, rows, &mut logits);
        for k in 0..rows {
            ro.actions[k] = rng.gen_range(0..a as u32);
            log_softmax(&logits[k * a..(k + 1) * a], &mut lp);
            // Old log-probabilities near the current ones: all three clipping regimes occur.
            ro.log_probs[k] = (lp[ro.actions[k] as usize] + rng.gen_range(-0.4..0.4)) as f32;
            ro.advantages[k] = rng.gen_range(-2.0..2.0);
            ro.returns[k] = rng.gen_range(-1.0..1.0);
            ro.values[k] = ro.returns[k] + rng.gen_range(-0.5..0.5);
        }
        let cfg = PpoConfig {
            entropy_coef: 0.03,
            value_clip: Some(0.2),
            ..PpoConfig::default()
        };
        // A shuffled minibatch of all rows, as the update draws it.
        let mut idx: Vec<usize> = (0..rows).collect();
        idx.reverse();
        let scale = AdvantageScale::of(idx.iter().map(|&k| ro.advantages[k]));
        let actor_len = net.params(ParamGroup::Actor).len();
        let critic_len = net.params(ParamGroup::Critic).len();
        let mut chunked = MinibatchGradient::new(&net, rows, actor_len, critic_len);
        let (mut ga, mut gc) = (vec![0.0; actor_len], vec![0.0; critic_len]);
        let losses = chunked.compute(&net, &ro, &idx, Some(scale), 0.2, &cfg, &mut ga, &mut gc);

        // The same minibatch in one piece through the single-caller API.
        let gather = |v: &[f32]| idx.iter().map(|&k| v[k]).collect::<Vec<f32>>();
        let obs: Vec<f32> = idx
            .iter()
            .flat_map(|&k| ro.obs[k * d..(k + 1) * d].to_vec())
            .collect();
        let adv: Vec<f32> = gather(&ro.advantages)
            .into_iter()
            .map(|v| scale.apply(v))
            .collect();
        let actions: Vec<u32> = idx.iter().map(|&k| ro.actions[k]).collect();
        net.actor_forward(&obs, rows, &mut logits);
        let mut d_logits = vec![0.0; rows * a];
        let pl = policy_loss_and_grad(
            &logits,
            a,
            &actions,
            &gather(&ro.log_probs),
            &adv,
            0.2,
            cfg.entropy_coef,
            &mut d_logits,
            &mut lp,
        );
        let mut values = vec![0.0; rows];
        net.critic_forward(&obs, rows, &mut values);
        let mut d_values = vec![0.0; rows];
        let vl = value_loss_and_grad(
            &values,
            &gather(&ro.returns),
            &gather(&ro.values),
            cfg.value_clip,
            cfg.value_loss_coef,
            &mut d_values,
        );
        net.actor_backward(&obs, &d_logits);
        net.critic_backward(&obs, &d_values);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-5 * (1.0 + y.abs());
        assert!(pl.clip_fraction > 0.05 && pl.clip_fraction < 0.95);
        assert!(close(losses.policy.policy_loss, pl.policy_loss));
        assert!(close(losses.policy.entropy, pl.entropy));
        assert!(close(losses.policy.approx_kl, pl.approx_kl));
        assert_eq!(losses.policy.clip_fraction, pl.clip_fraction);
        assert!(close(losses.value_loss, vl));
        for (group, got) in [(ParamGroup::Actor, &ga), (ParamGroup::Critic, &gc)] {
            let want = net.params_and_grads_mut(group).1.to_vec();
            for (i, (&g, &w)) in got.iter().zip(&want).enumerate() {
                assert!(
                    close(g as f64, w as f64),
                    "{group:?} gradient {i}: {g} vs {w}"
                );
            }
        }
    }

    #[test]
    fn advantage_scale_is_the_unbiased_standardisation() {
        let x = [1.0f32, 2.0, 4.0, 9.0];
        let s = AdvantageScale::of(x.iter().copied());
        let y: Vec<f32> = x.iter().map(|&v| s.apply(v)).collect();
        let mean: f32 = y.iter().sum::<f32>() / 4.0;
        let var: f32 = y.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / 3.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-5);
    }
}
