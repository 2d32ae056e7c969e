//! The FMI 3.0 C front end, written once, generic over a [`Model`].
//!
//! [`export_fmi3!`](crate::export_fmi3) emits every function of `fmi3Functions.h` with its
//! exact name and signature (checked at compile time against the `fmi-sys` bindgen types) as
//! a thin forwarder to the generic functions here. Each of them:
//! - checks its pointers (NULL instance: fmi3Error; NULL arrays with a non-zero count: error;
//!   counts that do not match: error) before building slices;
//! - runs its body under `catch_unwind`: a panic becomes fmi3Fatal with a log line and makes
//!   the instance refuse every further call but fmi3FreeInstance;
//! - turns the instance logic's typed [`Outcome`] into an `fmi3Status` and logs failures and
//!   warnings through the importer's logger (if any), passing back its `instanceEnvironment`
//!   and a non-NULL category.
//!
//! The plumbing (handle, panic barrier, pointer checks, FMU-state boxes) is
//! [`super::ffi`], shared with the FMI 2.0 front end.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

pub use fmi_sys::fmi3 as sys;
use sys::*;

use super::ffi::{self, c_message, panic_text, put, slice, slice_mut, string, Handle, Sink};
use super::instance::{Instance, Mode, Vocabulary};
use super::log::{self, LogSettings};
use super::model::{Model, VarType};
use super::status::{Failure, Outcome, Success};

/// The FMI 3.0 names of the calls, types and modes the instance logic names in its
/// messages, and its rules where FMI 2.0 differs: getters are allowed in Instantiated
/// (§2.3.2), an Error leads to Terminated (§2.3.1), a doStep Discard leaves the instance in
/// Step Mode (§4.2: there is no stepFailed state).
pub static VOCABULARY: Vocabulary = Vocabulary {
    setup_experiment: "fmi2SetupExperiment (FMI 2.0 only)",
    enter_initialization_mode: "fmi3EnterInitializationMode",
    exit_initialization_mode: "fmi3ExitInitializationMode",
    enter_event_mode: "fmi3EnterEventMode",
    enter_step_mode: "fmi3EnterStepMode",
    do_step: "fmi3DoStep",
    terminate: "fmi3Terminate",
    get_float64: "fmi3GetFloat64",
    get_int64: "fmi3GetInt64",
    get_boolean: "fmi3GetBoolean",
    set_float64: "fmi3SetFloat64",
    set_int64: "fmi3SetInt64",
    set_boolean: "fmi3SetBoolean",
    no_event_mode: "illegal call sequence: fmi3EnterEventMode needs an instance created with eventModeUsed = true",
    type_name: VarType::fmi3_name,
    mode_name,
    getters_in_instantiated: true,
    after_error: Mode::Terminated,
    step_failed: false,
};

/// The FMI 3.0 name of a mode.
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Instantiated => "Instantiated",
        Mode::InitializationMode => "Initialization Mode",
        Mode::StepMode => "Step Mode",
        Mode::EventMode => "Event Mode",
        Mode::Terminated | Mode::Error => "Terminated",
        Mode::StepFailed => "Step Mode",
    }
}

impl<M: Model> Instance<M> {
    /// A new instance for the FMI 3.0 front end ([`VOCABULARY`]) in mode Instantiated with
    /// every variable at its start value.
    pub fn new(
        name: &str,
        resource_dir: Option<String>,
        event_mode_used: bool,
    ) -> Result<Self, Failure> {
        Self::with_vocabulary(&VOCABULARY, name, resource_dir, event_mode_used)
    }
}

/// The FMI 3.0 status of an outcome.
pub fn status_of(o: &Outcome) -> fmi3Status {
    ffi::status_of::<Logger>(o)
}

/// The importer's logger.
pub struct Logger {
    callback: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
}

impl Sink for Logger {
    type Status = fmi3Status;
    const OK: fmi3Status = fmi3Status_fmi3OK;
    const WARNING: fmi3Status = fmi3Status_fmi3Warning;
    const DISCARD: fmi3Status = fmi3Status_fmi3Discard;
    const ERROR: fmi3Status = fmi3Status_fmi3Error;
    const FATAL: fmi3Status = fmi3Status_fmi3Fatal;
    const TAG: u64 = 0x4B45_534F_464D_4933; // "KESOFMI3"
    const FREE_INSTANCE: &'static str = "fmi3FreeInstance";

    fn send(&self, status: fmi3Status, category: &'static CStr, message: &str) {
        raw_log(self.callback, self.environment, status, category, message);
    }
}

