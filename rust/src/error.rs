//! The crate's error type: every fallible public function returns [`Result`].
//!
//! The variants are the kinds a caller can act on; the Python bindings map each kind to one
//! exception class (see `docs/errors.md`).

use thiserror::Error;

/// Everything that can go wrong in discoverage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The region's corners do not describe a convex polygon.
    #[error("invalid region: {0}")]
    InvalidRegion(String),
    /// A parameter is out of its domain (`name` is the parameter as the user spells it).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter { name: String, reason: String },
    /// A scenario file or document is malformed or incomplete (`key` names the offending key).
    #[error("invalid scenario: `{key}`: {reason}")]
    InvalidScenario { key: String, reason: String },
    /// No preset of that name.
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            reason: reason.into(),
        }
    }

    /// The same error with parameter `from` named `to` (a callee's name for it put as the
    /// caller's user spells it); any other error unchanged.
    pub fn renamed(self, from: &str, to: &str) -> Self {
        match self {
            Error::InvalidParameter { name, reason } if name == from => Error::param(to, reason),
            other => other,
        }
    }
}

/// `Result` with [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
