//! The FMI 3.0 rows.
use std::ffi::{c_void, CString};
use std::ptr;

use fmi_export::fmi3 as f;
use fmi_export::model::Model;

use super::common_abi::{log3, Abi};
use super::{
    case, live, live_as, never, only, settable, start_f64, start_i64, strictly, vars, where_ok,
    Case, St, DISCARD, ERROR, OK,
};

fn envp<M: Model>(a: &Abi<M>) -> *mut c_void {
    (&*a.env as *const super::common_abi::Env).cast_mut().cast()
}

/// Instantiate (Co-Simulation) with the instance's logger; OK if an instance came back.
fn instantiate<M: Model>(a: &Abi<M>, token: &str, event_mode: bool) -> u32 {
    let name = CString::new("second").unwrap();
    let token = CString::new(token).unwrap();
    let p = unsafe {
        f::instantiate_co_simulation::<M>(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            event_mode,
            false,
            ptr::null(),
            0,
            envp(a),
            Some(log3),
            None,
        )
    };
    if p.is_null() {
        ERROR
    } else {
        unsafe { f::free_instance::<M>(p) };
        OK
    }
}

macro_rules! no_such_type {
    ($v:ident, $c:ident, $g:ident, $s:ident, $gn:literal, $sn:literal, $t:ty) => {{
        let wrong = $v.output.vr;
        let unknown = $v.unknown;
        $c.push(case(
            $gn,
            "0 value references",
            false,
            |a| unsafe { f::$g::<M>(a.p, ptr::null(), 0, ptr::null_mut::<$t>(), 0) },
            live(),
        ));
        $c.push(case(
            $gn,
            "variable of another type",
            false,
            move |a| {
                let mut x = <$t>::default();
                unsafe { f::$g::<M>(a.p, &wrong, 1, &mut x, 1) }
            },
            never(),
        ));
        $c.push(case(
            $gn,
            "unknown value reference",
            false,
            move |a| {
                let mut x = <$t>::default();
                unsafe { f::$g::<M>(a.p, &unknown, 1, &mut x, 1) }
            },
            never(),
        ));
        $c.push(case(
            $gn,
            "nValues != nValueReferences",
            false,
            move |a| {
                let mut x = <$t>::default();
                unsafe { f::$g::<M>(a.p, &wrong, 1, &mut x, 2) }
            },
            never(),
        ));
        $c.push(case(
            $gn,
            "NULL valueReferences",
            false,
            |a| unsafe { f::$g::<M>(a.p, ptr::null(), 1, ptr::null_mut::<$t>(), 1) },
            never(),
        ));
        $c.push(case(
            $sn,
            "0 value references",
            false,
            |a| unsafe { f::$s::<M>(a.p, ptr::null(), 0, ptr::null::<$t>(), 0) },
            live(),
        ));
        $c.push(case(
            $sn,
            "variable of another type",
            false,
            move |a| {
                let x = <$t>::default();
                unsafe { f::$s::<M>(a.p, &wrong, 1, &x, 1) }
            },
            never(),
        ));
        $c.push(case(
            $sn,
            "unknown value reference",
            false,
            move |a| {
                let x = <$t>::default();
                unsafe { f::$s::<M>(a.p, &unknown, 1, &x, 1) }
            },
            never(),
        ));
        $c.push(case(
            $sn,
            "nValues != nValueReferences",
            false,
            move |a| {
                let x = <$t>::default();
                unsafe { f::$s::<M>(a.p, &wrong, 1, &x, 0) }
            },
            never(),
        ));
        $c.push(case(
            $sn,
            "NULL valueReferences",
            false,
            |a| unsafe { f::$s::<M>(a.p, ptr::null(), 1, ptr::null::<$t>(), 1) },
            never(),
        ));
    }};
}

