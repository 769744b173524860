//! Closed-loop checks of path-following impedance control (Chapter 3) with the plant at 1 kHz.

mod common;

use common::*;
use nalgebra::{Vector3, Vector6};
use pathsnap_control::path::{ArcOrientation, OrientationSpec, PathSpec, Waypoint};
use pathsnap_control::*;

fn drilling_line() -> (Path, Vector3<f64>) {
    let (p, q) = tcp_at(&q_start());
    // Along the drill axis (the TCP's z axis), as a drilling path is.
    let dir = q * Vector3::z();
    (line_through("line", p, dir, 0.2, 0.2, q), p)
}

/// Path following on `path` from the start pose with the Snap-In preset's impedance.
fn following(path: Path, feedback: bool) -> Loop {
    Loop::new(
        q_start(),
        params(Preset::SnapIn, feedback),
        vec![path],
        Mode::PathFollowing { path: 0 },
    )
}

/// Step response of `m x'' + d x' + k x = k x_d` from rest (overdamped or underdamped).
fn second_order_step(m: f64, d: f64, k: f64, x_d: f64, t: f64) -> f64 {
    let disc = d * d - 4.0 * m * k;
    if disc > 0.0 {
        let (r1, r2) = ((-d + disc.sqrt()) / (2.0 * m), (-d - disc.sqrt()) / (2.0 * m));
        x_d * (1.0 + (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r1 - r2))
    } else {
        let (a, w) = (-d / (2.0 * m), (-disc).sqrt() / (2.0 * m));
        x_d * (1.0 - (a * t).exp() * ((w * t).cos() - a / w * (w * t).sin()))
    }
}

#[test]
fn exact_linearization_gives_the_designed_second_order_response() {
    for preset in [Preset::SnapIn, Preset::PathSwitch] {
        let (path, _) = drilling_line();
        let mut p = params(preset, true);
        let step = 0.005;
        p.setpoint.xi[1] = step;
        let mut l = Loop::new(q_start(), p, vec![path], Mode::PathFollowing { path: 0 });
        let imp = p.impedance;
        let mut worst = 0.0f64;
        for k in 0..1500 {
            l.step(Vector6::zeros());
            // The controller sampled xi at the start of this period: compare with the analytic
            // response at that instant (the first sample is t = 0).
            let xi = l.ctrl.signals().paths[0].xi;
            let t = k as f64 * DT;
            let expected = second_order_step(imp.mass[1], imp.damping[1], imp.stiffness[1], step, t);
            worst = worst.max((xi[1] - expected).abs());
            assert!(xi[2].abs() < 0.02 * step, "{preset:?}: binormal moved {}", xi[2]);
        }
        println!(
            "{preset:?}: worst deviation from the analytic response {:.3e} m ({:.2} % of the step)",
            worst,
            100.0 * worst / step
        );
        assert!(worst < 0.02 * step, "{preset:?}: {worst:e}");
    }
}

#[test]
fn a_transversal_push_deflects_by_f_over_k_with_feedback() {
    let (path, _) = drilling_line();
    let mut l = following(path, true);
    let e_perp = l.ctrl.paths()[0].sample(0.2).e_perp;
    let f = 10.0;
    for _ in 0..3000 {
        l.step(force(f * e_perp));
    }
    let xi = l.ctrl.signals().paths[0].xi;
    let expected = f / 500.0;
    println!("feedback on: xi_perp {:.5} m, F/k = {expected:.5} m", xi[1]);
    assert!(
        (xi[1] - expected).abs() < 0.02 * expected,
        "xi_perp {} vs {expected}",
        xi[1]
    );
}

