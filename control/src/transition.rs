//! The transition trajectory (4.39)-(4.74): a quintic in position (4.40) and an exp-map quintic
//! in orientation (4.41), `R(t) = exp([a_r(t)]x) R_k0`, with value, first and second derivative
//! prescribed at both ends.
//!
//! The thesis's (4.65)-(4.66) take `omega = exp([a]) a_dot` (valid only when `a_dot || a`); we
//! use the exact relation `omega = J_l(a) a_dot`, `omega_dot = J_l(a) a_ddot + (d/dt J_l) a_dot`
//! with the left Jacobian of SO(3), so the boundary values hold exactly for any transition
//! (they coincide with the thesis's at t0, where a_r = 0).
//!
//! [`Shape::Quintic`] is the thesis's trajectory: value, velocity and acceleration match at
//! both ends, so the torque is continuous at t0. Over a long transition (20 s/m, 6-14 s in the
//! drilling cell) a non-zero start velocity makes the quintic swing far out (its velocity term
//! `T v0` dwarfs the displacement: 0.3 m/s over 15 s threw the TCP 0.5 m off and through the
//! elbow singularity in a test), and the torque's rate jumps at t0 where the two controllers'
//! gains differ (Table A.5: D = 100 vs D_k = 50, k_par = 0 vs 1000).
//!
//! [`Shape::JerkMatched`] (the default) keeps the same boundary values at both ends but splits
//! the trajectory: quintics that start *at rest* at the matched pose, plus a short septic bump
//! ([`BUMP_DURATION`]; zero value at both of its ends, zero rates at its end) that carries the
//! matched velocity, acceleration and the jerk that also matches the torque's rate of change
//! at t0. The excursion is then bounded by the bump (about `v0 tb / 5`).

use nalgebra::{UnitQuaternion, Vector3};

use crate::rotation::left_jacobian;

/// Length of the start bump of [`Shape::JerkMatched`] \[s\] (at most a third of the transition).
pub const BUMP_DURATION: f64 = 0.3;

/// Value and time derivatives at one end of the transition (`jerk` and `omega_ddot` are used
/// by [`Shape::JerkMatched`] only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundary {
    /// Position \[m\].
    pub pos: Vector3<f64>,
    /// Velocity [m/s].
    pub vel: Vector3<f64>,
    /// Acceleration [m/s^2].
    pub acc: Vector3<f64>,
    /// Orientation.
    pub rot: UnitQuaternion<f64>,
    /// Angular velocity [rad/s] (base frame).
    pub omega: Vector3<f64>,
    /// Angular acceleration [rad/s^2].
    pub omega_dot: Vector3<f64>,
    /// Jerk [m/s^3].
    pub jerk: Vector3<f64>,
    /// Angular jerk [rad/s^3].
    pub omega_ddot: Vector3<f64>,
}

/// The polynomial of the transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Degree 5, the thesis's (4.40)-(4.41).
    Quintic,
    /// Degree 7 with the jerk prescribed at both ends.
    #[default]
    JerkMatched,
}

/// The trajectory at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint {
    /// Position \[m\].
    pub pos: Vector3<f64>,
    /// Velocity [m/s].
    pub vel: Vector3<f64>,
    /// Acceleration [m/s^2].
    pub acc: Vector3<f64>,
    /// Orientation.
    pub rot: UnitQuaternion<f64>,
    /// Angular velocity [rad/s] (base frame).
    pub omega: Vector3<f64>,
    /// Angular acceleration [rad/s^2].
    pub omega_dot: Vector3<f64>,
}

/// A planned transition from `t0` over `duration` seconds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transition {
    /// Start time \[s\].
    pub t0: f64,
    /// Duration `T` \[s\] (4.71)-(4.74).
    pub duration: f64,
    /// Polynomial coefficients in normalised time `s = (t - t0) / T` (4.40); the last two are
    /// zero for the quintic.
    pub a_t: [Vector3<f64>; 8],
    /// Rotation-vector polynomial (4.41b).
    pub a_r: [Vector3<f64>; 8],
    /// The translational jerk-matching bump over `[t0, t0 + bump_duration]`.
    pub bump_t: [Vector3<f64>; 8],
    /// The rotation-vector bump.
    pub bump_r: [Vector3<f64>; 8],
    /// The bumps' length \[s\]: [`BUMP_DURATION`], or a third of the duration if that is shorter (0 for the quintic).
    pub bump_duration: f64,
    /// `R_k0` (4.41a).
    pub rot0: UnitQuaternion<f64>,
}

