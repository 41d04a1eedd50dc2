//! The PPO loop: collect a rollout from a [`VecEnv`], compute GAE, run epochs of clipped
//! minibatch updates. Usable incrementally (one update per call) so that a curriculum can
//! change environments, stages and the clipping ε between calls (ε is an argument of
//! every update).

use crate::adam::Adam;
use crate::awake_workers::with_workers_awake;
use crate::config::{ConfigError, PpoConfig};
use crate::error::PpoError;
use crate::metrics::EpisodeRecord;
use crate::metrics::UpdateMetrics;
use crate::network::{MlpActorCritic, ParamGroup, PolicyValueNet};
use crate::rollout::RolloutBuffer;
use crate::rollout_collection::{explained_variance, RolloutAt, RolloutCollector};
use crate::update::{MinibatchUpdate, Optimizers, StepSizes};
use crate::update_metrics::{update_metrics, RowCounters, Timings};
use crate::vec_env::{EnvDescription, VecEnv};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Progress counters, saved in checkpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Completed updates.
    pub updates: u64,
    /// Environment steps collected (all copies).
    pub global_step: u64,
    /// Finished episodes.
    pub episodes: u64,
    /// Current curriculum stage (0-based).
    pub stage: usize,
    /// Environment steps collected in the current stage.
    pub step_in_stage: u64,
}

/// Output of one update: its metrics and the episodes that finished during its rollout.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// Metrics row.
    pub metrics: UpdateMetrics,
    /// Finished episodes, in the order they finished.
    pub episodes: Vec<EpisodeRecord>,
}

/// A PPO trainer owning the networks, both Adam optimizers, the generator and the rollout.
///
/// Deterministic: the same configuration (seed included), environment and call sequence give
/// bit-identical parameters for any number of threads of the rayon pool it runs in (the
/// minibatch gradient is data-parallel over fixed chunks summed in a fixed order, see
/// [`crate::gradient`]).
pub struct Trainer<N: PolicyValueNet = MlpActorCritic> {
    pub(crate) config: PpoConfig,
    pub(crate) net: N,
    pub(crate) actor_adam: Adam,
    pub(crate) critic_adam: Adam,
    pub(crate) rng: Pcg64,
    pub(crate) counters: Counters,
    /// Observation of each env copy that the next rollout step acts on.
    pub(crate) next_obs: Vec<f32>,
    /// Whether `next_obs` belongs to the env being trained on (false after `begin_stage`).
    pub(crate) env_ready: bool,
    /// Description of the last env trained on (stored in checkpoints).
    pub(crate) env_description: Option<EnvDescription>,
    rollout: RolloutBuffer,
    collector: RolloutCollector<N::Scratch>,
    minibatch: MinibatchUpdate<N::Scratch>,
    started: Instant,
}

impl Trainer<MlpActorCritic> {
    /// A trainer with the paper's MLPs for `obs_dim` inputs and `num_actions` actions,
    /// initialised from `config.seed`.
    pub fn new(config: PpoConfig, obs_dim: usize, num_actions: usize) -> Result<Self, PpoError> {
        config.validate()?;
        if obs_dim == 0 || num_actions == 0 {
            return Err(PpoError::EnvMismatch(format!(
                "observation length {obs_dim} and action count {num_actions} must be positive"
            )));
        }
        let mut rng = Pcg64::seed_from_u64(config.seed);
        let net = MlpActorCritic::new(
            obs_dim,
            num_actions,
            &config.actor_hidden,
            &config.critic_hidden,
            config.activation,
            &mut rng,
        );
        Self::with_network(config, net, rng)
    }
}

impl<N: PolicyValueNet> Trainer<N> {
    /// A trainer around an already initialised network; `rng` continues from its init.
    pub fn with_network(config: PpoConfig, net: N, rng: Pcg64) -> Result<Self, PpoError> {
        config.validate()?;
        let (n, d) = (config.num_envs, net.obs_dim());
        let actor_len = net.params(ParamGroup::Actor).len();
        let critic_len = net.params(ParamGroup::Critic).len();
        Ok(Self {
            rollout: RolloutBuffer::new(config.rollout_steps, n, d),
            collector: RolloutCollector::new(),
            minibatch: MinibatchUpdate::new(&net, &config),
            actor_adam: Adam::new(actor_len),
            critic_adam: Adam::new(critic_len),
            next_obs: vec![0.0; n * d],
            env_ready: false,
            env_description: None,
            counters: Counters::default(),
            started: Instant::now(),
            config,
            net,
            rng,
        })
    }

