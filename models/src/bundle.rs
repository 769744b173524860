//! Everything a model-based controller needs in one call, sharing the kinematics.

use nalgebra::SVector;

use crate::data::Data;
use crate::kinematics::{
    forward_kinematics, update_body_inertias, update_jacobian, update_jdot_qdot, update_velocities,
};
use crate::robot::RobotModel;

/// FK, the TCP twist, the Jacobian J, `Jdot qdot`, M, C and g at `(q, qd)`, all written into
/// `data` (the controller bundle).
pub fn compute_all_terms<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) {
    kinematics_mass_gravity(model, data, q, qd);
    update_jacobian(data);
    update_jdot_qdot(data, qd);
    crate::coriolis::coriolis_at_current(data);
}

/// FK, the body inertias, the mass matrix M, g and the bodies' velocities at `(q, qd)`: what
/// every bundle of terms starts with.
pub(crate) fn kinematics_mass_gravity<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) {
    forward_kinematics(model, data, q);
    update_body_inertias(model, data);
    crate::crba::update_composites(data);
    crate::crba::crba_at_current(data);
    crate::gravity::gravity_at_current(model, data);
    update_velocities(data, qd);
}
