//! The typed configuration of one training run: the task, the PPO hyper-parameters, the
//! curriculum (a list of stages), validation during training and checkpointing.
//!
//! TOML layout (every key optional except the stages; see `configs/cppo.toml`):
//!
//! ```toml
//! method = "cppo"          # label used for output folders and reports
//! seed = 0                 # run seed (overrides ppo.seed)
//! task_file = "task.toml"  # optional, relative to this file; [task] keys override it
//! checkpoint_every_updates = 25
//!
//! [task]                   # cppo_env::config::TaskConfig
//! [ppo]                    # cppo_ppo::PpoConfig (no `clip`: each stage has its own)
//! [curriculum]           # crate::curriculum (stages, budgets, promotion, clipping)
//! carry_value_network = true
//! carry_optimizer = true
//! [[curriculum.stages]]
//! name = "no traffic"
//! vehicles = 0             # N_sv: a count or { min, max }
//! episodes = 2000          # budget: `episodes` or `steps` (exactly one)
//! promotion = { success_rate = 0.95, window_episodes = 200 }   # optional early end
//! clip = 0.25              # or [{ epsilon = 0.2 }, { after_episodes = 1000, epsilon = 0.15 }]
//! [validation]
//! every_updates = 5
//! episodes = 50
//! vehicles = [0, 2, 4, 6]
//! seed = 7
//! ship = "best"            # or "last"
//! empty_road_episodes = 5000
//! ```

pub use crate::curriculum::{ClipStep, CurriculumConfig, PromotionRule, StageClip, StageConfig};
use crate::error::{field_error as bad, ExperimentError};
pub use crate::policy_selection::ShipPolicy;
use cppo_env::config::{TaskConfig, MAX_SURROUNDING_VEHICLES};
use cppo_io::toml_error;
use cppo_ppo::PpoConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Greedy evaluation of the current policy during training, on evaluation seeds (for the
/// success-versus-wall-clock comparison; its time is not counted as training time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValidationConfig {
    /// Evaluate after every this many updates (and at every stage end); 0 = never.
    /// Default 5.
    pub every_updates: u64,
    /// Episodes per vehicle count. Default 50.
    pub episodes: usize,
    /// Vehicle counts evaluated; the reported success rate is their mean. Default [0, 2, 4, 6].
    pub vehicles: Vec<u32>,
    /// Evaluation seed (episode k uses `episode_seed(seed, EVAL_STREAM, k)`). Default 7,
    /// distinct from the final evaluation's default seed 0.
    pub seed: u64,
    /// Which policy the run ships (`summary.json`'s `shipped_policy`, what `reproduce` and
    /// the studies evaluate): `"best"` (default), the best validation checkpoint
    /// ([`crate::policy_selection`]; the last policy when no validation point qualified), or
    /// `"last"`, the last stage's final policy.
    pub ship: ShipPolicy,
    /// Greedy episodes on the empty road (N_sv = 0, validation seeds) a validation point
    /// must all succeed in before its policy can become the best one; 0 = no such check.
    /// Default 5,000: a policy that fails 0.1 % of empty-road episodes passes with p ≈ 0.7 %
    /// (with 1,000, a CPPO seed-2 policy that fails 0.1–0.2 % passed: docs/EXPERIMENTS.md).
    /// They cost about 0.6 s per check on one core.
    pub empty_road_episodes: usize,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            every_updates: 5,
            episodes: 50,
            vehicles: vec![0, 2, 4, 6],
            seed: 7,
            ship: ShipPolicy::Best,
            empty_road_episodes: 5_000,
        }
    }
}

/// One training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Label of the method (`cppo`, `ppo_eps0.15`, ...). Default "custom".
    #[serde(default = "default_method")]
    pub method: String,
    /// Run seed: network initialisation, action sampling, minibatches, training episodes.
    /// Overrides `ppo.seed`. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Save a resumable checkpoint every this many updates (and at every stage end); 0 =
    /// only at stage ends. Default 25.
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every_updates: u64,
    /// The task (traffic is replaced per stage).
    #[serde(default)]
    pub task: TaskConfig,
    /// PPO hyper-parameters.
    #[serde(default)]
    pub ppo: PpoConfig,
    /// The stages.
    pub curriculum: CurriculumConfig,
    /// Evaluation during training.
    #[serde(default)]
    pub validation: ValidationConfig,
}

fn default_method() -> String {
    "custom".into()
}

