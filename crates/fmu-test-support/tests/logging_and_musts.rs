//! The "musts" of FMI 3.0 and FMI 2.0 about the logger, FMU states and callbacks, through
//! the C functions of both front ends (docs/src/developer/conformance.md, "Logging" and "FMU
//! states"):
//! - FMI 3.0 §2.3.1: with `loggingOn = fmi3False` "any logging is disabled and the
//!   logMessage callback function must not be called by the FMU"; logMessage "must only be
//!   called for log categories that were enabled" (fmi3SetDebugLogging, §2.3.1); the one
//!   exception is a failed instantiation (there is no instance to ask);
//! - `#` in a message is written `##` (both versions: `#<vr>#` names a variable);
//! - fmi3FreeFMUState / fmi2FreeFMUstate with a NULL pointer: "the call is ignored";
//! - FMI 2.0 §2.1.5: a NULL instanceName is refused "and functions->logger is called";
//!   stepFinished, when given, "must be called by the FMU after a completed communication
//!   step";
//! - a handled condition (a step other than Ts, the FMU state passed instead of a pointer to
//!   it) returns OK and is logged under `logHandledConditions` when that category is on.
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract

use std::ffi::{c_void, CString};
use std::ptr;

use fmi_export::fixture::Lag;
use fmi_export::model::{Causality, Model, VarType};
use fmu_test_support::abi::{Abi, Front, ERROR, FRONTS, OK};
use keso_asmc_fmu::KesoAsmcModel;

const HANDLED: &str = "logHandledConditions";

fn output_vr<M: Model>() -> u32 {
    M::info()
        .variables
        .iter()
        .find(|v| v.causality == Causality::Output && v.ty == VarType::Float64)
        .unwrap()
        .vr
}

fn ts_vr() -> u32 {
    KesoAsmcModel::info()
        .variables
        .iter()
        .find(|v| v.name == "Ts")
        .unwrap()
        .vr
}

/// Two calls that fail: a step before initialization and a set of an output.
fn provoke<M: Model>(a: &Abi<M>) {
    assert_eq!(a.step(0.0, 1e-3), ERROR, "a step in Instantiated");
    assert_eq!(a.set(output_vr::<M>(), 1.0), ERROR, "an output set");
}

fn keso_running(front: Front, logging_on: bool) -> Abi<KesoAsmcModel> {
    let a = Abi::<KesoAsmcModel>::with_logging(front, "k", logging_on, false);
    assert_eq!(a.enter_init(), OK);
    assert_eq!(a.exit_init(), OK);
    a
}

fn set_debug_logging<M: Model>(a: &Abi<M>, on: bool, categories: &[&std::ffi::CStr]) -> u32 {
    let cats: Vec<_> = categories.iter().map(|c| c.as_ptr()).collect();
    let p = if cats.is_empty() {
        ptr::null()
    } else {
        cats.as_ptr()
    };
    match a.front {
        Front::Fmi3 => unsafe { fmi_export::fmi3::set_debug_logging::<M>(a.p, on, cats.len(), p) },
        #[cfg(feature = "fmi2")]
        Front::Fmi2 => unsafe {
            fmi_export::fmi2::set_debug_logging::<M>(a.p, i32::from(on), cats.len(), p)
        },
    }
}

#[test]
fn with_logging_off_an_fmi3_instance_never_calls_log_message() {
    let a = Abi::<Lag>::with_logging(Front::Fmi3, "quiet", false, false);
    provoke(&a);
    assert_eq!(a.n_lines(), 0, "{:?}", a.lines_since(0));
    let k = keso_running(Front::Fmi3, false);
    assert_eq!(k.step(0.0, 2e-3), OK, "h = 2 Ts is handled");
    assert_eq!(k.n_lines(), 0, "{:?}", k.lines_since(0));
}

#[test]
fn after_set_debug_logging_false_for_all_categories_nothing_is_logged() {
    for &front in FRONTS {
        let a = Abi::<Lag>::with_logging(front, "quiet", true, false);
        assert_eq!(set_debug_logging(&a, false, &[]), OK);
        let n = a.n_lines();
        provoke(&a);
        assert_eq!(a.n_lines(), n, "{front:?}: {:?}", a.lines_since(n));
    }
}

#[test]
fn a_category_switched_off_is_not_logged_and_the_others_are() {
    for &front in FRONTS {
        let a = Abi::<Lag>::with_logging(front, "some", true, false);
        assert_eq!(set_debug_logging(&a, false, &[c"logStatusError"]), OK);
        let n = a.n_lines();
        provoke(&a);
        let raw = a.env.raw.borrow()[n..].to_vec();
        assert!(
            raw.iter()
                .all(|(s, c, _)| *s != ERROR && c != "logStatusError"),
            "{front:?}: {raw:?}"
        );
        assert!(
            raw.iter().any(|(_, c, _)| c == "logEvents"),
            "{front:?}: logEvents stays on: {raw:?}"
        );
    }
    // FMI 3.0: after all categories off, only the one switched on again is logged.
    let a = Abi::<Lag>::with_logging(Front::Fmi3, "one", false, false);
    assert_eq!(set_debug_logging(&a, true, &[c"logStatusError"]), OK);
    provoke(&a);
    let raw = a.env.raw.borrow().clone();
    assert_eq!(raw.len(), 2, "{raw:?}");
    assert!(raw
        .iter()
        .all(|(s, c, _)| *s == ERROR && c == "logStatusError"));
}

