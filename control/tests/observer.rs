//! The observer's optional low-pass and the deadband and threshold the belief system's force
//! passes (Section 4.2.1), in closed loop with the plant at 1 kHz.

mod common;

use common::*;
use nalgebra::Vector3;
use pathsnap_control::*;

/// Path following on a line through the start pose while a sideways push ramps up over 0.5 s
/// to `f` newtons and stays; returns the estimated TCP wrench, whether it was valid, and the
/// torque of each step. Without feedback the estimate does not enter the torque.
fn follow_and_push(f: f64, observer: impl Fn(&mut ControllerParams)) -> (Vec<[f64; 6]>, Vec<bool>, Vec<V7>) {
    let (p, q) = tcp_at(&q_start());
    let path = line_through("line", p, q * Vector3::z(), 0.2, 0.2, q);
    let mut params = params(Preset::PathSwitch, false);
    observer(&mut params);
    let mut l = Loop::new(q_start(), params, vec![path], Mode::PathFollowing { path: 0 });
    let side = q * Vector3::y();
    let (mut est, mut valid, mut tau) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..2000 {
        let ramp = (k as f64 * DT / 0.5).min(1.0);
        l.step(force(f * ramp * side));
        est.push(l.ctrl.signals().f_est);
        valid.push(l.ctrl.signals().f_est_valid);
        tau.push(*l.ctrl.tau());
    }
    (est, valid, tau)
}

#[test]
fn the_low_pass_filters_the_estimate_with_its_exact_discrete_first_order_lag() {
    // w_k = w_(k-1) + a (f_k - w_(k-1)), a = 1 - exp(-2 pi f_c dt): the zero-order-hold
    // discretisation of a first-order low-pass with corner f_c, applied to the estimate the
    // same run has without the filter.
    let hz = 5.0;
    let (raw, _, tau_raw) = follow_and_push(20.0, |_| {});
    let (filtered, _, tau_filtered) = follow_and_push(20.0, |p| p.observer.lowpass_hz = Some(hz));
    assert_eq!(
        tau_raw, tau_filtered,
        "without feedback the filter does not change the torque"
    );
    let a = 1.0 - (-std::f64::consts::TAU * hz * DT).exp();
    let mut w = [0.0; 6];
    let mut worst = 0.0f64;
    for (f, got) in raw.iter().zip(&filtered) {
        for i in 0..6 {
            w[i] += a * (f[i] - w[i]);
            worst = worst.max((got[i] - w[i]).abs());
        }
    }
    let last = raw.last().expect("steps");
    let pushed = Vector3::new(last[0], last[1], last[2]).norm();
    println!("low-pass {hz} Hz: largest deviation from the filter by hand {worst:.1e} N ({pushed:.2} N estimated)");
    assert!(pushed > 19.0, "the estimate settles at the push: {pushed} N");
    assert!(worst < 1e-12, "{worst:e}");
    // The filter lags a ramp by its rate times the time constant tau = 1/(2 pi f_c) = 32 ms,
    // less exp(-t / tau) of it while it starts: 0.2 s into the 40 N/s ramp, 1.27 N.
    let k = 200;
    let norm = |v: &[f64; 6]| Vector3::new(v[0], v[1], v[2]).norm();
    let rate = (norm(&raw[k + 1]) - norm(&raw[k - 1])) / (2.0 * DT);
    let tau_f = 1.0 / (std::f64::consts::TAU * hz);
    let want = rate * tau_f * (1.0 - (-0.2 / tau_f).exp());
    let lag = norm(&raw[k]) - norm(&filtered[k]);
    println!("lag at 0.2 s: {lag:.3} N, rate x tau: {want:.3} N");
    assert!((lag - want).abs() < 0.05 * want, "lag {lag} N, want {want} N");
}

#[test]
fn the_force_counts_as_valid_once_it_exceeds_the_deadband_plus_the_threshold() {
    // Threshold 5 N: a 12 N push is valid; with a 10 N deadband it is 2 N and not, while a
    // 20 N one (10 N after the deadband) is.
    let threshold = Preset::PathSwitch.params().observer.force_threshold;
    assert_eq!(threshold, 5.0);
    let settled = |f: f64, deadband: f64| {
        let (est, valid, _) = follow_and_push(f, |p| p.observer.deadband = deadband);
        let last = est.last().expect("steps");
        let norm = Vector3::new(last[0], last[1], last[2]).norm();
        assert!((norm - f).abs() < 0.5, "estimate {norm} N for a {f} N push");
        *valid.last().expect("steps")
    };
    assert!(settled(12.0, 0.0));
    assert!(!settled(12.0, 10.0));
    assert!(settled(20.0, 10.0));
    assert!(!settled(4.0, 0.0));
}