#[test]
fn with_the_passive_feedback_a_push_and_a_twist_still_deflect_by_f_over_k() {
    // The low-passed feedback settles to the measured wrench: at rest K e = f again, for a
    // force and a TCP torque together: |eps| = tau / k_r for the rotational spring K_r eps
    // (eps the quaternion error's vector part, about half the angle).
    let (path, _) = drilling_line();
    let mut params = params(Preset::SnapIn, true);
    params.feedback.passive = true;
    let mut l = Loop::new(q_start(), params, vec![path], Mode::PathFollowing { path: 0 });
    let st = l.ctrl.paths()[0].sample(0.2);
    let (f, torque) = (10.0, 1.0);
    let axis = st.e_par;
    let w = Vector6::new(
        f * st.e_perp.x,
        f * st.e_perp.y,
        f * st.e_perp.z,
        torque * axis.x,
        torque * axis.y,
        torque * axis.z,
    );
    for _ in 0..15_000 {
        l.step(w);
    }
    let s = l.ctrl.path_state(0).expect("state");
    let k = l.ctrl.params().impedance.stiffness;
    let (want_t, want_r) = (f / k[1], torque / k[3]);
    let (err_t, err_r) = ((s.xi[1] - want_t).abs() / want_t, (s.d_r - want_r).abs() / want_r);
    println!(
        "passive feedback: xi_perp {:.5} m (F/k {want_t:.5}, off by {err_t:.1e}), |eps| {:.5} (tau/k_r {want_r:.5}, {err_r:.1e})",
        s.xi[1],
        s.d_r
    );
    assert!(
        err_t < 1e-6 && err_r < 1e-4,
        "xi_perp {} vs {want_t}, |eps| {} vs {want_r}",
        s.xi[1],
        s.d_r
    );
}

#[test]
fn without_feedback_the_deflection_follows_the_apparent_inertia() {
    let (path, _) = drilling_line();
    let mut l = following(path, false);
    let st = l.ctrl.paths()[0].sample(0.2);
    let w = force(10.0 * st.e_perp + 5.0 * st.e_bin);
    for _ in 0..4000 {
        l.step(w);
    }
    // docs/thesis.md: K e = M^d Lambda^-1 F at rest, i.e. e_perp = (M/K) e_perp . (J M^-1 J^T W)_t.
    let d = l.ctrl.data();
    let acc = pathsnap_control::controller::tcp_acceleration_of(d, &(d.jacobian.transpose() * w));
    let acc_t = Vector3::new(acc[0], acc[1], acc[2]);
    let imp = l.ctrl.params().impedance;
    let st = l.ctrl.path_state(0).expect("state");
    let predicted = Vector3::new(
        0.0,
        imp.mass[1] / imp.stiffness[1] * st.sample.e_perp.dot(&acc_t),
        imp.mass[2] / imp.stiffness[2] * st.sample.e_bin.dot(&acc_t),
    );
    let xi = st.xi;
    println!(
        "feedback off: xi = ({:.5}, {:.5}) predicted ({:.5}, {:.5}); F/k would be ({:.5}, {:.5})",
        xi[1],
        xi[2],
        predicted[1],
        predicted[2],
        10.0 / 500.0,
        5.0 / 500.0
    );
    for i in 1..3 {
        assert!(
            (xi[i] - predicted[i]).abs() < 0.05 * predicted.norm(),
            "component {i}: {} vs {}",
            xi[i],
            predicted[i]
        );
    }
}

#[test]
fn a_tangential_push_slides_along_a_line_without_transversal_error() {
    let (path, _) = drilling_line();
    let mut l = following(path, true);
    let e_par = l.ctrl.paths()[0].sample(0.2).e_par;
    let (mut worst, start) = (0.0f64, 0.2);
    let mut slid = 0.0;
    for _ in 0..1000 {
        l.step(force(20.0 * e_par));
        let s = l.ctrl.signals().paths[0];
        worst = worst.max(s.xi[1].hypot(s.xi[2]));
        slid = s.xi[0] - start;
        if slid > 0.15 {
            break;
        }
    }
    println!("slid {slid:.3} m, worst transversal error {worst:.2e} m");
    assert!(slid > 0.1, "only slid {slid}");
    assert!(worst < 5e-4, "transversal error {worst}");
}

