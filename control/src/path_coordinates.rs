//! Path-based coordinates (3.18)-(3.27) of the TCP relative to one path and the Cartesian form
//! of the path impedance (3.38), (4.4).
//!
//! With `B = [beta e_par^T; e_perp^T; e_bin^T]` the path Jacobian is `J_xi = B J_t` (3.27), so
//! `xi_dot = B y_dot` and `xi_ddot = B y_ddot + B_dot y_dot`. The path-frame virtual input
//! `v_xi` therefore corresponds to the Cartesian acceleration
//! `v_t = B^-1 (v_xi - B_dot y_dot)`, `B^-1 = [e_par / beta, e_perp, e_bin]`, which is (4.4)
//! with `J_t J_xi^+ = B^-1`; and `J_hat^+ = J^+ blockdiag(B^-1, I)` (4.15). This is how one
//! pseudoinverse per step serves any number of paths.
//!
//! Beyond an open end the path continues along its end tangent for the control coordinates
//! (so `J_hat` stays regular); the distance used by the Snap-In weights remains the distance to
//! the end point.

use nalgebra::{UnitQuaternion, Vector3};

use crate::path::{Path, PathSample, Projection};
use crate::rotation::quat_error;

/// The path-coordinate error `xi - xi^d` with the tangential set point `xi_par_d` (when
/// given) and, on a closed path of length `length`, the tangential error taken the short way
/// round.
pub fn path_error(
    st: &PathState,
    xi_d: &Vector3<f64>,
    xi_par_d: Option<f64>,
    closed: bool,
    length: f64,
) -> Vector3<f64> {
    let mut e = st.xi - xi_d;
    if let Some(x) = xi_par_d {
        e[0] = st.xi[0] - x;
    }
    if closed && length > 0.0 {
        e[0] = (e[0] + 0.5 * length).rem_euclid(length) - 0.5 * length;
    }
    e
}

/// The TCP relative to one path at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathState {
    /// The closest point's parameter and the projection's status.
    pub projection: Projection,
    /// The path at that parameter.
    pub sample: PathSample,
    /// `xi = [xi_par, xi_perp, xi_bin]` (3.26) \[m\].
    pub xi: Vector3<f64>,
    /// `xi_dot` (3.27) [m/s].
    pub xi_dot: Vector3<f64>,
    /// `beta = 1 / (1 - alpha)` (3.16).
    pub beta: f64,
    /// `theta*_dot` (3.17).
    pub theta_dot: f64,
    /// `B_dot y_dot`.
    pub bdot_ydot: Vector3<f64>,
    /// Desired orientation `R_D(theta*)`.
    pub rot_d: UnitQuaternion<f64>,
    /// Desired angular velocity `omega_D` [rad/s] (base frame).
    pub omega_d: Vector3<f64>,
    /// The desired angular acceleration is `omega_d_dot + omega_d_per_xi_ddot xi_par_ddot`:
    /// with `xi_par_dot = |sigma'| theta*_dot`, `theta*_ddot = (xi_par_ddot - (e_par . sigma'')
    /// theta*_dot^2) / |sigma'|`, so `omega_D_dot = dw theta*_dot^2 + w theta*_ddot` splits into
    /// the part known from the state, `(dw - w (e_par . sigma'') / |sigma'|) theta*_dot^2`, and
    /// `w / |sigma'|` times the tangential path acceleration, which the control law commands
    /// ([`crate::impedance::virtual_input`] uses its own `v_xi`).
    pub omega_d_dot: Vector3<f64>,
    /// The factor of the tangential path acceleration in the desired angular acceleration (see `omega_d_dot`).
    pub omega_d_per_xi_ddot: Vector3<f64>,
    /// Quaternion error vector `eps` between TCP and path orientation (3.36).
    pub eps: Vector3<f64>,
    /// Translational distance `d_t` to the closest path point \[m\] (4.7).
    pub d_t: f64,
    /// Rotational distance `d_r` (4.7).
    pub d_r: f64,
}

impl PathState {
    /// A state whose desired pose does not move with the TCP (`theta*_dot = 0`, `beta = 1`,
    /// `omega_D = 0`): a fixed orientation, or the straight tangent extension beyond an open end.
    fn stationary(
        projection: Projection,
        sample: PathSample,
        xi: Vector3<f64>,
        xi_dot: Vector3<f64>,
        rot_d: UnitQuaternion<f64>,
        eps: Vector3<f64>,
        d_t: f64,
    ) -> Self {
        Self {
            projection,
            sample,
            xi,
            xi_dot,
            beta: 1.0,
            theta_dot: 0.0,
            bdot_ydot: Vector3::zeros(),
            rot_d,
            omega_d: Vector3::zeros(),
            omega_d_dot: Vector3::zeros(),
            omega_d_per_xi_ddot: Vector3::zeros(),
            eps,
            d_t,
            d_r: eps.norm(),
        }
    }
}

