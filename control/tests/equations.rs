//! One test per equation of Chapters 3-4, each against an independent computation: finite
//! differences, an analytic solution, a brute-force search or the formula evaluated by hand.
//! The tolerances are close to what the code achieves (the measured errors are printed).

mod common;

use common::twisted_spline;
use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use pathsnap_control::impedance::virtual_input;
use pathsnap_control::nullspace::barrier;
use pathsnap_control::observer::ObserverState;
use pathsnap_control::params::NullspaceParams;
use pathsnap_control::path::{ArcOrientation, OrientationSpec, PathSpec};
use pathsnap_control::path_coordinates::path_state;
use pathsnap_control::transition::duration;
use pathsnap_control::{Path, Preset};
use pathsnap_models::{coriolis_matrix, crba, gravity, iiwa14, rnea, Data, InertiaSet, ToolKind};

type V7 = SVector<f64, 7>;

const CENTER: [f64; 3] = [0.5, 0.0, 0.4];
const RADIUS: f64 = 0.2;

/// A half circle of radius 0.2 m about the vertical axis; its orientation turns with the
/// tangent when `follow` is set.
fn arc(follow: bool) -> Path {
    Path::new(PathSpec::Arc {
        name: "arc".into(),
        center: CENTER,
        axis: [0.0, 0.0, 1.0],
        start: [CENTER[0] + RADIUS, CENTER[1], CENTER[2]],
        sweep_deg: 180.0,
        orientation: OrientationSpec::EulerZyzDeg([0.0, 180.0, 0.0]),
        orientation_mode: if follow {
            ArcOrientation::FollowTangent
        } else {
            ArcOrientation::Fixed
        },
    })
    .expect("arc")
}

/// The parameter a share `f` of the way along the path's domain.
fn at_fraction(path: &Path, f: f64) -> f64 {
    let (lo, hi) = path.domain();
    lo + f * (hi - lo)
}

/// A TCP moving with constant acceleration: position and velocity at time t.
fn motion(y0: &Vector3<f64>, v: &Vector3<f64>, a: &Vector3<f64>, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    (y0 + v * t + 0.5 * a * t * t, v + a * t)
}

/// A point inside the arc (radius 0.15 m, 3 cm above its plane) at 60 deg, moving mostly
/// along the arc and accelerating: alpha = 1 - 0.15 / 0.2 = 0.25, beta = 4/3.
fn inside_arc() -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    let phi = 60f64.to_radians();
    let r = 0.15;
    let c = Vector3::from(CENTER);
    let radial = Vector3::new(phi.cos(), phi.sin(), 0.0);
    let tangent = Vector3::new(-phi.sin(), phi.cos(), 0.0);
    let y0 = c + r * radial + Vector3::new(0.0, 0.0, 0.03);
    let v = 0.3 * tangent + 0.05 * radial + Vector3::new(0.0, 0.0, -0.02);
    let a = 0.8 * tangent - 0.4 * radial + Vector3::new(0.0, 0.0, 0.3);
    (y0, v, a, r)
}

#[test]
fn path_coordinates_with_alpha_nonzero_match_finite_differences() {
    // (3.13)-(3.17), (3.26)-(3.27): xi_dot = [beta e_par; e_perp; e_bin] y_dot and
    // theta*_dot against central differences of xi and theta* along the motion.
    let q = UnitQuaternion::identity();
    let cases = [(arc(false), inside_arc()), {
        let s = twisted_spline(false);
        let smp = s.sample(at_fraction(&s, 0.6));
        let y0 = smp.pos + 0.04 * smp.e_perp - 0.03 * smp.e_bin;
        let v = 0.25 * smp.e_par + 0.05 * smp.e_perp + 0.02 * smp.e_bin;
        (s, (y0, v, Vector3::new(0.3, -0.2, 0.5), 0.0))
    }];
    for (k, (path, (y0, v, a, r))) in cases.into_iter().enumerate() {
        let st = path_state(&path, &y0, &v, &q, None);
        if k == 0 {
            // Inside the arc at radius r: alpha = 1 - r / R exactly.
            assert!(
                (st.beta - RADIUS / r).abs() < 1e-12,
                "beta {} vs {}",
                st.beta,
                RADIUS / r
            );
        }
        assert!(
            (st.beta - 1.0).abs() > 0.05,
            "the case must have alpha != 0: beta {}",
            st.beta
        );
        let h = 2e-5;
        let at = |t: f64| {
            let (y, yd) = motion(&y0, &v, &a, t);
            path_state(&path, &y, &yd, &q, Some(st.projection.theta))
        };
        let (p, m) = (at(h), at(-h));
        let xi_dot = (p.xi - m.xi) / (2.0 * h);
        let theta_dot = (p.projection.theta - m.projection.theta) / (2.0 * h);
        let e1 = (xi_dot - st.xi_dot).norm();
        let e2 = (theta_dot - st.theta_dot).abs();
        println!(
            "case {k}: beta {:.4}, |xi_dot - fd| {e1:.2e}, |theta_dot - fd| {e2:.2e}",
            st.beta
        );
        // The spline's transported normal is interpolated on a grid (2e-4 rad/m off (3.6a),
        // see the frame test), which the perpendicular rates see at ~3e-7 m/s.
        assert!(
            e1 < 1e-6 && e2 < 1e-7,
            "case {k}: |xi_dot - fd| = {e1:.3e} m/s, |theta_dot - fd| = {e2:.3e}"
        );
    }
}

#[test]
fn the_cartesian_input_produces_the_commanded_path_acceleration() {
    // (4.4): a TCP accelerating with v_t = B^-1 (v_xi - B_dot y_dot) has xi_ddot = v_xi, with
    // v_xi (3.38) evaluated by hand; xi_ddot by central differences of xi_dot along the motion.
    // Virtual masses other than 1 (the presets'), so that the division by them counts.
    let mut p = Preset::PathSwitch.params();
    p.impedance.mass = [2.0, 1.5, 0.8, 0.7, 1.3, 2.2];
    let imp = p.impedance;
    let q = UnitQuaternion::identity();
    let cases = [(arc(true), inside_arc()), {
        let s = twisted_spline(false);
        let smp = s.sample(at_fraction(&s, 0.3));
        let y0 = smp.pos - 0.02 * smp.e_perp + 0.03 * smp.e_bin;
        (s, (y0, 0.3 * smp.e_par - 0.05 * smp.e_bin, Vector3::zeros(), 0.0))
    }];
    for (k, (path, (y0, v, _, _))) in cases.into_iter().enumerate() {
        let st = path_state(&path, &y0, &v, &q, None);
        let (vt, vw) = virtual_input(
            &st,
            &p,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::zeros(),
            false,
            path.length(),
            None,
        );
        // Setpoint zero; k_par = 0, so the tangential spring contributes nothing.
        assert_eq!(imp.stiffness[0], 0.0);
        let v_xi =
            Vector3::from_fn(|i, _| (-imp.damping[i] * st.xi_dot[i] - imp.stiffness[i] * st.xi[i]) / imp.mass[i]);
        let h = 2e-5;
        let at = |t: f64| {
            let (y, yd) = motion(&y0, &v, &vt, t);
            path_state(&path, &y, &yd, &q, Some(st.projection.theta)).xi_dot
        };
        let xi_ddot = (at(h) - at(-h)) / (2.0 * h);
        let err = (xi_ddot - v_xi).norm();
        // (3.38), rotation: v_w = omega_D_dot + M_r^-1 (-D_r (omega - omega_D) - K_r eps) with
        // omega = 0 and omega_D_dot the derivative of omega_D along this commanded motion.
        let wd = |t: f64| {
            let (y, yd) = motion(&y0, &v, &vt, t);
            path_state(&path, &y, &yd, &q, Some(st.projection.theta)).omega_d
        };
        let omega_d_dot = (wd(h) - wd(-h)) / (2.0 * h);
        let v_w = Vector3::from_fn(|i, _| {
            omega_d_dot[i] + (imp.damping[3 + i] * st.omega_d[i] - imp.stiffness[3 + i] * st.eps[i]) / imp.mass[3 + i]
        });
        let err_w = (vw - v_w).norm();
        println!(
            "case {k}: |v_w - by hand| {err_w:.2e} rad/s^2 (|omega_D_dot| {:.3})",
            omega_d_dot.norm()
        );
        let ff = (st.b_inv(&st.bdot_ydot)).norm();
        println!(
            "case {k}: |xi_ddot - v_xi| {err:.2e} m/s^2 (|v_xi| {:.2}, |B^-1 Bdot ydot| {ff:.3})",
            v_xi.norm()
        );
        assert!(err < 5e-6, "case {k}: |xi_ddot - v_xi| = {err:.3e} m/s^2");
        assert!(ff > 0.1, "the case must exercise B_dot y_dot: {ff}");
        assert!(err_w < 5e-6, "case {k}: |v_w - by hand| = {err_w:.3e} rad/s^2");
        assert!(omega_d_dot.norm() > 0.1, "the case must turn the orientation");
    }
}

