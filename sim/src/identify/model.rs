//! What the identification is asked to do and what it finds: its options, its report and the
//! identified model that can be stored and installed in another controller.

use nalgebra::Vector3;
use pathsnap_models::{BaseParameters, Tool};
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// How the identification runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifyOptions {
    /// Number of measurement poses, 3 ..= 40.
    pub poses: usize,
    /// Time to settle at a pose before measuring \[s\], 0.2 ..= 10.
    pub settle_time: f64,
    /// Time over which the torques are averaged \[s\], 0.05 ..= 10.
    pub average_time: f64,
    /// Shortest move between poses \[s\], 0.5 ..= 20 (longer moves keep 0.5 rad/s peak speed).
    pub move_time: f64,
    /// Pole of the joint-space hold's PID, `(s + omega)^3` [rad/s], 5 ..= 40.
    pub omega: f64,
    /// Smallest distance of the robot and drill to a panel, and of the links to the floor, at
    /// and between the poses \[m\], 0.02 ..= 0.5.
    pub clearance: f64,
    /// Install the identified load data (tool mass and centre of mass) in the controller.
    pub install_load: bool,
    /// Install the identified base gravity parameters in the controller (its g(q)).
    pub install_gravity: bool,
    /// Seeds the candidate poses.
    pub seed: u64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            poses: 12,
            settle_time: 1.5,
            average_time: 1.0,
            move_time: 2.5,
            omega: 15.0,
            clearance: 0.12,
            install_load: true,
            install_gravity: true,
            seed: 1,
        }
    }
}

