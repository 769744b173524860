//! The static description of a model type: [`ModelInfo`] and its parts.

use crate::units::UnitDefinition;
use crate::variables::VariableTable;

/// What to do when `fmi2DoStep`'s step size is not an integer number of internal ticks
/// (see the crate docs, "Tick rule").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum StepPolicy {
    /// Communication points may lie between ticks: `fmi2DoStep` runs every tick that
    /// ends at or before the new communication point (within 1e-9 relative), so the
    /// model output is held from the last tick (zero-order hold). Default.
    #[default]
    SampleAndHold,
    /// `fmi2DoStep` fails with `fmi2Error` unless `h` is an integer number of ticks
    /// (within 1e-9 relative) and communication points stay on the tick grid.
    RequireMultiple,
}

/// `<DefaultExperiment>` attributes (all optional).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// startTime
    pub start_time: Option<f64>,
    /// stopTime
    pub stop_time: Option<f64>,
    /// tolerance
    pub tolerance: Option<f64>,
    /// stepSize
    pub step_size: Option<f64>,
}

impl DefaultExperiment {
    /// From `start` to `stop` seconds in steps of `step` seconds, no tolerance.
    pub fn span(start: f64, stop: f64, step: f64) -> DefaultExperiment {
        DefaultExperiment {
            start_time: Some(start),
            stop_time: Some(stop),
            tolerance: None,
            step_size: Some(step),
        }
    }
}

/// Static description of a model type: metadata, variable table, timing and
/// capabilities. Returned by [`FmuModel::model_info`](crate::FmuModel::model_info) and
/// validated into a [`ModelSpec`](crate::ModelSpec).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: String,
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version` (of the model).
    pub version: Option<String>,
    /// `copyright`.
    pub copyright: Option<String>,
    /// `license`.
    pub license: Option<String>,
    /// Bump when the model's behaviour changes incompatibly without a table change;
    /// it is part of the GUID.
    pub interface_version: u32,
    /// The variable table (value reference = index).
    pub variables: VariableTable,
    /// Internal fixed tick in seconds (> 0), e.g. `1e-3`.
    pub tick: f64,
    /// Rule for step sizes that are not a multiple of `tick`.
    pub step_policy: StepPolicy,
    /// `<DefaultExperiment>`; if `step_size` is `None` the tick is written.
    pub default_experiment: DefaultExperiment,
    /// `canGetAndSetFMUstate`: the model implements
    /// [`FmuModel::save_state`](crate::FmuModel::save_state) /
    /// [`FmuModel::load_state`](crate::FmuModel::load_state).
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate` (requires `can_get_and_set_fmu_state`).
    pub can_serialize_fmu_state: bool,
    /// Extra log categories `(name, description)` after the standard ones.
    pub log_categories: Vec<(String, String)>,
    /// Units not in [`crate::units::KNOWN_UNITS`].
    pub extra_units: Vec<UnitDefinition>,
}

impl ModelInfo {
    /// New model info with the given name, tick (seconds) and table; no FMU-state
    /// support, no extra categories/units, empty default experiment.
    pub fn new(model_name: impl Into<String>, tick: f64, variables: VariableTable) -> ModelInfo {
        ModelInfo {
            model_name: model_name.into(),
            description: None,
            author: None,
            version: None,
            copyright: None,
            license: None,
            interface_version: 1,
            variables,
            tick,
            step_policy: StepPolicy::default(),
            default_experiment: DefaultExperiment::default(),
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            log_categories: Vec::new(),
            extra_units: Vec::new(),
        }
    }

    /// Sets the description.
    pub fn with_description(mut self, d: impl Into<String>) -> ModelInfo {
        self.description = Some(d.into());
        self
    }

    /// Sets the interface version.
    pub fn with_interface_version(mut self, v: u32) -> ModelInfo {
        self.interface_version = v;
        self
    }

    /// Declares `canGetAndSetFMUstate` and `canSerializeFMUstate`.
    pub fn with_fmu_state(mut self, get_and_set: bool, serialize: bool) -> ModelInfo {
        self.can_get_and_set_fmu_state = get_and_set;
        self.can_serialize_fmu_state = serialize;
        self
    }

    /// Sets the default experiment.
    pub fn with_default_experiment(mut self, e: DefaultExperiment) -> ModelInfo {
        self.default_experiment = e;
        self
    }

    /// Sets the step policy.
    pub fn with_step_policy(mut self, p: StepPolicy) -> ModelInfo {
        self.step_policy = p;
        self
    }

    /// Adds a log category.
    pub fn with_log_category(mut self, name: impl Into<String>, description: impl Into<String>) -> ModelInfo {
        self.log_categories.push((name.into(), description.into()));
        self
    }

    /// Adds a unit definition.
    pub fn with_unit(mut self, unit: UnitDefinition) -> ModelInfo {
        self.extra_units.push(unit);
        self
    }
}
