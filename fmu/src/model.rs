//! The model-facing API: [`FmuModel`] and the context types.

pub use crate::error::{FmuError, StepError};
pub use crate::info::{DefaultExperiment, ModelInfo, StepPolicy};
use crate::logger::Logger;
use crate::spec::{ModelSpec, SpecError};
use crate::variables::ValueRef;
use std::path::Path;

/// What the model gets at instantiation (and at reset).
#[derive(Debug)]
pub struct InstantiateContext<'a> {
    /// `instanceName` (NULL is treated as `""`).
    pub instance_name: &'a str,
    /// The resources directory decoded from `fmuResourceLocation` (`None` if it was
    /// NULL, empty or not a usable `file:` URI — the latter is logged as a warning).
    pub resources: Option<&'a Path>,
    /// `visible`.
    pub visible: bool,
    /// The instance's logger; clone it to log later.
    pub logger: &'a Logger,
    /// The validated spec of this model type (table, GUID, ...).
    pub spec: &'a ModelSpec,
}

/// Arguments of `fmi2SetupExperiment`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    /// startTime (the tick grid starts here).
    pub start_time: f64,
    /// stopTime if defined.
    pub stop_time: Option<f64>,
    /// tolerance if defined.
    pub tolerance: Option<f64>,
}

/// One internal tick: advance the model from `time` to `time + dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Number of ticks completed before this one (0 for the first tick).
    pub index: u64,
    /// Start time of the tick: `start_time + index * dt` (computed, never accumulated).
    pub time: f64,
    /// Tick length in seconds ([`ModelInfo::tick`]).
    pub dt: f64,
}

impl Tick {
    /// End time of the tick: `start_time + (index + 1) * dt`.
    pub fn end_time(&self) -> f64 {
        self.time + self.dt
    }
}

/// A model type exported through FMI 2.0 Co-Simulation.
///
/// The layer does all FMI bookkeeping — call-sequence state machine, argument and
/// value-reference validation, variability/causality rules, non-finite input rejection,
/// min/max checks, time and tick counting, logging, panics, FMU state framing — and calls
/// these methods only with valid arguments:
///
/// * getters/setters receive a value reference that exists in the table **and has the
///   method's type**; setters are only called where the FMI rules allow setting that
///   variable, with finite values inside `[min, max]`;
/// * after [`instantiate`](Self::instantiate) and after [`reset`](Self::reset) the layer
///   applies the table's start value of every `parameter` and `input` through the
///   setters, so the table is the single source of truth for those start values;
/// * [`tick`](Self::tick) is called once per internal tick, in order.
///
/// Default method bodies: lifecycle hooks do nothing, typed getters/setters and
/// `save_state`/`load_state` return "unsupported" errors, `reset` re-instantiates.
pub trait FmuModel: Send + Sized + 'static {
    /// `modelIdentifier`: a C identifier, also the shared-library file name.
    const MODEL_IDENTIFIER: &'static str;

    /// Describes the model. Called once per process per model type (the validated
    /// [`ModelSpec`] is cached by the registry) and by tools generating the XML.
    fn model_info() -> ModelInfo;

    /// Creates an instance (`fmi2Instantiate`).
    fn instantiate(ctx: &InstantiateContext<'_>) -> Result<Self, FmuError>;

    /// Value of the Real variable `vr`.
    fn get_real(&self, vr: ValueRef) -> Result<f64, FmuError> {
        let _ = vr;
        Err(FmuError::unsupported("get_real"))
    }
    /// Sets the Real variable `vr` (finite, within min/max).
    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), FmuError> {
        let _ = (vr, value);
        Err(FmuError::unsupported("set_real"))
    }
    /// Value of the Integer variable `vr`.
    fn get_integer(&self, vr: ValueRef) -> Result<i32, FmuError> {
        let _ = vr;
        Err(FmuError::unsupported("get_integer"))
    }
    /// Sets the Integer variable `vr`.
    fn set_integer(&mut self, vr: ValueRef, value: i32) -> Result<(), FmuError> {
        let _ = (vr, value);
        Err(FmuError::unsupported("set_integer"))
    }
    /// Value of the Boolean variable `vr`.
    fn get_boolean(&self, vr: ValueRef) -> Result<bool, FmuError> {
        let _ = vr;
        Err(FmuError::unsupported("get_boolean"))
    }
    /// Sets the Boolean variable `vr`.
    fn set_boolean(&mut self, vr: ValueRef, value: bool) -> Result<(), FmuError> {
        let _ = (vr, value);
        Err(FmuError::unsupported("set_boolean"))
    }
    /// Value of the String variable `vr`.
    fn get_string(&self, vr: ValueRef) -> Result<String, FmuError> {
        let _ = vr;
        Err(FmuError::unsupported("get_string"))
    }
    /// Sets the String variable `vr`.
    fn set_string(&mut self, vr: ValueRef, value: &str) -> Result<(), FmuError> {
        let _ = (vr, value);
        Err(FmuError::unsupported("set_string"))
    }

    /// `fmi2SetupExperiment`.
    fn setup_experiment(&mut self, experiment: &Experiment) -> Result<(), FmuError> {
        let _ = experiment;
        Ok(())
    }
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        Ok(())
    }
    /// `fmi2ExitInitializationMode`: compute calculated parameters / initial outputs.
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        Ok(())
    }
    /// One internal tick.
    fn tick(&mut self, tick: &Tick) -> Result<(), StepError>;
    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<(), FmuError> {
        Ok(())
    }
    /// `fmi2Reset`: back to the state right after `instantiate` (the layer re-applies the
    /// start values afterwards). Default: `*self = Self::instantiate(ctx)?`.
    fn reset(&mut self, ctx: &InstantiateContext<'_>) -> Result<(), FmuError> {
        *self = Self::instantiate(ctx)?;
        Ok(())
    }
    /// Appends the model's complete dynamic state to `out` (position independent, no
    /// pointers; use [`crate::StateWriter`]). Required if
    /// [`ModelInfo::can_get_and_set_fmu_state`].
    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), FmuError> {
        let _ = out;
        Err(FmuError::unsupported("save_state"))
    }
    /// Restores what [`save_state`](Self::save_state) wrote. Should validate `bytes`
    /// completely before changing anything (an error moves the instance to *Error*).
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), FmuError> {
        let _ = bytes;
        Err(FmuError::unsupported("load_state"))
    }
}

impl ModelSpec {
    /// The spec of model type `M`.
    pub fn of<M: FmuModel>() -> Result<ModelSpec, SpecError> {
        ModelSpec::new(M::MODEL_IDENTIFIER, M::model_info())
    }
}
