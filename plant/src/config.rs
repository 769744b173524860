//! Plant configuration: integrator, sub-steps, limits, friction and sensor noise.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use pathsnap_models::RobotModel;

use crate::error::{check_finite, PlantError};

/// Time integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler: `qd += h qdd(q, qd); q += h qd`. First order, one
    /// dynamics evaluation per sub-step, bounded energy error for oscillatory motion.
    SemiImplicitEuler,
    /// Classical fourth-order Runge-Kutta: four dynamics evaluations per sub-step.
    #[default]
    Rk4,
}

impl Integrator {
    /// The name settings and summaries use (`semi_implicit_euler`, `rk4`).
    pub fn name(self) -> &'static str {
        match self {
            Integrator::SemiImplicitEuler => "semi_implicit_euler",
            Integrator::Rk4 => "rk4",
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = PlantError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "semi_implicit_euler" => Ok(Integrator::SemiImplicitEuler),
            "rk4" => Ok(Integrator::Rk4),
            _ => Err(PlantError::invalid(
                "integrator",
                format!("{s:?}"),
                "\"semi_implicit_euler\" or \"rk4\"",
            )),
        }
    }
}

/// Joint end stops: a stiff spring-damper acting only beyond a joint's position limit,
/// integrated implicitly so that it is stable for any stiffness and never lets a joint tunnel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EndStops {
    /// Whether the end stops act (default true).
    pub enabled: bool,
    /// [Nm/rad]. The default 1e6 Nm/rad lets the strongest joint (320 Nm) penetrate 0.02 deg.
    pub stiffness: f64,
    /// [Nms/rad], applied only while the joint moves further into the stop (no sticking). The
    /// default 1e4 Nms/rad stops joint 1 swinging the stretched arm (about 2 kg m^2) at
    /// 30 rad/s within ~0.4 deg: the stop is nearly an inelastic hard stop.
    pub damping: f64,
}

impl Default for EndStops {
    fn default() -> Self {
        Self {
            enabled: true,
            stiffness: 1e6,
            damping: 1e4,
        }
    }
}

/// Gaussian measurement noise on the plant's outputs, reproducible from `seed`. All standard
/// deviations zero (the default) switch noise off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Seed of the noise streams; the same seed gives the same noise on every platform.
    pub seed: u64,
    /// Joint position noise \[rad\].
    pub q_std: f64,
    /// Joint velocity noise [rad/s].
    pub qd_std: f64,
    /// External joint torque noise \[Nm\].
    pub tau_ext_std: f64,
    /// Joint torque sensor noise \[Nm\] on `PlantOutput::tau_measured`, drawn from a stream of
    /// its own (seeded from `seed`) so switching it on leaves the other signals' noise as it is.
    #[serde(default)]
    pub tau_std: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            seed: 0,
            q_std: 0.0,
            qd_std: 0.0,
            tau_ext_std: 0.0,
            tau_std: 0.0,
        }
    }
}

impl SensorNoise {
    /// The q, qd and tau_ext noise is off (the joint torque sensor's has its own stream).
    pub fn is_off(&self) -> bool {
        self.q_std == 0.0 && self.qd_std == 0.0 && self.tau_ext_std == 0.0
    }
}

/// Largest relative tool mass error: the plant's tool is at most 5 times as heavy as the
/// model's (`tool_mass_error` 4) and at least a tenth of it (-0.9).
pub const TOOL_MASS_ERROR_RANGE: (f64, f64) = (-0.9, 4.0);
/// Largest tool centre-of-mass shift per axis \[m\].
pub const TOOL_COG_ERROR_MAX: f64 = 0.2;

/// Everything about the plant that is not the robot model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "", deny_unknown_fields, default)]
pub struct PlantConfig<const N: usize> {
    /// The time integration scheme (default RK4).
    pub integrator: Integrator,
    /// Integration sub-steps per `step(dt)` call (>= 1).
    pub substeps: u32,
    /// Clamp the motor torques to the model's torque limits.
    pub torque_saturation: bool,
    /// The robot's own controller compensates gravity with the plant's model at every
    /// integration stage, and the commanded torque is added on top (as the KUKA controller
    /// does in FRI torque mode). Off by default: the thesis controller computes g itself (3.32).
    pub internal_gravity_compensation: bool,
    /// The joints' end stops beyond their position limits.
    pub end_stops: EndStops,
    /// Viscous joint friction coefficients [Nms/rad], zero = off (the default).
    pub viscous_friction: SVector<f64, N>,
    /// Measurement noise on the outputs (default off).
    pub sensor_noise: SensorNoise,
    /// The plant's tool is this much heavier than the model it is built from says (relative:
    /// 0.25 = 25 % heavier; its rotational inertia scales with it). -0.9 ..= 4; needs a tool
    /// with mass unless 0.
    pub tool_mass_error: f64,
    /// The plant's tool's centre of mass is shifted by this from the model's, in the flange
    /// frame \[m\], each entry -0.2 ..= 0.2 m; needs a tool with mass unless zero.
    pub tool_cog_error: nalgebra::Vector3<f64>,
}

