//! The instance logic shared by every FMU of the project and by every FMI front end: the
//! state machine, the checks on every get and set, time keeping and FMU states. No FMI
//! version's C types, call names, type names or mode names appear here: the front ends
//! ([`super::fmi3`], and `super::fmi2` with the `fmi2` feature) pass a [`Vocabulary`] with
//! the names and the few rules in which their state tables differ, map C calls onto these
//! methods and the [`Outcome`]s back onto status codes.
//!
//! # State machine (co-simulation)
//!
//! ```text
//!  Instantiated --enterInitializationMode--> InitializationMode --exitInitializationMode--> StepMode
//!  StepMode --doStep--> StepMode          StepMode --terminate--> Terminated
//!  StepMode --doStep returns Discard--> StepFailed   (FMI 2.0; --terminate--> Terminated)
//!  any state --a call returns Error--> Terminated (FMI 3.0) / Error (FMI 2.0)
//!  any state --reset--> Instantiated (start values)
//!  any state --set FMU state--> the mode of that state
//! ```
//!
//! Event Mode is not reachable: the layer does not implement it (eventModeUsed is refused,
//! a model with hasEventMode = true is refused by its build script).
//!
//! A call in a state that does not allow it fails with an error whose message starts with
//! `illegal call sequence` and leaves the instance unchanged (but for the error transition,
//! which every Error takes).
#![forbid(unsafe_code)]

use super::model::{Causality, Initial, Model, ModelInfo, Values, VarType, Variability, Variable};
use super::state::{self, StateReader, StateWriter};
use super::status::{worse, Failure, Outcome, Severity, Success, OK};

/// The modes of the co-simulation state machine this layer implements. An FMU state holds
/// one of the first five; [`Mode::StepFailed`] and [`Mode::Error`] are what
/// [`Instance::mode`] reports while the instance is halted (see [`Vocabulary::after_error`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    InitializationMode,
    StepMode,
    /// Not reachable (see the module documentation); kept for the serialized-state codes.
    EventMode,
    Terminated,
    /// FMI 2.0 `stepFailed`: the last doStep returned Discard.
    StepFailed,
    /// FMI 2.0 `error`: a call returned Error.
    Error,
}

impl Mode {
    fn code(self) -> u64 {
        match self {
            Self::Instantiated => 0,
            Self::InitializationMode => 1,
            Self::StepMode => 2,
            Self::EventMode => 3,
            Self::Terminated => 4,
            // Never stored (the stored mode of a halted instance is the one it halted in).
            Self::StepFailed | Self::Error => 2,
        }
    }

    fn from_code(code: u64) -> Option<Self> {
        Some(match code {
            0 => Self::Instantiated,
            1 => Self::InitializationMode,
            2 => Self::StepMode,
            3 => Self::EventMode,
            4 => Self::Terminated,
            _ => return None,
        })
    }
}

/// What a front end tells the instance logic about its FMI version: the names of calls,
/// types and modes the logic uses in its messages (an FMI 2.0 importer reads `fmi2DoStep`,
/// `Real` and `stepComplete`, never `fmi3DoStep`, `Float64` and `Step Mode`), and the few
/// rules in which the two versions' state tables differ.
#[derive(Debug)]
pub struct Vocabulary {
    pub setup_experiment: &'static str,
    pub enter_initialization_mode: &'static str,
    pub exit_initialization_mode: &'static str,
    pub enter_event_mode: &'static str,
    pub enter_step_mode: &'static str,
    pub do_step: &'static str,
    pub terminate: &'static str,
    pub get_float64: &'static str,
    pub get_int64: &'static str,
    pub get_boolean: &'static str,
    pub set_float64: &'static str,
    pub set_int64: &'static str,
    pub set_boolean: &'static str,
    /// The message refusing the enter-Event-Mode call (this layer has no Event Mode).
    pub no_event_mode: &'static str,
    /// The name of a variable type in this version (FMI 2.0: Real, Integer, ...).
    pub type_name: fn(VarType) -> &'static str,
    /// The name of a mode in this version's state machine (FMI 2.0: its state names).
    pub mode_name: fn(Mode) -> &'static str,
    /// Rule: are getters allowed in Instantiated (FMI 3.0 yes, FMI 2.0 no)?
    pub getters_in_instantiated: bool,
    /// Rule: the mode after a call returned Error (FMI 3.0: Terminated, FMI 2.0: Error).
    pub after_error: Mode,
    /// Rule: does a doStep returning Discard lead to [`Mode::StepFailed`] (FMI 2.0)?
    pub step_failed: bool,
}

/// Why an instance stopped taking the normal calls (until a reset or an FMU state is set).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Halt {
    /// A doStep returned Discard (FMI 2.0 stepFailed).
    StepFailed,
    /// A call returned Error.
    Error,
}

