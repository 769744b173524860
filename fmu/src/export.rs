//! Implementations of the FMI 2.0 functions. [`export_fmi2!`](crate::export_fmi2)
//! generates `#[no_mangle] extern "C"` wrappers that forward here one-to-one; they are
//! public so that the macro can reach them, but are not meant to be called otherwise.
//!
//! # Safety (all functions)
//!
//! The caller must honour the FMI 2.0 contract: `c` is NULL or a component returned by
//! `fmi2Instantiate` of this library and not yet freed; no two calls on the same
//! component run concurrently; array arguments are NULL or point to at least `n`
//! valid, properly aligned elements; string arguments are NULL or NUL-terminated;
//! `fmi2FMUstate` arguments are NULL or were produced by this library for a model of
//! the same type. Within that contract every function is safe: NULL pointers are
//! detected and reported, panics never cross the boundary.
#![allow(
    non_snake_case,
    non_upper_case_globals,
    clippy::missing_safety_doc,
    clippy::too_many_arguments
)]

use crate::adapter::panic_message;
use crate::clock::Clock;
use crate::ffi::*;
use crate::instance::{apply_start_values, initial_clock, Instance, INSTANCE_MAGIC};
use crate::logger::{Logger, LOG_EVENTS, STANDARD_LOG_CATEGORIES};
use crate::model::{Experiment, FmuError, InstantiateContext, StepError, Tick};
use crate::registry::{DynModel, Registry};
use crate::snapshot::{Snapshot, SNAPSHOT_MAGIC};
use crate::spec::ModelSpec;
use crate::state::{Call, State};
use crate::variables::{format_real, Causality, Value, ValueRef, VarType, Variability, Variable};
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

// ---------------------------------------------------------------------------------------
// helpers

/// Reads a C string (lossy UTF-8); `None` for NULL.
///
/// # Safety
/// `p` is NULL or a valid NUL-terminated string.
unsafe fn cstr(p: *const c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated per the caller's contract.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// Reads a C string that must be valid UTF-8.
///
/// # Safety
/// `p` is NULL or a valid NUL-terminated string.
unsafe fn cstr_utf8(p: *const c_char) -> Option<Result<String, ()>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated per the caller's contract.
    let s = unsafe { CStr::from_ptr(p) };
    Some(s.to_str().map(str::to_owned).map_err(|_| ()))
}

/// `n` input elements; `None` if `p` is NULL (with `n > 0`) or `n` is absurdly large.
///
/// # Safety
/// If `n > 0` and `p` is non-NULL, `p` points to `n` valid, aligned `T`.
unsafe fn in_slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-NULL, size checked, validity per the caller's contract.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// `n` output elements; see [`in_slice`].
///
/// # Safety
/// If `n > 0` and `p` is non-NULL, `p` points to `n` writable, aligned `T` not aliased
/// by any other argument.
unsafe fn out_slice<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || n > (isize::MAX as usize) / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-NULL, size checked, validity and exclusivity per the caller's contract.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The instance behind `c`, or `None` for NULL / not-an-instance.
///
/// # Safety
/// `c` is NULL or a live component of this library.
unsafe fn instance_ptr(c: fmi2Component) -> Option<*mut Instance> {
    if c.is_null() {
        return None;
    }
    let p = c.cast::<Instance>();
    // SAFETY: per the FMI contract `c` came from `fmi2Instantiate` (a `Box<Instance>`);
    // reading the magic catches some misuse (e.g. a pointer of another FMU).
    if unsafe { ptr::addr_of!((*p).magic).read() } != INSTANCE_MAGIC {
        return None;
    }
    Some(p)
}

fn illegal_hint(call: Call, state: State) -> &'static str {
    match (call, state) {
        (_, State::Fatal) => "; after fmi2Fatal only fmi2FreeInstance is allowed",
        (Call::DoStep, State::StepFailed) => {
            "; the previous fmi2DoStep returned fmi2Discard: call fmi2Terminate, fmi2Reset or \
             fmi2SetFMUstate"
        }
        (Call::DoStep, State::Instantiated | State::InitializationMode) => {
            "; call fmi2EnterInitializationMode and fmi2ExitInitializationMode first"
        }
        (Call::Get, State::Instantiated) => "; values can be read from fmi2EnterInitializationMode on",
        (_, State::Error) => {
            "; after fmi2Error only getters, fmi2Reset, fmi2SetFMUstate and \
                              fmi2FreeInstance are allowed"
        }
        _ => "",
    }
}

/// A pointer to a live instance; only [`live`] creates it.
#[derive(Clone, Copy)]
struct LivePtr(*mut Instance);

/// Checks `c` and wraps it.
///
/// # Safety
/// `c` is NULL or a live component of this library that no other call is using.
unsafe fn live(c: fmi2Component) -> Option<LivePtr> {
    // SAFETY: forwarded contract.
    unsafe { instance_ptr(c) }.map(LivePtr)
}

