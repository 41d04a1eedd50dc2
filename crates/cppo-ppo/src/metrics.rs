//! Per-update and per-episode metrics, and their CSV files.
//!
//! Columns whose names start with `wall_` depend on the machine and load; every other column
//! is a deterministic function of the seed and configuration.

use crate::vec_env::EnvDescription;
use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Metrics of one PPO update (one rollout plus its epochs of minibatch steps).
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateMetrics {
    /// 1-based index of this update.
    pub update: u64,
    /// Environment steps (all copies) after this update's rollout.
    pub global_step: u64,
    /// Curriculum stage (0-based) the update ran in.
    pub stage: usize,
    /// Finished episodes so far (all updates).
    pub episodes_total: u64,
    /// Episodes finished during this update's rollout.
    pub episodes_finished: u64,
    /// Mean undiscounted return of those episodes (NaN if none).
    pub episode_return_mean: f64,
    /// Mean length (steps) of those episodes (NaN if none).
    pub episode_length_mean: f64,
    /// Share of those episodes per outcome code ([`EnvDescription::outcome`]), in code order.
    pub outcome_rates: Vec<f64>,
    /// Clipping parameter ε used.
    pub clip_epsilon: f32,
    /// Actor learning rate used (after annealing).
    pub actor_lr: f32,
    /// Critic learning rate used (after annealing).
    pub critic_lr: f32,
    /// Mean clipped-surrogate loss over the minibatch steps.
    pub policy_loss: f64,
    /// Mean value loss `0.5·(V − R)²` (clipped variant if configured).
    pub value_loss: f64,
    /// Mean policy entropy (nats).
    pub entropy: f64,
    /// Mean approximate KL `(ρ − 1) − log ρ`.
    pub approx_kl: f64,
    /// Mean share of samples with `|ρ − 1| > ε`.
    pub clip_fraction: f64,
    /// `1 − Var(R − V_old) / Var(R)` over the rollout (NaN when Var(R) = 0).
    pub explained_variance: f64,
    /// Mean actor gradient L2 norm before clipping.
    pub actor_grad_norm: f64,
    /// Mean critic gradient L2 norm before clipping (includes the value coefficient).
    pub critic_grad_norm: f64,
    /// Epochs started (fewer than configured after a target-KL stop).
    pub epochs_completed: u32,
    /// Optimizer steps taken.
    pub gradient_steps: u32,
    /// Whether the target-KL rule stopped the update early.
    pub early_stopped: bool,
    /// Seconds since the trainer was created or loaded.
    pub wall_time_s: f64,
    /// Seconds spent collecting the rollout.
    pub wall_rollout_s: f64,
    /// Seconds spent in the epochs of minibatch steps.
    pub wall_update_s: f64,
    /// Environment steps per second of this update (rollout + learning).
    pub wall_sps: f64,
}

impl UpdateMetrics {
    /// CSV header; outcome columns are `rate_<name>`.
    pub fn csv_header(env: &EnvDescription) -> String {
        let mut h = String::from(
            "update,global_step,stage,episodes_total,episodes_finished,episode_return_mean,\
             episode_length_mean",
        );
        if let Some(outcome) = &env.outcome {
            for name in &outcome.names {
                let _ = write!(h, ",rate_{name}");
            }
        }
        h.push_str(
            ",clip_epsilon,actor_lr,critic_lr,policy_loss,value_loss,entropy,approx_kl,\
             clip_fraction,explained_variance,actor_grad_norm,critic_grad_norm,epochs_completed,\
             gradient_steps,early_stopped,wall_time_s,wall_rollout_s,wall_update_s,wall_sps",
        );
        h
    }

    /// One CSV row matching [`UpdateMetrics::csv_header`] (numbers in shortest round-trip form).
    pub fn csv_row(&self) -> String {
        let mut r = format!(
            "{},{},{},{},{},{},{}",
            self.update,
            self.global_step,
            self.stage,
            self.episodes_total,
            self.episodes_finished,
            self.episode_return_mean,
            self.episode_length_mean
        );
        for rate in &self.outcome_rates {
            let _ = write!(r, ",{rate}");
        }
        let _ = write!(
            r,
            ",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.clip_epsilon,
            self.actor_lr,
            self.critic_lr,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
            self.explained_variance,
            self.actor_grad_norm,
            self.critic_grad_norm,
            self.epochs_completed,
            self.gradient_steps,
            self.early_stopped,
            self.wall_time_s,
            self.wall_rollout_s,
            self.wall_update_s,
            self.wall_sps
        );
        r
    }
}

/// One finished training episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// Update during whose rollout it finished (1-based).
    pub update: u64,
    /// Environment steps (all copies) when it finished.
    pub global_step: u64,
    /// Curriculum stage.
    pub stage: usize,
    /// Env copy.
    pub env_index: usize,
    /// Undiscounted return.
    pub episode_return: f64,
    /// Length (steps).
    pub length: u32,
    /// Task-defined numbers named by [`EnvDescription::episode_info`].
    pub info: Vec<f64>,
}

