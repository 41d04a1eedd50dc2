//! The three methods of the paper and their built-in configurations (the shipped
//! `configs/cppo.toml`, `configs/ppo_eps0.15.toml`, `configs/ppo_eps0.25.toml` equal these).
//!
//! * **CPPO**: three stages, switching at the 2,000th and 5,000th episode as in the paper's
//!   Fig. 2; ε = 0.25, 0.2, then 0.2 → 0.15 within stage 3.
//! * **PPO₁ / PPO₂**: the same networks and hyper-parameters, one stage on the stage-3 traffic
//!   with ε = 0.15 / 0.25, for the same total number of episodes.

use crate::experiment_config::{
    ClipStep, CurriculumConfig, ExperimentConfig, StageClip, StageConfig, ValidationConfig,
};
use cppo_env::config::{CountRange, TaskConfig};
use cppo_ppo::PpoConfig;
use serde::{Deserialize, Serialize};

/// A method compared in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Method {
    /// Curriculum PPO with stage-decaying clipping.
    #[serde(rename = "cppo")]
    Cppo,
    /// PPO₁: plain PPO with ε = 0.15 on the final traffic.
    #[serde(rename = "ppo_eps0.15")]
    PpoEps015,
    /// PPO₂: plain PPO with ε = 0.25 on the final traffic.
    #[serde(rename = "ppo_eps0.25")]
    PpoEps025,
}

/// Episode at which stage 1 ends (the paper's Fig. 2).
pub const STAGE1_EPISODES: u64 = 2_000;
/// Episode at which stage 2 ends (the paper's Fig. 2).
pub const STAGE2_END_EPISODE: u64 = 5_000;
/// Episodes of stage 3: 100,000 episodes in all (about 1.8 M decisions, 2–3 minutes of CPPO
/// training on 2 cores); half as many left N_sv = 6 two points lower (docs/EXPERIMENTS.md).
pub const STAGE3_EPISODES: u64 = 95_000;
/// Episodes into stage 3 after which ε drops from 0.2 to 0.15.
pub const STAGE3_DECAY_AFTER_EPISODES: u64 = 10_000;

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 3] = [Method::Cppo, Method::PpoEps015, Method::PpoEps025];

    /// Name used in folders, `results.json` and `--method`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Cppo => "cppo",
            Method::PpoEps015 => "ppo_eps0.15",
            Method::PpoEps025 => "ppo_eps0.25",
        }
    }

    /// Name in the paper's tables.
    pub fn paper_label(self) -> &'static str {
        match self {
            Method::Cppo => "CPPO",
            Method::PpoEps015 => "PPO₁ (ε = 0.15)",
            Method::PpoEps025 => "PPO₂ (ε = 0.25)",
        }
    }

    /// The method named `name`.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The built-in configuration of this method.
    pub fn config(self) -> ExperimentConfig {
        let cppo = cppo_config();
        match self {
            Method::Cppo => cppo,
            Method::PpoEps015 => baseline_config(&cppo, self.name(), 0.15),
            Method::PpoEps025 => baseline_config(&cppo, self.name(), 0.25),
        }
    }

    /// A tiny budget of the same method (a few seconds) for smoke tests and CI.
    pub fn quick_config(self) -> ExperimentConfig {
        quick(self.config())
    }
}

/// The PPO hyper-parameters shared by all methods: Table I (learning rates 5e-4 / 1e-3,
/// γ = 0.9, 20 epochs, the paper's networks) plus our choices, measured in docs/EXPERIMENTS.md:
/// 32 envs × 128 steps (batch 4,096) with minibatches of 1,024 (larger batches gave clearly
/// better policies than 1,024 or 2,048 at the same episode budget), GAE λ = 0.95 and an entropy
/// bonus of 0.03: without one the policy turns deterministic in stage 1 and never explores the
/// waiting and lane-change manoeuvres the traffic stages need; with 0.05 or 0.1 the greedy
/// policy still missed the early lane change of a few kerb-lane left turns (99.2–99.3 % vs
/// 100 % at N_sv = 0 over 3 seeds).
pub fn shared_ppo_config() -> PpoConfig {
    PpoConfig {
        num_envs: 32,
        rollout_steps: 128,
        minibatch_size: 1024,
        epochs: 20,
        gamma: 0.9,
        gae_lambda: 0.95,
        entropy_coef: 0.03,
        ..PpoConfig::default()
    }
}

