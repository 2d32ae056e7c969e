//! Log categories every FMU of the project declares (modelDescription.xml `LogCategories`)
//! and the policy of what is logged. Independent of the FMI version.
//!
//! Policy: a message goes out only if its category is on. FMI 3.0 §2.3.1: `loggingOn`
//! switches every category ("If loggingOn = fmi3False, then any logging is disabled and the
//! logMessage callback function must not be called by the FMU"). FMI 2.0 §2.1.5 leaves open
//! which categories `loggingOn` sets: it switches the debug ones (`logEvents`,
//! `logHandledConditions`), the status categories start on so that failures reach the user.
//! fmi(2|3)SetDebugLogging switches the categories it names (all if none) in both versions.
#![forbid(unsafe_code)]

use std::ffi::CStr;

use super::status::Severity;

/// A declared log category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    /// The same name as a C string, handed to the logger (never NULL).
    pub c_name: &'static CStr,
    pub description: &'static str,
}

pub const EVENTS: usize = 0;
pub const WARNING: usize = 1;
pub const DISCARD: usize = 2;
pub const ERROR: usize = 3;
pub const FATAL: usize = 4;
pub const HANDLED: usize = 5;

pub static CATEGORIES: [LogCategory; 6] = [
    LogCategory {
        name: "logEvents",
        c_name: c"logEvents",
        description: "Lifecycle calls and communication steps",
    },
    LogCategory {
        name: "logStatusWarning",
        c_name: c"logStatusWarning",
        description: "Calls that returned fmi3Warning",
    },
    LogCategory {
        name: "logStatusDiscard",
        c_name: c"logStatusDiscard",
        description: "Calls that returned fmi3Discard",
    },
    LogCategory {
        name: "logStatusError",
        c_name: c"logStatusError",
        description: "Calls that returned fmi3Error (including illegal call sequences)",
    },
    LogCategory {
        name: "logStatusFatal",
        c_name: c"logStatusFatal",
        description: "Calls that returned fmi3Fatal (including caught panics)",
    },
    LogCategory {
        name: "logHandledConditions",
        c_name: c"logHandledConditions",
        description: "Conditions the FMU handled as documented; the call returned OK (a communication step other than Ts, an FMU state passed instead of a pointer to it)",
    },
];

/// Index of the category called `name`.
pub fn category_index(name: &str) -> Option<usize> {
    CATEGORIES.iter().position(|c| c.name == name)
}

/// The category a failure of this severity is logged under.
pub fn failure_category(s: Severity) -> usize {
    match s {
        Severity::Discard => DISCARD,
        Severity::Error => ERROR,
        Severity::Fatal => FATAL,
    }
}

/// Which categories are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogSettings {
    pub enabled: [bool; CATEGORIES.len()],
}

impl LogSettings {
    /// FMI 3.0 instantiation: `loggingOn` switches every category.
    pub fn fmi3(logging_on: bool) -> Self {
        Self {
            enabled: [logging_on; CATEGORIES.len()],
        }
    }

    /// FMI 2.0 instantiation: `loggingOn` switches the debug categories; the status
    /// categories are on.
    pub fn fmi2(logging_on: bool) -> Self {
        let mut enabled = [true; CATEGORIES.len()];
        enabled[EVENTS] = logging_on;
        enabled[HANDLED] = logging_on;
        Self { enabled }
    }

    /// fmi(2|3)SetDebugLogging: no categories = all of them. An unknown name is refused
    /// and nothing changes.
    pub fn set(&mut self, logging_on: bool, categories: &[&str]) -> Result<(), String> {
        let mut next = *self;
        if categories.is_empty() {
            next.enabled = [logging_on; CATEGORIES.len()];
        } else {
            for name in categories {
                let i = category_index(name).ok_or_else(|| {
                    let known: Vec<&str> = CATEGORIES.iter().map(|c| c.name).collect();
                    format!(
                        "unknown log category `{name}` (known: {})",
                        known.join(", ")
                    )
                })?;
                next.enabled[i] = logging_on;
            }
        }
        *self = next;
        Ok(())
    }

    /// Should a message of category `index` go out?
    #[inline]
    pub fn wants(&self, index: usize) -> bool {
        self.enabled[index]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmi3_logging_off_switches_every_category_off() {
        let mut s = LogSettings::fmi3(false);
        assert!((0..CATEGORIES.len()).all(|i| !s.wants(i)));
        s.set(true, &["logStatusFatal"]).unwrap();
        assert!(s.wants(FATAL) && !s.wants(ERROR) && !s.wants(EVENTS));
        s.set(true, &[]).unwrap();
        assert!((0..CATEGORIES.len()).all(|i| s.wants(i)));
        s.set(false, &["logEvents"]).unwrap();
        assert!(!s.wants(EVENTS) && s.wants(ERROR));
    }

    #[test]
    fn fmi2_logging_off_keeps_the_status_categories_until_switched_off() {
        let mut s = LogSettings::fmi2(false);
        assert!(!s.wants(EVENTS) && !s.wants(HANDLED));
        assert!(s.wants(WARNING) && s.wants(ERROR) && s.wants(FATAL));
        s.set(false, &["logStatusError"]).unwrap();
        assert!(!s.wants(ERROR) && s.wants(FATAL));
        s.set(false, &[]).unwrap();
        assert!((0..CATEGORIES.len()).all(|i| !s.wants(i)));
    }

    #[test]
    fn an_unknown_category_is_refused_and_changes_nothing() {
        let mut s = LogSettings::fmi3(true);
        let before = s;
        let e = s.set(false, &["logEvents", "noSuchCategory"]).unwrap_err();
        assert!(e.contains("noSuchCategory"), "{e}");
        assert_eq!(s, before);
    }
}
