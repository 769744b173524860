//! The model at one state as one document: what `pathsnap model --json` prints and what the
//! Python package's `pathsnap.model(q, dq, ddq)` returns. Field names are a stable interface
//! (docs/interfaces.md); extend, never rename.

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

use crate::spatial::quat_wxyz;
use crate::{
    compute_all_terms, iiwa14, kinetic_energy, potential_energy, rnea, Data, InertiaSet, ModelError, ToolKind, IIWA_DOF,
};

type Joints = SVector<f64, IIWA_DOF>;

/// The model of the iiwa at one state (`q`, `dq`, `ddq`): kinematics, dynamics, energies.
#[derive(Serialize)]
pub struct ModelReport {
    /// The robot's name.
    pub robot: String,
    /// The inertia set's name (`lbrstack_cad`, `drake_menagerie`).
    pub inertia_set: &'static str,
    /// The tool's name.
    pub tool: &'static str,
    /// Joint positions \[rad\].
    pub q: Vec<f64>,
    /// Joint velocities [rad/s].
    pub dq: Vec<f64>,
    /// Joint accelerations [rad/s^2].
    pub ddq: Vec<f64>,
    /// TCP position in the base frame \[m\].
    pub tcp_pos: [f64; 3],
    /// TCP orientation (w, x, y, z), w >= 0.
    pub tcp_quat: [f64; 4],
    /// TCP rotation matrix, rows.
    pub tcp_rot: Vec<Vec<f64>>,
    /// Flange position in the base frame \[m\].
    pub flange_pos: [f64; 3],
    /// Flange orientation (w, x, y, z), w >= 0.
    pub flange_quat: [f64; 4],
    /// 6x7, rows [linear; angular] in the base frame, at the TCP.
    pub jacobian: Vec<Vec<f64>>,
    /// TCP twist J dq, [linear; angular].
    pub tcp_twist: Vec<f64>,
    /// Jdot(q, dq) dq at the TCP, [linear; angular].
    pub jdot_qdot: Vec<f64>,
    /// Joint-space mass matrix M(q) [kg m^2], rows.
    pub mass_matrix: Vec<Vec<f64>>,
    /// C(q, dq) with Mdot = C + C^T.
    pub coriolis_matrix: Vec<Vec<f64>>,
    /// Gravity torque g(q) \[Nm\].
    pub gravity: Vec<f64>,
    /// RNEA(q, dq, ddq) = M ddq + C dq + g.
    pub tau_rnea: Vec<f64>,
    /// Kinetic energy dq^T M dq / 2 \[J\].
    pub kinetic_energy: f64,
    /// Potential energy of gravity, zero at the base origin \[J\].
    pub potential_energy: f64,
    /// Mass of the links and the tool \[kg\].
    pub total_mass: f64,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|r| (0..C).map(|c| m[(r, c)]).collect()).collect()
}

/// The iiwa 14 with `inertia` and `tool` at `(q, dq, ddq)` (inverse dynamics with `ddq`).
pub fn iiwa14_report(
    inertia: InertiaSet,
    tool: ToolKind,
    q: &Joints,
    dq: &Joints,
    ddq: &Joints,
) -> Result<ModelReport, ModelError> {
    let model = iiwa14(inertia, tool)?;
    let mut d = Data::new(&model);
    let (q, dq, ddq) = (*q, *dq, *ddq);
    let tau = *rnea(&model, &mut d, &q, &dq, &ddq);
    let ke = kinetic_energy(&model, &mut d, &q, &dq);
    let pe = potential_energy(&model, &mut d, &q);
    compute_all_terms(&model, &mut d, &q, &dq);
    Ok(ModelReport {
        robot: model.name().to_string(),
        inertia_set: inertia.name(),
        tool: tool.name(),
        q: q.as_slice().to_vec(),
        dq: dq.as_slice().to_vec(),
        ddq: ddq.as_slice().to_vec(),
        tcp_pos: d.tcp_pos.into(),
        tcp_quat: d.tcp_quat_wxyz(),
        tcp_rot: rows(&d.tcp_rot),
        flange_pos: d.flange_pos.into(),
        flange_quat: quat_wxyz(&d.flange_rot),
        jacobian: rows(&d.jacobian),
        tcp_twist: d.tcp_twist.as_slice().to_vec(),
        jdot_qdot: d.jdot_qdot.as_slice().to_vec(),
        mass_matrix: rows(&d.mass_matrix),
        coriolis_matrix: rows(&d.coriolis),
        gravity: d.gravity.as_slice().to_vec(),
        tau_rnea: tau.as_slice().to_vec(),
        kinetic_energy: ke,
        potential_energy: pe,
        total_mass: model.total_mass(),
    })
}
