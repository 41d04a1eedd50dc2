//! The minibatch update of one PPO iteration: `epochs` passes over the rollout in a fresh
//! random order, each minibatch's gradient (data-parallel, [`crate::gradient`]), the global
//! gradient-norm clipping, one Adam step per network, and the rollback to the state before the
//! update when a number turns non-finite.

use crate::adam::Adam;
use crate::config::PpoConfig;
use crate::error::PpoError;
use crate::gradient::{AdvantageScale, MinibatchGradient};
use crate::network::{ParamGroup, PolicyValueNet};
use crate::rollout::RolloutBuffer;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64;

/// The per-update arguments of the minibatch steps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepSizes {
    /// Clipping ε of the surrogate.
    pub clip_epsilon: f32,
    /// Actor learning rate (after annealing).
    pub actor_lr: f32,
    /// Critic learning rate (after annealing).
    pub critic_lr: f32,
}

/// What the update's minibatch steps measured (means over the steps taken).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LearnStats {
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    pub actor_grad_norm: f64,
    pub critic_grad_norm: f64,
    pub epochs_completed: u32,
    pub gradient_steps: u32,
    pub early_stopped: bool,
}

/// State restored when an update produces non-finite numbers.
#[derive(Clone, Debug, Default)]
struct Snapshot {
    actor: Vec<f32>,
    critic: Vec<f32>,
    actor_adam: Option<Adam>,
    critic_adam: Option<Adam>,
}

/// The networks' optimizers, borrowed together for an update.
pub(crate) struct Optimizers<'a> {
    pub actor: &'a mut Adam,
    pub critic: &'a mut Adam,
}

/// Buffers of the minibatch update (allocated once per trainer).
pub(crate) struct MinibatchUpdate<S> {
    indices: Vec<usize>,
    gradient: MinibatchGradient<S>,
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
    snapshot: Snapshot,
}

impl<S: Send> MinibatchUpdate<S> {
    /// Buffers for `net` and the batch and minibatch sizes of `cfg`.
    pub fn new<N: PolicyValueNet<Scratch = S>>(net: &N, cfg: &PpoConfig) -> Self {
        let actor_len = net.params(ParamGroup::Actor).len();
        let critic_len = net.params(ParamGroup::Critic).len();
        Self {
            indices: (0..cfg.batch_size()).collect(),
            gradient: MinibatchGradient::new(net, cfg.minibatch_size, actor_len, critic_len),
            actor_grads: vec![0.0; actor_len],
            critic_grads: vec![0.0; critic_len],
            snapshot: Snapshot::default(),
        }
    }

    /// The epochs of minibatch steps on `rollout` (its advantages and returns computed).
    ///
    /// On non-finite numbers the networks and optimizers are restored to their state before
    /// this call and [`PpoError::NonFinite`] names the first non-finite quantity.
    #[allow(clippy::too_many_arguments)]
    pub fn learn<N: PolicyValueNet<Scratch = S>>(
        &mut self,
        net: &mut N,
        opt: Optimizers<'_>,
        rng: &mut Pcg64,
        rollout: &RolloutBuffer,
        cfg: &PpoConfig,
        sizes: StepSizes,
        update: u64,
        step_before: u64,
    ) -> Result<LearnStats, PpoError> {
        let mut opt = opt;
        self.save_snapshot(net, &opt);
        match self.learn_inner(net, &mut opt, rng, rollout, cfg, sizes) {
            Ok(stats) => Ok(stats),
            Err(what) => {
                self.restore_snapshot(net, opt);
                tracing::error!(update, step_before, %what, "non-finite PPO update");
                Err(PpoError::NonFinite {
                    update,
                    global_step: step_before,
                    what,
                })
            }
        }
    }

    fn save_snapshot<N: PolicyValueNet>(&mut self, net: &N, opt: &Optimizers<'_>) {
        let s = &mut self.snapshot;
        s.actor.clear();
        s.actor.extend_from_slice(net.params(ParamGroup::Actor));
        s.critic.clear();
        s.critic.extend_from_slice(net.params(ParamGroup::Critic));
        match &mut s.actor_adam {
            Some(adam) => adam.clone_from(opt.actor),
            None => s.actor_adam = Some(opt.actor.clone()),
        }
        match &mut s.critic_adam {
            Some(adam) => adam.clone_from(opt.critic),
            None => s.critic_adam = Some(opt.critic.clone()),
        }
    }

    fn restore_snapshot<N: PolicyValueNet>(&self, net: &mut N, opt: Optimizers<'_>) {
        let s = &self.snapshot;
        net.params_and_grads_mut(ParamGroup::Actor)
            .0
            .copy_from_slice(&s.actor);
        net.params_and_grads_mut(ParamGroup::Critic)
            .0
            .copy_from_slice(&s.critic);
        if let (Some(a), Some(c)) = (&s.actor_adam, &s.critic_adam) {
            opt.actor.clone_from(a);
            opt.critic.clone_from(c);
        }
    }

