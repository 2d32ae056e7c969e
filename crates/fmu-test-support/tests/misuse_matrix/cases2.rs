//! The FMI 2.0 rows.
use std::ffi::{c_void, CString};
use std::ptr;

use fmi_export::fmi2::{self as f, sys};
use fmi_export::model::{Model, VarType};

use super::common_abi::{fmi2_callbacks, Abi, Env};
use super::{
    case, live, never, only, settable, start_f64, start_i64, strictly, vars, where_ok, Case, St,
    DISCARD, ERROR, OK, WARNING,
};

/// FMI 2.0 §4.2.4: the getters are not allowed in instantiated (issue 16, point 3); in
/// stepFailed, error and terminated they are (values for debugging).
fn gettable() -> Box<dyn Fn(St) -> u32> {
    only(&[
        St::Init,
        St::Step,
        St::StepFailed,
        St::AfterError,
        St::Terminated,
    ])
}

/// The status functions: in stepComplete, stepFailed and terminated only (§4.2.4).
fn status_as(status: u32) -> Box<dyn Fn(St) -> u32> {
    where_ok(only(&[St::Step, St::StepFailed, St::Terminated]), status)
}

fn envp<M: Model>(a: &Abi<M>) -> *mut c_void {
    (&*a.env as *const Env).cast_mut().cast()
}

fn instantiate<M: Model>(a: &Abi<M>, ty: sys::fmi2Type, guid: &str) -> u32 {
    instantiate_at(a, ty, guid, None)
}

/// Instantiate with `location` as fmuResourceLocation: Error if NULL came back, Warning if an
/// instance came back with a warning, else OK.
fn instantiate_at<M: Model>(
    a: &Abi<M>,
    ty: sys::fmi2Type,
    guid: &str,
    location: Option<&str>,
) -> u32 {
    let name = CString::new("second").unwrap();
    let guid = CString::new(guid).unwrap();
    let location = location.map(|l| CString::new(l).unwrap());
    let lp = location.as_ref().map_or(ptr::null(), |l| l.as_ptr());
    let cb = fmi2_callbacks(envp(a));
    let before = a.n_lines();
    let p = unsafe { f::instantiate::<M>(name.as_ptr(), ty, guid.as_ptr(), lp, &cb, 0, 0) };
    if p.is_null() {
        ERROR
    } else {
        unsafe { f::free_instance::<M>(p) };
        if a.lines_since(before).iter().any(|(s, _)| *s == WARNING) {
            WARNING
        } else {
            OK
        }
    }
}