/// Coefficients in `s = (t - t0)/T` of the quintic with the given values and time derivatives.
pub fn quintic(
    p0: &Vector3<f64>,
    v0: &Vector3<f64>,
    a0: &Vector3<f64>,
    p1: &Vector3<f64>,
    v1: &Vector3<f64>,
    a1: &Vector3<f64>,
    t: f64,
) -> [Vector3<f64>; 6] {
    let c0 = *p0;
    let c1 = t * v0;
    let c2 = 0.5 * t * t * a0;
    let p = p1 - (c0 + c1 + c2);
    let v = t * v1 - (c1 + 2.0 * c2);
    let a = t * t * a1 - 2.0 * c2;
    [
        c0,
        c1,
        c2,
        10.0 * p - 4.0 * v + 0.5 * a,
        -15.0 * p + 7.0 * v - a,
        6.0 * p - 3.0 * v + 0.5 * a,
    ]
}

/// Coefficients in `s` of the degree-7 polynomial with value, velocity, acceleration and jerk
/// prescribed at both ends (time derivatives; `t` the duration).
#[allow(clippy::too_many_arguments)]
pub fn septic(
    p0: &Vector3<f64>,
    v0: &Vector3<f64>,
    a0: &Vector3<f64>,
    j0: &Vector3<f64>,
    p1: &Vector3<f64>,
    v1: &Vector3<f64>,
    a1: &Vector3<f64>,
    j1: &Vector3<f64>,
    t: f64,
) -> [Vector3<f64>; 8] {
    let c0 = *p0;
    let c1 = t * v0;
    let c2 = 0.5 * t * t * a0;
    let c3 = t * t * t * j0 / 6.0;
    let p = p1 - (c0 + c1 + c2 + c3);
    let v = t * v1 - (c1 + 2.0 * c2 + 3.0 * c3);
    let a = t * t * a1 - (2.0 * c2 + 6.0 * c3);
    let j = t * t * t * j1 - 6.0 * c3;
    [
        c0,
        c1,
        c2,
        c3,
        35.0 * p - 15.0 * v + 2.5 * a - j / 6.0,
        -84.0 * p + 39.0 * v - 7.0 * a + 0.5 * j,
        70.0 * p - 34.0 * v + 6.5 * a - 0.5 * j,
        -20.0 * p + 10.0 * v - 2.0 * a + j / 6.0,
    ]
}

fn pad(c: [Vector3<f64>; 6]) -> [Vector3<f64>; 8] {
    [c[0], c[1], c[2], c[3], c[4], c[5], Vector3::zeros(), Vector3::zeros()]
}

/// Value and first three derivatives w.r.t. time of a polynomial in `s = (t - t0)/T`.
pub fn eval_poly(c: &[Vector3<f64>; 8], s: f64, t: f64) -> [Vector3<f64>; 4] {
    let mut x = Vector3::zeros();
    let mut dx = Vector3::zeros();
    let mut ddx = Vector3::zeros();
    let mut dddx = Vector3::zeros();
    for k in (0..8).rev() {
        let kf = k as f64;
        x = x * s + c[k];
        if k >= 1 {
            dx = dx * s + kf * c[k];
        }
        if k >= 2 {
            ddx = ddx * s + kf * (kf - 1.0) * c[k];
        }
        if k >= 3 {
            dddx = dddx * s + kf * (kf - 1.0) * (kf - 2.0) * c[k];
        }
    }
    [x, dx / t, ddx / (t * t), dddx / (t * t * t)]
}

/// `(d/dt J_l(a)) a_dot` by a central difference of `J_l` along `a_dot` (J_l is smooth).
fn jl_dot_times(a: &Vector3<f64>, a_dot: &Vector3<f64>) -> Vector3<f64> {
    let h = 1e-6;
    ((left_jacobian(&(a + h * a_dot)) - left_jacobian(&(a - h * a_dot))) / (2.0 * h)) * a_dot
}