impl<const N: usize> Default for PlantConfig<N> {
    fn default() -> Self {
        Self {
            integrator: Integrator::default(),
            substeps: 1,
            torque_saturation: true,
            internal_gravity_compensation: false,
            end_stops: EndStops::default(),
            viscous_friction: SVector::zeros(),
            sensor_noise: SensorNoise::default(),
            tool_mass_error: 0.0,
            tool_cog_error: nalgebra::Vector3::zeros(),
        }
    }
}

impl<const N: usize> PlantConfig<N> {
    /// Checks every value against its allowed range.
    pub fn validate(&self) -> Result<(), PlantError> {
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(PlantError::invalid("substeps", self.substeps, "1 ..= 1000"));
        }
        let es = &self.end_stops;
        for (name, v) in [("end_stops.stiffness", es.stiffness), ("end_stops.damping", es.damping)] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(PlantError::invalid(name, v, ">= 0"));
            }
        }
        check_finite("viscous_friction", self.viscous_friction.as_slice())?;
        if let Some(i) = self.viscous_friction.iter().position(|&b| b < 0.0) {
            return Err(PlantError::invalid(
                format!("viscous_friction[{i}]"),
                self.viscous_friction[i],
                ">= 0 Nms/rad",
            ));
        }
        let n = &self.sensor_noise;
        for (name, v) in [
            ("sensor_noise.q_std", n.q_std),
            ("sensor_noise.qd_std", n.qd_std),
            ("sensor_noise.tau_ext_std", n.tau_ext_std),
            ("sensor_noise.tau_std", n.tau_std),
        ] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(PlantError::invalid(name, v, ">= 0"));
            }
        }
        check_finite("tool_mass_error", &[self.tool_mass_error])?;
        let (lo, hi) = TOOL_MASS_ERROR_RANGE;
        if !(lo..=hi).contains(&self.tool_mass_error) {
            return Err(PlantError::invalid(
                "tool_mass_error",
                self.tool_mass_error,
                format!("{lo} ..= {hi} (relative: 0.25 = the tool is 25 % heavier than its model)"),
            ));
        }
        check_finite("tool_cog_error", self.tool_cog_error.as_slice())?;
        if let Some(i) = self.tool_cog_error.iter().position(|c| c.abs() > TOOL_COG_ERROR_MAX) {
            return Err(PlantError::invalid(
                format!("tool_cog_error[{i}]"),
                format!("{} m", self.tool_cog_error[i]),
                format!("-{TOOL_COG_ERROR_MAX} ..= {TOOL_COG_ERROR_MAX} m (flange frame)"),
            ));
        }
        Ok(())
    }

    /// `model` with this configuration's tool mass and centre-of-mass errors applied: the
    /// robot the plant really is. Errors if an error is set on a model without a tool mass.
    pub fn apply_payload_error(&self, model: RobotModel<N>) -> Result<RobotModel<N>, PlantError> {
        if self.tool_mass_error == 0.0 && self.tool_cog_error == nalgebra::Vector3::zeros() {
            return Ok(model);
        }
        let mut tool = model.tool().clone();
        let Some(body) = tool.inertia.as_mut() else {
            return Err(PlantError::invalid(
                "tool_mass_error",
                format!(
                    "{} (tool_cog_error {:?} m) with tool {:?}",
                    self.tool_mass_error,
                    self.tool_cog_error.as_slice(),
                    tool.name
                ),
                "0 and [0, 0, 0] for a tool without mass",
            ));
        };
        let k = 1.0 + self.tool_mass_error;
        body.mass *= k;
        body.inertia_com *= k;
        body.com += self.tool_cog_error;
        Ok(model.with_tool(tool)?)
    }
}