/// Runs `body` on the instance after the state check, catching panics. `None` (NULL or
/// foreign component) returns `fmi2Error` without logging.
///
/// A panic moves the instance to the Error state and returns `fmi2Error`: one
/// instance's model may be inconsistent, but no other instance is affected (there is
/// no shared mutable state), so `fmi2Fatal` would overstate it.
fn guarded<F>(p: Option<LivePtr>, fname: &'static str, call: Call, body: F) -> fmi2Status
where
    F: FnOnce(&mut Instance) -> fmi2Status,
{
    let Some(LivePtr(p)) = p else {
        return fmi2Status::fmi2Error;
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `LivePtr` guarantees a live instance, and FMI forbids concurrent calls
        // on it, so this is the only reference for the duration of the call.
        let inst = unsafe { &mut *p };
        if !call.allowed_in(inst.state) {
            let msg = format!(
                "illegal call sequence: not allowed in state {}{}",
                inst.state,
                illegal_hint(call, inst.state)
            );
            return inst.reject(fname, &msg);
        }
        body(inst)
    }));
    match result {
        Ok(status) => status,
        Err(payload) => {
            let msg = panic_message(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: the reference used by the panicking closure is gone (unwound);
                // `p` is still the live instance.
                let inst = unsafe { &mut *p };
                inst.state = State::Error;
                inst.logger.error(&format!(
                    "{fname}: panic in model code: {msg} (instance is now in the Error state)"
                ));
            }));
            fmi2Status::fmi2Error
        }
    }
}

/// Why a value reference cannot be read or set as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum VariableError {
    #[error("unknown value reference {vr} (model '{model}' has value references 0..{count})")]
    UnknownReference { vr: ValueRef, model: String, count: usize },
    #[error("value reference {vr} ('{name}') is a {is} variable, not {wanted}")]
    WrongType {
        vr: ValueRef,
        name: String,
        is: &'static str,
        wanted: &'static str,
    },
    #[error("'{name}' has causality=\"{causality}\" and cannot be set (only parameters and inputs are settable)")]
    NotSettable { name: String, causality: &'static str },
    #[error(
        "'{name}' (causality=\"{causality}\", variability=\"{variability}\") cannot be set in state {state}{}",
        if *variability == "fixed" { " (fixed parameters only before fmi2ExitInitializationMode)" } else { "" }
    )]
    NotNow {
        name: String,
        causality: &'static str,
        variability: &'static str,
        state: State,
    },
    #[error("value {} for '{name}' is below its min {}", format_real(*value), format_real(*min))]
    BelowMin { name: String, value: f64, min: f64 },
    #[error("value {} for '{name}' is above its max {}", format_real(*value), format_real(*max))]
    AboveMax { name: String, value: f64, max: f64 },
    #[error("non-finite value {value} for '{name}' rejected")]
    NonFinite { name: String, value: f64 },
}

fn check_vr(spec: &ModelSpec, vr: ValueRef, ty: VarType) -> Result<&Variable, VariableError> {
    let var = spec.variable(vr).ok_or_else(|| VariableError::UnknownReference {
        vr,
        model: spec.model_identifier().to_string(),
        count: spec.info().variables.len(),
    })?;
    if var.ty != ty {
        return Err(VariableError::WrongType {
            vr,
            name: var.name.clone(),
            is: var.ty.xml_name(),
            wanted: ty.xml_name(),
        });
    }
    Ok(var)
}

/// May the master set `var` in `state` (FMI 2.0 section 4.2.4 + our restriction that
/// only parameters and inputs are settable)?
fn settable(var: &Variable, state: State) -> Result<(), VariableError> {
    let ok = match (var.causality, var.variability) {
        (Causality::Parameter, Variability::Fixed) => {
            matches!(state, State::Instantiated | State::InitializationMode)
        }
        (Causality::Parameter, Variability::Tunable) | (Causality::Input, _) => matches!(
            state,
            State::Instantiated | State::InitializationMode | State::StepComplete
        ),
        (c, _) => {
            return Err(VariableError::NotSettable {
                name: var.name.clone(),
                causality: c.xml_name(),
            })
        }
    };
    if ok {
        Ok(())
    } else {
        Err(VariableError::NotNow {
            name: var.name.clone(),
            causality: var.causality.xml_name(),
            variability: var.variability.xml_name(),
            state,
        })
    }
}

fn check_range(var: &Variable, x: f64) -> Result<(), VariableError> {
    if let Some(lo) = var.min.as_ref().and_then(Value::as_f64) {
        if x < lo {
            return Err(VariableError::BelowMin {
                name: var.name.clone(),
                value: x,
                min: lo,
            });
        }
    }
    if let Some(hi) = var.max.as_ref().and_then(Value::as_f64) {
        if x > hi {
            return Err(VariableError::AboveMax {
                name: var.name.clone(),
                value: x,
                max: hi,
            });
        }
    }
    Ok(())
}

fn read_error(inst: &mut Instance, fname: &str, vr: ValueRef, e: &FmuError) -> fmi2Status {
    let msg = format!("reading {} failed: {}", inst.var_name(vr), e.message());
    if e.is_fatal() {
        inst.fail(fname, &FmuError::fatal(msg))
    } else {
        inst.reject(fname, &msg)
    }
}

/// Common body of fmi2GetReal/Integer/Boolean.
///
/// # Safety
/// See the module docs.
unsafe fn get_values<T, R>(
    c: fmi2Component,
    fname: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    read: R,
) -> fmi2Status
where
    R: Fn(&Instance, ValueRef) -> Result<T, FmuError>,
{
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, fname, Call::Get, |inst| {
        if nvr == 0 {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: forwarded contract for `vr`/`value` of length `nvr`.
        let Some(vrs) = (unsafe { in_slice(vr, nvr) }) else {
            return inst.reject(fname, &format!("vr[] is NULL (nvr = {nvr})"));
        };
        // SAFETY: as above.
        let Some(out) = (unsafe { out_slice(value, nvr) }) else {
            return inst.reject(fname, &format!("value[] is NULL (nvr = {nvr})"));
        };
        for &r in vrs {
            if let Err(m) = check_vr(inst.spec, r, ty) {
                return inst.reject(fname, &m.to_string());
            }
        }
        for (slot, &r) in out.iter_mut().zip(vrs) {
            match read(inst, r) {
                Ok(v) => *slot = v,
                Err(e) => return read_error(inst, fname, r, &e),
            }
        }
        inst.trace(|| format!("{fname}(vr = {vrs:?})"));
        fmi2Status::fmi2OK
    })
}

