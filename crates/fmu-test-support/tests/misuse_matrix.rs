//! The misuse matrix (docs: "Bad input", issues 7 and 16): every exported function of both
//! front ends (the generic functions behind `export_fmi3!` / `export_fmi2!`), called in every
//! state of the state machine, with a valid call and the invalid arguments that apply to it
//! (NULL arrays, wrong counts, unknown value references, wrong types, a fixed parameter set in
//! Step Mode, an output set, step sizes 0, < 0, NaN, ±Inf, doStep at a wrong communication
//! point, the FMU state itself passed to free-FMU-state, resource locations that are no file
//! URI). Each call must give the status of the expectation table ([`only`], [`settable`]:
//! the standard's co-simulation state tables, FMI 3.0 §2.3 (common states) and §4.2
//! (co-simulation), FMI 2.0 §4.2.4; or the layer's documented behaviour where the standard
//! leaves it open, docs/src/developer/conformance.md), a non-OK status must come with a log line,
//! and the process must survive.
//!
//! The states (columns): Instantiated, Initialization Mode, Step Mode, Step Mode at
//! stopTime (every doStep would compute past it: Error, FMI 3.0 §2.3.2 / FMI 2.0 §2.1.6),
//! stepFailed (FMI 2.0 only: after a doStep returned Discard), the state after an Error
//! (FMI 3.0: Terminated, §2.3.1; FMI 2.0: error), Terminated, and Poisoned (after a Fatal). The
//! matrix it ran is printed (`cargo test --features fmi2 --test misuse_matrix -- --nocapture`)
//! and written to `target/misuse-matrix-fmi3.txt` / `-fmi2.txt`; every cell must be exercised.
//!
//! Models: the fixture of the generic layer (`fmi_export::fixture`, feature `fixture`:
//! it has a `panic` input, so the Poisoned column exists) with every row, and KesoAsmc with
//! the step, set and get rows (it cannot panic on purpose: no Poisoned column).
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract
#![allow(clippy::type_complexity)]

use fmu_test_support::abi as common_abi;

use fmi_export::fixture;

use std::collections::BTreeMap;
use std::fmt::Write as _;

use common_abi::{Abi, Front, ERROR, OK};
use fmi_export::model::{Causality, Model, Start, VarType, Variability, Variable};
use keso_asmc_fmu::KesoAsmcModel;

const WARNING: u32 = 1;
const DISCARD: u32 = 2;
const FATAL: u32 = 4;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum St {
    Instantiated,
    Init,
    Step,
    /// Step Mode at stopTime (startTime = stopTime = 0).
    AtStop,
    /// FMI 2.0 stepFailed (not reached through FMI 3.0: a Discard keeps Step Mode).
    StepFailed,
    /// After a call returned Error (a doStep with h = 0 in Step Mode).
    AfterError,
    Terminated,
    Poisoned,
}

const STATES: [St; 8] = [
    St::Instantiated,
    St::Init,
    St::Step,
    St::AtStop,
    St::StepFailed,
    St::AfterError,
    St::Terminated,
    St::Poisoned,
];

/// Does `front` reach `st` (FMI 3.0 has no stepFailed)?
fn reaches(front: Front, st: St) -> bool {
    !(front == Front::Fmi3 && st == St::StepFailed)
}

impl St {
    fn name(self, front: Front) -> &'static str {
        match (front, self) {
            (Front::Fmi3, St::Init) => "InitializationMode",
            (Front::Fmi3, St::Step) => "StepMode",
            #[cfg(feature = "fmi2")]
            (Front::Fmi2, St::Init) => "InitializationMode",
            #[cfg(feature = "fmi2")]
            (Front::Fmi2, St::Step) => "SlaveInitialized",
            (Front::Fmi3, St::AfterError) => "Terminated(Error)",
            #[cfg(feature = "fmi2")]
            (Front::Fmi2, St::AfterError) => "error",
            (_, St::AtStop) => "Step@stopTime",
            (_, St::StepFailed) => "stepFailed",
            (_, St::Instantiated) => "Instantiated",
            (_, St::Terminated) => "Terminated",
            (_, St::Poisoned) => "Poisoned",
        }
    }
}

fn status_name(s: u32) -> &'static str {
    match s {
        0 => "OK",
        1 => "W",
        2 => "D",
        3 => "E",
        4 => "F",
        _ => "?",
    }
}

