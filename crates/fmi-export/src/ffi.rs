//! The C-ABI plumbing shared by the FMI 2.0 ([`super::fmi2`]) and FMI 3.0 ([`super::fmi3`])
//! front ends, written once: the instance handle behind an `fmi2Component` / `fmi3Instance`,
//! the panic barrier, pointer checks, logging through the importer's callback, FMU-state
//! boxes and their (version-independent) serialization. A front end supplies only a [`Sink`]:
//! its status codes and how its logger callback is called.
//!
//! Every function taking a raw pointer documents what it needs; the front ends call them
//! under the FMI contract of the function being implemented.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::instance::{Core, Instance};
use super::log::{self, LogSettings};
use super::model::Model;
use super::status::{Failure, Outcome, Severity, Success};

/// What one FMI version's front end supplies to the shared plumbing.
pub trait Sink: Sized + 'static {
    /// The version's status type (`fmi2Status`, `fmi3Status`).
    type Status: Copy;
    const OK: Self::Status;
    const WARNING: Self::Status;
    const DISCARD: Self::Status;
    const ERROR: Self::Status;
    const FATAL: Self::Status;
    /// Marks a live instance of this front end (checked before every use).
    const TAG: u64;
    /// The version's free-instance function, named in messages after a fatal error.
    const FREE_INSTANCE: &'static str;

    /// Hand one message to the importer's logger (if it gave one).
    fn send(&self, status: Self::Status, category: &'static CStr, message: &str);
}

/// The status code of an outcome.
pub fn status_of<S: Sink>(o: &Outcome) -> S::Status {
    match o {
        Ok(Success::Ok | Success::Handled(_)) => S::OK,
        Ok(Success::Warning(_)) => S::WARNING,
        Err(f) => match f.severity {
            Severity::Discard => S::DISCARD,
            Severity::Error => S::ERROR,
            Severity::Fatal => S::FATAL,
        },
    }
}

/// What an `fmi2Component` / `fmi3Instance` points to.
pub struct Handle<M: Model, S: Sink> {
    tag: u64,
    poisoned: bool,
    pub sink: S,
    pub settings: LogSettings,
    pub inner: Instance<M>,
    /// Strings handed to the importer (FMI 2.0 fmi2GetString), valid until the next get.
    pub strings: Vec<CString>,
    /// FMI 2.0: the Enumeration parameters with an Integer override and both their values
    /// (filled by fmi2Instantiate; empty in FMI 3.0).
    pub overrides: Vec<super::xml2::Override>,
    /// The FMU states this instance handed out and did not free yet (boxes of
    /// `StateBox<M>`): a state pointer is dereferenced only if it is one of them.
    states: Vec<*mut c_void>,
}

impl<M: Model, S: Sink> Drop for Handle<M, S> {
    /// FMU states not freed by the importer are freed with their instance.
    fn drop(&mut self) {
        for p in self.states.drain(..) {
            // SAFETY: every pointer in `states` came from `Box::into_raw` of a
            // `StateBox<M>` in this module and was not freed (it would have been removed).
            drop(unsafe { Box::from_raw(p.cast::<StateBox<M>>()) });
        }
    }
}

impl<M: Model, S: Sink> Handle<M, S> {
    /// A heap-allocated handle, returned to the importer as an opaque pointer.
    pub fn into_raw(sink: S, settings: LogSettings, inner: Instance<M>) -> *mut c_void {
        Box::into_raw(Box::new(Self {
            tag: S::TAG,
            poisoned: false,
            sink,
            settings,
            inner,
            strings: Vec::new(),
            overrides: Vec::new(),
            states: Vec::new(),
        }))
        .cast()
    }

    /// Log `message` under category `index` (see [`log::CATEGORIES`]) if the settings want it.
    pub fn log(&self, status: S::Status, index: usize, message: &str) {
        if self.settings.wants(index) {
            self.sink
                .send(status, log::CATEGORIES[index].c_name, message);
        }
    }