fn default_checkpoint_every() -> u64 {
    25
}

/// Deep-merges `over` into `base` (tables merge key by key; other values replace).
pub fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

impl ExperimentConfig {
    /// Parses TOML `text`; `origin` names the source in errors and `base_dir` resolves
    /// `task_file`. The result is validated.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        base_dir: Option<&Path>,
    ) -> Result<ExperimentConfig, ExperimentError> {
        let mut root = toml_error::parse_table(text)
            .map_err(|e| ExperimentError::config(origin, e.to_string()))?;
        if root
            .get("ppo")
            .and_then(|p| p.as_table())
            .is_some_and(|p| p.contains_key("clip"))
        {
            return Err(ExperimentError::config(
                origin,
                "field `ppo.clip`: not used here; give each stage its `clip` in [[curriculum.stages]]",
            ));
        }
        if let Some(file) = root.remove("task_file") {
            let file = file.as_str().ok_or_else(|| {
                ExperimentError::config(origin, bad("task_file", "a file name (string)"))
            })?;
            let path = base_dir.unwrap_or(Path::new(".")).join(file);
            let task_text = std::fs::read_to_string(&path).map_err(|e| {
                ExperimentError::config(
                    origin,
                    format!("field `task_file`: cannot read {}: {e}", path.display()),
                )
            })?;
            let task_origin = path.display().to_string();
            // Parse and validate on its own first, so errors name the task file.
            TaskConfig::from_toml_str(&task_text, &task_origin)
                .map_err(|e| ExperimentError::task(e, &task_origin))?;
            let mut task = toml_error::parse_table(&task_text)
                .map_err(|e| ExperimentError::config(&task_origin, e.to_string()))?;
            if let Some(toml::Value::Table(inline)) = root.remove("task") {
                merge_tables(&mut task, inline);
            }
            root.insert("task".into(), toml::Value::Table(task));
        }
        // The path of the bad field (`ppo.epochs`); the table merges the task file into the
        // experiment file, so there is no one text to give a line in.
        let cfg: ExperimentConfig = toml_error::from_table(root)
            .map_err(|e| ExperimentError::config(origin, e.to_string()))?;
        cfg.validated(origin)
    }

    /// Reads and validates a config file.
    pub fn from_toml_file(path: &Path) -> Result<ExperimentConfig, ExperimentError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ExperimentError::config(&origin, format!("cannot read: {e}")))?;
        Self::from_toml_str(&text, &origin, path.parent())
    }

    /// The resolved config as TOML (saved beside every run).
    pub fn to_toml_string(&self) -> String {
        let v = toml::Value::try_from(self).expect("an ExperimentConfig always serializes");
        toml::to_string_pretty(&v).expect("a TOML value always serializes")
    }

    /// `self` with `ppo.seed` set from `seed`, after [`ExperimentConfig::validate`].
    pub fn validated(mut self, origin: &str) -> Result<ExperimentConfig, ExperimentError> {
        self.ppo.seed = self.seed;
        self.validate()
            .map_err(|message| ExperimentError::config(origin, message))?;
        Ok(self)
    }

    /// The PPO config the trainer runs with.
    pub fn trainer_config(&self) -> PpoConfig {
        let mut p = self.ppo.clone();
        p.seed = self.seed;
        p
    }

    /// Total budget of all stages in episodes, when every stage is budgeted in episodes.
    pub fn total_episodes(&self) -> Option<u64> {
        self.curriculum.stages.iter().map(|s| s.episodes).sum()
    }

    /// Checks every field; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.method.is_empty()
            || !self
                .method
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        {
            return Err(bad(
                "method",
                format!(
                    "a non-empty name of letters, digits, '.', '_', '-', got {:?}",
                    self.method
                ),
            ));
        }
        self.task.validate().map_err(|e| format!("task: {e}"))?;
        self.ppo.validate().map_err(|e| format!("ppo: {e}"))?;
        let agents = self.task.scenario.controlled_vehicles;
        if agents > 1 && !self.ppo.num_envs.is_multiple_of(agents) {
            // Each row of the batch is one agent of a multi-agent world.
            return Err(bad(
                "ppo.num_envs",
                format!(
                    "a multiple of scenario.controlled_vehicles ({agents}), got {}",
                    self.ppo.num_envs
                ),
            ));
        }
        self.curriculum.validate()?;
        let v = &self.validation;
        if v.every_updates > 0 {
            if v.episodes == 0 {
                return Err(bad("validation.episodes", "at least 1, got 0"));
            }
            if v.vehicles.is_empty() {
                return Err(bad(
                    "validation.vehicles",
                    "a non-empty list of vehicle counts",
                ));
            }
            if let Some(n) = v.vehicles.iter().find(|&&n| n > MAX_SURROUNDING_VEHICLES) {
                return Err(bad(
                    "validation.vehicles",
                    format!("counts <= {MAX_SURROUNDING_VEHICLES}, got {n}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[[curriculum.stages]]\nvehicles = 0\nepisodes = 10\nclip = 0.2\n";

    #[test]
    fn minimal_config_takes_defaults() {
        let c = ExperimentConfig::from_toml_str(MINIMAL, "m.toml", None).unwrap();
        assert_eq!(c.method, "custom");
        assert_eq!(c.task, TaskConfig::default());
        assert_eq!(c.curriculum.stages[0].clip, StageClip::Constant(0.2));
        assert!(c.curriculum.carry_value_network && c.curriculum.carry_optimizer);
    }

    #[test]
    fn round_trips_through_toml() {
        let text = format!(
            "{MINIMAL}[[curriculum.stages]]\nvehicles = {{ min = 1, max = 3 }}\nsteps = 5000\n\
             promotion = {{ success_rate = 0.9, window_episodes = 20 }}\n\
             clip = [{{ epsilon = 0.2 }}, {{ after_episodes = 30, epsilon = 0.15 }}]\n"
        );
        let c = ExperimentConfig::from_toml_str(&text, "t.toml", None).unwrap();
        let back = ExperimentConfig::from_toml_str(&c.to_toml_string(), "rt", None).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn bad_fields_are_named() {
        let cases = [
            ("method = \"a b\"\n", "method"),
            (
                "[ppo]\nclip = { kind = \"constant\", epsilon = 0.1 }\n",
                "ppo.clip",
            ),
            ("[ppo]\nminibatch_size = 7\n", "minibatch_size"),
            ("[task.traffic]\nvehicles = 99\n", "traffic.vehicles"),
            ("[validation]\nvehicles = []\n", "validation.vehicles"),
            ("bogus = 1\n", "bogus"),
        ];
        for (extra, field) in cases {
            let msg = ExperimentConfig::from_toml_str(&format!("{extra}{MINIMAL}"), "c.toml", None)
                .unwrap_err()
                .to_string();
            assert!(
                msg.contains("c.toml") && msg.contains(field),
                "{extra:?} -> {msg}"
            );
        }
        let stage_cases = [
            ("vehicles = 0\nclip = 0.2\n", "stages[0].episodes"),
            ("vehicles = 0\nepisodes = 3\nsteps = 4\nclip = 0.2\n", "stages[0].episodes"),
            ("vehicles = 0\nepisodes = 3\nclip = 1.5\n", "stages[0].clip"),
            ("vehicles = { min = 4, max = 2 }\nepisodes = 3\nclip = 0.2\n", "stages[0].vehicles"),
            (
                "vehicles = 0\nepisodes = 3\nclip = 0.2\npromotion = { success_rate = 0.0, window_episodes = 3 }\n",
                "stages[0].promotion.success_rate",
            ),
        ];
        for (stage, field) in stage_cases {
            let msg = ExperimentConfig::from_toml_str(
                &format!("[[curriculum.stages]]\n{stage}"),
                "s.toml",
                None,
            )
            .unwrap_err()
            .to_string();
            assert!(msg.contains(field), "{stage:?} -> {msg}");
        }
    }

    #[test]
    fn task_file_is_merged_under_inline_task_keys() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("task.toml"),
            "[simulation]\nduration_s = 30.0\n[reward]\nsuccess = 2.0\n",
        )
        .unwrap();
        let text = format!("task_file = \"task.toml\"\n[task.reward]\nsuccess = 3.0\n{MINIMAL}");
        let c = ExperimentConfig::from_toml_str(&text, "e.toml", Some(dir.path())).unwrap();
        assert_eq!(c.task.simulation.duration_s, 30.0);
        assert_eq!(c.task.reward.success, 3.0);
        let bad = ExperimentConfig::from_toml_str(
            &format!("task_file = \"missing.toml\"\n{MINIMAL}"),
            "e.toml",
            Some(dir.path()),
        )
        .unwrap_err()
        .to_string();
        assert!(bad.contains("e.toml") && bad.contains("task_file"), "{bad}");
    }
}
