//! Rotation helpers: unit-quaternion errors (3.36), SO(3) exp/log and the right Jacobian, Euler
//! angles (4.21).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The vector part of the quaternion error between the TCP orientation `tcp_rot` (`Q^T`) and a desired
/// orientation `rot_d` (`Q^D`), with the scalar part made non-negative (shortest rotation).
///
/// The thesis writes `{e, eps} = Q^D (x) (Q^T)^-1` (3.36). With Hamilton's product that is the
/// rotation from T to D, under which the spring term `K eps` of (3.35) would push away from D.
/// We use `Q^T (x) (Q^D)^-1`, the rotation from D to T in the base frame, so that `K eps` is
/// restoring like `K (xi - xi^d)`; the norm `||eps||` (4.7), used by the weights and the
/// thesis's error figures, is the same either way. For a small rotation `delta` (base frame) of
/// T away from D, `eps ~ delta / 2`.
#[inline]
pub fn quat_error(tcp_rot: &UnitQuaternion<f64>, rot_d: &UnitQuaternion<f64>) -> Vector3<f64> {
    let e = tcp_rot.quaternion() * rot_d.quaternion().conjugate();
    if e.w < 0.0 {
        -e.imag()
    } else {
        e.imag()
    }
}

/// `exp([a]x)`.
pub fn exp_so3(a: &Vector3<f64>) -> Matrix3<f64> {
    *Rotation3::new(*a).matrix()
}

/// `log(R)` as a rotation vector (angle in [0, pi]).
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix_unchecked(*r).scaled_axis()
}

/// Right Jacobian of SO(3): for `R(t) = R0 exp([a(t)]x)`, the body angular velocity is
/// `J_r(a) a_dot`.
pub fn right_jacobian(a: &Vector3<f64>) -> Matrix3<f64> {
    let th2 = a.norm_squared();
    let ax = pathsnap_models::spatial::skew(a);
    let (c1, c2) = if th2 < 1e-10 {
        (0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        let th = th2.sqrt();
        ((1.0 - th.cos()) / th2, (th - th.sin()) / (th2 * th))
    };
    Matrix3::identity() - c1 * ax + c2 * ax * ax
}

/// Left Jacobian of SO(3): for `R(t) = exp([a(t)]x) R0`, the base-frame angular velocity is
/// `J_l(a) a_dot` (= `J_r(-a) a_dot`).
pub fn left_jacobian(a: &Vector3<f64>) -> Matrix3<f64> {
    right_jacobian(&-a)
}

/// `R_z(phi) R_y(theta) R_z(psi)` (4.21).
pub fn euler_zyz(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let z = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let y = Rotation3::from_axis_angle(&Vector3::y_axis(), theta);
    *(z(phi) * y * z(psi)).matrix()
}

pub use pathsnap_models::spatial::{quat_from_matrix, quat_from_wxyz, quat_to_wxyz};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_error_is_restoring_and_half_the_angle() {
        let qd = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5);
        let delta = Vector3::new(1e-3, -2e-3, 0.5e-3);
        let qt = UnitQuaternion::from_scaled_axis(delta) * qd;
        let e = quat_error(&qt, &qd);
        assert!((e - delta / 2.0).norm() < 1e-8);
        assert!(quat_error(&qd, &qd).norm() < 1e-15);
        // Sign of the quaternion does not matter.
        let neg = UnitQuaternion::new_unchecked(-qt.into_inner());
        assert!((quat_error(&neg, &qd) - e).norm() < 1e-15);
    }

    #[test]
    fn right_jacobian_maps_parameter_rates_to_body_rates() {
        let a = Vector3::new(0.4, -0.7, 0.2);
        let ad = Vector3::new(0.3, 0.1, -0.5);
        let h = 1e-6;
        let rdot = (exp_so3(&(a + h * ad)) - exp_so3(&(a - h * ad))) / (2.0 * h);
        let body = exp_so3(&a).transpose() * rdot;
        let w = Vector3::new(body[(2, 1)], body[(0, 2)], body[(1, 0)]);
        assert!((w - right_jacobian(&a) * ad).norm() < 1e-8);
        let small = Vector3::new(1e-7, 0.0, 0.0);
        assert!((right_jacobian(&small) - Matrix3::identity()).norm() < 1e-6);
    }

    #[test]
    fn below_its_threshold_the_right_jacobian_is_the_taylor_series() {
        // For a = (t, 0, 0): J_r = I - c1 [a]x + c2 [a]x^2, so J[(2, 1)] = -c1 t and
        // J[(1, 1)] = 1 - c2 t^2, with c1 = 1/2 - t^2/24 + t^4/720 - ..., c2 = 1/6 - t^2/120 + ....
        // Just below t^2 = 1e-10 the branch's two terms are exact to rounding: c1 to 1e-15
        // relative (its t^4 term is 1e-23), the diagonal to one ulp of 1.
        for t2 in [0.5e-10, 0.99e-10] {
            let t: f64 = f64::sqrt(t2);
            let j = right_jacobian(&Vector3::new(t, 0.0, 0.0));
            let c1 = -j[(2, 1)] / t;
            let want = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
            assert!((c1 - want).abs() < 1e-15 * want, "t^2 {t2:e}: c1 {c1:e} vs {want:e}");
            let diag = 1.0 - (1.0 / 6.0 - t2 / 120.0) * t2;
            assert!(
                (j[(1, 1)] - diag).abs() <= f64::EPSILON,
                "t^2 {t2:e}: {:e} vs {diag:e}",
                j[(1, 1)]
            );
            assert_eq!(j[(0, 0)], 1.0);
        }
    }

    #[test]
    fn log_inverts_exp() {
        let a = Vector3::new(0.4, -1.7, 0.9);
        assert!((log_so3(&exp_so3(&a)) - a).norm() < 1e-12);
    }
}