    /// A `logEvents` line, built only when it will be sent.
    #[inline]
    pub fn event(&self, message: impl FnOnce() -> String) {
        if self.settings.wants(log::EVENTS) {
            self.send_event(message);
        }
    }

    /// [`Self::event`]'s message, built and sent out of line (the calls that log events, such
    /// as every doStep, keep their usual path short).
    #[cold]
    #[inline(never)]
    fn send_event(&self, message: impl FnOnce() -> String) {
        self.log(S::OK, log::EVENTS, &message());
    }

    /// The status of a call that did not simply succeed, logged (the slow path of
    /// [`with_instance`], kept out of line so that the success path stays short): an Error
    /// takes the instance to the version's error state first.
    #[cold]
    #[inline(never)]
    fn report(&mut self, call: &str, outcome: Outcome) -> S::Status {
        if let Err(f) = &outcome {
            self.inner.failed(f);
        }
        let status = status_of::<S>(&outcome);
        match &outcome {
            Ok(Success::Ok) => {}
            Ok(Success::Warning(m)) => self.log(status, log::WARNING, &prefixed(call, m)),
            Ok(Success::Handled(m)) => self.log(status, log::HANDLED, &prefixed(call, m)),
            Err(f) => self.log(
                status,
                log::failure_category(f.severity),
                &prefixed(call, &f.message),
            ),
        }
        status
    }

    /// A call on a poisoned instance: refused with a log line (out of line, see
    /// [`Self::report`]).
    #[cold]
    #[inline(never)]
    fn refuse_poisoned(&self, call: &str) -> S::Status {
        self.log(
            S::ERROR,
            log::ERROR,
            &format!(
                "{call}: the instance had a fatal error; only {} is allowed",
                S::FREE_INSTANCE
            ),
        );
        S::ERROR
    }

    /// A caught panic: the instance is poisoned, the call returns Fatal with a log line.
    #[cold]
    #[inline(never)]
    fn poison(&mut self, call: &str, payload: &(dyn std::any::Any + Send)) -> S::Status {
        self.poisoned = true;
        self.log(
            S::FATAL,
            log::FATAL,
            &format!("{call}: internal error (panic: {})", panic_text(payload)),
        );
        S::FATAL
    }
}

/// `message`, prefixed with the call's name unless it already names it.
pub fn prefixed(call: &str, message: &str) -> String {
    if message.contains(call) {
        message.to_owned()
    } else {
        format!("{call}: {message}")
    }
}

/// The text of a caught panic.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s
    } else {
        "(no message)"
    }
}

/// A C string of `message` (interior NULs replaced).
pub fn c_message(message: &str) -> CString {
    CString::new(message.replace('\0', " ")).unwrap_or_default()
}

/// Run `body` on the handle behind `ptr` with every check and the panic barrier: NULL or a
/// foreign pointer gives `S::ERROR`; a panic gives `S::FATAL` with a log line and poisons the
/// instance, which then refuses every call but the free-instance function.
///
/// # Safety
/// `ptr` is NULL or a pointer returned by [`Handle::into_raw`] for the same `M` and `S` and
/// not yet freed, used by one thread at a time (the FMI contract).
#[inline]
pub unsafe fn with_instance<M: Model, S: Sink>(
    ptr: *mut c_void,
    call: &'static str,
    body: impl FnOnce(&mut Handle<M, S>) -> Outcome,
) -> S::Status {
    if ptr.is_null() {
        return S::ERROR;
    }
    // SAFETY: by this function's contract a non-NULL `ptr` came from `Box::into_raw` of a
    // `Handle<M, S>` that is still alive and not used elsewhere right now.
    let inst = unsafe { &mut *ptr.cast::<Handle<M, S>>() };
    if inst.tag != S::TAG {
        return S::ERROR;
    }
    if inst.poisoned {
        return inst.refuse_poisoned(call);
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        // The success path: no message, nothing to log, no state change.
        Ok(Ok(Success::Ok)) => S::OK,
        Ok(outcome) => inst.report(call, outcome),
        Err(payload) => inst.poison(call, &*payload),
    }
}