/// Pushes tangentially around `path` with force `f` for `secs`; returns the worst transversal
/// error, the largest per-step jump of theta* (wrap-aware) and the number of seam crossings.
fn push_around(path: Path, f: f64, secs: f64) -> (f64, f64, usize, f64) {
    let closed = path.is_closed();
    let (lo, hi) = path.domain();
    let mut l = following(path, true);
    let (mut worst, mut jump, mut wraps, mut travelled) = (0.0f64, 0.0f64, 0usize, 0.0);
    let mut prev: Option<f64> = None;
    let mut tangent = Vector3::zeros();
    for _ in 0..(secs / DT) as usize {
        let o = l.step(force(f * tangent));
        let st = *l.ctrl.path_state(0).expect("state");
        tangent = st.sample.e_par;
        let th = st.projection.theta;
        if let Some(p) = prev {
            let mut dth = th - p;
            if closed && dth.abs() > 0.5 * (hi - lo) {
                wraps += 1;
                dth -= (hi - lo) * dth.signum();
            }
            jump = jump.max(dth.abs());
            travelled += dth;
        }
        prev = Some(th);
        if st.projection.clamped_at_end.is_none() {
            worst = worst.max(st.xi[1].hypot(st.xi[2]));
        }
        assert!(o.q.iter().all(|x| x.is_finite()));
    }
    (worst, jump, wraps, travelled)
}

fn tcp_frame() -> (Vector3<f64>, nalgebra::UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
    let (p, q) = tcp_at(&q_start());
    // A horizontal plane through the TCP; u sideways, v towards the base (staying in reach).
    (p, q, Vector3::y(), -Vector3::x())
}

#[test]
fn pushed_around_a_closed_arc_the_tcp_stays_on_it_across_the_seam() {
    let (p, q, u, _v) = tcp_frame();
    let r = 0.1;
    let center = p - r * u;
    let spec = PathSpec::Arc {
        name: "circle".into(),
        center: center.into(),
        axis: [0.0, 0.0, 1.0],
        start: p.into(),
        sweep_deg: 360.0,
        orientation: OrientationSpec::from_quat(&q),
        orientation_mode: ArcOrientation::Fixed,
    };
    let (worst, jump, wraps, travelled) = push_around(Path::new(spec).expect("arc"), 2.0, 5.0);
    println!(
        "arc: worst transversal {worst:.2e} m, largest theta step {jump:.2e}, {wraps} seam crossings, {travelled:.3} m"
    );
    assert!(wraps >= 1, "never crossed the seam (travelled {travelled} m)");
    assert!(worst < 1e-3, "{worst}");
    assert!(jump < 2e-3, "theta* jumped by {jump}");
}

#[test]
fn pushed_along_an_open_and_a_closed_spline_the_tcp_stays_on_it() {
    let (p, q, u, v) = tcp_frame();
    let wp = |x: f64, y: f64| Waypoint {
        pos: (p + x * u + y * v).into(),
        orientation: OrientationSpec::from_quat(&q),
    };
    let open = PathSpec::Spline {
        name: "taught".into(),
        waypoints: vec![
            wp(0.0, 0.0),
            wp(0.06, 0.03),
            wp(0.12, 0.0),
            wp(0.18, -0.04),
            wp(0.25, 0.0),
        ],
        closed: false,
    };
    let (worst, jump, _, travelled) = push_around(Path::new(open).expect("spline"), 2.0, 2.0);
    println!("open spline: worst {worst:.2e} m, largest theta step {jump:.2e}, travelled {travelled:.3}");
    assert!(travelled > 0.15 && worst < 1e-3 && jump < 2e-3);

    let r = 0.1;
    let ring: Vec<Waypoint> = (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            wp(r * (a.cos() - 1.0), r * a.sin())
        })
        .collect();
    let closed = PathSpec::Spline {
        name: "ring".into(),
        waypoints: ring,
        closed: true,
    };
    let (worst, jump, wraps, travelled) = push_around(Path::new(closed).expect("spline"), 2.0, 5.0);
    println!(
        "closed spline: worst {worst:.2e} m, largest theta step {jump:.2e}, {wraps} seam crossings, {travelled:.3}"
    );
    assert!(wraps >= 1 && worst < 1e-3 && jump < 2e-3);
}