/// Common body of fmi2SetReal/Integer/Boolean.
///
/// # Safety
/// See the module docs.
unsafe fn set_values<T, C, W>(
    c: fmi2Component,
    fname: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    check: C,
    write: W,
) -> fmi2Status
where
    T: Copy + std::fmt::Debug,
    C: Fn(&Variable, T) -> Result<(), VariableError>,
    W: Fn(&mut dyn DynModel, ValueRef, T) -> Result<(), FmuError>,
{
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, fname, Call::Set, |inst| {
        if nvr == 0 {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: forwarded contract for `vr`/`value` of length `nvr`.
        let Some(vrs) = (unsafe { in_slice(vr, nvr) }) else {
            return inst.reject(fname, &format!("vr[] is NULL (nvr = {nvr})"));
        };
        // SAFETY: as above.
        let Some(vals) = (unsafe { in_slice(value, nvr) }) else {
            return inst.reject(fname, &format!("value[] is NULL (nvr = {nvr})"));
        };
        // Validate everything first: a rejected call changes nothing.
        for (&r, &v) in vrs.iter().zip(vals) {
            let var = match check_vr(inst.spec, r, ty) {
                Ok(var) => var,
                Err(m) => return inst.reject(fname, &m.to_string()),
            };
            if let Err(m) = settable(var, inst.state).and_then(|()| check(var, v)) {
                return inst.reject(fname, &m.to_string());
            }
        }
        inst.trace(|| format!("{fname}(vr = {vrs:?}, value = {vals:?})"));
        for (&r, &v) in vrs.iter().zip(vals) {
            if let Err(e) = write(inst.model.as_mut(), r, v) {
                let e = prefixed(&e, &format!("setting {}", inst.var_name(r)));
                return inst.fail(fname, &e);
            }
        }
        fmi2Status::fmi2OK
    })
}

fn prefixed(e: &FmuError, what: &str) -> FmuError {
    let msg = format!("{what} failed: {}", e.message());
    if e.is_fatal() {
        FmuError::fatal(msg)
    } else {
        FmuError::new(msg)
    }
}

fn check_real(var: &Variable, x: f64) -> Result<(), VariableError> {
    if !x.is_finite() {
        return Err(VariableError::NonFinite {
            name: var.name.clone(),
            value: x,
        });
    }
    check_range(var, x)
}

fn check_integer(var: &Variable, x: fmi2Integer) -> Result<(), VariableError> {
    check_range(var, f64::from(x))
}

/// # Safety
/// See the module docs.
unsafe fn unsupported(c: fmi2Component, fname: &'static str, reason: &str) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(p) = (unsafe { instance_ptr(c) }) else {
        return fmi2Status::fmi2Error;
    };
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: live instance, exclusive for this call.
        let inst = unsafe { &*p };
        inst.reject(fname, &format!("not supported: {reason}"))
    }))
    .unwrap_or(fmi2Status::fmi2Error)
}

fn standard_categories() -> Vec<String> {
    STANDARD_LOG_CATEGORIES.iter().map(|(n, _)| (*n).to_string()).collect()
}

// ---------------------------------------------------------------------------------------
// common functions

/// `fmi2GetTypesPlatform`: `"default"`.
pub fn fmi2GetTypesPlatform() -> *const c_char {
    // Cannot panic; wrapped anyway so that every entry point is guarded.
    catch_unwind(|| FMI2_TYPES_PLATFORM.as_ptr()).unwrap_or(ptr::null())
}

/// `fmi2GetVersion`: `"2.0"`.
pub fn fmi2GetVersion() -> *const c_char {
    // Cannot panic; wrapped anyway so that every entry point is guarded.
    catch_unwind(|| FMI2_VERSION.as_ptr()).unwrap_or(ptr::null())
}

/// `fmi2SetDebugLogging`.
pub unsafe fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::SetDebugLogging, |inst| {
        let on = loggingOn != fmi2False;
        let cats = if nCategories == 0 {
            None
        } else {
            // SAFETY: forwarded contract for `categories` of length `nCategories`.
            let Some(arr) = (unsafe { in_slice(categories, nCategories) }) else {
                return inst.reject(F, &format!("categories[] is NULL (nCategories = {nCategories})"));
            };
            let mut list = Vec::with_capacity(arr.len());
            for (i, &p) in arr.iter().enumerate() {
                // SAFETY: each entry is NULL or a C string per the contract.
                match unsafe { cstr(p) } {
                    Some(s) => list.push(s),
                    None => return inst.reject(F, &format!("categories[{i}] is NULL")),
                }
            }
            Some(list)
        };
        match inst.logger.set_debug_logging(on, cats.as_deref()) {
            Ok(()) => {
                inst.trace(|| format!("{F}(loggingOn = {on}, categories = {cats:?})"));
                fmi2Status::fmi2OK
            }
            Err(e) => inst.reject(F, &e.to_string()),
        }
    })
}

