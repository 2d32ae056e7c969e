//! The diagnostics advisor: watches a running [`Controller`] after every sample and reports,
//! once per episode, the patterns that usually mean a wrong plant model, unit or sign (the
//! adaptive gain pinned at its maximum, a saturated command, a disturbance estimate spanning
//! the command range, positions beyond a plausible stroke, an observer that cannot follow
//! y). It only observes: nothing it does reaches the controller or its command.
//!
//! Plain Rust like the rest of the core: no allocation per sample (the fractions are
//! exponentially weighted averages, no buffers), and the findings are values; what to say
//! about them is the caller's (the KesoAsmc FMU turns them into log messages).
//!
//! ```
//! use keso_control::advisor::{Advisor, AdvisorLimits, Finding, Observation};
//! use keso_control::{Controller, ControllerConfig, Measurement, Reference};
//!
//! let mut controller = Controller::new(&ControllerConfig::default()).unwrap();
//! let mut advisor = Advisor::new();
//! let limits = AdvisorLimits::default();
//! let mut findings = Vec::new();
//! // A position given in millimetres instead of metres: 15 mm read as 15 m.
//! let (y, x_ref) = (15.0, 15.0);
//! controller.step(&Measurement {
//!     y,
//!     reference: Reference::position(x_ref),
//!     known_state: None,
//! });
//! let seen = Observation { time: 0.0, interval: 1e-3, y, x_ref, driving: true };
//! advisor.observe(&controller, &seen, &limits, |f| findings.push(f));
//! assert!(matches!(findings[0], Finding::BeyondStroke { position: 15.0, .. }));
//! ```
#![forbid(unsafe_code)]

use crate::{Controller, ControllerKind};

/// Time constant [s] of the advisor's fractions ("the fraction of the last second"): an
/// exponentially weighted average of each condition over the samples, weight dt / 1 s, so
/// that it needs no buffer (the per-sample path allocates nothing) and follows any sample
/// interval.
pub const ADVISOR_WINDOW: f64 = 1.0;

/// A fraction's episode ends when it falls below this share of `advisorFraction` (hysteresis:
/// a fraction hovering at the threshold is one episode, not one warning per crossing).
pub const ADVISOR_HYSTERESIS: f64 = 0.5;

/// k_s counts as at k_max within this relative distance (the adaptation clamps it to k_max
/// exactly; the margin only absorbs rounding).
pub const ADVISOR_GAIN_TOLERANCE: f64 = 1e-9;

/// d_hat counts as at +-u_max from this share of u_max on (the KESO's extended state is not
/// clamped: a d_hat this close to the whole command range leaves the law nothing to act with).
pub const ADVISOR_DISTURBANCE_SHARE: f64 = 0.99;

/// When a condition counts as an episode (the KesoAsmc FMU's `advisor*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdvisorLimits {
    /// How long [s] k_s must stay at k_max (eq. (20)'s upper bound) before it is reported.
    pub gain_time: f64,
    /// Share of the last second a fractional condition must hold (saturation, d_hat at
    /// +-u_max, the observer error).
    pub fraction: f64,
    /// Plausible stroke [m]: |y| or |x_ref| beyond it means another unit (millimetres).
    pub stroke: f64,
    /// Observer output error |y - x1_hat| [m] that counts as not following y.
    pub observer_error: f64,
}

impl Default for AdvisorLimits {
    /// The KesoAsmc FMU's start values.
    fn default() -> Self {
        Self {
            gain_time: 1.0,
            fraction: 0.5,
            stroke: 10.0,
            observer_error: 1e-3,
        }
    }
}

/// What the advisor looks at besides the controller's diagnostics: the sample and its inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time of the sample t_k [s].
    pub time: f64,
    /// The interval [s] the sample closes (the fractions weight it).
    pub interval: f64,
    /// Measured displacement y [m] of the sample.
    pub y: f64,
    /// Reference position x_ref [m] of the sample.
    pub x_ref: f64,
    /// The controller drives the plant (false: observe-only, u and x_ref not in use).
    pub driving: bool,
}

/// An episode that starts at a sample, with the numbers that describe it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Finding {
    /// k_s has been at k_max (eq. (20)) since `since` [s], for `held` [s].
    GainAtMax { since: f64, held: f64 },
    /// u was saturated for `fraction` of the last second.
    Saturated { fraction: f64 },
    /// |d_hat| = |`disturbance`| [V] at +-u_max for `fraction` of the last second.
    DisturbanceAtLimit { disturbance: f64, fraction: f64 },
    /// y = `position` or x_ref = `reference` [m] beyond the plausible stroke.
    BeyondStroke { position: f64, reference: f64 },
    /// y - x1_hat = `error` [m] beyond the limit for `fraction` of the last second.
    ObserverError { error: f64, fraction: f64 },
}

/// One of the advisor's conditions: its weighted fraction (or the time it has held since)
/// and whether its episode has been reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// The weighted fraction of the last second the condition held (fractions), or the time
    /// it began (NaN when it does not hold; k_s at k_max).
    pub measure: f64,
    /// The episode has been reported (and has not ended since).
    pub reported: bool,
}