fn raw_log(
    callback: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: &CStr,
    message: &str,
) {
    if let Some(cb) = callback {
        let msg = c_message(&escape_message(message));
        // SAFETY: `cb` is the importer's fmi3LogMessageCallback; both strings are valid,
        // NUL-terminated and outlive the call; `environment` is passed back unchanged.
        unsafe { cb(environment, status, category.as_ptr(), msg.as_ptr()) };
    }
}

/// `message` with `#` written `##`: FMI 3.0 §2.3.1, "Variables can be referenced in a
/// message with `#<ValueReference>#`. If the character `#` shall be included in the message,
/// it has to be prefixed with `#`".
pub fn escape_message(message: &str) -> std::borrow::Cow<'_, str> {
    if message.contains('#') {
        message.replace('#', "##").into()
    } else {
        message.into()
    }
}

/// What an `fmi3Instance` points to: the shared handle with the FMI 3.0 logger.
pub type Fmi3Instance<M> = Handle<M, Logger>;

/// Run `body` on the instance behind `ptr` with every check and the panic barrier
/// ([`ffi::with_instance`]).
///
/// # Safety
/// `ptr` is NULL or a pointer returned by [`instantiate_co_simulation`] for the same `M` and
/// not yet freed, used by one thread at a time (the FMI contract).
#[inline]
unsafe fn with_instance<M: Model>(
    ptr: fmi3Instance,
    call: &'static str,
    body: impl FnOnce(&mut Fmi3Instance<M>) -> Outcome,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { ffi::with_instance::<M, Logger>(ptr, call, body) }
}

// ---------------------------------------------------------------------------------------------
// Inquire version, logging
// ---------------------------------------------------------------------------------------------

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// FMI 3.0 contract of fmi3SetDebugLogging.
pub unsafe fn set_debug_logging<M: Model>(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        ffi::set_debug_logging::<M, Logger>(
            instance,
            "fmi3SetDebugLogging",
            logging_on,
            n_categories,
            categories,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Instantiation
// ---------------------------------------------------------------------------------------------

/// The answer to an instantiation of an interface type this FMU does not provide: an error
/// through the logger (if any) and NULL.
fn refuse_instantiation<M: Model>(
    function: &str,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(|| {
        raw_log(
            log_message,
            environment,
            fmi3Status_fmi3Error,
            log::CATEGORIES[log::ERROR].c_name,
            &format!(
                "{function}: {} supports Co-Simulation only",
                M::info().model_name
            ),
        )
    });
    ptr::null_mut()
}

/// # Safety
/// FMI 3.0 contract of fmi3InstantiateModelExchange.
pub unsafe fn instantiate_model_exchange<M: Model>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    refuse_instantiation::<M>("fmi3InstantiateModelExchange", environment, log_message)
}

/// # Safety
/// FMI 3.0 contract of fmi3InstantiateScheduledExecution.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    refuse_instantiation::<M>(
        "fmi3InstantiateScheduledExecution",
        environment,
        log_message,
    )
}

