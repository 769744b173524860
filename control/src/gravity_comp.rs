//! Gravity compensation with Cartesian damping, the free mode:
//!
//! `tau = g(q) - J^T diag(damping_t I, damping_r I) [y_dot; omega] - damping_joint q_dot`.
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
        p.damping_t * v.x,
        p.damping_t * v.y,
        p.damping_t * v.z,
        p.damping_r * w.x,
        p.damping_r * w.y,
        p.damping_r * w.z,
    );
    data.gravity - data.jacobian.transpose() * damp - p.damping_joint * qd
}
