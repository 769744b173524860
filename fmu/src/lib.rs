//! # pathsnap-fmu: generic FMI 2.0 Co-Simulation export layer
//!
//! A model implements [`FmuModel`] (a variable table plus get/set/tick methods); a
//! `cdylib` crate invokes [`export_fmi2!`] with one or more model types and gets all 34
//! FMI 2.0 common and Co-Simulation functions as `extern "C"` symbols.
//! [`ModelSpec::model_description_xml`] generates the matching `modelDescription.xml`
//! and [`FmuPackager`] zips everything into an `.fmu`.
//!
//! ```ignore
//! // In the cdylib crate (Cargo.toml: [lib] crate-type = ["cdylib", "rlib"]):
//! pathsnap_fmu::export_fmi2!(my_crate::PlantFmu, my_crate::ControllerFmu);
//! ```
//!
//! Invoke the macro **once** per shared library. `fmi2Instantiate` picks the model by
//! GUID, so the same library can be packed into several FMUs (one per model) or each
//! model can get its own library.
//!
//! ## Call-sequence state machine
//!
//! Every instance has its own state ([`State`]). Legal calls per state (x = legal;
//! FMI 2.0.x section 4.2.4, Co-Simulation; `→` gives the state after success):
//!
//! | function | Instantiated | InitializationMode | StepComplete | StepFailed | Terminated | Error | Fatal |
//! |---|---|---|---|---|---|---|---|
//! | `fmi2GetTypesPlatform`, `fmi2GetVersion` | x | x | x | x | x | x | x |
//! | `fmi2SetDebugLogging` | x | x | x | x | x | x | |
//! | `fmi2FreeInstance` | x | x | x | x | x | x | x ¹ |
//! | `fmi2SetupExperiment` | x | | | | | | |
//! | `fmi2EnterInitializationMode` | x → InitializationMode | | | | | | |
//! | `fmi2ExitInitializationMode` | | x → StepComplete | | | | | |
//! | `fmi2DoStep` | | | x (→ StepFailed on `fmi2Discard`) | | | | |
//! | `fmi2Terminate` | | | x → Terminated | x → Terminated | | | |
//! | `fmi2Reset` | x → Instantiated | x → Instantiated | x → Instantiated | x → Instantiated | x → Instantiated | x → Instantiated | |
//! | `fmi2GetReal/Integer/Boolean/String` | | x | x | x | x | x | |
//! | `fmi2SetReal/Integer/Boolean/String` ² | x | x | x | | | | |
//! | `fmi2Get/SetFMUstate`, `fmi2SerializedFMUstateSize`, `fmi2(De)SerializeFMUstate` ³ | x | x | x | x | x | x | |
//! | `fmi2FreeFMUstate` | x | x | x | x | x | x | x ¹ |
//! | `fmi2GetStatus`, `fmi2Get{Real,Integer,Boolean,String}Status` | | | x | x | x | | |
//! | `fmi2GetDirectionalDerivative`, `fmi2SetRealInputDerivatives`, `fmi2GetRealOutputDerivatives`, `fmi2CancelStep` | unsupported: always `fmi2Error` with a logged reason | | | | | | |
//!
//! ¹ Deviation: freeing memory is always allowed. ² Per variable, on top of the state:
//! fixed parameters in Instantiated/InitializationMode only; tunable parameters and
//! inputs also in StepComplete; outputs, locals, calculated parameters, the independent
//! variable and constants never (FMI would allow setting the start of `initial`
//! exact/approx outputs/locals before initialization; this layer does not). ³ Only if
//! the model declares the capability; `fmi2SetFMUstate` restores the call-sequence
//! state that was current at `fmi2GetFMUstate`, so it also recovers StepFailed/Error.
//! *stepInProgress*/*stepCanceled* do not exist: `fmi2DoStep` is synchronous.
//!
//! ## Errors and panics
//!
//! * Problems the layer detects **before changing anything** — illegal call sequence,
//!   NULL arrays with `n > 0`, unknown value reference (the message names it), wrong
//!   type, variable not settable now, non-finite real, value outside `[min, max]`, bad
//!   step arguments, bad FMU state blob — return `fmi2Error` and log, and **leave the
//!   instance state unchanged** (the call had no effect; strict masters will stop
//!   anyway). Batched setters are validated completely before the first value is
//!   written.
//! * An `Err` from a mutating model method moves the instance to **Error** (or, for
//!   [`FmuError::fatal`], to **Fatal** with `fmi2Fatal`).
//! * A **panic** anywhere below an entry point is caught (`catch_unwind` at every
//!   `extern "C"` function), logged, and turned into `fmi2Error`; the instance moves to
//!   **Error** (its model may be half-updated, but no other instance can be affected,
//!   so `fmi2Fatal` would overstate it). `fmi2Reset` or `fmi2SetFMUstate` recover.
//!   No panic hook is installed.
//! * A NULL component returns `fmi2Error` (`fmi2FreeInstance(NULL)` is a no-op) without
//!   logging (there is no logger to use). A NULL `instanceName` is accepted as `""`
//!   with a warning; NULL `functions` or a NULL logger mean nothing is ever logged.
//!   NULL strings in `fmi2SetString` are an error.
//!
//! ## Logging
//!
//! See [`logger`]: messages are passed as the printf format string with `%` escaped
//! as `%%` and no variadic arguments; `fmi2Error`/`fmi2Fatal` messages are always
//! forwarded; other messages only if their category (or `logAll`) is enabled.
//!
//! ## Tick rule (`fmi2DoStep`)
//!
//! The model runs on a fixed internal tick `dt` ([`ModelInfo::tick`], e.g. 1 ms). The
//! layer counts completed ticks in an integer `n`; tick `n` advances the model from
//! `t0 + n·dt` to `t0 + (n+1)·dt`, with `t0` = `startTime` of `fmi2SetupExperiment`
//! (default: the default experiment's start time, else 0). Tick times are computed from
//! `n`, never accumulated, so they do not drift. `fmi2DoStep(t, h)`:
//!
//! 1. requires `t` finite and `|t − t_c| ≤ 1e-9·max(1, |t_c|)` where `t_c` is the
//!    instance's current communication point, and `h` finite and `> 0`; otherwise
//!    `fmi2Error`;
//! 2. computes `x = (t_c + h − t0)/dt`. If `x` is within `1e-9·max(1, x)` of an integer
//!    `k`, the step ends exactly on the tick grid: ticks up to `k` run and the new
//!    communication point is `t0 + k·dt` (rounding error of the master is absorbed).
//! 3. Otherwise, with [`StepPolicy::SampleAndHold`] (default) every tick that ends at or
//!    before `t_c + h` runs (`k = floor(x)`) and the new communication point is
//!    `t_c + h`: outputs are held from the last completed tick (zero-order hold) and
//!    the remaining fraction of a tick is carried to the next step — no time is lost.
//!    With [`StepPolicy::RequireMultiple`] the call fails with `fmi2Error` instead.
//! 4. A step past a defined `stopTime` (beyond the same tolerance) is an error.
//! 5. If a tick returns [`StepError::Discard`], the step stops there and returns
//!    `fmi2Discard`; the instance enters StepFailed, `fmi2GetRealStatus(
//!    fmi2LastSuccessfulTime)` reports the end time of the last successful tick (or
//!    the step's start if that is later) and `fmi2GetBooleanStatus(fmi2Terminated)`
//!    reports true. Other status kinds give `fmi2Discard`, invalid kinds `fmi2Error`.
//!
//! ## FMU state
//!
//! `fmi2GetFMUstate` returns a boxed snapshot (model payload from
//! [`FmuModel::save_state`], tick counter, times, call-sequence state);
//! serialization uses the versioned little-endian format described in [`snapshot`].
//!
//! ## Isolation
//!
//! There is no global mutable state: each instance owns its model, logger, state
//! machine, clock and string buffers. The only global is the read-only model
//! [`Registry`] built on first use by [`export_fmi2!`].
#![allow(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn, missing_docs)]

