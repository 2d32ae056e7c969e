//! A minimal FMI 3.0 co-simulation importer over `dlopen` (the `fmi-sys` binding, which uses
//! libloading), for the project's own tests and benchmarks of a built FMU binary.
//!
//! Loading a shared library runs its initializers: only load FMUs you trust (this project's).

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::ptr;

use fmi_export::fmi3::sys::*;

/// One message the FMU logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLine {
    pub status: fmi3Status,
    pub category: String,
    pub message: String,
}

type Log = RefCell<Vec<LogLine>>;

extern "C" fn collect(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid during the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `Log` this module passed at instantiation; it outlives the instance.
    let log = unsafe { &*env.cast::<Log>() };
    if let Ok(mut l) = log.try_borrow_mut() {
        l.push(LogLine {
            status,
            category: text(category),
            message: text(message),
        });
    }
}

/// A loaded FMU binary.
pub struct Library {
    b: Fmi3Binding,
}

macro_rules! f {
    ($self:expr, $name:ident) => {
        match &$self.b.$name {
            Ok(f) => *f,
            Err(e) => panic!("{} missing: {e}", stringify!($name)),
        }
    };
}

impl Library {
    /// Load the FMU's shared library (see the module note on trust).
    pub fn load(path: &Path) -> Result<Self, String> {
        // SAFETY: loading runs the library's initializers; this importer is only used on the
        // project's own FMU binaries, which have none beyond the Rust runtime's.
        let b =
            unsafe { Fmi3Binding::new(path) }.map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self { b })
    }

    /// `fmi3GetVersion()`.
    pub fn version(&self) -> String {
        // SAFETY: fmi3GetVersion takes no argument and returns a static C string.
        let p = unsafe { f!(self, fmi3GetVersion)() };
        // SAFETY: as above.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    /// `fmi3InstantiateCoSimulation` with a collecting logger; None if the FMU refused.
    pub fn instantiate(
        &self,
        name: &str,
        token: &str,
        logging_on: bool,
    ) -> Result<Instance<'_>, Vec<LogLine>> {
        let log: Box<Log> = Box::new(RefCell::new(Vec::new()));
        let name = CString::new(name).unwrap_or_default();
        let token = CString::new(token).unwrap_or_default();
        let env = (&*log as *const Log).cast_mut().cast();
        // SAFETY: valid C strings; NULL resource path and an empty variable list are allowed;
        // `env` points to `log`, kept alive by the returned instance.
        let p = unsafe {
            f!(self, fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                token.as_ptr(),
                ptr::null(),
                false,
                logging_on,
                false,
                false,
                ptr::null(),
                0,
                env,
                Some(collect),
                None,
            )
        };
        if p.is_null() {
            Err(log.take())
        } else {
            Ok(Instance { lib: self, p, log })
        }
    }
}

/// A live instance; freed on drop.
pub struct Instance<'a> {
    lib: &'a Library,
    p: fmi3Instance,
    log: Box<Log>,
}

impl Instance<'_> {
    /// The raw instance pointer (for benchmarks calling through the binding directly).
    pub fn raw(&self) -> fmi3Instance {
        self.p
    }

    /// Messages logged so far (and clears them).
    pub fn take_log(&self) -> Vec<LogLine> {
        self.log.take()
    }

    pub fn enter_initialization_mode(&self, start_time: f64) -> fmi3Status {
        // SAFETY: live instance.
        unsafe {
            f!(self.lib, fmi3EnterInitializationMode)(self.p, false, 0.0, start_time, false, 0.0)
        }
    }

    pub fn exit_initialization_mode(&self) -> fmi3Status {
        // SAFETY: live instance.
        unsafe { f!(self.lib, fmi3ExitInitializationMode)(self.p) }
    }

    pub fn terminate(&self) -> fmi3Status {
        // SAFETY: live instance.
        unsafe { f!(self.lib, fmi3Terminate)(self.p) }
    }

    pub fn reset(&self) -> fmi3Status {
        // SAFETY: live instance.
        unsafe { f!(self.lib, fmi3Reset)(self.p) }
    }

    /// `fmi3DoStep(t, h)`; returns the status and lastSuccessfulTime.
    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> (fmi3Status, f64) {
        let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: live instance and valid out-pointers.
        let s = unsafe {
            f!(self.lib, fmi3DoStep)(self.p, t, h, true, &mut e, &mut term, &mut early, &mut last)
        };
        (s, last)
    }

    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: live instance; both slices valid for their lengths.
        unsafe {
            f!(self.lib, fmi3SetFloat64)(
                self.p,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn get_float64(&self, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: live instance; both slices valid for their lengths.
        let s = unsafe {
            f!(self.lib, fmi3GetFloat64)(
                self.p,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        (s, out)
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed exactly once, here.
        unsafe { f!(self.lib, fmi3FreeInstance)(self.p) };
    }
}