impl EpisodeRecord {
    /// CSV header; info columns carry their names.
    pub fn csv_header(env: &EnvDescription) -> String {
        let mut h = String::from("update,global_step,stage,env_index,episode_return,length");
        for name in &env.episode_info {
            let _ = write!(h, ",{name}");
        }
        h
    }

    /// One CSV row matching [`EpisodeRecord::csv_header`].
    pub fn csv_row(&self) -> String {
        let mut r = format!(
            "{},{},{},{},{},{}",
            self.update,
            self.global_step,
            self.stage,
            self.env_index,
            self.episode_return,
            self.length
        );
        for v in &self.info {
            let _ = write!(r, ",{v}");
        }
        r
    }
}

/// A CSV file written row by row (header first unless appending to a non-empty file).
#[derive(Debug)]
pub struct CsvLog {
    path: PathBuf,
    file: BufWriter<File>,
}

/// Failure to write a metrics file, naming it.
#[derive(Debug, thiserror::Error)]
#[error("metrics file `{path}`: {source}")]
pub struct CsvError {
    /// The file.
    pub path: PathBuf,
    /// The I/O error.
    #[source]
    pub source: std::io::Error,
}

impl CsvLog {
    /// Creates (or with `append`, continues) the file at `path` with `header`.
    pub fn open(path: &Path, header: &str, append: bool) -> Result<Self, CsvError> {
        let err = |source| CsvError {
            path: path.to_path_buf(),
            source,
        };
        let file = if append {
            OpenOptions::new().create(true).append(true).open(path)
        } else {
            File::create(path)
        }
        .map_err(err)?;
        let is_empty = file.metadata().map_err(err)?.len() == 0;
        let mut log = Self {
            path: path.to_path_buf(),
            file: BufWriter::new(file),
        };
        if is_empty {
            log.write_row(header)?;
        }
        Ok(log)
    }

    /// Appends one row (a newline is added).
    pub fn write_row(&mut self, row: &str) -> Result<(), CsvError> {
        writeln!(self.file, "{row}").map_err(|source| CsvError {
            path: self.path.clone(),
            source,
        })
    }

    /// Flushes buffered rows to the file and to the disk (a checkpoint written after this
    /// may count on its rows surviving a crash).
    pub fn flush(&mut self) -> Result<(), CsvError> {
        let err = |source| CsvError {
            path: self.path.clone(),
            source,
        };
        self.file.flush().map_err(err)?;
        self.file.get_ref().sync_data().map_err(err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec_env::OutcomeField;

    fn sample() -> UpdateMetrics {
        UpdateMetrics {
            update: 3,
            global_step: 768,
            stage: 1,
            episodes_total: 10,
            episodes_finished: 2,
            episode_return_mean: 12.5,
            episode_length_mean: 20.0,
            outcome_rates: vec![0.5, 0.5],
            clip_epsilon: 0.2,
            actor_lr: 5e-4,
            critic_lr: 1e-3,
            policy_loss: -0.01,
            value_loss: 0.3,
            entropy: 0.69,
            approx_kl: 0.001,
            clip_fraction: 0.05,
            explained_variance: f64::NAN,
            actor_grad_norm: 0.1,
            critic_grad_norm: 0.2,
            epochs_completed: 20,
            gradient_steps: 80,
            early_stopped: false,
            wall_time_s: 1.0,
            wall_rollout_s: 0.1,
            wall_update_s: 0.2,
            wall_sps: 1000.0,
        }
    }

    #[test]
    fn header_and_row_have_the_same_columns() {
        let env = EnvDescription {
            name: "t".into(),
            obs_shape: vec![2],
            action_names: vec!["a".into()],
            episode_info: vec!["outcome".into(), "n_car".into()],
            outcome: Some(OutcomeField {
                info_index: 0,
                names: vec!["success".into(), "collision".into()],
            }),
            extra: serde_json::Value::Null,
        };
        let h = UpdateMetrics::csv_header(&env);
        let r = sample().csv_row();
        assert_eq!(h.split(',').count(), r.split(',').count());
        assert!(h.contains("rate_success,rate_collision"));
        let e = EpisodeRecord {
            update: 1,
            global_step: 5,
            stage: 0,
            env_index: 2,
            episode_return: 1.5,
            length: 5,
            info: vec![1.0, 3.0],
        };
        assert_eq!(
            EpisodeRecord::csv_header(&env).split(',').count(),
            e.csv_row().split(',').count()
        );
        assert_eq!(e.csv_row(), "1,5,0,2,1.5,5,1,3");
    }

    #[test]
    fn csv_log_appends_without_repeating_the_header() {
        let dir = std::env::temp_dir().join(format!("cppo-ppo-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.csv");
        {
            let mut log = CsvLog::open(&path, "a,b", false).unwrap();
            log.write_row("1,2").unwrap();
        }
        {
            let mut log = CsvLog::open(&path, "a,b", true).unwrap();
            log.write_row("3,4").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n3,4\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