    /// The resolved configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// Progress counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The networks.
    pub fn network(&self) -> &N {
        &self.net
    }

    /// The networks, mutable (for loading weights).
    pub fn network_mut(&mut self) -> &mut N {
        &mut self.net
    }

    /// Actor and critic optimizer states.
    pub fn optimizers(&self) -> (&Adam, &Adam) {
        (&self.actor_adam, &self.critic_adam)
    }

    /// Starts curriculum stage `stage`: resets the steps-in-stage counter and marks the env as
    /// new, so the next update resets it (networks and optimizers are kept).
    pub fn begin_stage(&mut self, stage: usize) {
        self.counters.stage = stage;
        self.counters.step_in_stage = 0;
        self.env_ready = false;
    }

    /// Forgets both optimizers' moments and step counts.
    pub fn reset_optimizers(&mut self) {
        self.actor_adam.reset();
        self.critic_adam.reset();
    }

    /// Re-initialises the critic (orthogonal, from the trainer's generator) and its optimizer.
    pub fn reset_critic(&mut self) {
        self.net.reset_critic(&mut self.rng);
        self.critic_adam.reset();
    }

    /// Checks that `env` fits this trainer.
    pub fn check_env<E: VecEnv + ?Sized>(&self, env: &E) -> Result<(), PpoError> {
        if env.num_envs() != self.config.num_envs {
            return Err(PpoError::EnvMismatch(format!(
                "config num_envs = {} but the environment has {} copies",
                self.config.num_envs,
                env.num_envs()
            )));
        }
        if env.obs_dim() != self.net.obs_dim() {
            return Err(PpoError::EnvMismatch(format!(
                "observation length: networks take {}, environment gives {}",
                self.net.obs_dim(),
                env.obs_dim()
            )));
        }
        if env.num_actions() != self.net.num_actions() {
            return Err(PpoError::EnvMismatch(format!(
                "action count: networks give {}, environment takes {}",
                self.net.num_actions(),
                env.num_actions()
            )));
        }
        Ok(())
    }

    /// Resets `env` with a seed drawn from the trainer's generator and starts acting on it.
    pub fn reset_env<E: VecEnv + ?Sized>(&mut self, env: &mut E) -> Result<(), PpoError> {
        self.check_env(env)?;
        let seed: u64 = self.rng.gen();
        env.reset(seed, &mut self.next_obs)?;
        self.env_description = Some(env.description());
        self.env_ready = true;
        Ok(())
    }