/// `log(R_b R_a^-1) / dt`: the base-frame angular velocity that turns `a` into `b` in `dt`.
fn angular_velocity(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, dt: f64) -> Vector3<f64> {
    (b * a.inverse()).scaled_axis() / dt
}

#[test]
fn the_desired_angular_velocity_and_acceleration_match_finite_differences() {
    // omega_D = w theta*_dot and omega_D_dot = dw theta*_dot^2 + w theta*_ddot (split into the
    // state's part and the tangential path acceleration's) against central
    // differences of R_D(theta*(t)) and omega_D(t) along an accelerating motion, on an arc
    // whose orientation turns with the tangent and a spline with interpolated orientations.
    let q = UnitQuaternion::identity();
    let (y_arc, v_arc, a_arc, _) = inside_arc();
    let s = twisted_spline(false);
    let smp = s.sample(at_fraction(&s, 0.45));
    let cases = [
        (arc(true), y_arc, v_arc, a_arc),
        (
            s,
            smp.pos + 0.02 * smp.e_perp,
            0.3 * smp.e_par,
            0.6 * smp.e_par + 0.2 * smp.e_bin,
        ),
    ];
    for (k, (path, y0, v, a)) in cases.into_iter().enumerate() {
        let st = path_state(&path, &y0, &v, &q, None);
        let h = 1e-4;
        let at = |t: f64| {
            let (y, yd) = motion(&y0, &v, &a, t);
            path_state(&path, &y, &yd, &q, Some(st.projection.theta))
        };
        let (p, m) = (at(h), at(-h));
        let omega = angular_velocity(&m.rot_d, &p.rot_d, 2.0 * h);
        let omega_dot = (p.omega_d - m.omega_d) / (2.0 * h);
        let xi_par_ddot = (p.xi_dot[0] - m.xi_dot[0]) / (2.0 * h);
        let e1 = (omega - st.omega_d).norm();
        let model = st.omega_d_dot + st.omega_d_per_xi_ddot * xi_par_ddot;
        let e2 = (omega_dot - model).norm();
        let dropped = (st.omega_d_per_xi_ddot * xi_par_ddot).norm();
        println!(
            "case {k}: |omega_D| {:.3}, |omega_D - fd| {e1:.2e}; |omega_D_dot - fd| {e2:.2e} (the theta*_ddot part {dropped:.3})",
            st.omega_d.norm()
        );
        assert!(
            e1 < 1e-6,
            "case {k}: |omega_D - fd| = {e1:.3e} rad/s (|fd| {:.3})",
            omega.norm()
        );
        assert!(e2 < 1e-5, "case {k}: |omega_D_dot - fd| = {e2:.3e} rad/s^2");
        assert!(
            st.omega_d.norm() > 0.2 && dropped > 0.1,
            "the case must turn the orientation, accelerating"
        );
    }
}

#[test]
fn the_spline_frame_is_parallel_transported() {
    // (3.6a): e_perp' = -(e_par' . e_perp) e_par, so e_perp' has no component along e_bin
    // (no twist about the tangent); (3.6b), (3.6c): orthonormal. Derivatives by central
    // differences of the sampled frame; the reported de_perp, de_bin and sigma', sigma'',
    // sigma''' against differences too. A closed spline twists at a constant rate per arc
    // length (its holonomy spread evenly), nowhere else.
    // (path, twists by the holonomy, tolerance of the frame's derivatives): the arc's frame is
    // exact; the spline's transported normal is a cubic Hermite interpolation of the RK4
    // solution on a grid, which costs ~2e-4 in its derivative on the open spline and ~5e-3
    // on the closed one (whose closing segment turns faster).
    for (path, closed, tol) in [
        (arc(true), false, 1e-8),
        (twisted_spline(false), false, 5e-4),
        (twisted_spline(true), true, 1e-2),
    ] {
        let (lo, hi) = path.domain();
        let h = 1e-5;
        let (mut twist_min, mut twist_max) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut worst_c, mut worst_d, mut worst_o) = (0.0f64, 0.0f64, 0.0f64);
        for i in 1..200 {
            let th = lo + (hi - lo) * i as f64 / 200.0;
            let s = path.sample(th);
            let (a, b) = (path.sample(th - h), path.sample(th + h));
            let dperp = (b.e_perp - a.e_perp) / (2.0 * h);
            let twist = dperp.dot(&s.e_bin) / s.d1.norm();
            twist_min = twist_min.min(twist);
            twist_max = twist_max.max(twist);
            // sigma''' of the piecewise cubic jumps at the knots: its difference is checked away
            // from them.
            let dc = [
                ((b.pos - a.pos) / (2.0 * h) - s.d1).norm(),
                ((b.d1 - a.d1) / (2.0 * h) - s.d2).norm(),
                ((b.d2 - a.d2) / (2.0 * h) - s.d3).norm(),
            ];
            let jump = path.sample(th - 2.0 * h).d3 - 2.0 * s.d3 + path.sample(th + 2.0 * h).d3;
            let near_knot = jump.norm() > 1e-6;
            if !near_knot {
                worst_c = worst_c.max(dc.iter().cloned().fold(0.0, f64::max));
            }
            let dd = [
                (dperp - s.de_perp).norm(),
                ((b.e_bin - a.e_bin) / (2.0 * h) - s.de_bin).norm(),
                ((b.e_par - a.e_par) / (2.0 * h) - s.de_par).norm(),
            ];
            worst_d = worst_d.max(dd.iter().cloned().fold(0.0, f64::max));
            let r = nalgebra::Matrix3::from_columns(&[s.e_par, s.e_perp, s.e_bin]);
            worst_o = worst_o.max((r.transpose() * r - nalgebra::Matrix3::identity()).abs().max());
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
        println!(
            "{} (closed {closed}): twist per metre in [{twist_min:.2e}, {twist_max:.2e}], sigma derivatives off by {worst_c:.1e}, frame derivatives by {worst_d:.1e}, orthonormality {worst_o:.1e}",
            path.name()
        );
        assert!(worst_c < 1e-6, "sigma derivatives: {worst_c}");
        assert!(worst_d < tol, "frame derivatives: {worst_d}");
        assert!(worst_o < 1e-12, "orthonormality: {worst_o}");
        if closed {
            assert!(
                (twist_max - twist_min) < tol,
                "closing twist not uniform: [{twist_min}, {twist_max}]"
            );
        } else {
            assert!(
                twist_min.abs().max(twist_max.abs()) < tol,
                "open spline twists: [{twist_min}, {twist_max}]"
            );
        }
    }
}

