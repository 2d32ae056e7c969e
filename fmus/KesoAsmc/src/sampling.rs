//! KesoAsmc's sampling policy: which sample a doStep runs and for which interval, given the
//! communication steps (the book's page `docs/src/guide/communication-step.md`). [`Timing`]
//! keeps the record of the steps; [`step`] runs one doStep's sample on the controller and
//! collects what the FMU reports about it.
#![forbid(unsafe_code)]

use fmi_export::clock::{SampleClock, SAMPLE_TOLERANCE};
use fmi_export::model::Values;
use fmi_export::status::{Failure, Success};
use keso_control::advisor::Advisor;
use keso_control::{Controller, Measurement, Reference};

use crate::advice;
use crate::model::{config_failure, write_calculated, write_outputs};
use crate::model::{
    DDDX_REF, DDX_REF, DX_REF, OBSERVE_ONLY, USE_KNOWN_STATE, U_APPLIED, X1_TRUE, X2_TRUE, X3_TRUE,
    X_REF, Y,
};

/// Most controller samples one doStep runs (about 0.4 s of computing): a longer step is
/// discarded unchanged, so that no step size can make a call hang.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Longest communication step [s] the controller follows with Ts = 0 (a discretization over
/// longer intervals is refused as a discarded step).
pub const MAX_FOLLOWED_STEP: f64 = 1e4;

/// How many changes of the communication step are reported (each with a warning) before
/// the FMU stops reporting them: a master that varies h at every step (jitter) gets this many
/// warnings, not one per step.
pub const STEP_CHANGES_REPORTED: u32 = 3;

/// When the controller samples, given the communication steps (see the module documentation,
/// "Communication step and sample time").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Timing {
    /// Ts as set; 0 = follow the communication step.
    pub(crate) nominal: f64,
    /// Time of the last sample run; NaN before the first.
    pub(crate) last_sample: f64,
    /// h of the previous doStep; NaN before the first.
    pub(crate) last_step: f64,
    /// Warnings about h given so far.
    pub(crate) step_warnings: u32,
    /// The bandwidths [w_ref, w_s] in use when last reported (the configured ones at first).
    pub(crate) bandwidths: [f64; 2],
}

impl Timing {
    pub(crate) fn new(nominal: f64, bandwidths: [f64; 2]) -> Self {
        Self {
            nominal,
            last_sample: f64::NAN,
            last_step: f64::NAN,
            step_warnings: 0,
            bandwidths,
        }
    }

    fn follows_the_step(&self) -> bool {
        self.nominal == 0.0
    }

    /// A step of at least Ts (or any step with Ts = 0): one sample at its start.
    fn whole_step(&self, h: f64) -> bool {
        self.follows_the_step() || h >= self.nominal * (1.0 - SAMPLE_TOLERANCE)
    }

    /// The interval a sample at `t` closes: since the last sample, or `first` for the first
    /// one; snapped to Ts, then to the controller's current period, when within the
    /// tolerance (accumulated rounding of the communication points must not re-discretize).
    fn interval(&self, t: f64, first: f64, current: f64) -> f64 {
        let dt = if self.last_sample.is_finite() {
            t - self.last_sample
        } else {
            first
        };
        let near = |a: f64, b: f64| (a - b).abs() <= SAMPLE_TOLERANCE * b;
        if !self.follows_the_step() && near(dt, self.nominal) {
            self.nominal
        } else if near(dt, current) {
            current
        } else {
            dt
        }
    }

    /// The warning for a step of size `h`, if h changed and is worth one (see
    /// [`step_message`]); counts it.
    fn report_step(&mut self, h: f64) -> Option<String> {
        let same = (h - self.last_step).abs() <= SAMPLE_TOLERANCE * self.last_step;
        self.last_step = h;
        if same || self.follows_the_step() || self.step_warnings >= STEP_CHANGES_REPORTED {
            return None;
        }
        let at_ts = (h - self.nominal).abs() <= SAMPLE_TOLERANCE * self.nominal;
        if at_ts && self.step_warnings == 0 {
            return None; // h = Ts from the first step: as designed, nothing to say
        }
        Some(self.changed_step(h))
    }

    /// [`Self::report_step`]'s message, out of the per-step path (the step's code stays
    /// compact in the instruction cache: the closed loop evicts it between steps).
    #[cold]
    #[inline(never)]
    fn changed_step(&mut self, h: f64) -> String {
        let mut m = step_message(h, self.nominal);
        m.push_str(self.count());
        m
    }

    /// Count a warning about the timing; the last one allowed says so.
    fn count(&mut self) -> &'static str {
        self.step_warnings += 1;
        if self.step_warnings == STEP_CHANGES_REPORTED {
            " (the sample interval has changed 3 times: further changes are not reported)"
        } else {
            ""
        }
    }
}

