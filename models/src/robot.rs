//! A serial robot with `N` revolute joints in the thesis's kinematic convention (2.2):
//! `H_{i-1,i} = Trans_y(d_iy) Trans_z(d_iz) Rot_x(alpha_i) Rot_z(q_i)`.

use nalgebra::{Matrix3, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{finite, finite_all, ModelError};
use crate::inertia::RigidBodyInertia;

/// The fixed part of one joint transform, (2.2): `Trans_y(d_y) Trans_z(d_z) Rot_x(alpha)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointGeometry {
    /// \[m\]
    pub d_y: f64,
    /// \[m\]
    pub d_z: f64,
    /// \[rad\]
    pub alpha: f64,
}

/// Limits of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// \[rad\]
    pub position_min: f64,
    /// \[rad\]
    pub position_max: f64,
    /// Symmetric velocity limit [rad/s].
    pub velocity_max: f64,
    /// Symmetric torque limit \[Nm\].
    pub torque_max: f64,
}

/// A rigid tool on the flange: optional mass properties in the flange frame and the TCP pose
/// in the flange frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tool {
    /// The tool's name (`drill`, `none`, or a user's).
    pub name: String,
    /// Mass properties in the flange frame E; `None` for a massless tool ("no tool").
    pub inertia: Option<RigidBodyInertia>,
    /// TCP position in the flange frame \[m\].
    pub flange_tcp_pos: Vector3<f64>,
    /// TCP orientation in the flange frame.
    pub flange_tcp_rot: Matrix3<f64>,
}

impl Tool {
    /// No tool: the TCP is the flange.
    pub fn none() -> Self {
        Self {
            name: "none".into(),
            inertia: None,
            flange_tcp_pos: Vector3::zeros(),
            flange_tcp_rot: Matrix3::identity(),
        }
    }
}

/// Everything needed to build a [`RobotModel`]; serde-able so other arms can be described in
/// data. Link `i`'s inertia is expressed in the frame after `Rot_z(q_i)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec<const N: usize> {
    /// The arm's name.
    pub name: String,
    /// Each joint's geometry (the fixed transform before it).
    #[serde(with = "serde_arrays")]
    pub joints: [JointGeometry; N],
    /// Each joint's position, velocity and torque limits.
    #[serde(with = "serde_arrays")]
    pub limits: [JointLimits; N],
    /// Each link's mass properties, in the frame after `Rot_z(q_i)`.
    #[serde(with = "serde_arrays")]
    pub links: [RigidBodyInertia; N],
    /// Flange frame E relative to the last joint frame: `Trans_z(flange_d_z)` \[m\].
    pub flange_d_z: f64,
    /// The tool on the flange.
    pub tool: Tool,
    /// Gravity in the base frame [m/s^2].
    pub gravity: Vector3<f64>,
}

/// A validated, immutable robot model. Build it with [`RobotModel::new`]; the algorithms take it
/// by reference together with a [`crate::Data`] workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel<const N: usize> {
    spec: RobotSpec<N>,
    /// `Trans_y Trans_z` offsets of each joint in its parent frame.
    pub(crate) joint_offset: [Vector3<f64>; N],
    /// `(cos alpha_i, sin alpha_i)` of each joint's `Rot_x`.
    pub(crate) joint_alpha_cs: [(f64, f64); N],
    /// Link inertias used by the dynamics: the arm's links, with the tool merged into the last.
    pub(crate) bodies: [RigidBodyInertia; N],
    /// TCP pose in the last joint frame.
    pub(crate) last_tcp_pos: Vector3<f64>,
    pub(crate) last_tcp_rot: Matrix3<f64>,
    /// Tool COG in the last joint frame (for the tool-weight check); `None` without a tool.
    pub(crate) last_tool_cog: Option<Vector3<f64>>,
    pub(crate) q_min: SVector<f64, N>,
    pub(crate) q_max: SVector<f64, N>,
    pub(crate) qd_max: SVector<f64, N>,
    pub(crate) tau_max: SVector<f64, N>,
}