/// # Safety
/// FMI 3.0 contract of fmi3InstantiateCoSimulation.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let fail = |message: &str| {
        raw_log(
            log_message,
            environment,
            fmi3Status_fmi3Error,
            log::CATEGORIES[log::ERROR].c_name,
            &format!("fmi3InstantiateCoSimulation: {message}"),
        );
        ptr::null_mut()
    };
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<fmi3Instance, Failure> {
        // SAFETY: FMI contract: strings are NULL or NUL-terminated.
        let name = unsafe { string(instance_name) }
            .ok_or_else(|| Failure::error("instanceName is NULL"))?;
        // SAFETY: as above.
        let token =
            unsafe { string(token) }.ok_or_else(|| Failure::error("instantiationToken is NULL"))?;
        let expected = M::info().instantiation_token;
        if token != expected {
            return Err(Failure::error(format!(
                "instantiationToken `{token}` does not match this FMU's `{expected}` \
                 (modelDescription.xml and binary of different builds?)"
            )));
        }
        // SAFETY: as above (resourcePath may be NULL).
        let resources = unsafe { string(resource_path) };
        // SAFETY: FMI contract: the array holds the given count.
        let required = unsafe {
            slice(
                required_intermediate_variables,
                n_required_intermediate_variables,
                "requiredIntermediateVariables",
            )
        }?;
        if !required.is_empty() {
            return Err(Failure::error(
                "this FMU provides no intermediate updates (providesIntermediateUpdate=\"false\"): \
                 requiredIntermediateVariables must be empty",
            ));
        }
        let inner = Instance::<M>::new(&name, resources, event_mode_used)?;
        let handle = Handle::into_raw(
            Logger {
                callback: log_message,
                environment,
            },
            LogSettings::fmi3(logging_on),
            inner,
        );
        // SAFETY: just created by `Handle::into_raw` for this `M`.
        let h = unsafe { &*handle.cast::<Fmi3Instance<M>>() };
        h.event(|| format!("fmi3InstantiateCoSimulation: instance `{name}` created"));
        Ok(handle)
    }));
    match result {
        Ok(Ok(p)) => p,
        Ok(Err(f)) => fail(&f.message),
        Err(payload) => fail(&format!(
            "internal error (panic: {})",
            panic_text(&*payload)
        )),
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3FreeInstance (NULL does nothing).
pub unsafe fn free_instance<M: Model>(instance: fmi3Instance) {
    // SAFETY: forwarded contract.
    unsafe { ffi::free_instance::<M, Logger>(instance) }
}

// ---------------------------------------------------------------------------------------------
// Lifecycle
// ---------------------------------------------------------------------------------------------

/// # Safety
/// FMI 3.0 contract of fmi3EnterInitializationMode.
pub unsafe fn enter_initialization_mode<M: Model>(
    instance: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3EnterInitializationMode", |i| {
            i.event(|| format!("fmi3EnterInitializationMode(startTime = {start_time})"));
            i.inner.enter_initialization_mode(
                tolerance_defined.then_some(tolerance),
                start_time,
                stop_time_defined.then_some(stop_time),
            )
        })
    }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn:ident, $call:literal, $method:ident) => {
        $(#[$doc])*
        /// # Safety
        /// FMI 3.0 contract of the function of that name.
        pub unsafe fn $fn<M: Model>(instance: fmi3Instance) -> fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(instance, $call, |i| {
                    i.event(|| $call.to_string());
                    i.inner.$method()
                })
            }
        }
    };
}

simple_call!(
    exit_initialization_mode,
    "fmi3ExitInitializationMode",
    exit_initialization_mode
);
simple_call!(enter_event_mode, "fmi3EnterEventMode", enter_event_mode);
simple_call!(enter_step_mode, "fmi3EnterStepMode", enter_step_mode);
simple_call!(terminate, "fmi3Terminate", terminate);
simple_call!(reset, "fmi3Reset", reset);

/// # Safety
/// FMI 3.0 contract of fmi3DoStep.
#[allow(clippy::too_many_arguments)]
#[inline]
pub unsafe fn do_step<M: Model>(
    instance: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3DoStep", |i| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return Err(Failure::error(
                    "eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not be NULL",
                ));
            }
            i.event(|| {
                format!(
                    "fmi3DoStep(currentCommunicationPoint = {current_communication_point}, \
                     communicationStepSize = {communication_step_size})"
                )
            });
            let outcome = i
                .inner
                .do_step(current_communication_point, communication_step_size);
            put(event_handling_needed, false, "eventHandlingNeeded")?;
            put(terminate_simulation, false, "terminateSimulation")?;
            put(early_return, false, "earlyReturn")?;
            put(last_successful_time, i.inner.time(), "lastSuccessfulTime")?;
            outcome
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Getters and setters
// ---------------------------------------------------------------------------------------------