/// The handle and the value reference of a call that has the shape the one-value fast paths
/// take: one value reference and one value, nothing NULL or misaligned (`values_usable`: the
/// caller's check of its values pointer), a live handle of this front end that is not
/// poisoned. `None` for anything else: the call then goes the checked way.
///
/// # Safety
/// As [`with_instance`]; a non-NULL `vrs` points to `n_vrs` elements.
#[inline(always)]
unsafe fn one_value_call<'a, M: Model, S: Sink>(
    ptr: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values_usable: bool,
    n_values: usize,
) -> Option<(&'a mut Handle<M, S>, u32)> {
    if n_vrs != 1
        || n_values != 1
        || !values_usable
        || ptr.is_null()
        || vrs.is_null()
        || !vrs.is_aligned()
    {
        return None;
    }
    // SAFETY: as in `with_instance`: a non-NULL `ptr` is a live `Handle<M, S>` (the tag is
    // checked before anything else is read).
    let inst = unsafe { &mut *ptr.cast::<Handle<M, S>>() };
    if inst.tag != S::TAG || inst.poisoned {
        return None;
    }
    // SAFETY: non-NULL, aligned, and by contract one element.
    let vr = unsafe { *vrs };
    Some((inst, vr))
}

/// The fast path of the call a master makes most: one Float64 input of a running instance
/// set through one value reference (`fmi3SetFloat64`/`fmi2SetReal` with one value). `true`:
/// the value is stored, the answer is OK. `false`: nothing was done and the call goes the
/// checked way ([`with_instance`]), which gives every message. Everything the checked way
/// checks is checked here too (handle, counts, NULL, alignment, state, causality, type, min
/// and max), so the two agree on what is accepted. Nothing here can panic (no indexing, no
/// allocation, no formatting), which is why this path needs no panic barrier.
///
/// # Safety
/// As [`with_instance`]; non-NULL `vrs` and `values` point to `n_vrs` and `n_values`
/// elements.
#[inline(always)]
pub unsafe fn try_set_input_float64<M: Model, S: Sink>(
    ptr: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *const f64,
    n_values: usize,
) -> bool {
    let usable = !values.is_null() && values.is_aligned();
    // SAFETY: forwarded contract.
    let Some((inst, vr)) = (unsafe { one_value_call::<M, S>(ptr, vrs, n_vrs, usable, n_values) })
    else {
        return false;
    };
    // SAFETY: non-NULL, aligned, and by contract one element.
    let x = unsafe { *values };
    inst.inner.try_set_input_float64(vr, x)
}

/// The fast path of a one-value Float64 get of a running instance (`fmi3GetFloat64`/
/// `fmi2GetReal` with one value), the other call a master makes at every step: `true`, the
/// value is written and the answer is OK; `false`, nothing was written and the call goes the
/// checked way ([`with_instance`]). Taken only where the checked path reads the stored value
/// as it is (Step Mode, not halted, nothing set that a read would refresh); cannot panic.
///
/// # Safety
/// As [`with_instance`]; non-NULL `vrs` and `values` point to `n_vrs` and `n_values`
/// elements (`values` writable).
#[inline(always)]
pub unsafe fn try_get_float64<M: Model, S: Sink>(
    ptr: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut f64,
    n_values: usize,
) -> bool {
    let usable = !values.is_null() && values.is_aligned();
    // SAFETY: forwarded contract.
    let Some((inst, vr)) = (unsafe { one_value_call::<M, S>(ptr, vrs, n_vrs, usable, n_values) })
    else {
        return false;
    };
    match inst.inner.try_get_float64(vr) {
        Some(x) => {
            // SAFETY: non-NULL, aligned, one writable element by contract.
            unsafe { *values = x };
            true
        }
        None => false,
    }
}

