//! An in-process driver of the generic C functions behind `export_fmi3!` / `export_fmi2!`
//! for one model, with log capture (shared by the hardening tests and the misuse matrix).
#![allow(dead_code)]
#![allow(clippy::undocumented_unsafe_blocks)] // test code: every call follows the FMI contract

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr, CString};
use std::marker::PhantomData;
use std::ptr;

use fmi_export::model::{Causality, Model, VarType};

pub const OK: u32 = 0;
pub const DISCARD: u32 = 2;
pub const ERROR: u32 = 3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Front {
    Fmi3,
    #[cfg(feature = "fmi2")]
    Fmi2,
}

pub const FRONTS: &[Front] = &[
    Front::Fmi3,
    #[cfg(feature = "fmi2")]
    Front::Fmi2,
];

#[derive(Default)]
pub struct Env {
    /// (status, message) of every logMessage / logger call, escapes undone.
    pub lines: RefCell<Vec<(u32, String)>>,
    /// (status, category, message) as the FMU sent them (escapes kept).
    pub raw: RefCell<Vec<(u32, String, String)>>,
    /// The statuses FMI 2.0's stepFinished callback was called with.
    pub steps_finished: RefCell<Vec<u32>>,
}

fn text(p: *const c_char) -> String {
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

pub extern "C" fn log3(env: *mut c_void, status: u32, cat: *const c_char, msg: *const c_char) {
    let env = unsafe { &*env.cast::<Env>() };
    let raw = text(msg);
    // The FMU escapes `#` as `##` (the `#<vr>#` syntax); undo it for the assertions.
    env.lines
        .borrow_mut()
        .push((status, raw.replace("##", "#")));
    env.raw.borrow_mut().push((status, text(cat), raw));
}

#[cfg(feature = "fmi2")]
pub extern "C" fn log2(
    env: *mut c_void,
    _name: *const c_char,
    status: u32,
    cat: *const c_char,
    msg: *const c_char,
) {
    let env = unsafe { &*env.cast::<Env>() };
    let raw = text(msg);
    // The FMU escapes `%` as `%%` for printf-style loggers; undo it for the assertions.
    env.lines
        .borrow_mut()
        .push((status, raw.replace("%%", "%").replace("##", "#")));
    env.raw.borrow_mut().push((status, text(cat), raw));
}

#[cfg(feature = "fmi2")]
pub extern "C" fn step_finished(env: *mut c_void, status: u32) {
    let env = unsafe { &*env.cast::<Env>() };
    env.steps_finished.borrow_mut().push(status);
}

/// One instance behind the C functions of one front end.
pub struct Abi<M: Model> {
    pub front: Front,
    pub env: Box<Env>,
    pub p: *mut c_void,
    _m: PhantomData<M>,
}

impl<M: Model> Abi<M> {
    /// An instance as an importer that wants the FMU's errors and warnings makes it: logging
    /// on at instantiation, then `logEvents` (a line per call) switched off.
    pub fn new(front: Front) -> Self {
        let a = Self::with_logging(front, "abi-test", true, false);
        let events = [c"logEvents".as_ptr()];
        let s = match front {
            Front::Fmi3 => unsafe {
                fmi_export::fmi3::set_debug_logging::<M>(a.p, false, 1, events.as_ptr())
            },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe {
                fmi_export::fmi2::set_debug_logging::<M>(a.p, 0, 1, events.as_ptr())
            },
        };
        assert_eq!(s, OK, "{front:?}: logEvents off");
        a
    }

    /// An instance named `name` created with `loggingOn = logging_on` (FMI 2.0: with a
    /// stepFinished callback if `step_finished`).
    pub fn with_logging(front: Front, name: &str, logging_on: bool, step_finished: bool) -> Self {
        let env = Box::<Env>::default();
        let envp = (&*env as *const Env).cast_mut().cast::<c_void>();
        let name = CString::new(name).unwrap();
        #[cfg(not(feature = "fmi2"))]
        let _ = step_finished;
        let p = match front {
            Front::Fmi3 => {
                use fmi_export::fmi3 as f;
                let token = CString::new(M::info().instantiation_token).unwrap();
                unsafe {
                    f::instantiate_co_simulation::<M>(
                        name.as_ptr(),
                        token.as_ptr(),
                        ptr::null(),
                        false,
                        logging_on,
                        false,
                        false,
                        ptr::null(),
                        0,
                        envp,
                        Some(log3),
                        None,
                    )
                }
            }
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => {
                use fmi_export::fmi2::{self as f, sys};
                let guid = CString::new(fmi_export::xml2::guid(M::info())).unwrap();
                let mut callbacks = fmi2_callbacks(envp);
                if step_finished {
                    callbacks.stepFinished = Some(self::step_finished);
                }
                unsafe {
                    f::instantiate::<M>(
                        name.as_ptr(),
                        sys::fmi2Type_fmi2CoSimulation,
                        guid.as_ptr(),
                        ptr::null(),
                        &callbacks,
                        0,
                        i32::from(logging_on),
                    )
                }
            }
        };
        assert!(!p.is_null(), "{front:?}: instantiated");
        Self {
            front,
            env,
            p,
            _m: PhantomData,
        }
    }

    pub fn enter_init(&self) -> u32 {
        match self.front {
            Front::Fmi3 => unsafe {
                fmi_export::fmi3::enter_initialization_mode::<M>(
                    self.p, false, 0.0, 0.0, false, 0.0,
                )
            },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe {
                use fmi_export::fmi2 as f;
                assert_eq!(f::setup_experiment::<M>(self.p, 0, 0.0, 0.0, 0, 0.0), OK);
                f::enter_initialization_mode::<M>(self.p)
            },
        }
    }

    /// Enter Initialization Mode at t = 0 with stopTime defined (FMI 2.0: through
    /// fmi2SetupExperiment).
    pub fn enter_init_until(&self, stop_time: f64) -> u32 {
        match self.front {
            Front::Fmi3 => unsafe {
                fmi_export::fmi3::enter_initialization_mode::<M>(
                    self.p, false, 0.0, 0.0, true, stop_time,
                )
            },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe {
                use fmi_export::fmi2 as f;
                assert_eq!(
                    f::setup_experiment::<M>(self.p, 0, 0.0, 0.0, 1, stop_time),
                    OK
                );
                f::enter_initialization_mode::<M>(self.p)
            },
        }
    }

    pub fn exit_init(&self) -> u32 {
        match self.front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::exit_initialization_mode::<M>(self.p) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::exit_initialization_mode::<M>(self.p) },
        }
    }

    pub fn step(&self, t: f64, h: f64) -> u32 {
        match self.front {
            Front::Fmi3 => {
                let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
                unsafe {
                    fmi_export::fmi3::do_step::<M>(
                        self.p, t, h, false, &mut a, &mut b, &mut c, &mut last,
                    )
                }
            }
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::do_step::<M>(self.p, t, h, 0) },
        }
    }

    pub fn set(&self, vr: u32, x: f64) -> u32 {
        match self.front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::set_float64::<M>(self.p, &vr, 1, &x, 1) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::set_real::<M>(self.p, &vr, 1, &x) },
        }
    }

    pub fn set_enum(&self, vr: u32, x: i64) -> u32 {
        match self.front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::set_int64::<M>(self.p, &vr, 1, &x, 1) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => {
                let x = x as i32;
                unsafe { fmi_export::fmi2::set_integer::<M>(self.p, &vr, 1, &x) }
            }
        }
    }

    pub fn get(&self, vr: u32) -> f64 {
        let mut x = f64::NAN;
        let s = match self.front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::get_float64::<M>(self.p, &vr, 1, &mut x, 1) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::get_real::<M>(self.p, &vr, 1, &mut x) },
        };
        assert_eq!(s, OK, "{:?}: get of value reference {vr}", self.front);
        x
    }

    /// The bits of every Float64 output.
    pub fn outputs(&self) -> Vec<u64> {
        M::info()
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == VarType::Float64)
            .map(|v| self.get(v.vr).to_bits())
            .collect()
    }

    pub fn lines_since(&self, n: usize) -> Vec<(u32, String)> {
        self.env.lines.borrow()[n..].to_vec()
    }

    pub fn n_lines(&self) -> usize {
        self.env.lines.borrow().len()
    }
}