/// `fmi2Instantiate`: dispatches on `fmuGUID` to the matching model of `registry`.
/// Returns NULL (after logging through `functions->logger` if present) on a NULL/unknown
/// GUID, `fmuType != fmi2CoSimulation`, a failing model constructor, or a panic. A NULL
/// `instanceName` is accepted as `""` (with a warning).
pub unsafe fn fmi2Instantiate(
    registry: &'static Registry,
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let callbacks = if functions.is_null() {
        None
    } else {
        // SAFETY: non-NULL `functions` points to a valid struct per the FMI contract; we
        // copy it so it need not outlive this call.
        Some(unsafe { functions.read() })
    };
    let (cb, env) = callbacks.map_or((None, ptr::null_mut()), |f| (f.logger, f.componentEnvironment));
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: forwarded contract.
        unsafe {
            instantiate_inner(
                registry,
                instanceName,
                fmuType,
                fmuGUID,
                fmuResourceLocation,
                cb,
                env,
                visible,
                loggingOn,
            )
        }
    }));
    match result {
        Ok(p) => p,
        Err(payload) => {
            let msg = panic_message(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: forwarded contract.
                let name = unsafe { cstr(instanceName) }.unwrap_or_default();
                Logger::new(cb, env, &name, &standard_categories(), false)
                    .error(&format!("fmi2Instantiate: panic: {msg}"));
            }));
            ptr::null_mut()
        }
    }
}

/// # Safety
/// See the module docs.
unsafe fn instantiate_inner(
    registry: &'static Registry,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    cb: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    const F: &str = "fmi2Instantiate";
    let logging_on = logging_on != fmi2False;
    // SAFETY (all `cstr` calls): forwarded contract, NULL or NUL-terminated.
    let name_opt = unsafe { cstr(instance_name) };
    let name = name_opt.clone().unwrap_or_default();
    let boot = Logger::new(cb, env, &name, &standard_categories(), logging_on);
    if name_opt.is_none() {
        boot.warning(&format!("{F}: instanceName is NULL; using \"\""));
    }
    // SAFETY: as above.
    let guid = unsafe { cstr(guid) };
    // SAFETY: as above.
    let resource_location = unsafe { cstr(resource_location) };
    match fmu_type {
        fmi2CoSimulation => {}
        fmi2ModelExchange => {
            boot.error(&format!(
                "{F}: fmuType fmi2ModelExchange is not supported; this FMU implements \
                 Co-Simulation only"
            ));
            return ptr::null_mut();
        }
        other => {
            boot.error(&format!("{F}: invalid fmuType {other}"));
            return ptr::null_mut();
        }
    }
    let Some(guid) = guid else {
        boot.error(&format!("{F}: fmuGUID is NULL"));
        return ptr::null_mut();
    };
    let Some((entry, spec)) = registry.find_by_guid(&guid) else {
        let available: Vec<String> = registry
            .entries()
            .iter()
            .map(|e| match e.spec() {
                Ok(s) => format!("{} {}", e.model_identifier(), s.guid()),
                Err(err) => format!("{} (invalid: {err})", e.model_identifier()),
            })
            .collect();
        boot.error(&format!(
            "{F}: GUID mismatch: '{guid}' matches no model in this binary (available: {}); \
             modelDescription.xml and binary do not belong together",
            available.join(", ")
        ));
        return ptr::null_mut();
    };
    let resources = match crate::uri::resource_path(resource_location.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            boot.warning(&format!("{F}: {e}; the model gets no resources directory"));
            None
        }
    };
    let categories: Vec<String> = spec.log_categories().iter().map(|(n, _)| n.clone()).collect();
    let logger = Logger::new(cb, env, &name, &categories, logging_on);
    let visible = visible != fmi2False;
    let ctx = InstantiateContext {
        instance_name: &name,
        resources: resources.as_deref(),
        visible,
        logger: &logger,
        spec,
    };
    let mut model = match entry.instantiate_model(&ctx) {
        Ok(m) => m,
        Err(e) => {
            logger.error(&format!(
                "{F}: model '{}' failed to instantiate: {}",
                spec.model_identifier(),
                e.message()
            ));
            return ptr::null_mut();
        }
    };
    if let Err(e) = apply_start_values(model.as_mut(), spec) {
        logger.error(&format!("{F}: {}", e.message()));
        return ptr::null_mut();
    }
    logger.info(
        LOG_EVENTS,
        &format!(
            "{F}: instance '{name}' of model '{}' (GUID {}), resources {:?}",
            spec.model_identifier(),
            spec.guid(),
            resources
        ),
    );
    let inst = Box::new(Instance {
        magic: INSTANCE_MAGIC,
        spec,
        model,
        logger,
        state: State::Instantiated,
        name,
        resources,
        visible,
        clock: initial_clock(spec),
        strings: Vec::new(),
    });
    Box::into_raw(inst).cast()
}

/// `fmi2FreeInstance` (NULL is a no-op; accepted in every state, including Fatal).
pub unsafe fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: forwarded contract.
    let Some(p) = (unsafe { instance_ptr(c) }) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: live instance, exclusive for this call.
        let inst = unsafe { &mut *p };
        inst.trace(|| "fmi2FreeInstance()".to_string());
        inst.magic = 0;
        // SAFETY: `p` came from `Box::into_raw` in `fmi2Instantiate`; the master must not
        // use `c` after this call, and no reference to the instance outlives this line.
        drop(unsafe { Box::from_raw(p) });
    }));
}

