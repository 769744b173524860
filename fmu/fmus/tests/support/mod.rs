//! A minimal FMI 2.0 Co-Simulation master over the *compiled* `libpathsnap_fmus.so`, loaded
//! with `dlopen` (libloading) exactly as an external tool loads it: nothing is called
//! through Rust linkage.
#![allow(dead_code, unsafe_code, clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use pathsnap_fmu::ffi::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2ComponentEnvironment, fmi2FMUstate, fmi2False,
    fmi2Status, fmi2String, fmi2True,
};

/// Status codes as the C functions return them (plain `int`: never trust a foreign enum).
pub const OK: c_int = 0;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

type Vr = c_uint;
type Instantiate = unsafe extern "C" fn(
    fmi2String,
    c_int,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    c_int,
    c_int,
) -> fmi2Component;
type Simple = unsafe extern "C" fn(fmi2Component) -> c_int;
type Free = unsafe extern "C" fn(fmi2Component);
type Setup = unsafe extern "C" fn(fmi2Component, c_int, f64, f64, c_int, f64) -> c_int;
type GetReal = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *mut f64) -> c_int;
type SetReal = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *const f64) -> c_int;
type GetBool = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *mut c_int) -> c_int;
type SetString = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *const fmi2String) -> c_int;
type SetInteger = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *const c_int) -> c_int;
type GetInteger = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *mut c_int) -> c_int;
type SetBool = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *const c_int) -> c_int;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, c_int) -> c_int;
type GetState = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> c_int;
type SetState = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> c_int;
type StateSize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> c_int;
type Serialize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut c_char, usize) -> c_int;
type Deserialize = unsafe extern "C" fn(fmi2Component, *const c_char, usize, *mut fmi2FMUstate) -> c_int;
type RealStatus = unsafe extern "C" fn(fmi2Component, c_int, *mut f64) -> c_int;
type BoolStatus = unsafe extern "C" fn(fmi2Component, c_int, *mut c_int) -> c_int;
type GetString = unsafe extern "C" fn(fmi2Component, *const Vr, usize, *mut fmi2String) -> c_int;

/// The loaded library and its functions.
pub struct Library {
    _lib: libloading::Library,
    pub path: PathBuf,
    instantiate: Instantiate,
    free_instance: Free,
    setup: Setup,
    enter_init: Simple,
    exit_init: Simple,
    terminate: Simple,
    get_real: GetReal,
    set_real: SetReal,
    get_boolean: GetBool,
    set_string: SetString,
    set_integer: SetInteger,
    get_integer: GetInteger,
    set_boolean: SetBool,
    do_step: DoStep,
    get_state: GetState,
    set_state: SetState,
    free_state: GetState,
    state_size: StateSize,
    serialize: Serialize,
    deserialize: Deserialize,
    real_status: RealStatus,
    bool_status: BoolStatus,
    reset: Simple,
    get_string: GetString,
}

impl Library {
    /// Loads `libpathsnap_fmus.so` of this build (see `pathsnap_fmus::locate_library`).
    pub fn load() -> Library {
        let exe = std::env::current_exe().expect("test executable");
        let path = pathsnap_fmus::locate_library(&exe).unwrap_or_else(|e| panic!("{e}"));
        // SAFETY: loading our own cdylib runs no foreign initialisers beyond Rust's.
        let lib = unsafe { libloading::Library::new(&path) }.expect("dlopen libpathsnap_fmus.so");
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol has this FMI 2.0 signature (checked by the layer's own
                // tests against `pathsnap_fmu::export`), and the library outlives the
                // copied function pointer (both live in `Library`).
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.expect($name)
            };
        }
        Library {
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup: sym!("fmi2SetupExperiment"),
            enter_init: sym!("fmi2EnterInitializationMode"),
            exit_init: sym!("fmi2ExitInitializationMode"),
            terminate: sym!("fmi2Terminate"),
            get_real: sym!("fmi2GetReal"),
            set_real: sym!("fmi2SetReal"),
            get_boolean: sym!("fmi2GetBoolean"),
            set_string: sym!("fmi2SetString"),
            set_integer: sym!("fmi2SetInteger"),
            get_integer: sym!("fmi2GetInteger"),
            set_boolean: sym!("fmi2SetBoolean"),
            do_step: sym!("fmi2DoStep"),
            get_state: sym!("fmi2GetFMUstate"),
            set_state: sym!("fmi2SetFMUstate"),
            free_state: sym!("fmi2FreeFMUstate"),
            state_size: sym!("fmi2SerializedFMUstateSize"),
            serialize: sym!("fmi2SerializeFMUstate"),
            deserialize: sym!("fmi2DeSerializeFMUstate"),
            real_status: sym!("fmi2GetRealStatus"),
            bool_status: sym!("fmi2GetBooleanStatus"),
            reset: sym!("fmi2Reset"),
            get_string: sym!("fmi2GetString"),
            _lib: lib,
            path,
        }
    }
}

