//! Plant errors: every one names the offending field, its value and what is allowed.

/// Why a plant could not be built or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A configuration or state value outside its allowed range.
    #[error("invalid {field}: {value} (allowed: {allowed})")]
    Invalid {
        /// The field's name (a dotted path such as `sensor_noise.q_std`).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed (a range or a set).
        allowed: String,
    },
    /// The robot model was rejected.
    #[error(transparent)]
    Model(#[from] pathsnap_models::ModelError),
    /// The integration produced a non-finite or singular state; the step was not applied.
    #[error("integration failed at t = {t} s: {reason}; the state was left unchanged")]
    Diverged {
        /// Simulation time of the failed step \[s\].
        t: f64,
        /// What was not finite or not positive definite.
        reason: String,
    },
}

impl PlantError {
    pub(crate) fn invalid(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Checks a slice for non-finite entries; `field[i]` names the first bad one.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<(), PlantError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PlantError::invalid(
            format!("{field}[{i}]"),
            values[i],
            "a finite number",
        )),
    }
}