impl<const N: usize> RobotModel<N> {
    /// Validates `spec` (finite numbers, physical inertias, `min < max` limits, positive
    /// velocity and torque limits, an orthonormal TCP rotation) and precomputes the constant
    /// parts of the kinematics.
    pub fn new(spec: RobotSpec<N>) -> Result<Self, ModelError> {
        if N == 0 {
            return Err(ModelError::new("joints", 0, "at least one joint"));
        }
        let mut joint_offset = [Vector3::zeros(); N];
        let mut joint_alpha_cs = [(1.0, 0.0); N];
        let mut bodies = spec.links;
        let mut q_min = SVector::<f64, N>::zeros();
        let mut q_max = SVector::<f64, N>::zeros();
        let mut qd_max = SVector::<f64, N>::zeros();
        let mut tau_max = SVector::<f64, N>::zeros();
        for i in 0..N {
            let j = &spec.joints[i];
            finite(&format!("joints[{i}].d_y"), j.d_y)?;
            finite(&format!("joints[{i}].d_z"), j.d_z)?;
            finite(&format!("joints[{i}].alpha"), j.alpha)?;
            joint_offset[i] = Vector3::new(0.0, j.d_y, j.d_z);
            joint_alpha_cs[i] = (j.alpha.cos(), j.alpha.sin());

            let l = &spec.limits[i];
            let f = |n: &str| format!("limits[{i}].{n}");
            finite(&f("position_min"), l.position_min)?;
            finite(&f("position_max"), l.position_max)?;
            if l.position_min >= l.position_max {
                return Err(ModelError::new(
                    f("position_min"),
                    format!("{} rad (position_max {} rad)", l.position_min, l.position_max),
                    "position_min < position_max",
                ));
            }
            for (name, v, unit) in [
                ("velocity_max", l.velocity_max, "rad/s"),
                ("torque_max", l.torque_max, "Nm"),
            ] {
                finite(&f(name), v)?;
                if v <= 0.0 {
                    return Err(ModelError::new(
                        f(name),
                        format!("{v} {unit}"),
                        format!("{name} > 0 {unit}"),
                    ));
                }
            }
            q_min[i] = l.position_min;
            q_max[i] = l.position_max;
            qd_max[i] = l.velocity_max;
            tau_max[i] = l.torque_max;

            let b = &spec.links[i];
            bodies[i] = RigidBodyInertia::new(&format!("links[{i}]"), b.mass, b.com, b.inertia_com)?;
        }
        finite("flange_d_z", spec.flange_d_z)?;
        finite_all("gravity", spec.gravity.as_slice())?;
        finite_all("tool.flange_tcp_pos", spec.tool.flange_tcp_pos.as_slice())?;
        finite_all("tool.flange_tcp_rot", spec.tool.flange_tcp_rot.as_slice())?;
        let r = &spec.tool.flange_tcp_rot;
        let ortho = (r.transpose() * r - Matrix3::identity()).abs().max();
        if ortho > 1e-9 || r.determinant() < 0.0 {
            return Err(ModelError::new(
                "tool.flange_tcp_rot",
                format!("|R^T R - I| = {ortho:e}, det = {}", r.determinant()),
                "a rotation matrix (orthonormal, det = +1)",
            ));
        }
        let flange = Vector3::new(0.0, 0.0, spec.flange_d_z);
        let mut last_tool_cog = None;
        if let Some(t) = &spec.tool.inertia {
            let t = RigidBodyInertia::new("tool.inertia", t.mass, t.com, t.inertia_com)?;
            let in_last = t.transformed(&Matrix3::identity(), &flange);
            last_tool_cog = Some(in_last.com);
            bodies[N - 1] = bodies[N - 1].combined(&in_last);
        }
        Ok(Self {
            last_tcp_pos: flange + spec.tool.flange_tcp_pos,
            last_tcp_rot: spec.tool.flange_tcp_rot,
            joint_offset,
            joint_alpha_cs,
            bodies,
            last_tool_cog,
            q_min,
            q_max,
            qd_max,
            tau_max,
            spec,
        })
    }

    /// The specification the model was built from.
    pub fn spec(&self) -> &RobotSpec<N> {
        &self.spec
    }
    /// The arm's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }
    /// The tool on the flange.
    pub fn tool(&self) -> &Tool {
        &self.spec.tool
    }
    /// Gravity in the base frame [m/s^2].
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.spec.gravity
    }
    /// Lower joint position limits \[rad\].
    pub fn q_min(&self) -> &SVector<f64, N> {
        &self.q_min
    }
    /// Upper joint position limits \[rad\].
    pub fn q_max(&self) -> &SVector<f64, N> {
        &self.q_max
    }
    /// Joint velocity limits [rad/s].
    pub fn qd_max(&self) -> &SVector<f64, N> {
        &self.qd_max
    }
    /// Joint torque limits \[Nm\].
    pub fn tau_max(&self) -> &SVector<f64, N> {
        &self.tau_max
    }
    /// Link inertias as the dynamics see them (tool merged into the last link).
    pub fn bodies(&self) -> &[RigidBodyInertia; N] {
        &self.bodies
    }
    /// Total moving mass including the tool \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
    /// The tool's COG in the last joint frame, if the tool has mass.
    pub fn tool_cog_in_last_link(&self) -> Option<Vector3<f64>> {
        self.last_tool_cog
    }
    /// TCP pose in the last joint frame.
    pub fn tcp_in_last_link(&self) -> (Matrix3<f64>, Vector3<f64>) {
        (self.last_tcp_rot, self.last_tcp_pos)
    }
    /// Flange position in the last joint frame.
    pub fn flange_in_last_link(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.spec.flange_d_z)
    }
    /// A copy of this model with a different tool.
    pub fn with_tool(&self, tool: Tool) -> Result<Self, ModelError> {
        let mut spec = self.spec.clone();
        spec.tool = tool;
        Self::new(spec)
    }
}

/// serde support for `[T; N]` with a const-generic `N` (serde implements arrays only up to 32
/// through macros, and not generically).
mod serde_arrays {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize, const N: usize>(a: &[T; N], s: S) -> Result<S::Ok, S::Error> {
        a.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        d: D,
    ) -> Result<[T; N], D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        let len = v.len();
        v.try_into()
            .map_err(|_| D::Error::custom(format!("expected an array of {N} entries, found {len}")))
    }
}