pub fn cases<M: Model>() -> Vec<Case<M>> {
    let v = vars::<M>();
    let mut c: Vec<Case<M>> = Vec::new();
    let (inp, out, unknown, h) = (v.input.vr, v.output.vr, v.unknown, v.h);
    let guid = fmi_export::xml2::guid(M::info());

    c.push(case(
        "fmi2GetVersion",
        "valid",
        false,
        |_| {
            let s = unsafe { std::ffi::CStr::from_ptr(f::get_version()) };
            if s.to_bytes() == b"2.0" {
                OK
            } else {
                ERROR
            }
        },
        Box::new(|_| OK),
    ));
    c.push(case(
        "fmi2GetTypesPlatform",
        "valid",
        false,
        |_| {
            let s = unsafe { std::ffi::CStr::from_ptr(f::get_types_platform()) };
            if s.to_bytes() == b"default" {
                OK
            } else {
                ERROR
            }
        },
        Box::new(|_| OK),
    ));
    c.push(case(
        "fmi2SetDebugLogging",
        "on, all categories",
        false,
        |a| unsafe { f::set_debug_logging::<M>(a.p, 1, 0, ptr::null()) },
        live(),
    ));
    c.push(case(
        "fmi2SetDebugLogging",
        "NULL categories, n = 1",
        false,
        |a| unsafe { f::set_debug_logging::<M>(a.p, 1, 1, ptr::null()) },
        never(),
    ));
    let g = guid.clone();
    c.push(case(
        "fmi2Instantiate",
        "valid",
        false,
        move |a| instantiate(a, sys::fmi2Type_fmi2CoSimulation, &g),
        Box::new(|_| OK),
    ));
    c.push(case(
        "fmi2Instantiate",
        "wrong GUID",
        false,
        |a| instantiate(a, sys::fmi2Type_fmi2CoSimulation, "{not-the-guid}"),
        Box::new(|_| ERROR),
    ));
    let g = guid.clone();
    c.push(case(
        "fmi2Instantiate",
        "fmi2ModelExchange",
        false,
        move |a| instantiate(a, sys::fmi2Type_fmi2ModelExchange, &g),
        Box::new(|_| ERROR),
    ));
    // Issue 16, point 2: any URI scheme is allowed by FMI 2.0 (§2.1.5); sloppy importers pass
    // plain paths or `file://C:/...`. These FMUs read no resources: a warning, an instance.
    for (what, location, status) in [
        ("file:///tmp (a file URI)", "file:///tmp/resources", OK),
        ("file://localhost/tmp", "file://localhost/tmp/resources", OK),
        ("https URI", "https://example.org/fmu/resources/", WARNING),
        ("ftp URI", "ftp://example.org/resources", WARNING),
        ("a plain path", "/tmp/resources", WARNING),
        (
            "file://C:/ (sloppy Windows)",
            "file://C:/fmu/resources",
            WARNING,
        ),
    ] {
        let g = guid.clone();
        c.push(case(
            "fmi2Instantiate",
            what,
            false,
            move |a| instantiate_at(a, sys::fmi2Type_fmi2CoSimulation, &g, Some(location)),
            Box::new(move |_| status),
        ));
    }
    c.push(case(
        "fmi2FreeInstance",
        "valid (allowed after a Fatal too)",
        false,
        |a| {
            unsafe { f::free_instance::<M>(a.p) };
            a.p = ptr::null_mut();
            OK
        },
        Box::new(|_| OK),
    ));

    c.push(case(
        "fmi2SetupExperiment",
        "valid",
        false,
        |a| unsafe { f::setup_experiment::<M>(a.p, 0, 0.0, 0.0, 0, 0.0) },
        only(&[St::Instantiated]),
    ));
    c.push(case(
        "fmi2SetupExperiment",
        "startTime NaN",
        false,
        |a| unsafe { f::setup_experiment::<M>(a.p, 0, 0.0, f64::NAN, 0, 0.0) },
        never(),
    ));
    c.push(case(
        "fmi2SetupExperiment",
        "stopTime < startTime",
        false,
        |a| unsafe { f::setup_experiment::<M>(a.p, 0, 0.0, 1.0, 1, 0.5) },
        never(),
    ));
    // Without fmi2SetupExperiment: a warning saying so (documented), else the state rule.
    c.push(case(
        "fmi2EnterInitializationMode",
        "valid, no fmi2SetupExperiment",
        false,
        |a| unsafe { f::enter_initialization_mode::<M>(a.p) },
        Box::new(|s| {
            if s == St::Instantiated {
                WARNING
            } else {
                ERROR
            }
        }),
    ));
    c.push(case(
        "fmi2ExitInitializationMode",
        "valid",
        false,
        |a| unsafe { f::exit_initialization_mode::<M>(a.p) },
        only(&[St::Init]),
    ));
    c.push(case(
        "fmi2Terminate",
        "valid",
        false,
        |a| unsafe { f::terminate::<M>(a.p) },
        only(&[St::Step, St::StepFailed]),
    ));
    c.push(case(
        "fmi2Reset",
        "valid",
        false,
        |a| unsafe { f::reset::<M>(a.p) },
        live(),
    ));

    c.push(case(
        "fmi2DoStep",
        "valid",
        true,
        move |a| unsafe { f::do_step::<M>(a.p, 0.0, h, 0) },
        strictly(&[St::Step]),
    ));
    for (what, t, hh) in [
        ("h = 0", 0.0, 0.0),
        ("h < 0", 0.0, -h),
        ("h NaN", 0.0, f64::NAN),
        ("h +Inf", 0.0, f64::INFINITY),
        ("t ahead of the FMU's time", h, h),
        ("t behind the FMU's time", -h, h),
        ("t NaN", f64::NAN, h),
    ] {
        c.push(case(
            "fmi2DoStep",
            what,
            true,
            move |a| unsafe { f::do_step::<M>(a.p, t, hh, 0) },
            never(),
        ));
    }

    c.push(case(
        "fmi2GetReal",
        "an output",
        true,
        move |a| {
            let mut x = 0.0;
            unsafe { f::get_real::<M>(a.p, &out, 1, &mut x) }
        },
        gettable(),
    ));
    c.push(case(
        "fmi2GetReal",
        "0 value references, NULL arrays",
        true,
        |a| unsafe { f::get_real::<M>(a.p, ptr::null(), 0, ptr::null_mut()) },
        live(),
    ));
    c.push(case(
        "fmi2GetReal",
        "NULL vr",
        true,
        |a| {
            let mut x = 0.0;
            unsafe { f::get_real::<M>(a.p, ptr::null(), 1, &mut x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2GetReal",
        "NULL value",
        true,
        move |a| unsafe { f::get_real::<M>(a.p, &out, 1, ptr::null_mut()) },
        never(),
    ));
    c.push(case(
        "fmi2GetReal",
        "unknown value reference",
        true,
        move |a| {
            let mut x = 0.0;
            unsafe { f::get_real::<M>(a.p, &unknown, 1, &mut x) }
        },
        never(),
    ));
    let x_in = start_f64(v.input);
    c.push(case(
        "fmi2SetReal",
        "an input",
        true,
        move |a| unsafe { f::set_real::<M>(a.p, &inp, 1, &x_in) },
        settable(v.input),
    ));
    c.push(case(
        "fmi2SetReal",
        "an output",
        true,
        move |a| {
            let x = 0.0;
            unsafe { f::set_real::<M>(a.p, &out, 1, &x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetReal",
        "NULL vr",
        true,
        |a| {
            let x = 0.0;
            unsafe { f::set_real::<M>(a.p, ptr::null(), 1, &x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetReal",
        "NULL value",
        true,
        move |a| unsafe { f::set_real::<M>(a.p, &inp, 1, ptr::null()) },
        never(),
    ));
    c.push(case(
        "fmi2SetReal",
        "unknown value reference",
        true,
        move |a| {
            let x = 0.0;
            unsafe { f::set_real::<M>(a.p, &unknown, 1, &x) }
        },
        never(),
    ));
    if let Some(p) = v.tunable {
        let (vr, x) = (p.vr, start_f64(p));
        c.push(case(
            "fmi2SetReal",
            "a tunable parameter",
            true,
            move |a| unsafe { f::set_real::<M>(a.p, &vr, 1, &x) },
            settable(p),
        ));
        c.push(case(
            "fmi2SetReal",
            "a parameter = NaN",
            true,
            move |a| {
                let x = f64::NAN;
                unsafe { f::set_real::<M>(a.p, &vr, 1, &x) }
            },
            where_ok(settable(p), DISCARD),
        ));
    }
    if let Some(p) = v.fixed {
        let (vr, x) = (p.vr, start_f64(p));
        c.push(case(
            "fmi2SetReal",
            "a fixed parameter",
            true,
            move |a| unsafe { f::set_real::<M>(a.p, &vr, 1, &x) },
            settable(p),
        ));
    }
    // FMI 2.0: an enumeration is an Integer, an Int64 an Integer of its low 32 bits.
    if let Some(i) = v.int.filter(|i| i.ty == VarType::Int64) {
        let vr = i.vr;
        c.push(case(
            "fmi2GetInteger",
            "an Int64 variable (its low 32 bits)",
            false,
            move |a| {
                let mut x = 0;
                unsafe { f::get_integer::<M>(a.p, &vr, 1, &mut x) }
            },
            gettable(),
        ));
    }
    if let Some(i) = v.int_set.filter(|i| i.ty == VarType::Enumeration) {
        let vr = i.vr;
        c.push(case(
            "fmi2GetInteger",
            "an integer variable",
            true,
            move |a| {
                let mut x = 0;
                unsafe { f::get_integer::<M>(a.p, &vr, 1, &mut x) }
            },
            gettable(),
        ));
        c.push(case(
            "fmi2SetReal",
            "a variable of another type",
            true,
            move |a| {
                let x = 0.0;
                unsafe { f::set_real::<M>(a.p, &vr, 1, &x) }
            },
            never(),
        ));
    }
    c.push(case(
        "fmi2GetInteger",
        "a Real variable",
        true,
        move |a| {
            let mut x = 0;
            unsafe { f::get_integer::<M>(a.p, &out, 1, &mut x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2GetInteger",
        "unknown value reference",
        true,
        move |a| {
            let mut x = 0;
            unsafe { f::get_integer::<M>(a.p, &unknown, 1, &mut x) }
        },
        never(),
    ));
    if let Some(i) = v.int_set.filter(|i| i.ty == VarType::Enumeration) {
        let (vr, x) = (i.vr, start_i64(i) as i32);
        c.push(case(
            "fmi2SetInteger",
            "a settable integer",
            true,
            move |a| unsafe { f::set_integer::<M>(a.p, &vr, 1, &x) },
            settable(i),
        ));
        if i.declared_type.is_some() {
            c.push(case(
                "fmi2SetInteger",
                "not an enumeration item",
                true,
                move |a| {
                    let x = i32::MIN;
                    unsafe { f::set_integer::<M>(a.p, &vr, 1, &x) }
                },
                where_ok(settable(i), DISCARD),
            ));
        }
    }
    c.push(case(
        "fmi2SetInteger",
        "unknown value reference",
        true,
        move |a| {
            let x = 0;
            unsafe { f::set_integer::<M>(a.p, &unknown, 1, &x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetInteger",
        "NULL value",
        true,
        move |a| unsafe { f::set_integer::<M>(a.p, &unknown, 1, ptr::null()) },
        never(),
    ));
    if let Some(b) = v.boolean {
        let vr = b.vr;
        c.push(case(
            "fmi2GetBoolean",
            "a Boolean variable",
            true,
            move |a| {
                let mut x = 0;
                unsafe { f::get_boolean::<M>(a.p, &vr, 1, &mut x) }
            },
            gettable(),
        ));
        c.push(case(
            "fmi2SetBoolean",
            "a Boolean input = false",
            true,
            move |a| {
                let x = 0;
                unsafe { f::set_boolean::<M>(a.p, &vr, 1, &x) }
            },
            settable(b),
        ));
    }
    c.push(case(
        "fmi2GetBoolean",
        "unknown value reference",
        true,
        move |a| {
            let mut x = 0;
            unsafe { f::get_boolean::<M>(a.p, &unknown, 1, &mut x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetBoolean",
        "a Real variable",
        true,
        move |a| {
            let x = 0;
            unsafe { f::set_boolean::<M>(a.p, &out, 1, &x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetBoolean",
        "NULL value",
        true,
        move |a| unsafe { f::set_boolean::<M>(a.p, &inp, 1, ptr::null()) },
        never(),
    ));
    c.push(case(
        "fmi2GetString",
        "0 value references",
        false,
        |a| unsafe { f::get_string::<M>(a.p, ptr::null(), 0, ptr::null_mut()) },
        live(),
    ));
    c.push(case(
        "fmi2GetString",
        "a Real variable",
        false,
        move |a| {
            let mut x = ptr::null();
            unsafe { f::get_string::<M>(a.p, &out, 1, &mut x) }
        },
        never(),
    ));
    c.push(case(
        "fmi2SetString",
        "0 value references",
        false,
        |a| unsafe { f::set_string::<M>(a.p, ptr::null(), 0, ptr::null()) },
        live(),
    ));
    c.push(case(
        "fmi2SetString",
        "a Real variable",
        false,
        move |a| {
            let s = c"x".as_ptr();
            unsafe { f::set_string::<M>(a.p, &out, 1, &s) }
        },
        never(),
    ));

    fn take<M: Model>(a: &Abi<M>) -> *mut c_void {
        let mut s = ptr::null_mut();
        unsafe { f::get_fmu_state::<M>(a.p, &mut s) };
        s
    }
    fn drop_state<M: Model>(a: &Abi<M>, mut s: *mut c_void) {
        if !s.is_null() {
            assert_eq!(unsafe { f::free_fmu_state::<M>(a.p, &mut s) }, OK);
        }
    }
    c.push(case(
        "fmi2GetFMUstate",
        "valid",
        false,
        |a| {
            let mut s = ptr::null_mut();
            let r = unsafe { f::get_fmu_state::<M>(a.p, &mut s) };
            drop_state(a, s);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi2GetFMUstate",
        "NULL FMUstate",
        false,
        |a| unsafe { f::get_fmu_state::<M>(a.p, ptr::null_mut()) },
        never(),
    ));
    c.push(case(
        "fmi2SetFMUstate",
        "its own state",
        false,
        |a| {
            let s = take(a);
            let r = unsafe { f::set_fmu_state::<M>(a.p, s) };
            drop_state(a, s);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi2SetFMUstate",
        "NULL",
        false,
        |a| unsafe { f::set_fmu_state::<M>(a.p, ptr::null_mut()) },
        never(),
    ));
    // fmusim (Reference FMUs before #682, --final-fmu-state-file) passes the state itself
    // instead of a pointer to it. Recognised as a live state of the instance before anything
    // is read through it: freed, OK with a logHandledConditions line, no crash.
    c.push(case(
        "fmi2FreeFMUstate",
        "the FMU state itself (fmusim bug)",
        false,
        |a| {
            let s = take(a);
            unsafe { f::free_fmu_state::<M>(a.p, s.cast()) }
        },
        live(),
    ));
    // A pointer to a variable holding something that is no state of this instance.
    c.push(case(
        "fmi2FreeFMUstate",
        "*FMUState is no state of this instance",
        false,
        |a| {
            let mut x = 0u64;
            let mut s: *mut c_void = (&mut x as *mut u64).cast();
            unsafe { f::free_fmu_state::<M>(a.p, &mut s) }
        },
        never(),
    ));
    c.push(case(
        "fmi2FreeFMUstate",
        "its own state",
        false,
        |a| {
            let mut s = take(a);
            unsafe { f::free_fmu_state::<M>(a.p, &mut s) }
        },
        live(),
    ));
    c.push(case(
        "fmi2FreeFMUstate",
        "FMUstate NULL (ignored)",
        false,
        |a| unsafe { f::free_fmu_state::<M>(a.p, ptr::null_mut()) },
        live(),
    ));
    c.push(case(
        "fmi2SerializedFMUstateSize",
        "its own state",
        false,
        |a| {
            let s = take(a);
            let mut n = 0;
            let r = unsafe { f::serialized_fmu_state_size::<M>(a.p, s, &mut n) };
            drop_state(a, s);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi2SerializedFMUstateSize",
        "NULL size",
        false,
        |a| {
            let s = take(a);
            let r = unsafe { f::serialized_fmu_state_size::<M>(a.p, s, ptr::null_mut()) };
            drop_state(a, s);
            r
        },
        never(),
    ));
    c.push(case(
        "fmi2SerializeFMUstate",
        "buffer too small",
        false,
        |a| {
            let s = take(a);
            let mut buf = [0u8; 4];
            let r = unsafe { f::serialize_fmu_state::<M>(a.p, s, buf.as_mut_ptr().cast(), 4) };
            drop_state(a, s);
            r
        },
        never(),
    ));
    c.push(case(
        "fmi2SerializeFMUstate",
        "its own state, right size",
        false,
        |a| {
            let s = take(a);
            let mut n = 0;
            unsafe { f::serialized_fmu_state_size::<M>(a.p, s, &mut n) };
            let mut buf = vec![0u8; n];
            let r = unsafe { f::serialize_fmu_state::<M>(a.p, s, buf.as_mut_ptr().cast(), n) };
            drop_state(a, s);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi2DeSerializeFMUstate",
        "garbage bytes",
        false,
        |a| {
            let buf = [0x5au8; 64];
            let mut t = ptr::null_mut();
            unsafe { f::deserialize_fmu_state::<M>(a.p, buf.as_ptr().cast(), buf.len(), &mut t) }
        },
        never(),
    ));

    c.push(case(
        "fmi2GetStatus",
        "fmi2DoStepStatus (nothing pending)",
        false,
        |a| unsafe { f::no_status::<M>(a.p, "fmi2GetStatus") },
        status_as(DISCARD),
    ));
    c.push(case(
        "fmi2GetIntegerStatus",
        "any kind (none has an Integer)",
        false,
        |a| unsafe { f::no_status::<M>(a.p, "fmi2GetIntegerStatus") },
        status_as(DISCARD),
    ));
    c.push(case(
        "fmi2GetStringStatus",
        "fmi2PendingStatus (nothing pending)",
        false,
        |a| unsafe { f::no_status::<M>(a.p, "fmi2GetStringStatus") },
        status_as(DISCARD),
    ));
    c.push(case(
        "fmi2GetRealStatus",
        "fmi2LastSuccessfulTime",
        false,
        |a| {
            let mut x = 0.0;
            unsafe {
                f::get_real_status::<M>(a.p, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut x)
            }
        },
        status_as(OK),
    ));
    c.push(case(
        "fmi2GetRealStatus",
        "fmi2Terminated (no Real value)",
        false,
        |a| {
            let mut x = 0.0;
            unsafe { f::get_real_status::<M>(a.p, sys::fmi2StatusKind_fmi2Terminated, &mut x) }
        },
        status_as(DISCARD),
    ));
    c.push(case(
        "fmi2GetRealStatus",
        "NULL value",
        false,
        |a| unsafe {
            f::get_real_status::<M>(
                a.p,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                ptr::null_mut(),
            )
        },
        never(),
    ));
    c.push(case(
        "fmi2GetBooleanStatus",
        "fmi2Terminated",
        false,
        |a| {
            let mut x = 0;
            unsafe { f::get_boolean_status::<M>(a.p, sys::fmi2StatusKind_fmi2Terminated, &mut x) }
        },
        status_as(OK),
    ));
    c.push(case(
        "fmi2GetBooleanStatus",
        "fmi2LastSuccessfulTime (no Boolean value)",
        false,
        |a| {
            let mut x = 0;
            unsafe {
                f::get_boolean_status::<M>(a.p, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut x)
            }
        },
        status_as(DISCARD),
    ));

    for name in [
        "fmi2GetDirectionalDerivative",
        "fmi2EnterEventMode",
        "fmi2NewDiscreteStates",
        "fmi2EnterContinuousTimeMode",
        "fmi2CompletedIntegratorStep",
        "fmi2SetTime",
        "fmi2SetContinuousStates",
        "fmi2GetDerivatives",
        "fmi2GetEventIndicators",
        "fmi2GetContinuousStates",
        "fmi2GetNominalsOfContinuousStates",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2CancelStep",
    ] {
        c.push(case(
            name,
            "any arguments (not supported)",
            false,
            move |a| unsafe { f::unsupported::<M>(a.p, name, "not supported by this FMU") },
            never(),
        ));
    }
    c
}