/// The (M, D, K) triples of direction `r` the mode's law uses, as the feedback module states
/// them: the path impedance and the trajectory tracking in the path modes (tracking alone
/// during a transition), the path impedance and the free motion (mass `m_free`, damping
/// `m_free D_dam`, no spring) in Snap-In, and in the Orientation Snap for the rotation, free
/// motion alone otherwise.
fn law_impedances(p: &ControllerParams, mode: Mode, in_transition: bool, r: usize) -> Vec<(f64, f64, f64)> {
    let (imp, tr, sp) = (&p.impedance, &p.switch.trajectory, &p.snap);
    let path = (imp.mass[r], imp.damping[r], imp.stiffness[r]);
    let tracking = (tr.mass[r], tr.damping[r], tr.stiffness[r]);
    let free = if r < 3 {
        (sp.free_mass_t, sp.free_mass_t * sp.d_dam_t[r], 0.0)
    } else {
        (sp.free_inertia_r, sp.free_inertia_r * sp.d_dam_r[r - 3], 0.0)
    };
    match mode {
        Mode::PathFollowing { .. } | Mode::PathSwitch if in_transition => vec![tracking],
        Mode::PathFollowing { .. } | Mode::PathSwitch => vec![path, tracking],
        Mode::SnapIn => vec![path, free],
        Mode::OrientationSnap if r >= 3 => vec![path, free],
        _ => vec![free],
    }
}

#[test]
fn the_passive_feedback_filters_at_the_cutoffs_of_the_mode_s_impedances() {
    // With the passive feedback the translational force is low-passed at the highest cutoff
    // that keeps each of the law's impedances passive for the robot's apparent masses here
    // (capped at max_cutoff_hz), the torque at the lowest such cutoff of the rotational ones.
    let (p0, q) = tcp_at(&q_start());
    let on_it = line_through("on", p0, q * Vector3::z(), 0.2, 0.2, q);
    // 3 cm beside the TCP: constructed in path following, the controller enters the path with
    // a transition.
    let beside = line_through("beside", p0 + 0.03 * (q * Vector3::y()), q * Vector3::z(), 0.2, 0.2, q);
    let aside = line_through("aside", p0 + 0.3 * (q * Vector3::y()), q * Vector3::z(), 0.2, 0.2, q);
    // The last entry: the largest cutoff (20 Hz by default) capping the force's.
    let follow = Mode::PathFollowing { path: 0 };
    let cases = [
        (
            "Snap-In",
            Preset::SnapIn,
            Mode::SnapIn,
            vec![on_it.clone()],
            false,
            20.0,
        ),
        (
            "path following",
            Preset::PathSwitch,
            follow,
            vec![on_it.clone()],
            false,
            20.0,
        ),
        (
            "capped at 0.05 Hz",
            Preset::PathSwitch,
            follow,
            vec![on_it.clone()],
            false,
            0.05,
        ),
        ("entering a path", Preset::PathSwitch, follow, vec![beside], true, 20.0),
        (
            "Path Switch",
            Preset::PathSwitch,
            Mode::PathSwitch,
            vec![on_it.clone(), aside],
            false,
            20.0,
        ),
        (
            "Orientation Snap",
            Preset::TeachIn,
            Mode::OrientationSnap,
            vec![],
            false,
            20.0,
        ),
    ];
    for (name, preset, mode, paths, transition, cap_hz) in cases {
        let mut params = params(preset, true);
        params.feedback.passive = true;
        params.feedback.max_cutoff_hz = cap_hz;
        // Free-motion dampings that differ per axis, so that each axis's own one counts.
        params.snap.d_dam_t = [8.0, 10.0, 13.0];
        params.snap.d_dam_r = [7.0, 10.0, 14.0];
        let mut l = Loop::new(q_start(), params, paths, mode);
        for _ in 0..20 {
            l.step(force(Vector3::new(5.0, 0.0, 0.0)));
        }
        assert_eq!(l.ctrl.signals().in_transition, transition, "{name}");
        let d = l.ctrl.data();
        let mut chol = nalgebra::SMatrix::<f64, 7, 7>::zeros();
        pathsnap_models::cholesky(&d.mass_matrix, &mut chol).expect("positive definite");
        let range = |rows: usize| {
            let j3 = d.jacobian.fixed_rows::<3>(rows).into_owned();
            pathsnap_control::feedback::apparent_mass_range(&chol, &j3)
        };
        let p = l.ctrl.params();
        let band = |r0: usize, (lo, hi): (f64, f64)| {
            let pairs = (r0..r0 + 3).flat_map(|r| law_impedances(p, mode, transition, r));
            pathsnap_control::feedback::passive_band(lo, hi, pairs)
        };
        let want_t = band(0, range(0))
            .1
            .min(std::f64::consts::TAU * p.feedback.max_cutoff_hz);
        let want_r = band(3, range(3)).0;
        let state = l.ctrl.snapshot().state;
        let (got_t, got_r) = (state.feedback_force.cutoff, state.feedback_torque.cutoff);
        println!("{name}: force cutoff {got_t:.2} rad/s (by hand {want_t:.2}), torque {got_r:.2} rad/s ({want_r:.2})");
        assert!((got_t - want_t).abs() <= 1e-12 * want_t, "{name}: {got_t} vs {want_t}");
        assert!((got_r - want_r).abs() <= 1e-12 * want_r, "{name}: {got_r} vs {want_r}");
    }
}