/// The CPPO curriculum.
pub fn cppo_config() -> ExperimentConfig {
    let stage3_traffic = CountRange::Range { min: 0, max: 6 };
    ExperimentConfig {
        method: Method::Cppo.name().into(),
        seed: 0,
        checkpoint_every_updates: 25,
        // The task defaults of cppo-env are the task the paper's methods are tuned on
        // (`configs/task.toml`; why each value: docs/EXPERIMENTS.md).
        task: TaskConfig::default(),
        ppo: shared_ppo_config(),
        curriculum: CurriculumConfig {
            carry_value_network: true,
            carry_optimizer: true,
            stages: vec![
                StageConfig {
                    name: "no traffic".into(),
                    vehicles: CountRange::Fixed(0),
                    episodes: Some(STAGE1_EPISODES),
                    steps: None,
                    promotion: None,
                    clip: StageClip::Constant(0.25),
                },
                StageConfig {
                    name: "a few vehicles".into(),
                    vehicles: CountRange::Range { min: 1, max: 3 },
                    episodes: Some(STAGE2_END_EPISODE - STAGE1_EPISODES),
                    steps: None,
                    promotion: None,
                    clip: StageClip::Constant(0.2),
                },
                StageConfig {
                    name: "many vehicles".into(),
                    vehicles: stage3_traffic,
                    episodes: Some(STAGE3_EPISODES),
                    steps: None,
                    promotion: None,
                    clip: StageClip::Steps(vec![
                        ClipStep {
                            after_episodes: None,
                            after_steps: None,
                            epsilon: 0.2,
                        },
                        ClipStep {
                            after_episodes: Some(STAGE3_DECAY_AFTER_EPISODES),
                            after_steps: None,
                            epsilon: 0.15,
                        },
                    ]),
                },
            ],
        },
        validation: ValidationConfig::default(),
    }
}

/// A plain-PPO baseline: `cppo`'s task, networks and hyper-parameters, one stage on its last
/// stage's traffic with constant ε, for its total budget.
pub fn baseline_config(cppo: &ExperimentConfig, name: &str, epsilon: f32) -> ExperimentConfig {
    let last = cppo
        .curriculum
        .stages
        .last()
        .expect("a validated curriculum has a stage");
    let total_episodes = cppo.total_episodes();
    let total_steps: Option<u64> = cppo.curriculum.stages.iter().map(|s| s.steps).sum();
    ExperimentConfig {
        method: name.into(),
        curriculum: CurriculumConfig {
            carry_value_network: true,
            carry_optimizer: true,
            stages: vec![StageConfig {
                name: format!("ε = {epsilon}"),
                vehicles: last.vehicles,
                episodes: total_episodes.or(if total_steps.is_none() {
                    last.episodes
                } else {
                    None
                }),
                steps: if total_episodes.is_none() {
                    total_steps
                } else {
                    None
                },
                promotion: None,
                clip: StageClip::Constant(epsilon),
            }],
        },
        ..cppo.clone()
    }
}

/// `cfg` with a tiny budget: 8 envs × 32 steps, 2 epochs, stage budgets cut to 24 episodes
/// (or 1,024 steps), validation every 2 updates on 6 episodes.
pub fn quick(mut cfg: ExperimentConfig) -> ExperimentConfig {
    cfg.ppo.num_envs = 8;
    cfg.ppo.rollout_steps = 32;
    cfg.ppo.minibatch_size = 128;
    cfg.ppo.epochs = 2;
    cfg.checkpoint_every_updates = 2;
    let n = cfg.curriculum.stages.len() as u64;
    for s in &mut cfg.curriculum.stages {
        // Baselines keep the total of the curriculum's stages.
        let scale = if n == 1 { 3 } else { 1 };
        s.episodes = s.episodes.map(|_| 24 * scale);
        s.steps = s.steps.map(|_| 1_024 * scale);
        if let Some(p) = &mut s.promotion {
            p.window_episodes = p.window_episodes.min(8);
            p.min_episodes = p.min_episodes.min(8);
        }
        if let StageClip::Steps(list) = &mut s.clip {
            for step in list.iter_mut() {
                step.after_episodes = step.after_episodes.map(|e| e.min(12));
                step.after_steps = step.after_steps.map(|t| t.min(512));
            }
        }
    }
    cfg.validation = ValidationConfig {
        every_updates: 2,
        episodes: 6,
        vehicles: vec![0, 4],
        seed: cfg.validation.seed,
    };
    cfg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_configs_are_valid_and_baselines_share_the_budget() {
        for m in Method::ALL {
            m.config().validated("<built-in>").unwrap();
            m.quick_config().validated("<built-in quick>").unwrap();
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
        let cppo = Method::Cppo.config();
        let base = Method::PpoEps015.config();
        assert_eq!(base.total_episodes(), cppo.total_episodes());
        assert_eq!(
            base.curriculum.stages[0].vehicles,
            cppo.curriculum.stages[2].vehicles
        );
        assert_eq!(base.ppo, cppo.ppo);
        assert_eq!(
            Method::PpoEps015.quick_config().total_episodes(),
            Method::Cppo.quick_config().total_episodes()
        );
    }

    #[test]
    fn cppo_switches_where_the_paper_does() {
        let c = Method::Cppo.config();
        let s = &c.curriculum.stages;
        assert_eq!(s[0].episodes, Some(2_000));
        assert_eq!(s[0].episodes.unwrap() + s[1].episodes.unwrap(), 5_000);
        assert_eq!(s[0].clip.initial(), 0.25);
        assert_eq!(s[1].clip.initial(), 0.2);
        assert_eq!(s[2].clip.initial(), 0.2);
        assert_eq!(s[2].clip.epsilon(u64::MAX, u64::MAX), 0.15);
        assert_eq!(s[0].vehicles, CountRange::Fixed(0));
    }
}