impl IdentifyOptions {
    /// Checks every option against its documented range.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(3..=40).contains(&self.poses) {
            return Err(SimError::invalid("identify.poses", self.poses, "3 ..= 40"));
        }
        for (name, v, lo, hi, unit) in [
            ("identify.settle_time", self.settle_time, 0.2, 10.0, "s"),
            ("identify.average_time", self.average_time, 0.05, 10.0, "s"),
            ("identify.move_time", self.move_time, 0.5, 20.0, "s"),
            ("identify.omega", self.omega, 5.0, 40.0, "rad/s"),
            ("identify.clearance", self.clearance, 0.02, 0.5, "m"),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(SimError::invalid(
                    name,
                    format!("{v} {unit}"),
                    format!("{lo} ..= {hi} {unit}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the identification found (and what it installed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyReport {
    /// Tool mass \[kg\] and its standard deviation.
    pub mass: f64,
    /// Standard deviation of the tool mass \[kg\].
    pub mass_std: f64,
    /// Tool centre of mass in the flange frame \[m\] and its standard deviations.
    pub cog: [f64; 3],
    /// Standard deviations of the centre of mass \[m\].
    pub cog_std: [f64; 3],
    /// Base gravity parameters (names in `base_names`) [kg m].
    pub base_params: Vec<f64>,
    /// Standard deviations of the base gravity parameters [kg m].
    pub base_std: Vec<f64>,
    /// The base gravity parameters' names.
    pub base_names: Vec<String>,
    /// RMS residual of the base-parameter fit \[Nm\].
    pub residual_nm: f64,
    /// RMS residual of the load-data fit (includes the arm model's error) \[Nm\].
    pub load_residual_nm: f64,
    /// Condition number of the base regressor of the poses.
    pub condition: f64,
    /// Condition number of the load-data regressor.
    pub load_condition: f64,
    /// The poses \[rad\].
    pub poses: Vec<[f64; 7]>,
    /// Largest joint speed while measuring [rad/s] (how still "at rest" was).
    pub max_speed_measuring: f64,
    /// Simulated time the identification took \[s\].
    pub duration: f64,
    /// Whether the load data were installed in the controller.
    pub installed_load: bool,
    /// Whether the base gravity parameters were installed in the controller.
    pub installed_gravity: bool,
}

/// The identified model in a form that can be stored and installed in another controller of
/// the same robot: the tool's load data and the base gravity parameters (by name, so a
/// controller with other kinematics refuses them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiedModel {
    /// `"pathsnap-identified-model/1"`.
    pub format: String,
    /// Tool mass \[kg\].
    pub tool_mass: f64,
    /// Tool centre of mass in the flange frame \[m\].
    pub tool_cog: [f64; 3],
    /// The base gravity parameters' names and values [kg m].
    pub base_names: Vec<String>,
    /// The base gravity parameters' values [kg m], in the order of `base_names`.
    pub base_params: Vec<f64>,
}

/// The `format` of an [`IdentifiedModel`].
pub const IDENTIFIED_MODEL_FORMAT: &str = "pathsnap-identified-model/1";

/// Why a text is not an identified model ([`IdentifiedModel::from_json`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifiedModelError {
    /// Not JSON at all.
    #[error("not JSON: {0}")]
    NotJson(String),
    /// JSON, but not an object.
    #[error("not a JSON object (expected the output of `pathsnap identify`)")]
    NotAnObject,
    /// An object without the fields of an identified model, or with others.
    #[error("not an identified model (fields format, tool_mass, tool_cog, base_names, base_params): {0}")]
    Fields(String),
    /// A tool mass that is not finite and positive, or a non-finite centre of mass.
    #[error("tool_mass {mass} kg, tool_cog {cog:?} m (allowed: a finite mass > 0 and a finite centre of mass)")]
    Load {
        /// The mass given \[kg\].
        mass: f64,
        /// The centre of mass given \[m\].
        cog: [f64; 3],
    },
}

impl IdentifiedModel {
    /// The identified model of a JSON text: what `pathsnap identify --out` writes (its
    /// `report` is ignored) or the model alone. Checks the fields and the load data (a finite
    /// mass > 0, a finite centre of mass); the format and the base set are checked by
    /// [`IdentifiedModel::install`], against the controller they go into.
    pub fn from_json(text: &str) -> Result<Self, IdentifiedModelError> {
        let mut v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| IdentifiedModelError::NotJson(e.to_string()))?;
        v.as_object_mut()
            .ok_or(IdentifiedModelError::NotAnObject)?
            .remove("report");
        let model: IdentifiedModel =
            serde_json::from_value(v).map_err(|e| IdentifiedModelError::Fields(e.to_string()))?;
        let (mass, cog) = (model.tool_mass, model.tool_cog);
        if !(mass.is_finite() && mass > 0.0) || cog.iter().any(|c| !c.is_finite()) {
            return Err(IdentifiedModelError::Load { mass, cog });
        }
        Ok(model)
    }

    /// Installs the load data (the controller's tool with this mass and centre of mass, its
    /// rotational inertia scaled with the mass) and, if `gravity`, the base gravity parameters
    /// in `ctrl`. Checks the format, the numbers and that the names are the base set of the
    /// controller's model.
    pub fn install(
        &self,
        ctrl: &mut pathsnap_control::Controller<7>,
        load: bool,
        gravity: bool,
    ) -> Result<(), SimError> {
        if self.format != IDENTIFIED_MODEL_FORMAT {
            return Err(SimError::invalid(
                "identified model format",
                format!("{:?}", self.format),
                format!("{IDENTIFIED_MODEL_FORMAT:?}"),
            ));
        }
        let model = ctrl.model().clone();
        let base = BaseParameters::of_model(&model);
        if self.base_names != base.names() || self.base_params.len() != base.len() {
            return Err(SimError::invalid(
                "identified model base_names",
                format!("{} names, {} values", self.base_names.len(), self.base_params.len()),
                format!(
                    "the base parameters of the controller's model: {}",
                    base.names().join(", ")
                ),
            ));
        }
        crate::error::check_finite("identified model base_params", &self.base_params)?;
        if load {
            let mut tool: Tool = model.tool().clone();
            let cog = Vector3::from(self.tool_cog);
            let inertia = match tool.inertia {
                Some(b) => pathsnap_models::RigidBodyInertia::new(
                    "identified model tool",
                    self.tool_mass,
                    cog,
                    b.inertia_com * (self.tool_mass / b.mass),
                )?,
                None => pathsnap_models::RigidBodyInertia::solid_box(
                    "identified model tool",
                    self.tool_mass,
                    cog,
                    Vector3::from(pathsnap_models::iiwa14::DRILL_BOX_EDGES),
                )?,
            };
            tool.inertia = Some(inertia);
            ctrl.set_model(model.with_tool(tool)?)?;
        }
        if gravity {
            let eq = base.equivalent(&self.base_params).ok_or_else(|| {
                SimError::invalid("identified model base_params", "length", "one value per base parameter")
            })?;
            ctrl.set_gravity_parameters(Some(eq))?;
        }
        Ok(())
    }
}

impl IdentifyReport {
    /// What was identified, to store and install elsewhere.
    pub fn model(&self) -> IdentifiedModel {
        IdentifiedModel {
            format: IDENTIFIED_MODEL_FORMAT.into(),
            tool_mass: self.mass,
            tool_cog: self.cog,
            base_names: self.base_names.clone(),
            base_params: self.base_params.clone(),
        }
    }
}
