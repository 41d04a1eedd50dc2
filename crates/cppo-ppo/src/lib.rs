//! # cppo-ppo
//!
//! A generic PPO trainer (clipped surrogate, GAE, separate actor/critic Adam) over any
//! batched environment implementing [`VecEnv`], with the paper's networks written by hand
//! ([`Mlp`], forward/backward over single-threaded matrix products, the minibatch gradient
//! data-parallel over fixed chunks on the rayon pool), a CartPole-v1 environment for
//! testing, safetensors checkpoints with PyTorch `nn.Sequential` names and per-update metrics.
//! The clipping ε is an argument of every update; its schedule (the curriculum's
//! stage-decaying clipping) lives with the curriculum in cppo-experiments. Every formula is in `docs/PPO.md`.
//!
//! Data flow: [`VecEnv`] → [`Trainer::collect_and_update`] (rollout → [`RolloutBuffer`] → GAE →
//! epochs of minibatch steps on a [`PolicyValueNet`]) → [`UpdateReport`] →
//! [`Trainer::save_checkpoint`] → [`Policy::load`] → [`evaluate()`].
//!
//! ```
//! use cppo_ppo::{CartPoleVecEnv, PpoConfig, Trainer, VecEnv};
//! let config = PpoConfig { total_env_steps: 512, ..PpoConfig::cartpole() };
//! let mut env = CartPoleVecEnv::new(config.num_envs);
//! let mut trainer = Trainer::new(config, env.obs_dim(), env.num_actions()).unwrap();
//! let report = trainer.collect_and_update(&mut env, 0.2).unwrap();
//! assert_eq!(report.metrics.global_step, 256);
//! ```

#![warn(missing_docs)]

pub mod activation;
pub mod adam;
pub mod awake_workers;
pub mod cartpole;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod evaluate;
pub mod gradient;
mod mat_ref;
mod matmul;
pub mod metrics;
pub mod mlp;
pub mod network;
pub mod orthogonal_init;
pub mod policy;
pub mod ppo_loss;
pub mod rollout;
mod rollout_collection;
mod skinny_matmul;
pub mod trainer;
mod update;
mod update_metrics;
pub mod vec_env;

pub use activation::Activation;
pub use adam::{Adam, AdamParams};
pub use cartpole::{CartPole, CartPoleVecEnv};
pub use checkpoint::{load_trainer, read_meta, CheckpointError, CheckpointMeta, LoadedTrainer};
pub use config::{ConfigError, PpoConfig, CARTPOLE_CLIP_EPSILON};
pub use error::PpoError;
pub use evaluate::{evaluate, EvalResult};
pub use metrics::{CsvLog, EpisodeRecord, UpdateMetrics};
pub use mlp::{Mlp, MlpScratch};
pub use network::{ActorCriticScratch, MlpActorCritic, ParamGroup, PolicyValueNet, TensorSpec};
pub use policy::{ActionMode, Policy};
pub use rollout::RolloutBuffer;
pub use trainer::{Counters, Trainer, UpdateReport};
pub use vec_env::{
    EnvDescription, EnvError, EnvGroup, EpisodeStats, OutcomeField, StepBuffers, VecEnv,
};
