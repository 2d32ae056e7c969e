//! The instance logic shared by every FMU of the project and by every FMI front end: the
//! state machine, the checks on every get and set, time keeping and FMU states. No FMI
//! version's C types appear here; the front ends ([`super::fmi3`], and `super::fmi2` with the
//! `fmi2` feature) map C calls onto these methods and the
//! [`Outcome`]s back onto status codes.
//!
//! # State machine (co-simulation)
//!
//! ```text
//!  Instantiated --enterInitializationMode--> InitializationMode --exitInitializationMode--> StepMode
//!  StepMode --doStep--> StepMode          StepMode --terminate--> Terminated
//!  StepMode --enterEventMode--> EventMode --enterStepMode--> StepMode   (only with eventModeUsed)
//!  any state --reset--> Instantiated (start values)
//! ```
//!
//! A call in a state that does not allow it fails with an error whose message starts with
//! `illegal call sequence` and leaves the instance unchanged.
#![forbid(unsafe_code)]

use super::model::{Causality, Model, ModelInfo, Values, VarType, Variability, Variable};
use super::state::{self, StateReader, StateWriter};
use super::status::{worse, Failure, Outcome, Success, OK};

/// The modes of the FMI 3.0 co-simulation state machine this layer implements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    Terminated,
}

impl Mode {
    fn code(self) -> u64 {
        match self {
            Self::Instantiated => 0,
            Self::InitializationMode => 1,
            Self::StepMode => 2,
            Self::EventMode => 3,
            Self::Terminated => 4,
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

    /// Human-readable name for messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "Instantiated",
            Self::InitializationMode => "Initialization Mode",
            Self::StepMode => "Step Mode",
            Self::EventMode => "Event Mode",
            Self::Terminated => "Terminated",
        }
    }
}

/// Which FMI version's front end drives an instance. The logic is the same; only the names
/// of calls, types and modes in messages differ (an FMI 2.0 importer reads `fmi2DoStep`,
/// `Real` and `stepComplete`, never `fmi3DoStep`, `Float64` and `Step Mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    Fmi2,
    Fmi3,
}

/// The calls the instance logic names in its messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Call {
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    EnterStepMode,
    DoStep,
    Terminate,
    GetFloat64,
    GetInt64,
    GetBoolean,
    SetFloat64,
    SetInt64,
    SetBoolean,
}

impl Api {
    fn call(self, c: Call) -> &'static str {
        match (self, c) {
            (Self::Fmi2, Call::SetupExperiment) => "fmi2SetupExperiment",
            (Self::Fmi2, Call::EnterInitializationMode) => "fmi2EnterInitializationMode",
            (Self::Fmi2, Call::ExitInitializationMode) => "fmi2ExitInitializationMode",
            (Self::Fmi2, Call::EnterEventMode) => "fmi2EnterEventMode",
            (Self::Fmi2, Call::EnterStepMode) => "fmi2EnterStepMode",
            (Self::Fmi2, Call::DoStep) => "fmi2DoStep",
            (Self::Fmi2, Call::Terminate) => "fmi2Terminate",
            (Self::Fmi2, Call::GetFloat64) => "fmi2GetReal",
            (Self::Fmi2, Call::GetInt64) => "fmi2GetInteger",
            (Self::Fmi2, Call::GetBoolean) => "fmi2GetBoolean",
            (Self::Fmi2, Call::SetFloat64) => "fmi2SetReal",
            (Self::Fmi2, Call::SetInt64) => "fmi2SetInteger",
            (Self::Fmi2, Call::SetBoolean) => "fmi2SetBoolean",
            (Self::Fmi3, Call::SetupExperiment) => "fmi2SetupExperiment (FMI 2.0 only)",
            (Self::Fmi3, Call::EnterInitializationMode) => "fmi3EnterInitializationMode",
            (Self::Fmi3, Call::ExitInitializationMode) => "fmi3ExitInitializationMode",
            (Self::Fmi3, Call::EnterEventMode) => "fmi3EnterEventMode",
            (Self::Fmi3, Call::EnterStepMode) => "fmi3EnterStepMode",
            (Self::Fmi3, Call::DoStep) => "fmi3DoStep",
            (Self::Fmi3, Call::Terminate) => "fmi3Terminate",
            (Self::Fmi3, Call::GetFloat64) => "fmi3GetFloat64",
            (Self::Fmi3, Call::GetInt64) => "fmi3GetInt64",
            (Self::Fmi3, Call::GetBoolean) => "fmi3GetBoolean",
            (Self::Fmi3, Call::SetFloat64) => "fmi3SetFloat64",
            (Self::Fmi3, Call::SetInt64) => "fmi3SetInt64",
            (Self::Fmi3, Call::SetBoolean) => "fmi3SetBoolean",
        }
    }

    /// The name of a variable type in this FMI version (FMI 2.0: Real, Integer, ...).
    pub fn type_name(self, t: VarType) -> &'static str {
        match self {
            Self::Fmi2 => super::xml2::type_name(t),
            Self::Fmi3 => t.fmi3_name(),
        }
    }

    /// The name of a mode in this FMI version's state machine (FMI 2.0: its state names).
    pub fn mode_name(self, m: Mode) -> &'static str {
        match (self, m) {
            (Self::Fmi3, m) => m.name(),
            (Self::Fmi2, Mode::Instantiated) => "instantiated",
            (Self::Fmi2, Mode::InitializationMode) => "initializationMode",
            (Self::Fmi2, Mode::StepMode) => "stepComplete",
            (Self::Fmi2, Mode::EventMode) => "Event Mode",
            (Self::Fmi2, Mode::Terminated) => "terminated",
        }
    }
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
/// `currentCommunicationPoint` against the instance's time).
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
    event_mode_used: bool,
    api: Api,
    /// FMI 2.0: set by fmi2SetupExperiment, used by fmi2EnterInitializationMode.
    experiment: Option<Experiment>,
    core: Core<M>,
}