macro_rules! getter {
    ($(#[$attr:meta])* $fn:ident, $call:literal, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract of the function of that name.
        $(#[$attr])*
        pub unsafe fn $fn<M: Model>(
            instance: fmi3Instance,
            vrs: *const fmi3ValueReference,
            n_vrs: usize,
            values: *mut $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(instance, $call, |i| {
                    let vrs = slice(vrs, n_vrs, "valueReferences")?;
                    let out = slice_mut(values, n_values, "values")?;
                    i.inner.$method(vrs, out)
                })
            }
        }
    };
}

macro_rules! setter {
    ($(#[$attr:meta])* $fn:ident, $call:literal, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract of the function of that name.
        $(#[$attr])*
        pub unsafe fn $fn<M: Model>(
            instance: fmi3Instance,
            vrs: *const fmi3ValueReference,
            n_vrs: usize,
            values: *const $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(instance, $call, |i| {
                    let vrs = slice(vrs, n_vrs, "valueReferences")?;
                    let vals = slice(values, n_values, "values")?;
                    i.inner.$method(vrs, vals)
                })
            }
        }
    };
}

getter!(
    // Out of line: the fast path in front of it keeps a small frame.
    #[inline(never)]
    get_float64_checked,
    "fmi3GetFloat64",
    fmi3Float64,
    get_float64
);

/// # Safety
/// FMI 3.0 contract of fmi3GetFloat64.
#[inline(always)]
pub unsafe fn get_float64<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract (the fast path of one value while running; the rest, and
    // every refusal with its message, goes the checked way).
    unsafe {
        if ffi::try_get_float64::<M, Logger>(instance, vrs, n_vrs, values, n_values) {
            return fmi3Status_fmi3OK;
        }
        get_float64_checked::<M>(instance, vrs, n_vrs, values, n_values)
    }
}
getter!(get_int64, "fmi3GetInt64", fmi3Int64, get_int64);
getter!(get_boolean, "fmi3GetBoolean", fmi3Boolean, get_boolean);
setter!(
    // Out of line: the fast path in front of it keeps a small frame.
    #[inline(never)]
    set_float64_checked,
    "fmi3SetFloat64",
    fmi3Float64,
    set_float64
);

/// # Safety
/// FMI 3.0 contract of fmi3SetFloat64.
#[inline(always)]
pub unsafe fn set_float64<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract (the fast path of one input while running; the rest, and
    // every refusal with its message, goes the checked way).
    unsafe {
        if ffi::try_set_input_float64::<M, Logger>(instance, vrs, n_vrs, values, n_values) {
            return fmi3Status_fmi3OK;
        }
        set_float64_checked::<M>(instance, vrs, n_vrs, values, n_values)
    }
}
setter!(set_int64, "fmi3SetInt64", fmi3Int64, set_int64);
setter!(set_boolean, "fmi3SetBoolean", fmi3Boolean, set_boolean);

/// Shared body of the accessors for types no variable of the project has.
///
/// # Safety
/// `vrs` is NULL or points to `n_vrs` value references.
unsafe fn no_such_type<M: Model>(
    instance: fmi3Instance,
    call: &'static str,
    type_name: &'static str,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    n_values: Option<usize>,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, call, |i| {
            let vrs = slice(vrs, n_vrs, "valueReferences")?;
            if let Some(n) = n_values {
                if n != vrs.len() {
                    return Err(Failure::error(format!(
                        "nValues ({n}) must equal nValueReferences ({})",
                        vrs.len()
                    )));
                }
            }
            if vrs.is_empty() {
                return Ok(Success::Ok);
            }
            Err(i.inner.wrong_type(vrs, call, type_name))
        })
    }
}

macro_rules! unsupported_type {
    ($get:ident, $set:ident, $gcall:literal, $scall:literal, $t:ty, $name:literal) => {
        /// # Safety
        /// FMI 3.0 contract of the function of that name.
        pub unsafe fn $get<M: Model>(
            instance: fmi3Instance,
            vrs: *const fmi3ValueReference,
            n_vrs: usize,
            _values: *mut $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded contract.
            unsafe { no_such_type::<M>(instance, $gcall, $name, vrs, n_vrs, Some(n_values)) }
        }
        /// # Safety
        /// FMI 3.0 contract of the function of that name.
        pub unsafe fn $set<M: Model>(
            instance: fmi3Instance,
            vrs: *const fmi3ValueReference,
            n_vrs: usize,
            _values: *const $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded contract.
            unsafe { no_such_type::<M>(instance, $scall, $name, vrs, n_vrs, Some(n_values)) }
        }
    };
}

unsupported_type!(
    get_float32,
    set_float32,
    "fmi3GetFloat32",
    "fmi3SetFloat32",
    fmi3Float32,
    "Float32"
);
unsupported_type!(
    get_int8,
    set_int8,
    "fmi3GetInt8",
    "fmi3SetInt8",
    fmi3Int8,
    "Int8"
);
unsupported_type!(
    get_uint8,
    set_uint8,
    "fmi3GetUInt8",
    "fmi3SetUInt8",
    fmi3UInt8,
    "UInt8"
);
unsupported_type!(
    get_int16,
    set_int16,
    "fmi3GetInt16",
    "fmi3SetInt16",
    fmi3Int16,
    "Int16"
);
unsupported_type!(
    get_uint16,
    set_uint16,
    "fmi3GetUInt16",
    "fmi3SetUInt16",
    fmi3UInt16,
    "UInt16"
);
unsupported_type!(
    get_int32,
    set_int32,
    "fmi3GetInt32",
    "fmi3SetInt32",
    fmi3Int32,
    "Int32"
);
unsupported_type!(
    get_uint32,
    set_uint32,
    "fmi3GetUInt32",
    "fmi3SetUInt32",
    fmi3UInt32,
    "UInt32"
);
unsupported_type!(
    get_uint64,
    set_uint64,
    "fmi3GetUInt64",
    "fmi3SetUInt64",
    fmi3UInt64,
    "UInt64"
);
unsupported_type!(
    get_string,
    set_string,
    "fmi3GetString",
    "fmi3SetString",
    fmi3String,
    "String"
);