/// `fmi2SetupExperiment` (Instantiated only). The tick grid starts at `startTime`; a
/// defined `stopTime` makes steps beyond it fail.
pub unsafe fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetupExperiment";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::SetupExperiment, |inst| {
        inst.trace(|| {
            format!(
                "{F}(toleranceDefined = {toleranceDefined}, tolerance = {tolerance}, \
                     startTime = {startTime}, stopTimeDefined = {stopTimeDefined}, \
                     stopTime = {stopTime})"
            )
        });
        if !startTime.is_finite() {
            return inst.reject(F, &format!("startTime {startTime} is not finite"));
        }
        let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
        if let Some(s) = stop {
            if !s.is_finite() || s < startTime {
                return inst.reject(F, &format!("stopTime {s} must be finite and >= startTime {startTime}"));
            }
        }
        let tol = (toleranceDefined != fmi2False).then_some(tolerance);
        if let Some(t) = tol {
            if !t.is_finite() || t <= 0.0 {
                return inst.reject(F, &format!("tolerance {t} must be finite and > 0"));
            }
        }
        let exp = Experiment {
            start_time: startTime,
            stop_time: stop,
            tolerance: tol,
        };
        if let Err(e) = inst.model.setup_experiment(&exp) {
            return inst.fail(F, &e);
        }
        let mut clock = Clock::new(startTime);
        clock.stop_time = stop;
        clock.tolerance = tol;
        inst.clock = clock;
        fmi2Status::fmi2OK
    })
}

/// `fmi2EnterInitializationMode` (Instantiated only).
pub unsafe fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2EnterInitializationMode";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::EnterInitializationMode, |inst| {
        inst.trace(|| format!("{F}()"));
        if let Err(e) = inst.model.enter_initialization_mode() {
            return inst.fail(F, &e);
        }
        inst.state = State::InitializationMode;
        inst.logger.info(LOG_EVENTS, "entered initialization mode");
        fmi2Status::fmi2OK
    })
}

/// `fmi2ExitInitializationMode` (InitializationMode only) -> StepComplete.
pub unsafe fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2ExitInitializationMode";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::ExitInitializationMode, |inst| {
        inst.trace(|| format!("{F}()"));
        if let Err(e) = inst.model.exit_initialization_mode() {
            return inst.fail(F, &e);
        }
        inst.state = State::StepComplete;
        inst.logger
            .info(LOG_EVENTS, &format!("initialized; time {}", inst.clock.comm_time));
        fmi2Status::fmi2OK
    })
}

/// `fmi2Terminate` (StepComplete or StepFailed) -> Terminated.
pub unsafe fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2Terminate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::Terminate, |inst| {
        inst.trace(|| format!("{F}()"));
        if let Err(e) = inst.model.terminate() {
            return inst.fail(F, &e);
        }
        inst.state = State::Terminated;
        inst.logger
            .info(LOG_EVENTS, &format!("terminated at time {}", inst.clock.comm_time));
        fmi2Status::fmi2OK
    })
}

/// `fmi2Reset` (any state but Fatal) -> Instantiated with the initial values (model
/// reset + table start values, clock back to the default start time). The debug-logging
/// settings are kept.
pub unsafe fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2Reset";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::Reset, |inst| {
        inst.trace(|| format!("{F}()"));
        if let Err(e) = inst.reset() {
            return inst.fail(F, &e);
        }
        inst.logger.info(LOG_EVENTS, "reset to the instantiated state");
        fmi2Status::fmi2OK
    })
}

// ---------------------------------------------------------------------------------------
// getters and setters

fn read_real(inst: &Instance, vr: ValueRef) -> Result<f64, FmuError> {
    match inst.spec.variable(vr) {
        Some(v) if v.causality == Causality::Independent => Ok(inst.clock.comm_time),
        _ => inst.model.get_real(vr),
    }
}

/// `fmi2GetReal`.
pub unsafe fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_values(c, "fmi2GetReal", VarType::Real, vr, nvr, value, read_real) }
}

/// `fmi2GetInteger`.
pub unsafe fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        get_values(c, "fmi2GetInteger", VarType::Integer, vr, nvr, value, |i, r| {
            i.model.get_integer(r)
        })
    }
}

/// `fmi2GetBoolean`.
pub unsafe fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        get_values(c, "fmi2GetBoolean", VarType::Boolean, vr, nvr, value, |i, r| {
            i.model.get_boolean(r).map(|b| if b { fmi2True } else { fmi2False })
        })
    }
}

/// `fmi2GetString`. The returned strings stay valid until the next `fmi2GetString`
/// call on this instance (or its reset/free).
pub unsafe fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetString";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::Get, |inst| {
        if nvr == 0 {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: forwarded contract for `vr`/`value` of length `nvr`.
        let Some(vrs) = (unsafe { in_slice(vr, nvr) }) else {
            return inst.reject(F, &format!("vr[] is NULL (nvr = {nvr})"));
        };
        // SAFETY: as above.
        let Some(out) = (unsafe { out_slice(value, nvr) }) else {
            return inst.reject(F, &format!("value[] is NULL (nvr = {nvr})"));
        };
        for &r in vrs {
            if let Err(m) = check_vr(inst.spec, r, VarType::String) {
                return inst.reject(F, &m.to_string());
            }
        }
        let mut strings = Vec::with_capacity(nvr);
        for &r in vrs {
            match inst.model.get_string(r) {
                Ok(s) => strings.push(crate::logger::to_cstring_lossy(&s)),
                Err(e) => return read_error(inst, F, r, &e),
            }
        }
        // The previous buffers are released only now, on the next successful call.
        inst.strings = strings;
        for (slot, s) in out.iter_mut().zip(&inst.strings) {
            *slot = s.as_ptr();
        }
        inst.trace(|| format!("{F}(vr = {vrs:?})"));
        fmi2Status::fmi2OK
    })
}

