//! Typed validation errors for model construction.

/// An invalid model parameter: names the field, the offending value and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid {field}: {value} (allowed: {allowed})")]
pub struct ModelError {
    /// Dotted path of the parameter, e.g. `links[3].mass`.
    pub field: String,
    /// The rejected value, formatted.
    pub value: String,
    /// What would have been accepted.
    pub allowed: String,
}

impl ModelError {
    /// An error naming the invalid `field`, its `value` and the `allowed` range or set.
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::new(field, value, "a finite number"))
    }
}

/// Checks that every entry of a slice is finite.
pub(crate) fn finite_all(field: &str, values: &[f64]) -> Result<(), ModelError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(ModelError::new(format!("{field}[{i}]"), v, "a finite number"));
        }
    }
    Ok(())
}