    /// Continues on `env` after a checkpoint load: restores its saved state (from
    /// [`crate::checkpoint::LoadedTrainer::env_state`]) so that training continues
    /// bit-identically; without a state, resets it instead.
    pub fn resume_env<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        env_state: Option<&[u8]>,
    ) -> Result<(), PpoError> {
        self.check_env(env)?;
        match env_state {
            Some(state) if self.env_ready => {
                env.restore_state(state)?;
                self.env_description = Some(env.description());
                Ok(())
            }
            _ => self.reset_env(env),
        }
    }

    /// One update with clipping parameter `clip_epsilon`: a rollout of `rollout_steps` on every
    /// copy, GAE, then `epochs` passes of minibatch steps.
    ///
    /// On non-finite numbers the networks and optimizers are restored to their state before
    /// this call and [`PpoError::NonFinite`] is returned.
    pub fn collect_and_update<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        clip_epsilon: f32,
    ) -> Result<UpdateReport, PpoError> {
        if !(clip_epsilon.is_finite() && clip_epsilon > 0.0 && clip_epsilon < 1.0) {
            return Err(ConfigError::new(
                "clip_epsilon",
                format!("a clipping ε in (0, 1), got {clip_epsilon}"),
            )
            .into());
        }
        self.check_env(env)?;
        if !self.env_ready {
            self.reset_env(env)?;
        }
        let start = Instant::now();
        let step_before = self.counters.global_step;
        let update = self.counters.updates + 1;
        let frac = if self.config.anneal_lr {
            (1.0 - step_before as f64 / self.config.total_env_steps as f64).max(0.0) as f32
        } else {
            1.0
        };
        let sizes = StepSizes {
            clip_epsilon,
            actor_lr: self.config.actor_lr * frac,
            critic_lr: self.config.critic_lr * frac,
        };
        let at = RolloutAt {
            update,
            global_step: step_before,
            stage: self.counters.stage,
        };
        // The rollout and the minibatch steps alternate short parallel and serial phases; the
        // pool's other threads stay awake between them (see `awake_workers`).
        let (episodes, rollout_s, explained_variance, learn, update_s) =
            with_workers_awake(|| -> Result<_, PpoError> {
                let episodes = self.collector.collect(
                    &self.net,
                    &mut self.rng,
                    env,
                    &mut self.rollout,
                    &mut self.next_obs,
                    &self.config,
                    at,
                )?;
                let rollout_s = start.elapsed().as_secs_f64();
                let explained_variance =
                    explained_variance(&self.rollout.values, &self.rollout.returns);

                let learn_start = Instant::now();
                let optimizers = Optimizers {
                    actor: &mut self.actor_adam,
                    critic: &mut self.critic_adam,
                };
                let learn = self.minibatch.learn(
                    &mut self.net,
                    optimizers,
                    &mut self.rng,
                    &self.rollout,
                    &self.config,
                    sizes,
                    update,
                    step_before,
                )?;
                let update_s = learn_start.elapsed().as_secs_f64();
                Ok((episodes, rollout_s, explained_variance, learn, update_s))
            })?;

        let batch = self.config.batch_size() as u64;
        self.counters.updates = update;
        self.counters.global_step += batch;
        self.counters.step_in_stage += batch;
        self.counters.episodes += episodes.len() as u64;
        let total_s = start.elapsed().as_secs_f64();
        let metrics: UpdateMetrics = update_metrics(
            RowCounters {
                update,
                global_step: self.counters.global_step,
                stage: self.counters.stage,
                episodes_total: self.counters.episodes,
                batch,
            },
            &episodes,
            self.env_description.as_ref(),
            sizes,
            &learn,
            explained_variance,
            Timings {
                since_start_s: self.started.elapsed().as_secs_f64(),
                rollout_s,
                update_s,
                total_s,
            },
        );
        tracing::debug!(
            update,
            global_step = metrics.global_step,
            return_mean = metrics.episode_return_mean,
            approx_kl = metrics.approx_kl,
            "PPO update"
        );
        Ok(UpdateReport { metrics, episodes })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cartpole::CartPoleVecEnv;
    use crate::vec_env::{EnvDescription, StepBuffers};

    fn small_config() -> PpoConfig {
        PpoConfig {
            num_envs: 4,
            rollout_steps: 16,
            minibatch_size: 32,
            epochs: 2,
            ..PpoConfig::cartpole()
        }
    }

    #[test]
    fn mismatched_envs_are_rejected_with_the_mismatch() {
        let mut t = Trainer::new(small_config(), 4, 2).unwrap();
        let err = t
            .collect_and_update(&mut CartPoleVecEnv::new(3), 0.2)
            .unwrap_err();
        assert!(err.to_string().contains("num_envs = 4"), "{err}");
        let mut t = Trainer::new(small_config(), 5, 2).unwrap();
        let err = t
            .collect_and_update(&mut CartPoleVecEnv::new(4), 0.2)
            .unwrap_err();
        assert!(err.to_string().contains("observation length"), "{err}");
        let err = t
            .collect_and_update(&mut CartPoleVecEnv::new(4), 1.5)
            .unwrap_err();
        assert!(err.to_string().contains("clip_epsilon"), "{err}");
    }

    #[test]
    fn an_update_counts_steps_and_changes_the_policy() {
        let mut t = Trainer::new(small_config(), 4, 2).unwrap();
        let mut env = CartPoleVecEnv::new(4);
        let before = t.network().params(ParamGroup::Actor).to_vec();
        let r = t.collect_and_update(&mut env, 0.2).unwrap();
        assert_eq!(r.metrics.global_step, 64);
        assert_eq!(r.metrics.gradient_steps, 4);
        assert_eq!(t.counters().updates, 1);
        assert_ne!(before, t.network().params(ParamGroup::Actor));
        assert!(r.metrics.approx_kl >= 0.0 && r.metrics.entropy > 0.0);
    }

    #[test]
    fn non_finite_loss_stops_with_the_update_and_restores_parameters() {
        let mut t = Trainer::new(small_config(), 4, 2).unwrap();
        let mut env = CartPoleVecEnv::new(4);
        t.collect_and_update(&mut env, 0.2).unwrap();
        // Poison the critic's output bias: the values and the value loss become infinite.
        let bias = t.network().critic.layers()[1].bias_offset;
        t.network_mut().critic.params_mut()[bias] = f32::INFINITY;
        let poisoned_actor = t.network().params(ParamGroup::Actor).to_vec();
        let err = t.collect_and_update(&mut env, 0.2).unwrap_err();
        match &err {
            PpoError::NonFinite { update, what, .. } => {
                assert_eq!(*update, 2);
                assert!(what.contains("loss"), "{what}");
            }
            other => panic!("unexpected {other}"),
        }
        assert!(err.to_string().contains("update 2"));
        assert_eq!(t.network().params(ParamGroup::Actor), &poisoned_actor[..]);
        assert_eq!(t.network().critic.params()[bias], f32::INFINITY);
    }

    #[test]
    fn target_kl_stops_epochs_early() {
        let cfg = PpoConfig {
            target_kl: Some(1e-9),
            epochs: 10,
            ..small_config()
        };
        let mut t = Trainer::new(cfg, 4, 2).unwrap();
        let r = t
            .collect_and_update(&mut CartPoleVecEnv::new(4), 0.2)
            .unwrap();
        assert!(r.metrics.early_stopped);
        assert!(r.metrics.gradient_steps < 20);
        assert!(r.metrics.gradient_steps >= 1);
    }

    #[test]
    fn same_seed_gives_identical_parameters() {
        let run = || {
            let mut t = Trainer::new(small_config(), 4, 2).unwrap();
            let mut env = CartPoleVecEnv::new(4);
            for _ in 0..3 {
                t.collect_and_update(&mut env, 0.2).unwrap();
            }
            t.network().params(ParamGroup::Actor).to_vec()
        };
        let (a, b) = (run(), run());
        assert_eq!(
            a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }

    /// Parameters (actor then critic, as bits) and Adam moments after `updates` updates in a
    /// dedicated rayon pool of `threads` threads.
    fn bits_after(cfg: &PpoConfig, threads: usize, updates: usize) -> Vec<u32> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut t = Trainer::new(cfg.clone(), 4, 2).unwrap();
            let mut env = CartPoleVecEnv::new(cfg.num_envs);
            for _ in 0..updates {
                t.collect_and_update(&mut env, 0.2).unwrap();
            }
            let (actor_adam, critic_adam) = t.optimizers();
            t.network()
                .params(ParamGroup::Actor)
                .iter()
                .chain(t.network().params(ParamGroup::Critic))
                .chain(&actor_adam.exp_avg_sq)
                .chain(&critic_adam.exp_avg)
                .map(|x| x.to_bits())
                .collect()
        })
    }

    #[test]
    fn parameters_are_bit_identical_for_1_2_and_3_threads() {
        // 20 copies in rollout groups of 8, 8 and 4 copies; 640-row minibatches: chunks of 256,
        // 256 and 128 rows; so that 2 and 3 threads split the work differently and the short
        // last group and chunk are exercised.
        let cfg = PpoConfig {
            num_envs: 20,
            rollout_group_envs: 8,
            rollout_steps: 32,
            minibatch_size: 640,
            epochs: 2,
            ..PpoConfig::cartpole()
        };
        assert_eq!(cfg.minibatch_size.div_ceil(crate::gradient::CHUNK_ROWS), 3);
        assert_eq!(cfg.num_envs.div_ceil(cfg.rollout_group_envs), 3);
        let one = bits_after(&cfg, 1, 3);
        assert_eq!(one, bits_after(&cfg, 2, 3), "2 threads differ from 1");
        assert_eq!(one, bits_after(&cfg, 3, 3), "3 threads differ from 1");
        // And the comparison can fail: one update more changes the parameters.
        assert_ne!(one, bits_after(&cfg, 1, 4));
    }

    /// One-step episodes: the outcome code (episode info 0) is the action taken.
    struct OutcomeEnv;

    impl VecEnv for OutcomeEnv {
        fn description(&self) -> EnvDescription {
            EnvDescription {
                name: "outcome".into(),
                obs_shape: vec![1],
                action_names: vec!["a".into(), "b".into()],
                episode_info: vec!["outcome".into(), "n_car".into()],
                outcome: Some(crate::vec_env::OutcomeField {
                    info_index: 0,
                    names: vec!["success".into(), "collision".into()],
                }),
                extra: serde_json::Value::Null,
            }
        }
        fn num_envs(&self) -> usize {
            4
        }
        fn obs_dim(&self) -> usize {
            1
        }
        fn num_actions(&self) -> usize {
            2
        }
        fn episode_info_dim(&self) -> usize {
            2
        }
        fn reset(&mut self, _seed: u64, obs: &mut [f32]) -> Result<(), crate::EnvError> {
            obs.fill(1.0);
            Ok(())
        }
        fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), crate::EnvError> {
            out.clear_episodes();
            for (i, &a) in actions.iter().enumerate() {
                out.rewards[i] = a as f32;
                out.terminated[i] = true;
                out.truncated[i] = false;
                out.obs[i] = 1.0;
                out.final_obs[i] = 1.0;
                let stats = crate::vec_env::EpisodeStats {
                    env_index: i,
                    episode_return: a as f64,
                    length: 1,
                };
                out.push_episode(stats, &[a as f64, 3.0]);
            }
            Ok(())
        }
    }

    #[test]
    fn outcome_rates_and_episode_info_follow_the_env() {
        let mut t = Trainer::new(small_config(), 1, 2).unwrap();
        let r = t.collect_and_update(&mut OutcomeEnv, 0.2).unwrap();
        assert_eq!(r.episodes.len(), 64);
        assert_eq!(r.metrics.episodes_finished, 64);
        let collisions = r.episodes.iter().filter(|e| e.info[0] == 1.0).count() as f64 / 64.0;
        assert_eq!(r.metrics.outcome_rates, vec![1.0 - collisions, collisions]);
        assert_eq!(r.metrics.episode_return_mean, collisions);
        assert!(r.episodes.iter().all(|e| e.info[1] == 3.0 && e.length == 1));
        // The policy learns that action 1 pays.
        for _ in 0..30 {
            t.collect_and_update(&mut OutcomeEnv, 0.2).unwrap();
        }
        let r = t.collect_and_update(&mut OutcomeEnv, 0.2).unwrap();
        assert!(
            r.metrics.outcome_rates[1] > 0.9,
            "{:?}",
            r.metrics.outcome_rates
        );
    }

    #[test]
    fn stages_reset_the_env_and_the_stage_counters_and_keep_the_networks() {
        let mut t = Trainer::new(small_config(), 4, 2).unwrap();
        let mut env = CartPoleVecEnv::new(4);
        t.collect_and_update(&mut env, 0.2).unwrap();
        let actor = t.network().params(ParamGroup::Actor).to_vec();
        t.begin_stage(2);
        assert_eq!(t.network().params(ParamGroup::Actor), &actor[..]);
        assert_eq!(t.counters().step_in_stage, 0);
        let mut other = CartPoleVecEnv::new(4);
        let r = t.collect_and_update(&mut other, 0.15).unwrap();
        assert_eq!((r.metrics.stage, t.counters().step_in_stage), (2, 64));
        assert_eq!(r.metrics.clip_epsilon, 0.15);
        let critic = t.network().params(ParamGroup::Critic).to_vec();
        t.reset_critic();
        assert_ne!(t.network().params(ParamGroup::Critic), &critic[..]);
        assert_eq!(t.optimizers().1.step, 0);
        t.reset_optimizers();
        assert_eq!(t.optimizers().0.step, 0);
    }
}