/// Log records of one instance.
#[derive(Debug, Default)]
pub struct Log {
    records: Mutex<Vec<(c_int, String)>>,
}

impl Log {
    pub fn dump(&self) -> String {
        let r = self.records.lock().expect("log");
        r.iter()
            .map(|(s, m)| format!("[{s}] {m}"))
            .collect::<Vec<_>>()
            .join("\n")
    }
    /// A record with this status whose message contains every needle.
    pub fn has(&self, status: c_int, needles: &[&str]) -> bool {
        let r = self.records.lock().expect("log");
        r.iter()
            .any(|(s, m)| *s == status && needles.iter().all(|n| m.contains(n)))
    }
}

/// Logger with the five fixed parameters, cast to the variadic type: sound on x86_64
/// SysV and AArch64 Linux for calls without variadic arguments, which is how the layer
/// calls it (see `pathsnap-fmu`'s test fixtures).
extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    _inst: fmi2String,
    status: fmi2Status,
    _cat: fmi2String,
    msg: fmi2String,
) {
    if env.is_null() || msg.is_null() {
        return;
    }
    // SAFETY: env is the `Log` given at instantiation, alive while the instance is;
    // msg is a NUL-terminated string from the layer.
    let (log, msg) = unsafe { (&*(env as *const Log), CStr::from_ptr(msg)) };
    log.records
        .lock()
        .expect("log")
        .push((status as c_int, msg.to_string_lossy().into_owned()));
}

type FixedLogger = extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
type VariadicLogger =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

/// One instance, freed on drop.
pub struct Instance<'a> {
    lib: &'a Library,
    c: fmi2Component,
    pub log: Box<Log>,
}

