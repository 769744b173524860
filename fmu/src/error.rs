//! The errors model code reports: [`FmuError`] and [`StepError`].

use std::fmt;

/// An error reported by model code (or by the layer on the model's behalf).
///
/// An ordinary error makes the FMI call return `fmi2Error`; if it came from a method
/// that mutates the model the instance moves to the *Error* state (only getters,
/// `fmi2Reset`, `fmi2SetFMUstate` and `fmi2FreeInstance` remain legal). A
/// [`fatal`](FmuError::fatal) error returns `fmi2Fatal` and moves the instance to the
/// *Fatal* state (only `fmi2FreeInstance` remains legal).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FmuError {
    message: String,
    fatal: bool,
}

impl FmuError {
    /// A (non-fatal) error.
    pub fn new(message: impl Into<String>) -> FmuError {
        FmuError {
            message: message.into(),
            fatal: false,
        }
    }

    /// A fatal error: the instance cannot be used any more.
    pub fn fatal(message: impl Into<String>) -> FmuError {
        FmuError {
            message: message.into(),
            fatal: true,
        }
    }

    /// The message.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// Is it fatal?
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    /// The error a default trait method reports for an unimplemented operation.
    pub fn unsupported(what: &str) -> FmuError {
        FmuError::new(format!("{what} is not supported by this model"))
    }
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FmuError {}

impl From<String> for FmuError {
    fn from(s: String) -> Self {
        FmuError::new(s)
    }
}

impl From<&str> for FmuError {
    fn from(s: &str) -> Self {
        FmuError::new(s)
    }
}

/// Failure of one internal tick.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// Recoverable: the tick could not be computed (e.g. a non-finite value appeared).
    /// `fmi2DoStep` returns `fmi2Discard`; afterwards `fmi2LastSuccessfulTime` is the
    /// time reached by the last successful tick and `fmi2Terminated` is true. The model
    /// should leave its state as it was after the last successful tick.
    Discard(String),
    /// Unrecoverable error (`fmi2Error` or, if fatal, `fmi2Fatal`).
    Error(FmuError),
}

impl StepError {
    /// A [`StepError::Discard`].
    pub fn discard(message: impl Into<String>) -> StepError {
        StepError::Discard(message.into())
    }
}

impl From<FmuError> for StepError {
    fn from(e: FmuError) -> Self {
        StepError::Error(e)
    }
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Discard(m) => write!(f, "discard: {m}"),
            StepError::Error(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for StepError {}
