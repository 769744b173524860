//! Gravity compensation with Cartesian damping, the free mode:
//!
//! `tau = g(q) - J^T diag(d_t I, d_r I) [y_dot; omega] - d_q q_dot`.
//!
//! The robot carries itself and the tool; the operator moves it against light viscous damping
//! at the TCP (so a released drill comes to rest) and in the joints (so the elbow does not
//! drift). The joint-limit guard ([`crate::joint_limits`]) is added by the controller as in
//! every mode.

use nalgebra::{SVector, Vector6};
use pathsnap_models::Data;

use crate::impedance::Tcp;
use crate::params::GravityCompParams;

/// The gravity-compensation torque at the step's model data.
pub fn torque<const N: usize>(
    data: &Data<N>,
    qd: &SVector<f64, N>,
    tcp: &Tcp,
    p: &GravityCompParams,
) -> SVector<f64, N> {
    let (v, w) = (&tcp.vel, &tcp.omega);
    let damp = Vector6::new(
        p.d_t * v.x,
        p.d_t * v.y,
        p.d_t * v.z,
        p.d_r * w.x,
        p.d_r * w.y,
        p.d_r * w.z,
    );
    data.gravity - data.jacobian.transpose() * damp - p.d_joint * qd
}