/// # Safety
/// FMI 3.0 contract of fmi3GetBinary.
pub unsafe fn get_binary<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    _sizes: *mut usize,
    _values: *mut fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        no_such_type::<M>(
            instance,
            "fmi3GetBinary",
            "Binary",
            vrs,
            n_vrs,
            Some(n_values),
        )
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3SetBinary.
pub unsafe fn set_binary<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    _sizes: *const usize,
    _values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        no_such_type::<M>(
            instance,
            "fmi3SetBinary",
            "Binary",
            vrs,
            n_vrs,
            Some(n_values),
        )
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3GetClock.
pub unsafe fn get_clock<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    _values: *mut fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { no_such_type::<M>(instance, "fmi3GetClock", "Clock", vrs, n_vrs, None) }
}

/// # Safety
/// FMI 3.0 contract of fmi3SetClock.
pub unsafe fn set_clock<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    _values: *const fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { no_such_type::<M>(instance, "fmi3SetClock", "Clock", vrs, n_vrs, None) }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

/// # Safety
/// FMI 3.0 contract of fmi3GetFMUState.
pub unsafe fn get_fmu_state<M: Model>(
    instance: fmi3Instance,
    fmu_state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3GetFMUState", |i| {
            ffi::get_state(i, fmu_state)
        })
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3SetFMUState.
pub unsafe fn set_fmu_state<M: Model>(
    instance: fmi3Instance,
    fmu_state: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3SetFMUState", |i| {
            ffi::set_state(i, fmu_state)
        })
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3FreeFMUState.
pub unsafe fn free_fmu_state<M: Model>(
    instance: fmi3Instance,
    fmu_state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3FreeFMUState", |h| {
            ffi::free_state(h, fmu_state)
        })
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3SerializedFMUStateSize.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    instance: fmi3Instance,
    fmu_state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3SerializedFMUStateSize", |h| {
            ffi::state_size(h, fmu_state, size)
        })
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3SerializeFMUState.
pub unsafe fn serialize_fmu_state<M: Model>(
    instance: fmi3Instance,
    fmu_state: fmi3FMUState,
    serialized_state: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3SerializeFMUState", |h| {
            ffi::serialize_state(
                h,
                fmu_state,
                serialized_state,
                size,
                "fmi3SerializedFMUStateSize",
            )
        })
    }
}