/// What fmi2SetupExperiment set up for fmi2EnterInitializationMode.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Experiment {
    tolerance: Option<f64>,
    start_time: f64,
    stop_time: Option<f64>,
}

fn check_experiment(
    tolerance: Option<f64>,
    start_time: f64,
    stop_time: Option<f64>,
) -> Result<(), Failure> {
    if !start_time.is_finite() {
        return Err(Failure::error(format!(
            "startTime must be finite (got {start_time})"
        )));
    }
    if let Some(stop) = stop_time {
        if stop.is_nan() || stop < start_time {
            return Err(Failure::error(format!(
                "stopTime ({stop}) must not be before startTime ({start_time})"
            )));
        }
    }
    if let Some(tol) = tolerance {
        if tol.is_nan() || tol <= 0.0 {
            return Err(Failure::error(format!(
                "tolerance must be > 0 when defined (got {tol})"
            )));
        }
    }
    Ok(())
}

/// Relative tolerance used to compare communication points (the importer's
/// `currentCommunicationPoint` against the instance's time, and a step's end against
/// stopTime).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Everything an FMU state holds: the mode, the time, every variable value and the model.
#[derive(Debug, Clone)]
pub struct Core<M: Model> {
    mode: Mode,
    time: f64,
    start_time: f64,
    /// Something was set that the calculated values (or initial outputs) depend on.
    dirty: bool,
    values: Values,
    model: M,
}

impl<M: Model> Core<M> {
    fn start() -> Self {
        let values = Values::start(M::info());
        let model = M::new(&values);
        Self {
            mode: Mode::Instantiated,
            time: 0.0,
            start_time: 0.0,
            dirty: true,
            values,
            model,
        }
    }

    /// The mode this state was taken in.
    pub fn mode(&self) -> Mode {
        self.mode
    }
}

/// One FMU instance.
#[derive(Debug)]
pub struct Instance<M: Model> {
    name: String,
    resource_dir: Option<String>,
    voc: &'static Vocabulary,
    /// FMI 2.0: set by fmi2SetupExperiment, used by fmi2EnterInitializationMode.
    experiment: Option<Experiment>,
    /// The stopTime of the experiment (an experiment setting, not part of an FMU state).
    stop_time: Option<f64>,
    /// Set by a Discard of doStep (FMI 2.0) or an Error; cleared by reset and set-FMU-state.
    halt: Option<Halt>,
    core: Core<M>,
}

/// The value a Float64 get reads: the instance's time for the independent variable, else the
/// stored value (`var.slot` within the store).
#[inline(always)]
fn float64_value(values: &Values, var: &Variable, time: f64) -> f64 {
    if var.causality == Causality::Independent {
        time
    } else {
        values.float64[var.slot]
    }
}

/// `x` is finite, in one comparison (`is_finite` is a longer test of the bits).
#[inline(always)]
fn finite(x: f64) -> bool {
    x.abs() <= f64::MAX
}

/// do_step's refusal of a step size.
#[cold]
#[inline(never)]
fn step_size_failure(h: f64) -> Failure {
    Failure::error(format!(
        "communicationStepSize must be > 0 and finite (got {h})"
    ))
}

/// do_step's refusal of a communication point other than the instance's time.
#[cold]
#[inline(never)]
fn time_mismatch_failure(t: f64, time: f64) -> Failure {
    Failure::error(format!(
        "currentCommunicationPoint {t} does not match the FMU's time {time} \
         (restore an FMU state to go back in time)"
    ))
}

/// do_step's refusal of a step past stopTime.
#[cold]
#[inline(never)]
fn past_stop_failure(t: f64, h: f64, end: f64, stop: f64) -> Failure {
    Failure::error(format!(
        "a step from {t} by {h} to {end} would compute past stopTime = {stop}"
    ))
}

#[cold]
#[inline(never)]
fn illegal(call: &str, mode: &str) -> Failure {
    Failure::error(format!(
        "illegal call sequence: {call} is not allowed in {mode}"
    ))
}

/// A set refused by the model's check of the new parameters keeps the previous values: it
/// is a Discard ("the call was not successful and the FMU is in the same state as before
/// the call", FMI 3.0 §2.2.4), not an Error that would end the run (see
/// docs/src/developer/conformance.md).
fn kept_on_refusal(o: Outcome) -> Outcome {
    o.map_err(|f| match f.severity {
        Severity::Error => Failure {
            severity: Severity::Discard,
            message: f.message,
        },
        _ => f,
    })
}

/// Can an accessor for type `ty` read or write a variable of type `var` (Int64 and
/// enumerations share one)?
#[inline(always)]
fn type_matches(var: VarType, ty: VarType) -> bool {
    match ty {
        VarType::Int64 | VarType::Enumeration => {
            matches!(var, VarType::Int64 | VarType::Enumeration)
        }
        t => var == t,
    }
}

