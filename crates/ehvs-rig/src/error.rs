//! Errors of the virtual rig: a rejected configuration value or spec string.

/// A rejected rig configuration, disturbance spec or rig construction.
///
/// `field` is the dotted path of the value as in `rig.toml`
/// (`sensor.noise_std_lpm`, `dynamics.den[0]`, `input_disturbance.std`);
/// the file reader (`ehvs::data::rig_file`, `RigConfig::parse`) adds file and
/// line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RigError {
    /// A value that parses but is out of its range.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong, with the rejected value.
        message: String,
    },
    /// A disturbance spec string (`step:10:1`) that does not parse.
    #[error("disturbance `{text}`: {message}")]
    BadSpec {
        /// The text given.
        text: String,
        /// What is wrong, and the grammar.
        message: String,
    },
}

impl RigError {
    /// An [`RigError::Invalid`] for `field`.
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with `prefix.` in front of its field (for nested
    /// tables validated on their own).
    #[must_use]
    pub(crate) fn within(self, prefix: &str) -> Self {
        match self {
            Self::Invalid { field, message } => Self::Invalid {
                field: format!("{prefix}.{field}"),
                message,
            },
            other => other,
        }
    }

    /// The dotted field path, if the error is about one.
    #[must_use]
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid { field, .. } => Some(field),
            Self::BadSpec { .. } => None,
        }
    }
}

/// Checks `value` is finite.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64, RigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(RigError::invalid(
            field,
            format!("{value} is not a finite number"),
        ))
    }
}

/// Checks `value` is finite and ≥ 0.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, RigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(RigError::invalid(
            field,
            format!("{value}: must be finite and >= 0"),
        ))
    }
}

/// Checks `value` is finite and > 0.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64, RigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(RigError::invalid(
            field,
            format!("{value}: must be finite and > 0"),
        ))
    }
}