/// # Safety
/// FMI 3.0 contract of fmi3DeserializeFMUState.
pub unsafe fn deserialize_fmu_state<M: Model>(
    instance: fmi3Instance,
    serialized_state: *const fmi3Byte,
    size: usize,
    fmu_state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(instance, "fmi3DeserializeFMUState", |h| {
            ffi::deserialize_state(h, serialized_state, size, fmu_state)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Everything this FMU does not provide: fmi3Error with a message.
// ---------------------------------------------------------------------------------------------

/// # Safety
/// `instance` as in every FMI 3.0 function.
pub unsafe fn unsupported<M: Model>(
    instance: fmi3Instance,
    call: &'static str,
    why: &'static str,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { ffi::unsupported::<M, Logger>(instance, call, why) }
}

/// Why Model Exchange functions fail.
pub const NO_ME: &str = "it is a Co-Simulation FMU (no Model Exchange)";
/// Why Scheduled Execution and clock functions fail.
pub const NO_CLOCKS: &str = "it has no clocks (no Scheduled Execution)";
/// Why event functions fail.
pub const NO_EVENTS: &str = "it has no Event Mode (hasEventMode=\"false\")";

/// Emit the complete FMI 3.0 C API for a model type: every function of `fmi3Functions.h`,
/// `#[no_mangle]`, with its exact signature (each checked at compile time against the
/// `fmi-sys` bindgen function type), forwarding to the generic functions of
/// [`crate::fmi3`]. Use it once in a cdylib crate: `fmi_export::export_fmi3!(MyModel);`.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The FMI 3.0 C API of this FMU (generated by `export_fmi3!`).
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_exports {
            use $crate::fmi3 as f;
            use $crate::fmi3::sys::*;
            type M = $model;

            $crate::__fmi3_fn!(fmi3GetVersion, fmi3GetVersionTYPE, () -> *const ::std::ffi::c_char = f::get_version());
            $crate::__fmi3_fn!(fmi3SetDebugLogging, fmi3SetDebugLoggingTYPE, (instance: fmi3Instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String) -> fmi3Status
                = f::set_debug_logging::<M>(instance, loggingOn, nCategories, categories));
            $crate::__fmi3_fn!(fmi3InstantiateModelExchange, fmi3InstantiateModelExchangeTYPE, (instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback) -> fmi3Instance
                = f::instantiate_model_exchange::<M>(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage));
            $crate::__fmi3_fn!(fmi3InstantiateCoSimulation, fmi3InstantiateCoSimulationTYPE, (instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean, requiredIntermediateVariables: *const fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, intermediateUpdate: fmi3IntermediateUpdateCallback) -> fmi3Instance
                = f::instantiate_co_simulation::<M>(instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate));
            $crate::__fmi3_fn!(fmi3InstantiateScheduledExecution, fmi3InstantiateScheduledExecutionTYPE, (instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, clockUpdate: fmi3ClockUpdateCallback, lockPreemption: fmi3LockPreemptionCallback, unlockPreemption: fmi3UnlockPreemptionCallback) -> fmi3Instance
                = f::instantiate_scheduled_execution::<M>(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage, clockUpdate, lockPreemption, unlockPreemption));
            $crate::__fmi3_fn!(fmi3FreeInstance, fmi3FreeInstanceTYPE, (instance: fmi3Instance) -> () = f::free_instance::<M>(instance));

            $crate::__fmi3_fn!(fmi3EnterInitializationMode, fmi3EnterInitializationModeTYPE, (instance: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64, startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) -> fmi3Status
                = f::enter_initialization_mode::<M>(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
            $crate::__fmi3_fn!(fmi3ExitInitializationMode, fmi3ExitInitializationModeTYPE, (instance: fmi3Instance) -> fmi3Status = f::exit_initialization_mode::<M>(instance));
            $crate::__fmi3_fn!(fmi3EnterEventMode, fmi3EnterEventModeTYPE, (instance: fmi3Instance) -> fmi3Status = f::enter_event_mode::<M>(instance));
            $crate::__fmi3_fn!(fmi3Terminate, fmi3TerminateTYPE, (instance: fmi3Instance) -> fmi3Status = f::terminate::<M>(instance));
            $crate::__fmi3_fn!(fmi3Reset, fmi3ResetTYPE, (instance: fmi3Instance) -> fmi3Status = f::reset::<M>(instance));

            $crate::__fmi3_accessors!(
                fmi3GetFloat32 fmi3GetFloat32TYPE fmi3SetFloat32 fmi3SetFloat32TYPE fmi3Float32 get_float32 set_float32;
                fmi3GetFloat64 fmi3GetFloat64TYPE fmi3SetFloat64 fmi3SetFloat64TYPE fmi3Float64 get_float64 set_float64;
                fmi3GetInt8 fmi3GetInt8TYPE fmi3SetInt8 fmi3SetInt8TYPE fmi3Int8 get_int8 set_int8;
                fmi3GetUInt8 fmi3GetUInt8TYPE fmi3SetUInt8 fmi3SetUInt8TYPE fmi3UInt8 get_uint8 set_uint8;
                fmi3GetInt16 fmi3GetInt16TYPE fmi3SetInt16 fmi3SetInt16TYPE fmi3Int16 get_int16 set_int16;
                fmi3GetUInt16 fmi3GetUInt16TYPE fmi3SetUInt16 fmi3SetUInt16TYPE fmi3UInt16 get_uint16 set_uint16;
                fmi3GetInt32 fmi3GetInt32TYPE fmi3SetInt32 fmi3SetInt32TYPE fmi3Int32 get_int32 set_int32;
                fmi3GetUInt32 fmi3GetUInt32TYPE fmi3SetUInt32 fmi3SetUInt32TYPE fmi3UInt32 get_uint32 set_uint32;
                fmi3GetInt64 fmi3GetInt64TYPE fmi3SetInt64 fmi3SetInt64TYPE fmi3Int64 get_int64 set_int64;
                fmi3GetUInt64 fmi3GetUInt64TYPE fmi3SetUInt64 fmi3SetUInt64TYPE fmi3UInt64 get_uint64 set_uint64;
                fmi3GetBoolean fmi3GetBooleanTYPE fmi3SetBoolean fmi3SetBooleanTYPE fmi3Boolean get_boolean set_boolean;
                fmi3GetString fmi3GetStringTYPE fmi3SetString fmi3SetStringTYPE fmi3String get_string set_string;
            );
            $crate::__fmi3_fn!(fmi3GetBinary, fmi3GetBinaryTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize) -> fmi3Status
                = f::get_binary::<M>(instance, valueReferences, nValueReferences, valueSizes, values, nValues));
            $crate::__fmi3_fn!(fmi3SetBinary, fmi3SetBinaryTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, valueSizes: *const usize, values: *const fmi3Binary, nValues: usize) -> fmi3Status
                = f::set_binary::<M>(instance, valueReferences, nValueReferences, valueSizes, values, nValues));
            $crate::__fmi3_fn!(fmi3GetClock, fmi3GetClockTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Clock) -> fmi3Status
                = f::get_clock::<M>(instance, valueReferences, nValueReferences, values));
            $crate::__fmi3_fn!(fmi3SetClock, fmi3SetClockTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Clock) -> fmi3Status
                = f::set_clock::<M>(instance, valueReferences, nValueReferences, values));

            $crate::__fmi3_fn!(fmi3GetNumberOfVariableDependencies, fmi3GetNumberOfVariableDependenciesTYPE, (instance: fmi3Instance, valueReference: fmi3ValueReference, nDependencies: *mut usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetNumberOfVariableDependencies", "dependencies are in modelDescription.xml (providesPerElementDependencies=\"false\")"));
            $crate::__fmi3_fn!(fmi3GetVariableDependencies, fmi3GetVariableDependenciesTYPE, (instance: fmi3Instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetVariableDependencies", "dependencies are in modelDescription.xml (providesPerElementDependencies=\"false\")"));

            $crate::__fmi3_fn!(fmi3GetFMUState, fmi3GetFMUStateTYPE, (instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status = f::get_fmu_state::<M>(instance, FMUState));
            $crate::__fmi3_fn!(fmi3SetFMUState, fmi3SetFMUStateTYPE, (instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status = f::set_fmu_state::<M>(instance, FMUState));
            $crate::__fmi3_fn!(fmi3FreeFMUState, fmi3FreeFMUStateTYPE, (instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status = f::free_fmu_state::<M>(instance, FMUState));
            $crate::__fmi3_fn!(fmi3SerializedFMUStateSize, fmi3SerializedFMUStateSizeTYPE, (instance: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize) -> fmi3Status
                = f::serialized_fmu_state_size::<M>(instance, FMUState, size));
            $crate::__fmi3_fn!(fmi3SerializeFMUState, fmi3SerializeFMUStateTYPE, (instance: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize) -> fmi3Status
                = f::serialize_fmu_state::<M>(instance, FMUState, serializedState, size));
            $crate::__fmi3_fn!(fmi3DeserializeFMUState, fmi3DeserializeFMUStateTYPE, (instance: fmi3Instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState) -> fmi3Status
                = f::deserialize_fmu_state::<M>(instance, serializedState, size, FMUState));

            $crate::__fmi3_fn!(fmi3GetDirectionalDerivative, fmi3GetDirectionalDerivativeTYPE, (instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives=\"false\""));
            $crate::__fmi3_fn!(fmi3GetAdjointDerivative, fmi3GetAdjointDerivativeTYPE, (instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives=\"false\""));
            $crate::__fmi3_fn!(fmi3EnterConfigurationMode, fmi3EnterConfigurationModeTYPE, (instance: fmi3Instance) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3EnterConfigurationMode", "it has no structural parameters"));
            $crate::__fmi3_fn!(fmi3ExitConfigurationMode, fmi3ExitConfigurationModeTYPE, (instance: fmi3Instance) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3ExitConfigurationMode", "it has no structural parameters"));
            $crate::__fmi3_fn!(fmi3GetIntervalDecimal, fmi3GetIntervalDecimalTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetIntervalDecimal", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3GetIntervalFraction, fmi3GetIntervalFractionTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetIntervalFraction", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3GetShiftDecimal, fmi3GetShiftDecimalTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *mut fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetShiftDecimal", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3GetShiftFraction, fmi3GetShiftFractionTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetShiftFraction", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3SetIntervalDecimal, fmi3SetIntervalDecimalTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *const fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetIntervalDecimal", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3SetIntervalFraction, fmi3SetIntervalFractionTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetIntervalFraction", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3SetShiftDecimal, fmi3SetShiftDecimalTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *const fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetShiftDecimal", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3SetShiftFraction, fmi3SetShiftFractionTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetShiftFraction", f::NO_CLOCKS));
            $crate::__fmi3_fn!(fmi3EvaluateDiscreteStates, fmi3EvaluateDiscreteStatesTYPE, (instance: fmi3Instance) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3EvaluateDiscreteStates", f::NO_EVENTS));
            $crate::__fmi3_fn!(fmi3UpdateDiscreteStates, fmi3UpdateDiscreteStatesTYPE, (instance: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3UpdateDiscreteStates", f::NO_EVENTS));

            $crate::__fmi3_fn!(fmi3EnterContinuousTimeMode, fmi3EnterContinuousTimeModeTYPE, (instance: fmi3Instance) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3EnterContinuousTimeMode", f::NO_ME));
            $crate::__fmi3_fn!(fmi3CompletedIntegratorStep, fmi3CompletedIntegratorStepTYPE, (instance: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3CompletedIntegratorStep", f::NO_ME));
            $crate::__fmi3_fn!(fmi3SetTime, fmi3SetTimeTYPE, (instance: fmi3Instance, time: fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetTime", f::NO_ME));
            $crate::__fmi3_fn!(fmi3SetContinuousStates, fmi3SetContinuousStatesTYPE, (instance: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3SetContinuousStates", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetContinuousStateDerivatives, fmi3GetContinuousStateDerivativesTYPE, (instance: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetContinuousStateDerivatives", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetEventIndicators, fmi3GetEventIndicatorsTYPE, (instance: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetEventIndicators", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetContinuousStates, fmi3GetContinuousStatesTYPE, (instance: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetContinuousStates", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStatesTYPE, (instance: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetNominalsOfContinuousStates", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetNumberOfEventIndicators, fmi3GetNumberOfEventIndicatorsTYPE, (instance: fmi3Instance, nEventIndicators: *mut usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetNumberOfEventIndicators", f::NO_ME));
            $crate::__fmi3_fn!(fmi3GetNumberOfContinuousStates, fmi3GetNumberOfContinuousStatesTYPE, (instance: fmi3Instance, nContinuousStates: *mut usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetNumberOfContinuousStates", f::NO_ME));

            $crate::__fmi3_fn!(fmi3EnterStepMode, fmi3EnterStepModeTYPE, (instance: fmi3Instance) -> fmi3Status = f::enter_step_mode::<M>(instance));
            $crate::__fmi3_fn!(fmi3GetOutputDerivatives, fmi3GetOutputDerivativesTYPE, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0"));
            $crate::__fmi3_fn!(fmi3DoStep, fmi3DoStepTYPE, (instance: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) -> fmi3Status
                = f::do_step::<M>(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime));
            $crate::__fmi3_fn!(fmi3ActivateModelPartition, fmi3ActivateModelPartitionTYPE, (instance: fmi3Instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64) -> fmi3Status
                = f::unsupported::<M>(instance, "fmi3ActivateModelPartition", f::NO_CLOCKS));
        }
    };
}

/// One exported function plus its compile-time signature check against the bindgen type of
/// `fmi3Functions.h` (internal to `export_fmi3!`).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_fn {
    ($name:ident, $ty:ident, ($($arg:ident: $t:ty),*) -> $ret:ty = $body:expr) => {
        #[no_mangle]
        #[allow(unused_variables)]
        pub unsafe extern "C" fn $name($($arg: $t),*) -> $ret {
            // SAFETY: the importer calls this function under the FMI 3.0 contract of its
            // name; the generic function checks every pointer it can (NULL, tags, counts,
            // alignment) before use and catches panics.
            unsafe { $body }
        }
        const _: $ty = Some($name);
    };
}

/// Getter/setter pairs (internal to `export_fmi3!`).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_accessors {
    ($($g:ident $gt:ident $s:ident $st:ident $t:ident $gf:ident $sf:ident;)*) => {
        $(
            $crate::__fmi3_fn!($g, $gt, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut $t, nValues: usize) -> fmi3Status
                = f::$gf::<M>(instance, valueReferences, nValueReferences, values, nValues));
            $crate::__fmi3_fn!($s, $st, (instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const $t, nValues: usize) -> fmi3Status
                = f::$sf::<M>(instance, valueReferences, nValueReferences, values, nValues));
        )*
    };
}