impl<'a> Instance<'a> {
    pub fn new(lib: &'a Library, guid: &str, logging_on: bool) -> Instance<'a> {
        Self::with_resources(lib, guid, logging_on, None)
    }

    /// As [`Instance::new`] with an `fmuResourceLocation` URI (e.g. `file:///dir/resources`).
    pub fn with_resources(lib: &'a Library, guid: &str, logging_on: bool, resources: Option<&str>) -> Instance<'a> {
        let log = Box::<Log>::default();
        // SAFETY: see `logger`.
        let cb = unsafe { std::mem::transmute::<FixedLogger, VariadicLogger>(logger) };
        let functions = fmi2CallbackFunctions {
            logger: Some(cb),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*log as *const Log as *mut c_void,
        };
        let name = CString::new("plant").expect("name");
        let guid = CString::new(guid).expect("guid");
        let location = resources.map(|r| CString::new(r).expect("resource location"));
        // SAFETY: valid strings and callbacks for the duration of the call (the layer copies
        // the callback struct); the `Log` lives in a Box owned by the instance.
        let c = unsafe {
            (lib.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
                &functions,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed:\n{}", log.dump());
        Instance { lib, c, log }
    }

    pub fn setup(&self, t0: f64) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.setup)(self.c, fmi2False, 0.0, t0, fmi2False, 0.0) }
    }
    pub fn enter_init(&self) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.enter_init)(self.c) }
    }
    pub fn exit_init(&self) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.exit_init)(self.c) }
    }
    pub fn terminate(&self) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.terminate)(self.c) }
    }
    pub fn get_reals(&self, vrs: &[Vr]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of length vrs.len().
        let s = unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetReal:\n{}", self.log.dump());
        out
    }
    /// `fmi2GetReal` into a caller's buffer (no allocation: for benchmarks).
    pub fn get_reals_into(&self, vrs: &[Vr], out: &mut [f64]) -> c_int {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: arrays of length vrs.len().
        unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn set_reals(&self, vrs: &[Vr], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of length vrs.len().
        unsafe { (self.lib.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_bool(&self, vr: Vr) -> bool {
        let mut out = 0;
        // SAFETY: one element.
        let s = unsafe { (self.lib.get_boolean)(self.c, &vr, 1, &mut out) };
        assert_eq!(s, OK, "fmi2GetBoolean:\n{}", self.log.dump());
        out != fmi2False
    }
    pub fn set_string(&self, vr: Vr, value: &str) -> c_int {
        let v = CString::new(value).expect("string");
        let p = v.as_ptr();
        // SAFETY: one element, string alive for the call.
        unsafe { (self.lib.set_string)(self.c, &vr, 1, &p) }
    }
    pub fn set_integer(&self, vr: Vr, value: c_int) -> c_int {
        // SAFETY: one element.
        unsafe { (self.lib.set_integer)(self.c, &vr, 1, &value) }
    }
    pub fn get_integer(&self, vr: Vr) -> c_int {
        let mut out = 0;
        // SAFETY: one element.
        let s = unsafe { (self.lib.get_integer)(self.c, &vr, 1, &mut out) };
        assert_eq!(s, OK, "fmi2GetInteger:\n{}", self.log.dump());
        out
    }
    pub fn set_bool(&self, vr: Vr, value: bool) -> c_int {
        let v = if value { fmi2True } else { fmi2False };
        // SAFETY: one element.
        unsafe { (self.lib.set_boolean)(self.c, &vr, 1, &v) }
    }
    /// `fmi2GetReal` returning the status instead of asserting OK.
    pub fn try_get_reals(&self, vrs: &[Vr]) -> (c_int, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of length vrs.len().
        let s = unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.do_step)(self.c, t, h, fmi2True) }
    }
    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        // SAFETY: one element; fmi2LastSuccessfulTime = 2.
        let s = unsafe { (self.lib.real_status)(self.c, 2, &mut t) };
        assert_eq!(s, OK, "fmi2GetRealStatus:\n{}", self.log.dump());
        t
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminated(&self) -> bool {
        let mut v = 0;
        // SAFETY: one element; fmi2Terminated = 3.
        let s = unsafe { (self.lib.bool_status)(self.c, 3, &mut v) };
        assert_eq!(s, OK, "fmi2GetBooleanStatus:\n{}", self.log.dump());
        v != fmi2False
    }
    pub fn reset(&self) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.lib.reset)(self.c) }
    }
    pub fn get_string(&self, vr: Vr) -> String {
        let mut p: fmi2String = std::ptr::null();
        // SAFETY: one element; the string stays valid until the next call on this instance.
        let s = unsafe { (self.lib.get_string)(self.c, &vr, 1, &mut p) };
        assert_eq!(s, OK, "fmi2GetString:\n{}", self.log.dump());
        // SAFETY: a NUL-terminated string owned by the instance.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
    /// `fmi2GetFMUstate`'s status (the state, if any, is freed).
    pub fn try_get_state(&self) -> c_int {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: out-pointer valid; a returned state is freed.
        unsafe {
            let s = (self.lib.get_state)(self.c, &mut st);
            if !st.is_null() {
                (self.lib.free_state)(self.c, &mut st);
            }
            s
        }
    }
    /// `fmi2GetBoolean` for several value references.
    pub fn get_bools(&self, vrs: &[Vr]) -> Vec<bool> {
        let mut out = vec![0; vrs.len()];
        // SAFETY: arrays of length vrs.len().
        let s = unsafe { (self.lib.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetBoolean:\n{}", self.log.dump());
        out.into_iter().map(|v| v != fmi2False).collect()
    }
    /// `fmi2GetInteger` for several value references.
    pub fn get_integers(&self, vrs: &[Vr]) -> Vec<c_int> {
        let mut out = vec![0; vrs.len()];
        // SAFETY: arrays of length vrs.len().
        let s = unsafe { (self.lib.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetInteger:\n{}", self.log.dump());
        out
    }

    /// `fmi2GetFMUstate` + serialize + free: the state as bytes.
    pub fn save(&self) -> Vec<u8> {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0usize;
        // SAFETY: out-pointers valid; the state handle is freed below.
        unsafe {
            assert_eq!((self.lib.get_state)(self.c, &mut st), OK, "{}", self.log.dump());
            assert_eq!((self.lib.state_size)(self.c, st, &mut size), OK);
            let mut buf = vec![0u8; size];
            assert_eq!((self.lib.serialize)(self.c, st, buf.as_mut_ptr().cast(), size), OK);
            assert_eq!((self.lib.free_state)(self.c, &mut st), OK);
            buf
        }
    }

    /// Deserialize + `fmi2SetFMUstate` + free.
    pub fn restore(&self, bytes: &[u8]) -> c_int {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: buffer of `bytes.len()`; the handle is freed below.
        unsafe {
            let s = (self.lib.deserialize)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut st);
            if s != OK {
                return s;
            }
            let s = (self.lib.set_state)(self.c, st);
            assert_eq!((self.lib.free_state)(self.c, &mut st), OK);
            s
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and not used afterwards.
        unsafe { (self.lib.free_instance)(self.c) }
    }
}