/// `fmi2SetReal`: rejects unknown/non-Real value references, variables not settable in
/// the current state, non-finite values and values outside `[min, max]` — all checked
/// before anything is written.
pub unsafe fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        set_values(
            c,
            "fmi2SetReal",
            VarType::Real,
            vr,
            nvr,
            value,
            check_real,
            |m, r, v| m.set_real(r, v),
        )
    }
}

/// `fmi2SetInteger`.
pub unsafe fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        set_values(
            c,
            "fmi2SetInteger",
            VarType::Integer,
            vr,
            nvr,
            value,
            check_integer,
            |m, r, v| m.set_integer(r, v),
        )
    }
}

/// `fmi2SetBoolean` (any non-zero value is true).
pub unsafe fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        set_values(
            c,
            "fmi2SetBoolean",
            VarType::Boolean,
            vr,
            nvr,
            value,
            |_, _| Ok(()),
            |m, r, v| m.set_boolean(r, v != fmi2False),
        )
    }
}

/// `fmi2SetString` (NULL or non-UTF-8 strings are rejected).
pub unsafe fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetString";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::Set, |inst| {
        if nvr == 0 {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: forwarded contract for `vr`/`value` of length `nvr`.
        let Some(vrs) = (unsafe { in_slice(vr, nvr) }) else {
            return inst.reject(F, &format!("vr[] is NULL (nvr = {nvr})"));
        };
        // SAFETY: as above.
        let Some(ptrs) = (unsafe { in_slice(value, nvr) }) else {
            return inst.reject(F, &format!("value[] is NULL (nvr = {nvr})"));
        };
        let mut vals = Vec::with_capacity(nvr);
        for (i, (&r, &p)) in vrs.iter().zip(ptrs).enumerate() {
            let var = match check_vr(inst.spec, r, VarType::String) {
                Ok(var) => var,
                Err(m) => return inst.reject(F, &m.to_string()),
            };
            if let Err(m) = settable(var, inst.state) {
                return inst.reject(F, &m.to_string());
            }
            // SAFETY: each entry is NULL or a C string per the contract.
            match unsafe { cstr_utf8(p) } {
                Some(Ok(s)) => vals.push(s),
                Some(Err(())) => return inst.reject(F, &format!("value[{i}] for '{}' is not valid UTF-8", var.name)),
                None => return inst.reject(F, &format!("value[{i}] for '{}' is NULL", var.name)),
            }
        }
        inst.trace(|| format!("{F}(vr = {vrs:?}, value = {vals:?})"));
        for (&r, v) in vrs.iter().zip(&vals) {
            if let Err(e) = inst.model.set_string(r, v) {
                let e = prefixed(&e, &format!("setting {}", inst.var_name(r)));
                return inst.fail(F, &e);
            }
        }
        fmi2Status::fmi2OK
    })
}

// ---------------------------------------------------------------------------------------
// FMU state

fn require_state_support(inst: &Instance, fname: &str, serialize: bool) -> Result<(), fmi2Status> {
    let info = inst.spec.info();
    if !info.can_get_and_set_fmu_state {
        return Err(inst.reject(
            fname,
            &format!(
                "not supported: model '{}' declares canGetAndSetFMUstate=\"false\"",
                inst.spec.model_identifier()
            ),
        ));
    }
    if serialize && !info.can_serialize_fmu_state {
        return Err(inst.reject(
            fname,
            &format!(
                "not supported: model '{}' declares canSerializeFMUstate=\"false\"",
                inst.spec.model_identifier()
            ),
        ));
    }
    Ok(())
}

fn take_snapshot(inst: &Instance) -> Result<Snapshot, FmuError> {
    let mut payload = Vec::new();
    inst.model.save_state(&mut payload)?;
    Ok(Snapshot {
        magic: SNAPSHOT_MAGIC,
        guid: inst.spec.guid().to_string(),
        model_identifier: inst.spec.model_identifier().to_string(),
        state: inst.state,
        clock: inst.clock,
        payload,
    })
}

/// Borrows the snapshot behind an `fmi2FMUstate`.
///
/// # Safety
/// `s` is non-NULL and was produced by this library (checked best-effort via magic).
unsafe fn snapshot_ref<'a>(inst: &Instance, fname: &str, s: fmi2FMUstate) -> Result<&'a mut Snapshot, fmi2Status> {
    if s.is_null() {
        return Err(inst.reject(fname, "FMUstate is NULL"));
    }
    let p = s.cast::<Snapshot>();
    // SAFETY: per the contract `s` is a `Box<Snapshot>` from this library.
    let snap = unsafe { &mut *p };
    if snap.magic != SNAPSHOT_MAGIC {
        return Err(inst.reject(fname, "FMUstate is not an FMU state of this library"));
    }
    if snap.guid != inst.spec.guid() {
        return Err(inst.reject(
            fname,
            &format!(
                "FMUstate belongs to model '{}' (GUID {}), not to this instance's model '{}'",
                snap.model_identifier,
                snap.guid,
                inst.spec.model_identifier()
            ),
        ));
    }
    Ok(snap)
}