impl<M: Model> Drop for Abi<M> {
    fn drop(&mut self) {
        match self.front {
            Front::Fmi3 => unsafe { fmi_export::fmi3::free_instance::<M>(self.p) },
            #[cfg(feature = "fmi2")]
            Front::Fmi2 => unsafe { fmi_export::fmi2::free_instance::<M>(self.p) },
        }
    }
}

/// The FMI 2.0 callbacks with [`log2`] as logger and `envp` as component environment.
#[cfg(feature = "fmi2")]
pub fn fmi2_callbacks(envp: *mut c_void) -> fmi_export::fmi2::sys::fmi2CallbackFunctions {
    use fmi_export::fmi2::sys;
    // SAFETY: an fmi2CallbackLogger is variadic; `log2` takes the five fixed
    // arguments only and reads no variadic one (the FMU escapes `%`). On the
    // C ABIs this project runs its tests on (x86_64 and aarch64 Linux) a
    // non-variadic callee called through a variadic pointer receives the fixed
    // arguments in the same registers.
    let logger: sys::fmi2CallbackLogger = Some(unsafe {
        std::mem::transmute::<
            extern "C" fn(*mut c_void, *const c_char, u32, *const c_char, *const c_char),
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                u32,
                *const c_char,
                *const c_char,
                ...
            ),
        >(log2)
    });
    sys::fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: envp,
    }
}