impl Episode {
    /// No episode; `measure` the condition's start (0 for a fraction, NaN for a duration).
    pub const fn new(measure: f64) -> Self {
        Self {
            measure,
            reported: false,
        }
    }

    /// Weights `holds` into the fraction over the interval `dt`; true when an episode starts
    /// (the fraction crosses `limit` while none is reported).
    #[inline]
    pub fn fraction(&mut self, holds: bool, dt: f64, limit: f64) -> bool {
        let w = (dt / ADVISOR_WINDOW).clamp(0.0, 1.0);
        self.measure += w * (f64::from(u8::from(holds)) - self.measure);
        if self.reported {
            self.reported = self.measure >= ADVISOR_HYSTERESIS * limit;
            false
        } else {
            self.reported = holds && self.measure > limit;
            self.reported
        }
    }

    /// True when `holds` has held since `since` for longer than `limit` at `t` (an episode
    /// starts); the episode ends when it stops holding.
    #[inline]
    pub fn duration(&mut self, holds: bool, t: f64, limit: f64) -> bool {
        if !holds {
            *self = Self::new(f64::NAN);
            return false;
        }
        if self.measure.is_nan() {
            self.measure = t;
        }
        let start = !self.reported && t - self.measure >= limit;
        self.reported |= start;
        start
    }

    /// An episode that begins at once and ends when the condition stops holding.
    #[inline]
    pub fn instant(&mut self, holds: bool) -> bool {
        let start = holds && !self.reported;
        self.reported = holds;
        start
    }
}

/// The advisor's state: one [`Episode`] per condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advisor {
    gain: Episode,
    saturation: Episode,
    disturbance: Episode,
    stroke: Episode,
    observer: Episode,
}

impl Default for Advisor {
    fn default() -> Self {
        Self::new()
    }
}

impl Advisor {
    /// No condition seen yet.
    pub const fn new() -> Self {
        Self {
            gain: Episode::new(f64::NAN),
            saturation: Episode::new(0.0),
            disturbance: Episode::new(0.0),
            stroke: Episode::new(0.0),
            observer: Episode::new(0.0),
        }
    }

