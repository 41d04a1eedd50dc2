//! The error of a task config: an unreadable file, a parse error (the field, line and column
//! named by `cppo_io::toml_error`) or a field that fails its section's validation.

/// A config or file error that names the file and the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("invalid config field `{field}`: expected {expected}, got {got}")]
    Invalid {
        field: String,
        expected: String,
        got: String,
    },
}

impl ConfigError {
    /// A field that does not hold what it should (the message names it).
    pub(super) fn invalid(field: &str, expected: &str, got: impl std::fmt::Debug) -> ConfigError {
        ConfigError::Invalid {
            field: field.to_string(),
            expected: expected.to_string(),
            got: format!("{got:?}"),
        }
    }

    /// Prefix the file name to a validation error.
    pub fn in_file(self, path: &str) -> ConfigError {
        match self {
            ConfigError::Invalid { .. } => ConfigError::Parse {
                path: path.to_string(),
                message: self.to_string(),
            },
            other => other,
        }
    }
}
