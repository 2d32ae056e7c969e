//! Log categories every FMU of the project declares (modelDescription.xml `LogCategories`)
//! and the policy of what is logged. Independent of the FMI version.
//!
//! Policy: warnings, discards, errors and fatal errors are always sent to the importer's
//! logger (when it gave one); `logEvents` (one line per lifecycle call and step) only when
//! logging is on and that category is enabled.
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

pub static CATEGORIES: [LogCategory; 5] = [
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
    pub logging_on: bool,
    pub enabled: [bool; CATEGORIES.len()],
}

impl LogSettings {
    pub fn new(logging_on: bool) -> Self {
        Self {
            logging_on,
            enabled: [true; CATEGORIES.len()],
        }
    }

    /// fmi(2|3)SetDebugLogging: no categories = all of them. An unknown name is refused
    /// and nothing changes.
    pub fn set(&mut self, logging_on: bool, categories: &[&str]) -> Result<(), String> {
        let mut next = *self;
        next.logging_on = logging_on;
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
        if index == EVENTS {
            self.logging_on && self.enabled[EVENTS]
        } else {
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_are_logged_only_when_logging_is_on_and_errors_always() {
        let mut s = LogSettings::new(false);
        assert!(!s.wants(EVENTS));
        assert!(s.wants(ERROR));
        s.set(true, &[]).unwrap();
        assert!(s.wants(EVENTS));
        s.set(false, &["logEvents"]).unwrap();
        assert!(!s.wants(EVENTS));
        assert!(s.wants(FATAL));
    }

    #[test]
    fn an_unknown_category_is_refused_and_changes_nothing() {
        let mut s = LogSettings::new(true);
        let before = s;
        let e = s.set(false, &["logEvents", "noSuchCategory"]).unwrap_err();
        assert!(e.contains("noSuchCategory"), "{e}");
        assert_eq!(s, before);
    }
}
