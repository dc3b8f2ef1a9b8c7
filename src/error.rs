//! One error type for the whole crate: a kind that callers branch on, and a one-line,
//! human-readable cause.
//!
//! Every refusal names the field, value or file it is about and the reason, in the library's
//! words (never a command-line flag: the command line maps fields to its flags). The kind
//! tells an interrupted run from a failed one, bad input from a failed write, and a diverged
//! simulation from both.

use std::fmt;
use std::path::Path;

/// What went wrong, for callers that branch on it (exit codes, retries, the UI).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A value, field or file's content is not acceptable.
    Invalid,
    /// Reading or writing a file failed.
    Io,
    /// The user stopped the work (Ctrl-C, Cancel); what was done is kept where the message says.
    Interrupted,
    /// A simulation or a training diverged (non-finite state, a rod torn apart).
    Diverged,
    /// An output exists and replacing it would lose it (the command line's `--force` allows it).
    Exists,
    /// Anything else.
    Failed,
}

/// A kind and a one-line cause of failure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    kind: ErrorKind,
    message: String,
}

impl Error {
    /// A failure with the given one-line message.
    pub fn new(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Failed,
            message: message.into(),
        }
    }

    /// An error of `kind` with the given one-line message.
    pub fn of_kind(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }

    /// Bad input: `what` (a field, a value, a file) and why, e.g. "tau_bound: must be > 0".
    pub fn invalid(what: impl fmt::Display, reason: impl fmt::Display) -> Self {
        Error::of_kind(ErrorKind::Invalid, format!("{what}: {reason}"))
    }

    /// The work was stopped by the user; `message` says what was kept.
    pub fn interrupted(message: impl Into<String>) -> Self {
        Error::of_kind(ErrorKind::Interrupted, message)
    }

    /// A simulation or training diverged.
    pub fn diverged(message: impl Into<String>) -> Self {
        Error::of_kind(ErrorKind::Diverged, message)
    }

    /// An I/O failure on `path`, e.g. "cannot read assets/x.json: No such file or directory".
    pub fn io(action: &str, path: &Path, err: std::io::Error) -> Self {
        Error::of_kind(
            ErrorKind::Io,
            format!("cannot {action} {}: {err}", path.display()),
        )
    }

    /// What went wrong.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// Whether the user stopped the work.
    pub fn is_interrupted(&self) -> bool {
        self.kind == ErrorKind::Interrupted
    }

    /// The message.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The same error with `context` before its message ("context: message"), kind kept.
    pub fn context(self, context: impl fmt::Display) -> Self {
        Error {
            kind: self.kind,
            message: format!("{context}: {}", self.message),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
