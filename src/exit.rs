//! Exit codes of the `subtrace` binary and the error that carries one.

use std::fmt;

/// Exit code: the command did what was asked.
pub const EXIT_OK: u8 = 0;
/// Exit code: something failed while running (I/O, an internal error).
pub const EXIT_FAILURE: u8 = 1;
/// Exit code: bad usage or bad input (an unreadable mesh, a bad scene).
pub const EXIT_BAD_INPUT: u8 = 2;

/// An error with the exit code it should end the process with.
#[derive(Debug)]
pub struct CliError {
    /// [`EXIT_FAILURE`] or [`EXIT_BAD_INPUT`].
    pub code: u8,
    /// What went wrong, with its context chain.
    pub error: anyhow::Error,
}

impl CliError {
    /// A bad-input error (exit code 2).
    pub fn bad_input(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: EXIT_BAD_INPUT,
            error: error.into(),
        }
    }

    /// A failure while running (exit code 1).
    pub fn failure(error: impl Into<anyhow::Error>) -> Self {
        Self {
            code: EXIT_FAILURE,
            error: error.into(),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:#}", self.error)
    }
}

impl std::error::Error for CliError {}
