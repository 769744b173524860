//! Errors of the co-simulation master: every one names what failed and why.

use pathsnap_control::ControlError;
use pathsnap_models::ModelError;
use pathsnap_plant::PlantError;

/// Why a cell could not be built or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration value outside its allowed range.
    #[error("invalid {field}: {value} (allowed: {allowed})")]
    Invalid {
        /// The parameter (`cell.dt`, `operator.hand.stiffness`, ...).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed (a range with its unit, or a description).
        allowed: String,
    },
    /// The plant refused a configuration or failed a step.
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    /// The controller refused a configuration or failed a step.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// The robot model could not be built.
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// The MCAP recording failed (disk full, closed writer thread, ...).
    #[error("recording: {0}")]
    Record(String),
    /// The run was stopped from outside (Ctrl-C).
    /// The run was stopped from outside (Ctrl-C) at `t` \[s\].
    #[error("interrupted at t = {t:.3} s")]
    Interrupted {
        /// Simulated time of the interrupt \[s\].
        t: f64,
    },
}

impl SimError {
    /// A value outside its allowed range: what it is, its value, what is allowed.
    pub fn invalid(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Rejects non-finite entries, naming the first.
pub fn check_finite(field: &str, values: &[f64]) -> Result<(), SimError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if values.len() == 1 => Err(SimError::invalid(field, values[i], "a finite number")),
        Some(i) => Err(SimError::invalid(format!("{field}[{i}]"), values[i], "a finite number")),
    }
}
