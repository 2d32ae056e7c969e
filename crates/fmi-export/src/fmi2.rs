//! The FMI 2.0 co-simulation C front end, generic over a [`Model`]: a thin mapping of
//! `fmi2Functions.h` onto the same instance logic ([`Instance`]) and the same C plumbing
//! ([`super::ffi`]) as the FMI 3.0 front end.
//!
//! [`export_fmi2!`](crate::export_fmi2) emits all 44 functions of `fmi2Functions.h` with their
//! exact names and signatures, each checked at compile time against the `fmi-sys` bindgen
//! types. What is specific to FMI 2.0 and lives here:
//! - `fmi2Instantiate`: `fmuType` must be fmi2CoSimulation, `fmuGUID` the [`xml2::guid`],
//!   `fmuResourceLocation` a file URI (or NULL / empty: no resources), the callbacks are
//!   copied (the logger may be NULL; `allocateMemory`/`freeMemory` are not used:
//!   `canNotUseMemoryManagementFunctions="true"`);
//! - `fmi2SetupExperiment` before `fmi2EnterInitializationMode` (kept by the instance logic);
//! - the logger gets `componentEnvironment` back, the instance name, a non-NULL category and
//!   the message with `%` and `#` escaped (FMI 2.0 treats it as a printf format and `#` as
//!   the variable-reference escape);
//! - Integer and Boolean are C `int`: enumeration values travel as 32-bit fmi2Integer (a
//!   value outside that range is an error, never truncated), booleans as 0/1; Int64
//!   variables are FMI 2.0 Integers of their low 32 bits (see [`xml2::int64_as_fmi2`]);
//! - the Integer override `<name>Integer` of each Enumeration parameter (see
//!   [`xml2::integer_overrides`]; [`Override`]): a parameter of its own, held here, whose
//!   value in effect reaches the model as the Enumeration's;
//! - the asynchronous-step status functions: `fmi2GetRealStatus(fmi2LastSuccessfulTime)` and
//!   `fmi2GetBooleanStatus(fmi2Terminated)` answer, the rest return fmi2Discard (fmi2DoStep
//!   never returns fmi2Pending).
//!
//! Model Exchange, directional derivatives, input interpolation and output derivatives are
//! not provided: those functions return fmi2Error with a message.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

#[path = "fmi2_sys.rs"]
pub mod sys;
use sys::*;

use super::ffi::{self, c_message, panic_text, put, slice, slice_mut, string, Handle, Sink};
use super::instance::{Instance, Mode, Vocabulary};
use super::log::{self, LogSettings};
use super::model::{Model, VarType};
use super::status::{Failure, Outcome, Success};
use super::uri;
use super::xml2;
use super::xml2::Override;

/// The FMI 2.0 names of the calls, types and modes the instance logic names in its
/// messages, and its rules where FMI 3.0 differs (§4.2.4 state table): no getter in
/// instantiated, an Error leads to the `error` state, a doStep Discard to `stepFailed`.
pub static VOCABULARY: Vocabulary = Vocabulary {
    setup_experiment: "fmi2SetupExperiment",
    enter_initialization_mode: "fmi2EnterInitializationMode",
    exit_initialization_mode: "fmi2ExitInitializationMode",
    enter_event_mode: "fmi2EnterEventMode",
    enter_step_mode: "fmi2EnterStepMode",
    do_step: "fmi2DoStep",
    terminate: "fmi2Terminate",
    get_float64: "fmi2GetReal",
    get_int64: "fmi2GetInteger",
    get_boolean: "fmi2GetBoolean",
    set_float64: "fmi2SetReal",
    set_int64: "fmi2SetInteger",
    set_boolean: "fmi2SetBoolean",
    no_event_mode: "illegal call sequence: fmi2EnterEventMode is for Model Exchange",
    type_name: xml2::type_name,
    mode_name,
    getters_in_instantiated: false,
    after_error: Mode::Error,
    step_failed: true,
};

/// The FMI 2.0 name of a mode (its co-simulation state names).
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Instantiated => "instantiated",
        Mode::InitializationMode => "initializationMode",
        Mode::StepMode => "stepComplete",
        Mode::EventMode => "Event Mode",
        Mode::Terminated => "terminated",
        Mode::StepFailed => "stepFailed",
        Mode::Error => "error",
    }
}

