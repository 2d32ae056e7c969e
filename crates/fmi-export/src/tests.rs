//! The generic FMI 3.0 layer through its C-ABI functions, in process, on the `Lag` fixture
//! (y[k+1] = y[k] + alpha (K u[k] - y[k]), alpha = Ts/T = 0.1/1 by default).
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::ptr;

use super::fixture::{self, Lag};
use super::fmi3::{self as f, sys::*};
use super::model::Model;

const OK: fmi3Status = fmi3Status_fmi3OK;
const ERROR: fmi3Status = fmi3Status_fmi3Error;
const DISCARD: fmi3Status = fmi3Status_fmi3Discard;
const FATAL: fmi3Status = fmi3Status_fmi3Fatal;

#[derive(Default, Debug)]
struct Env {
    lines: RefCell<Vec<(fmi3Status, String, String)>>,
}

extern "C" fn logger(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    cat: fmi3String,
    msg: fmi3String,
) {
    assert!(!env.is_null(), "instanceEnvironment not passed back");
    assert!(!cat.is_null(), "NULL category");
    let env = unsafe { &*env.cast::<Env>() };
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    env.lines.borrow_mut().push((status, s(cat), s(msg)));
}

struct Fixture {
    env: Box<Env>,
    p: fmi3Instance,
}

impl Fixture {
    /// Logging on (FMI 3.0 logs nothing otherwise), `logEvents` off: the failures' lines only.
    fn new() -> Self {
        let x = Self::with_token(Lag::info().instantiation_token).expect("instantiated");
        let events = [c"logEvents".as_ptr()];
        assert_eq!(
            unsafe { f::set_debug_logging::<Lag>(x.p, false, 1, events.as_ptr()) },
            OK
        );
        x
    }

    fn with_token(token: &str) -> Result<Self, Box<Env>> {
        let env = Box::<Env>::default();
        let name = CString::new("lag").unwrap();
        let token = CString::new(token).unwrap();
        let p = unsafe {
            f::instantiate_co_simulation::<Lag>(
                name.as_ptr(),
                token.as_ptr(),
                ptr::null(),
                false,
                true,
                false,
                false,
                ptr::null(),
                0,
                (&*env as *const Env).cast_mut().cast(),
                Some(logger),
                None,
            )
        };
        if p.is_null() {
            Err(env)
        } else {
            Ok(Self { env, p })
        }
    }

    fn running() -> Self {
        let x = Self::new();
        assert_eq!(x.enter_init(0.0), OK);
        assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
        x
    }

    fn enter_init(&self, t0: f64) -> fmi3Status {
        unsafe { f::enter_initialization_mode::<Lag>(self.p, false, 0.0, t0, false, 0.0) }
    }

    fn step(&self, t: f64, h: f64) -> fmi3Status {
        let (mut a, mut b, mut c, mut last) = (true, true, true, -1.0);
        unsafe { f::do_step::<Lag>(self.p, t, h, false, &mut a, &mut b, &mut c, &mut last) }
    }

    fn set(&self, vr: u32, x: f64) -> fmi3Status {
        unsafe { f::set_float64::<Lag>(self.p, &vr, 1, &x, 1) }
    }

    fn get(&self, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(
            unsafe { f::get_float64::<Lag>(self.p, &vr, 1, &mut x, 1) },
            OK
        );
        x
    }

    /// fmi3Reset (after an Error, which leads to Terminated, FMI 3.0 §2.3.1).
    fn reset(&self) {
        assert_eq!(unsafe { f::reset::<Lag>(self.p) }, OK);
    }

    fn last_message(&self) -> String {
        self.env
            .lines
            .borrow()
            .last()
            .map(|l| l.2.clone())
            .unwrap_or_default()
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        unsafe { f::free_instance::<Lag>(self.p) };
    }
}

#[test]
fn version_is_3_0() {
    assert_eq!(
        unsafe { CStr::from_ptr(f::get_version()) }
            .to_str()
            .unwrap(),
        "3.0"
    );
}