    /// The epochs of minibatch steps; `Err` names the first non-finite quantity.
    fn learn_inner<N: PolicyValueNet<Scratch = S>>(
        &mut self,
        net: &mut N,
        opt: &mut Optimizers<'_>,
        rng: &mut Pcg64,
        rollout: &RolloutBuffer,
        cfg: &PpoConfig,
        sizes: StepSizes,
    ) -> Result<LearnStats, String> {
        let m = cfg.minibatch_size;
        let mut sums = LearnStats::default();
        'epochs: for epoch in 0..cfg.epochs {
            sums.epochs_completed += 1;
            // A fresh permutation of 0..batch per epoch, so that no shuffling state outlives
            // the update (resume needs only the generator).
            for (i, slot) in self.indices.iter_mut().enumerate() {
                *slot = i;
            }
            self.indices.shuffle(rng);
            for mb_index in 0..cfg.minibatches_per_epoch() {
                let idx = &self.indices[mb_index * m..(mb_index + 1) * m];
                let scale = (cfg.normalize_advantages && m > 1)
                    .then(|| AdvantageScale::of(idx.iter().map(|&k| rollout.advantages[k])));
                let losses = self.gradient.compute(
                    net,
                    rollout,
                    idx,
                    scale,
                    sizes.clip_epsilon,
                    cfg,
                    &mut self.actor_grads,
                    &mut self.critic_grads,
                );
                let pl = losses.policy;
                if let Some(target) = cfg.target_kl {
                    if pl.approx_kl > target as f64 {
                        sums.early_stopped = true;
                        break 'epochs;
                    }
                }
                let at = |what: &str| {
                    format!("{what} in epoch {} minibatch {}", epoch + 1, mb_index + 1)
                };
                for (what, v) in [
                    ("policy loss", pl.policy_loss),
                    ("value loss", losses.value_loss),
                    ("entropy", pl.entropy),
                ] {
                    if !v.is_finite() {
                        return Err(at(what));
                    }
                }
                let actor_norm = l2_norm(&self.actor_grads);
                let critic_norm = l2_norm(&self.critic_grads);
                let total_norm = (actor_norm * actor_norm + critic_norm * critic_norm).sqrt();
                if !total_norm.is_finite() {
                    return Err(at("gradient norm"));
                }
                if let Some(max_norm) = cfg.max_grad_norm {
                    clip_grad_norm(
                        [&mut self.actor_grads, &mut self.critic_grads],
                        max_norm,
                        total_norm,
                    );
                }
                let p = net.params_and_grads_mut(ParamGroup::Actor).0;
                opt.actor
                    .update(p, &self.actor_grads, sizes.actor_lr, &cfg.adam);
                let p = net.params_and_grads_mut(ParamGroup::Critic).0;
                opt.critic
                    .update(p, &self.critic_grads, sizes.critic_lr, &cfg.adam);

                sums.gradient_steps += 1;
                sums.policy_loss += pl.policy_loss;
                sums.value_loss += losses.value_loss;
                sums.entropy += pl.entropy;
                sums.approx_kl += pl.approx_kl;
                sums.clip_fraction += pl.clip_fraction;
                sums.actor_grad_norm += actor_norm;
                sums.critic_grad_norm += critic_norm;
            }
        }
        for group in [ParamGroup::Actor, ParamGroup::Critic] {
            if net.params(group).iter().any(|p| !p.is_finite()) {
                return Err(format!("{group:?} parameter after the update").to_lowercase());
            }
        }
        let steps = sums.gradient_steps as f64;
        let mean = |x: f64| if steps > 0.0 { x / steps } else { f64::NAN };
        Ok(LearnStats {
            policy_loss: mean(sums.policy_loss),
            value_loss: mean(sums.value_loss),
            entropy: mean(sums.entropy),
            approx_kl: mean(sums.approx_kl),
            clip_fraction: mean(sums.clip_fraction),
            actor_grad_norm: mean(sums.actor_grad_norm),
            critic_grad_norm: mean(sums.critic_grad_norm),
            ..sums
        })
    }
}

/// As `torch.nn.utils.clip_grad_norm_` over all parameters together: scales every gradient
/// by `max_norm / (total_norm + 1e-6)` when that is below 1.
fn clip_grad_norm(groups: [&mut [f32]; 2], max_norm: f32, total_norm: f64) {
    let coef = max_norm as f64 / (total_norm + 1e-6);
    if coef < 1.0 {
        for grads in groups {
            grads
                .iter_mut()
                .for_each(|g| *g = (*g as f64 * coef) as f32);
        }
    }
}

fn l2_norm(x: &[f32]) -> f64 {
    x.iter().map(|&v| v as f64 * v as f64).sum::<f64>().sqrt()
}
