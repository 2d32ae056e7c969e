//! Sequences of FMI 3.0 C API calls with arbitrary arguments, on the generic functions that
//! every FMU exports (`export_fmi3!` forwards each exported symbol to one of them).
//!
//! The input is a byte program: byte 0 picks the model, then each op byte picks a call and
//! the following bytes its arguments (value references valid or arbitrary, counts that match
//! or not, NULL arrays, step sizes and times from a set of special values or raw bits, FMU
//! states taken, restored, serialized, corrupted and deserialized). The importer side keeps
//! the FMI contract an FMU cannot check (no dangling pointers, arrays as long as the count
//! says); everything else is fair game.
//!
//! Must hold after every call: no fmi3Fatal (a caught panic or an internal error); every
//! status other than OK comes with a log message (while the status categories are on); every
//! Float64 output read with OK is not NaN; after every successful fmi3DoStep the
//! controller's `u` is finite and within ±u_max.
//! At the end every state and instance is freed: the leak checker of the fuzzing build sees
//! any leak.
#![no_main]

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};
use std::ptr;

use eha_plant_fmu::EhaPlantModel;
use fmi_export::fmi3 as f;
use fmi_export::fmi3::sys::*;
use fmi_export::model::{Causality, Model, VarType};
use keso_asmc_fmu::KesoAsmcModel;
use libfuzzer_sys::fuzz_target;
use trapezoid_reference_fmu::TrapezoidReferenceModel;

struct Input<'a> {
    data: &'a [u8],
    at: usize,
}

impl Input<'_> {
    fn done(&self) -> bool {
        self.at >= self.data.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn u64(&mut self) -> u64 {
        (u64::from(self.u32()) << 32) | u64::from(self.u32())
    }
    fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }
    /// A float: mostly special values, sometimes raw bits.
    fn f64(&mut self, near: f64) -> f64 {
        match self.u8() % 16 {
            0 => 0.0,
            1 => -0.0,
            2 => f64::NAN,
            3 => f64::INFINITY,
            4 => f64::NEG_INFINITY,
            5 => 1e300,
            6 => -1e300,
            7 => near,
            8 => near + 1e-3,
            9 => near - 1e-3,
            10 => 1e-3,
            11 => -1.0,
            12 => f64::MIN_POSITIVE,
            13 => 0.01 * f64::from(self.u8()),
            _ => f64::from_bits(self.u64()),
        }
    }
}

type Log = RefCell<Vec<(fmi3Status, String)>>;

unsafe extern "C" fn collect(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    assert!(!category.is_null(), "NULL log category");
    assert!(!message.is_null(), "NULL log message");
    // SAFETY: the FMU passes a NUL-terminated message valid during the call.
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    // SAFETY: `env` is the `Log` of the slot that instantiated, alive until it is freed.
    let log = unsafe { &*env.cast::<Log>() };
    log.borrow_mut().push((status, text));
}

struct Slot {
    p: fmi3Instance,
    log: Box<Log>,
    states: Vec<fmi3FMUState>,
    time: f64,
    /// The status categories are on (FMI 3.0 §2.3.1: with them off the FMU must not call
    /// logMessage): `loggingOn` at instantiation, then fmi3SetDebugLogging for all categories
    /// (the target names no status category itself).
    failures_logged: bool,
}

struct Run<M: Model> {
    slots: [Option<Slot>; 2],
    _m: std::marker::PhantomData<M>,
}

fn float_vr<M: Model>(name: &str) -> Option<u32> {
    M::info().variable_by_name(name).map(|v| v.vr)
}

impl<M: Model> Run<M> {
    fn vr(&self, inp: &mut Input) -> u32 {
        let vars = M::info().variables;
        match inp.u8() % 8 {
            0 => inp.u32(),
            1 => vars.len() as u32 + u32::from(inp.u8()),
            _ => vars[usize::from(inp.u8()) % vars.len()].vr,
        }
    }