#[test]
fn a_wrong_instantiation_token_is_refused_with_a_message() {
    let env = Fixture::with_token("{not-the-token}")
        .err()
        .expect("refused");
    let lines = env.lines.borrow();
    assert_eq!(lines.len(), 1);
    assert_eq!(lines[0].0, ERROR);
    assert_eq!(lines[0].1, "logStatusError");
    assert!(lines[0].2.contains("instantiationToken"), "{}", lines[0].2);
}

#[test]
fn instantiation_without_logger_or_with_null_name_does_not_crash() {
    let token = CString::new(Lag::info().instantiation_token).unwrap();
    let p = unsafe {
        f::instantiate_co_simulation::<Lag>(
            ptr::null(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            false,
            false,
            ptr::null(),
            0,
            ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(p.is_null());
    let name = CString::new("x").unwrap();
    let p = unsafe {
        f::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            true,
            false,
            false,
            ptr::null(),
            0,
            ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(!p.is_null());
    // An illegal call with no logger: an error status, nothing else.
    let (mut a, mut b, mut c, mut d) = (false, false, false, 0.0);
    assert_eq!(
        unsafe { f::do_step::<Lag>(p, 0.0, 0.1, false, &mut a, &mut b, &mut c, &mut d) },
        ERROR
    );
    unsafe { f::free_instance::<Lag>(p) };
}

#[test]
fn event_mode_is_refused_at_instantiation_because_the_fmu_has_none() {
    let token = CString::new(Lag::info().instantiation_token).unwrap();
    let name = CString::new("x").unwrap();
    let p = unsafe {
        f::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            true,
            false,
            ptr::null(),
            0,
            ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(p.is_null());
}

#[test]
fn model_exchange_and_scheduled_execution_instantiation_return_null() {
    let token = CString::new(Lag::info().instantiation_token).unwrap();
    let name = CString::new("x").unwrap();
    let env = Box::<Env>::default();
    let e = (&*env as *const Env).cast_mut().cast();
    let me = unsafe {
        f::instantiate_model_exchange::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            e,
            Some(logger),
        )
    };
    let se = unsafe {
        f::instantiate_scheduled_execution::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            e,
            Some(logger),
            None,
            None,
            None,
        )
    };
    assert!(me.is_null() && se.is_null());
    assert_eq!(env.lines.borrow().len(), 2);
}

#[test]
fn free_instance_of_null_does_nothing() {
    unsafe { f::free_instance::<Lag>(ptr::null_mut()) };
}

#[test]
fn every_function_given_a_null_instance_returns_error() {
    let (mut a, mut b, mut c, mut d) = (false, false, false, 0.0);
    let n = ptr::null_mut();
    unsafe {
        assert_eq!(
            f::enter_initialization_mode::<Lag>(n, false, 0.0, 0.0, false, 0.0),
            ERROR
        );
        assert_eq!(f::exit_initialization_mode::<Lag>(n), ERROR);
        assert_eq!(
            f::do_step::<Lag>(n, 0.0, 0.1, false, &mut a, &mut b, &mut c, &mut d),
            ERROR
        );
        assert_eq!(f::terminate::<Lag>(n), ERROR);
        assert_eq!(f::reset::<Lag>(n), ERROR);
        assert_eq!(f::get_fmu_state::<Lag>(n, ptr::null_mut()), ERROR);
        assert_eq!(f::set_debug_logging::<Lag>(n, true, 0, ptr::null()), ERROR);
    }
}

#[test]
fn the_lifecycle_runs_instantiated_initialization_step_terminated() {
    let x = Fixture::new();
    assert_eq!(x.set(fixture::vr::U, 1.0), OK);
    assert_eq!(x.enter_init(0.0), OK);
    assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
    assert_eq!(x.step(0.0, 0.1), OK);
    // One sample with alpha = 0.1, K = 1, u = 1: y = 0.1.
    assert_eq!(x.get(fixture::vr::Y), 0.1);
    assert_eq!(x.get(fixture::vr::TIME), 0.1);
    assert_eq!(unsafe { f::terminate::<Lag>(x.p) }, OK);
}

#[test]
fn calls_in_the_wrong_state_get_error_with_illegal_call_sequence_and_change_nothing() {
    let x = Fixture::new();
    type Case<'a> = (&'a str, Box<dyn Fn() -> fmi3Status + 'a>);
    let cases: Vec<Case> = vec![
        ("doStep before init", Box::new(|| x.step(0.0, 0.1))),
        (
            "exitInit before enterInit",
            Box::new(|| unsafe { f::exit_initialization_mode::<Lag>(x.p) }),
        ),
        (
            "terminate before init",
            Box::new(|| unsafe { f::terminate::<Lag>(x.p) }),
        ),
        (
            "enterStepMode without event mode",
            Box::new(|| unsafe { f::enter_step_mode::<Lag>(x.p) }),
        ),
        (
            "enterEventMode without eventModeUsed",
            Box::new(|| unsafe { f::enter_event_mode::<Lag>(x.p) }),
        ),
    ];
    for (what, call) in &cases {
        assert_eq!(call(), ERROR, "{what}");
        assert!(
            x.last_message().contains("illegal call sequence"),
            "{what}: {}",
            x.last_message()
        );
        // The Error took the instance to Terminated: a reset brings it back.
        x.reset();
    }
    assert_eq!(x.enter_init(0.0), OK);
    assert_eq!(x.enter_init(0.0), ERROR, "enterInit twice");
    x.reset();
    assert_eq!(x.enter_init(0.0), OK);
    assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
    assert_eq!(
        unsafe { f::exit_initialization_mode::<Lag>(x.p) },
        ERROR,
        "exitInit twice"
    );
    x.reset();
    assert_eq!(x.enter_init(0.0), OK);
    assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
    assert_eq!(
        x.set(fixture::vr::TS, 0.2),
        ERROR,
        "fixed parameter while running"
    );
    assert!(x.last_message().contains("illegal call sequence"));
    assert_eq!(
        x.get(fixture::vr::TS),
        0.1,
        "the refused set changed nothing (getters stay allowed in Terminated)"
    );
    assert_eq!(
        x.step(0.0, 0.1),
        ERROR,
        "doStep after an Error (Terminated)"
    );
    assert!(
        x.last_message().contains("not allowed in Terminated"),
        "{}",
        x.last_message()
    );
    x.reset();
    assert_eq!(x.enter_init(0.0), OK);
    assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
    assert_eq!(unsafe { f::terminate::<Lag>(x.p) }, OK);
    assert_eq!(x.step(0.0, 0.1), ERROR, "doStep after terminate");
    assert_eq!(x.set(fixture::vr::U, 1.0), ERROR, "set after terminate");
}

#[test]
fn outputs_and_calculated_parameters_cannot_be_set() {
    let x = Fixture::new();
    assert_eq!(x.set(fixture::vr::Y, 1.0), ERROR);
    assert_eq!(x.set(fixture::vr::ALPHA, 1.0), ERROR);
    assert_eq!(x.set(fixture::vr::TIME, 1.0), ERROR);
}

#[test]
fn null_arrays_and_wrong_counts_get_error() {
    let x = Fixture::new();
    let vr = fixture::vr::U;
    let v = 1.0;
    let mut out = [0.0; 2];
    unsafe {
        assert_eq!(f::set_float64::<Lag>(x.p, ptr::null(), 1, &v, 1), ERROR);
        x.reset();
        assert_eq!(f::set_float64::<Lag>(x.p, &vr, 1, ptr::null(), 1), ERROR);
        x.reset();
        assert_eq!(f::set_float64::<Lag>(x.p, &vr, 1, &v, 2), ERROR);
        assert!(x.last_message().contains("nValues"), "{}", x.last_message());
        x.reset();
        assert_eq!(
            f::get_float64::<Lag>(x.p, &vr, 1, out.as_mut_ptr(), 2),
            ERROR
        );
        x.reset();
        assert_eq!(
            f::get_float64::<Lag>(x.p, ptr::null(), 0, ptr::null_mut(), 0),
            OK
        );
        let (mut a, mut b, mut c) = (false, false, false);
        assert_eq!(x.enter_init(0.0), OK);
        assert_eq!(f::exit_initialization_mode::<Lag>(x.p), OK);
        assert_eq!(
            f::do_step::<Lag>(
                x.p,
                0.0,
                0.1,
                false,
                &mut a,
                &mut b,
                &mut c,
                ptr::null_mut()
            ),
            ERROR
        );
    }
}

#[test]
fn unknown_value_references_and_wrong_types_get_error_naming_them() {
    let x = Fixture::new();
    assert_eq!(x.set(999, 1.0), ERROR);
    assert!(x.last_message().contains("999"));
    let vr = fixture::vr::SAMPLES;
    let mut out = 0.0;
    assert_eq!(
        unsafe { f::get_float64::<Lag>(x.p, &vr, 1, &mut out, 1) },
        ERROR
    );
    assert!(x.last_message().contains("samples"), "{}", x.last_message());
    let mut i8out = 0i8;
    assert_eq!(
        unsafe { f::get_int8::<Lag>(x.p, &vr, 1, &mut i8out, 1) },
        ERROR
    );
    assert!(x.last_message().contains("Int8"), "{}", x.last_message());
}

#[test]
fn an_enumeration_value_that_is_no_item_is_refused() {
    let x = Fixture::new();
    let vr = fixture::vr::SIGN;
    // A value the variable cannot take: Discard (the previous value is kept).
    assert_eq!(unsafe { f::set_int64::<Lag>(x.p, &vr, 1, &3, 1) }, DISCARD);
    assert!(
        x.last_message().contains("enumeration"),
        "{}",
        x.last_message()
    );
    assert_eq!(unsafe { f::set_int64::<Lag>(x.p, &vr, 1, &2, 1) }, OK);
}

#[test]
fn parameter_below_its_minimum_or_non_finite_is_discarded_keeping_the_old_value() {
    let x = Fixture::new();
    // Out of [min, max]: Discard, the previous value is kept and the run may go on.
    assert_eq!(x.set(fixture::vr::T, 0.0), DISCARD);
    assert_eq!(x.get(fixture::vr::T), 1.0);
    assert_eq!(x.set(fixture::vr::T, 0.5), OK);
    // So is a non-finite parameter.
    assert_eq!(x.set(fixture::vr::K, f64::NAN), DISCARD);
    assert_eq!(x.get(fixture::vr::K), 1.0);
}

#[test]
fn a_tunable_parameter_set_while_running_takes_effect_at_the_next_step() {
    let x = Fixture::running();
    assert_eq!(x.set(fixture::vr::U, 1.0), OK);
    assert_eq!(x.set(fixture::vr::T, 0.5), OK);
    // The calculated parameter follows at once: alpha = Ts / T = 0.2.
    assert_eq!(x.get(fixture::vr::ALPHA), 0.2);
    assert_eq!(x.step(0.0, 0.1), OK);
    assert_eq!(x.get(fixture::vr::Y), 0.2);
}

#[test]
fn an_inconsistent_tunable_set_while_running_is_refused_at_the_set_keeping_the_old_value() {
    // Two identical runs; one is given T = 0.05 < Ts = 0.1 (alpha = 2) in Step Mode.
    let x = Fixture::running();
    let reference = Fixture::running();
    for f in [&x, &reference] {
        assert_eq!(f.set(fixture::vr::U, 1.0), OK);
        assert_eq!(f.step(0.0, 0.1), OK);
    }
    let lines_before = x.env.lines.borrow().len();
    // A Discard: the call did not go through and the FMU is as before (the run goes on).
    assert_eq!(x.set(fixture::vr::T, 0.05), DISCARD);
    let lines = x.env.lines.borrow()[lines_before..].to_vec();
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0].0, DISCARD);
    assert!(lines[0].2.contains("fmi3SetFloat64"), "{}", lines[0].2);
    assert!(lines[0].2.contains("`T`"), "{}", lines[0].2);
    // The previous value is kept, the calculated parameter too, and the run goes on as if
    // the set had not happened.
    assert_eq!(x.get(fixture::vr::T), 1.0);
    assert_eq!(x.get(fixture::vr::ALPHA), reference.get(fixture::vr::ALPHA));
    for k in 1..5 {
        let t = 0.1 * k as f64;
        assert_eq!(x.step(t, 0.1), OK);
        assert_eq!(reference.step(t, 0.1), OK);
        assert_eq!(
            x.get(fixture::vr::Y).to_bits(),
            reference.get(fixture::vr::Y).to_bits()
        );
    }
    // A consistent value is still accepted afterwards.
    assert_eq!(x.set(fixture::vr::T, 0.5), OK);
    assert_eq!(x.get(fixture::vr::ALPHA), 0.2);
}

#[test]
fn a_communication_point_that_does_not_match_the_fmu_time_is_refused() {
    let x = Fixture::running();
    assert_eq!(x.step(0.0, 0.1), OK);
    let mut s: fmi3FMUState = ptr::null_mut();
    assert_eq!(unsafe { f::get_fmu_state::<Lag>(x.p, &mut s) }, OK);
    assert_eq!(x.step(0.05, 0.1), ERROR);
    assert!(x.last_message().contains("currentCommunicationPoint"));
    // After the Error (Terminated) restoring an FMU state continues (FMI 3.0 §2.2.4).
    assert_eq!(unsafe { f::set_fmu_state::<Lag>(x.p, s) }, OK);
    // Within the tolerance (1e-9 relative) passes: 0.1 + 1e-12.
    assert_eq!(x.step(0.1 + 1e-12, 0.1), OK);
    assert_eq!(unsafe { f::get_fmu_state::<Lag>(x.p, &mut s) }, OK);
    for (h, what) in [
        (0.0, "zero step"),
        (-0.1, "negative step"),
        (f64::NAN, "NaN step"),
    ] {
        assert_eq!(x.step(0.2, h), ERROR, "{what}");
        assert_eq!(unsafe { f::set_fmu_state::<Lag>(x.p, s) }, OK);
    }
    assert_eq!(unsafe { f::free_fmu_state::<Lag>(x.p, &mut s) }, OK);
}

#[test]
fn a_panic_inside_a_call_becomes_fatal_with_a_log_line_and_poisons_the_instance() {
    let x = Fixture::running();
    let vr = fixture::vr::PANIC;
    assert_eq!(unsafe { f::set_boolean::<Lag>(x.p, &vr, 1, &true, 1) }, OK);
    assert_eq!(x.step(0.0, 0.1), FATAL);
    {
        let lines = x.env.lines.borrow();
        let last = lines.last().unwrap();
        assert_eq!((last.0, last.1.as_str()), (FATAL, "logStatusFatal"));
        assert!(last.2.contains("fixture asked to panic"), "{}", last.2);
    }
    assert_eq!(x.step(0.0, 0.1), ERROR);
    assert!(x.last_message().contains("fatal error"));
}

#[test]
fn reset_returns_to_the_start_values_and_an_identical_rerun() {
    let x = Fixture::new();
    let run = |x: &Fixture| {
        assert_eq!(x.set(fixture::vr::U, 2.0), OK);
        assert_eq!(x.enter_init(0.0), OK);
        assert_eq!(unsafe { f::exit_initialization_mode::<Lag>(x.p) }, OK);
        (0..10)
            .map(|k| {
                assert_eq!(x.step(k as f64 * 0.1, 0.1), OK);
                x.get(fixture::vr::Y).to_bits()
            })
            .collect::<Vec<_>>()
    };
    let first = run(&x);
    assert_eq!(unsafe { f::reset::<Lag>(x.p) }, OK);
    assert_eq!(x.get(fixture::vr::U), 0.0, "input back at its start value");
    assert_eq!(run(&x), first);
}

#[test]
fn two_instances_are_independent() {
    let a = Fixture::running();
    let b = Fixture::running();
    assert_eq!(a.set(fixture::vr::U, 1.0), OK);
    assert_eq!(b.set(fixture::vr::U, -1.0), OK);
    assert_eq!(a.step(0.0, 0.1), OK);
    assert_eq!(b.step(0.0, 0.1), OK);
    assert_eq!((a.get(fixture::vr::Y), b.get(fixture::vr::Y)), (0.1, -0.1));
}

fn serialize(x: &Fixture, s: fmi3FMUState) -> Vec<u8> {
    let mut n = 0usize;
    assert_eq!(
        unsafe { f::serialized_fmu_state_size::<Lag>(x.p, s, &mut n) },
        OK
    );
    let mut buf = vec![0u8; n];
    assert_eq!(
        unsafe { f::serialize_fmu_state::<Lag>(x.p, s, buf.as_mut_ptr(), n) },
        OK
    );
    buf
}

#[test]
fn get_set_and_serialized_fmu_states_continue_bit_for_bit() {
    let x = Fixture::running();
    assert_eq!(x.set(fixture::vr::U, 1.0), OK);
    assert_eq!(x.step(0.0, 0.1), OK);
    let mut s: fmi3FMUState = ptr::null_mut();
    assert_eq!(unsafe { f::get_fmu_state::<Lag>(x.p, &mut s) }, OK);
    let bytes = serialize(&x, s);
    let go = |x: &Fixture| {
        (1..6)
            .map(|k| {
                assert_eq!(x.step(k as f64 * 0.1, 0.1), OK);
                x.get(fixture::vr::Y).to_bits()
            })
            .collect::<Vec<_>>()
    };
    let reference = go(&x);
    assert_eq!(unsafe { f::set_fmu_state::<Lag>(x.p, s) }, OK);
    assert_eq!(go(&x), reference, "set FMU state");
    // Deserialize into another instance.
    let y = Fixture::new();
    let mut t: fmi3FMUState = ptr::null_mut();
    assert_eq!(
        unsafe { f::deserialize_fmu_state::<Lag>(y.p, bytes.as_ptr(), bytes.len(), &mut t) },
        OK
    );
    assert_eq!(unsafe { f::set_fmu_state::<Lag>(y.p, t) }, OK);
    assert_eq!(go(&y), reference, "deserialized FMU state");
    unsafe {
        assert_eq!(f::free_fmu_state::<Lag>(x.p, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(f::free_fmu_state::<Lag>(y.p, &mut t), OK);
        assert_eq!(
            f::free_fmu_state::<Lag>(y.p, &mut t),
            OK,
            "freeing NULL is fine"
        );
    }
}

#[test]
fn a_corrupted_or_truncated_serialized_state_gets_error() {
    let x = Fixture::running();
    let mut s: fmi3FMUState = ptr::null_mut();
    assert_eq!(unsafe { f::get_fmu_state::<Lag>(x.p, &mut s) }, OK);
    let bytes = serialize(&x, s);
    let mut t: fmi3FMUState = ptr::null_mut();
    let mut bad = bytes.clone();
    bad[bytes.len() / 2] ^= 1;
    assert_eq!(
        unsafe { f::deserialize_fmu_state::<Lag>(x.p, bad.as_ptr(), bad.len(), &mut t) },
        ERROR
    );
    assert!(
        x.last_message().contains("corrupted"),
        "{}",
        x.last_message()
    );
    // The FMU-state functions stay allowed in Terminated (after the Error).
    assert_eq!(
        unsafe { f::deserialize_fmu_state::<Lag>(x.p, bytes.as_ptr(), bytes.len() - 1, &mut t) },
        ERROR
    );
    assert_eq!(
        unsafe { f::deserialize_fmu_state::<Lag>(x.p, ptr::null(), 10, &mut t) },
        ERROR
    );
    assert!(t.is_null());
    let mut wrong = vec![0u8; 3];
    assert_eq!(
        unsafe { f::serialize_fmu_state::<Lag>(x.p, s, wrong.as_mut_ptr(), 3) },
        ERROR
    );
    unsafe { f::free_fmu_state::<Lag>(x.p, &mut s) };
}

#[test]
fn unsupported_functions_return_error_with_a_message() {
    let x = Fixture::running();
    assert_eq!(
        unsafe { f::unsupported::<Lag>(x.p, "fmi3SetTime", f::NO_ME) },
        ERROR
    );
    assert!(x.last_message().contains("fmi3SetTime is not supported"));
}

#[test]
fn set_debug_logging_turns_event_lines_on_and_refuses_unknown_categories() {
    let x = Fixture::new();
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        unsafe { f::set_debug_logging::<Lag>(x.p, true, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(x.enter_init(0.0), OK);
    assert!(x.env.lines.borrow().iter().any(|l| l.1 == "logEvents"));
    let bad = [c"nope".as_ptr()];
    assert_eq!(
        unsafe { f::set_debug_logging::<Lag>(x.p, true, 1, bad.as_ptr()) },
        ERROR
    );
    x.reset();
    let null = [ptr::null::<c_char>()];
    assert_eq!(
        unsafe { f::set_debug_logging::<Lag>(x.p, true, 1, null.as_ptr()) },
        ERROR
    );
}

/// The generated direct index (vr -> row) finds exactly what a search of the sorted table
/// finds, for every value reference up to past the largest; without an index (the generator
/// leaves it empty for sparse value references) the search gives the same.
#[test]
fn the_value_reference_index_agrees_with_a_search_of_the_table() {
    use super::model::ModelInfo;
    let info = Lag::info();
    assert!(
        !info.vr_index.is_empty(),
        "the fixture's value references are dense"
    );
    let searched = |vr: u32| {
        info.variables
            .binary_search_by_key(&vr, |v| v.vr)
            .ok()
            .map(|i| &info.variables[i])
    };
    let unindexed = ModelInfo {
        vr_index: &[],
        ..fixture::MODEL_INFO
    };
    let max = info.variables.iter().map(|v| v.vr).max().unwrap();
    for vr in (0..=max + 3).chain([u32::MAX - 1, u32::MAX]) {
        let want = searched(vr).map(|v| v.name);
        assert_eq!(info.variable(vr).map(|v| v.name), want, "vr {vr}");
        assert_eq!(unindexed.variable(vr).map(|v| v.name), want, "vr {vr}");
    }
}

#[test]
fn a_one_value_input_set_while_running_is_stored_and_still_refused_when_halted_or_poisoned() {
    // The one-input set of a running instance has its own fast path (ffi::try_set_input_float64):
    // it must store exactly what the checked path stores and refuse what it refuses.
    let x = Fixture::running();
    assert_eq!(x.set(fixture::vr::U, 2.0), OK);
    assert_eq!(x.get(fixture::vr::U), 2.0);
    assert_eq!(x.step(0.0, 0.1), OK);
    assert_eq!(x.get(fixture::vr::Y), 0.2, "alpha K u = 0.1 * 1 * 2");
    // An output through the same one-value call is still refused with the checked message.
    assert_eq!(x.set(fixture::vr::Y, 1.0), ERROR);
    assert!(x.last_message().contains("`y`"), "{}", x.last_message());
    // After an Error of doStep the instance is halted: the input set is refused, not stored.
    assert_eq!(x.step(0.05, 0.1), ERROR);
    assert_eq!(x.set(fixture::vr::U, 5.0), ERROR);
    assert!(
        x.last_message().contains("illegal call sequence"),
        "{}",
        x.last_message()
    );

    let y = Fixture::running();
    let vr = fixture::vr::PANIC;
    assert_eq!(unsafe { f::set_boolean::<Lag>(y.p, &vr, 1, &true, 1) }, OK);
    assert_eq!(y.step(0.0, 0.1), FATAL);
    assert_eq!(
        y.set(fixture::vr::U, 1.0),
        ERROR,
        "a poisoned instance takes no set"
    );
    assert!(
        y.last_message().contains("fatal error"),
        "{}",
        y.last_message()
    );
}

#[test]
fn a_one_value_get_while_running_reads_what_a_get_of_several_values_reads() {
    // The one-value get of a running instance has its own fast path (ffi::try_get_float64).
    let x = Fixture::running();
    assert_eq!(x.set(fixture::vr::U, 3.0), OK);
    assert_eq!(x.step(0.0, 0.1), OK);
    let vrs = [fixture::vr::TIME, fixture::vr::Y, fixture::vr::U];
    let mut many = [f64::NAN; 3];
    assert_eq!(
        unsafe { f::get_float64::<Lag>(x.p, vrs.as_ptr(), 3, many.as_mut_ptr(), 3) },
        OK
    );
    let one: Vec<f64> = vrs.iter().map(|&vr| x.get(vr)).collect();
    assert_eq!(one, many);
    assert_eq!(one, [0.1, 0.30000000000000004, 3.0], "time, alpha K u, u");
    // Unknown references and other types still get the checked path's error.
    let (vr, mut v) = (999u32, 0.0);
    assert_eq!(
        unsafe { f::get_float64::<Lag>(x.p, &vr, 1, &mut v, 1) },
        ERROR
    );
    assert!(x.last_message().contains("999"), "{}", x.last_message());
    let vr = fixture::vr::PANIC;
    assert_eq!(
        unsafe { f::get_float64::<Lag>(x.p, &vr, 1, &mut v, 1) },
        ERROR
    );
}
