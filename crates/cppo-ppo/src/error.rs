//! Errors of training.

use crate::config::ConfigError;
use crate::metrics::CsvError;
use crate::vec_env::EnvError;
use std::path::PathBuf;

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

/// A checkpoint could not be written, read, or does not fit.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File-system error.
    #[error("checkpoint file `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file cannot be parsed, is truncated, or does not match its recorded digest.
    #[error("checkpoint file `{path}` is corrupt: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A tensor the network needs is absent.
    #[error("checkpoint file `{path}`: missing tensor `{name}`")]
    MissingTensor {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
    },
    /// A tensor has another shape than the network's.
    #[error(
        "checkpoint file `{path}`: tensor `{name}` has shape {found:?}, expected {expected:?}"
    )]
    WrongShape {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Shape the network needs.
        expected: Vec<usize>,
        /// Shape in the file.
        found: Vec<usize>,
    },
    /// A tensor is not f32, or the file holds a tensor the network does not have.
    #[error("checkpoint file `{path}`: tensor `{name}`: {reason}")]
    BadTensor {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The stored configuration is invalid.
    #[error("checkpoint file `{path}`: {source}")]
    Config {
        /// The file.
        path: PathBuf,
        /// The configuration error.
        #[source]
        source: ConfigError,
    },
    /// The checkpoint does not fit the environment it is used with.
    #[error("checkpoint file `{path}` does not fit the environment: {reason}")]
    Incompatible {
        /// The file.
        path: PathBuf,
        /// The mismatch (observation length, action count, ...).
        reason: String,
    },
}