fn illegal(call: &str, mode: &str) -> Failure {
    Failure::error(format!(
        "illegal call sequence: {call} is not allowed in {mode}"
    ))
}

fn store_name(v: &Variable) -> &'static str {
    v.name
}

impl<M: Model> Instance<M> {
    /// A new instance (for the FMI 3.0 front end) in mode Instantiated with every variable at
    /// its start value.
    pub fn new(
        name: &str,
        resource_dir: Option<String>,
        event_mode_used: bool,
    ) -> Result<Self, Failure> {
        Self::with_api(Api::Fmi3, name, resource_dir, event_mode_used)
    }

    /// A new instance for the front end of `api`.
    pub fn with_api(
        api: Api,
        name: &str,
        resource_dir: Option<String>,
        event_mode_used: bool,
    ) -> Result<Self, Failure> {
        if name.trim().is_empty() {
            return Err(Failure::error("instanceName must not be empty"));
        }
        if event_mode_used && !M::info().has_event_mode {
            return Err(Failure::error(format!(
                "{} has no Event Mode (hasEventMode=\"false\"): instantiate with eventModeUsed = false",
                M::info().model_name
            )));
        }
        Ok(Self {
            name: name.to_owned(),
            resource_dir,
            event_mode_used,
            api,
            experiment: None,
            core: Core::start(),
        })
    }

