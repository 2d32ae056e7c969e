//! Drives the three FMU binaries (KesoAsmc, EhaPlant, TrapezoidReference, FMI 3.0) through
//! their C API, loaded with dlopen, for the memory and soak checks of the docs' Developer / Hardening page:
//!
//! - `closed-loop SECONDS`: the closed loop of the docs' "Coupling the three FMUs" at h = Ts =
//!   1 ms for SECONDS of simulated time, with an FMU state taken, serialized, deserialized,
//!   restored and freed every simulated second. Checks at every step: every call OK, no
//!   output NaN, u finite and within ±u_max, k_s within [k_min, k_max]. Prints the resident
//!   memory (/proc/self/statm) after the first simulated second and at the end.
//! - `cycles N`: N times instantiate, initialize, step, take and free a state, free, for
//!   each of the three FMUs.
//!
//! - `threads N SECONDS`: N closed loops (different reference strokes) one after another,
//!   then on N threads at once; every trace (u and x at every step) must be bit-for-bit equal.
//!
//! Exits non-zero on any violation. The binaries come from `$FMU_DIR` (default
//! `target/release`; `cargo build --release -p keso-asmc-fmu -p eha-plant-fmu -p
//! trapezoid-reference-fmu`). `scripts/hardening.sh` runs both under valgrind memcheck and
//! the one-hour soak natively.
//!
//! This is test code: the `unsafe` blocks are the FFI calls into the loaded binaries, each
//! with the FMI contract it relies on.
#![deny(clippy::undocumented_unsafe_blocks)]

use std::ffi::{CStr, CString};
use std::path::PathBuf;
use std::process::ExitCode;
use std::ptr;

use eha_plant_fmu::MODEL_INFO as PLANT;
use fmi_export::fmi3::sys::*;
use fmi_export::model::ModelInfo;
use keso_asmc_fmu::MODEL_INFO as CONTROLLER;
use trapezoid_reference_fmu::MODEL_INFO as REFERENCE;

const TS: f64 = 1e-3;

unsafe extern "C" fn print_log(
    _env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the FMU passes NUL-terminated strings (never NULL: the fuzzers check it) valid
    // during the call.
    let (c, m) = unsafe { (CStr::from_ptr(category), CStr::from_ptr(message)) };
    eprintln!(
        "  [{status}] {}: {}",
        c.to_string_lossy(),
        m.to_string_lossy()
    );
}

macro_rules! f {
    ($b:expr, $name:ident) => {
        match &$b.$name {
            Ok(f) => *f,
            Err(e) => panic!("{} missing: {e}", stringify!($name)),
        }
    };
}

struct Fmu {
    b: Fmi3Binding,
    info: &'static ModelInfo,
}

struct Inst<'a> {
    fmu: &'a Fmu,
    p: fmi3Instance,
}

fn check(s: fmi3Status, what: &str) -> Result<(), String> {
    if s == fmi3Status_fmi3OK {
        Ok(())
    } else {
        Err(format!("{what} returned status {s}"))
    }
}

impl Fmu {
    fn load(file: &str, info: &'static ModelInfo) -> Result<Self, String> {
        let dir = std::env::var("FMU_DIR").unwrap_or_else(|_| "target/release".into());
        let path = PathBuf::from(dir).join(file);
        // SAFETY: loading runs the library's initializers; these are the project's own FMU
        // binaries, which have none beyond the Rust runtime's.
        let b =
            unsafe { Fmi3Binding::new(&path) }.map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self { b, info })
    }

    fn vr(&self, name: &str) -> u32 {
        self.info
            .variable_by_name(name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.info.model_name))
            .vr
    }

    fn instantiate(&self, name: &str) -> Result<Inst<'_>, String> {
        let name = CString::new(name).map_err(|e| e.to_string())?;
        let token = CString::new(self.info.instantiation_token).map_err(|e| e.to_string())?;
        // SAFETY: valid C strings; NULL resource path, no intermediate variables, no
        // environment (the logger ignores it).
        let p = unsafe {
            f!(self.b, fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                token.as_ptr(),
                ptr::null(),
                false,
                false,
                false,
                false,
                ptr::null(),
                0,
                ptr::null_mut(),
                Some(print_log),
                None,
            )
        };
        if p.is_null() {
            Err(format!("{}: instantiation refused", self.info.model_name))
        } else {
            Ok(Inst { fmu: self, p })
        }
    }
}