/// What the controller does with a communication step `h` that differs from `ts`, and how
/// to make them match.
fn step_message(h: f64, ts: f64) -> String {
    let matching = format!(
        "To sample at Ts, give the FMU a communication step of Ts = {ts} s (Simulink FMU Import \
         block: sample time; Amesim FMI import: communication interval; OMSimulator: step size; \
         fmpy: output_interval / step_size); to run at this step instead, set Ts = {h} s, or \
         Ts = 0 to follow the communication step; either silences this message"
    );
    let ratio = h / ts;
    if (h - ts).abs() <= SAMPLE_TOLERANCE * ts {
        format!(
            "communicationStepSize h = {h} s equals Ts = {ts} s again: one sample per step, \
             discretized for Ts"
        )
    } else if h > ts {
        let multiple = (ratio - ratio.round()).abs() <= SAMPLE_TOLERANCE * ratio;
        format!(
            "communicationStepSize h = {h} s differs from Ts = {ts} s (h = {ratio} Ts{}): the \
             inputs change only at communication points and the master holds u over the step, so \
             the controller samples once per step, at h instead of Ts: it computes u from the \
             inputs at the step's start, holds it over the step, and advances the observer, the \
             filters and the adaptive gain over the actual interval since its last sample, \
             discretized exactly for that interval. {matching}.",
            if multiple {
                ""
            } else {
                ", not a whole multiple"
            }
        )
    } else {
        let divisor = ((1.0 / ratio) - (1.0 / ratio).round()).abs() <= SAMPLE_TOLERANCE / ratio;
        format!(
            "communicationStepSize h = {h} s is shorter than Ts = {ts} s{}: the controller keeps \
             sampling every Ts on its own grid; a step that contains a sample instant runs it with \
             the inputs set at the step's start (up to h earlier), and the outputs change only \
             after such steps. {matching}.",
            if divisor {
                ""
            } else {
                " and does not divide it"
            }
        )
    }
}

/// The warning when a tracking differentiator's bandwidth had to be lowered for the
/// interval `dt` (or is back to its configured value).
fn bandwidth_message(name: &str, configured: f64, used: f64, dt: f64) -> String {
    if used < configured {
        format!(
            "`{name}` = {configured} rad/s times the sample interval {dt} s is {} > {}: the tracking \
             differentiator would ring after every corner of its input; lowered to {used} rad/s \
             while the interval is {dt} s (set `{name}` <= {used}, or use a shorter step)",
            configured * dt,
            keso_control::MAX_BANDWIDTH_PERIOD_PRODUCT
        )
    } else {
        format!("`{name}` is back to its configured {configured} rad/s (sample interval {dt} s)")
    }
}

/// What a doStep says besides its outputs: the handled conditions' messages (a step other
/// than Ts, a bandwidth lowered for it: done as documented, logged at OK) and the warnings,
/// one per line. Both empty on a usual step, which then builds no message and moves no
/// strings around (the per-step path stays short: see [`step`]).
#[derive(Debug, Default)]
pub(crate) struct Said {
    handled: Option<String>,
    warnings: String,
}

impl Said {
    /// Nothing to log.
    #[inline]
    pub(crate) fn is_quiet(&self) -> bool {
        self.handled.is_none() && self.warnings.is_empty()
    }

    /// Add a warning (a line of its own).
    #[cold]
    #[inline(never)]
    pub(crate) fn warn(&mut self, m: String) {
        if !self.warnings.is_empty() {
            self.warnings.push('\n');
        }
        self.warnings.push_str(&m);
    }

    /// Add a handled condition's message (a line of its own).
    #[cold]
    #[inline(never)]
    fn handle(&mut self, m: String) {
        self.handled = Some(match self.handled.take() {
            Some(step) => format!("{step}\n{m}"),
            None => m,
        });
    }

    /// The step's success status with what was said: a warning carries the handled messages
    /// along (one message); handled messages alone are [`Success::Handled`].
    #[cold]
    #[inline(never)]
    pub(crate) fn into_success(self) -> Success {
        match (self.handled, self.warnings.is_empty()) {
            (None, true) => Success::Ok,
            (Some(m), true) => Success::Handled(m.into()),
            (Some(m), false) => Success::Warning(format!("{m}\n{}", self.warnings).into()),
            (None, false) => Success::Warning(self.warnings.into()),
        }
    }
}

