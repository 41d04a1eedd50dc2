//! Errors of training.

use crate::checkpoint::CheckpointError;
use crate::config::ConfigError;
use crate::metrics::CsvError;
use crate::vec_env::EnvError;

/// Why training (or setting it up) failed.
#[derive(Debug, thiserror::Error)]
pub enum PpoError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The environment does not fit the trainer (shape or count mismatch).
    #[error("environment does not match the trainer: {0}")]
    EnvMismatch(String),
    /// The environment failed.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A loss, gradient or parameter became NaN or infinite; the trainer's networks and
    /// optimizers were restored to their state before the failed update.
    #[error(
        "update {update} (from global step {global_step}): non-finite {what}; training stopped, \
         networks and optimizers kept at their state before this update"
    )]
    NonFinite {
        /// 1-based index of the failed update.
        update: u64,
        /// Environment steps before the failed update's rollout.
        global_step: u64,
        /// What was not finite, and where.
        what: String,
    },
    /// Reading or writing a checkpoint failed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Writing a metrics file failed.
    #[error(transparent)]
    Csv(#[from] CsvError),
}