#[cold]
#[inline(never)]
fn counts_failure(n_vr: usize, n_values: usize, call: &str) -> Failure {
    Failure::error(format!(
        "{call}: nValues ({n_values}) must equal nValueReferences ({n_vr}): all variables are scalars"
    ))
}

/// Why a Float64 set of `x` into `var` is refused (a non-finite parameter, or out of range):
/// a Discard, nothing is stored.
#[cold]
#[inline(never)]
fn float_refused(call: &str, var: &Variable, x: f64) -> Failure {
    if var.causality == Causality::Parameter && !x.is_finite() {
        return Failure::discard(format!(
            "{call}: parameter `{}` must be finite (got {x})",
            var.name
        ));
    }
    match (var.min, var.max) {
        (Some(min), _) if x < min => Failure::discard(format!(
            "{call}: `{}` = {x} is below its minimum {min}",
            var.name
        )),
        (_, Some(max)) => Failure::discard(format!(
            "{call}: `{}` = {x} is above its maximum {max}",
            var.name
        )),
        _ => Failure::error(format!("{call}: internal: `{}` = {x} refused", var.name)),
    }
}

fn store_name(v: &Variable) -> &'static str {
    v.name
}

/// May `var` be set in the (stored) `mode` by the standard's rules? FMI 3.0 §2.3.2 /
/// FMI 2.0 §4.2.4: in Instantiated every non-constant variable with `initial` = exact or
/// approx (parameters, and outputs or locals that declare one) and the inputs; in
/// Initialization Mode those with `initial` = exact and the inputs; in Step Mode the inputs
/// and the tunable parameters. `None`: never settable (message by causality).
#[inline(always)]
fn settable_in(var: &Variable, mode: Mode) -> Option<bool> {
    let before_run = matches!(mode, Mode::Instantiated | Mode::InitializationMode);
    let running = matches!(mode, Mode::StepMode | Mode::EventMode);
    let initial_ok = |allowed: &[Initial]| var.initial.is_some_and(|i| allowed.contains(&i));
    Some(match var.causality {
        Causality::Parameter => match var.variability {
            Variability::Tunable => before_run || running,
            Variability::Fixed => before_run,
            _ => false,
        },
        Causality::Input => before_run || running,
        Causality::Output | Causality::Local | Causality::CalculatedParameter
            if var.variability != Variability::Constant
                && initial_ok(&[Initial::Exact, Initial::Approx]) =>
        {
            match mode {
                Mode::Instantiated => true,
                Mode::InitializationMode => initial_ok(&[Initial::Exact]),
                _ => false,
            }
        }
        _ => return None,
    })
}

impl<M: Model> Instance<M> {
    /// A new instance for the front end whose names and rules `voc` holds, in mode
    /// Instantiated with every variable at its start value. `event_mode_used` must be false:
    /// the layer has no Event Mode.
    pub fn with_vocabulary(
        voc: &'static Vocabulary,
        name: &str,
        resource_dir: Option<String>,
        event_mode_used: bool,
    ) -> Result<Self, Failure> {
        if name.trim().is_empty() {
            return Err(Failure::error("instanceName must not be empty"));
        }
        if event_mode_used {
            return Err(Failure::error(format!(
                "{} has no Event Mode (hasEventMode=\"false\"): instantiate with eventModeUsed = false",
                M::info().model_name
            )));
        }
        Ok(Self {
            name: name.to_owned(),
            resource_dir,
            voc,
            experiment: None,
            stop_time: None,
            halt: None,
            core: Core::start(),
        })
    }