/// Free the handle behind `ptr` (NULL or a foreign pointer does nothing).
///
/// # Safety
/// As [`with_instance`]; `ptr` is not used again afterwards.
pub unsafe fn free_instance<M: Model, S: Sink>(ptr: *mut c_void) {
    if ptr.is_null() {
        return;
    }
    let p = ptr.cast::<Handle<M, S>>();
    // SAFETY: non-NULL handles come from `Box::into_raw` and are freed once (FMI contract).
    let tag_ok = unsafe { (*p).tag } == S::TAG;
    if !tag_ok {
        return;
    }
    // SAFETY: as above; the tag is cleared so a double free is caught as long as the memory
    // has not been reused.
    unsafe { (*p).tag = 0 };
    // SAFETY: as above; ownership returns to Rust exactly once.
    let boxed = unsafe { Box::from_raw(p) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// Why an array argument was refused: NULL with a non-zero count, or misaligned.
#[cold]
#[inline(never)]
fn array_failure(null: bool, n: usize, name: &str) -> Failure {
    if null {
        Failure::error(format!("{name} is NULL but its count is {n}"))
    } else {
        Failure::error(format!("{name} is not aligned"))
    }
}

/// A slice from a C array (`n == 0` allows NULL).
///
/// # Safety
/// A non-NULL `p` points to `n` initialized `T` valid for `'a` and not mutated meanwhile.
#[inline]
pub unsafe fn slice<'a, T>(p: *const T, n: usize, name: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(array_failure(p.is_null(), n, name));
    }
    // SAFETY: non-NULL, aligned, and by contract `n` valid elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A mutable slice from a C array (`n == 0` allows NULL).
///
/// # Safety
/// A non-NULL `p` points to `n` writable `T` valid for `'a` and not aliased meanwhile.
#[inline]
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, name: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(array_failure(p.is_null(), n, name));
    }
    // SAFETY: non-NULL, aligned, and by contract `n` writable, unaliased elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A Rust string from a C string (NULL gives None; invalid UTF-8 is replaced).
///
/// # Safety
/// A non-NULL `p` points to a NUL-terminated string valid during the call.
pub unsafe fn string(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL and NUL-terminated by contract.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

#[cold]
#[inline(never)]
fn null_failure(name: &str) -> Failure {
    Failure::error(format!("{name} is NULL"))
}

/// Write through an out-pointer, refusing NULL.
///
/// # Safety
/// A non-NULL `p` is valid for a write of `T`.
#[inline]
pub unsafe fn put<T>(p: *mut T, value: T, name: &str) -> Result<(), Failure> {
    if p.is_null() || !p.is_aligned() {
        return Err(null_failure(name));
    }
    // SAFETY: non-NULL, aligned and writable by contract.
    unsafe { p.write(value) };
    Ok(())
}

/// fmi(2|3)SetDebugLogging.
///
/// # Safety
/// `instance` as in [`with_instance`]; `categories` is NULL or holds `n` C strings.
pub unsafe fn set_debug_logging<M: Model, S: Sink>(
    instance: *mut c_void,
    call: &'static str,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> S::Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M, S>(instance, call, |h| {
            let cats = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for &c in cats {
                names.push(string(c).ok_or_else(|| Failure::error("a category is NULL"))?);
            }
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            h.settings.set(logging_on, &names).map_err(Failure::error)?;
            Ok(Success::Ok)
        })
    }
}

