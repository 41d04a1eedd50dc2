//! Loading the task config for commands that take `--config`.

use crate::error::CliError;
use cppo_env::config::TaskConfig;
use std::path::Path;

/// The config at `path`, or the embedded defaults without one.
pub fn load_task_config(path: Option<&Path>) -> Result<TaskConfig, CliError> {
    match path {
        None => Ok(TaskConfig::default()),
        Some(p) => TaskConfig::from_toml_file(p).map_err(|e| CliError::input(e.to_string())),
    }
}