/// OK in `states`, Error elsewhere (in Poisoned too: after a Fatal only free is allowed).
/// Step Mode at stopTime counts as Step Mode (only a doStep differs: [`strictly`]).
fn only(states: &'static [St]) -> Box<dyn Fn(St) -> u32> {
    Box::new(move |s| {
        let s = if s == St::AtStop { St::Step } else { s };
        if states.contains(&s) {
            OK
        } else {
            ERROR
        }
    })
}
/// OK in `states` only (Step Mode at stopTime is not Step Mode here).
fn strictly(states: &'static [St]) -> Box<dyn Fn(St) -> u32> {
    Box::new(move |s| if states.contains(&s) { OK } else { ERROR })
}
/// OK in every live state.
fn live() -> Box<dyn Fn(St) -> u32> {
    only(&[
        St::Instantiated,
        St::Init,
        St::Step,
        St::StepFailed,
        St::AfterError,
        St::Terminated,
    ])
}
/// `status` where `allowed` gives OK, Error elsewhere (a value the variable cannot take is a
/// Discard where the set is allowed; where it is not, the state check comes first).
fn where_ok(allowed: Box<dyn Fn(St) -> u32>, status: u32) -> Box<dyn Fn(St) -> u32> {
    Box::new(move |s| if allowed(s) == OK { status } else { ERROR })
}
/// Error everywhere.
fn never() -> Box<dyn Fn(St) -> u32> {
    only(&[])
}
/// `status` in every live state, Error when poisoned.
fn live_as(status: u32) -> Box<dyn Fn(St) -> u32> {
    Box::new(move |s| if s == St::Poisoned { ERROR } else { status })
}