/// The importer's fmi2CallbackLogger with what it needs passed back, and its stepFinished.
pub struct Logger2 {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    step_finished: fmi2StepFinished,
}

/// `message` with the characters FMI 2.0 loggers interpret escaped: `%` (a printf format)
/// and `#` (the `#r123#` variable-reference syntax).
pub fn escape_message(message: &str) -> String {
    message.replace('%', "%%").replace('#', "##")
}

impl Sink for Logger2 {
    type Status = fmi2Status;
    const OK: fmi2Status = fmi2Status_fmi2OK;
    const WARNING: fmi2Status = fmi2Status_fmi2Warning;
    const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
    const ERROR: fmi2Status = fmi2Status_fmi2Error;
    const FATAL: fmi2Status = fmi2Status_fmi2Fatal;
    const TAG: u64 = 0x4B45_534F_464D_4932; // "KESOFMI2"
    const FREE_INSTANCE: &'static str = "fmi2FreeInstance";

    fn send(&self, status: fmi2Status, category: &'static CStr, message: &str) {
        if let Some(cb) = self.callback {
            let msg = c_message(&escape_message(message));
            // SAFETY: `cb` is the importer's fmi2CallbackLogger; every string is valid,
            // NUL-terminated and outlives the call; the message has no unescaped `%`, so a
            // printf-style logger reads no variadic argument; `environment` is passed back
            // unchanged.
            unsafe {
                cb(
                    self.environment,
                    self.instance_name.as_ptr(),
                    status,
                    category.as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
    }
}

impl Logger2 {
    /// Tell the importer's stepFinished (if it gave one) that a step completed.
    fn step_finished(&self, status: fmi2Status) {
        if let Some(done) = self.step_finished {
            // SAFETY: `done` is the importer's stepFinished; `environment` is passed back
            // unchanged, as the logger gets it.
            unsafe { done(self.environment, status) };
        }
    }
}

type H<M> = Handle<M, Logger2>;

/// # Safety
/// FMI 2.0 contract of the calling function for `c`.
#[inline]
unsafe fn with<M: Model>(
    c: fmi2Component,
    call: &'static str,
    body: impl FnOnce(&mut H<M>) -> Outcome,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { ffi::with_instance::<M, Logger2>(c, call, body) }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0 contract of fmi2SetDebugLogging.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        ffi::set_debug_logging::<M, Logger2>(
            c,
            "fmi2SetDebugLogging",
            logging_on != 0,
            n_categories,
            categories,
        )
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2Instantiate.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() || !functions.is_aligned() {
        return ptr::null_mut();
    }
    // SAFETY: non-NULL and aligned; by the FMI contract a valid fmi2CallbackFunctions. It is
    // copied: the importer may free it after this call.
    let callbacks = unsafe { *functions };
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<fmi2Component, Failure> {
        // SAFETY: FMI contract: strings are NULL or NUL-terminated.
        let name = unsafe { string(instance_name) };
        let logger = Logger2 {
            callback: callbacks.logger,
            environment: callbacks.componentEnvironment,
            instance_name: c_message(name.as_deref().unwrap_or("")),
            step_finished: callbacks.stepFinished,
        };
        let fail = |f: Failure| {
            logger.send(
                fmi2Status_fmi2Error,
                log::CATEGORIES[log::ERROR].c_name,
                &format!("fmi2Instantiate: {}", f.message),
            );
            f
        };
        // §2.1.5: "It is not allowed to provide a null pointer and this string must be
        // non-empty (in other words, must have at least one character that is no white
        // space)"; the reason goes to functions->logger.
        let name = match name {
            Some(n) if !n.trim().is_empty() => n,
            Some(_) => return Err(fail(Failure::error("instanceName is empty"))),
            None => return Err(fail(Failure::error("instanceName is NULL"))),
        };
        let model = M::info().model_name;
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return Err(fail(Failure::error(format!(
                "{model} supports Co-Simulation only (fmuType = {fmu_type}, expected fmi2CoSimulation = {})",
                fmi2Type_fmi2CoSimulation
            ))));
        }
        // SAFETY: as above.
        let guid =
            unsafe { string(fmu_guid) }.ok_or_else(|| fail(Failure::error("fmuGUID is NULL")))?;
        let expected = xml2::guid(M::info());
        if guid != expected {
            return Err(fail(Failure::error(format!(
                "fmuGUID `{guid}` does not match this FMU's `{expected}` \
                 (modelDescription.xml and binary of different builds?)"
            ))));
        }
        // SAFETY: as above (the location may be NULL).
        // FMI 2.0 §2.1.5 allows any URI scheme (http, ftp, ...); importers also pass plain
        // paths and `file://C:/...`. These FMUs read no resources: a location that is no
        // local file URI gets a warning, never a NULL instance.
        let resources = match unsafe { string(fmu_resource_location) } {
            None => None,
            Some(s) if s.is_empty() => None,
            Some(s) => match uri::file_uri_to_path(&s) {
                Ok(path) => Some(path),
                Err(e) => {
                    logger.send(
                        fmi2Status_fmi2Warning,
                        log::CATEGORIES[log::WARNING].c_name,
                        &format!(
                            "fmi2Instantiate: {e}; {model} reads no resources: instantiated without a resource directory"
                        ),
                    );
                    None
                }
            },
        };
        let inner =
            Instance::<M>::with_vocabulary(&VOCABULARY, &name, resources, false).map_err(&fail)?;
        let handle = Handle::into_raw(logger, LogSettings::fmi2(logging_on != 0), inner);
        // SAFETY: just created by `Handle::into_raw` for this `M`, not yet shared.
        let h = unsafe { &mut *handle.cast::<H<M>>() };
        h.overrides = Override::start_all(M::info());
        h.event(|| format!("fmi2Instantiate: instance `{name}` created"));
        Ok(handle)
    }));
    match result {
        Ok(Ok(p)) => p,
        Ok(Err(_)) => ptr::null_mut(),
        Err(payload) => {
            let logger = Logger2 {
                callback: callbacks.logger,
                environment: callbacks.componentEnvironment,
                instance_name: c"?".to_owned(),
                step_finished: None,
            };
            let _ = catch_unwind(AssertUnwindSafe(|| {
                logger.send(
                    fmi2Status_fmi2Fatal,
                    log::CATEGORIES[log::FATAL].c_name,
                    &format!(
                        "fmi2Instantiate: internal error (panic: {})",
                        panic_text(&*payload)
                    ),
                )
            }));
            ptr::null_mut()
        }
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2FreeInstance (NULL does nothing).
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: forwarded contract.
    unsafe { ffi::free_instance::<M, Logger2>(c) }
}

/// # Safety
/// FMI 2.0 contract of fmi2SetupExperiment.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |h| {
            h.event(|| format!("fmi2SetupExperiment(startTime = {start_time})"));
            h.inner.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start_time,
                (stop_time_defined != 0).then_some(stop_time),
            )
        })
    }
}

