//! Typed PPO configuration: defaults are the paper's Table I plus documented choices for the
//! rest (Stable-Baselines3's PPO defaults, which the paper's PyTorch setup most likely used).

use crate::activation::Activation;
use crate::adam::AdamParams;
use serde::{Deserialize, Serialize};

/// The clipping ε of the CartPole-v1 recipe ([`PpoConfig::cartpole`]), passed to every
/// [`crate::Trainer::collect_and_update`].
pub const CARTPOLE_CLIP_EPSILON: f32 = 0.1;

/// Largest batch `num_envs × rollout_steps` (samples per update); far above any real run,
/// it keeps buffer sizes from overflowing on a corrupt or mistyped config.
pub const MAX_BATCH_SIZE: usize = 1 << 24;
/// Largest hidden-layer width (the paper's layers have 64 and 128 units).
pub const MAX_LAYER_WIDTH: usize = 1 << 16;

/// A configuration value outside its allowed range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("PPO config field `{field}`: expected {expected}")]
pub struct ConfigError {
    /// Dotted field name, e.g. `minibatch_size` or `critic_hidden[1]`.
    pub field: String,
    /// What the field must be (and what it was).
    pub expected: String,
}

impl ConfigError {
    /// An error for `field`.
    pub fn new(field: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            expected: expected.into(),
        }
    }
}

/// PPO hyper-parameters. Missing TOML/JSON keys take the [`Default`] values; unknown keys are
/// rejected. Documented defaults marked *Table I* come from the paper. The clipping ε is not a
/// field: the caller passes it to every [`crate::Trainer::collect_and_update`] (the curriculum
/// of cppo-experiments takes it from its stages).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Seed of the trainer's generator (network init, action sampling, minibatch shuffling,
    /// env reset seeds). Default 0.
    pub seed: u64,
    /// Environment copies stepped together; must equal the env's `num_envs`. Default 8.
    pub num_envs: usize,
    /// Env copies per rollout group (for an env that can be split, [`crate::VecEnv::groups`]):
    /// each group's whole rollout (its inference, sampling and env steps) runs on one thread,
    /// so at most ⌈`num_envs` / `rollout_group_envs`⌉ threads share a rollout. Results depend on
    /// it, never on the thread count. Default 16: the built-in 32-copy configs give one group
    /// per core of a 2-core machine; lower it for more cores (smaller inference batches).
    pub rollout_group_envs: usize,
    /// Steps per copy per rollout; batch = `num_envs × rollout_steps`. Default 256
    /// (batch 2048, Stable-Baselines3's `n_steps`).
    pub rollout_steps: usize,
    /// Samples per gradient step; must divide the batch. Default 64 (SB3 `batch_size`).
    pub minibatch_size: usize,
    /// Passes over the batch per update. Default 20 (*Table I*).
    pub epochs: usize,
    /// Discount γ. Default 0.9 (*Table I*).
    pub gamma: f32,
    /// GAE λ. Default 0.95.
    pub gae_lambda: f32,
    /// Normalise advantages per minibatch to zero mean, unit (unbiased) std. Default true.
    pub normalize_advantages: bool,
    /// Value-loss coefficient c₁. Default 0.5.
    pub value_loss_coef: f32,
    /// Value clipping range (absolute, around the rollout's value); `None` = no value clipping
    /// (default, as SB3's `clip_range_vf = None`).
    pub value_clip: Option<f32>,
    /// Entropy-bonus coefficient c₂. Default 0.0.
    pub entropy_coef: f32,
    /// Clip the global L2 norm of all gradients (actor and critic together) to this; `None` =
    /// no clipping. Default 0.5.
    pub max_grad_norm: Option<f32>,
    /// Actor Adam learning rate. Default 5e-4 (*Table I*).
    pub actor_lr: f32,
    /// Critic Adam learning rate. Default 1e-3 (*Table I*).
    pub critic_lr: f32,
    /// Anneal both learning rates linearly to 0 over `total_env_steps`. Default false.
    pub anneal_lr: bool,
    /// Training horizon (env steps) of learning-rate annealing. Default 1,000,000.
    pub total_env_steps: u64,
    /// Stop an update's epochs early once a minibatch's approximate KL exceeds this; `None` =
    /// never (default).
    pub target_kl: Option<f32>,
    /// Bootstrap truncated (time-limit) episodes: `r ← r + γ V(final_obs)`. Default true.
    pub bootstrap_truncated: bool,
    /// Adam β₁, β₂, ε (defaults 0.9, 0.999, 1e-5).
    pub adam: AdamParams,
    /// Actor hidden widths. Default `[128]` (paper: one hidden layer of 128 units).
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths. Default `[64]` (paper: one hidden layer of 64 units).
    pub critic_hidden: Vec<usize>,
    /// Hidden activation. Default tanh.
    pub activation: Activation,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            num_envs: 8,
            rollout_group_envs: 16,
            rollout_steps: 256,
            minibatch_size: 64,
            epochs: 20,
            gamma: 0.9,
            gae_lambda: 0.95,
            normalize_advantages: true,
            value_loss_coef: 0.5,
            value_clip: None,
            entropy_coef: 0.0,
            max_grad_norm: Some(0.5),
            actor_lr: 5e-4,
            critic_lr: 1e-3,
            anneal_lr: false,
            total_env_steps: 1_000_000,
            target_kl: None,
            bootstrap_truncated: true,
            adam: AdamParams::default(),
            actor_hidden: vec![128],
            critic_hidden: vec![64],
            activation: Activation::Tanh,
        }
    }
}

