//! Generalised gravity g(q) = dV/dq of (2.9).

use nalgebra::{SVector, Vector3, Vector6};

use crate::data::Data;
use crate::kinematics::{forward_kinematics, update_body_inertias};
use crate::robot::RobotModel;
use crate::spatial::stack;

/// Gravity torques from the current composites: `g_j = S_j . (Ic_j [-g; 0])`, i.e. the torque
/// that holds the subtree of joint j against its weight.
pub(crate) fn gravity_at_current<const N: usize>(model: &RobotModel<N>, data: &mut Data<N>) {
    let g = model.gravity();
    for j in 0..N {
        let c = &data.composite[j];
        // Ic [-g; 0] = [-m g; h x (-g)]
        let w: Vector6<f64> = stack(&(-c.mass * g), &(-c.h.cross(g)));
        data.gravity[j] = data.joint_motion[j].dot(&w);
    }
}

/// g(q). Writes `data.gravity`.
pub fn gravity<'a, const N: usize>(
    model: &RobotModel<N>,
    data: &'a mut Data<N>,
    q: &SVector<f64, N>,
) -> &'a SVector<f64, N> {
    forward_kinematics(model, data, q);
    update_body_inertias(model, data);
    crate::crba::update_composites(data);
    gravity_at_current(model, data);
    &data.gravity
}

/// Potential energy `V(q) = -g . sum_b m_b c_b` \[J\] (zero at the base origin).
pub fn potential_energy<const N: usize>(model: &RobotModel<N>, data: &mut Data<N>, q: &SVector<f64, N>) -> f64 {
    forward_kinematics(model, data, q);
    update_body_inertias(model, data);
    let h: Vector3<f64> = data.body_inertia.iter().map(|b| b.h).sum();
    -model.gravity().dot(&h)
}

/// Kinetic energy `T = 1/2 qd^T M(q) qd` \[J\].
pub fn kinetic_energy<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> f64 {
    let m = crate::crba::crba(model, data, q);
    0.5 * qd.dot(&(m * qd))
}