impl Inst<'_> {
    fn init(&self, start: f64) -> Result<(), String> {
        // SAFETY: live instance.
        let s = unsafe {
            f!(self.fmu.b, fmi3EnterInitializationMode)(self.p, false, 0.0, start, false, 0.0)
        };
        check(s, "fmi3EnterInitializationMode")?;
        // SAFETY: live instance.
        let s = unsafe { f!(self.fmu.b, fmi3ExitInitializationMode)(self.p) };
        check(s, "fmi3ExitInitializationMode")
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: live instance and valid out-pointers.
        let s = unsafe {
            f!(self.fmu.b, fmi3DoStep)(self.p, t, h, true, &mut e, &mut term, &mut early, &mut last)
        };
        check(s, "fmi3DoStep")
    }

    fn set(&self, vrs: &[u32], x: &[f64]) -> Result<(), String> {
        // SAFETY: live instance; both arrays valid for their lengths.
        let s = unsafe {
            f!(self.fmu.b, fmi3SetFloat64)(self.p, vrs.as_ptr(), vrs.len(), x.as_ptr(), x.len())
        };
        check(s, "fmi3SetFloat64")
    }

    fn get<const N: usize>(&self, vrs: &[u32; N]) -> Result<[f64; N], String> {
        let mut out = [0.0; N];
        // SAFETY: live instance; both arrays hold N elements.
        let s =
            unsafe { f!(self.fmu.b, fmi3GetFloat64)(self.p, vrs.as_ptr(), N, out.as_mut_ptr(), N) };
        check(s, "fmi3GetFloat64")?;
        Ok(out)
    }

    /// Every Float64 output: none may be NaN.
    fn outputs_not_nan(&self, t: f64) -> Result<(), String> {
        for v in self.fmu.info.variables {
            if v.causality == fmi_export::model::Causality::Output
                && v.ty == fmi_export::model::VarType::Float64
            {
                let [x] = self.get(&[v.vr])?;
                if x.is_nan() {
                    return Err(format!(
                        "{}: output {} is NaN at t = {t}",
                        self.fmu.info.model_name, v.name
                    ));
                }
            }
        }
        Ok(())
    }

    /// Take a state, serialize it, deserialize it, restore it, free both.
    fn state_round_trip(&self) -> Result<(), String> {
        let b = &self.fmu.b;
        let mut st: fmi3FMUState = ptr::null_mut();
        // SAFETY: live instance; valid out-pointer holding NULL (a new state).
        let s = unsafe { f!(b, fmi3GetFMUState)(self.p, &mut st) };
        check(s, "fmi3GetFMUState")?;
        let mut size = 0usize;
        // SAFETY: `st` is a live state of this instance; valid out-pointer.
        let s = unsafe { f!(b, fmi3SerializedFMUStateSize)(self.p, st, &mut size) };
        check(s, "fmi3SerializedFMUStateSize")?;
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` holds `size` bytes.
        let s = unsafe { f!(b, fmi3SerializeFMUState)(self.p, st, buf.as_mut_ptr(), size) };
        check(s, "fmi3SerializeFMUState")?;
        let mut back: fmi3FMUState = ptr::null_mut();
        // SAFETY: `buf` holds `size` bytes; valid out-pointer holding NULL.
        let s = unsafe { f!(b, fmi3DeserializeFMUState)(self.p, buf.as_ptr(), size, &mut back) };
        check(s, "fmi3DeserializeFMUState")?;
        // SAFETY: `back` is a live state of this instance.
        let s = unsafe { f!(b, fmi3SetFMUState)(self.p, back) };
        check(s, "fmi3SetFMUState")?;
        // SAFETY: live states of this instance, each freed once.
        let s = unsafe { f!(b, fmi3FreeFMUState)(self.p, &mut st) };
        check(s, "fmi3FreeFMUState")?;
        // SAFETY: as above.
        let s = unsafe { f!(b, fmi3FreeFMUState)(self.p, &mut back) };
        check(s, "fmi3FreeFMUState")
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        // SAFETY: live instance, freed exactly once, here.
        unsafe {
            f!(self.fmu.b, fmi3Terminate)(self.p);
            f!(self.fmu.b, fmi3FreeInstance)(self.p);
        }
    }
}

/// Resident set size in KiB (/proc/self/statm, field 2, times the page size).
fn rss_kib() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    pages * 4 // x86_64 and aarch64 Linux here: 4 KiB pages
}

struct Fmus {
    ctrl: Fmu,
    plant: Fmu,
    reference: Fmu,
}

fn load_all() -> Result<Fmus, String> {
    Ok(Fmus {
        ctrl: Fmu::load("libkeso_asmc_fmu.so", &CONTROLLER)?,
        plant: Fmu::load("libeha_plant_fmu.so", &PLANT)?,
        reference: Fmu::load("libtrapezoid_reference_fmu.so", &REFERENCE)?,
    })
}

/// What one closed-loop run produced: the bits of u and x at every step, and its extremes.
#[derive(Debug, PartialEq)]
struct Run {
    trace: Vec<(u64, u64)>,
    max_e: f64,
    ks: (f64, f64),
    rss: (u64, u64),
}

/// The closed loop for `seconds`; `variant` scales the reference stroke (1 - 0.02 variant) so
/// that runs differ. `record`: keep the trace.
fn run_loop(f: &Fmus, seconds: f64, variant: u32, record: bool) -> Result<Run, String> {
    let (c, p, r) = (
        f.ctrl.instantiate("controller")?,
        f.plant.instantiate("plant")?,
        f.reference.instantiate("reference")?,
    );
    let stroke = [f.reference.vr("stroke")];
    let [s0] = r.get(&stroke)?;
    r.set(&stroke, &[s0 * (1.0 - 0.02 * f64::from(variant))])?;
    for i in [&c, &p, &r] {
        i.init(0.0)?;
    }
    let ref_out = [
        f.reference.vr("x_ref"),
        f.reference.vr("dx_ref"),
        f.reference.vr("ddx_ref"),
        f.reference.vr("dddx_ref"),
    ];
    let ctrl_in = [
        f.ctrl.vr("x_ref"),
        f.ctrl.vr("dx_ref"),
        f.ctrl.vr("ddx_ref"),
        f.ctrl.vr("dddx_ref"),
        f.ctrl.vr("y"),
    ];
    let [k_min, k_max, u_max] =
        c.get(&[f.ctrl.vr("k_min"), f.ctrl.vr("k_max"), f.ctrl.vr("u_max")])?;
    let ctrl_out = [f.ctrl.vr("u"), f.ctrl.vr("k_s")];
    let plant_y = [f.plant.vr("y"), f.plant.vr("x")];
    let plant_u = [f.plant.vr("u")];
    let steps = (seconds / TS).round() as u64;
    let per_second = (1.0 / TS).round() as u64;
    let mut run = Run {
        trace: Vec::new(),
        max_e: 0.0,
        ks: (f64::INFINITY, 0.0),
        rss: (0, 0),
    };
    for k in 0..steps {
        let t = k as f64 * TS;
        let [xr, dxr, ddxr, dddxr] = r.get(&ref_out)?;
        let [y, x] = p.get(&plant_y)?;
        c.set(&ctrl_in, &[xr, dxr, ddxr, dddxr, y])?;
        c.step(t, TS)?;
        let [u, ks] = c.get(&ctrl_out)?;
        if !u.is_finite() || u.abs() > u_max {
            return Err(format!("u = {u} at t = {t} (u_max = {u_max})"));
        }
        if !(k_min..=k_max).contains(&ks) {
            return Err(format!("k_s = {ks} at t = {t} outside [{k_min}, {k_max}]"));
        }
        run.ks = (run.ks.0.min(ks), run.ks.1.max(ks));
        p.set(&plant_u, &[u])?;
        p.step(t, TS)?;
        r.step(t, TS)?;
        if record {
            run.trace.push((u.to_bits(), x.to_bits()));
        }
        if k > 2 * per_second {
            run.max_e = run.max_e.max((x - xr).abs());
        }
        if (k + 1) % per_second == 0 {
            for i in [&c, &p, &r] {
                i.outputs_not_nan(t + TS)?;
                i.state_round_trip()?;
            }
            if k + 1 == per_second {
                run.rss.0 = rss_kib();
            }
        }
    }
    run.rss.1 = rss_kib();
    Ok(run)
}

fn closed_loop(seconds: f64) -> Result<(), String> {
    let f = load_all()?;
    let run = run_loop(&f, seconds, 0, false)?;
    let (rss_start, rss_end) = run.rss;
    println!(
        "closed loop: {seconds} s simulated ({} steps of each FMU), max |x - x_ref| after 2 s = {:.3} mm, \
         k_s in [{:.1}, {:.1}], RSS after 1 s = {rss_start} KiB, at the end = {rss_end} KiB",
        (seconds / TS).round(),
        run.max_e * 1e3,
        run.ks.0,
        run.ks.1,
    );
    let limit: u64 = std::env::var("RSS_GROWTH_LIMIT_KIB")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(u64::MAX);
    if rss_start > 0 && rss_end > rss_start.saturating_add(limit) {
        return Err(format!(
            "resident memory grew by {} KiB (limit {limit} KiB)",
            rss_end - rss_start
        ));
    }
    Ok(())
}

/// `n` closed loops (different strokes) one after another, then the same `n` on `n` threads
/// at once: every trace must be bit-for-bit the same.
fn threads(n: u32, seconds: f64) -> Result<(), String> {
    let f = load_all()?;
    let sequential: Vec<Run> = (0..n)
        .map(|i| run_loop(&f, seconds, i, true))
        .collect::<Result<_, _>>()?;
    let concurrent: Vec<Run> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|i| {
                let f = &f;
                s.spawn(move || run_loop(f, seconds, i, true))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|_| "a thread panicked".to_string())?)
            .collect::<Result<_, String>>()
    })?;
    for (i, (a, b)) in sequential.iter().zip(&concurrent).enumerate() {
        if a.trace != b.trace {
            let k = a.trace.iter().zip(&b.trace).position(|(x, y)| x != y);
            return Err(format!(
                "run {i}: concurrent trace differs from the sequential one at step {k:?}"
            ));
        }
    }
    let distinct = sequential
        .iter()
        .map(|r| r.trace.last().copied())
        .collect::<std::collections::HashSet<_>>()
        .len();
    if distinct as u32 != n {
        return Err(format!(
            "only {distinct} distinct runs of {n}: the variants do not differ"
        ));
    }
    println!(
        "threads: {n} closed loops of {seconds} s on {n} threads at once are bit-for-bit the runs done one after another ({} steps each)",
        sequential[0].trace.len()
    );
    Ok(())
}

fn cycles(n: u64) -> Result<(), String> {
    let f = load_all()?;
    for k in 0..n {
        for fmu in [&f.ctrl, &f.plant, &f.reference] {
            let i = fmu.instantiate(&format!("cycle {k}"))?;
            i.init(0.0)?;
            i.step(0.0, TS)?;
            i.state_round_trip()?;
            i.step(TS, TS)?;
        }
    }
    println!("cycles: {n} x 3 FMUs instantiated, initialized, stepped, state round trip, freed");
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: f64| args.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(d);
    let result = match args.first().map(String::as_str) {
        Some("closed-loop") => closed_loop(num(1, 5.0)),
        Some("cycles") => cycles(num(1, 1000.0) as u64),
        Some("threads") => threads(num(1, 16.0) as u32, num(2, 2.0)),
        _ => {
            Err("usage: fmu_harness closed-loop SECONDS | cycles N | threads N SECONDS".to_string())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu_harness: FAILED: {e}");
            ExitCode::FAILURE
        }
    }
}