impl Transition {
    /// Plans the transition between the two boundaries.
    pub fn plan(t0: f64, duration: f64, start: &Boundary, end: &Boundary, shape: Shape) -> Self {
        let t = duration;
        let z = Vector3::zeros();
        // (4.68): a_r(t0) = 0, a_r'(t0) = omega(t0), a_r''(t0) = omega_dot(t0) (J_l(0) = I and
        // its derivative vanishes at 0).
        let rel = end.rot * start.rot.inverse();
        let a1 = rel.scaled_axis(); // (4.70a)
        let jl_inv = left_jacobian(&a1)
            .try_inverse()
            .unwrap_or_else(nalgebra::Matrix3::identity);
        let a1_dot = jl_inv * end.omega;
        let a1_ddot = jl_inv * (end.omega_dot - jl_dot_times(&a1, &a1_dot));
        match shape {
            Shape::Quintic => {
                let a_t = pad(quintic(
                    &start.pos, &start.vel, &start.acc, &end.pos, &end.vel, &end.acc, t,
                ));
                let a_r = pad(quintic(&z, &start.omega, &start.omega_dot, &a1, &a1_dot, &a1_ddot, t));
                Self {
                    t0,
                    duration,
                    a_t,
                    a_r,
                    bump_t: [z; 8],
                    bump_r: [z; 8],
                    bump_duration: 0.0,
                    rot0: start.rot,
                }
            }
            Shape::JerkMatched => {
                // The long polynomials start at rest at the matched pose; the bump carries the
                // matched velocity, acceleration and jerk at t0 and is gone after tb.
                let a_t = pad(quintic(&start.pos, &z, &z, &end.pos, &end.vel, &end.acc, t));
                let a_r = pad(quintic(&z, &z, &z, &a1, &a1_dot, &a1_ddot, t));
                let tb = BUMP_DURATION.min(t / 3.0);
                // Jerk of a quintic at t0: 6 c3 / T^3. At a = 0, with J_l(a) = I + [a]x/2 +
                // [a]x^2/6 + ..., omega_ddot = a_dddot + 2 (d/dt J_l) a_ddot + (d2/dt2 J_l) a_dot
                // = a_dddot + a_dot x a_ddot - a_dot x a_ddot / 2 = a_dddot + a_dot x a_ddot / 2.
                let j_t = start.jerk - 6.0 * a_t[3] / (t * t * t);
                let j_r = start.omega_ddot - 0.5 * start.omega.cross(&start.omega_dot) - 6.0 * a_r[3] / (t * t * t);
                let bump_t = septic(&z, &start.vel, &start.acc, &j_t, &z, &z, &z, &z, tb);
                let bump_r = septic(&z, &start.omega, &start.omega_dot, &j_r, &z, &z, &z, &z, tb);
                Self {
                    t0,
                    duration,
                    a_t,
                    a_r,
                    bump_t,
                    bump_r,
                    bump_duration: tb,
                    rot0: start.rot,
                }
            }
        }
    }

    /// The polynomial plus the bump at time t: value and first three time derivatives.
    fn eval_parts(&self, t: f64) -> ([Vector3<f64>; 4], [Vector3<f64>; 4]) {
        let s = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        let mut p = eval_poly(&self.a_t, s, self.duration);
        let mut r = eval_poly(&self.a_r, s, self.duration);
        if self.bump_duration > 0.0 && t < self.t0 + self.bump_duration {
            let sb = ((t - self.t0) / self.bump_duration).clamp(0.0, 1.0);
            let bp = eval_poly(&self.bump_t, sb, self.bump_duration);
            let br = eval_poly(&self.bump_r, sb, self.bump_duration);
            for k in 0..4 {
                p[k] += bp[k];
                r[k] += br[k];
            }
        }
        (p, r)
    }

    /// End time `t0 + T` \[s\].
    pub fn t1(&self) -> f64 {
        self.t0 + self.duration
    }

    /// The trajectory at time t (held at the end values after t1).
    pub fn eval(&self, t: f64) -> TrajectoryPoint {
        let ([pos, vel, acc, _], [a, a_dot, a_ddot, _]) = self.eval_parts(t);
        let rot = UnitQuaternion::from_scaled_axis(a) * self.rot0;
        let jl = left_jacobian(&a);
        TrajectoryPoint {
            pos,
            vel,
            acc,
            rot,
            omega: jl * a_dot,
            omega_dot: jl * a_ddot + jl_dot_times(&a, &a_dot),
        }
    }