/// A function this FMU does not provide: an error naming why.
///
/// # Safety
/// `instance` as in [`with_instance`].
pub unsafe fn unsupported<M: Model, S: Sink>(
    instance: *mut c_void,
    call: &'static str,
    why: &'static str,
) -> S::Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M, S>(instance, call, |_| {
            Err(Failure::error(format!(
                "{call} is not supported by {}: {why}",
                M::info().model_name
            )))
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU states (the same boxes and the same portable bytes for every FMI version)
// ---------------------------------------------------------------------------------------------

/// Marks a live FMU state.
const STATE_TAG: u64 = 0x4B45_534F_5354_4154; // "KESOSTAT"

/// What an `fmi2FMUstate` / `fmi3FMUState` points to. `#[repr(C)]` with the tag first, so
/// that the first word of a live state is never a pointer this module handed out.
#[repr(C)]
struct StateBox<M: Model> {
    tag: u64,
    core: Core<M>,
}

impl<M: Model, S: Sink> Handle<M, S> {
    /// Is `p` a state of this instance that is not freed yet?
    fn is_live_state(&self, p: *mut c_void) -> bool {
        !p.is_null() && self.states.contains(&p)
    }

    /// The state behind `p`, which must be a live state of this instance.
    fn state_ref(&self, p: *mut c_void) -> Result<&mut StateBox<M>, Failure> {
        live_state::<M>(&self.states, p)
    }

    /// A new state holding `core`, registered as live.
    fn new_state(&mut self, core: Core<M>) -> *mut c_void {
        let p: *mut c_void = Box::into_raw(Box::new(StateBox {
            tag: STATE_TAG,
            core,
        }))
        .cast();
        self.states.push(p);
        p
    }

    /// Free the live state `p` (unregistered first).
    fn drop_state(&mut self, p: *mut c_void) {
        if let Some(k) = self.states.iter().position(|&q| q == p) {
            self.states.swap_remove(k);
            // SAFETY: `p` was registered: allocated by `new_state`, freed only here, once
            // (it is no longer registered).
            let mut b = unsafe { Box::from_raw(p.cast::<StateBox<M>>()) };
            b.tag = 0;
            drop(b);
        }
    }
}

/// The state behind `p`, which must be one of `states` (checked before any dereference: a
/// foreign or freed pointer is an error, never read). Its lifetime is not tied to `states`,
/// so the caller can use the instance next to it; it must not outlive the state.
#[allow(clippy::mut_from_ref)]
fn live_state<'a, M: Model>(
    states: &[*mut c_void],
    p: *mut c_void,
) -> Result<&'a mut StateBox<M>, Failure> {
    if p.is_null() {
        return Err(Failure::error("FMUState is NULL"));
    }
    if !states.contains(&p) {
        return Err(Failure::error(
            "FMUState is not a live FMU state of this instance",
        ));
    }
    // SAFETY: `p` is registered: a live `StateBox<M>` allocated by `Handle::new_state`,
    // owned by the instance and used by one call at a time (one thread per instance).
    let s = unsafe { &mut *p.cast::<StateBox<M>>() };
    debug_assert_eq!(s.tag, STATE_TAG);
    Ok(s)
}

/// Get-FMU-state: a new state in `*out` if it is NULL, else overwrite the state it holds.
///
/// # Safety
/// `out` is NULL or valid for reads and writes of a pointer.
pub unsafe fn get_state<M: Model, S: Sink>(h: &mut Handle<M, S>, out: *mut *mut c_void) -> Outcome {
    if out.is_null() || !out.is_aligned() {
        return Err(Failure::error("FMUState is NULL"));
    }
    // SAFETY: non-NULL, aligned and valid by contract.
    let existing = unsafe { *out };
    if existing.is_null() {
        let core = h.inner.snapshot()?;
        let p = h.new_state(core);
        // SAFETY: as above.
        unsafe { *out = p };
    } else {
        let s = live_state::<M>(&h.states, existing)?;
        h.inner.snapshot_into(&mut s.core)?;
    }
    Ok(Success::Ok)
}

/// Set-FMU-state.
///
/// # Safety
/// None beyond the handle's: `state` is checked against the live states before use.
pub unsafe fn set_state<M: Model, S: Sink>(h: &mut Handle<M, S>, state: *mut c_void) -> Outcome {
    let s = live_state::<M>(&h.states, state)?;
    h.inner.restore(&s.core);
    Ok(Success::Ok)
}

