//! The path impedance (3.35)-(3.38) as a Cartesian virtual input (4.4), and the TCP state every
//! control law reads.
//!
//! For one path with state `st` (see [`crate::path_coordinates`]), the path-frame input
//!
//! `v_xi = xi_ddot^d + (M^d_t)^-1 (f_hat - D^d_t (xi_dot - xi_dot^d) - K^d_t (xi - xi^d))`
//!
//! maps to the Cartesian acceleration `v_t = B^-1 (v_xi - B_dot y_dot)` (4.4), and the rotation
//! (base frame) is
//!
//! `v_w = omega_D_dot + (M^d_r)^-1 (f_r - D^d_r (omega - omega_D) - K^d_r eps)`.
//!
//! `f_hat = B^-T f_t` (3.37) and `f_r` are the fed-back external wrench, zero without feedback
//! (the thesis's experiments).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3, Vector6};
use pathsnap_models::Data;

use crate::params::ControllerParams;
use crate::path_coordinates::{path_error, PathState};

/// The TCP at one control step (base frame) and the external wrench the laws feed back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tcp {
    /// Position `y_t` \[m\].
    pub pos: Vector3<f64>,
    /// Velocity `y_t_dot` [m/s].
    pub vel: Vector3<f64>,
    /// Angular velocity `omega^T` [rad/s].
    pub omega: Vector3<f64>,
    /// Orientation `Q^T`.
    pub rot: UnitQuaternion<f64>,
    /// Fed-back external force \[N\] (zero without feedback).
    pub f_t: Vector3<f64>,
    /// Fed-back external torque \[Nm\] (zero without feedback).
    pub f_r: Vector3<f64>,
}

impl Tcp {
    /// The TCP of the model data of this step, with the fed-back wrench `f` ([force; torque]).
    pub fn of<const N: usize>(data: &Data<N>, f: &Vector6<f64>) -> Self {
        let w = &data.tcp_twist;
        Tcp {
            pos: data.tcp_pos,
            vel: Vector3::new(w[0], w[1], w[2]),
            omega: Vector3::new(w[3], w[4], w[5]),
            rot: crate::rotation::quat_from_matrix(&data.tcp_rot),
            f_t: Vector3::new(f[0], f[1], f[2]),
            f_r: Vector3::new(f[3], f[4], f[5]),
        }
    }

    /// The twist `[y_dot; omega]`.
    pub fn twist(&self) -> Vector6<f64> {
        stack(&self.vel, &self.omega)
    }
}

pub use pathsnap_models::spatial::stack;

/// The rotational virtual input of (3.38):
/// `omega_D_dot + (M_r)^-1 (f_r - D_r (w - w_D) - K_r eps)`, with the part of `omega_D_dot`
/// known from the state ([`PathState::omega_d_dot`]; [`virtual_input`] adds the part that
/// follows the commanded path acceleration).
pub fn rotational_input(
    st: &PathState,
    p: &ControllerParams,
    omega: &Vector3<f64>,
    f_r: &Vector3<f64>,
) -> Vector3<f64> {
    let imp = &p.impedance;
    let dw = omega - st.omega_d;
    Vector3::from_fn(|i, _| {
        st.omega_d_dot[i] + (f_r[i] - imp.damping[3 + i] * dw[i] - imp.stiffness[3 + i] * st.eps[i]) / imp.mass[3 + i]
    })
}

/// The path's virtual input (3.38) in Cartesian form (4.4): `(v_t, v_w)`. `xi_par_d`
/// overrides the tangential set point; `closed` and `length` take a closed path's tangential
/// error the short way round.
#[allow(clippy::too_many_arguments)]
pub fn virtual_input(
    st: &PathState,
    p: &ControllerParams,
    omega: &Vector3<f64>,
    f_t: &Vector3<f64>,
    f_r: &Vector3<f64>,
    closed: bool,
    length: f64,
    xi_par_d: Option<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let vw = rotational_input(st, p, omega, f_r);
    if st.d_t.is_infinite() {
        return (Vector3::zeros(), vw);
    }
    let imp = &p.impedance;
    let sp = &p.setpoint;
    let e = path_error(st, &Vector3::from(sp.xi), xi_par_d, closed, length);
    let ed = st.xi_dot - Vector3::from(sp.xi_dot);
    let f_hat = st.b_inv_t(f_t);
    let v_xi = Vector3::from_fn(|i, _| {
        sp.xi_ddot[i] + (f_hat[i] - imp.damping[i] * ed[i] - imp.stiffness[i] * e[i]) / imp.mass[i]
    });
    // omega_D_dot's theta*_ddot term follows the commanded tangential path acceleration.
    (st.b_inv(&(v_xi - st.bdot_ydot)), vw + st.omega_d_per_xi_ddot * v_xi[0])
}

/// `J M^-1 tau` for checks: the TCP acceleration a torque causes.
pub fn tcp_acceleration_of<const N: usize>(data: &Data<N>, tau: &SVector<f64, N>) -> Vector6<f64> {
    let mut l = SMatrix::<f64, N, N>::zeros();
    let mut x = *tau;
    if pathsnap_models::cholesky(&data.mass_matrix, &mut l).is_ok() {
        pathsnap_models::cholesky_solve(&l, &mut x);
    }
    data.jacobian * x
}