    fn vrs(&self, inp: &mut Input) -> Vec<u32> {
        let n = usize::from(inp.u8() % 4);
        (0..n).map(|_| self.vr(inp)).collect()
    }

    /// (pointer, count) for an array: usually the slice, sometimes NULL with its count, or a
    /// shorter count.
    fn array<T>(inp: &mut Input, v: &[T]) -> (*const T, usize) {
        match inp.u8() % 8 {
            0 => (ptr::null(), v.len()),
            1 => (v.as_ptr(), v.len().saturating_sub(1)),
            _ => (v.as_ptr(), v.len()),
        }
    }

    /// Check what must hold after a call on `slot` that returned `s`.
    fn after(slot: &Slot, s: fmi3Status, call: &str) {
        assert_ne!(
            s,
            fmi3Status_fmi3Fatal,
            "{call} returned fmi3Fatal: {:?}",
            slot.log.borrow()
        );
        if s != fmi3Status_fmi3OK && slot.failures_logged {
            assert!(
                slot.log
                    .borrow()
                    .iter()
                    .any(|(st, m)| *st == s && !m.is_empty()),
                "{call} returned {s} without a log message"
            );
        }
        slot.log.borrow_mut().clear();
    }

    fn check_outputs(slot: &mut Slot) {
        let info = M::info();
        let outs: Vec<u32> = info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == VarType::Float64)
            .map(|v| v.vr)
            .collect();
        let mut vals = vec![0.0; outs.len()];
        // SAFETY: live instance; both arrays hold outs.len() elements.
        let s = unsafe {
            f::get_float64::<M>(
                slot.p,
                outs.as_ptr(),
                outs.len(),
                vals.as_mut_ptr(),
                vals.len(),
            )
        };
        Self::after(slot, s, "fmi3GetFloat64(outputs)");
        if s == fmi3Status_fmi3OK {
            for (vr, x) in outs.iter().zip(&vals) {
                assert!(!x.is_nan(), "output vr {vr} is NaN");
            }
        }
        if let (Some(u), Some(umax)) = (float_vr::<M>("u"), float_vr::<M>("u_max")) {
            if info.model_name == "KesoAsmc" {
                let vrs = [u, umax];
                let mut v = [0.0; 2];
                // SAFETY: live instance; both arrays hold 2 elements.
                let s = unsafe { f::get_float64::<M>(slot.p, vrs.as_ptr(), 2, v.as_mut_ptr(), 2) };
                Self::after(slot, s, "fmi3GetFloat64(u, u_max)");
                if s == fmi3Status_fmi3OK {
                    assert!(
                        v[0].is_finite() && v[0].abs() <= v[1],
                        "u = {} with u_max = {}",
                        v[0],
                        v[1]
                    );
                }
            }
        }
    }

    fn instantiate(&mut self, k: usize, inp: &mut Input) {
        let log: Box<Log> = Box::new(RefCell::new(Vec::new()));
        let token = M::info().instantiation_token;
        let good = format!("{token}\0");
        let tok: *const c_char = match inp.u8() % 6 {
            0 => ptr::null(),
            1 => c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            _ => good.as_ptr().cast(),
        };
        let name: *const c_char = match inp.u8() % 6 {
            0 => ptr::null(),
            1 => c"".as_ptr(),
            2 => c"  ".as_ptr(),
            _ => c"fuzz".as_ptr(),
        };
        let required = [1u32, 2];
        let (req, n_req) = match inp.u8() % 8 {
            0 => (ptr::null(), 2),
            1 => (required.as_ptr(), 2),
            _ => (ptr::null(), 0),
        };
        let env = (&*log as *const Log).cast_mut().cast::<c_void>();
        let logging_on = inp.bool();
        let event_mode = inp.u8() % 8 == 0;
        let callback: fmi3LogMessageCallback = Some(collect);
        // SAFETY: valid or NULL C strings; `req` NULL or an array of n_req elements; `env`
        // outlives the instance (kept in the slot).
        let p = unsafe {
            f::instantiate_co_simulation::<M>(
                name,
                tok,
                ptr::null(),
                false,
                logging_on,
                event_mode,
                false,
                req,
                n_req,
                env,
                callback,
                None,
            )
        };
        if p.is_null() {
            assert!(
                !log.borrow().is_empty(),
                "a refused instantiation logged nothing"
            );
        } else {
            self.slots[k] = Some(Slot {
                p,
                log,
                states: Vec::new(),
                time: 0.0,
                failures_logged: logging_on,
            });
        }
    }

    fn free(&mut self, k: usize) {
        if let Some(mut slot) = self.slots[k].take() {
            for mut st in slot.states.drain(..) {
                // SAFETY: live instance; `st` was returned by fmi3GetFMUState/Deserialize.
                let s = unsafe { f::free_fmu_state::<M>(slot.p, &mut st) };
                assert_eq!(s, fmi3Status_fmi3OK);
            }
            // SAFETY: live instance, freed once.
            unsafe { f::free_instance::<M>(slot.p) };
        }
    }

    fn op(&mut self, inp: &mut Input) {
        let k = usize::from(inp.u8() & 1);
        let op = inp.u8() % 22;
        if op == 0 {
            if self.slots[k].is_none() {
                self.instantiate(k, inp);
            }
            return;
        }
        if op == 1 {
            self.free(k);
            return;
        }
        let vr_list = self.vrs(inp);
        let Some(slot) = self.slots[k].as_mut() else {
            // NULL instance: every call must return an error and not crash.
            // SAFETY: NULL is allowed (it is refused).
            let s = unsafe { f::exit_initialization_mode::<M>(ptr::null_mut()) };
            assert_eq!(s, fmi3Status_fmi3Error);
            return;
        };
        let p = slot.p;
        let (s, call) = match op {
            2 => {
                let start = inp.f64(0.0);
                let (td, tol, sd, stop) = (inp.bool(), inp.f64(1e-6), inp.bool(), inp.f64(5.0));
                // SAFETY: live instance.
                let s = unsafe { f::enter_initialization_mode::<M>(p, td, tol, start, sd, stop) };
                if s == fmi3Status_fmi3OK {
                    slot.time = start;
                }
                (s, "fmi3EnterInitializationMode")
            }
            // SAFETY (3..=7): live instance.
            3 => (
                unsafe { f::exit_initialization_mode::<M>(p) },
                "fmi3ExitInitializationMode",
            ),
            4 => (unsafe { f::terminate::<M>(p) }, "fmi3Terminate"),
            5 => {
                let s = unsafe { f::reset::<M>(p) };
                slot.time = 0.0;
                (s, "fmi3Reset")
            }
            6 => (unsafe { f::enter_event_mode::<M>(p) }, "fmi3EnterEventMode"),
            7 => (unsafe { f::enter_step_mode::<M>(p) }, "fmi3EnterStepMode"),
            8 | 9 | 10 => {
                let t = if inp.u8() % 4 == 0 {
                    inp.f64(slot.time)
                } else {
                    slot.time
                };
                let h = if inp.u8() % 4 == 0 {
                    inp.f64(1e-3)
                } else {
                    1e-3 * f64::from(1 + inp.u8() % 3)
                };
                let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
                let null_out = inp.u8() % 16 == 0;
                let last_p: *mut f64 = if null_out { ptr::null_mut() } else { &mut last };
                // SAFETY: live instance; out-pointers valid or NULL.
                let s = unsafe {
                    f::do_step::<M>(p, t, h, true, &mut e, &mut term, &mut early, last_p)
                };
                if s == fmi3Status_fmi3OK || s == fmi3Status_fmi3Warning {
                    slot.time = last;
                    Self::after(slot, s, "fmi3DoStep");
                    Self::check_outputs(slot);
                    return;
                }
                (s, "fmi3DoStep")
            }
            11 => {
                let vals: Vec<f64> = (0..vr_list.len() + usize::from(inp.u8() % 2))
                    .map(|_| inp.f64(0.01))
                    .collect();
                let (vp, nv) = Self::array(inp, &vr_list);
                let (xp, nx) = Self::array(inp, &vals);
                // SAFETY: live instance; each pointer NULL or valid for its count.
                (
                    unsafe { f::set_float64::<M>(p, vp, nv, xp, nx) },
                    "fmi3SetFloat64",
                )
            }
            12 => {
                let mut out = vec![0.0f64; vr_list.len() + usize::from(inp.u8() % 2)];
                let (vp, nv) = Self::array(inp, &vr_list);
                let (op_, no) = match inp.u8() % 8 {
                    0 => (ptr::null_mut(), out.len()),
                    _ => (out.as_mut_ptr(), out.len()),
                };
                // SAFETY: live instance; each pointer NULL or valid for its count.
                let s = unsafe { f::get_float64::<M>(p, vp, nv, op_, no) };
                if s == fmi3Status_fmi3OK {
                    for (vr, x) in vr_list.iter().zip(&out) {
                        let v = M::info().variable(*vr).expect("OK get of an unknown vr");
                        if v.causality == Causality::Output {
                            assert!(!x.is_nan(), "output `{}` read as NaN", v.name);
                        }
                    }
                }
                (s, "fmi3GetFloat64")
            }
            13 => {
                let vals: Vec<i64> = (0..vr_list.len())
                    .map(|_| i64::from(inp.u8() as i8))
                    .collect();
                let (vp, nv) = Self::array(inp, &vr_list);
                let (xp, nx) = Self::array(inp, &vals);
                // SAFETY: as above.
                (
                    unsafe { f::set_int64::<M>(p, vp, nv, xp, nx) },
                    "fmi3SetInt64",
                )
            }
            14 => {
                let vals: Vec<bool> = (0..vr_list.len()).map(|_| inp.bool()).collect();
                let (vp, nv) = Self::array(inp, &vr_list);
                let (xp, nx) = Self::array(inp, &vals);
                // SAFETY: as above.
                (
                    unsafe { f::set_boolean::<M>(p, vp, nv, xp, nx) },
                    "fmi3SetBoolean",
                )
            }
            15 => {
                let mut out = vec![0i64; vr_list.len()];
                let mut outb = vec![false; vr_list.len()];
                // SAFETY: as above.
                let s = unsafe {
                    f::get_int64::<M>(
                        p,
                        vr_list.as_ptr(),
                        vr_list.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    )
                };
                Self::after(slot, s, "fmi3GetInt64");
                // SAFETY: as above.
                (
                    unsafe {
                        f::get_boolean::<M>(
                            p,
                            vr_list.as_ptr(),
                            vr_list.len(),
                            outb.as_mut_ptr(),
                            outb.len(),
                        )
                    },
                    "fmi3GetBoolean",
                )
            }
            16 => {
                // Another type's accessor: must be refused cleanly.
                let mut out = vec![0i32; vr_list.len()];
                // SAFETY: as above.
                (
                    unsafe {
                        f::get_int32::<M>(
                            p,
                            vr_list.as_ptr(),
                            vr_list.len(),
                            out.as_mut_ptr(),
                            out.len(),
                        )
                    },
                    "fmi3GetInt32",
                )
            }
            17 => {
                let mut st: fmi3FMUState = if !slot.states.is_empty() && inp.bool() {
                    slot.states[usize::from(inp.u8()) % slot.states.len()]
                } else {
                    ptr::null_mut()
                };
                let new = st.is_null();
                // SAFETY: live instance; `st` NULL or a live state of this instance.
                let s = unsafe { f::get_fmu_state::<M>(p, &mut st) };
                if new && !st.is_null() && slot.states.len() < 4 {
                    slot.states.push(st);
                } else if new && !st.is_null() {
                    // SAFETY: just created.
                    assert_eq!(
                        unsafe { f::free_fmu_state::<M>(p, &mut st) },
                        fmi3Status_fmi3OK
                    );
                }
                (s, "fmi3GetFMUState")
            }
            18 => {
                let st = if slot.states.is_empty() || inp.u8() % 8 == 0 {
                    ptr::null_mut()
                } else {
                    slot.states[usize::from(inp.u8()) % slot.states.len()]
                };
                // SAFETY: `st` NULL or a live state of this instance.
                let s = unsafe { f::set_fmu_state::<M>(p, st) };
                if s == fmi3Status_fmi3OK {
                    let mut t = [0.0];
                    // SAFETY: live instance; arrays of one element.
                    unsafe { f::get_float64::<M>(p, [0u32].as_ptr(), 1, t.as_mut_ptr(), 1) };
                    slot.time = t[0];
                }
                (s, "fmi3SetFMUState")
            }
            19 => {
                if slot.states.is_empty() {
                    return;
                }
                let mut st = slot
                    .states
                    .swap_remove(usize::from(inp.u8()) % slot.states.len());
                // SAFETY: a live state of this instance, freed once.
                (
                    unsafe { f::free_fmu_state::<M>(p, &mut st) },
                    "fmi3FreeFMUState",
                )
            }
            20 => {
                if slot.states.is_empty() {
                    return;
                }
                let st = slot.states[usize::from(inp.u8()) % slot.states.len()];
                let mut size = 0usize;
                // SAFETY: a live state; valid out-pointer.
                let s = unsafe { f::serialized_fmu_state_size::<M>(p, st, &mut size) };
                Self::after(slot, s, "fmi3SerializedFMUStateSize");
                let mut buf = vec![0u8; size + usize::from(inp.u8() % 2)];
                let n = if inp.u8() % 8 == 0 {
                    size.saturating_sub(1)
                } else {
                    size
                };
                // SAFETY: `buf` holds at least n bytes.
                let s = unsafe { f::serialize_fmu_state::<M>(p, st, buf.as_mut_ptr(), n) };
                Self::after(slot, s, "fmi3SerializeFMUState");
                // Corrupt some bytes, or not.
                for _ in 0..inp.u8() % 3 {
                    if !buf.is_empty() {
                        let i = usize::from(inp.u8()) * 7 % buf.len();
                        buf[i] ^= inp.u8();
                    }
                }
                let mut out: fmi3FMUState = ptr::null_mut();
                // SAFETY: `buf` holds buf.len() bytes; valid out-pointer.
                let s =
                    unsafe { f::deserialize_fmu_state::<M>(p, buf.as_ptr(), buf.len(), &mut out) };
                if !out.is_null() {
                    slot.states.push(out);
                }
                (s, "fmi3DeserializeFMUState")
            }
            _ => {
                let cats = [
                    c"logEvents".as_ptr(),
                    c"noSuchCategory".as_ptr(),
                    ptr::null(),
                ];
                let n = usize::from(inp.u8() % 4);
                let (cp, n) = if n == 3 {
                    (ptr::null(), 1)
                } else {
                    (cats.as_ptr(), n)
                };
                let on = inp.bool();
                // SAFETY: `cp` NULL or an array of n (<= 3) entries.
                let s = unsafe { f::set_debug_logging::<M>(p, on, n, cp) };
                if s == fmi3Status_fmi3OK && n == 0 {
                    slot.failures_logged = on;
                }
                (s, "fmi3SetDebugLogging")
            }
        };
        Self::after(slot, s, call);
    }
}

fn run<M: Model>(inp: &mut Input) {
    let mut r = Run::<M> {
        slots: [None, None],
        _m: std::marker::PhantomData,
    };
    let mut n = 0;
    while !inp.done() && n < 200 {
        r.op(inp);
        n += 1;
    }
    r.free(0);
    r.free(1);
}

fuzz_target!(|data: &[u8]| {
    let mut inp = Input { data, at: 0 };
    match inp.u8() % 3 {
        0 => run::<KesoAsmcModel>(&mut inp),
        1 => run::<EhaPlantModel>(&mut inp),
        _ => run::<TrapezoidReferenceModel>(&mut inp),
    }
});