/// One doStep from `t` over `h` on the running controller `c`: refuses a step too long to
/// run or to discretize for (nothing changed), re-discretizes the controller for the
/// interval its sample closes, runs that sample (at most one) with the inputs in `values`,
/// writes the outputs and lets the advisor look at it. What the step has to say (the handled
/// conditions' messages, logged at OK, and the warnings) goes to `said`.
// The model's parts the step changes, each by itself (the controller is borrowed out of the
// model's Option), and the step's own arguments.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step(
    c: &mut Controller,
    clock: &mut SampleClock,
    timing: &mut Timing,
    advisor: &mut Advisor,
    values: &mut Values,
    t: f64,
    h: f64,
    said: &mut Said,
) -> Result<(), Failure> {
    let end = t + h;
    let measurement = Measurement {
        y: values[Y],
        reference: Reference {
            position: values[X_REF],
            velocity: values[DX_REF],
            acceleration: values[DDX_REF],
            jerk: values[DDDX_REF],
        },
        known_state: values[USE_KNOWN_STATE]
            .then(|| [values[X1_TRUE], values[X2_TRUE], values[X3_TRUE]]),
    };
    let ts = timing.nominal;
    let whole = timing.whole_step(h);
    // Bounded work and a sane discretization: refuse before touching anything.
    let periods = if timing.follows_the_step() {
        0.0
    } else if whole {
        h / ts
    } else {
        ((end - clock.next_time()) / ts).ceil()
    };
    let too_long = timing.follows_the_step() && h > MAX_FOLLOWED_STEP;
    if periods > MAX_SAMPLES_PER_STEP || too_long {
        return Err(too_long_step(h, periods, ts));
    }
    // The sample of this step, if any, and the interval it closes: at the start of a whole
    // step; in a step shorter than Ts the grid instant inside it (at most one).
    let sample = if whole {
        Some((t, timing.interval(t, h, c.period())))
    } else {
        let mut clock = *clock;
        clock
            .take_due(end)
            .map(|tk| (tk, timing.interval(tk, ts, c.period())))
    };
    let mut rediscretized = false;
    if let Some((_, dt)) = sample {
        if dt != c.period() {
            // On error set_period changes nothing: the step is refused, the instance as it was.
            c.set_period(dt)
                .map_err(|e| undiscretizable_step(h, dt, &e))?;
            rediscretized = true;
        }
    }

    // Handled conditions: a step other than Ts, and a bandwidth lowered for it, are done
    // exactly as the communication-step page documents, so their messages are logged at OK
    // (`logHandledConditions`); the advisor's findings and a fault stay warnings.
    let counted = match timing.report_step(h) {
        Some(m) => {
            said.handle(m);
            true
        }
        None => false,
    };
    if rediscretized {
        if let Some(m) = report_bandwidths(c, timing, counted) {
            said.handle(m);
        }
        write_calculated(values, c);
    }
    let mut fault_began = false;
    if let Some((tk, dt)) = sample {
        let before = c.diagnostics().fault;
        if values[OBSERVE_ONLY] {
            c.observe(values[Y], values[U_APPLIED]);
        } else {
            c.step(&measurement);
        }
        fault_began = !before && c.diagnostics().fault;
        timing.last_sample = tk;
        write_outputs(values, &c.diagnostics());
        advice::advise(advisor, values, c, tk, dt, said);
    }
    if whole {
        // The next step, should it be shorter than Ts, samples from its start on.
        *clock = SampleClock::new(end, if ts > 0.0 { ts } else { h });
    } else if sample.is_some() {
        clock.take_due(end);
    }
    if fault_began {
        // Once per fault episode (the flag's rising edge), not at every bad sample.
        said.warn(advice::fault_message(values));
    }
    Ok(())
}

/// The step refused as too long to run: the Discard's message.
#[cold]
#[inline(never)]
fn too_long_step(h: f64, periods: f64, ts: f64) -> Failure {
    Failure::discard(format!(
        "communicationStepSize = {h} covers {periods:e} sample periods of Ts = {ts}; at \
         most {MAX_SAMPLES_PER_STEP:e} periods per step, and {MAX_FOLLOWED_STEP} s with \
         Ts = 0 (split the step)"
    ))
}

/// The step refused because the controller cannot be discretized for its interval `dt`.
#[cold]
#[inline(never)]
fn undiscretizable_step(h: f64, dt: f64, e: &keso_control::ConfigError) -> Failure {
    Failure::discard(format!(
        "communicationStepSize = {h}: the controller cannot be discretized for \
         a sample interval of {dt} s ({}); use a shorter step",
        config_failure(e).message
    ))
}

/// After a re-discretization: the message about the bandwidths now in use, when they changed
/// (with the step's own message, or counted as one: bounded under jitter).
#[cold]
#[inline(never)]
fn report_bandwidths(c: &Controller, timing: &mut Timing, counted: bool) -> Option<String> {
    let dt = c.period();
    let used = c.bandwidths();
    let config = c.config();
    let configured = [
        config.reference_differentiator_bandwidth,
        config.adaptation.differentiator_bandwidth,
    ];
    // Reported with the step's own message, or counted as one (jitter: bounded).
    let report =
        used != timing.bandwidths && (counted || timing.step_warnings < STEP_CHANGES_REPORTED);
    let message = report.then(|| {
        let suffix = if counted { "" } else { timing.count() };
        let mut m = String::new();
        for (i, name) in ["w_ref", "w_s"].into_iter().enumerate() {
            if used[i] != timing.bandwidths[i] {
                if !m.is_empty() {
                    m.push_str("; ");
                }
                m.push_str(&bandwidth_message(name, configured[i], used[i], dt));
            }
        }
        m.push_str(suffix);
        m
    });
    timing.bandwidths = used;
    message
}