fn do_step<M: Model>(a: &Abi<M>, t: f64, h: f64, null_out: bool) -> u32 {
    let (mut e, mut te, mut er, mut last) = (false, false, false, 0.0);
    let ep: *mut bool = if null_out { ptr::null_mut() } else { &mut e };
    unsafe { f::do_step::<M>(a.p, t, h, false, ep, &mut te, &mut er, &mut last) }
}

pub fn cases<M: Model>() -> Vec<Case<M>> {
    let v = vars::<M>();
    let mut c: Vec<Case<M>> = Vec::new();
    let (inp, out, unknown, h) = (v.input.vr, v.output.vr, v.unknown, v.h);

    // Version, logging, instantiation, free.
    c.push(case(
        "fmi3GetVersion",
        "valid",
        false,
        |_| {
            let s = unsafe { std::ffi::CStr::from_ptr(f::get_version()) };
            if s.to_bytes() == b"3.0" {
                OK
            } else {
                ERROR
            }
        },
        Box::new(|_| OK),
    ));
    c.push(case(
        "fmi3SetDebugLogging",
        "on, all categories",
        false,
        |a| unsafe { f::set_debug_logging::<M>(a.p, true, 0, ptr::null()) },
        live(),
    ));
    c.push(case(
        "fmi3SetDebugLogging",
        "NULL categories, n = 1",
        false,
        |a| unsafe { f::set_debug_logging::<M>(a.p, true, 1, ptr::null()) },
        never(),
    ));
    c.push(case(
        "fmi3SetDebugLogging",
        "unknown category",
        false,
        |a| {
            let cat = CString::new("noSuchCategory").unwrap();
            let cats = [cat.as_ptr()];
            unsafe { f::set_debug_logging::<M>(a.p, true, 1, cats.as_ptr()) }
        },
        never(),
    ));
    let token = M::info().instantiation_token;
    c.push(case(
        "fmi3InstantiateCoSimulation",
        "valid",
        false,
        move |a| instantiate(a, token, false),
        Box::new(|_| OK),
    ));
    c.push(case(
        "fmi3InstantiateCoSimulation",
        "wrong instantiationToken",
        false,
        |a| instantiate(a, "{not-the-token}", false),
        Box::new(|_| ERROR),
    ));
    c.push(case(
        "fmi3InstantiateCoSimulation",
        "eventModeUsed without Event Mode",
        false,
        move |a| instantiate(a, token, true),
        Box::new(|_| ERROR),
    ));
    c.push(case(
        "fmi3InstantiateModelExchange",
        "valid arguments",
        false,
        move |a| {
            let name = CString::new("me").unwrap();
            let tok = CString::new(token).unwrap();
            let p = unsafe {
                f::instantiate_model_exchange::<M>(
                    name.as_ptr(),
                    tok.as_ptr(),
                    ptr::null(),
                    false,
                    false,
                    envp(a),
                    Some(log3),
                )
            };
            if p.is_null() {
                ERROR
            } else {
                OK
            }
        },
        Box::new(|_| ERROR),
    ));
    c.push(case(
        "fmi3InstantiateScheduledExecution",
        "valid arguments",
        false,
        move |a| {
            let name = CString::new("se").unwrap();
            let tok = CString::new(token).unwrap();
            let p = unsafe {
                f::instantiate_scheduled_execution::<M>(
                    name.as_ptr(),
                    tok.as_ptr(),
                    ptr::null(),
                    false,
                    false,
                    envp(a),
                    Some(log3),
                    None,
                    None,
                    None,
                )
            };
            if p.is_null() {
                ERROR
            } else {
                OK
            }
        },
        Box::new(|_| ERROR),
    ));
    c.push(case(
        "fmi3FreeInstance",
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
        "fmi3FreeInstance",
        "NULL (ignored)",
        false,
        |_| {
            unsafe { f::free_instance::<M>(ptr::null_mut()) };
            OK
        },
        Box::new(|_| OK),
    ));

    // Lifecycle.
    c.push(case(
        "fmi3EnterInitializationMode",
        "valid",
        false,
        |a| unsafe { f::enter_initialization_mode::<M>(a.p, false, 0.0, 0.0, false, 0.0) },
        only(&[St::Instantiated]),
    ));
    c.push(case(
        "fmi3EnterInitializationMode",
        "startTime NaN",
        false,
        |a| unsafe { f::enter_initialization_mode::<M>(a.p, false, 0.0, f64::NAN, false, 0.0) },
        never(),
    ));
    c.push(case(
        "fmi3EnterInitializationMode",
        "stopTime < startTime",
        false,
        |a| unsafe { f::enter_initialization_mode::<M>(a.p, false, 0.0, 1.0, true, 0.5) },
        never(),
    ));
    c.push(case(
        "fmi3EnterInitializationMode",
        "tolerance <= 0",
        false,
        |a| unsafe { f::enter_initialization_mode::<M>(a.p, true, -1.0, 0.0, false, 0.0) },
        never(),
    ));
    c.push(case(
        "fmi3ExitInitializationMode",
        "valid",
        false,
        |a| unsafe { f::exit_initialization_mode::<M>(a.p) },
        only(&[St::Init]),
    ));
    c.push(case(
        "fmi3EnterEventMode",
        "valid (no Event Mode)",
        false,
        |a| unsafe { f::enter_event_mode::<M>(a.p) },
        never(),
    ));
    c.push(case(
        "fmi3EnterStepMode",
        "valid (no Event Mode)",
        false,
        |a| unsafe { f::enter_step_mode::<M>(a.p) },
        never(),
    ));
    c.push(case(
        "fmi3Terminate",
        "valid",
        false,
        |a| unsafe { f::terminate::<M>(a.p) },
        only(&[St::Step]),
    ));
    c.push(case(
        "fmi3Reset",
        "valid",
        false,
        |a| unsafe { f::reset::<M>(a.p) },
        live(),
    ));

    // doStep.
    c.push(case(
        "fmi3DoStep",
        "valid",
        true,
        move |a| do_step(a, 0.0, h, false),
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
            "fmi3DoStep",
            what,
            true,
            move |a| do_step(a, t, hh, false),
            never(),
        ));
    }
    c.push(case(
        "fmi3DoStep",
        "NULL eventHandlingNeeded",
        true,
        move |a| do_step(a, 0.0, h, true),
        never(),
    ));

    // Float64.
    c.push(case(
        "fmi3GetFloat64",
        "an output",
        true,
        move |a| {
            let mut x = 0.0;
            unsafe { f::get_float64::<M>(a.p, &out, 1, &mut x, 1) }
        },
        live(),
    ));
    c.push(case(
        "fmi3GetFloat64",
        "0 value references, NULL arrays",
        true,
        |a| unsafe { f::get_float64::<M>(a.p, ptr::null(), 0, ptr::null_mut(), 0) },
        live(),
    ));
    c.push(case(
        "fmi3GetFloat64",
        "NULL valueReferences",
        true,
        |a| {
            let mut x = 0.0;
            unsafe { f::get_float64::<M>(a.p, ptr::null(), 1, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetFloat64",
        "NULL values",
        true,
        move |a| unsafe { f::get_float64::<M>(a.p, &out, 1, ptr::null_mut(), 1) },
        never(),
    ));
    c.push(case(
        "fmi3GetFloat64",
        "nValues != nValueReferences",
        true,
        move |a| {
            let mut x = [0.0; 2];
            unsafe { f::get_float64::<M>(a.p, &out, 1, x.as_mut_ptr(), 2) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetFloat64",
        "unknown value reference",
        true,
        move |a| {
            let mut x = 0.0;
            unsafe { f::get_float64::<M>(a.p, &unknown, 1, &mut x, 1) }
        },
        never(),
    ));
    let x_in = start_f64(v.input);
    c.push(case(
        "fmi3SetFloat64",
        "an input",
        true,
        move |a| unsafe { f::set_float64::<M>(a.p, &inp, 1, &x_in, 1) },
        settable(v.input),
    ));
    c.push(case(
        "fmi3SetFloat64",
        "an output",
        true,
        move |a| {
            let x = 0.0;
            unsafe { f::set_float64::<M>(a.p, &out, 1, &x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetFloat64",
        "NULL valueReferences",
        true,
        |a| {
            let x = 0.0;
            unsafe { f::set_float64::<M>(a.p, ptr::null(), 1, &x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetFloat64",
        "NULL values",
        true,
        move |a| unsafe { f::set_float64::<M>(a.p, &inp, 1, ptr::null(), 1) },
        never(),
    ));
    c.push(case(
        "fmi3SetFloat64",
        "nValues != nValueReferences",
        true,
        move |a| {
            let x = [0.0; 2];
            unsafe { f::set_float64::<M>(a.p, &inp, 1, x.as_ptr(), 2) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetFloat64",
        "unknown value reference",
        true,
        move |a| {
            let x = 0.0;
            unsafe { f::set_float64::<M>(a.p, &unknown, 1, &x, 1) }
        },
        never(),
    ));
    if let Some(p) = v.tunable {
        let (vr, x) = (p.vr, start_f64(p));
        c.push(case(
            "fmi3SetFloat64",
            "a tunable parameter",
            true,
            move |a| unsafe { f::set_float64::<M>(a.p, &vr, 1, &x, 1) },
            settable(p),
        ));
        c.push(case(
            "fmi3SetFloat64",
            "a parameter = NaN",
            true,
            move |a| {
                let x = f64::NAN;
                unsafe { f::set_float64::<M>(a.p, &vr, 1, &x, 1) }
            },
            where_ok(settable(p), DISCARD),
        ));
    }
    if let Some(p) = v.fixed {
        let (vr, x) = (p.vr, start_f64(p));
        c.push(case(
            "fmi3SetFloat64",
            "a fixed parameter",
            true,
            move |a| unsafe { f::set_float64::<M>(a.p, &vr, 1, &x, 1) },
            settable(p),
        ));
    }
    if let Some(i) = v.int {
        let vr = i.vr;
        c.push(case(
            "fmi3SetFloat64",
            "a variable of another type",
            true,
            move |a| {
                let x = 0.0;
                unsafe { f::set_float64::<M>(a.p, &vr, 1, &x, 1) }
            },
            never(),
        ));
        c.push(case(
            "fmi3GetInt64",
            "an integer variable",
            true,
            move |a| {
                let mut x = 0;
                unsafe { f::get_int64::<M>(a.p, &vr, 1, &mut x, 1) }
            },
            live(),
        ));
    }
    // Int64, Boolean.
    c.push(case(
        "fmi3GetInt64",
        "a Float64 variable",
        true,
        move |a| {
            let mut x = 0;
            unsafe { f::get_int64::<M>(a.p, &out, 1, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetInt64",
        "NULL values",
        true,
        move |a| unsafe { f::get_int64::<M>(a.p, &out, 1, ptr::null_mut(), 1) },
        never(),
    ));
    c.push(case(
        "fmi3GetInt64",
        "unknown value reference",
        true,
        move |a| {
            let mut x = 0;
            unsafe { f::get_int64::<M>(a.p, &unknown, 1, &mut x, 1) }
        },
        never(),
    ));
    if let Some(i) = v.int_set {
        let (vr, x) = (i.vr, start_i64(i));
        c.push(case(
            "fmi3SetInt64",
            "a settable integer",
            true,
            move |a| unsafe { f::set_int64::<M>(a.p, &vr, 1, &x, 1) },
            settable(i),
        ));
        c.push(case(
            "fmi3SetInt64",
            "nValues != nValueReferences",
            true,
            move |a| unsafe { f::set_int64::<M>(a.p, &vr, 1, &x, 0) },
            never(),
        ));
        if i.declared_type.is_some() {
            c.push(case(
                "fmi3SetInt64",
                "not an enumeration item",
                true,
                move |a| {
                    let x = i64::MIN;
                    unsafe { f::set_int64::<M>(a.p, &vr, 1, &x, 1) }
                },
                where_ok(settable(i), DISCARD),
            ));
        }
    }
    c.push(case(
        "fmi3SetInt64",
        "unknown value reference",
        true,
        move |a| {
            let x = 0;
            unsafe { f::set_int64::<M>(a.p, &unknown, 1, &x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetInt64",
        "NULL values",
        true,
        move |a| unsafe { f::set_int64::<M>(a.p, &unknown, 1, ptr::null(), 1) },
        never(),
    ));
    if let Some(b) = v.boolean {
        let vr = b.vr;
        c.push(case(
            "fmi3GetBoolean",
            "a Boolean variable",
            true,
            move |a| {
                let mut x = false;
                unsafe { f::get_boolean::<M>(a.p, &vr, 1, &mut x, 1) }
            },
            live(),
        ));
        c.push(case(
            "fmi3SetBoolean",
            "a Boolean input = false",
            true,
            move |a| {
                let x = false;
                unsafe { f::set_boolean::<M>(a.p, &vr, 1, &x, 1) }
            },
            settable(b),
        ));
        c.push(case(
            "fmi3SetBoolean",
            "nValues != nValueReferences",
            true,
            move |a| {
                let x = false;
                unsafe { f::set_boolean::<M>(a.p, &vr, 1, &x, 2) }
            },
            never(),
        ));
    }
    c.push(case(
        "fmi3GetBoolean",
        "unknown value reference",
        true,
        move |a| {
            let mut x = false;
            unsafe { f::get_boolean::<M>(a.p, &unknown, 1, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetBoolean",
        "NULL valueReferences",
        true,
        |a| {
            let mut x = false;
            unsafe { f::get_boolean::<M>(a.p, ptr::null(), 1, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetBoolean",
        "a Float64 variable",
        true,
        move |a| {
            let x = false;
            unsafe { f::set_boolean::<M>(a.p, &out, 1, &x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetBoolean",
        "NULL values",
        true,
        move |a| unsafe { f::set_boolean::<M>(a.p, &inp, 1, ptr::null(), 1) },
        never(),
    ));

    // Types no variable has.
    no_such_type!(
        v,
        c,
        get_float32,
        set_float32,
        "fmi3GetFloat32",
        "fmi3SetFloat32",
        f32
    );
    no_such_type!(v, c, get_int8, set_int8, "fmi3GetInt8", "fmi3SetInt8", i8);
    no_such_type!(
        v,
        c,
        get_uint8,
        set_uint8,
        "fmi3GetUInt8",
        "fmi3SetUInt8",
        u8
    );
    no_such_type!(
        v,
        c,
        get_int16,
        set_int16,
        "fmi3GetInt16",
        "fmi3SetInt16",
        i16
    );
    no_such_type!(
        v,
        c,
        get_uint16,
        set_uint16,
        "fmi3GetUInt16",
        "fmi3SetUInt16",
        u16
    );
    no_such_type!(
        v,
        c,
        get_int32,
        set_int32,
        "fmi3GetInt32",
        "fmi3SetInt32",
        i32
    );
    no_such_type!(
        v,
        c,
        get_uint32,
        set_uint32,
        "fmi3GetUInt32",
        "fmi3SetUInt32",
        u32
    );
    no_such_type!(
        v,
        c,
        get_uint64,
        set_uint64,
        "fmi3GetUInt64",
        "fmi3SetUInt64",
        u64
    );
    c.push(case(
        "fmi3GetString",
        "0 value references",
        false,
        |a| unsafe { f::get_string::<M>(a.p, ptr::null(), 0, ptr::null_mut(), 0) },
        live(),
    ));
    c.push(case(
        "fmi3GetString",
        "variable of another type",
        false,
        move |a| {
            let mut x = ptr::null();
            unsafe { f::get_string::<M>(a.p, &out, 1, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetString",
        "0 value references",
        false,
        |a| unsafe { f::set_string::<M>(a.p, ptr::null(), 0, ptr::null(), 0) },
        live(),
    ));
    c.push(case(
        "fmi3SetString",
        "variable of another type",
        false,
        move |a| {
            let s = c"x".as_ptr();
            unsafe { f::set_string::<M>(a.p, &out, 1, &s, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetBinary",
        "0 value references",
        false,
        |a| unsafe { f::get_binary::<M>(a.p, ptr::null(), 0, ptr::null_mut(), ptr::null_mut(), 0) },
        live(),
    ));
    c.push(case(
        "fmi3GetBinary",
        "variable of another type",
        false,
        move |a| {
            let (mut n, mut x) = (0usize, ptr::null());
            unsafe { f::get_binary::<M>(a.p, &out, 1, &mut n, &mut x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetBinary",
        "0 value references",
        false,
        |a| unsafe { f::set_binary::<M>(a.p, ptr::null(), 0, ptr::null(), ptr::null(), 0) },
        live(),
    ));
    c.push(case(
        "fmi3SetBinary",
        "unknown value reference",
        false,
        move |a| {
            let (n, x) = (0usize, ptr::null());
            unsafe { f::set_binary::<M>(a.p, &unknown, 1, &n, &x, 1) }
        },
        never(),
    ));
    c.push(case(
        "fmi3GetClock",
        "0 value references",
        false,
        |a| unsafe { f::get_clock::<M>(a.p, ptr::null(), 0, ptr::null_mut()) },
        live(),
    ));
    c.push(case(
        "fmi3GetClock",
        "variable of another type",
        false,
        move |a| {
            let mut x = false;
            unsafe { f::get_clock::<M>(a.p, &out, 1, &mut x) }
        },
        never(),
    ));
    c.push(case(
        "fmi3SetClock",
        "0 value references",
        false,
        |a| unsafe { f::set_clock::<M>(a.p, ptr::null(), 0, ptr::null()) },
        live(),
    ));
    c.push(case(
        "fmi3SetClock",
        "unknown value reference",
        false,
        move |a| {
            let x = true;
            unsafe { f::set_clock::<M>(a.p, &unknown, 1, &x) }
        },
        never(),
    ));

    // FMU states.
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
        "fmi3GetFMUState",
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
        "fmi3GetFMUState",
        "NULL FMUState",
        false,
        |a| unsafe { f::get_fmu_state::<M>(a.p, ptr::null_mut()) },
        never(),
    ));
    c.push(case(
        "fmi3SetFMUState",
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
        "fmi3SetFMUState",
        "NULL",
        false,
        |a| unsafe { f::set_fmu_state::<M>(a.p, ptr::null_mut()) },
        never(),
    ));
    // fmusim (Reference FMUs before #682, --final-fmu-state-file) passes the state itself
    // instead of a pointer to it. Recognised as a live state of the instance before anything
    // is read through it: freed, OK with a logHandledConditions line, no crash.
    c.push(case(
        "fmi3FreeFMUState",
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
        "fmi3FreeFMUState",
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
        "fmi3FreeFMUState",
        "its own state",
        false,
        |a| {
            let mut s = take(a);
            unsafe { f::free_fmu_state::<M>(a.p, &mut s) }
        },
        live(),
    ));
    c.push(case(
        "fmi3FreeFMUState",
        "*FMUState NULL (ignored)",
        false,
        |a| {
            let mut s = ptr::null_mut();
            unsafe { f::free_fmu_state::<M>(a.p, &mut s) }
        },
        live(),
    ));
    c.push(case(
        "fmi3FreeFMUState",
        "FMUState NULL (ignored)",
        false,
        |a| unsafe { f::free_fmu_state::<M>(a.p, ptr::null_mut()) },
        live(),
    ));
    c.push(case(
        "fmi3SerializedFMUStateSize",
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
        "fmi3SerializedFMUStateSize",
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
        "fmi3SerializeFMUState",
        "its own state, right size",
        false,
        |a| {
            let s = take(a);
            let mut n = 0;
            unsafe { f::serialized_fmu_state_size::<M>(a.p, s, &mut n) };
            let mut buf = vec![0u8; n];
            let r = unsafe { f::serialize_fmu_state::<M>(a.p, s, buf.as_mut_ptr(), n) };
            drop_state(a, s);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi3SerializeFMUState",
        "buffer too small",
        false,
        |a| {
            let s = take(a);
            let mut buf = [0u8; 4];
            let r = unsafe { f::serialize_fmu_state::<M>(a.p, s, buf.as_mut_ptr(), 4) };
            drop_state(a, s);
            r
        },
        never(),
    ));
    c.push(case(
        "fmi3DeserializeFMUState",
        "its own serialized state",
        false,
        |a| {
            let s = take(a);
            let mut n = 0;
            unsafe { f::serialized_fmu_state_size::<M>(a.p, s, &mut n) };
            let mut buf = vec![0u8; n];
            unsafe { f::serialize_fmu_state::<M>(a.p, s, buf.as_mut_ptr(), n) };
            drop_state(a, s);
            let mut t = ptr::null_mut();
            let r = unsafe { f::deserialize_fmu_state::<M>(a.p, buf.as_ptr(), n, &mut t) };
            drop_state(a, t);
            r
        },
        live(),
    ));
    c.push(case(
        "fmi3DeserializeFMUState",
        "garbage bytes",
        false,
        |a| {
            let buf = [0xa5u8; 64];
            let mut t = ptr::null_mut();
            unsafe { f::deserialize_fmu_state::<M>(a.p, buf.as_ptr(), buf.len(), &mut t) }
        },
        never(),
    ));
    c.push(case(
        "fmi3DeserializeFMUState",
        "NULL bytes, size 8",
        false,
        |a| {
            let mut t = ptr::null_mut();
            unsafe { f::deserialize_fmu_state::<M>(a.p, ptr::null(), 8, &mut t) }
        },
        never(),
    ));

    // Functions the FMU does not support: Error with a message in every state.
    for name in [
        "fmi3GetNumberOfVariableDependencies",
        "fmi3GetVariableDependencies",
        "fmi3GetDirectionalDerivative",
        "fmi3GetAdjointDerivative",
        "fmi3EnterConfigurationMode",
        "fmi3ExitConfigurationMode",
        "fmi3GetIntervalDecimal",
        "fmi3GetIntervalFraction",
        "fmi3GetShiftDecimal",
        "fmi3GetShiftFraction",
        "fmi3SetIntervalDecimal",
        "fmi3SetIntervalFraction",
        "fmi3SetShiftDecimal",
        "fmi3SetShiftFraction",
        "fmi3EvaluateDiscreteStates",
        "fmi3UpdateDiscreteStates",
        "fmi3EnterContinuousTimeMode",
        "fmi3CompletedIntegratorStep",
        "fmi3SetTime",
        "fmi3SetContinuousStates",
        "fmi3GetContinuousStateDerivatives",
        "fmi3GetEventIndicators",
        "fmi3GetContinuousStates",
        "fmi3GetNominalsOfContinuousStates",
        "fmi3GetNumberOfEventIndicators",
        "fmi3GetNumberOfContinuousStates",
        "fmi3GetOutputDerivatives",
        "fmi3ActivateModelPartition",
    ] {
        c.push(case(
            name,
            "any arguments (not supported)",
            false,
            move |a| unsafe { f::unsupported::<M>(a.p, name, "not supported by this FMU") },
            never(),
        ));
    }
    let _ = live_as;
    c
}
