//! Outcomes of the instance logic, independent of any FMI version: success (ok or with a
//! warning) or a failure (discard, error or fatal) carrying its log message. Only the front
//! ends ([`super::fmi3`]) turn these into C status codes.
#![forbid(unsafe_code)]

use std::borrow::Cow;
use std::fmt;

/// A call that went through.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Success {
    Ok,
    /// Went through, but the importer should know: the message is logged.
    Warning(Cow<'static, str>),
    /// Went through: a condition the FMU handles as documented (the status is OK); the
    /// message is logged under `logHandledConditions` when that category is on.
    Handled(Cow<'static, str>),
}

/// How bad a failure is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// The step (or the call) was refused; the instance is unchanged and can go on.
    Discard,
    /// The call failed; the instance is as before the call where possible.
    Error,
    /// The instance cannot be used any more.
    Fatal,
}

/// A call that failed, with a message for the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    pub severity: Severity,
    pub message: Cow<'static, str>,
}

impl Failure {
    pub fn discard(message: impl Into<Cow<'static, str>>) -> Self {
        Self {
            severity: Severity::Discard,
            message: message.into(),
        }
    }

    pub fn error(message: impl Into<Cow<'static, str>>) -> Self {
        Self {
            severity: Severity::Error,
            message: message.into(),
        }
    }

    pub fn fatal(message: impl Into<Cow<'static, str>>) -> Self {
        Self {
            severity: Severity::Fatal,
            message: message.into(),
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: {}", self.severity, self.message)
    }
}

impl std::error::Error for Failure {}

/// The result of every instance call.
pub type Outcome = Result<Success, Failure>;

/// `Ok(Success::Ok)`.
pub const OK: Outcome = Ok(Success::Ok);

/// Combine two successes: a warning wins over a handled condition, which wins over OK.
pub fn worse(a: Success, b: Success) -> Success {
    match (a, b) {
        (Success::Ok, b) | (Success::Handled(_), b @ Success::Warning(_)) => b,
        (a, _) => a,
    }
}