/// `fmi2GetFMUstate`: a new snapshot if `*FMUstate` is NULL, otherwise updates the given
/// one in place. Captures the model payload, the clock/tick counter and the
/// call-sequence state.
pub unsafe fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FmuState, |inst| {
        if let Err(s) = require_state_support(inst, F, false) {
            return s;
        }
        if FMUstate.is_null() {
            return inst.reject(F, "FMUstate (pointer to the state handle) is NULL");
        }
        let snap = match take_snapshot(inst) {
            Ok(s) => s,
            Err(e) => return inst.reject(F, &format!("saving the model state failed: {e}")),
        };
        // SAFETY: `FMUstate` is non-NULL and points to a handle slot per the contract.
        let existing = unsafe { FMUstate.read() };
        if existing.is_null() {
            let p = Box::into_raw(Box::new(snap));
            // SAFETY: as above.
            unsafe { FMUstate.write(p.cast()) };
        } else {
            // SAFETY: a non-NULL handle must be a state of this library.
            match unsafe { snapshot_ref(inst, F, existing) } {
                Ok(old) => *old = snap,
                Err(s) => return s,
            }
        }
        inst.trace(|| format!("{F}() at time {}", inst.clock.comm_time));
        fmi2Status::fmi2OK
    })
}

/// `fmi2SetFMUstate`: restores model payload, clock/tick counter and call-sequence
/// state (so it also recovers from StepFailed or Error).
pub unsafe fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FmuState, |inst| {
        if let Err(s) = require_state_support(inst, F, false) {
            return s;
        }
        // SAFETY: forwarded contract.
        let snap = match unsafe { snapshot_ref(inst, F, FMUstate) } {
            Ok(s) => s,
            Err(s) => return s,
        };
        let (state, clock) = (snap.state, snap.clock);
        if let Err(e) = inst.model.load_state(&snap.payload) {
            let e = prefixed(&e, "restoring the model state");
            return inst.fail(F, &e);
        }
        inst.state = state;
        inst.clock = clock;
        inst.strings.clear();
        inst.logger.info(
            LOG_EVENTS,
            &format!("FMU state restored (state {state}, time {})", clock.comm_time),
        );
        fmi2Status::fmi2OK
    })
}

/// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to NULL (NULL handle is a no-op).
pub unsafe fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FreeFmuState, |inst| {
        if FMUstate.is_null() {
            return inst.reject(F, "FMUstate (pointer to the state handle) is NULL");
        }
        // SAFETY: non-NULL slot per the contract.
        let handle = unsafe { FMUstate.read() };
        if handle.is_null() {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: a non-NULL handle must be a state of this library.
        if let Err(s) = unsafe { snapshot_ref(inst, F, handle) } {
            return s;
        }
        let p = handle.cast::<Snapshot>();
        // SAFETY: `p` came from `Box::into_raw` (get/deserialize) and is freed once:
        // we clear the magic and the caller's handle.
        unsafe {
            (*p).magic = 0;
            drop(Box::from_raw(p));
            FMUstate.write(ptr::null_mut());
        }
        fmi2Status::fmi2OK
    })
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FmuState, |inst| {
        if let Err(s) = require_state_support(inst, F, true) {
            return s;
        }
        if size.is_null() {
            return inst.reject(F, "size is NULL");
        }
        // SAFETY: forwarded contract.
        let snap = match unsafe { snapshot_ref(inst, F, FMUstate) } {
            Ok(s) => s,
            Err(s) => return s,
        };
        // SAFETY: non-NULL output pointer per the contract.
        unsafe { size.write(snap.serialized_len()) };
        fmi2Status::fmi2OK
    })
}

/// `fmi2SerializeFMUstate`: `size` must equal `fmi2SerializedFMUstateSize`.
pub unsafe fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FmuState, |inst| {
        if let Err(s) = require_state_support(inst, F, true) {
            return s;
        }
        // SAFETY: forwarded contract.
        let snap = match unsafe { snapshot_ref(inst, F, FMUstate) } {
            Ok(s) => s,
            Err(s) => return s,
        };
        let bytes = snap.serialize();
        if size != bytes.len() {
            return inst.reject(
                F,
                &format!(
                    "size {size} does not match fmi2SerializedFMUstateSize = {}",
                    bytes.len()
                ),
            );
        }
        // SAFETY: forwarded contract for `serializedState` of length `size`.
        let Some(out) = (unsafe { out_slice(serializedState.cast::<u8>(), size) }) else {
            return inst.reject(F, "serializedState is NULL");
        };
        out.copy_from_slice(&bytes);
        fmi2Status::fmi2OK
    })
}

/// `fmi2DeSerializeFMUstate`: validates magic, format version, total length and GUID,
/// then always allocates a new state into `*FMUstate`.
pub unsafe fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::FmuState, |inst| {
        if let Err(s) = require_state_support(inst, F, true) {
            return s;
        }
        if FMUstate.is_null() {
            return inst.reject(F, "FMUstate (pointer to the state handle) is NULL");
        }
        // SAFETY: forwarded contract for `serializedState` of length `size`.
        let Some(bytes) = (unsafe { in_slice(serializedState.cast::<u8>(), size) }) else {
            return inst.reject(F, "serializedState is NULL");
        };
        match Snapshot::deserialize(bytes, inst.spec.guid()) {
            Ok(snap) => {
                let p = Box::into_raw(Box::new(snap));
                // SAFETY: non-NULL slot per the contract.
                unsafe { FMUstate.write(p.cast()) };
                fmi2Status::fmi2OK
            }
            Err(e) => inst.reject(F, &e.to_string()),
        }
    })
}

/// `fmi2GetDirectionalDerivative`: not supported (logs, `fmi2Error`).
pub unsafe fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetDirectionalDerivative",
            "this FMU does not provide directional derivatives \
             (providesDirectionalDerivative=\"false\")",
        )
    }
}

// ---------------------------------------------------------------------------------------
// Co-Simulation

