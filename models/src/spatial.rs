//! Spatial-vector conventions used everywhere in pathsnap.
//!
//! * A **twist** or spatial **motion** vector is `[linear; angular]` (6x1). Inside the dynamics
//!   algorithms motions are Plücker coordinates at the *world origin*: the linear part is the
//!   velocity of the body-fixed point that currently coincides with the world origin. Public
//!   outputs (TCP twist, Jacobian rows) use the velocity of the TCP point instead, as the
//!   thesis's geometric Jacobian (2.6) does.
//! * A **wrench** or spatial **force** is `[force; torque]` (6x1). A wrench "at point p" has its
//!   torque taken about p; [`wrench_at_origin`] moves it to the world origin.
//! * Frames are named `a_from_b` (a transform mapping coordinates in b to coordinates in a);
//!   `rot`/`pos` are the rotation matrix and origin of a link frame in the world (base) frame.
//! * SI units and radians throughout.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3, Vector6};

/// `[a]x`, the skew-symmetric cross-product matrix (thesis (2.8)).
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `[a]x [b]x = b a^T - (a . b) I`, without forming either skew matrix.
#[inline]
pub fn skew_skew(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let d = a.dot(b);
    let mut m = b * a.transpose();
    m[(0, 0)] -= d;
    m[(1, 1)] -= d;
    m[(2, 2)] -= d;
    m
}

/// Linear (first three) part of a 6-vector.
#[inline]
pub fn lin(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Angular (last three) part of a 6-vector.
#[inline]
pub fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// Stacks `[linear; angular]`.
#[inline]
pub fn stack(l: &Vector3<f64>, a: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
}

/// Spatial motion cross product `m1 x m2` (Featherstone's `crm`), `[lin; ang]` order.
#[inline]
pub fn motion_cross(m1: &Vector6<f64>, m2: &Vector6<f64>) -> Vector6<f64> {
    let (v1, w1) = (lin(m1), ang(m1));
    let (v2, w2) = (lin(m2), ang(m2));
    stack(&(w1.cross(&v2) + v1.cross(&w2)), &w1.cross(&w2))
}

/// Spatial force cross product `m x* f` (Featherstone's `crf`), `[lin; ang]` order.
#[inline]
pub fn force_cross(m: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (v, w) = (lin(m), ang(m));
    let (fl, fa) = (lin(f), ang(f));
    stack(&w.cross(&fl), &(w.cross(&fa) + v.cross(&fl)))
}

/// A wrench `[force; torque about point]` applied at `point` (world frame), expressed at the
/// world origin: `[f; n + point x f]`.
#[inline]
pub fn wrench_at_origin(wrench_at_point: &Vector6<f64>, point: &Vector3<f64>) -> Vector6<f64> {
    let f = lin(wrench_at_point);
    stack(&f, &(ang(wrench_at_point) + point.cross(&f)))
}

/// A world-origin motion vector `[v_O; w]` turned into the twist of `point`: `[v_O + w x p; w]`.
#[inline]
pub fn twist_at_point(motion_at_origin: &Vector6<f64>, point: &Vector3<f64>) -> Vector6<f64> {
    let w = ang(motion_at_origin);
    stack(&(lin(motion_at_origin) + w.cross(point)), &w)
}

/// Rotation about x by `(cos, sin)`.
#[inline]
pub fn rot_x(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about z by `(cos, sin)`.
#[inline]
pub fn rot_z(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Unit quaternion `(w, x, y, z)` of a rotation matrix, with `w >= 0`.
pub fn quat_wxyz(rot: &Matrix3<f64>) -> [f64; 4] {
    quat_to_wxyz(&quat_from_matrix(rot))
}

/// `(w, x, y, z)` of a unit quaternion, with `w >= 0` (the sign recordings and files use).
pub fn quat_to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// Unit quaternion from `(w, x, y, z)` without normalising (callers validate the norm).
pub fn quat_from_wxyz(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// The unit quaternion of a rotation matrix (closed form; nalgebra's `from_matrix` is an
/// iterative projection that can stall far from the identity).
pub fn quat_from_matrix(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_skew_matches_product() {
        let a = Vector3::new(0.3, -1.2, 2.0);
        let b = Vector3::new(-0.7, 0.4, 1.1);
        assert!((skew(&a) * skew(&b) - skew_skew(&a, &b)).norm() < 1e-15);
    }

    #[test]
    fn force_cross_is_dual_of_motion_cross() {
        // (m x* f) . u = -f . (m x u) for all u.
        let m = Vector6::new(0.1, 0.2, -0.3, 1.0, -2.0, 0.5);
        let f = Vector6::new(3.0, -1.0, 2.0, 0.4, 0.1, -0.2);
        let u = Vector6::new(-0.5, 0.7, 0.2, 0.3, 0.9, -1.1);
        let lhs = force_cross(&m, &f).dot(&u);
        let rhs = -f.dot(&motion_cross(&m, &u));
        assert!((lhs - rhs).abs() < 1e-14);
    }

    #[test]
    fn rot_x_and_rot_z_turn_right_handed() {
        for t in [-2.0f64, -0.4, 0.3, 1.7] {
            let (s, c) = t.sin_cos();
            let x = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), t);
            let z = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), t);
            assert!((rot_x(c, s) - x.matrix()).amax() < 1e-15, "rot_x({t})");
            assert!((rot_z(c, s) - z.matrix()).amax() < 1e-15, "rot_z({t})");
        }
    }
}