pub mod adapter;
mod clock;
mod error;
pub mod export;
pub mod ffi;
pub mod files;
mod info;
mod instance;
pub mod logger;
mod model;
pub mod pack;
pub mod params;
mod registry;
pub mod snapshot;
mod spec;
pub mod staging;
mod state;
pub mod units;
pub mod uri;
pub mod variables;
pub mod worker;
pub mod xml;

pub use clock::{tol as time_tolerance, TIME_RTOL};
pub use logger::Logger;
pub use model::{
    DefaultExperiment, Experiment, FmuError, FmuModel, InstantiateContext, ModelInfo, StepError, StepPolicy, Tick,
};
pub use pack::{FmuPackager, PackError};
pub use registry::{ModelEntry, Registry};
pub use snapshot::{StateReader, StateWriter};
pub use spec::{is_c_identifier, ModelSpec, SpecError, GUID_SCHEME};
pub use state::{Call, State};
pub use units::{BaseUnit, UnitDefinition};
pub use variables::{Causality, Initial, Value, ValueRef, VarRef, VarType, Variability, Variable, VariableTable};

/// The FMI functions generated by [`export_fmi2!`], for documentation and tests.
pub const FMI2_FUNCTION_NAMES: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// Generates the 34 distinct FMI 2.0 common + Co-Simulation functions as
/// `#[no_mangle] pub unsafe extern "C" fn fmi2…` in the invoking crate, serving the
/// listed [`FmuModel`] types (dispatch by GUID in `fmi2Instantiate`), plus a hidden
/// `__pathsnap_fmu_registry()` accessor.
///
/// ```ignore
/// pathsnap_fmu::export_fmi2!(PlantFmu);                 // one model
/// pathsnap_fmu::export_fmi2!(PlantFmu, ControllerFmu);  // several in one library
/// ```
///
/// Invoke it once, at the crate root of a `cdylib` (or of a test binary, which can then
/// call the functions directly). The generated items carry `#[allow(unsafe_code)]`, so
/// crates that `deny(unsafe_code)` can still invoke it.
#[macro_export]
macro_rules! export_fmi2 {
    ($($model:ty),+ $(,)?) => {
        /// The read-only registry of the model types this library serves.
        #[doc(hidden)]
        pub fn __pathsnap_fmu_registry() -> &'static $crate::Registry {
            static REGISTRY: ::std::sync::OnceLock<$crate::Registry> =
                ::std::sync::OnceLock::new();
            REGISTRY.get_or_init(|| {
                $crate::Registry::new(::std::vec![$($crate::ModelEntry::of::<$model>()),+])
            })
        }

        /// FMI 2.0 `fmi2GetTypesPlatform`.
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::export::fmi2GetTypesPlatform()
        }

        /// FMI 2.0 `fmi2GetVersion`.
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::export::fmi2GetVersion()
        }

        /// FMI 2.0 `fmi2SetDebugLogging`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::ffi::fmi2Component,
            loggingOn: $crate::ffi::fmi2Boolean,
            nCategories: usize,
            categories: *const $crate::ffi::fmi2String,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2SetDebugLogging(c, loggingOn, nCategories, categories) }
        }

        /// FMI 2.0 `fmi2Instantiate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case, clippy::too_many_arguments)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instanceName: $crate::ffi::fmi2String,
            fmuType: $crate::ffi::fmi2Type,
            fmuGUID: $crate::ffi::fmi2String,
            fmuResourceLocation: $crate::ffi::fmi2String,
            functions: *const $crate::ffi::fmi2CallbackFunctions,
            visible: $crate::ffi::fmi2Boolean,
            loggingOn: $crate::ffi::fmi2Boolean,
        ) -> $crate::ffi::fmi2Component {
            // SAFETY: forwarded FMI contract.
            unsafe {
                $crate::export::fmi2Instantiate(
                    __pathsnap_fmu_registry(),
                    instanceName,
                    fmuType,
                    fmuGUID,
                    fmuResourceLocation,
                    functions,
                    visible,
                    loggingOn,
                )
            }
        }

        /// FMI 2.0 `fmi2FreeInstance`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::ffi::fmi2Component) {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2FreeInstance(c) }
        }

        /// FMI 2.0 `fmi2SetupExperiment`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::ffi::fmi2Component,
            toleranceDefined: $crate::ffi::fmi2Boolean,
            tolerance: $crate::ffi::fmi2Real,
            startTime: $crate::ffi::fmi2Real,
            stopTimeDefined: $crate::ffi::fmi2Boolean,
            stopTime: $crate::ffi::fmi2Real,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe {
                $crate::export::fmi2SetupExperiment(
                    c,
                    toleranceDefined,
                    tolerance,
                    startTime,
                    stopTimeDefined,
                    stopTime,
                )
            }
        }

        $crate::__export_fmi2_simple!(fmi2EnterInitializationMode);
        $crate::__export_fmi2_simple!(fmi2ExitInitializationMode);
        $crate::__export_fmi2_simple!(fmi2Terminate);
        $crate::__export_fmi2_simple!(fmi2Reset);
        $crate::__export_fmi2_simple!(fmi2CancelStep);

        $crate::__export_fmi2_values!(fmi2GetReal, *mut $crate::ffi::fmi2Real);
        $crate::__export_fmi2_values!(fmi2GetInteger, *mut $crate::ffi::fmi2Integer);
        $crate::__export_fmi2_values!(fmi2GetBoolean, *mut $crate::ffi::fmi2Boolean);
        $crate::__export_fmi2_values!(fmi2GetString, *mut $crate::ffi::fmi2String);
        $crate::__export_fmi2_values!(fmi2SetReal, *const $crate::ffi::fmi2Real);
        $crate::__export_fmi2_values!(fmi2SetInteger, *const $crate::ffi::fmi2Integer);
        $crate::__export_fmi2_values!(fmi2SetBoolean, *const $crate::ffi::fmi2Boolean);
        $crate::__export_fmi2_values!(fmi2SetString, *const $crate::ffi::fmi2String);

        /// FMI 2.0 `fmi2GetFMUstate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::ffi::fmi2Component,
            FMUstate: *mut $crate::ffi::fmi2FMUstate,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2GetFMUstate(c, FMUstate) }
        }

        /// FMI 2.0 `fmi2SetFMUstate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::ffi::fmi2Component,
            FMUstate: $crate::ffi::fmi2FMUstate,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2SetFMUstate(c, FMUstate) }
        }

        /// FMI 2.0 `fmi2FreeFMUstate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::ffi::fmi2Component,
            FMUstate: *mut $crate::ffi::fmi2FMUstate,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2FreeFMUstate(c, FMUstate) }
        }

        /// FMI 2.0 `fmi2SerializedFMUstateSize`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::ffi::fmi2Component,
            FMUstate: $crate::ffi::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2SerializedFMUstateSize(c, FMUstate, size) }
        }

        /// FMI 2.0 `fmi2SerializeFMUstate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::ffi::fmi2Component,
            FMUstate: $crate::ffi::fmi2FMUstate,
            serializedState: *mut $crate::ffi::fmi2Byte,
            size: usize,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2SerializeFMUstate(c, FMUstate, serializedState, size) }
        }

        /// FMI 2.0 `fmi2DeSerializeFMUstate`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::ffi::fmi2Component,
            serializedState: *const $crate::ffi::fmi2Byte,
            size: usize,
            FMUstate: *mut $crate::ffi::fmi2FMUstate,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2DeSerializeFMUstate(c, serializedState, size, FMUstate) }
        }

        /// FMI 2.0 `fmi2GetDirectionalDerivative` (unsupported: `fmi2Error`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::ffi::fmi2Component,
            vUnknown_ref: *const $crate::ffi::fmi2ValueReference,
            nUnknown: usize,
            vKnown_ref: *const $crate::ffi::fmi2ValueReference,
            nKnown: usize,
            dvKnown: *const $crate::ffi::fmi2Real,
            dvUnknown: *mut $crate::ffi::fmi2Real,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe {
                $crate::export::fmi2GetDirectionalDerivative(
                    c,
                    vUnknown_ref,
                    nUnknown,
                    vKnown_ref,
                    nKnown,
                    dvKnown,
                    dvUnknown,
                )
            }
        }

        /// FMI 2.0 `fmi2SetRealInputDerivatives` (unsupported: `fmi2Error`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::ffi::fmi2Component,
            vr: *const $crate::ffi::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ffi::fmi2Integer,
            value: *const $crate::ffi::fmi2Real,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2SetRealInputDerivatives(c, vr, nvr, order, value) }
        }

        /// FMI 2.0 `fmi2GetRealOutputDerivatives` (unsupported: `fmi2Error`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::ffi::fmi2Component,
            vr: *const $crate::ffi::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::ffi::fmi2Integer,
            value: *mut $crate::ffi::fmi2Real,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::fmi2GetRealOutputDerivatives(c, vr, nvr, order, value) }
        }

        /// FMI 2.0 `fmi2DoStep`.
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::ffi::fmi2Component,
            currentCommunicationPoint: $crate::ffi::fmi2Real,
            communicationStepSize: $crate::ffi::fmi2Real,
            noSetFMUStatePriorToCurrentPoint: $crate::ffi::fmi2Boolean,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe {
                $crate::export::fmi2DoStep(
                    c,
                    currentCommunicationPoint,
                    communicationStepSize,
                    noSetFMUStatePriorToCurrentPoint,
                )
            }
        }

        $crate::__export_fmi2_status!(fmi2GetStatus, $crate::ffi::fmi2Status);
        $crate::__export_fmi2_status!(fmi2GetRealStatus, $crate::ffi::fmi2Real);
        $crate::__export_fmi2_status!(fmi2GetIntegerStatus, $crate::ffi::fmi2Integer);
        $crate::__export_fmi2_status!(fmi2GetBooleanStatus, $crate::ffi::fmi2Boolean);
        $crate::__export_fmi2_status!(fmi2GetStringStatus, $crate::ffi::fmi2String);
    };
}

/// Implementation detail of [`export_fmi2!`]: `fmi2Status f(fmi2Component)`.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_simple {
    ($name:ident) => {
        /// FMI 2.0 function (see `pathsnap_fmu::export`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::$name(c) }
        }
    };
}

/// Implementation detail of [`export_fmi2!`]: the typed getters/setters.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_values {
    ($name:ident, $value:ty) => {
        /// FMI 2.0 function (see `pathsnap_fmu::export`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::fmi2Component,
            vr: *const $crate::ffi::fmi2ValueReference,
            nvr: usize,
            value: $value,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::$name(c, vr, nvr, value) }
        }
    };
}

/// Implementation detail of [`export_fmi2!`]: the status getters.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_status {
    ($name:ident, $value:ty) => {
        /// FMI 2.0 function (see `pathsnap_fmu::export`).
        ///
        /// # Safety
        /// FMI 2.0 calling contract (see `pathsnap_fmu::export`).
        #[allow(unsafe_code, non_snake_case)]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::fmi2Component,
            s: $crate::ffi::fmi2StatusKind,
            value: *mut $value,
        ) -> $crate::ffi::fmi2Status {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::export::$name(c, s, value) }
        }
    };
}
