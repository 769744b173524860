//! Controller errors: each names the offending value and the bound it violates.

/// Why a path, parameter set or controller step was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A value outside its allowed range.
    #[error("invalid {field}: {value} (allowed: {allowed})")]
    Invalid {
        /// The parameter's name (a dotted path such as `impedance.stiffness[1]`).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed (a range or a set).
        allowed: String,
    },
    /// A tasks file could not be read as JSON.
    #[error("tasks JSON: {0}")]
    Json(String),
    /// The robot model was rejected.
    #[error(transparent)]
    Model(#[from] pathsnap_models::ModelError),
}

impl ControlError {
    /// An [`ControlError::Invalid`] naming `field`, its `value` and the `allowed` range or set.
    pub fn invalid(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Rejects non-finite entries, naming the first.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<(), ControlError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if values.len() == 1 => Err(ControlError::invalid(field, values[i], "a finite number")),
        Some(i) => Err(ControlError::invalid(
            format!("{field}[{i}]"),
            values[i],
            "a finite number",
        )),
    }
}