/// The standard's rule (FMI 3.0 §2.3.2-§2.3.3 and §4.2, FMI 2.0 §4.2.4): when a variable
/// may be set (never in stepFailed, after an Error or in Terminated).
fn settable(v: &Variable) -> Box<dyn Fn(St) -> u32> {
    match (v.causality, v.variability) {
        (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => {
            only(&[St::Instantiated, St::Init, St::Step])
        }
        (Causality::Parameter, Variability::Fixed) => only(&[St::Instantiated, St::Init]),
        _ => never(),
    }
}

/// Variables of the model the cases use, found in its table (nothing hard-coded).
struct Vars {
    input: &'static Variable,
    output: &'static Variable,
    tunable: Option<&'static Variable>,
    fixed: Option<&'static Variable>,
    int: Option<&'static Variable>,
    int_set: Option<&'static Variable>,
    boolean: Option<&'static Variable>,
    unknown: u32,
    h: f64,
}

fn vars<M: Model>() -> Vars {
    let vs = M::info().variables;
    let find = |p: &dyn Fn(&Variable) -> bool| vs.iter().find(|v| p(v));
    let is_int = |v: &Variable| matches!(v.ty, VarType::Int64 | VarType::Enumeration);
    Vars {
        input: find(&|v| v.causality == Causality::Input && v.ty == VarType::Float64).unwrap(),
        output: find(&|v| v.causality == Causality::Output && v.ty == VarType::Float64).unwrap(),
        tunable: find(&|v| {
            v.causality == Causality::Parameter
                && v.variability == Variability::Tunable
                && v.ty == VarType::Float64
        }),
        fixed: find(&|v| {
            v.causality == Causality::Parameter
                && v.variability == Variability::Fixed
                && v.ty == VarType::Float64
        }),
        int: find(&|v| is_int(v)),
        int_set: find(&|v| {
            is_int(v) && matches!(v.causality, Causality::Parameter | Causality::Input)
        }),
        boolean: find(&|v| v.ty == VarType::Boolean && v.causality == Causality::Input),
        unknown: vs.iter().map(|v| v.vr).max().unwrap() + 1,
        h: M::info().default_step_size.unwrap_or(1e-3),
    }
}

fn start_f64(v: &Variable) -> f64 {
    match v.start {
        Some(Start::Float64(x)) => x,
        _ => 0.0,
    }
}
fn start_i64(v: &Variable) -> i64 {
    match v.start {
        Some(Start::Int64(x)) => x,
        _ => 0,
    }
}

type Call<M> = Box<dyn Fn(&mut Abi<M>) -> u32>;

struct Case<M: Model> {
    func: &'static str,
    what: String,
    /// Part of the step/set/get rows run on every model.
    core: bool,
    call: Call<M>,
    expect: Box<dyn Fn(St) -> u32>,
}

fn case<M: Model>(
    func: &'static str,
    what: impl Into<String>,
    core: bool,
    call: impl Fn(&mut Abi<M>) -> u32 + 'static,
    expect: Box<dyn Fn(St) -> u32>,
) -> Case<M> {
    Case {
        func,
        what: what.into(),
        core,
        call: Box::new(call),
        expect,
    }
}

fn terminate<M: Model>(a: &Abi<M>) -> u32 {
    match a.front {
        Front::Fmi3 => unsafe { fmi_export::fmi3::terminate::<M>(a.p) },
        #[cfg(feature = "fmi2")]
        Front::Fmi2 => unsafe { fmi_export::fmi2::terminate::<M>(a.p) },
    }
}

fn set_bool<M: Model>(a: &Abi<M>, vr: u32, x: bool) -> u32 {
    match a.front {
        Front::Fmi3 => unsafe { fmi_export::fmi3::set_boolean::<M>(a.p, &vr, 1, &x, 1) },
        #[cfg(feature = "fmi2")]
        Front::Fmi2 => {
            let x = i32::from(x);
            unsafe { fmi_export::fmi2::set_boolean::<M>(a.p, &vr, 1, &x) }
        }
    }
}

/// A fresh instance brought into `st` (None: the model cannot reach it).
fn reach<M: Model>(front: Front, st: St, h: f64) -> Option<Abi<M>> {
    let panic_vr = M::info()
        .variables
        .iter()
        .find(|v| v.name == "panic" && v.ty == VarType::Boolean)
        .map(|v| v.vr);
    if st == St::Poisoned && panic_vr.is_none() {
        return None;
    }
    if !reaches(front, st) {
        return None;
    }
    let a = Abi::<M>::new(front);
    if st == St::Instantiated {
        return Some(a);
    }
    if st == St::AtStop {
        // startTime = stopTime = 0: every doStep would compute past stopTime.
        assert_eq!(a.enter_init_until(0.0), OK, "{front:?}: enter init");
        assert!(a.exit_init() <= WARNING, "{front:?}: exit init");
        return Some(a);
    }
    assert!(a.enter_init() <= WARNING, "{front:?}: enter init");
    if st == St::Init {
        return Some(a);
    }
    assert!(a.exit_init() <= WARNING, "{front:?}: exit init");
    match st {
        St::Step => {}
        St::StepFailed => assert_eq!(a.step(0.0, 1e12), DISCARD, "{front:?}: a huge step"),
        St::AfterError => assert_eq!(a.step(0.0, 0.0), ERROR, "{front:?}: h = 0"),
        St::Terminated => assert_eq!(terminate(&a), OK),
        St::Poisoned => {
            assert_eq!(set_bool(&a, panic_vr.unwrap(), true), OK);
            assert_eq!(a.step(0.0, h), FATAL, "{front:?}: the fixture panics");
        }
        _ => unreachable!(),
    }
    Some(a)
}

/// Cells: function -> state -> statuses.
type Matrix = BTreeMap<(usize, &'static str), BTreeMap<St, Vec<u32>>>;

/// Run every case in every state the model reaches; panics on the first mismatch.
fn run<M: Model>(
    front: Front,
    cases: &[Case<M>],
    all_rows: bool,
    m: &mut Matrix,
    order: &mut Vec<&'static str>,
) -> usize {
    let h = vars::<M>().h;
    let mut n = 0;
    for st in STATES {
        for c in cases.iter().filter(|c| all_rows || c.core) {
            let Some(mut a) = reach::<M>(front, st, h) else {
                continue;
            };
            let before = a.n_lines();
            let got = (c.call)(&mut a);
            let want = (c.expect)(st);
            let model = M::info().model_name;
            assert_eq!(
                status_name(got),
                status_name(want),
                "{model} {front:?} {} ({}) in {:?}; log: {:?}",
                c.func,
                c.what,
                st,
                a.lines_since(before)
            );
            if got != OK {
                let lines = a.lines_since(before);
                assert!(
                    lines.iter().any(|(s, _)| *s == got),
                    "{model} {front:?} {} ({}) in {st:?}: status {} without a log line: {lines:?}",
                    c.func,
                    c.what,
                    status_name(got)
                );
            }
            if !order.contains(&c.func) {
                order.push(c.func);
            }
            let row = order.iter().position(|f| *f == c.func).unwrap();
            m.entry((row, c.func))
                .or_default()
                .entry(st)
                .or_default()
                .push(got);
            n += 1;
        }
    }
    n
}

fn render(front: Front, title: &str, m: &Matrix) -> String {
    let mut out = String::new();
    let w = m.keys().map(|(_, f)| f.len()).max().unwrap_or(8) + 2;
    let _ = writeln!(out, "{title}");
    let _ = write!(out, "{:w$}", "function \\ state");
    for st in STATES {
        let _ = write!(out, "| {:22}", st.name(front));
    }
    out.push('\n');
    let mut total = 0;
    for ((_, f), cells) in m {
        let _ = write!(out, "{f:w$}");
        for st in STATES {
            let cell = match cells.get(&st) {
                None => "-".to_string(),
                Some(v) => {
                    total += v.len();
                    let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
                    for s in v {
                        *counts.entry(*s).or_default() += 1;
                    }
                    let parts: Vec<String> = counts
                        .iter()
                        .map(|(s, k)| format!("{}{k}", status_name(*s)))
                        .collect();
                    format!("{}: {}", v.len(), parts.join(" "))
                }
            };
            let _ = write!(out, "| {cell:22}");
        }
        out.push('\n');
    }
    let _ = writeln!(out, "{} functions, {total} calls", m.len());
    out
}

fn write_out(name: &str, text: &str) {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target"));
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
    println!("{text}");
}

// ---------------------------------------------------------------------------------------------
// FMI 3.0
// ---------------------------------------------------------------------------------------------

#[cfg(feature = "fmi2")]
#[path = "misuse_matrix/cases2.rs"]
mod cases2;
#[path = "misuse_matrix/cases3.rs"]
mod cases3;

#[test]
fn misuse_matrix() {
    // The fixture's intended panics (the Poisoned column) are caught at the C ABI; keep
    // their messages out of the output, report any other panic as usual.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let text = info.payload().downcast_ref::<&str>().copied().unwrap_or("");
        if text != "fixture asked to panic" {
            default_hook(info);
        }
    }));
    let mut text = String::new();
    for (front, file) in common_abi::FRONTS.iter().map(|f| {
        (
            *f,
            match f {
                Front::Fmi3 => "misuse-matrix-fmi3.txt",
                #[cfg(feature = "fmi2")]
                Front::Fmi2 => "misuse-matrix-fmi2.txt",
            },
        )
    }) {
        let (fx, ka) = match front {
            Front::Fmi3 => (
                cases3::cases::<fixture::Lag>(),
                cases3::cases::<KesoAsmcModel>(),
            ),
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => (
                cases2::cases::<fixture::Lag>(),
                cases2::cases::<KesoAsmcModel>(),
            ),
        };
        let mut m1 = Matrix::new();
        let mut order = Vec::new();
        let n1 = run::<fixture::Lag>(front, &fx, true, &mut m1, &mut order);
        let mut m2 = Matrix::new();
        let mut order2 = Vec::new();
        let n2 = run::<KesoAsmcModel>(front, &ka, false, &mut m2, &mut order2);
        // Every cell exercised: each function in each state the front end reaches.
        for ((_, f), cells) in &m1 {
            for st in STATES.into_iter().filter(|&s| reaches(front, s)) {
                assert!(
                    cells.get(&st).is_some_and(|v| !v.is_empty()),
                    "{front:?} {f} not run in {st:?}"
                );
            }
        }
        for ((_, f), cells) in &m2 {
            for st in STATES
                .iter()
                .filter(|&&s| reaches(front, s) && s != St::Poisoned)
            {
                assert!(
                    cells.get(st).is_some_and(|v| !v.is_empty()),
                    "KesoAsmc {front:?} {f} not run in {st:?}"
                );
            }
        }
        // The hardening page quotes the size of each matrix: functions x states reached, calls.
        let states = |poisoned: bool| {
            STATES
                .into_iter()
                .filter(|&s| reaches(front, s) && (poisoned || s != St::Poisoned))
                .count()
        };
        let version = match front {
            Front::Fmi3 => "FMI 3.0",
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => "FMI 2.0",
        };
        fmu_test_support::assert_the_docs_state(
            "developer/hardening.md",
            &format!(
                "{version}: fixture {} functions x {} states, {n1} calls; KesoAsmc {} functions x {} states, {n2} calls",
                m1.len(),
                states(true),
                m2.len(),
                states(false)
            ),
        );
        text.clear();
        text.push_str(&render(
            front,
            &format!("{front:?} misuse matrix, fixture model Lag (generic layer): {n1} calls"),
            &m1,
        ));
        text.push('\n');
        text.push_str(&render(
            front,
            &format!("{front:?} misuse matrix, KesoAsmc (step/set/get rows): {n2} calls"),
            &m2,
        ));
        write_out(file, &text);
    }
}