    /// The rotation matrix of the trajectory at t (for orthonormality checks).
    pub fn rotation_matrix(&self, t: f64) -> nalgebra::Matrix3<f64> {
        let (_, [a, _, _, _]) = self.eval_parts(t);
        crate::rotation::exp_so3(&a) * self.rot0.to_rotation_matrix().matrix()
    }
}

/// Duration (4.71)-(4.74) with a floor: `max(c_t |target - y|, c_r ||eps||, floor)`.
pub fn duration(c_t: f64, distance: f64, c_r: f64, rot_error: f64, floor: f64) -> f64 {
    (c_t * distance).max(c_r * rot_error).max(floor)
}

/// A unit quaternion whose error relative to the TCP is `eps` (vector part, our sign
/// convention `eps = vec(Q_T Q_K^-1)`): `Q_K = E^-1 Q_T`, `E = (sqrt(1 - |eps|^2), eps)`.
pub fn rotation_with_error(tcp_rot: &UnitQuaternion<f64>, eps: &Vector3<f64>) -> UnitQuaternion<f64> {
    let n2 = eps.norm_squared().min(1.0);
    let e = UnitQuaternion::new_normalize(nalgebra::Quaternion::new((1.0 - n2).sqrt(), eps.x, eps.y, eps.z));
    e.inverse() * tcp_rot
}

