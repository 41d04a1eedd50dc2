//! The CLI's error type: one line, and the exit status it maps to.

use std::fmt;

#[derive(Debug)]
pub enum CliError {
    /// Bad input: a flag, a file, a config value. Exit status 2.
    Input(String),
    /// A failure while running (I/O during a run, diverging training). Exit status 1.
    Runtime(String),
}

impl CliError {
    pub fn input(msg: impl Into<String>) -> Self {
        CliError::Input(msg.into())
    }

    #[allow(dead_code)]
    pub fn runtime(msg: impl Into<String>) -> Self {
        CliError::Runtime(msg.into())
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Runtime(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Runtime(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CliError {}