/// `fmi2SetRealInputDerivatives`: not supported (logs, `fmi2Error`).
pub unsafe fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported(
            c,
            "fmi2SetRealInputDerivatives",
            "inputs are sampled and held, input derivatives are not used \
             (canInterpolateInputs=\"false\")",
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (logs, `fmi2Error`).
pub unsafe fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetRealOutputDerivatives",
            "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
        )
    }
}

/// `fmi2DoStep`: see the crate docs ("Tick rule").
pub unsafe fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2DoStep";
    let (t, h) = (currentCommunicationPoint, communicationStepSize);
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, F, Call::DoStep, |inst| {
        inst.trace(|| {
            format!(
                "{F}(currentCommunicationPoint = {t}, communicationStepSize = {h}, \
                     noSetFMUStatePriorToCurrentPoint = {noSetFMUStatePriorToCurrentPoint})"
            )
        });
        let info = inst.spec.info();
        let dt = info.tick;
        let plan = match inst.clock.plan_step(t, h, dt, info.step_policy) {
            Ok(p) => p,
            Err(e) => return inst.reject(F, &e.to_string()),
        };
        let step_start = inst.clock.comm_time;
        while inst.clock.ticks < plan.target_ticks {
            let n = inst.clock.ticks;
            let tick = Tick {
                index: n,
                time: inst.clock.tick_time(n, dt),
                dt,
            };
            match inst.model.tick(&tick) {
                Ok(()) => inst.clock.ticks = n + 1,
                Err(StepError::Discard(msg)) => {
                    let reached = tick.time.max(step_start);
                    inst.clock.comm_time = reached;
                    inst.clock.last_successful_time = reached;
                    inst.clock.terminate_requested = true;
                    inst.state = State::StepFailed;
                    inst.logger.discard(&format!(
                        "{F}: tick {n} at t = {} discarded by the model: {msg}; last \
                             successful time {reached}",
                        tick.time
                    ));
                    return fmi2Status::fmi2Discard;
                }
                Err(StepError::Error(e)) => {
                    let e = prefixed(&e, &format!("tick {n} at t = {}", tick.time));
                    return inst.fail(F, &e);
                }
            }
        }
        inst.clock.comm_time = plan.end_time;
        inst.clock.last_successful_time = plan.end_time;
        fmi2Status::fmi2OK
    })
}

/// `fmi2CancelStep`: not supported (logs, `fmi2Error`): `fmi2DoStep` is synchronous.
pub unsafe fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported(
            c,
            "fmi2CancelStep",
            "fmi2DoStep is synchronous (canRunAsynchronuously=\"false\"), so there is never \
             a step in progress to cancel",
        )
    }
}

fn status_kind_name(kind: fmi2StatusKind) -> Option<&'static str> {
    Some(match kind {
        fmi2DoStepStatus => "fmi2DoStepStatus",
        fmi2PendingStatus => "fmi2PendingStatus",
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        fmi2Terminated => "fmi2Terminated",
        _ => return None,
    })
}

/// Shared logic of the status getters: `provide` answers the one kind a function
/// supports; every other valid kind is `fmi2Discard`, an invalid kind `fmi2Error`.
///
/// # Safety
/// See the module docs.
unsafe fn get_status<T, P>(
    c: fmi2Component,
    fname: &'static str,
    kind: fmi2StatusKind,
    value: *mut T,
    supported: Option<fmi2StatusKind>,
    provide: P,
) -> fmi2Status
where
    P: FnOnce(&Instance) -> T,
{
    // SAFETY: forwarded contract.
    guarded(unsafe { live(c) }, fname, Call::GetStatus, |inst| {
        let Some(kind_name) = status_kind_name(kind) else {
            return inst.reject(fname, &format!("invalid fmi2StatusKind {kind}"));
        };
        if supported != Some(kind) {
            inst.logger.discard(&format!(
                "{fname}: {kind_name} is not available (fmi2DoStep is synchronous; only \
                     fmi2GetRealStatus(fmi2LastSuccessfulTime) and \
                     fmi2GetBooleanStatus(fmi2Terminated) are provided)"
            ));
            return fmi2Status::fmi2Discard;
        }
        if value.is_null() {
            return inst.reject(fname, "value is NULL");
        }
        let v = provide(inst);
        // SAFETY: non-NULL output pointer per the contract.
        unsafe { value.write(v) };
        fmi2Status::fmi2OK
    })
}

/// `fmi2GetStatus`: always `fmi2Discard` for valid kinds (no asynchronous steps).
pub unsafe fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_status(c, "fmi2GetStatus", s, value, None, |_| fmi2Status::fmi2OK) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` -> time of the last successful
/// communication point or, after `fmi2Discard`, of the last successful tick.
pub unsafe fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        get_status(c, "fmi2GetRealStatus", s, value, Some(fmi2LastSuccessfulTime), |i| {
            i.clock.last_successful_time
        })
    }
}

/// `fmi2GetIntegerStatus`: `fmi2Discard` for valid kinds.
pub unsafe fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_status(c, "fmi2GetIntegerStatus", s, value, None, |_| 0) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` -> true after a discarded step.
pub unsafe fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        get_status(c, "fmi2GetBooleanStatus", s, value, Some(fmi2Terminated), |i| {
            if i.clock.terminate_requested {
                fmi2True
            } else {
                fmi2False
            }
        })
    }
}

/// `fmi2GetStringStatus`: `fmi2Discard` for valid kinds (never pending).
pub unsafe fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_status(c, "fmi2GetStringStatus", s, value, None, |_| ptr::null()) }
}
