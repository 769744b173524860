//! What a path gives at one parameter value ([`PathSample`]), where a projection ended
//! ([`Projection`]), and the small vector helpers the path shapes share.

use nalgebra::{UnitQuaternion, Vector3};

use crate::error::{check_finite, ControlError};

/// Everything the controller needs of a path at one parameter value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// The path parameter [m for lines and arcs, chord length for splines].
    pub theta: f64,
    /// `sigma_t(theta)` \[m\] (base frame); `d1`-`d3` are its derivatives w.r.t. theta.
    pub pos: Vector3<f64>,
    /// `sigma_t'`.
    pub d1: Vector3<f64>,
    /// `sigma_t''`.
    pub d2: Vector3<f64>,
    /// `sigma_t'''`.
    pub d3: Vector3<f64>,
    /// The parallel transport frame's tangent (3.5)-(3.7).
    pub e_par: Vector3<f64>,
    /// The transported normal.
    pub e_perp: Vector3<f64>,
    /// The binormal `e_par x e_perp`.
    pub e_bin: Vector3<f64>,
    /// Derivative of `e_par` w.r.t. theta.
    pub de_par: Vector3<f64>,
    /// Derivative of `e_perp` w.r.t. theta.
    pub de_perp: Vector3<f64>,
    /// Derivative of `e_bin` w.r.t. theta.
    pub de_bin: Vector3<f64>,
    /// Desired orientation `R_D(theta)`.
    pub rot: UnitQuaternion<f64>,
    /// `w` with `omega_D = w theta_dot` (base frame), so
    /// `omega_D_dot = dw theta_dot^2 + w theta_ddot`.
    pub w: Vector3<f64>,
    /// `dw/dtheta`.
    pub dw: Vector3<f64>,
    /// Arc length from the start of the path to theta \[m\].
    pub arc_length: f64,
}

/// Where the projection (3.8) ended up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The optimal path parameter theta*.
    pub theta: f64,
    /// theta* is clamped at an open end and the TCP lies beyond it (first-order condition
    /// (3.9) does not hold): `Some(false)` at the start, `Some(true)` at the end.
    pub clamped_at_end: Option<bool>,
    /// alpha (3.13); the second-order condition (3.12) is `alpha < 1`.
    pub alpha: f64,
    /// Distance from the TCP to `sigma_t(theta*)` \[m\].
    pub distance: f64,
}

impl Projection {
    /// The sufficient second-order condition (3.12) holds.
    pub fn second_order_ok(&self) -> bool {
        self.alpha < 1.0
    }
}

/// A unit vector orthogonal to the unit vector `t`, chosen deterministically (the base axis
/// least aligned with `t`, orthogonalised).
pub(crate) fn orthogonal_unit(t: &Vector3<f64>) -> Vector3<f64> {
    let a = t.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    (axis - t * t.dot(&axis)).normalize()
}

/// Validates a 3-vector from a spec.
pub(crate) fn vec3(field: &str, v: &[f64; 3]) -> Result<Vector3<f64>, ControlError> {
    check_finite(field, v)?;
    Ok(Vector3::from(*v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_orthogonal_unit_is_the_least_aligned_base_axis_orthogonalised() {
        // Lines take their transversal axis from it, so the choice fixes which of xi_perp and
        // xi_bin a recording calls which: the base axis least aligned with t, made orthogonal.
        let cases = [
            (Vector3::new(0.1, 0.7, 0.7), Vector3::x()),
            (Vector3::new(0.7, 0.1, 0.7), Vector3::y()),
            (Vector3::new(0.7, 0.7, 0.1), Vector3::z()),
            (Vector3::x(), Vector3::y()),
            (Vector3::y(), Vector3::x()),
            (Vector3::z(), Vector3::x()),
            (Vector3::new(-0.2, 0.9, -0.3), Vector3::x()),
        ];
        for (t, axis) in cases {
            let t = t.normalize();
            let u = orthogonal_unit(&t);
            let want = (axis - t * t.dot(&axis)).normalize();
            assert!((u - want).norm() < 1e-15, "t {t:?}: {u:?}, want {want:?}");
            assert!((u.norm() - 1.0).abs() < 1e-15 && u.dot(&t).abs() < 1e-15);
        }
    }
}