macro_rules! simple_call {
    ($fn:ident, $call:literal, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract of the function of that name.
        pub unsafe fn $fn<M: Model>(c: fmi2Component) -> fmi2Status {
            // SAFETY: forwarded contract.
            unsafe {
                with::<M>(c, $call, |h| {
                    h.event(|| $call.to_string());
                    h.inner.$method()
                })
            }
        }
    };
}

simple_call!(
    enter_initialization_mode,
    "fmi2EnterInitializationMode",
    enter_initialization_mode_as_set_up
);
simple_call!(
    exit_initialization_mode,
    "fmi2ExitInitializationMode",
    exit_initialization_mode
);
simple_call!(terminate, "fmi2Terminate", terminate);

/// # Safety
/// FMI 2.0 contract of fmi2Reset.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2Reset", |h| {
            h.event(|| "fmi2Reset".to_string());
            let outcome = h.inner.reset();
            h.overrides = Override::start_all(M::info());
            outcome
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2DoStep.
#[inline]
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2DoStep", |h| {
            h.event(|| {
                format!(
                    "fmi2DoStep(currentCommunicationPoint = {current_communication_point}, \
                     communicationStepSize = {communication_step_size})"
                )
            });
            let outcome = h
                .inner
                .do_step(current_communication_point, communication_step_size);
            // §2.1.5: "If a pointer to a function is provided, it must be called by the FMU
            // after a completed communication step" (the step is computed synchronously,
            // before fmi2DoStep returns; a refused step is not completed).
            if outcome.is_ok() {
                h.sink.step_finished(ffi::status_of::<Logger2>(&outcome));
            }
            outcome
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Getters and setters
// ---------------------------------------------------------------------------------------------