    pub fn info(&self) -> &'static ModelInfo {
        M::info()
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn vocabulary(&self) -> &'static Vocabulary {
        self.voc
    }
    pub fn resource_dir(&self) -> Option<&str> {
        self.resource_dir.as_deref()
    }
    /// The mode of the state machine: the stored mode, or, while halted,
    /// [`Mode::StepFailed`] / [`Vocabulary::after_error`].
    #[inline]
    pub fn mode(&self) -> Mode {
        match self.halt {
            None => self.core.mode,
            Some(Halt::StepFailed) => Mode::StepFailed,
            Some(Halt::Error) => self.voc.after_error,
        }
    }
    pub fn time(&self) -> f64 {
        self.core.time
    }
    pub fn values(&self) -> &Values {
        &self.core.values
    }
    pub fn model(&self) -> &M {
        &self.core.model
    }

    fn mode_name(&self) -> &'static str {
        (self.voc.mode_name)(self.mode())
    }

    #[inline]
    fn expect(&self, call: &str, allowed: &[Mode]) -> Result<(), Failure> {
        if allowed.contains(&self.mode()) {
            Ok(())
        } else {
            Err(illegal(call, self.mode_name()))
        }
    }

    /// A call returned `failure`: an Error takes the instance to the version's error state
    /// (FMI 3.0 §2.3.1: "If any function called in super state FMU State Settable returns
    /// fmi3Error, the FMU enters state Terminated"; FMI 2.0 §4.2.4: state `error`). From
    /// there only getters (for debugging), the FMU-state functions, reset and free are
    /// allowed. The front ends call this after every call that failed.
    pub fn failed(&mut self, failure: &Failure) {
        if failure.severity == Severity::Error {
            self.halt = Some(Halt::Error);
        }
    }

    /// fmi2SetupExperiment (FMI 2.0, in Instantiated only): the experiment
    /// [`Self::enter_initialization_mode_as_set_up`] starts, checked now.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        self.expect(self.voc.setup_experiment, &[Mode::Instantiated])?;
        check_experiment(tolerance, start_time, stop_time)?;
        self.experiment = Some(Experiment {
            tolerance,
            start_time,
            stop_time,
        });
        OK
    }

    /// fmi2EnterInitializationMode: enter with the experiment of [`Self::setup_experiment`].
    /// Without one (an importer that skipped fmi2SetupExperiment) the model's default start
    /// time (or 0) is used and the call returns a warning saying so.
    pub fn enter_initialization_mode_as_set_up(&mut self) -> Outcome {
        match self.experiment {
            Some(e) => self.enter_initialization_mode(e.tolerance, e.start_time, e.stop_time),
            None => {
                let t0 = M::info().default_start_time.unwrap_or(0.0);
                self.enter_initialization_mode(None, t0, None)?;
                Ok(Success::Warning(
                    format!(
                        "{} was not called: starting at t = {t0}",
                        self.voc.setup_experiment
                    )
                    .into(),
                ))
            }
        }
    }

    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        self.expect(self.voc.enter_initialization_mode, &[Mode::Instantiated])?;
        check_experiment(tolerance, start_time, stop_time)?;
        self.stop_time = stop_time;
        let c = &mut self.core;
        c.time = start_time;
        c.start_time = start_time;
        c.mode = Mode::InitializationMode;
        c.dirty = true;
        c.model.enter_initialization_mode(start_time);
        OK
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.expect(
            self.voc.exit_initialization_mode,
            &[Mode::InitializationMode],
        )?;
        let c = &mut self.core;
        let s = c
            .model
            .exit_initialization_mode(&mut c.values, c.start_time)?;
        c.dirty = false;
        c.mode = Mode::StepMode;
        Ok(s)
    }

    /// Always refused: the layer has no Event Mode (eventModeUsed is refused at
    /// instantiation), so Event Mode is never entered and no call needs
    /// fmi3UpdateDiscreteStates.
    pub fn enter_event_mode(&mut self) -> Outcome {
        Err(Failure::error(self.voc.no_event_mode))
    }

    /// Refused in every reachable mode (Event Mode is not reachable).
    pub fn enter_step_mode(&mut self) -> Outcome {
        self.expect(self.voc.enter_step_mode, &[Mode::EventMode])?;
        self.core.mode = Mode::StepMode;
        OK
    }

    /// One communication step from `t` (which must match the instance's time within
    /// [`TIME_TOLERANCE`], relative) to `t + h`, not past stopTime. On success the instance's
    /// time is `t + h`; a Discard of the model takes an FMI 2.0 instance to stepFailed.
    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        self.expect(self.voc.do_step, &[Mode::StepMode])?;
        // h > 0 and finite, t finite (NaN fails every comparison), in two plain comparisons
        // each (`h < INFINITY` or `is_finite` become a longer test of the bits).
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(step_size_failure(h));
        }
        let c = &mut self.core;
        if !finite(t) {
            return Err(time_mismatch_failure(t, c.time));
        }
        // The larger of |time|, |t| and 1 (no NaN here: t is finite, the time is a sum of
        // finite communication points).
        let larger = |a: f64, b: f64| if a > b { a } else { b };
        let tol = TIME_TOLERANCE * larger(larger(c.time.abs(), t.abs()), 1.0);
        if (t - c.time).abs() > tol {
            return Err(time_mismatch_failure(t, c.time));
        }
        let end = t + h;
        if let Some(stop) = self.stop_time {
            if end > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return Err(past_stop_failure(t, h, end, stop));
            }
        }
        let s = match c.model.do_step(&mut c.values, t, h) {
            Ok(s) => s,
            Err(f) => return Err(self.step_refused(f)),
        };
        c.time = end;
        Ok(s)
    }

    /// A model's refusal of a step: a Discard takes an FMI 2.0 instance to stepFailed (out of
    /// the per-step path, as the refusals' messages below).
    #[cold]
    #[inline(never)]
    fn step_refused(&mut self, f: Failure) -> Failure {
        if f.severity == Severity::Discard && self.voc.step_failed {
            self.halt = Some(Halt::StepFailed);
        }
        f
    }

    pub fn terminate(&mut self) -> Outcome {
        self.expect(
            self.voc.terminate,
            &[Mode::StepMode, Mode::EventMode, Mode::StepFailed],
        )?;
        self.halt = None;
        self.core.mode = Mode::Terminated;
        OK
    }

    /// Back to Instantiated with every variable at its start value.
    pub fn reset(&mut self) -> Outcome {
        self.core = Core::start();
        self.experiment = None;
        self.stop_time = None;
        self.halt = None;
        OK
    }

    /// The variable `vr` of an accessor for type `ty` (Int64 and enumerations share one).
    #[inline(always)]
    fn lookup(&self, vr: u32, ty: VarType, call: &str) -> Result<&'static Variable, Failure> {
        match M::info().variable(vr) {
            Some(var) if type_matches(var.ty, ty) => Ok(var),
            found => Err(self.lookup_failure(vr, found, call)),
        }
    }

    /// Why [`Self::lookup`] failed: an unknown value reference or a variable of another type.
    #[cold]
    #[inline(never)]
    fn lookup_failure(&self, vr: u32, found: Option<&Variable>, call: &str) -> Failure {
        match found {
            None => Failure::error(format!("{call}: unknown value reference {vr}")),
            Some(var) => Failure::error(format!(
                "{call}: variable `{}` (value reference {vr}) is of type {}",
                var.name,
                (self.voc.type_name)(var.ty)
            )),
        }
    }

    /// A variable of another type than the accessor's (e.g. fmi3GetInt8): report what it is.
    pub fn wrong_type(&self, vrs: &[u32], call: &str, type_name: &str) -> Failure {
        match vrs.first() {
            None => Failure::error(format!("{call}: internal: no value reference")),
            Some(&vr) => match M::info().variable(vr) {
                None => Failure::error(format!("{call}: unknown value reference {vr}")),
                Some(v) => Failure::error(format!(
                    "{call}: variable `{}` (value reference {vr}) is of type {}, not {type_name}",
                    v.name,
                    (self.voc.type_name)(v.ty)
                )),
            },
        }
    }

    #[inline]
    fn check_counts(n_vr: usize, n_values: usize, call: &str) -> Result<(), Failure> {
        if n_vr == n_values {
            Ok(())
        } else {
            Err(counts_failure(n_vr, n_values, call))
        }
    }

    /// Before the run, refresh calculated values and initial outputs before they are read, if
    /// something they depend on changed (while running a set re-tunes the model at once).
    fn refresh_for(&mut self, var: &Variable) -> Result<Success, Failure> {
        let c = &mut self.core;
        let before_run = matches!(c.mode, Mode::Instantiated | Mode::InitializationMode);
        let needs = matches!(
            var.causality,
            Causality::CalculatedParameter | Causality::Output | Causality::Local
        );
        if !(c.dirty && before_run && needs) {
            return Ok(Success::Ok);
        }
        let s = c.model.update(&mut c.values)?;
        c.dirty = false;
        Ok(s)
    }

    #[inline]
    fn get_with<T: Copy>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        call: &str,
        read: impl Fn(&Values, &Variable, f64) -> T,
    ) -> Outcome {
        Self::check_counts(vrs.len(), out.len(), call)?;
        // (A call with no value references reads nothing and passes in every state.)
        if !self.voc.getters_in_instantiated && !vrs.is_empty() && self.mode() == Mode::Instantiated
        {
            return Err(illegal(call, self.mode_name()));
        }
        if self.core.dirty {
            return self.get_refreshed(vrs, out, ty, call, read);
        }
        // Nothing set since the last refresh: the values are read as stored (a read sets
        // nothing, so this holds for the whole call).
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let var = self.lookup(vr, ty, call)?;
            *o = read(&self.core.values, var, self.core.time);
        }
        OK
    }

    /// [`Self::get_with`] after a set: calculated values and initial outputs are refreshed
    /// before they are read (out of line).
    #[inline(never)]
    fn get_refreshed<T: Copy>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        call: &str,
        read: impl Fn(&Values, &Variable, f64) -> T,
    ) -> Outcome {
        let mut status = Success::Ok;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let var = self.lookup(vr, ty, call)?;
            status = worse(status, self.refresh_for(var)?);
            *o = read(&self.core.values, var, self.core.time);
        }
        Ok(status)
    }

    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Outcome {
        let call = self.voc.get_float64;
        self.get_with(vrs, out, VarType::Float64, call, float64_value)
    }

    pub fn get_int64(&mut self, vrs: &[u32], out: &mut [i64]) -> Outcome {
        let call = self.voc.get_int64;
        self.get_with(vrs, out, VarType::Int64, call, |v, var, _| {
            v.int64[var.slot]
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Outcome {
        let call = self.voc.get_boolean;
        self.get_with(vrs, out, VarType::Boolean, call, |v, var, _| {
            v.boolean[var.slot]
        })
    }

    /// May `var` be set now? (See [`settable_in`]; a halted instance takes no set.)
    #[inline(always)]
    fn check_settable(&self, var: &Variable, call: &str) -> Result<(), Failure> {
        // The common set first: an input of a running instance (the same answer as
        // `settable_in`, without its match).
        let running = self.halt.is_none() && self.core.mode == Mode::StepMode;
        if (running && var.causality == Causality::Input)
            || settable_in(var, self.mode()) == Some(true)
        {
            Ok(())
        } else {
            Err(self.not_settable(var, call))
        }
    }

    /// Why [`Self::check_settable`] refused `var`.
    #[cold]
    #[inline(never)]
    fn not_settable(&self, var: &Variable, call: &str) -> Failure {
        let mode = self.mode();
        let Some(ok) = settable_in(var, mode) else {
            return Failure::error(format!(
                "{call}: variable `{}` has causality {} and cannot be set",
                store_name(var),
                var.causality.as_str()
            ));
        };
        debug_assert!(!ok);
        if var.causality == Causality::Parameter
            && var.variability == Variability::Fixed
            && matches!(mode, Mode::StepMode | Mode::EventMode)
        {
            return Failure::error(format!(
                "illegal call sequence: {call}: `{}` is a fixed parameter and can only be set before {}",
                var.name, self.voc.exit_initialization_mode
            ));
        }
        Failure::error(format!(
            "illegal call sequence: {call}: `{}` cannot be set in {}",
            var.name,
            self.mode_name()
        ))
    }

    /// Store what a set wrote (`write`). A set that changes parameters while running is
    /// checked first: the model re-tunes itself for the new configuration ([`Model::retune`],
    /// the one check) and on a failure the set is refused with the model's message (naming
    /// the parameters set) and the previous values kept; on success the re-tuned model is
    /// taken into use at once ([`Model::apply_retuned`]).
    #[inline]
    fn commit(
        &mut self,
        call: &str,
        vrs: &[u32],
        param: bool,
        write: impl Fn(&mut Values),
    ) -> Outcome {
        let c = &mut self.core;
        let running = matches!(c.mode, Mode::StepMode | Mode::EventMode);
        if param && running {
            return self.commit_retuned(call, vrs, write);
        }
        write(&mut c.values);
        // Before the run, calculated values and initial outputs are recomputed when read.
        if matches!(c.mode, Mode::Instantiated | Mode::InitializationMode) {
            c.dirty = true;
        }
        OK
    }

    /// [`Self::commit`] of a set that changes parameters while running: re-tune first.
    #[inline(never)]
    fn commit_retuned(&mut self, call: &str, vrs: &[u32], write: impl Fn(&mut Values)) -> Outcome {
        let c = &mut self.core;
        let mut probe = c.values.clone();
        write(&mut probe);
        match c.model.retune(&probe) {
            Ok(retuned) => {
                c.values = probe;
                c.model.apply_retuned(retuned, &mut c.values);
                OK
            }
            Err(f) => {
                let mut names: Vec<String> = Vec::new();
                for &vr in vrs {
                    if let Some(v) = M::info().variable(vr) {
                        let quoted = format!("`{}`", v.name);
                        if v.causality == Causality::Parameter && !names.contains(&quoted) {
                            names.push(quoted);
                        }
                    }
                }
                Err(Failure {
                    severity: f.severity,
                    message: format!(
                        "{call}: refused, the previous values are kept (set: {}): {}",
                        names.join(", "),
                        f.message
                    )
                    .into(),
                })
            }
        }
    }

    /// The checks of a Float64 set of `x` into `vr` (nothing is stored): the variable, its
    /// type, whether it is settable now, a finite parameter, min and max. `Ok(true)`: `vr` is a
    /// parameter (the set may need a re-tune).
    #[inline(always)]
    fn check_float64(
        &self,
        vr: u32,
        x: f64,
        call: &str,
    ) -> Result<(&'static Variable, bool), Failure> {
        let var = self.lookup(vr, VarType::Float64, call)?;
        self.check_settable(var, call)?;
        let param = var.causality == Causality::Parameter;
        if param && !x.is_finite() {
            return Err(float_refused(call, var, x));
        }
        // NaN inputs pass: the model treats them as a faulty signal.
        if var.min.is_some_and(|min| x < min) || var.max.is_some_and(|max| x > max) {
            return Err(float_refused(call, var, x));
        }
        Ok((var, param))
    }

    /// The one-value set of a Float64 input while running ([`crate::ffi::try_set_input_float64`]):
    /// `true` if stored; `false` (nothing stored) for anything [`Self::set_float64`] would
    /// treat otherwise or refuse. Cannot panic: lookups by `get`, no formatting.
    #[inline(always)]
    pub fn try_set_input_float64(&mut self, vr: u32, x: f64) -> bool {
        if self.halt.is_some() || self.core.mode != Mode::StepMode {
            return false;
        }
        let Some(var) = M::info().variable(vr) else {
            return false;
        };
        if var.causality != Causality::Input || !type_matches(var.ty, VarType::Float64) {
            return false;
        }
        // NaN passes, as in `check_float64`: the model treats it as a faulty signal.
        if var.min.is_some_and(|min| x < min) || var.max.is_some_and(|max| x > max) {
            return false;
        }
        match self.core.values.float64.get_mut(var.slot) {
            Some(slot) => {
                *slot = x;
                true
            }
            None => false,
        }
    }

    /// The one-value get of a running instance ([`crate::ffi::try_get_float64`]): the value
    /// [`Self::get_float64`] would give, or `None` where that path has more to do (another
    /// state, halted, values to refresh, an unknown reference or another type). Cannot panic.
    #[inline(always)]
    pub fn try_get_float64(&self, vr: u32) -> Option<f64> {
        if self.halt.is_some() || self.core.mode != Mode::StepMode || self.core.dirty {
            return None;
        }
        let var = M::info().variable(vr)?;
        if !type_matches(var.ty, VarType::Float64) {
            return None;
        }
        // The slot checked against the store first: the indexing in `float64_value` cannot panic.
        (var.slot < self.core.values.float64.len())
            .then(|| float64_value(&self.core.values, var, self.core.time))
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        let call = self.voc.set_float64;
        Self::check_counts(vrs.len(), values.len(), call)?;
        if let ([vr], [x]) = (vrs, values) {
            // One value (the common call of a master): checked and stored in one pass.
            let (var, param) = self.check_float64(*vr, *x, call)?;
            let c = &mut self.core;
            if !(param && matches!(c.mode, Mode::StepMode | Mode::EventMode)) {
                c.values.float64[var.slot] = *x;
                if param {
                    M::after_set_float64(&mut c.values, var);
                }
                if matches!(c.mode, Mode::Instantiated | Mode::InitializationMode) {
                    c.dirty = true;
                }
                return OK;
            }
        }
        self.set_float64_all(vrs, values, call)
    }

    /// [`Self::set_float64`] of any number of values: all checked, then all stored (out of
    /// line, so that the one-value path stays small).
    #[inline(never)]
    fn set_float64_all(&mut self, vrs: &[u32], values: &[f64], call: &str) -> Outcome {
        let mut param = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            param |= self.check_float64(vr, x, call)?.1;
        }
        kept_on_refusal(self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.float64[var.slot] = x;
                    if var.causality == Causality::Parameter {
                        M::after_set_float64(store, var);
                    }
                }
            }
        }))
    }

    pub fn set_int64(&mut self, vrs: &[u32], values: &[i64]) -> Outcome {
        let call = self.voc.set_int64;
        Self::check_counts(vrs.len(), values.len(), call)?;
        let mut param = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            let var = self.lookup(vr, VarType::Int64, call)?;
            self.check_settable(var, call)?;
            param |= var.causality == Causality::Parameter;
            if let Some(t) = var.declared_type.and_then(|t| M::info().enumeration(t)) {
                if !t.items.iter().any(|i| i.value == x) {
                    let items: Vec<String> = t
                        .items
                        .iter()
                        .map(|i| format!("{} = {}", i.value, i.name))
                        .collect();
                    return Err(Failure::discard(format!(
                        "{call}: {x} is not an item of enumeration {} for `{}` ({})",
                        t.name,
                        var.name,
                        items.join(", ")
                    )));
                }
            }
            let xf = x as f64;
            if var.min.is_some_and(|m| xf < m) || var.max.is_some_and(|m| xf > m) {
                return Err(Failure::discard(format!(
                    "{call}: `{}` = {x} is out of its range",
                    var.name
                )));
            }
        }
        kept_on_refusal(self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.int64[var.slot] = x;
                }
            }
        }))
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Outcome {
        let call = self.voc.set_boolean;
        Self::check_counts(vrs.len(), values.len(), call)?;
        let mut param = false;
        for &vr in vrs {
            let var = self.lookup(vr, VarType::Boolean, call)?;
            self.check_settable(var, call)?;
            param |= var.causality == Causality::Parameter;
        }
        kept_on_refusal(self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.boolean[var.slot] = x;
                }
            }
        }))
    }

    /// A copy of the complete state (for fmi3GetFMUState).
    pub fn snapshot(&mut self) -> Result<Core<M>, Failure> {
        Ok(self.core.clone())
    }

    /// Overwrite `into` with the current state without reallocating where possible.
    pub fn snapshot_into(&mut self, into: &mut Core<M>) -> Result<(), Failure> {
        into.clone_from(&self.core);
        Ok(())
    }

    /// Restore a state taken by [`Self::snapshot`] or [`Self::deserialize`].
    pub fn restore(&mut self, state: &Core<M>) {
        self.core.clone_from(state);
        self.halt = None;
    }

    /// The portable encoding of `state` (see [`super::state`]).
    pub fn serialize(state: &Core<M>) -> Vec<u8> {
        let mut w = StateWriter::new();
        w.u64(state.mode.code());
        w.f64(state.time);
        w.f64(state.start_time);
        w.bool(state.dirty);
        state.values.save(&mut w);
        state.model.save_state(&mut w);
        state::encode(M::info().instantiation_token, M::STATE_VERSION, w.words())
    }

    /// Decode and check a serialized state of this model.
    pub fn deserialize(bytes: &[u8]) -> Result<Core<M>, Failure> {
        let words = state::decode(bytes, M::info().instantiation_token, M::STATE_VERSION)?;
        let mut r = StateReader::new(&words);
        let mode = Mode::from_code(r.u64()?)
            .ok_or_else(|| Failure::error("serialized FMU state: unknown mode"))?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        if !time.is_finite() || !start_time.is_finite() {
            return Err(Failure::error("serialized FMU state: time is not finite"));
        }
        let dirty = r.bool()?;
        let values = Values::load(M::info(), &mut r)?;
        let model = M::load_state(&values, &mut r)?;
        r.finish()?;
        Ok(Core {
            mode,
            time,
            start_time,
            dirty,
            values,
            model,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(causality: Causality, variability: Variability, initial: Option<Initial>) -> Variable {
        Variable {
            name: "v",
            vr: 1,
            ty: VarType::Float64,
            slot: 0,
            causality,
            variability,
            initial,
            start: Some(crate::model::Start::Float64(0.0)),
            min: None,
            max: None,
            unit: None,
            display_unit: None,
            declared_type: None,
            description: "",
            field: None,
            output_dependencies: None,
            initial_dependencies: None,
        }
    }

    /// FMI 3.0 §2.3.2/§2.3.3, FMI 2.0 §4.2.4 notes 1 and 3 (issue 16, point 9): settable by
    /// `initial`, not only by causality.
    #[test]
    fn outputs_locals_and_calculated_parameters_with_initial_exact_or_approx_are_settable_before_the_run(
    ) {
        use Causality::*;
        use Mode::*;
        let modes = [Instantiated, InitializationMode, StepMode, Terminated];
        for (v, want) in [
            // (variable, settable in [Instantiated, Initialization Mode, Step Mode, Terminated])
            (
                var(Output, Variability::Continuous, Some(Initial::Exact)),
                [true, true, false, false],
            ),
            (
                var(Output, Variability::Discrete, Some(Initial::Approx)),
                [true, false, false, false],
            ),
            (
                var(Local, Variability::Continuous, Some(Initial::Exact)),
                [true, true, false, false],
            ),
            (
                var(Local, Variability::Continuous, Some(Initial::Approx)),
                [true, false, false, false],
            ),
            (
                var(
                    CalculatedParameter,
                    Variability::Fixed,
                    Some(Initial::Approx),
                ),
                [true, false, false, false],
            ),
            (
                var(Input, Variability::Continuous, None),
                [true, true, true, false],
            ),
            (
                var(Parameter, Variability::Tunable, None),
                [true, true, true, false],
            ),
            (
                var(Parameter, Variability::Fixed, None),
                [true, true, false, false],
            ),
        ] {
            for (m, w) in modes.iter().zip(want) {
                assert_eq!(settable_in(&v, *m), Some(w), "{v:?} in {m:?}");
            }
        }
        for v in [
            var(Output, Variability::Continuous, Some(Initial::Calculated)),
            var(Output, Variability::Continuous, None),
            var(Local, Variability::Constant, Some(Initial::Exact)),
            var(
                CalculatedParameter,
                Variability::Fixed,
                Some(Initial::Calculated),
            ),
            var(Independent, Variability::Continuous, None),
        ] {
            for m in modes {
                assert_eq!(settable_in(&v, m), None, "{v:?} in {m:?}");
            }
        }
    }
}