#[test]
fn the_projection_is_the_global_argmin() {
    // (3.8): theta* against a dense brute-force search, for points around the spline and the
    // arc (no warm start), and project(sample(theta)) = theta.
    for path in [twisted_spline(false), twisted_spline(true), arc(false)] {
        let (lo, hi) = path.domain();
        let n = 20_000;
        let mut worst_dist = 0.0f64;
        for i in 0..40 {
            let th = lo + (hi - lo) * (i as f64 + 0.37) / 40.0;
            let s = path.sample(th);
            let rt = path.project(&s.pos, None).theta;
            assert!((rt - th).abs() < 1e-7, "{}: round trip {th} -> {rt}", path.name());
            let y = s.pos + 0.05 * (s.e_perp * (i as f64).cos() + s.e_bin * (i as f64).sin());
            let got = path.project(&y, None);
            let brute = (0..=n)
                .map(|k| (y - path.position(lo + (hi - lo) * k as f64 / n as f64)).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                got.distance <= brute + 1e-12,
                "{}: {} > brute force {brute}",
                path.name(),
                got.distance
            );
            worst_dist = worst_dist.max(brute - got.distance);
        }
        println!(
            "{}: projection beats the {n}-point search by at most {worst_dist:.2e} m",
            path.name()
        );
    }
}

#[test]
fn the_observer_recovers_a_constant_external_torque_during_a_fast_motion() {
    // (4.24)-(4.27) on the iiwa moving at up to ~2 rad/s with accelerations of ~10 rad/s^2,
    // where C qd and C^T qd differ by Newton metres: the applied torque is the inverse
    // dynamics of the exact trajectory minus a constant tau_e (interval mean by Simpson's
    // rule), and the estimate converges to tau_e up to the drift's trapezoidal error.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&model);
    let q0 = V7::from([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]);
    let amp = V7::from([0.4, 0.3, 0.5, 0.4, 0.6, 0.5, 0.7]);
    let w = V7::from([5.0, 4.0, 6.0, 5.5, 4.5, 6.5, 3.5]);
    let traj = |t: f64| {
        let q = V7::from_fn(|i, _| q0[i] + amp[i] * (w[i] * t).sin());
        let qd = V7::from_fn(|i, _| amp[i] * w[i] * (w[i] * t).cos());
        let qdd = V7::from_fn(|i, _| -amp[i] * w[i] * w[i] * (w[i] * t).sin());
        (q, qd, qdd)
    };
    let tau_e = V7::from([8.0, -12.0, 5.0, 7.0, -3.0, 2.0, -1.5]);
    let dt = 1e-3;
    let gain = 25.0;
    let mut obs = ObserverState::<7>::new();
    let mut inv = |t: f64| {
        let (q, qd, qdd) = traj(t);
        *rnea(&model, &mut d, &q, &qd, &qdd)
    };
    let mut worst = 0.0f64;
    let mut asym = 0.0f64;
    let mut d2 = Data::new(&model);
    for k in 0..600 {
        let t = k as f64 * dt;
        let tau_applied = if k == 0 {
            V7::zeros()
        } else {
            (inv(t - dt) + 4.0 * inv(t - 0.5 * dt) + inv(t)) / 6.0 - tau_e
        };
        let (q, qd, _) = traj(t);
        let m: SMatrix<f64, 7, 7> = *crba(&model, &mut d2, &q);
        let c: SMatrix<f64, 7, 7> = *coriolis_matrix(&model, &mut d2, &q, &qd);
        let g: V7 = *gravity(&model, &mut d2, &q);
        asym = asym.max(((c - c.transpose()) * qd).amax());
        let est = obs.update(gain, dt, &m, &c, &g, &qd, &tau_applied);
        if t > 0.4 {
            worst = worst.max((est - tau_e).amax());
        }
    }
    println!("largest |(C - C^T) qd| {asym:.2} Nm; estimate error after 10 time constants {worst:.2e} Nm");
    assert!(asym > 2.0, "the motion must tell C qd from C^T qd: {asym}");
    assert!(
        worst < 2e-3,
        "estimate off tau_e by {worst:.3e} Nm after 10 time constants"
    );
}

#[test]
fn the_barrier_has_the_shape_of_3_44() {
    // tau_kn = k_n (1/(q - q_min)^2 - 1/dq^2) within dq of the lower limit,
    // k_n (1/dq^2 - 1/(q_max - q)^2) within dq of the upper one, 0 between; evaluated by hand.
    let p = NullspaceParams {
        k_barrier: 40.0,
        ..Preset::PathSwitch.params().nullspace
    };
    let (q_min, q_max) = (V7::from_element(-2.0), V7::from_element(2.0));
    let dq = p.barrier_fraction * 4.0;
    for d in [0.01, 0.05, 0.2, 0.5, 0.79, 0.81, 1.5] {
        let lower = barrier(&V7::from_element(-2.0 + d), &q_min, &q_max, &p)[0];
        let upper = barrier(&V7::from_element(2.0 - d), &q_min, &q_max, &p)[0];
        let want = if d < dq {
            40.0 * (1.0 / (d * d) - 1.0 / (dq * dq))
        } else {
            0.0
        };
        assert!(
            (lower - want).abs() < 1e-12 * (1.0 + want.abs()),
            "d {d}: {lower} vs {want}"
        );
        assert!(
            (upper + want).abs() < 1e-12 * (1.0 + want.abs()),
            "d {d}: {upper} vs {}",
            -want
        );
    }
}

#[test]
fn the_transition_duration_is_the_larger_of_its_two_terms() {
    // (4.71)-(4.74) with Table A.5's c_t = 20 s/m, c_r = 20 s: T = max(c_t d, c_r |eps|),
    // floored; the translational and the rotational term each dominate once.
    let sw = Preset::PathSwitch.params().switch;
    assert_eq!((sw.c_t, sw.c_r), (20.0, 20.0));
    for (dist, rot, want) in [
        (0.269, 0.05, 5.38),
        (0.05, 0.2, 4.0),
        (0.004, 0.002, 0.2),
        (0.1, 0.1, 2.0),
    ] {
        let t = duration(sw.c_t, dist, sw.c_r, rot, sw.duration_floor);
        assert!((t - want).abs() < 1e-12, "d {dist} m, |eps| {rot}: {t} s vs {want} s");
    }
}