/// Values converted per call go through a stack buffer of this many (more: a heap buffer).
const CHUNK: usize = 32;

/// Run `body` on `src` converted element-wise by `f`, without allocating for short arrays.
fn converted<T: Copy, U: Copy + Default>(
    src: &[T],
    f: impl Fn(T) -> U,
    body: impl FnOnce(&[U]) -> Outcome,
) -> Outcome {
    if src.len() <= CHUNK {
        let mut buf = [U::default(); CHUNK];
        for (b, &s) in buf.iter_mut().zip(src) {
            *b = f(s);
        }
        body(&buf[..src.len()])
    } else {
        let buf: Vec<U> = src.iter().map(|&s| f(s)).collect();
        body(&buf)
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetReal.
#[inline]
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetReal", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            h.inner.get_float64(vrs, out)
        })
    }
}

/// fmi2GetString / fmi2SetString: the FMUs have no String variable (an Int64 is an Integer,
/// see [`xml2::int64_as_fmi2`]); any value reference is refused as of the wrong type.
fn no_strings<M: Model>(h: &H<M>, vrs: &[u32], call: &str) -> Result<(), Failure> {
    match vrs.first() {
        Some(&vr) => Err(h.inner.wrong_type(&[vr], call, "String")),
        None => Ok(()),
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetInteger.
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetInteger", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            let mut status = Success::Ok;
            for (vrs, out) in vrs.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
                let mut buf = [0i64; CHUNK];
                // An override is read where its Enumeration is (the same mode rules).
                let mut mapped = [0u32; CHUNK];
                for (m, &r) in mapped.iter_mut().zip(vrs) {
                    *m = h
                        .overrides
                        .iter()
                        .find(|o| o.vr == r)
                        .map_or(r, |o| o.of.vr);
                }
                status = super::status::worse(
                    status,
                    h.inner
                        .get_int64(&mapped[..vrs.len()], &mut buf[..vrs.len()])?,
                );
                for ((o, x), &r) in out.iter_mut().zip(buf.iter_mut()).zip(vrs) {
                    // Each parameter's own value, not the one in effect.
                    if let Some(p) = h.overrides.iter().find(|p| p.vr == r || p.of.vr == r) {
                        *x = if p.vr == r { p.value } else { p.enumeration };
                    }
                    let x = *x;
                    if M::info()
                        .variable(r)
                        .is_some_and(|v| v.ty == VarType::Int64)
                    {
                        *o = xml2::int64_as_fmi2(x);
                        continue;
                    }
                    *o = fmi2Integer::try_from(x).map_err(|_| {
                        Failure::error(format!(
                            "value reference {r} holds {x}, which does not fit a 32-bit fmi2Integer"
                        ))
                    })?;
                }
            }
            Ok(status)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetBoolean.
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetBoolean", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            let mut status = Success::Ok;
            for (vrs, out) in vrs.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
                let mut buf = [false; CHUNK];
                status =
                    super::status::worse(status, h.inner.get_boolean(vrs, &mut buf[..vrs.len()])?);
                for (o, &b) in out.iter_mut().zip(&buf) {
                    *o = fmi2Boolean::from(b);
                }
            }
            Ok(status)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2SetReal.
#[inline]
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetReal", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            h.inner.set_float64(vrs, vals)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2SetInteger.
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetInteger", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            let mut wide = [0i64; CHUNK];
            let mut status = Success::Ok;
            for (vrs, vals) in vrs.chunks(CHUNK).zip(vals.chunks(CHUNK)) {
                for ((w, &n), &r) in wide.iter_mut().zip(vals).zip(vrs) {
                    *w = match M::info().variable(r).filter(|v| v.ty == VarType::Int64) {
                        Some(v) => xml2::int64_from_fmi2(v.start, n),
                        None => i64::from(n),
                    };
                }
                let touched = vrs
                    .iter()
                    .any(|&r| h.overrides.iter().any(|o| o.vr == r || o.of.vr == r));
                if !touched {
                    status =
                        super::status::worse(status, h.inner.set_int64(vrs, &wide[..vrs.len()])?);
                    continue;
                }
                let (mapped, next) = with_overrides(&h.overrides, vrs, vals, &mut wide)?;
                status = super::status::worse(
                    status,
                    h.inner
                        .set_int64(&mapped[..vrs.len()], &wide[..vrs.len()])?,
                );
                // Stored only once the model took the value in effect.
                h.overrides = next;
            }
            Ok(status)
        })
    }
}