impl PpoConfig {
    /// The CartPole-v1 configuration (see docs/PPO.md, "CartPole"): the paper's networks,
    /// learning rates and 20 epochs, with γ = 0.98, λ = 0.8, 8 envs × 32 steps, one
    /// 256-sample minibatch, linear learning-rate annealing over 100k steps (the
    /// rl-baselines3-zoo CartPole recipe, since γ = 0.9 is tuned for the driving task) and
    /// ε = [`CARTPOLE_CLIP_EPSILON`] = 0.1, which kept the final policy at 500 for 12 of 12
    /// seeds in tuning (0.2: 10 of 12).
    pub fn cartpole() -> Self {
        Self {
            num_envs: 8,
            rollout_steps: 32,
            minibatch_size: 256,
            epochs: 20,
            gamma: 0.98,
            gae_lambda: 0.8,
            anneal_lr: true,
            total_env_steps: 100_000,
            ..Self::default()
        }
    }

    /// Samples per update: `num_envs × rollout_steps` (saturating; [`PpoConfig::validate`]
    /// bounds it by [`MAX_BATCH_SIZE`]).
    pub fn batch_size(&self) -> usize {
        self.num_envs.saturating_mul(self.rollout_steps)
    }

    /// Minibatches per epoch.
    pub fn minibatches_per_epoch(&self) -> usize {
        self.batch_size() / self.minibatch_size.max(1)
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn positive(field: &str, v: usize) -> Result<(), ConfigError> {
            if v == 0 {
                Err(ConfigError::new(field, "a positive integer, got 0"))
            } else {
                Ok(())
            }
        }
        fn in_range(field: &str, v: f32, lo: f32, hi: f32) -> Result<(), ConfigError> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(ConfigError::new(
                    field,
                    format!("a number in [{lo}, {hi}], got {v}"),
                ))
            }
        }
        fn strictly_positive(field: &str, v: f32) -> Result<(), ConfigError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    field,
                    format!("a finite number > 0, got {v}"),
                ))
            }
        }
        positive("num_envs", self.num_envs)?;
        positive("rollout_group_envs", self.rollout_group_envs)?;
        positive("rollout_steps", self.rollout_steps)?;
        positive("minibatch_size", self.minibatch_size)?;
        if self.batch_size() > MAX_BATCH_SIZE {
            return Err(ConfigError::new(
                "rollout_steps",
                format!(
                    "num_envs × rollout_steps at most {MAX_BATCH_SIZE}, got {} × {}",
                    self.num_envs, self.rollout_steps
                ),
            ));
        }
        if self.batch_size() % self.minibatch_size != 0 {
            return Err(ConfigError::new(
                "minibatch_size",
                format!(
                    "a divisor of the batch num_envs × rollout_steps = {}, got {}",
                    self.batch_size(),
                    self.minibatch_size
                ),
            ));
        }
        positive("epochs", self.epochs)?;
        in_range("gamma", self.gamma, 0.0, 1.0)?;
        in_range("gae_lambda", self.gae_lambda, 0.0, 1.0)?;
        in_range("value_loss_coef", self.value_loss_coef, 0.0, f32::MAX)?;
        if let Some(c) = self.value_clip {
            strictly_positive("value_clip", c)?;
        }
        in_range("entropy_coef", self.entropy_coef, 0.0, f32::MAX)?;
        if let Some(g) = self.max_grad_norm {
            strictly_positive("max_grad_norm", g)?;
        }
        strictly_positive("actor_lr", self.actor_lr)?;
        strictly_positive("critic_lr", self.critic_lr)?;
        if self.total_env_steps == 0 {
            return Err(ConfigError::new(
                "total_env_steps",
                "a positive integer, got 0",
            ));
        }
        if let Some(kl) = self.target_kl {
            strictly_positive("target_kl", kl)?;
        }
        in_range("adam.beta1", self.adam.beta1, 0.0, 0.999_999)?;
        in_range("adam.beta2", self.adam.beta2, 0.0, 0.999_999)?;
        strictly_positive("adam.eps", self.adam.eps)?;
        for (name, hidden) in [
            ("actor_hidden", &self.actor_hidden),
            ("critic_hidden", &self.critic_hidden),
        ] {
            if let Some(i) = hidden.iter().position(|&h| h == 0 || h > MAX_LAYER_WIDTH) {
                return Err(ConfigError::new(
                    format!("{name}[{i}]"),
                    format!("a width in 1..={MAX_LAYER_WIDTH}, got {}", hidden[i]),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_one_and_valid() {
        let c = PpoConfig::default();
        assert_eq!(
            (c.actor_lr, c.critic_lr, c.gamma, c.epochs),
            (5e-4, 1e-3, 0.9, 20)
        );
        assert_eq!(
            (c.actor_hidden.as_slice(), c.critic_hidden.as_slice()),
            (&[128][..], &[64][..])
        );
        c.validate().unwrap();
        PpoConfig::cartpole().validate().unwrap();
    }

    #[test]
    fn validation_names_the_bad_field() {
        let bad = |f: fn(&mut PpoConfig)| {
            let mut c = PpoConfig::default();
            f(&mut c);
            c.validate().unwrap_err().field
        };
        assert_eq!(bad(|c| c.num_envs = 0), "num_envs");
        assert_eq!(bad(|c| c.rollout_group_envs = 0), "rollout_group_envs");
        assert_eq!(bad(|c| c.minibatch_size = 100), "minibatch_size");
        assert_eq!(bad(|c| c.gamma = 1.5), "gamma");
        assert_eq!(bad(|c| c.actor_lr = f32::NAN), "actor_lr");
        assert_eq!(bad(|c| c.max_grad_norm = Some(0.0)), "max_grad_norm");
        assert_eq!(bad(|c| c.critic_hidden = vec![64, 0]), "critic_hidden[1]");
    }

    #[test]
    fn toml_round_trip_and_partial_files() {
        let c = PpoConfig::cartpole();
        let text = toml::to_string(&c).unwrap();
        let back: PpoConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
        let partial: PpoConfig = toml::from_str("gamma = 0.99\nactor_hidden = [32, 32]\n").unwrap();
        assert_eq!(partial.gamma, 0.99);
        assert_eq!(partial.critic_lr, 1e-3);
        assert!(toml::from_str::<PpoConfig>("gamm = 0.99\n").is_err());
    }

    #[test]
    fn shipped_cartpole_toml_equals_the_cartpole_config() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/cartpole.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let parsed: PpoConfig = toml::from_str(&text).unwrap();
        assert_eq!(parsed, PpoConfig::cartpole());
    }
}