    /// After `controller` ran the sample `seen`: the episodes that start at it, through
    /// `found`, in a fixed order (gain, saturation, disturbance, stroke, observer).
    pub fn observe(
        &mut self,
        controller: &Controller,
        seen: &Observation,
        limits: &AdvisorLimits,
        mut found: impl FnMut(Finding),
    ) {
        let d = &controller.diagnostics;
        let config = &controller.config;
        let (t, dt, fraction) = (seen.time, seen.interval, limits.fraction);
        let adaptive = config.controller == ControllerKind::AdaptiveSmc;
        let k_max = config.adaptation.max_gain;
        let at_max = adaptive && d.switching_gain >= k_max * (1.0 - ADVISOR_GAIN_TOLERANCE);
        if self.gain.duration(at_max, t, limits.gain_time) {
            found(Finding::GainAtMax {
                since: self.gain.measure,
                held: t - self.gain.measure,
            });
        }
        if seen.driving && self.saturation.fraction(d.saturated, dt, fraction) {
            found(Finding::Saturated {
                fraction: self.saturation.measure,
            });
        }
        let disturbance = d.disturbance_estimate;
        let d_at_max = disturbance.abs() >= ADVISOR_DISTURBANCE_SHARE * config.limits.max_command;
        if self.disturbance.fraction(d_at_max, dt, fraction) {
            found(Finding::DisturbanceAtLimit {
                disturbance,
                fraction: self.disturbance.measure,
            });
        }
        let (y, x_ref) = (seen.y, seen.x_ref);
        let beyond = y.abs() > limits.stroke || (seen.driving && x_ref.abs() > limits.stroke);
        if self.stroke.instant(beyond) {
            found(Finding::BeyondStroke {
                position: y,
                reference: x_ref,
            });
        }
        let error = y - d.position_estimate;
        if self
            .observer
            .fraction(error.abs() > limits.observer_error, dt, fraction)
        {
            found(Finding::ObserverError {
                error,
                fraction: self.observer.measure,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ControllerConfig;

    #[test]
    fn an_advisor_fraction_weights_each_interval_up_to_a_whole_window_and_starts_above_the_limit() {
        // Half a window holding: the fraction is 1/2, exactly at a limit of 1/2: no episode yet.
        let mut e = Episode::new(0.0);
        assert!(!e.fraction(true, 0.5 * ADVISOR_WINDOW, 0.5));
        assert_eq!(e.measure, 0.5);
        // A bit more: above the limit, the episode starts, once.
        assert!(e.fraction(true, 0.1 * ADVISOR_WINDOW, 0.5));
        assert!(!e.fraction(true, 0.1 * ADVISOR_WINDOW, 0.5));
        // An interval longer than the window counts as one whole window.
        let mut e = Episode::new(0.0);
        assert!(e.fraction(true, 1.5 * ADVISOR_WINDOW, 0.5));
        assert_eq!(e.measure, 1.0);
        // Reported until the fraction falls below the hysteresis share of the limit.
        let limit = 0.5;
        let mut falls = 0;
        while e.reported {
            e.fraction(false, 0.05 * ADVISOR_WINDOW, limit);
            falls += 1;
            if e.reported {
                assert!(e.measure >= ADVISOR_HYSTERESIS * limit);
            }
        }
        assert!(e.measure < ADVISOR_HYSTERESIS * limit && falls > 1);
    }

    #[test]
    fn an_advisor_duration_starts_once_the_condition_has_held_for_the_limit_and_ends_with_it() {
        let limit = 0.5;
        let mut e = Episode::new(f64::NAN);
        assert!(!e.duration(false, 0.5, limit));
        assert!(!e.duration(true, 1.0, limit), "just began");
        assert!(!e.duration(true, 1.25, limit), "held for half the limit");
        assert!(e.duration(true, 1.5, limit), "held for the limit");
        assert!(!e.duration(true, 2.0, limit), "reported once");
        assert!(!e.duration(false, 2.1, limit));
        assert!(e.measure.is_nan() && !e.reported);
        assert!(!e.duration(true, 3.0, limit), "a new episode begins");
        assert!(e.duration(true, 3.5, limit));
    }

    /// The findings after one sample closing `dt` of a controller whose diagnostics are
    /// `set`'s (the advisor reads them, nothing else of the controller's state).
    fn findings(dt: f64, seen: Observation, set: impl Fn(&mut crate::Diagnostics)) -> Vec<Finding> {
        let mut c = Controller::new(&ControllerConfig::default()).unwrap();
        set(&mut c.diagnostics);
        let mut found = Vec::new();
        let seen = Observation {
            interval: dt,
            ..seen
        };
        Advisor::new().observe(&c, &seen, &AdvisorLimits::default(), |f| found.push(f));
        found
    }

    const AT_REST: Observation = Observation {
        time: 0.0,
        interval: 1e-3,
        y: 0.0,
        x_ref: 0.0,
        driving: true,
    };

    #[test]
    fn the_stroke_finding_is_for_y_or_x_ref_strictly_beyond_it_x_ref_only_when_driving() {
        let stroke = AdvisorLimits::default().stroke;
        let says = |y: f64, x_ref: f64, driving: bool| {
            let seen = Observation {
                y,
                x_ref,
                driving,
                ..AT_REST
            };
            findings(1e-3, seen, |d| d.position_estimate = y)
                .iter()
                .any(|f| matches!(f, Finding::BeyondStroke { .. }))
        };
        assert!(!says(stroke, stroke, true), "at the stroke");
        assert!(says(2.0 * stroke, 0.0, true), "y alone");
        assert!(says(0.0, 2.0 * stroke, true), "x_ref alone, driving");
        assert!(
            !says(0.0, 2.0 * stroke, false),
            "x_ref is not used observing only"
        );
        assert!(says(2.0 * stroke, 0.0, false), "y, observing only");
    }

    #[test]
    fn the_disturbance_finding_is_for_d_hat_at_99_percent_of_u_max_or_more() {
        let u_max = ControllerConfig::default().limits.max_command;
        let says = |d: f64| {
            // A whole window at that d_hat: the fraction is 1.
            findings(ADVISOR_WINDOW, AT_REST, |g| g.disturbance_estimate = d)
                .iter()
                .any(|f| matches!(f, Finding::DisturbanceAtLimit { disturbance, .. } if *disturbance == d))
        };
        assert!(says(ADVISOR_DISTURBANCE_SHARE * u_max));
        assert!(says(-u_max));
        assert!(!says(0.98 * u_max));
    }

    #[test]
    fn the_observer_finding_is_for_an_output_error_strictly_beyond_its_limit() {
        let limit = AdvisorLimits::default().observer_error;
        let says = |error: f64| {
            let seen = Observation {
                y: error,
                ..AT_REST
            };
            findings(ADVISOR_WINDOW, seen, |d| d.position_estimate = 0.0)
                .iter()
                .any(|f| matches!(f, Finding::ObserverError { .. }))
        };
        assert!(!says(limit), "at the limit");
        assert!(says(1.01 * limit));
        assert!(says(-1.01 * limit));
    }

    #[test]
    fn the_gain_finding_is_for_k_s_held_at_k_max_for_the_gain_time_adaptive_only() {
        let k_max = ControllerConfig::default().adaptation.max_gain;
        let limits = AdvisorLimits::default();
        let mut c = Controller::new(&ControllerConfig::default()).unwrap();
        c.diagnostics.switching_gain = k_max;
        let mut advisor = Advisor::new();
        let mut found = Vec::new();
        for k in 0..=1001 {
            let seen = Observation {
                time: k as f64 * 1e-3,
                ..AT_REST
            };
            advisor.observe(&c, &seen, &limits, |f| found.push(f));
        }
        assert_eq!(
            found,
            [Finding::GainAtMax {
                since: 0.0,
                held: 1.0
            }]
        );
    }
}