impl PathState {
    /// `B^-1 x = e_par x_0 / beta + e_perp x_1 + e_bin x_2`.
    #[inline]
    pub fn b_inv(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let s = &self.sample;
        s.e_par * (x[0] / self.beta) + s.e_perp * x[1] + s.e_bin * x[2]
    }

    /// `B^-T f = [e_par . f / beta, e_perp . f, e_bin . f]`: a base-frame force in path
    /// coordinates, `f_hat = (J_hat^+)^T tau` (3.37).
    #[inline]
    pub fn b_inv_t(&self, f: &Vector3<f64>) -> Vector3<f64> {
        let s = &self.sample;
        Vector3::new(s.e_par.dot(f) / self.beta, s.e_perp.dot(f), s.e_bin.dot(f))
    }
}

/// Largest `beta` accepted: near alpha = 1 (the TCP at a centre of curvature) the path
/// coordinates are singular; beta is limited and the limit reported through `projection.alpha`.
pub const BETA_MAX: f64 = 100.0;

/// The path state of the TCP at position `y`, velocity `y_dot`, orientation `tcp_rot`, given the
/// previous theta* as warm start.
pub fn path_state(
    path: &Path,
    y: &Vector3<f64>,
    y_dot: &Vector3<f64>,
    tcp_rot: &UnitQuaternion<f64>,
    warm: Option<f64>,
) -> PathState {
    let projection = path.project(y, warm);
    let s = path.sample(projection.theta);
    let rot_d = s.rot;
    let eps = quat_error(tcp_rot, &rot_d);
    if !path.has_position() {
        return PathState::stationary(
            projection,
            s,
            Vector3::zeros(),
            Vector3::zeros(),
            rot_d,
            eps,
            f64::INFINITY,
        );
    }
    let dev = y - s.pos;
    let d_t = dev.norm();
    if projection.clamped_at_end.is_some() {
        // Tangent extension: a straight continuation with the end's frame and orientation.
        let along = s.e_par.dot(&dev);
        let xi = Vector3::new(s.arc_length + along, s.e_perp.dot(&dev), s.e_bin.dot(&dev));
        let xi_dot = Vector3::new(s.e_par.dot(y_dot), s.e_perp.dot(y_dot), s.e_bin.dot(y_dot));
        let projection = Projection {
            alpha: 0.0,
            ..projection
        };
        return PathState::stationary(projection, s, xi, xi_dot, rot_d, eps, d_t);
    }
    let speed = s.d1.norm();
    let alpha = projection.alpha.min(1.0 - 1.0 / BETA_MAX);
    let beta = 1.0 / (1.0 - alpha);
    let par_rate = s.e_par.dot(y_dot);
    let theta_dot = beta * par_rate / speed;
    let xi = Vector3::new(s.arc_length, s.e_perp.dot(&dev), s.e_bin.dot(&dev));
    let xi_dot = Vector3::new(beta * par_rate, s.e_perp.dot(y_dot), s.e_bin.dot(y_dot));
    // alpha_dot from (3.13): d/dt [(y - sigma) . sigma'' / |sigma'|^2].
    let s2 = speed * speed;
    let alpha_dot = ((y_dot - s.d1 * theta_dot).dot(&s.d2) + dev.dot(&s.d3) * theta_dot) / s2
        - 2.0 * alpha * s.d1.dot(&s.d2) * theta_dot / s2;
    // At the beta limit beta is constant: no B_dot feed-forward from it.
    let beta_dot = if projection.alpha >= 1.0 - 1.0 / BETA_MAX {
        0.0
    } else {
        beta * beta * alpha_dot
    };
    let bdot_ydot = Vector3::new(
        beta_dot * par_rate + beta * theta_dot * s.de_par.dot(y_dot),
        theta_dot * s.de_perp.dot(y_dot),
        theta_dot * s.de_bin.dot(y_dot),
    );
    PathState {
        projection,
        sample: s,
        xi,
        xi_dot,
        beta,
        theta_dot,
        bdot_ydot,
        rot_d,
        omega_d: s.w * theta_dot,
        omega_d_dot: (s.dw - s.w * (s.e_par.dot(&s.d2) / speed)) * theta_dot * theta_dot,
        omega_d_per_xi_ddot: s.w / speed,
        eps,
        d_t,
        d_r: eps.norm(),
    }
}