#[test]
fn a_failed_instantiation_is_logged_even_with_logging_off() {
    let env = Box::<fmu_test_support::abi::Env>::default();
    let envp = (&*env as *const fmu_test_support::abi::Env)
        .cast_mut()
        .cast::<c_void>();
    let name = CString::new("x").unwrap();
    let token = CString::new("{not-the-token}").unwrap();
    let p = unsafe {
        fmi_export::fmi3::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            false,
            false,
            ptr::null(),
            0,
            envp,
            Some(fmu_test_support::abi::log3),
            None,
        )
    };
    assert!(p.is_null());
    let lines = env.lines.borrow();
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].1.contains("instantiationToken"), "{lines:?}");
}

#[test]
fn a_hash_in_a_message_is_escaped_in_both_versions() {
    for &front in FRONTS {
        let a = Abi::<Lag>::with_logging(front, "a#1#b", true, false);
        let raw = a.env.raw.borrow().clone();
        assert!(
            raw.iter().any(|(_, _, m)| m.contains("`a##1##b`")),
            "{front:?}: {raw:?}"
        );
        assert!(
            raw.iter()
                .all(|(_, _, m)| !m.replace("##", "").contains('#')),
            "{front:?}: an unescaped #: {raw:?}"
        );
    }
}

#[test]
fn free_fmu_state_with_a_null_pointer_is_ignored() {
    for &front in FRONTS {
        let a = Abi::<Lag>::new(front);
        let s = match front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::free_fmu_state::<Lag>(a.p, ptr::null_mut()) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::free_fmu_state::<Lag>(a.p, ptr::null_mut()) },
        };
        assert_eq!(s, OK, "{front:?}: {:?}", a.lines_since(0));
        assert_eq!(a.enter_init(), OK, "{front:?}: the instance goes on");
    }
}

#[test]
fn a_step_other_than_ts_is_handled_ok_and_logged_when_its_category_is_on() {
    for &front in FRONTS {
        let k = keso_running(front, true);
        let n = k.n_lines();
        assert_eq!(k.step(0.0, 2e-3), OK, "{front:?}: {:?}", k.lines_since(n));
        let raw = k.env.raw.borrow()[n..].to_vec();
        let handled: Vec<_> = raw.iter().filter(|(_, c, _)| c == HANDLED).collect();
        assert_eq!(handled.len(), 1, "{front:?}: {raw:?}");
        assert_eq!(handled[0].0, OK);
        assert!(handled[0].2.contains("Ts = 0.001"), "{front:?}: {raw:?}");
        assert_eq!(k.get(ts_vr()), 1e-3);
    }
}

#[test]
fn the_fmu_state_itself_passed_to_free_is_handled_ok_and_logged() {
    for &front in FRONTS {
        let a = Abi::<Lag>::new(front);
        let mut s: *mut c_void = ptr::null_mut();
        let freed = match front {
            Front::Fmi3 => unsafe {
                use fmi_export::fmi3 as f;
                assert_eq!(f::get_fmu_state::<Lag>(a.p, &mut s), OK);
                f::free_fmu_state::<Lag>(a.p, s.cast())
            },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe {
                use fmi_export::fmi2 as f;
                assert_eq!(f::get_fmu_state::<Lag>(a.p, &mut s), OK);
                f::free_fmu_state::<Lag>(a.p, s.cast())
            },
        };
        assert_eq!(freed, OK, "{front:?}: {:?}", a.lines_since(0));
        let raw = a.env.raw.borrow().clone();
        assert!(
            raw.iter()
                .any(|(s, c, m)| *s == OK && c == HANDLED && m.contains("importer bug")),
            "{front:?}: {raw:?}"
        );
    }
}

#[cfg(feature = "fmi2")]
#[test]
fn fmi2_a_null_instance_name_is_refused_through_the_logger() {
    use fmi_export::fmi2 as f;
    let env = Box::<fmu_test_support::abi::Env>::default();
    let envp = (&*env as *const fmu_test_support::abi::Env)
        .cast_mut()
        .cast::<c_void>();
    let callbacks = fmu_test_support::abi::fmi2_callbacks(envp);
    let guid = CString::new(fmi_export::xml2::guid(Lag::info())).unwrap();
    let p = unsafe {
        f::instantiate::<Lag>(
            ptr::null(),
            f::sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            &callbacks,
            0,
            0,
        )
    };
    assert!(p.is_null());
    let lines = env.lines.borrow();
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0].0, ERROR);
    assert!(lines[0].1.contains("instanceName"), "{lines:?}");
}

#[cfg(feature = "fmi2")]
#[test]
fn fmi2_step_finished_is_called_after_every_completed_step_and_only_then() {
    let h = Lag::info().default_step_size.unwrap();
    let a = Abi::<Lag>::with_logging(Front::Fmi2, "async-aware", false, true);
    assert_eq!(a.enter_init(), OK);
    assert_eq!(a.exit_init(), OK);
    for k in 0..3 {
        assert_eq!(a.step(f64::from(k) * h, h), OK);
    }
    assert_eq!(*a.env.steps_finished.borrow(), vec![OK; 3]);
    assert_eq!(a.step(3.0 * h, 0.0), ERROR, "h = 0: no step");
    assert_eq!(a.env.steps_finished.borrow().len(), 3);
    // Without the callback (NULL, the usual case) nothing is called.
    let b = Abi::<Lag>::new(Front::Fmi2);
    assert_eq!(b.enter_init(), OK);
    assert_eq!(b.exit_init(), OK);
    assert_eq!(b.step(0.0, h), OK);
    assert!(b.env.steps_finished.borrow().is_empty());
}