/// Closed-form orthonormal-matrix check used by tests: `max |R^T R - I|`.
pub fn orthonormality_error(r: &nalgebra::Matrix3<f64>) -> f64 {
    (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomials_meet_their_end_conditions() {
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let (p0, v0, a0, j0) = (
            v(0.1, -0.2, 0.3),
            v(0.5, 0.1, -0.2),
            v(-1.0, 2.0, 0.5),
            v(3.0, -1.0, 2.0),
        );
        let (p1, v1, a1, j1) = (
            v(0.4, 0.3, -0.1),
            v(0.0, 0.2, 0.1),
            v(0.3, -0.4, 0.0),
            v(-2.0, 0.5, 1.0),
        );
        let t = 1.7;
        let c = septic(&p0, &v0, &a0, &j0, &p1, &v1, &a1, &j1, t);
        let e0 = eval_poly(&c, 0.0, t);
        let e1 = eval_poly(&c, 1.0, t);
        for (got, want) in e0.iter().zip([p0, v0, a0, j0]).chain(e1.iter().zip([p1, v1, a1, j1])) {
            assert!((got - want).norm() < 1e-12, "{got} vs {want}");
        }
        let q = pad(quintic(&p0, &v0, &a0, &p1, &v1, &a1, t));
        let e1 = eval_poly(&q, 1.0, t);
        for (got, want) in e1.iter().take(3).zip([p1, v1, a1]) {
            assert!((got - want).norm() < 1e-12);
        }
    }

    /// A start moving, accelerating and jerking in every direction, turning likewise.
    fn moving_start() -> Boundary {
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        Boundary {
            pos: v(0.5, 0.0, 0.3),
            vel: v(0.05, -0.02, 0.01),
            acc: v(0.3, 0.1, -0.2),
            rot: UnitQuaternion::from_euler_angles(0.2, -0.1, 0.4),
            omega: v(0.4, -0.3, 0.6),
            omega_dot: v(1.5, 2.0, -1.0),
            jerk: v(4.0, -3.0, 2.0),
            omega_ddot: v(10.0, -8.0, 5.0),
        }
    }

    #[test]
    fn the_jerk_matched_trajectory_has_the_prescribed_rates_at_t0() {
        // omega, omega_dot and omega_ddot at t0 against finite differences of the evaluated
        // trajectory (the bump must supply the angular jerk through the exp-map).
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let start = moving_start();
        let end = Boundary {
            pos: v(0.6, 0.2, 0.4),
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
            rot: UnitQuaternion::from_euler_angles(0.5, 0.2, -0.3),
            omega: Vector3::zeros(),
            omega_dot: Vector3::zeros(),
            jerk: Vector3::zeros(),
            omega_ddot: Vector3::zeros(),
        };
        let tr = Transition::plan(0.0, 3.0, &start, &end, Shape::JerkMatched);
        let h = 1e-5;
        let (a, b, c) = (tr.eval(0.0), tr.eval(h), tr.eval(2.0 * h));
        assert!((a.omega - start.omega).norm() < 1e-12);
        assert!((a.omega_dot - start.omega_dot).norm() < 1e-9);
        // One-sided second-order differences at t0.
        let jerk = (-3.0 * a.acc + 4.0 * b.acc - c.acc) / (2.0 * h);
        let omega_ddot = (-3.0 * a.omega_dot + 4.0 * b.omega_dot - c.omega_dot) / (2.0 * h);
        assert!((jerk - start.jerk).norm() < 1e-3, "{jerk} vs {}", start.jerk);
        assert!(
            (omega_ddot - start.omega_ddot).norm() < 1e-3,
            "{omega_ddot} vs {}",
            start.omega_ddot
        );
        // omega_dot is the derivative of omega everywhere (interior points).
        for k in 1..30 {
            let t = 0.1 * k as f64;
            let fd = (tr.eval(t + h).omega - tr.eval(t - h).omega) / (2.0 * h);
            assert!((fd - tr.eval(t).omega_dot).norm() < 1e-6, "t = {t}");
        }
    }

    #[test]
    fn the_bump_lasts_its_duration_or_a_third_of_a_short_transition() {
        // BUMP_DURATION (0.3 s) for transitions of 0.9 s and longer, a third of the duration
        // for shorter ones, none for the quintic; the trajectory still meets both ends.
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let start = moving_start();
        let end = Boundary {
            pos: v(0.6, 0.2, 0.4),
            vel: v(0.02, 0.0, 0.0),
            rot: UnitQuaternion::from_euler_angles(0.5, 0.2, -0.3),
            ..start
        };
        for (duration, bump) in [(0.3, 0.1), (0.6, 0.2), (0.9, 0.3), (4.0, 0.3)] {
            let tr = Transition::plan(1.0, duration, &start, &end, Shape::JerkMatched);
            assert!(
                (tr.bump_duration - bump).abs() < 1e-15,
                "T {duration}: bump {}",
                tr.bump_duration
            );
            let (a, b) = (tr.eval(1.0), tr.eval(tr.t1()));
            assert!((a.pos - start.pos).norm() < 1e-12 && (a.vel - start.vel).norm() < 1e-12);
            assert!((b.pos - end.pos).norm() < 1e-12 && (b.vel - end.vel).norm() < 1e-12);
        }
        assert_eq!(
            Transition::plan(1.0, 4.0, &start, &end, Shape::Quintic).bump_duration,
            0.0
        );
        // Before t0 and after t1 the trajectory is held at its ends (values and rates), for both
        // shapes.
        for shape in [Shape::Quintic, Shape::JerkMatched] {
            let tr = Transition::plan(1.0, 4.0, &start, &end, shape);
            for (t, at) in [(0.5, 1.0), (6.0, 5.0)] {
                let (held, edge) = (tr.eval(t), tr.eval(at));
                let off = (held.pos - edge.pos).norm()
                    + (held.vel - edge.vel).norm()
                    + (held.acc - edge.acc).norm()
                    + held.rot.angle_to(&edge.rot)
                    + (held.omega - edge.omega).norm()
                    + (held.omega_dot - edge.omega_dot).norm();
                assert!(off < 1e-15, "{shape:?}, t {t}: {off:e} from the value at {at}");
            }
        }
    }

    #[test]
    fn the_orthonormality_error_is_the_largest_entry_of_rt_r_minus_i() {
        // R^T R - I by hand: 3 on the diagonal for 2 I; a shear's off-diagonal 0.5 and its
        // diagonal 0.25; a rotation's rounding only.
        assert_eq!(orthonormality_error(&(2.0 * nalgebra::Matrix3::identity())), 3.0);
        let shear = nalgebra::Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert_eq!(orthonormality_error(&shear), 0.5);
        let r = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.0)
            .to_rotation_matrix()
            .into_inner();
        assert!(orthonormality_error(&r) < 1e-15);
    }
}
