//! The workspace the algorithms write into. Allocated once per model; every algorithm call
//! after that is allocation-free.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::inertia::SpatialInertia;
use crate::robot::RobotModel;

/// Results and scratch space of the rigid-body algorithms for a robot with `N` joints.
///
/// Fields are filled by the algorithm named in their documentation; reading a field another
/// algorithm has not filled yields the value of the last call that did.
#[derive(Debug, Clone)]
pub struct Data<const N: usize> {
    /// World rotation of each joint frame L_i (after `Rot_z(q_i)`). [forward kinematics]
    pub link_rot: [Matrix3<f64>; N],
    /// World position of each joint frame's origin \[m\]. [forward kinematics]
    pub link_pos: [Vector3<f64>; N],
    /// Flange frame E in the world. [forward kinematics]
    pub flange_rot: Matrix3<f64>,
    /// Flange position in the world \[m\]. [forward kinematics]
    pub flange_pos: Vector3<f64>,
    /// TCP frame T in the world. [forward kinematics]
    pub tcp_rot: Matrix3<f64>,
    /// TCP position in the world \[m\]. [forward kinematics]
    pub tcp_pos: Vector3<f64>,
    /// Joint motion axes as world-origin Plücker vectors `[p_i x z_i; z_i]`. [forward kinematics]
    pub joint_motion: [Vector6<f64>; N],
    /// Link spatial inertias at the world origin. [dynamics algorithms]
    pub body_inertia: [SpatialInertia; N],
    /// Link spatial velocities (world-origin Plücker). [velocity pass]
    pub body_velocity: [Vector6<f64>; N],
    /// Time derivative of `joint_motion` at the current velocity. [velocity pass]
    pub joint_motion_dot: [Vector6<f64>; N],
    /// TCP twist `[v_tcp; w]` in the base frame. [velocity pass]
    pub tcp_twist: Vector6<f64>,
    /// Geometric TCP Jacobian, rows `[linear; angular]` in the base frame (2.6). [`tcp_jacobian`](crate::tcp_jacobian)
    pub jacobian: SMatrix<f64, 6, N>,
    /// `Jdot(q, qd) qd` at the TCP: the TCP's classical acceleration when `qdd = 0`. [`jdot_qdot`](fn@crate::jdot_qdot)
    pub jdot_qdot: Vector6<f64>,
    /// Joint-space mass matrix M(q). [`crba`](fn@crate::crba)
    pub mass_matrix: SMatrix<f64, N, N>,
    /// Coriolis matrix C(q, qd) with `Mdot = C + C^T`. [`coriolis_matrix`](crate::coriolis_matrix)
    pub coriolis: SMatrix<f64, N, N>,
    /// Gravity torques g(q). [`gravity`](fn@crate::gravity)
    pub gravity: SVector<f64, N>,
    /// Inverse-dynamics torques. [`rnea`](fn@crate::rnea)
    pub tau: SVector<f64, N>,
    /// Bias torques `C(q, qd) qd + g(q)`. [`dynamics_terms`](crate::dynamics_terms), [`forward_dynamics`](fn@crate::forward_dynamics)
    pub bias: SVector<f64, N>,
    /// Joint accelerations. [`forward_dynamics`](fn@crate::forward_dynamics)
    pub qdd: SVector<f64, N>,
    /// Composite inertias of the subtrees (scratch).
    pub(crate) composite: [SpatialInertia; N],
    /// Spatial accelerations / forces of the RNEA (scratch).
    pub(crate) body_acc: [Vector6<f64>; N],
    pub(crate) body_force: [Vector6<f64>; N],
    /// Cholesky factor of the mass matrix (scratch).
    pub(crate) chol: SMatrix<f64, N, N>,
}

impl<const N: usize> Data<N> {
    /// A zeroed workspace for `model`.
    pub fn new(_model: &RobotModel<N>) -> Self {
        let z6 = Vector6::zeros();
        Self {
            link_rot: [Matrix3::identity(); N],
            link_pos: [Vector3::zeros(); N],
            flange_rot: Matrix3::identity(),
            flange_pos: Vector3::zeros(),
            tcp_rot: Matrix3::identity(),
            tcp_pos: Vector3::zeros(),
            joint_motion: [z6; N],
            body_inertia: [SpatialInertia::ZERO; N],
            body_velocity: [z6; N],
            joint_motion_dot: [z6; N],
            tcp_twist: z6,
            jacobian: SMatrix::zeros(),
            jdot_qdot: z6,
            mass_matrix: SMatrix::zeros(),
            coriolis: SMatrix::zeros(),
            gravity: SVector::zeros(),
            tau: SVector::zeros(),
            bias: SVector::zeros(),
            qdd: SVector::zeros(),
            composite: [SpatialInertia::ZERO; N],
            body_acc: [z6; N],
            body_force: [z6; N],
            chol: SMatrix::zeros(),
        }
    }

    /// TCP orientation as a unit quaternion `(w, x, y, z)` with `w >= 0`.
    pub fn tcp_quat_wxyz(&self) -> [f64; 4] {
        crate::spatial::quat_wxyz(&self.tcp_rot)
    }
}