fn model() -> pathsnap_models::RobotModel<7> {
    pathsnap_models::iiwa14(
        pathsnap_models::InertiaSet::LbrstackCad,
        pathsnap_models::ToolKind::Drill,
    )
    .expect("model")
}

/// The wrench `[f; m]` as joint torques at `q`: `J^T [f; m]`.
fn wrench_torque(j: &nalgebra::SMatrix<f64, 6, 7>, f: Vector3<f64>, m: Vector3<f64>) -> V7 {
    j.transpose() * nalgebra::Vector6::new(f[0], f[1], f[2], m[0], m[1], m[2])
}

/// One step of the discrete first-order lag at cutoff `w` [rad/s] (`w = 0`: no filter).
fn lag(prev: Vector3<f64>, x: Vector3<f64>, w: f64) -> Vector3<f64> {
    match w > 0.0 {
        true => prev + (1.0 - (-w * DT).exp()) * (x - prev),
        false => x,
    }
}

#[test]
fn the_passive_feedback_feeds_back_the_wrench_low_passed_at_its_cutoffs_or_the_twist_unfiltered_without_one() {
    // Open loop at a fixed configuration: a controller with the passive feedback, fed a
    // varying wrench, commands what a controller without the filter commands when fed the
    // wrench low-passed by hand at the first one's cutoffs (force and torque each through
    // the discrete first-order lag y_k = y_(k-1) + (1 - exp(-w dt)) (x_k - y_(k-1)), from the
    // first step's 0). With no rotational stiffness no rotational impedance bounds the
    // torque's cutoff from below (w = 0): the twist is fed back as measured.
    let (p0, q) = tcp_at(&q_start());
    let path = line_through("on", p0, q * Vector3::z(), 0.2, 0.2, q);
    for k_r in [None, Some(0.0)] {
        let mut passive = params(Preset::SnapIn, true);
        if let Some(k) = k_r {
            passive.impedance.stiffness[3..].fill(k);
        }
        passive.feedback.passive = true;
        let mut plain = passive;
        plain.feedback.passive = false;
        let mut a = Controller::new(model(), passive, vec![path.clone()], Mode::SnapIn).expect("passive");
        let mut b = Controller::new(model(), plain, vec![path.clone()], Mode::SnapIn).expect("plain");
        let at = |tau_ext: V7| ControllerInput {
            q: q_start(),
            qd: V7::zeros(),
            tau_ext,
        };
        a.step(&at(V7::zeros())).expect("step");
        b.step(&at(V7::zeros())).expect("step");
        let j = a.data().jacobian;
        let (mut f_lag, mut m_lag) = (Vector3::zeros(), Vector3::zeros());
        let mut worst = 0.0f64;
        for k in 0..60 {
            let t = k as f64 * DT;
            // Steps at k = 10 and 25 Hz oscillations, in the force and in the twist.
            let (step, wave) = (f64::from(u8::from(k >= 10)), (std::f64::consts::TAU * 25.0 * t).sin());
            let f = Vector3::new(-6.0 * step, 3.0 * wave, 1.0);
            let m = Vector3::new(4.0 * step, 0.5, 2.0 * wave);
            let tau_a = *a.step(&at(wrench_torque(&j, f, m))).expect("passive step");
            let state = a.snapshot().state;
            let (w_t, w_r) = (state.feedback_force.cutoff, state.feedback_torque.cutoff);
            assert!(
                w_t > 1.0,
                "the translational impedances bound the force's cutoff: {w_t} rad/s"
            );
            match k_r {
                None => assert!(w_r > 1.0, "the rotational impedance bounds the cutoff: {w_r} rad/s"),
                Some(_) => assert_eq!(w_r, 0.0, "no rotational stiffness, no lower bound"),
            }
            (f_lag, m_lag) = (lag(f_lag, f, w_t), lag(m_lag, m, w_r));
            let tau_b = *b.step(&at(wrench_torque(&j, f_lag, m_lag))).expect("plain step");
            worst = worst.max((tau_a - tau_b).amax() / tau_b.amax());
        }
        println!("k_r {k_r:?}: largest difference {worst:.1e} of the torque");
        assert!(worst < 1e-13, "k_r {k_r:?}: {worst}");
    }
}