/// A set of `vals` at `vrs` that names an Enumeration with an override or an override:
/// both parameters' values after it, and the value references and values (in `wide`) that
/// give the model the value in effect at the Enumeration's value reference. An override
/// outside 0 and the item values is an Error; an Enumeration value that is no item is passed
/// on as it is, for the model's own refusal.
fn with_overrides(
    overrides: &[Override],
    vrs: &[u32],
    vals: &[fmi2Integer],
    wide: &mut [i64; CHUNK],
) -> Result<([u32; CHUNK], Vec<Override>), Failure> {
    let mut next = overrides.to_vec();
    let mut mapped = [0u32; CHUNK];
    for ((m, &n), &r) in mapped.iter_mut().zip(vals).zip(vrs) {
        *m = r;
        if let Some(o) = next.iter_mut().find(|o| o.vr == r) {
            if n != 0 && !o.is_item(i64::from(n)) {
                return Err(o.refusal(i64::from(n)));
            }
            o.value = i64::from(n);
            *m = o.of.vr;
        } else if let Some(o) = next.iter_mut().find(|o| o.of.vr == r) {
            if o.is_item(i64::from(n)) {
                o.enumeration = i64::from(n);
            }
        }
    }
    for ((w, &m), (&n, &r)) in wide.iter_mut().zip(&mapped).zip(vals.iter().zip(vrs)) {
        if let Some(o) = next.iter().find(|o| o.of.vr == m) {
            if m != r || o.is_item(i64::from(n)) {
                *w = o.effective();
            }
        }
    }
    Ok((mapped, next))
}

/// # Safety
/// FMI 2.0 contract of fmi2SetBoolean.
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetBoolean", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            converted(vals, |b| b != 0, |v| h.inner.set_boolean(vrs, v))
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetString: no variable is a String, so only an empty list
/// succeeds (the conversion below only ever sees an empty list).
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetString", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            no_strings(h, vrs, "fmi2GetString")?;
            let mut ints = vec![0i64; vrs.len()];
            let status = h.inner.get_int64(vrs, &mut ints)?;
            h.strings = ints.iter().map(|x| c_message(&x.to_string())).collect();
            for (o, s) in out.iter_mut().zip(&h.strings) {
                *o = s.as_ptr();
            }
            Ok(status)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2SetString: no variable is a String, so only an empty list
/// succeeds.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetString", |h| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            no_strings(h, vrs, "fmi2SetString")?;
            let mut ints = Vec::with_capacity(vals.len());
            for (&p, &r) in vals.iter().zip(vrs) {
                let text = string(p).ok_or_else(|| Failure::error("a value is NULL"))?;
                let x = text.trim().parse::<i64>().map_err(|_| {
                    Failure::error(format!(
                        "value reference {r}: `{text}` is no decimal 64-bit integer"
                    ))
                })?;
                ints.push(x);
            }
            h.inner.set_int64(vrs, &ints)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state: the shared boxes and the portable format of the FMI 3.0 front end
// ---------------------------------------------------------------------------------------------

/// # Safety
/// FMI 2.0 contract of fmi2GetFMUstate.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, "fmi2GetFMUstate", |h| ffi::get_state(h, state)) }
}

/// # Safety
/// FMI 2.0 contract of fmi2SetFMUstate.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SetFMUstate", |h| {
            let outcome = ffi::set_state(h, state);
            // A state holds the value in effect only: where it differs from the overrides',
            // the Enumeration takes it and the override follows it again.
            let values = h.inner.values();
            for o in &mut h.overrides {
                let now = values.int64[o.of.slot];
                if o.effective() != now {
                    o.enumeration = now;
                    o.value = 0;
                }
            }
            outcome
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2FreeFMUstate.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, "fmi2FreeFMUstate", |h| ffi::free_state(h, state)) }
}

