//! Typed errors of the control core. Each names the parameter or the step that failed.

use thiserror::Error;

/// A configuration the controller refuses, naming the offending parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A parameter is NaN or infinite.
    #[error("parameter `{name}` must be finite (got {value})")]
    NotFinite { name: &'static str, value: f64 },
    /// A physical parameter is zero or negative.
    #[error("parameter `{name}` must be > 0 (got {value})")]
    NotPositive { name: &'static str, value: f64 },
    /// A parameter is negative where zero is the least it may be.
    #[error("parameter `{name}` must be >= 0 (got {value})")]
    Negative { name: &'static str, value: f64 },
    /// Two parameters in the wrong order (for example k_max < k_b).
    #[error("parameter `{name}` = {value} must be >= `{other}` = {other_value}")]
    OutOfOrder {
        name: &'static str,
        value: f64,
        other: &'static str,
        other_value: f64,
    },
    /// A parameter outside a documented range.
    #[error("parameter `{name}` = {value} is out of range: {reason}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The Riccati equation has no stabilizing solution (or the solver did not converge).
    #[error("no stabilizing Riccati solution for the observer gain: {0}")]
    Riccati(&'static str),
    /// A computed observer or filter is not stable.
    #[error("the {0} is not stable with these parameters")]
    Unstable(&'static str),
}

impl ConfigError {
    /// The parameters this error is about, by their [`crate::ControllerConfig`] field names
    /// (`piston_area`, `max_gain`, ...): none for a failed Riccati solve or an unstable
    /// design, two for parameters in the wrong order.
    pub fn parameters(&self) -> impl Iterator<Item = &'static str> {
        let (first, second) = match *self {
            Self::NotFinite { name, .. }
            | Self::NotPositive { name, .. }
            | Self::Negative { name, .. }
            | Self::OutOfRange { name, .. } => (Some(name), None),
            Self::OutOfOrder { name, other, .. } => (Some(name), Some(other)),
            Self::Riccati(_) | Self::Unstable(_) => (None, None),
        };
        first.into_iter().chain(second)
    }
}

/// A state vector that cannot be restored.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StateError {
    /// The slice has the wrong number of words.
    #[error("controller state has {got} words, expected {expected}")]
    Length { got: usize, expected: usize },
    /// A word that must be finite (or a flag that must be 0 or 1) is not.
    #[error("controller state word {index} is invalid ({value})")]
    Invalid { index: usize, value: f64 },
}

/// Check that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NotFinite { name, value })
    }
}

/// Check that `value` is finite and > 0.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ConfigError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::NotPositive { name, value })
    }
}

/// Check that `value` is finite and >= 0.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, ConfigError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::Negative { name, value })
    }
}