#[test]
fn overlapping_tubes_attract_within_the_single_path_bound() {
    // (4.6) sum mu_i <= 1 and (4.20): one tube's attraction mu_t(d) k_perp d stays below
    // k_perp d0 < f_h,t for any slope c. Two parallel drilling lines whose tubes overlap, the
    // TCP at rest between or beside them at every offset pair of a grid (0.1 d0 steps up to
    // 2 d0, on the same side and at right angles): the summed attraction the Snap-In step
    // reports stays within k_perp d0 (without (4.6) it reaches 1.17 k_perp d0 for c = 2.5).
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let q0 = V7::from([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]);
    let mut d = Data::new(&model);
    pathsnap_models::forward_kinematics(&model, &mut d, &q0);
    let p0 = d.tcp_pos;
    let rot = pathsnap_control::rotation::quat_from_matrix(&d.tcp_rot);
    let axis = rot * Vector3::z();
    let u = rot * Vector3::x();
    let v = rot * Vector3::y();
    // The paths' orientation 0.02 rad off the TCP's: the rotational springs pull too.
    let rot_d = UnitQuaternion::from_scaled_axis(0.02 * u) * rot;
    let eps = pathsnap_control::rotation::quat_error(&rot, &rot_d).norm();
    let params = Preset::SnapIn.params();
    let (k, d0) = (params.impedance.k_transversal(), params.snap.d0_t);
    let k_r = params.impedance.stiffness[3];
    let bound = k * d0;
    let mut worst = (0.0f64, 0.0, 0.0, false);
    for same_side in [true, false] {
        for i in 0..=20 {
            for j in (0..=20).step_by(2) {
                let (a, b) = (0.1 * i as f64 * d0, 0.1 * j as f64 * d0);
                let off_b = if same_side { b * u } else { b * v };
                let line = |name: &str, off: Vector3<f64>| {
                    Path::line(name, p0 + off - 0.1 * axis, p0 + off + 0.1 * axis, rot_d).expect("line")
                };
                let paths = vec![line("a", a * u), line("b", off_b)];
                let mut c =
                    pathsnap_control::Controller::new(model.clone(), params, paths, pathsnap_control::Mode::SnapIn)
                        .expect("controller");
                c.step(&pathsnap_control::ControllerInput {
                    q: q0,
                    qd: V7::zeros(),
                    tau_ext: V7::zeros(),
                })
                .expect("step");
                let s = c.signals();
                let total = s.paths[0].attraction_t + s.paths[1].attraction_t;
                // At rest without feedback the translational input is the springs' pull over
                // the virtual mass: within the summed magnitudes.
                let pull = params.impedance.mass[1] * Vector3::new(s.v[0], s.v[1], s.v[2]).norm();
                assert!(pull <= total * (1.0 + 1e-9) + 1e-9, "{pull} N > {total} N");
                // Both paths have the same orientation: the rotational pull is (sum of the
                // applied weights) K_r eps <= K_r eps.
                let turn = params.impedance.mass[3] * Vector3::new(s.v[3], s.v[4], s.v[5]).norm();
                assert!(turn <= k_r * eps * (1.0 + 1e-9), "{turn} > K_r eps = {}", k_r * eps);
                if total > worst.0 {
                    worst = (total, a / d0, b / d0, same_side);
                }
            }
        }
    }
    println!(
        "largest summed attraction {:.3} N = {:.4} k_perp d0 (offsets {:.1} d0 and {:.1} d0, same side {})",
        worst.0,
        worst.0 / bound,
        worst.1,
        worst.2,
        worst.3
    );
    assert!(worst.0 <= bound * (1.0 + 1e-9), "{} N > k_perp d0 = {bound} N", worst.0);
    // The grid reaches the worst case: both tubes at d0, mu_t = 0.5 each (the min
    // combination with mu_r(0.01) = 0.993).
    assert!(worst.0 > 0.99 * bound, "{}", worst.0);
}