    pub fn info(&self) -> &'static ModelInfo {
        M::info()
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn api(&self) -> Api {
        self.api
    }
    pub fn resource_dir(&self) -> Option<&str> {
        self.resource_dir.as_deref()
    }
    pub fn mode(&self) -> Mode {
        self.core.mode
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

    fn expect(&self, call: Call, allowed: &[Mode]) -> Result<(), Failure> {
        if allowed.contains(&self.core.mode) {
            Ok(())
        } else {
            Err(illegal(
                self.api.call(call),
                self.api.mode_name(self.core.mode),
            ))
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
        self.expect(Call::SetupExperiment, &[Mode::Instantiated])?;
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
                    format!("fmi2SetupExperiment was not called: starting at t = {t0}").into(),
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
        self.expect(Call::EnterInitializationMode, &[Mode::Instantiated])?;
        check_experiment(tolerance, start_time, stop_time)?;
        let c = &mut self.core;
        c.time = start_time;
        c.start_time = start_time;
        c.mode = Mode::InitializationMode;
        c.dirty = true;
        c.model.enter_initialization_mode(start_time);
        OK
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.expect(Call::ExitInitializationMode, &[Mode::InitializationMode])?;
        let c = &mut self.core;
        let s = c
            .model
            .exit_initialization_mode(&mut c.values, c.start_time)?;
        c.dirty = false;
        c.mode = if self.event_mode_used {
            Mode::EventMode
        } else {
            Mode::StepMode
        };
        Ok(s)
    }

    pub fn enter_event_mode(&mut self) -> Outcome {
        if !self.event_mode_used {
            return Err(Failure::error(
                "illegal call sequence: fmi3EnterEventMode needs an instance created with eventModeUsed = true",
            ));
        }
        self.expect(Call::EnterEventMode, &[Mode::StepMode])?;
        self.core.mode = Mode::EventMode;
        OK
    }

    pub fn enter_step_mode(&mut self) -> Outcome {
        self.expect(Call::EnterStepMode, &[Mode::EventMode])?;
        self.core.mode = Mode::StepMode;
        OK
    }

    /// One communication step from `t` (which must match the instance's time within
    /// [`TIME_TOLERANCE`], relative) to `t + h`. On success the instance's time is `t + h`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        self.expect(Call::DoStep, &[Mode::StepMode])?;
        if !(h > 0.0 && h.is_finite()) {
            return Err(Failure::error(format!(
                "communicationStepSize must be > 0 and finite (got {h})"
            )));
        }
        let c = &mut self.core;
        let tol = TIME_TOLERANCE * c.time.abs().max(t.abs()).max(1.0);
        if !t.is_finite() || (t - c.time).abs() > tol {
            return Err(Failure::error(format!(
                "currentCommunicationPoint {t} does not match the FMU's time {} \
                 (restore an FMU state to go back in time)",
                c.time
            )));
        }
        let end = t + h;
        let s = c.model.do_step(&mut c.values, t, h)?;
        c.time = end;
        Ok(s)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.expect(Call::Terminate, &[Mode::StepMode, Mode::EventMode])?;
        self.core.mode = Mode::Terminated;
        OK
    }

    /// Back to Instantiated with every variable at its start value.
    pub fn reset(&mut self) -> Outcome {
        self.core = Core::start();
        self.experiment = None;
        OK
    }

    fn lookup(&self, vr: u32, ty: VarType, call: &str) -> Result<&'static Variable, Failure> {
        let var = M::info()
            .variable(vr)
            .ok_or_else(|| Failure::error(format!("{call}: unknown value reference {vr}")))?;
        let type_ok = match ty {
            VarType::Int64 | VarType::Enumeration => {
                matches!(var.ty, VarType::Int64 | VarType::Enumeration)
            }
            t => var.ty == t,
        };
        if !type_ok {
            return Err(Failure::error(format!(
                "{call}: variable `{}` (value reference {vr}) is of type {}",
                var.name,
                self.api.type_name(var.ty)
            )));
        }
        Ok(var)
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
                    self.api.type_name(v.ty)
                )),
            },
        }
    }

    fn check_counts(n_vr: usize, n_values: usize, call: &str) -> Result<(), Failure> {
        if n_vr == n_values {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{call}: nValues ({n_values}) must equal nValueReferences ({n_vr}): all variables are scalars"
            )))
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

    fn get_with<T: Copy>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        call: &str,
        read: impl Fn(&Values, &Variable, f64) -> T,
    ) -> Outcome {
        Self::check_counts(vrs.len(), out.len(), call)?;
        let mut status = Success::Ok;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let var = self.lookup(vr, ty, call)?;
            status = worse(status, self.refresh_for(var)?);
            *o = read(&self.core.values, var, self.core.time);
        }
        Ok(status)
    }

    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Outcome {
        let call = self.api.call(Call::GetFloat64);
        self.get_with(vrs, out, VarType::Float64, call, |v, var, t| {
            if var.causality == Causality::Independent {
                t
            } else {
                v.float64[var.slot]
            }
        })
    }

    pub fn get_int64(&mut self, vrs: &[u32], out: &mut [i64]) -> Outcome {
        let call = self.api.call(Call::GetInt64);
        self.get_with(vrs, out, VarType::Int64, call, |v, var, _| {
            v.int64[var.slot]
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Outcome {
        let call = self.api.call(Call::GetBoolean);
        self.get_with(vrs, out, VarType::Boolean, call, |v, var, _| {
            v.boolean[var.slot]
        })
    }

    /// May `var` be set now?
    fn check_settable(&self, var: &Variable, call: &str) -> Result<(), Failure> {
        let mode = self.core.mode;
        let before_run = matches!(mode, Mode::Instantiated | Mode::InitializationMode);
        let running = matches!(mode, Mode::StepMode | Mode::EventMode);
        let ok = match var.causality {
            Causality::Parameter => match var.variability {
                Variability::Tunable => before_run || running,
                Variability::Fixed => {
                    if running {
                        return Err(Failure::error(format!(
                            "illegal call sequence: {call}: `{}` is a fixed parameter and can only be set before {}",
                            var.name,
                            self.api.call(Call::ExitInitializationMode)
                        )));
                    }
                    before_run
                }
                _ => false,
            },
            Causality::Input => before_run || running,
            other => {
                return Err(Failure::error(format!(
                    "{call}: variable `{}` has causality {} and cannot be set",
                    store_name(var),
                    other.as_str()
                )))
            }
        };
        if ok {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "illegal call sequence: {call}: `{}` cannot be set in {}",
                var.name,
                self.api.mode_name(mode)
            )))
        }
    }

    /// Store what a set wrote (`write`). A set that changes parameters while running is
    /// checked first: the model re-tunes itself for the new configuration ([`Model::retune`],
    /// the one check) and on a failure the set is refused with the model's message (naming
    /// the parameters set) and the previous values kept; on success the re-tuned model is
    /// taken into use at once ([`Model::apply_retuned`]).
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
            let mut probe = c.values.clone();
            write(&mut probe);
            match c.model.retune(&probe) {
                Ok(retuned) => {
                    c.values = probe;
                    c.model.apply_retuned(retuned, &mut c.values);
                    return OK;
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
                    return Err(Failure {
                        severity: f.severity,
                        message: format!(
                            "{call}: refused, the previous values are kept (set: {}): {}",
                            names.join(", "),
                            f.message
                        )
                        .into(),
                    });
                }
            }
        }
        write(&mut c.values);
        // Before the run, calculated values and initial outputs are recomputed when read.
        if matches!(c.mode, Mode::Instantiated | Mode::InitializationMode) {
            c.dirty = true;
        }
        OK
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        let call = self.api.call(Call::SetFloat64);
        Self::check_counts(vrs.len(), values.len(), call)?;
        let mut param = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            let var = self.lookup(vr, VarType::Float64, call)?;
            self.check_settable(var, call)?;
            if var.causality == Causality::Parameter {
                param = true;
                if !x.is_finite() {
                    return Err(Failure::error(format!(
                        "{call}: parameter `{}` must be finite (got {x})",
                        var.name
                    )));
                }
            }
            // NaN inputs pass: the model treats them as a faulty signal.
            if let Some(min) = var.min {
                if x < min {
                    return Err(Failure::error(format!(
                        "{call}: `{}` = {x} is below its minimum {min}",
                        var.name
                    )));
                }
            }
            if let Some(max) = var.max {
                if x > max {
                    return Err(Failure::error(format!(
                        "{call}: `{}` = {x} is above its maximum {max}",
                        var.name
                    )));
                }
            }
        }
        self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.float64[var.slot] = x;
                }
            }
        })
    }

    pub fn set_int64(&mut self, vrs: &[u32], values: &[i64]) -> Outcome {
        let call = self.api.call(Call::SetInt64);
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
                    return Err(Failure::error(format!(
                        "{call}: {x} is not an item of enumeration {} for `{}` ({})",
                        t.name,
                        var.name,
                        items.join(", ")
                    )));
                }
            }
            let xf = x as f64;
            if var.min.is_some_and(|m| xf < m) || var.max.is_some_and(|m| xf > m) {
                return Err(Failure::error(format!(
                    "{call}: `{}` = {x} is out of its range",
                    var.name
                )));
            }
        }
        self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.int64[var.slot] = x;
                }
            }
        })
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Outcome {
        let call = self.api.call(Call::SetBoolean);
        Self::check_counts(vrs.len(), values.len(), call)?;
        let mut param = false;
        for &vr in vrs {
            let var = self.lookup(vr, VarType::Boolean, call)?;
            self.check_settable(var, call)?;
            param |= var.causality == Causality::Parameter;
        }
        self.commit(call, vrs, param, |store| {
            for (&vr, &x) in vrs.iter().zip(values) {
                if let Some(var) = M::info().variable(vr) {
                    store.boolean[var.slot] = x;
                }
            }
        })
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