/// # Safety
/// FMI 2.0 contract of fmi2SerializedFMUstateSize.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2SerializedFMUstateSize", |h| {
            ffi::state_size(h, state, size)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2SerializeFMUstate.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: forwarded contract (fmi2Byte is a C char: the same bytes as u8).
    unsafe {
        with::<M>(c, "fmi2SerializeFMUstate", |h| {
            ffi::serialize_state(
                h,
                state,
                serialized_state.cast(),
                size,
                "fmi2SerializedFMUstateSize",
            )
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2DeSerializeFMUstate.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract (fmi2Byte is a C char: the same bytes as u8).
    unsafe {
        with::<M>(c, "fmi2DeSerializeFMUstate", |h| {
            ffi::deserialize_state(h, serialized_state.cast(), size, state)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Asynchronous-step status
// ---------------------------------------------------------------------------------------------

const NO_PENDING: &str = "fmi2DoStep never returns fmi2Pending (canRunAsynchronuously=\"false\")";

/// The status functions are allowed in stepComplete, stepFailed and terminated (FMI 2.0
/// §4.2.4 state table; stepInProgress and stepCanceled are never reached).
fn status_allowed<M: Model>(h: &H<M>, call: &str) -> Result<(), Failure> {
    match h.inner.mode() {
        Mode::StepMode | Mode::StepFailed | Mode::Terminated => Ok(()),
        m => Err(Failure::error(format!(
            "illegal call sequence: {call} is not allowed in {}",
            mode_name(m)
        ))),
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetRealStatus.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetRealStatus", |h| {
            status_allowed(h, "fmi2GetRealStatus")?;
            if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
                return Err(Failure::discard(format!(
                    "status kind {kind} has no Real value (only fmi2LastSuccessfulTime)"
                )));
            }
            put(value, h.inner.time(), "value")?;
            Ok(Success::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract of fmi2GetBooleanStatus.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, "fmi2GetBooleanStatus", |h| {
            status_allowed(h, "fmi2GetBooleanStatus")?;
            if kind != fmi2StatusKind_fmi2Terminated {
                return Err(Failure::discard(format!(
                    "status kind {kind} has no Boolean value (only fmi2Terminated)"
                )));
            }
            // The FMU never asks to end the simulation.
            put(value, 0, "value")?;
            Ok(Success::Ok)
        })
    }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: nothing is ever pending.
///
/// # Safety
/// `c` as in every FMI 2.0 function.
pub unsafe fn no_status<M: Model>(c: fmi2Component, call: &'static str) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, call, |h| {
            status_allowed(h, call)?;
            Err(Failure::discard(NO_PENDING))
        })
    }
}

/// # Safety
/// `c` as in every FMI 2.0 function.
pub unsafe fn unsupported<M: Model>(
    c: fmi2Component,
    call: &'static str,
    why: &'static str,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { ffi::unsupported::<M, Logger2>(c, call, why) }
}

/// Why Model Exchange functions fail.
pub const NO_ME: &str = "it is a Co-Simulation FMU (no Model Exchange)";

/// Emit the complete FMI 2.0 C API for a model type: every function of `fmi2Functions.h`,
/// `#[no_mangle]`, with its exact signature (each checked at compile time against the
/// `fmi-sys` bindgen function type), forwarding to the generic functions of
/// [`crate::fmi2`]. Use it once in a cdylib crate: `fmi_export::export_fmi2!(MyModel);`.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// The FMI 2.0 C API of this FMU (generated by `export_fmi2!`).
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi2_exports {
            use $crate::fmi2 as f;
            use $crate::fmi2::sys::*;
            type M = $model;

            $crate::__fmi2_fn!(fmi2GetTypesPlatform, fmi2GetTypesPlatformTYPE, () -> *const ::std::ffi::c_char = f::get_types_platform());
            $crate::__fmi2_fn!(fmi2GetVersion, fmi2GetVersionTYPE, () -> *const ::std::ffi::c_char = f::get_version());
            $crate::__fmi2_fn!(fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE, (c: fmi2Component, loggingOn: fmi2Boolean, nCategories: usize, categories: *const fmi2String) -> fmi2Status
                = f::set_debug_logging::<M>(c, loggingOn, nCategories, categories));
            $crate::__fmi2_fn!(fmi2Instantiate, fmi2InstantiateTYPE, (instanceName: fmi2String, fmuType: fmi2Type, fmuGUID: fmi2String, fmuResourceLocation: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, loggingOn: fmi2Boolean) -> fmi2Component
                = f::instantiate::<M>(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn));
            $crate::__fmi2_fn!(fmi2FreeInstance, fmi2FreeInstanceTYPE, (c: fmi2Component) -> () = f::free_instance::<M>(c));
            $crate::__fmi2_fn!(fmi2SetupExperiment, fmi2SetupExperimentTYPE, (c: fmi2Component, toleranceDefined: fmi2Boolean, tolerance: fmi2Real, startTime: fmi2Real, stopTimeDefined: fmi2Boolean, stopTime: fmi2Real) -> fmi2Status
                = f::setup_experiment::<M>(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
            $crate::__fmi2_fn!(fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE, (c: fmi2Component) -> fmi2Status = f::enter_initialization_mode::<M>(c));
            $crate::__fmi2_fn!(fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE, (c: fmi2Component) -> fmi2Status = f::exit_initialization_mode::<M>(c));
            $crate::__fmi2_fn!(fmi2Terminate, fmi2TerminateTYPE, (c: fmi2Component) -> fmi2Status = f::terminate::<M>(c));
            $crate::__fmi2_fn!(fmi2Reset, fmi2ResetTYPE, (c: fmi2Component) -> fmi2Status = f::reset::<M>(c));

            $crate::__fmi2_fn!(fmi2GetReal, fmi2GetRealTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status = f::get_real::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2GetInteger, fmi2GetIntegerTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status = f::get_integer::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2GetBoolean, fmi2GetBooleanTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status = f::get_boolean::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2GetString, fmi2GetStringTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status = f::get_string::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2SetReal, fmi2SetRealTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status = f::set_real::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2SetInteger, fmi2SetIntegerTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status = f::set_integer::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2SetBoolean, fmi2SetBooleanTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status = f::set_boolean::<M>(c, vr, nvr, value));
            $crate::__fmi2_fn!(fmi2SetString, fmi2SetStringTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status = f::set_string::<M>(c, vr, nvr, value));

            $crate::__fmi2_fn!(fmi2GetFMUstate, fmi2GetFMUstateTYPE, (c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status = f::get_fmu_state::<M>(c, FMUstate));
            $crate::__fmi2_fn!(fmi2SetFMUstate, fmi2SetFMUstateTYPE, (c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status = f::set_fmu_state::<M>(c, FMUstate));
            $crate::__fmi2_fn!(fmi2FreeFMUstate, fmi2FreeFMUstateTYPE, (c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status = f::free_fmu_state::<M>(c, FMUstate));
            $crate::__fmi2_fn!(fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE, (c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status
                = f::serialized_fmu_state_size::<M>(c, FMUstate, size));
            $crate::__fmi2_fn!(fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE, (c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> fmi2Status
                = f::serialize_fmu_state::<M>(c, FMUstate, serializedState, size));
            $crate::__fmi2_fn!(fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE, (c: fmi2Component, serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate) -> fmi2Status
                = f::deserialize_fmu_state::<M>(c, serializedState, size, FMUstate));
            $crate::__fmi2_fn!(fmi2GetDirectionalDerivative, fmi2GetDirectionalDerivativeTYPE, (c: fmi2Component, vUnknown_ref: *const fmi2ValueReference, nUnknown: usize, vKnown_ref: *const fmi2ValueReference, nKnown: usize, dvKnown: *const fmi2Real, dvUnknown: *mut fmi2Real) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative=\"false\""));

            $crate::__fmi2_fn!(fmi2EnterEventMode, fmi2EnterEventModeTYPE, (c: fmi2Component) -> fmi2Status = f::unsupported::<M>(c, "fmi2EnterEventMode", f::NO_ME));
            $crate::__fmi2_fn!(fmi2NewDiscreteStates, fmi2NewDiscreteStatesTYPE, (c: fmi2Component, fmi2eventInfo: *mut fmi2EventInfo) -> fmi2Status = f::unsupported::<M>(c, "fmi2NewDiscreteStates", f::NO_ME));
            $crate::__fmi2_fn!(fmi2EnterContinuousTimeMode, fmi2EnterContinuousTimeModeTYPE, (c: fmi2Component) -> fmi2Status = f::unsupported::<M>(c, "fmi2EnterContinuousTimeMode", f::NO_ME));
            $crate::__fmi2_fn!(fmi2CompletedIntegratorStep, fmi2CompletedIntegratorStepTYPE, (c: fmi2Component, noSetFMUStatePriorToCurrentPoint: fmi2Boolean, enterEventMode: *mut fmi2Boolean, terminateSimulation: *mut fmi2Boolean) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2CompletedIntegratorStep", f::NO_ME));
            $crate::__fmi2_fn!(fmi2SetTime, fmi2SetTimeTYPE, (c: fmi2Component, time: fmi2Real) -> fmi2Status = f::unsupported::<M>(c, "fmi2SetTime", f::NO_ME));
            $crate::__fmi2_fn!(fmi2SetContinuousStates, fmi2SetContinuousStatesTYPE, (c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status = f::unsupported::<M>(c, "fmi2SetContinuousStates", f::NO_ME));
            $crate::__fmi2_fn!(fmi2GetDerivatives, fmi2GetDerivativesTYPE, (c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status = f::unsupported::<M>(c, "fmi2GetDerivatives", f::NO_ME));
            $crate::__fmi2_fn!(fmi2GetEventIndicators, fmi2GetEventIndicatorsTYPE, (c: fmi2Component, eventIndicators: *mut fmi2Real, ni: usize) -> fmi2Status = f::unsupported::<M>(c, "fmi2GetEventIndicators", f::NO_ME));
            $crate::__fmi2_fn!(fmi2GetContinuousStates, fmi2GetContinuousStatesTYPE, (c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status = f::unsupported::<M>(c, "fmi2GetContinuousStates", f::NO_ME));
            $crate::__fmi2_fn!(fmi2GetNominalsOfContinuousStates, fmi2GetNominalsOfContinuousStatesTYPE, (c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2GetNominalsOfContinuousStates", f::NO_ME));

            $crate::__fmi2_fn!(fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs=\"false\""));
            $crate::__fmi2_fn!(fmi2GetRealOutputDerivatives, fmi2GetRealOutputDerivativesTYPE, (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=\"0\""));
            $crate::__fmi2_fn!(fmi2DoStep, fmi2DoStepTYPE, (c: fmi2Component, currentCommunicationPoint: fmi2Real, communicationStepSize: fmi2Real, noSetFMUStatePriorToCurrentPoint: fmi2Boolean) -> fmi2Status
                = f::do_step::<M>(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint));
            $crate::__fmi2_fn!(fmi2CancelStep, fmi2CancelStepTYPE, (c: fmi2Component) -> fmi2Status
                = f::unsupported::<M>(c, "fmi2CancelStep", "canRunAsynchronuously=\"false\": no step is ever pending"));
            $crate::__fmi2_fn!(fmi2GetStatus, fmi2GetStatusTYPE, (c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status = f::no_status::<M>(c, "fmi2GetStatus"));
            $crate::__fmi2_fn!(fmi2GetRealStatus, fmi2GetRealStatusTYPE, (c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status = f::get_real_status::<M>(c, s, value));
            $crate::__fmi2_fn!(fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE, (c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status = f::no_status::<M>(c, "fmi2GetIntegerStatus"));
            $crate::__fmi2_fn!(fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE, (c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status = f::get_boolean_status::<M>(c, s, value));
            $crate::__fmi2_fn!(fmi2GetStringStatus, fmi2GetStringStatusTYPE, (c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status = f::no_status::<M>(c, "fmi2GetStringStatus"));
        }
    };
}

/// One exported function plus its compile-time signature check against the bindgen type of
/// `fmi2Functions.h` (internal to `export_fmi2!`).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_fn {
    ($name:ident, $ty:ident, ($($arg:ident: $t:ty),*) -> $ret:ty = $body:expr) => {
        #[no_mangle]
        #[allow(unused_variables)]
        pub unsafe extern "C" fn $name($($arg: $t),*) -> $ret {
            // SAFETY: the importer calls this function under the FMI 2.0 contract of its
            // name; the generic function checks every pointer it can (NULL, tags, counts,
            // alignment) before use and catches panics.
            unsafe { $body }
        }
        const _: $ty = Some($name);
    };
}