/// Free-FMU-state (`state` or `*state` NULL: ignored, FMI 3.0 §2.2.7.4, FMI 2.0 §2.1.8);
/// sets `*state` to NULL.
///
/// A known importer bug (fmusim of the Reference FMUs up to #682, with
/// `--final-fmu-state-file`) passes the state itself instead of a pointer to it: `state` is
/// then one of this instance's live states. It is recognised before anything is read
/// through it, freed, and answered OK with a `logHandledConditions` line (nothing can be set
/// to NULL; the run goes on: a strict importer stops at a Warning).
///
/// # Safety
/// `state` is NULL, a live state of this instance, or valid for reads and writes of a
/// pointer.
pub unsafe fn free_state<M: Model, S: Sink>(
    h: &mut Handle<M, S>,
    state: *mut *mut c_void,
) -> Outcome {
    if state.is_null() {
        return Ok(Success::Ok);
    }
    let as_state: *mut c_void = state.cast();
    if h.is_live_state(as_state) {
        h.drop_state(as_state);
        return Ok(Success::Handled(
            "got the FMU state itself instead of a pointer to it (an importer bug): freed it; the importer's variable still holds the freed pointer"
                .into(),
        ));
    }
    if !state.is_aligned() {
        return Err(Failure::error("FMUState is not aligned"));
    }
    // SAFETY: not a state of ours, so by contract a pointer to the importer's variable.
    let p = unsafe { *state };
    if p.is_null() {
        return Ok(Success::Ok);
    }
    if !h.is_live_state(p) {
        return Err(Failure::error(
            "FMUState is not a live FMU state of this instance",
        ));
    }
    h.drop_state(p);
    // SAFETY: as above.
    unsafe { *state = ptr::null_mut() };
    Ok(Success::Ok)
}

/// Serialized-FMU-state-size.
///
/// # Safety
/// `size` is NULL or writable; `state` is checked against the live states.
pub unsafe fn state_size<M: Model, S: Sink>(
    h: &mut Handle<M, S>,
    state: *mut c_void,
    size: *mut usize,
) -> Outcome {
    let n = Instance::<M>::serialize(&h.state_ref(state)?.core).len();
    // SAFETY: forwarded contract.
    unsafe { put(size, n, "size") }?;
    Ok(Success::Ok)
}

/// Serialize-FMU-state into `size` bytes at `out` (the size the size function gave).
///
/// # Safety
/// `out` is NULL or holds `size` writable bytes; `state` is checked against the live states.
pub unsafe fn serialize_state<M: Model, S: Sink>(
    h: &mut Handle<M, S>,
    state: *mut c_void,
    out: *mut u8,
    size: usize,
    size_call: &str,
) -> Outcome {
    let bytes = Instance::<M>::serialize(&h.state_ref(state)?.core);
    if size != bytes.len() {
        return Err(Failure::error(format!(
            "size is {size}, {size_call} said {}",
            bytes.len()
        )));
    }
    // SAFETY: forwarded contract.
    let out = unsafe { slice_mut(out, size, "serializedState") }?;
    out.copy_from_slice(&bytes);
    Ok(Success::Ok)
}

/// Deserialize-FMU-state: a checked decode of `size` bytes into `*state` (a new state if it
/// is NULL, else the state it holds is overwritten).
///
/// # Safety
/// `bytes` is NULL or holds `size` readable bytes; `state` as in [`get_state`].
pub unsafe fn deserialize_state<M: Model, S: Sink>(
    h: &mut Handle<M, S>,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Outcome {
    if state.is_null() || !state.is_aligned() {
        return Err(Failure::error("FMUState is NULL"));
    }
    // SAFETY: forwarded contract.
    let bytes = unsafe { slice(bytes, size, "serializedState") }?;
    let core = Instance::<M>::deserialize(bytes)?;
    // SAFETY: non-NULL, aligned and valid by contract.
    let existing = unsafe { *state };
    if existing.is_null() {
        let p = h.new_state(core);
        // SAFETY: as above.
        unsafe { *state = p };
    } else {
        h.state_ref(existing)?.core = core;
    }
    Ok(Success::Ok)
}