#[test]
fn the_presets_are_tables_a3_to_a5_entry_by_entry() {
    // Translational entries [par, perp, bin], rotational [x, y, z]; the tables' units where
    // they are consistent (see the docs for the nullspace gains and d_0,r).
    let (t3, t4, t5) = (
        Preset::TeachIn.params(),
        Preset::SnapIn.params(),
        Preset::PathSwitch.params(),
    );
    // Table A.3 (teach-in).
    assert_eq!(t3.impedance.mass, [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    assert_eq!(t3.impedance.damping, [0.0, 0.0, 0.0, 30.0, 30.0, 30.0]);
    assert_eq!(t3.impedance.stiffness, [0.0, 0.0, 0.0, 200.0, 200.0, 200.0]);
    // Table A.4 (Snap-In).
    assert_eq!(t4.impedance.mass, [1.0; 6]);
    assert_eq!(t4.impedance.damping, [10.0, 60.0, 60.0, 60.0, 60.0, 60.0]);
    assert_eq!(t4.impedance.stiffness, [0.0, 500.0, 500.0, 500.0, 500.0, 500.0]);
    // Tables A.3 and A.4 share the Snap-In and nullspace rows.
    for t in [&t3, &t4] {
        let s = &t.snap;
        assert_eq!((s.d0_t, s.c_t, s.d0_r, s.c_r), (0.04, 2.5, 0.1, 2.5));
        assert_eq!((s.d_dam_t, s.c_dam_t), ([10.0; 3], 16.0));
        assert_eq!((s.d_dam_r, s.c_dam_r), ([10.0; 3], 16.0));
        let n = &t.nullspace;
        assert_eq!(
            (n.k_pd, n.k_barrier, n.damping, n.barrier_fraction),
            (0.1, 10.0, 40.0, 0.2)
        );
        assert_eq!(t.setpoint, pathsnap_control::params::PathSetpoint::default());
    }
    // Table A.5 (Path Switch).
    assert_eq!(t5.impedance.mass, [1.0; 6]);
    assert_eq!(t5.impedance.damping, [5.0, 100.0, 100.0, 100.0, 100.0, 100.0]);
    assert_eq!(t5.impedance.stiffness, [0.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0]);
    let tr = &t5.switch.trajectory;
    assert_eq!((tr.mass, tr.damping, tr.stiffness), ([1.0; 6], [50.0; 6], [1000.0; 6]));
    let sw = &t5.switch;
    assert_eq!(
        (sw.eps_d, sw.eps_f, sw.b_th, sw.f_h_t, sw.phi_deg),
        (1.0, 4.0, 0.8, 80.0, 45.0)
    );
    assert_eq!((sw.c_t, sw.c_r), (20.0, 20.0));
    let n = &t5.nullspace;
    assert_eq!(
        (n.k_pd, n.k_barrier, n.damping, n.barrier_fraction),
        (0.01, 40.0, 30.0, 0.2)
    );
    assert_eq!(t5.setpoint, pathsnap_control::params::PathSetpoint::default());
    // Table A.3's orientation grid N_phi = 4, N_theta = 5, N_psi = 4, and Table A.5's
    // f_h,t = 80 N is the Snap-In limit too.
    assert_eq!(pathsnap_control::controller::DEFAULT_GRID, (4, 5, 4));
    assert_eq!(t4.snap.f_h_t, 80.0);
    // Not table entries: the teach-in snaps the orientation alone while the tool moves freely
    // (its translational gains are zero), which is the decoupled law (4.12); the drilling
    // Snap-In locks position and orientation together (4.11).
    assert_eq!(t3.snap.coupling, pathsnap_control::Coupling::Decoupled);
    assert_eq!(t4.snap.coupling, pathsnap_control::Coupling::Coupled);
}

#[test]
fn the_second_order_condition_is_alpha_below_one_and_alpha_is_distance_over_radius_on_an_arc() {
    // (3.12)-(3.13) on a circle of radius r parametrised by arc length: for a point at
    // distance d inside the circle (towards the centre) alpha = d / r, so the projection's
    // second-order condition holds inside the centre and fails at it.
    let r = 0.25;
    let circle = Path::new(PathSpec::Arc {
        name: "c".into(),
        center: [0.5, 0.0, 0.3],
        axis: [0.0, 0.0, 1.0],
        start: [0.5 + r, 0.0, 0.3],
        sweep_deg: 360.0,
        orientation: OrientationSpec::QuatWxyz([0.0, 1.0, 0.0, 0.0]),
        orientation_mode: Default::default(),
    })
    .expect("circle");
    let mut worst: f64 = 0.0;
    for k in 0..8 {
        let phi = 0.7 * k as f64;
        let d = 0.03 * k as f64;
        let y = Vector3::new(0.5 + (r - d) * phi.cos(), (r - d) * phi.sin(), 0.3);
        let p = circle.project(&y, None);
        worst = worst.max((p.alpha - d / r).abs());
        assert!(p.second_order_ok(), "d {d}: alpha {} should be below 1", p.alpha);
    }
    println!("|alpha - d/r| <= {worst:.1e}");
    assert!(worst < 1e-9, "alpha off d/r by {worst:e}");
    // The boundary of (3.12): alpha = 1 (the centre, every point equally near) fails, just
    // below holds, above fails.
    let at = |alpha: f64| pathsnap_control::path::Projection {
        alpha,
        ..circle.project(&Vector3::new(0.5 + r, 0.0, 0.3), None)
    };
    assert!(at(1.0 - 1e-12).second_order_ok());
    assert!(!at(1.0).second_order_ok());
    assert!(!at(1.5).second_order_ok());
}

#[test]
fn the_transition_start_matches_the_path_controller_on_a_turning_path() {
    // (4.47)-(4.49): at t0 the trajectory controller's virtual input (4.44) equals the path
    // controller's (3.38)/(4.4), here inside an arc whose orientation turns with the tangent
    // (alpha != 0, B_dot y_dot, omega_D and its theta*_ddot term all non-zero), with the
    // external wrench fed back and without; the TCP turning off the path's orientation.
    let path = arc(true);
    // The preset, and gains that differ per axis (each line of (4.47)-(4.49) has its own) with
    // a setpoint moving along the path and offset from it.
    let preset = Preset::PathSwitch.params();
    let mut distinct = preset;
    distinct.impedance = pathsnap_control::params::Impedance {
        mass: [1.3, 0.8, 1.1, 0.9, 1.2, 0.7],
        damping: [60.0, 45.0, 52.0, 3.0, 4.5, 2.5],
        stiffness: [900.0, 600.0, 750.0, 40.0, 55.0, 30.0],
    };
    distinct.switch.trajectory = pathsnap_control::params::Impedance {
        mass: [0.9, 1.4, 1.2, 0.6, 1.1, 0.8],
        damping: [48.0, 70.0, 55.0, 2.0, 3.5, 4.0],
        stiffness: [700.0, 1100.0, 800.0, 25.0, 45.0, 60.0],
    };
    distinct.setpoint = pathsnap_control::params::PathSetpoint {
        xi: [0.02, 0.01, -0.015],
        xi_dot: [0.05, 0.0, 0.0],
        xi_ddot: [0.2, 0.0, 0.0],
    };
    for p in [preset, distinct] {
        start_matches_path_controller(&path, &p);
    }
}

fn start_matches_path_controller(path: &Path, p: &pathsnap_control::ControllerParams) {
    let (y, v, a, _) = inside_arc();
    let q_t = UnitQuaternion::from_euler_angles(0.05, -0.08, 0.1) * path.sample(RADIUS * 60f64.to_radians()).rot;
    let omega = Vector3::new(0.1, -0.2, 0.3);
    let omega_dot = Vector3::new(0.3, -0.2, 0.5);
    let st = path_state(path, &y, &v, &q_t, None);
    let end = pathsnap_control::boundary::end_boundary(path, 0.1, p);
    for (f_t, f_r) in [
        (Vector3::zeros(), Vector3::zeros()),
        (Vector3::new(4.0, -6.0, 9.0), Vector3::new(0.5, 0.2, -0.4)),
    ] {
        let (vt, vw) = virtual_input(&st, p, &omega, &f_t, &f_r, false, path.length(), None);
        let xdd = nalgebra::Vector6::new(a.x, a.y, a.z, omega_dot.x, omega_dot.y, omega_dot.z);
        let start =
            pathsnap_control::boundary::start_boundary(path, &st, p, &y, &v, &q_t, &omega, &xdd, &f_t, &f_r, None);
        for shape in [
            pathsnap_control::transition::Shape::Quintic,
            pathsnap_control::transition::Shape::JerkMatched,
        ] {
            let traj = pathsnap_control::transition::Transition::plan(0.0, 4.0, &start, &end, shape);
            let (v_ttc, _) =
                pathsnap_control::boundary::tracking_input(&traj, 0.0, p, &y, &v, &q_t, &omega, &f_t, &f_r);
            let dt = (v_ttc.fixed_rows::<3>(0) - vt).norm();
            let dw = (v_ttc.fixed_rows::<3>(3) - vw).norm();
            println!(
                "|f| {:.1} N, {shape:?}: |v_ttc - v_pfc| {dt:.1e} m/s^2, {dw:.1e} rad/s^2",
                f_t.norm()
            );
            assert!(
                dt < 1e-9 && dw < 1e-9,
                "{shape:?}, |f| {}: {dt:e} m/s^2, {dw:e} rad/s^2",
                f_t.norm()
            );
        }
        // The jerk-matched start: along the TCP's motion (velocity v, omega; acceleration a,
        // omega_dot) both virtual inputs also change alike at t0, by second-order forward
        // differences of each over 0, h, 2h. Their truncation error scales with h^2: 5e-7 of
        // the rate at h = 1e-5, 9e-8 at the h = 4e-6 used (rounding: about 1e-11).
        let traj = pathsnap_control::transition::Transition::plan(0.0, 4.0, &start, &end, p.switch.shape);
        let shifted = |h: f64| {
            let ys = y + h * v + 0.5 * h * h * a;
            let vs = v + h * a;
            let ws = omega + h * omega_dot;
            let qs = UnitQuaternion::from_scaled_axis(h * omega + 0.5 * h * h * omega_dot) * q_t;
            let sts = path_state(path, &ys, &vs, &qs, Some(st.projection.theta));
            let (vt, vw) = virtual_input(&sts, p, &ws, &f_t, &f_r, false, path.length(), None);
            let (v_ttc, _) = pathsnap_control::boundary::tracking_input(&traj, h, p, &ys, &vs, &qs, &ws, &f_t, &f_r);
            (nalgebra::Vector6::new(vt.x, vt.y, vt.z, vw.x, vw.y, vw.z), v_ttc)
        };
        let h = 4e-6;
        let ((pfc0, ttc0), (pfc1, ttc1), (pfc2, ttc2)) = (shifted(0.0), shifted(h), shifted(2.0 * h));
        let forward = |v0: nalgebra::Vector6<f64>, v1: nalgebra::Vector6<f64>, v2: nalgebra::Vector6<f64>| {
            (4.0 * v1 - 3.0 * v0 - v2) / (2.0 * h)
        };
        let (rate_pfc, rate_ttc) = (forward(pfc0, pfc1, pfc2), forward(ttc0, ttc1, ttc2));
        let rate_err = (rate_ttc - rate_pfc).norm();
        println!(
            "|f| {:.1} N: d/dt v_pfc {:.3e}, |d/dt v_ttc - d/dt v_pfc| {rate_err:.1e}",
            f_t.norm(),
            rate_pfc.norm()
        );
        assert!(rate_err < 5e-7 * rate_pfc.norm(), "|f| {}: {rate_err:e}", f_t.norm());
    }
}

#[test]
fn a_matched_start_commands_the_previous_task_acceleration() {
    // A mode change onto a path: the trajectory starts at the TCP's velocity with the reference
    // offset by kappa = y + K^-1 (M acc - f), eps_K = K_r^-1 (f_r - M_r omega_dot), so (4.44)
    // at t0 gives exactly the task acceleration `acc` the previous law commanded, with and
    // without a fed-back wrench, for gains that differ per axis.
    let path = arc(true);
    let mut p = Preset::PathSwitch.params();
    p.switch.trajectory = pathsnap_control::params::Impedance {
        mass: [0.9, 1.4, 1.2, 0.6, 1.1, 0.8],
        damping: [48.0, 70.0, 55.0, 2.0, 3.5, 4.0],
        stiffness: [700.0, 1100.0, 800.0, 25.0, 45.0, 60.0],
    };
    let end = pathsnap_control::boundary::end_boundary(&path, 0.1, &p);
    let acc = nalgebra::Vector6::new(0.8, -0.5, 1.2, 0.6, -0.9, 0.4);
    let mut worst: f64 = 0.0;
    for (f_t, f_r) in [
        (Vector3::zeros(), Vector3::zeros()),
        (Vector3::new(4.0, -6.0, 9.0), Vector3::new(0.5, 0.2, -0.4)),
    ] {
        let tcp = pathsnap_control::impedance::Tcp {
            pos: Vector3::new(0.45, 0.12, 0.31),
            vel: Vector3::new(0.05, -0.02, 0.01),
            omega: Vector3::new(0.1, -0.2, 0.3),
            rot: UnitQuaternion::from_euler_angles(2.9, 0.1, -0.3),
            f_t,
            f_r,
        };
        let start = pathsnap_control::boundary::matched_start(&tcp, &acc, &p);
        for shape in [
            pathsnap_control::transition::Shape::Quintic,
            pathsnap_control::transition::Shape::JerkMatched,
        ] {
            let traj = pathsnap_control::transition::Transition::plan(0.0, 4.0, &start, &end, shape);
            let (v, k) = pathsnap_control::boundary::tracking_input(
                &traj, 0.0, &p, &tcp.pos, &tcp.vel, &tcp.rot, &tcp.omega, &f_t, &f_r,
            );
            assert!((k.vel - tcp.vel).norm() < 1e-15 && (k.omega - tcp.omega).norm() < 1e-15);
            let err = (v - acc).amax();
            worst = worst.max(err);
            assert!(
                err < 1e-12,
                "{shape:?}, |f| {}: v {:?} vs acc {:?}",
                f_t.norm(),
                v.as_slice(),
                acc.as_slice()
            );
        }
    }
    println!("|v(t0) - acc| <= {worst:.1e}");
}

#[test]
fn the_nullspace_input_is_3_43_plus_the_barrier() {
    // v_n = -D_n qd - K_n (q - q0) (3.43), plus tau_kn(q) (3.45) for the combined law; by hand.
    use pathsnap_control::nullspace::nullspace_input;
    use pathsnap_control::params::NullspaceKind;
    let base = Preset::SnapIn.params().nullspace;
    let (q_min, q_max) = (V7::from_element(-2.0), V7::from_element(2.0));
    let q = V7::from([0.3, -0.5, 1.9, 0.0, -1.95, 0.7, -0.1]);
    let qd = V7::from([0.2, -0.1, 0.05, 0.4, -0.3, 0.0, 0.1]);
    let q0 = V7::from([0.1, 0.2, -0.3, 0.0, 0.5, 0.4, -0.2]);
    let (kp, dn) = (base.k_pd, base.damping);
    let pd = V7::from_fn(|i, _| -dn * qd[i] - kp * (q[i] - q0[i]));
    for (kind, want) in [
        (NullspaceKind::Pd, pd),
        (NullspaceKind::Barrier, -dn * qd + barrier(&q, &q_min, &q_max, &base)),
        (NullspaceKind::PdAndBarrier, pd + barrier(&q, &q_min, &q_max, &base)),
    ] {
        let p = NullspaceParams { kind, ..base };
        let got = nullspace_input(&q, &qd, &q0, &q_min, &q_max, &p);
        assert!(
            (got - want).amax() < 1e-12,
            "{kind:?}: {:?} vs {:?}",
            got.as_slice(),
            want.as_slice()
        );
    }
    // Joints 3 and 5 are within the barrier's reach (0.8 rad) of a limit: the barrier acts.
    assert!(barrier(&q, &q_min, &q_max, &base).amax() > 1.0);
}

#[test]
fn the_observer_is_a_first_order_lag_with_time_constant_one_over_k_o() {
    // (4.26): tau_e_est_dot = K_O (tau_e - tau_e_est). A step of tau_e at rest (M, g constant,
    // C = 0): the exact discretisation gives tau_e (1 - e^{-K_O t}) at every sample.
    let m = SMatrix::<f64, 2, 2>::new(2.0, 0.3, 0.3, 0.5);
    let g = SVector::<f64, 2>::new(4.0, -1.0);
    let tau_e = SVector::<f64, 2>::new(3.0, -2.0);
    let (gain, dt) = (25.0, 1e-3);
    let mut obs = ObserverState::<2>::new();
    let zero = SVector::<f64, 2>::zeros();
    let mut worst = 0.0f64;
    // Held at rest by tau = g - tau_e: the momentum stays zero.
    obs.update(gain, dt, &m, &SMatrix::zeros(), &g, &zero, &(g - tau_e));
    for k in 1..=200 {
        let est = obs.update(gain, dt, &m, &SMatrix::zeros(), &g, &zero, &(g - tau_e));
        let want = tau_e * (1.0 - (-gain * k as f64 * dt).exp());
        worst = worst.max((est - want).amax());
    }
    println!("worst deviation from tau_e (1 - exp(-K_O t)): {worst:.1e} Nm");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn a_calibrated_bias_is_removed_from_later_estimates() {
    // MomentumObserver::calibrate_bias at rest takes the estimate as a constant model error;
    // later estimates are the change from it.
    use pathsnap_control::observer::MomentumObserver;
    let m = SMatrix::<f64, 2, 2>::new(2.0, 0.3, 0.3, 0.5);
    let g = SVector::<f64, 2>::new(4.0, -1.0);
    let zero = SVector::<f64, 2>::zeros();
    let (bias, push) = (SVector::<f64, 2>::new(1.5, 0.7), SVector::<f64, 2>::new(-2.0, 3.0));
    let mut o = MomentumObserver::<2>::new(25.0);
    let mut est = zero;
    for _ in 0..1000 {
        est = o.update(1e-3, &m, &SMatrix::zeros(), &g, &zero, &(g - bias));
    }
    assert!((est - bias).amax() < 1e-9, "{:?}", est.as_slice());
    o.calibrate_bias();
    for _ in 0..1000 {
        est = o.update(1e-3, &m, &SMatrix::zeros(), &g, &zero, &(g - bias - push));
    }
    assert!(
        (est - push).amax() < 1e-9,
        "{:?} vs {:?}",
        est.as_slice(),
        push.as_slice()
    );
    o.reset();
    assert_eq!(o.state, ObserverState::new());
}

#[test]
fn beta_dot_matches_finite_differences_where_the_parametrisation_is_not_arc_length() {
    // (3.13), (3.16): on the chord-length spline sigma' . sigma'' != 0, so alpha_dot has the
    // term -2 alpha (sigma' . sigma'') theta*_dot / |sigma'|^2. At the point of the spline where
    // that is largest, the TCP at alpha = 0.5 on the normal: B_dot y_dot against central
    // differences of B y_dot at a fixed y_dot (the first row is the derivative of beta e_par).
    let path = twisted_spline(false);
    let q = UnitQuaternion::identity();
    let (lo, hi) = path.domain();
    let th = (1..400)
        .map(|k| lo + (hi - lo) * k as f64 / 400.0)
        .max_by(|a, b| {
            let f = |t: f64| {
                let s = path.sample(t);
                (s.d1.dot(&s.d2) / s.d1.norm_squared()).abs()
            };
            f(*a).total_cmp(&f(*b))
        })
        .expect("theta");
    let s = path.sample(th);
    let n2 = s.d2 - s.e_par * s.e_par.dot(&s.d2);
    let n = n2.normalize();
    let y0 = s.pos + 0.5 * s.d1.norm_squared() / n.dot(&s.d2) * n;
    let v = 0.3 * s.e_par + 0.1 * n;
    let st = path_state(&path, &y0, &v, &q, None);
    assert!(
        (st.projection.alpha - 0.5).abs() < 1e-6,
        "alpha {}",
        st.projection.alpha
    );
    let h = 2e-5;
    // B(t) y_dot(0) with y moving at v: the time derivative is B_dot y_dot.
    let b_ydot = |t: f64| {
        let (y, _) = motion(&y0, &v, &Vector3::zeros(), t);
        path_state(&path, &y, &v, &q, Some(st.projection.theta)).xi_dot
    };
    let fd = (b_ydot(h) - b_ydot(-h)) / (2.0 * h);
    let err = (fd - st.bdot_ydot).norm();
    let term = 2.0 * st.projection.alpha * s.d1.dot(&s.d2) * st.theta_dot / s.d1.norm_squared();
    println!(
        "|sigma'.sigma''|/|sigma'|^2 = {:.3}: |B_dot y_dot - fd| {err:.2e} (the -2 alpha ... term: {:.3} in alpha_dot)",
        (s.d1.dot(&s.d2) / s.d1.norm_squared()).abs(),
        term.abs()
    );
    assert!(term.abs() > 0.05, "the case must exercise the term: {term}");
    assert!(err < 5e-6, "|B_dot y_dot - fd| = {err:.3e}");
}

#[test]
fn the_feedback_force_maps_to_path_coordinates_by_the_transpose() {
    // (3.37): f_hat = (J_hat^+)^T tau = B^-T f, the adjoint of v_t = B^-1 v_xi:
    // f_hat . x = f . (B^-1 x) for every x; inside the arc (beta = 4/3).
    let (y, v, _, _) = inside_arc();
    let st = path_state(&arc(false), &y, &v, &UnitQuaternion::identity(), None);
    let f = Vector3::new(3.0, -4.0, 2.5);
    for x in [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::new(0.3, -1.2, 0.7)] {
        let (a, b) = (st.b_inv_t(&f).dot(&x), f.dot(&st.b_inv(&x)));
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // B^-1 inverts B: B (B^-1 x) = x with B = [beta e_par^T; e_perp^T; e_bin^T].
    let s = &st.sample;
    let x = Vector3::new(0.3, -1.2, 0.7);
    let w = st.b_inv(&x);
    let bw = Vector3::new(st.beta * s.e_par.dot(&w), s.e_perp.dot(&w), s.e_bin.dot(&w));
    assert!((bw - x).norm() < 1e-12, "{bw}");
}

#[test]
fn closed_paths_take_the_tangential_error_the_short_way_round() {
    // On a closed path of length L the tangential error lies in [-L/2, L/2): set point and
    // TCP either side of the seam are close, not L apart.
    use pathsnap_control::path_coordinates::path_error;
    let path = Path::new(PathSpec::Arc {
        name: "circle".into(),
        center: CENTER,
        axis: [0.0, 0.0, 1.0],
        start: [CENTER[0] + RADIUS, CENTER[1], CENTER[2]],
        sweep_deg: 360.0,
        orientation: OrientationSpec::EulerZyzDeg([0.0, 180.0, 0.0]),
        orientation_mode: ArcOrientation::Fixed,
    })
    .expect("circle");
    let l = path.length();
    let q = UnitQuaternion::identity();
    for (at, set, want) in [
        (0.02, l - 0.03, 0.05),
        (l - 0.01, 0.04, -0.05),
        (0.3, 0.1, 0.2),
        (0.1, 0.1 + 0.6 * l, -0.6 * l + l),
    ] {
        let y = path.sample(at).pos + Vector3::new(0.0, 0.0, 0.01);
        let st = path_state(&path, &y, &Vector3::zeros(), &q, None);
        let xi_d = Vector3::new(0.7, 0.004, -0.003);
        let e = path_error(&st, &xi_d, Some(set), true, l);
        assert!((e[0] - want).abs() < 1e-9, "xi_par {at}, set {set}: {} vs {want}", e[0]);
        assert!((e[2] - 0.013).abs() < 1e-12 && (e[1] + 0.004).abs() < 1e-12, "{e}");
        // Open, the same numbers give the plain difference.
        let open = path_error(&st, &Vector3::zeros(), Some(set), false, l);
        assert!((open[0] - (st.xi[0] - set)).abs() < 1e-12);
    }
}

#[test]
fn beyond_an_open_end_the_path_continues_along_its_tangent() {
    // The control coordinates beyond an open end: xi_par = L + the distance past the end
    // along the end tangent, the transversal ones in the end's frame, xi_dot their time
    // derivatives (central differences), alpha = 0 and no B_dot feed-forward.
    let path = arc(false);
    let end = path.sample(path.length());
    let q = UnitQuaternion::identity();
    let y0 = end.pos + 0.05 * end.e_par + 0.02 * end.e_perp - 0.01 * end.e_bin;
    let v = Vector3::new(0.1, -0.2, 0.05);
    let st = path_state(&path, &y0, &v, &q, None);
    assert_eq!(st.projection.clamped_at_end, Some(true));
    let want = Vector3::new(path.length() + 0.05, 0.02, -0.01);
    assert!((st.xi - want).norm() < 1e-12, "{} vs {want}", st.xi);
    let h = 1e-5;
    let xi = |t: f64| path_state(&path, &(y0 + v * t), &v, &q, Some(st.projection.theta)).xi;
    let fd = (xi(h) - xi(-h)) / (2.0 * h);
    assert!((fd - st.xi_dot).norm() < 1e-9, "{} vs {fd}", st.xi_dot);
    assert_eq!((st.projection.alpha, st.beta), (0.0, 1.0));
    assert_eq!(st.bdot_ydot, Vector3::zeros());
}

#[test]
fn at_the_beta_limit_beta_is_held_and_so_is_its_feed_forward() {
    // Near the centre of curvature (alpha -> 1) beta is limited to BETA_MAX; B is then
    // [BETA_MAX e_par; e_perp; e_bin] with a constant beta. 1 mm from the arc's centre:
    // alpha = 0.995.
    use pathsnap_control::path_coordinates::BETA_MAX;
    let path = arc(false);
    let q = UnitQuaternion::identity();
    let phi = 60f64.to_radians();
    let y0 = Vector3::from(CENTER) + 0.001 * Vector3::new(phi.cos(), phi.sin(), 0.0);
    // Along the arc, outward (alpha_dot != 0) and up.
    let v = Vector3::new(-0.01 * phi.sin(), 0.01 * phi.cos(), 0.0)
        + 0.01 * Vector3::new(phi.cos(), phi.sin(), 0.0)
        + Vector3::new(0.0, 0.0, 0.02);
    let st = path_state(&path, &y0, &v, &q, None);
    assert!(
        st.projection.alpha > 1.0 - 1.0 / BETA_MAX,
        "alpha {}",
        st.projection.alpha
    );
    assert!((st.beta - BETA_MAX).abs() < 1e-9, "beta {}", st.beta);
    // Held beta: B_dot y_dot = theta*_dot [beta de_par; de_perp; de_bin] y_dot with
    // theta*_dot = beta e_par . y_dot / |sigma'| (by hand; no beta_dot = beta^2 alpha_dot term,
    // which here would be of the order of BETA_MAX^2).
    let sm = &st.sample;
    let theta_dot = BETA_MAX * sm.e_par.dot(&v) / sm.d1.norm();
    let want = theta_dot * Vector3::new(BETA_MAX * sm.de_par.dot(&v), sm.de_perp.dot(&v), sm.de_bin.dot(&v));
    let err = (st.bdot_ydot - want).norm();
    println!(
        "at alpha {:.4}: |B_dot y_dot - by hand| {err:.2e} (|B_dot y_dot| {:.3})",
        st.projection.alpha,
        want.norm()
    );
    assert!(err < 1e-9 * (1.0 + want.norm()), "|B_dot y_dot - by hand| = {err:.3e}");
}

#[test]
fn the_pseudoinverse_is_damped_by_its_law_near_singularities_and_exact_elsewhere() {
    // (3.30) with damped least squares: w = sqrt(det(J J^T)); lambda^2 = lambda_max^2
    // (1 - (w / w0)^2) below w0, else 0; J^+ = J^T (J J^T + lambda^2 I)^-1. Against
    // nalgebra's determinant and general inverse, from the elbow nearly stretched to bent.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&model);
    let p = Preset::SnapIn.params().pseudoinverse;
    let (w0, lmax) = (p.manipulability_threshold, p.lambda_max);
    let (mut damped_cases, mut worst) = (0, [0.0f64; 3]);
    let (mut exact_cases, mut worst_exact) = (0, 0.0f64);
    let stretched = [0.005, 0.01, 0.02, 0.04, 0.08, 0.15, 0.3, 0.6, 1.3].map(|q4| [0.1, 0.3, -0.2, q4, 0.3, 0.5, 0.0]);
    let bent = [
        [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0],
        [0.3, 0.8, -0.4, -1.6, 0.5, 0.7, 0.2],
    ];
    for qa in stretched.into_iter().chain(bent) {
        let q = V7::from(qa);
        pathsnap_models::compute_all_terms(&model, &mut d, &q, &V7::zeros());
        let j = d.jacobian;
        let got = pathsnap_control::pseudoinverse::pseudoinverse(&j, &p).expect("pinv");
        let jjt = j * j.transpose();
        let w = jjt.determinant().sqrt();
        let lambda_sq = if w < w0 {
            lmax * lmax * (1.0 - (w / w0).powi(2))
        } else {
            0.0
        };
        let want = j.transpose()
            * (jjt + SMatrix::<f64, 6, 6>::identity() * lambda_sq)
                .try_inverse()
                .expect("invertible");
        let errs = [
            (got.manipulability - w).abs() / w,
            (got.lambda_sq - lambda_sq).abs(),
            (got.pinv - want).norm() / want.norm(),
        ];
        if w / w0 > 0.1 && w / w0 < 0.9 {
            damped_cases += 1;
        }
        if w > w0 {
            exact_cases += 1;
            worst_exact = worst_exact.max(errs[2]);
        }
        for (a, e) in worst.iter_mut().zip(errs) {
            *a = a.max(e);
        }
        assert!(
            errs[0] < 2e-10 && errs[1] < 1e-16 && errs[2] < 1e-13,
            "q {qa:?}: w {w:.3e} (w0 {w0}), errors {errs:?}"
        );
    }
    println!(
        "pseudoinverse: manipulability {:.1e} (relative), lambda^2 {:.1e}, J^+ {:.1e} (relative; \
         {worst_exact:.1e} undamped)",
        worst[0], worst[1], worst[2]
    );
    assert!(
        damped_cases >= 2,
        "the cases must exercise the damping law between 0 and w0"
    );
    assert!(exact_cases >= 1, "the cases must include an undamped one");
}

#[test]
fn the_spline_frame_is_the_transported_normal_integrated_independently() {
    // (3.6a) integrated here on its own: e' = -(e_par' . e) e_par along the open twisted
    // spline from its start normal, by RK4 on 80,000 steps of theta, with e_par and its
    // derivative from the samples (exact cubic derivatives), against the spline's normal at
    // its end (a node of its own grid, so no interpolation) and at each knot.
    let path = twisted_spline(false);
    let (lo, hi) = path.domain();
    let rhs = |th: f64, e: &Vector3<f64>| {
        let s = path.sample(th);
        -s.e_par * s.de_par.dot(e)
    };
    let n = 80_000;
    let h = (hi - lo) / n as f64;
    let mut e = path.sample(lo).e_perp;
    let (mut worst, mut between): (f64, f64) = (0.0, 0.0);
    for k in 0..n {
        let th = lo + h * k as f64;
        let k1 = rhs(th, &e);
        let k2 = rhs(th + 0.5 * h, &(e + 0.5 * h * k1));
        let k3 = rhs(th + 0.5 * h, &(e + 0.5 * h * k2));
        let k4 = rhs(th + h, &(e + h * k3));
        e += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        if k + 1 == n {
            let s = path.sample(hi);
            worst = worst.max((e - s.e_perp).norm());
        } else if (k + 1) % 97 == 0 {
            // Between the code's grid nodes its normal is a cubic Hermite interpolation.
            let s = path.sample(th + h);
            between = between.max((e - s.e_perp).norm());
        }
    }
    println!("|e_perp - independent RK4|: {worst:.1e} at the end, at most {between:.1e} between grid nodes");
    // The steps here cross the knots, where the spline's third derivative jumps, so this
    // integration converges slower than fourth order: 1.7e-7 at 5,000 steps, 2.1e-8 at
    // 20,000, 2.8e-10 at 80,000; the code's own steps end at the knots.
    assert!(worst < 2e-9, "{worst:e}");
    // The interpolation's error (fourth order in the grid step, a 32nd of a segment).
    assert!(between < 2e-6, "{between:e}");
}

#[test]
fn the_spline_length_is_the_limit_of_inscribed_polylines() {
    // The arc length by Gauss-Legendre per segment against inscribed polylines of 2^14 and
    // 2^15 chords, extrapolated (Richardson: the chord sum's error falls as 1/n^2).
    for closed in [false, true] {
        let path = twisted_spline(closed);
        let (lo, hi) = path.domain();
        let chords = |n: usize| -> f64 {
            (0..n)
                .map(|k| {
                    let (a, b) = (
                        lo + (hi - lo) * k as f64 / n as f64,
                        lo + (hi - lo) * (k + 1) as f64 / n as f64,
                    );
                    (path.position(b.min(hi - 1e-15 * closed as u8 as f64)) - path.position(a)).norm()
                })
                .sum()
        };
        let (c1, c2) = (chords(1 << 14), chords(1 << 15));
        let extrapolated = c2 + (c2 - c1) / 3.0;
        let err = (path.length() - extrapolated).abs();
        println!(
            "closed {closed}: length {:.9} m, polylines {extrapolated:.9} m, {err:.1e}",
            path.length()
        );
        // One 5-point Gauss-Legendre rule per segment was 2.5e-7 m off here (open) and 2.0e-4 m
        // (closed); with 8 parts per segment 4.5e-14 and 2.2e-10 m (a composite Simpson rule on
        // 200,000 intervals agrees with the polylines to 1e-9).
        assert!(err < 1e-9, "closed {closed}: {} vs {extrapolated}", path.length());
        // sample's arc length runs from 0 to the length.
        let s_end = path.sample(if closed { hi - 1e-12 } else { hi }).arc_length;
        assert!((s_end - path.length()).abs() < 1e-9, "{s_end}");
    }
}

#[test]
fn a_closed_spline_frame_closes_at_the_seam() {
    // The transported normal does not close (holonomy, 0.96 rad on this spline); the code
    // twists it back evenly, so the frame is continuous across the seam: the normal just
    // before the end of the domain is the one at its start.
    let path = twisted_spline(true);
    let (lo, hi) = path.domain();
    let (before, after) = (path.sample(hi - 1e-9), path.sample(lo));
    let jump = (before.e_perp - after.e_perp).norm() + (before.e_bin - after.e_bin).norm();
    println!("frame jump across the seam {jump:.1e}");
    assert!(jump < 1e-7, "{jump:e}");
}

#[test]
fn a_closed_spline_reports_the_derivative_of_its_angular_velocity_across_the_seam() {
    // dw/dtheta of the desired orientation (a feed-forward term) against central differences
    // of the sampled w at a step 6 times the code's, all round a closed spline (5e-7 relative;
    // measured 8e-8, the differences' truncation) and just after and before its seam, where
    // the code's differences wrap. The seam is a knot, where w's second derivative jumps, so there two central differences of different
    // steps differ by O(h): 1.7e-4 relative here; allowed 1e-3 (a wrong wrap is off by O(1)).
    let path = twisted_spline(true);
    let (lo, hi) = path.domain();
    let h = 1e-4;
    let (mut worst, mut seam): (f64, f64) = (0.0, 0.0);
    let thetas = (0..60).map(|k| (lo + (hi - lo) * (k as f64 + 0.3) / 60.0, 5e-7));
    for (th, tol) in thetas.chain([(lo + 1e-7, 1e-3), (hi - 1e-7, 1e-3)]) {
        let fd = (path.sample(th + h).w - path.sample(th - h).w) / (2.0 * h);
        let err = (path.sample(th).dw - fd).norm() / fd.norm().max(1.0);
        if tol < 1e-4 {
            worst = worst.max(err);
        } else {
            seam = seam.max(err);
        }
        assert!(err < tol, "theta {th}: dw {:?} vs {:?}", path.sample(th).dw, fd);
    }
    println!("|dw - differences| <= {worst:.1e} (relative), {seam:.1e} at the seam");
}
