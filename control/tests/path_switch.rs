//! Path Switch (Section 4.2) in closed loop with the plant at 1 kHz, feedback off (thesis).

mod common;

use common::*;
use nalgebra::{Vector3, Vector6};
use pathsnap_control::belief::Beliefs;
use pathsnap_control::path_switch::SwitchEvent;
use pathsnap_control::*;
use proptest::prelude::*;

fn switch_loop(start_hole: usize, feedback: bool) -> Loop {
    let mut l = Loop::new(
        q_before_hole(start_hole),
        params(Preset::PathSwitch, feedback),
        drilling_paths(),
        Mode::PathSwitch,
    );
    // Settle on the path (the table's joint angles are rounded to 0.1 deg).
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    assert_eq!(l.ctrl.switch_state().active, start_hole);
    l
}

/// The unit direction from the TCP to the closest point of path `to`, and the operator's push
/// direction toward it: the same with the active path's tangent removed (the TCP is free along
/// its drilling path, k_par = 0, so an operator pushes transversally to move it sideways).
fn direction_to(l: &Loop, to: usize) -> (Vector3<f64>, Vector3<f64>) {
    let y = l.out().tcp_pos;
    let p = l.ctrl.paths()[to]
        .sample(l.ctrl.paths()[to].project(&y, None).theta)
        .pos;
    let u = (p - y).normalize();
    let active = l.ctrl.switch_state().active;
    let t = l.ctrl.path_state(active).expect("state").sample.e_par;
    (u, (u - t * t.dot(&u)).normalize())
}

/// Pushes with `force(t)` (t from the push start) for `secs` while the operator's hand holds
/// the drill where it is along the active path (a firm 2000 N/m, 150 Ns/m grip along the path
/// tangent: the TCP is free along a drilling path, k_par = 0, and without feedback a sideways
/// push would also slide it along).
/// Returns the time of the first switch start after the push began, if any.
fn push(l: &mut Loop, secs: f64, f: impl Fn(f64) -> Vector3<f64>) -> Option<(f64, SwitchEvent)> {
    let t0 = l.ctrl.signals().t;
    let count = l.ctrl.signals().event_count;
    let grip = l.out().tcp_pos;
    for _ in 0..(secs / DT).round() as usize {
        let t = l.ctrl.signals().t - t0;
        let hold = match l.ctrl.signals().switch_active.and_then(|a| l.ctrl.path_state(a)) {
            Some(st) => {
                let e = st.sample.e_par;
                let v = l.out().tcp_twist.fixed_rows::<3>(0).into_owned();
                e * (2000.0 * e.dot(&(grip - l.out().tcp_pos)) - 150.0 * e.dot(&v))
            }
            None => Vector3::zeros(),
        };
        l.step(force(f(t) + hold));
        let s = l.ctrl.signals();
        if s.event_count > count {
            if let Some(e @ SwitchEvent::Started { t0: ts, .. }) = s.last_event {
                return Some((ts - t0, e));
            }
        }
    }
    None
}

#[test]
fn the_observer_estimates_a_tcp_wrench_with_a_first_order_lag_at_rest_and_moving() {
    for moving in [false, true] {
        let (y, q) = tcp_at(&q_before_hole(1));
        let path = line_through("long", y, q * Vector3::z(), 0.05, 0.5, q);
        let mut p = params(Preset::PathSwitch, false);
        if moving {
            p.setpoint.xi_dot[0] = 0.1; // slide along the path at 0.1 m/s
        }
        let mut l = Loop::new(q_before_hole(1), p, vec![path], Mode::PathFollowing { path: 0 });
        // Start 1 s before the push so the motion is steady.
        for _ in 0..1000 {
            l.step(Vector6::zeros());
        }
        let speed = l.out().tcp_twist.fixed_rows::<3>(0).norm();
        let w = Vector6::new(12.0, -8.0, 15.0, 0.6, -0.4, 0.3);
        let k_o = l.ctrl.params().observer.gain;
        let mut trace = Vec::new();
        for _ in 0..400 {
            l.step(w);
            trace.push(Vector6::from(l.ctrl.signals().f_est));
        }
        // After 5/K_O (and allowing for the one-period sampling delay): within 2 % of W.
        let k5 = (5.0 / k_o / DT).ceil() as usize + 1;
        let err = (trace[k5] - w).norm() / w.norm();
        // Time constant: the sample where the projection on W crosses 1 - 1/e.
        let frac = |f: &Vector6<f64>| f.dot(&w) / w.norm_squared();
        let k63 = trace
            .iter()
            .position(|f| frac(f) >= 1.0 - (-1.0f64).exp())
            .expect("rise");
        // Interpolate the crossing between samples; the first estimate that sees the push is
        // one period after it started.
        let (a, b) = (frac(&trace[k63 - 1]), frac(&trace[k63]));
        let crossing = (k63 as f64 - 1.0 + ((1.0 - (-1.0f64).exp()) - a) / (b - a)) * DT;
        let tau = crossing;
        println!("moving {moving} (TCP at {speed:.3} m/s): error after 5/K_O {:.3} %, time constant {:.2} ms vs 1/K_O = {:.2} ms", 100.0 * err, 1e3 * tau, 1e3 / k_o);
        if moving {
            assert!(
                (speed - 0.1).abs() < 0.01,
                "the TCP should move at 0.1 m/s, not {speed}"
            );
        } else {
            assert!(speed < 1e-3, "the TCP should be at rest, not at {speed}");
        }
        assert!(err < 0.02, "error {err}");
        assert!((tau - 1.0 / k_o).abs() < 0.05 / k_o, "time constant {tau}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn beliefs_stay_in_the_simplex_and_at_most_one_grows(
        raw in proptest::collection::vec(0.0f64..1.0, 2..7),
        bhat_seed in proptest::collection::vec(-100.0f64..10.0, 7),
        one_hot in proptest::bool::ANY,
        steps in 1usize..50,
    ) {
        let n = raw.len();
        let mut b = Beliefs::one_hot(n, 0);
        if !one_hot {
            let s: f64 = raw.iter().sum::<f64>().max(1e-9);
            b.b = raw.iter().map(|x| x / s).collect();
        }
        let bhat: Vec<f64> = bhat_seed[..n].to_vec();
        for _ in 0..steps {
            let before = b.b.clone();
            b.update(0.01, &bhat);
            let sum: f64 = b.b.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-12, "sum {}", sum);
            prop_assert!(b.b.iter().all(|x| (0.0..=1.0).contains(x)));
            let grew = b.b.iter().zip(&before).filter(|(a, o)| **a > **o + 1e-12).count();
            prop_assert!(grew <= 1, "{} beliefs grew", grew);
            prop_assert!(b.rates.iter().filter(|r| **r > 0.0).count() <= 1);
        }
    }
}

/// Three parallel drilling lines: the start TCP's (path 0), one 0.3 m to its side (path 1)
/// and one 0.35 m to the other side (path 2), so a sideways push at path 1 points straight at
/// it and stays aligned while the TCP deflects. (The TCP's y axis at hole 2 is sideways; along
/// its x axis the targets are out of reach within the joint limits.)
fn parallel_paths() -> (Vec<Path>, Vector3<f64>, V7) {
    let q0 = q_before_hole(1);
    let (y, q) = tcp_at(&q0);
    let axis = q * Vector3::z();
    let side = q * Vector3::y();
    let line = |name: &str, off: Vector3<f64>| line_through(name, y + off, axis, 0.05, 0.1, q);
    (
        vec![
            line("here", Vector3::zeros()),
            line("side", 0.3 * side),
            line("other", -0.35 * side),
        ],
        side,
        q0,
    )
}

/// The delay from the start of a constant push of `f` newtons at a candidate to the switch
/// (docs/thesis.md): the winner's belief grows at `eps_f (2 F(t) - S) / 2` while positive, with
/// the observer's estimate `F_est(t) = f (1 - exp(-K_O (t - dt)))` (one period of sampling
/// delay) less the deadband, `F(t) = max(F_est(t) - deadband, 0)`, and `S = f_h,t`; integrated
/// in 1 us steps until it passes `b_th`.
fn predicted_delay(p: &ControllerParams, f: f64) -> f64 {
    let (sw, o) = (&p.switch, &p.observer);
    let (mut b, mut t) = (0.0, 0.0);
    while b <= sw.b_th {
        t += 1e-6;
        let fe = if t > DT {
            f * (1.0 - (-o.gain * (t - DT)).exp())
        } else {
            0.0
        };
        let counted = (fe - o.deadband).max(0.0);
        b += 1e-6 * (sw.eps_f * (2.0 * counted - sw.f_h_t) / 2.0).max(0.0);
    }
    t
}

#[test]
fn a_35_n_push_does_not_switch_and_60_n_switches_after_the_predicted_delay() {
    // With external-torque feedback the path impedance decouples the directions, so a sideways
    // push neither slides the TCP along its path nor needs a grip: the net force on the TCP is
    // the push, as the prediction of docs/thesis.md assumes. (Without feedback the apparent inertia
    // couples a sideways push into sliding along the path, and the operator's grip adds to the
    // force the observer sees; the scenarios model that with the operator's hand.)
    let (paths, side, q0) = parallel_paths();
    let mut l = Loop::new(q0, params(Preset::PathSwitch, true), paths, Mode::PathSwitch);
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    assert!(push(&mut l, 10.0, |_| 35.0 * side).is_none(), "35 N switched");
    println!("35 N for 10 s: no switch; beliefs {:?}", l.ctrl.signals().beliefs);
    // Release, let the distance-based update restore the beliefs, then push with 60 N.
    assert!(push(&mut l, 3.0, |_| Vector3::zeros()).is_none());
    let (delay, event) = push(&mut l, 3.0, |_| 60.0 * side).expect("60 N must switch");
    let t = predicted_delay(l.ctrl.params(), 60.0);
    println!(
        "60 N: switched after {:.1} ms, predicted {:.1} ms ({event:?})",
        1e3 * delay,
        1e3 * t
    );
    // Tolerance 3 ms: the belief integrates in 1 ms steps (up to 1 ms late) and the TCP deflects
    // towards the candidate (distance 0.30 -> 0.29 m) while the push builds up.
    assert!((delay - t).abs() < 3e-3, "delay {delay} vs {t}");
    assert!(matches!(event, SwitchEvent::Started { from: 0, to: 1, .. }));
}

#[test]
fn a_deadband_delays_the_switch_by_the_force_it_does_not_count() {
    // With a 20 N deadband an 80 N push counts as 60 N once the estimate has settled: it
    // switches, later than 60 N without one by the time the estimate needs for the extra
    // 20 N, as predicted; 55 N (35 N counted) does not switch within 10 s.
    let (paths, side, q0) = parallel_paths();
    let mut p = params(Preset::PathSwitch, true);
    p.observer.deadband = 20.0;
    let mut l = Loop::new(q0, p, paths.clone(), Mode::PathSwitch);
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    assert!(
        push(&mut l, 10.0, |_| 55.0 * side).is_none(),
        "55 N less a 20 N deadband switched"
    );
    let mut l = Loop::new(q0, p, paths, Mode::PathSwitch);
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    let (delay, event) = push(&mut l, 3.0, |_| 80.0 * side).expect("80 N less 20 N must switch");
    let t = predicted_delay(l.ctrl.params(), 80.0);
    let without = predicted_delay(&params(Preset::PathSwitch, true), 60.0);
    println!(
        "80 N, 20 N deadband: switched after {:.1} ms, predicted {:.1} ms (60 N without one: {:.1} ms)",
        1e3 * delay,
        1e3 * t,
        1e3 * without
    );
    assert!((delay - t).abs() < 3e-3, "delay {delay} vs {t}");
    assert!(
        t > without + 0.01,
        "the deadband should delay the switch: {t} vs {without}"
    );
    assert!(matches!(event, SwitchEvent::Started { from: 0, to: 1, .. }));
}

#[test]
fn pushes_toward_nothing_below_5_n_or_drill_vibration_never_switch() {
    let mut l = switch_loop(0, false);
    // Sideways away from the other holes (-y, transversal to the vertical path): no path lies in
    // the cone.
    assert!(push(&mut l, 5.0, |_| Vector3::new(0.0, -50.0, 0.0)).is_none());
    assert!(push(&mut l, 2.0, |_| Vector3::zeros()).is_none());
    let (_, dir) = direction_to(&l, 2);
    assert!(push(&mut l, 5.0, |_| 4.5 * dir).is_none());
    assert!(!l.ctrl.signals().f_est_valid);
    // A 10 Hz, 30 N drill-like force along the drill axis, and the same sideways.
    let axis = l.ctrl.paths()[0].sample(0.0).e_par;
    assert!(push(&mut l, 5.0, |t| 30.0 * (std::f64::consts::TAU * 10.0 * t).sin() * axis).is_none());
    assert!(push(&mut l, 5.0, |t| 30.0 * (std::f64::consts::TAU * 10.0 * t).sin() * dir).is_none());
    assert_eq!(l.ctrl.switch_state().active, 0);
    assert!(l.ctrl.switch_state().beliefs.b[0] > 0.99);
}

/// Runs the Path Switch on the parallel paths without feedback: after 1 s of following, a
/// human-like push (ramp at 60 N/s up to 60 N; from the switch on held at the value it had,
/// for 1.5 s, then ramped down over 0.5 s) at path 1,
/// recording the torque every step. Returns the loop (after the transition and 2 s more), the
/// torques, the transition and the step index at which it started.
fn switch_run() -> (
    Loop,
    Vec<V7>,
    pathsnap_control::transition::Transition,
    usize,
    Option<TransitionStart>,
) {
    switch_run_with(pathsnap_control::transition::Shape::JerkMatched)
}

fn switch_run_with(
    shape: pathsnap_control::transition::Shape,
) -> (
    Loop,
    Vec<V7>,
    pathsnap_control::transition::Transition,
    usize,
    Option<TransitionStart>,
) {
    let (paths, side, q0) = parallel_paths();
    let mut p = params(Preset::PathSwitch, false);
    p.switch.shape = shape;
    let mut l = Loop::new(q0, p, paths, Mode::PathSwitch);
    for _ in 0..1000 {
        l.step(Vector6::zeros());
    }
    let mut taus = Vec::new();
    let grip = l.out().tcp_pos;
    let mut started: Option<(usize, f64)> = None;
    let mut capture = None;
    let ramp = |t: f64| 60.0 * (t - 1.0).clamp(0.0, 1.0);
    for k in 0..40_000 {
        let t = k as f64 * DT;
        let f = match started {
            None => ramp(t),
            Some((_, ts)) => ramp(ts) * (1.0 - ((t - ts - 1.5) / 0.5).clamp(0.0, 1.0)),
        };
        // The operator holds the drill along the start path while pushing (the paths are
        // parallel, so the grip does not resist the transition), and lets go with the push.
        let hold = match l.ctrl.path_state(0) {
            Some(st) if f > 0.0 => {
                let e = st.sample.e_par;
                let v = l.out().tcp_twist.fixed_rows::<3>(0).into_owned();
                e * (2000.0 * e.dot(&(grip - l.out().tcp_pos)) - 150.0 * e.dot(&v))
            }
            _ => Vector3::zeros(),
        };
        let twist_before = l.ctrl.data().tcp_twist;
        l.step(force(f * side + hold));
        taus.push(*l.ctrl.tau());

        if started.is_none() && l.ctrl.signals().in_transition {
            started = Some((k, t));
            let (traj, _) = l.ctrl.switch_state().transition.expect("transition");
            // The first transition step already reports the trajectory point it tracks: the
            // matched start pose (4.47), millimetres from the TCP, not the origin.
            let k0 = traj.eval(t);
            let sig = l.ctrl.signals();
            assert_eq!(sig.kappa_pos, <[f64; 3]>::from(k0.pos), "kappa_pos at t0");
            let tcp = Vector3::from(sig.tcp_pos);
            assert!((k0.pos - tcp).norm() < 0.05, "kappa(t0) {:?} vs TCP {tcp:?}", k0.pos);
            capture = Some(TransitionStart::capture(&l, traj, &twist_before));
        }
        if let Some((k0, _)) = started {
            let (traj, _) = l
                .ctrl
                .switch_state()
                .transition
                .unwrap_or((capture.as_ref().expect("capture").traj, 1));
            if !l.ctrl.signals().in_transition && k > k0 + ((traj.duration + 2.0) / DT) as usize {
                return (l, taus, traj, k0, capture);
            }
        }
    }
    panic!("no completed transition");
}

/// What the controller saw at the step the transition was planned.
struct TransitionStart {
    traj: pathsnap_control::transition::Transition,
    state: pathsnap_control::path_coordinates::PathState,
    y: Vector3<f64>,
    y_dot: Vector3<f64>,
    omega: Vector3<f64>,
    q_t: nalgebra::UnitQuaternion<f64>,
    params: ControllerParams,
    mass: nalgebra::SMatrix<f64, 7, 7>,
    pinv: nalgebra::SMatrix<f64, 7, 6>,
    v_pfc: Vector6<f64>,
    /// theta-bar* of the target path's candidate at planning (4.30).
    theta_target: f64,
    /// The TCP's acceleration at planning: the measured twist of this and the last period
    /// differenced (the controller's TCP data of the two steps).
    xdd: Vector6<f64>,
    /// The event that announced the transition.
    event: Option<SwitchEvent>,
}

impl TransitionStart {
    fn capture(l: &Loop, traj: pathsnap_control::transition::Transition, prev_twist: &Vector6<f64>) -> Self {
        let d = l.ctrl.data();
        let state = *l.ctrl.path_state(0).expect("state");
        let params = *l.ctrl.params();
        let pinv = pathsnap_control::pseudoinverse::pseudoinverse(&d.jacobian, &params.pseudoinverse)
            .expect("pinv")
            .pinv;
        let omega = d.tcp_twist.fixed_rows::<3>(3).into_owned();
        let (vt, vw) = pathsnap_control::controller::virtual_input(
            &state,
            &params,
            &omega,
            &Vector3::zeros(),
            &Vector3::zeros(),
            false,
            0.15,
            None,
        );
        Self {
            traj,
            state,
            y: d.tcp_pos,
            y_dot: d.tcp_twist.fixed_rows::<3>(0).into_owned(),
            omega,
            q_t: pathsnap_control::rotation::quat_from_matrix(&d.tcp_rot),
            params,
            mass: d.mass_matrix,
            pinv,
            v_pfc: Vector6::new(vt.x, vt.y, vt.z, vw.x, vw.y, vw.z),
            theta_target: l.ctrl.signals().candidate_theta[1],
            xdd: (d.tcp_twist - prev_twist) / DT,
            event: l.ctrl.signals().last_event,
        }
    }
}

#[test]
fn the_transition_meets_its_boundary_conditions_and_stays_in_so3() {
    let (l, _, traj, _, cap) = switch_run();
    let c = cap.expect("captured");
    let (p, st) = (&c.params, &c.state);
    let (m, d, k) = (&p.impedance.mass, &p.impedance.damping, &p.impedance.stiffness);
    let tr = &p.switch.trajectory;
    let k0 = traj.eval(traj.t0);
    // (4.47): K_k (y - kappa) = M_k B^-1 (M^-1 K e_xi), per axis; eps_K = M_k K / (K_k M) eps_D.
    let e = st.xi - Vector3::from(p.setpoint.xi);
    let rhs = st.b_inv(&Vector3::from_fn(|i, _| k[i] / m[i] * e[i]));
    let lhs = Vector3::from_fn(|i, _| tr.stiffness[i] / tr.mass[i] * (c.y[i] - k0.pos[i]));
    let e47 = (lhs - rhs).norm();
    let eps_k = pathsnap_control::rotation::quat_error(&c.q_t, &k0.rot);
    let e47r = (eps_k
        - Vector3::from_fn(|i, _| tr.mass[3 + i] / tr.stiffness[3 + i] * k[3 + i] / m[3 + i] * st.eps[i]))
    .norm();
    // (4.48): D_k (y_dot - kappa_dot) = M_k B^-1 (M^-1 D e_xi_dot); same for omega.
    let ed = st.xi_dot - Vector3::from(p.setpoint.xi_dot);
    let rhs = st.b_inv(&Vector3::from_fn(|i, _| d[i] / m[i] * ed[i]));
    let lhs = Vector3::from_fn(|i, _| tr.damping[i] / tr.mass[i] * (c.y_dot[i] - k0.vel[i]));
    let e48 = (lhs - rhs).norm();
    let dw = c.omega - st.omega_d;
    let e48r = (k0.omega
        - (c.omega - Vector3::from_fn(|i, _| tr.mass[3 + i] / tr.damping[3 + i] * d[3 + i] / m[3 + i] * dw[i])))
    .norm();
    // (4.49) without feedback: kappa_ddot = B^-1 (xi_ddot^d - B_dot y_dot), omega_dot = omega_D_dot.
    let e49 = (k0.acc - st.b_inv(&(Vector3::from(p.setpoint.xi_ddot) - st.bdot_ydot))).norm();
    let e49r = (k0.omega_dot - st.omega_d_dot).norm();
    println!("t0: (4.47) {e47:.1e} {e47r:.1e}  (4.48) {e48:.1e} {e48r:.1e}  (4.49) {e49:.1e} {e49r:.1e}");
    for err in [e47, e47r, e48, e48r, e49, e49r] {
        assert!(err < 1e-9, "{err:e}");
    }
    // Torque matching: the trajectory controller's virtual input equals the path controller's.
    let zero = Vector3::zeros();
    let (v_ttc, _) =
        pathsnap_control::boundary::tracking_input(&traj, traj.t0, p, &c.y, &c.y_dot, &c.q_t, &c.omega, &zero, &zero);
    let dv = (v_ttc - c.v_pfc).norm();
    println!("t0: |v_ttc - v_pfc| = {dv:.1e}");
    assert!(dv < 1e-9);
    // Jerk matching: along the TCP's motion with its measured acceleration (the twists of this
    // and the last period differenced), the two virtual inputs also change alike at t0: the
    // path controller's input (3.38) and the trajectory controller's (4.44), each evaluated on
    // the TCP state moved on by 1e-5 s and 2e-5 s.
    let shifted = |h: f64| {
        let (ydd, wd) = (
            c.xdd.fixed_rows::<3>(0).into_owned(),
            c.xdd.fixed_rows::<3>(3).into_owned(),
        );
        let y = c.y + h * c.y_dot + 0.5 * h * h * ydd;
        let y_dot = c.y_dot + h * ydd;
        let omega = c.omega + h * wd;
        let q_t = nalgebra::UnitQuaternion::from_scaled_axis(h * c.omega + 0.5 * h * h * wd) * c.q_t;
        let path = &l.ctrl.paths()[0];
        let st = pathsnap_control::path_coordinates::path_state(path, &y, &y_dot, &q_t, Some(c.state.projection.theta));
        let (vt, vw) = pathsnap_control::controller::virtual_input(
            &st,
            p,
            &omega,
            &zero,
            &zero,
            path.is_closed(),
            path.length(),
            None,
        );
        let (v_ttc, _) =
            pathsnap_control::boundary::tracking_input(&traj, traj.t0 + h, p, &y, &y_dot, &q_t, &omega, &zero, &zero);
        (Vector6::new(vt.x, vt.y, vt.z, vw.x, vw.y, vw.z), v_ttc)
    };
    // Forward differences (second order): the trajectory is not defined before t0.
    let h = 1e-5;
    let ((pfc0, ttc0), (pfc1, ttc1), (pfc2, ttc2)) = (shifted(0.0), shifted(h), shifted(2.0 * h));
    let forward = |v0: Vector6<f64>, v1: Vector6<f64>, v2: Vector6<f64>| (4.0 * v1 - 3.0 * v0 - v2) / (2.0 * h);
    let (dv_pfc, dv_ttc) = (forward(pfc0, pfc1, pfc2), forward(ttc0, ttc1, ttc2));
    let rate_err = (dv_ttc - dv_pfc).norm();
    println!(
        "t0: measured acceleration {:.3} m/s^2; d/dt v_pfc {:.3e}, |d/dt v_ttc - d/dt v_pfc| = {rate_err:.1e}",
        c.xdd.fixed_rows::<3>(0).norm(),
        dv_pfc.norm()
    );
    assert!(rate_err < 2e-7 * dv_pfc.norm(), "{rate_err:e}");
    // The event announced the transition's span.
    match c.event {
        Some(SwitchEvent::Started { t0, t1, from: 0, to: 1 }) => {
            assert_eq!(t0, traj.t0);
            assert!(
                (t1 - traj.t1()).abs() < 1e-12,
                "announced t1 {t1} s, the transition ends at {} s",
                traj.t1()
            );
        }
        e => panic!("the transition's event: {e:?}"),
    }
    // (4.57)-(4.62) at t1: at the planned point theta-bar* of the new path, at rest, with its
    // orientation.
    let target = &l.ctrl.paths()[1];
    let k1 = traj.eval(traj.t1());
    assert!(c.theta_target.is_finite(), "the candidate's theta was not recorded");
    let s = target.sample(c.theta_target);
    let errs = [
        (k1.pos - s.pos).norm(),
        k1.vel.norm(),
        k1.acc.norm(),
        k1.rot.angle_to(&s.rot),
        k1.omega.norm(),
        k1.omega_dot.norm(),
    ];
    println!("t1: {errs:?}");
    assert!(errs.iter().all(|e| *e < 1e-9), "{errs:?}");
    // R_k(t) is a rotation at every instant; omega matches finite differences of R_k(t).
    let mut worst = 0.0f64;
    let mut worst_w = 0.0f64;
    for i in 0..=200 {
        let t = traj.t0 + traj.duration * i as f64 / 200.0;
        worst = worst.max(pathsnap_control::transition::orthonormality_error(
            &traj.rotation_matrix(t),
        ));
        if i > 0 && i < 200 {
            let h = 1e-6;
            let rdot = (traj.rotation_matrix(t + h) - traj.rotation_matrix(t - h)) / (2.0 * h);
            let w = rdot * traj.rotation_matrix(t).transpose();
            let w = Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) / 2.0;
            worst_w = worst_w.max((w - traj.eval(t).omega).norm());
        }
    }
    println!("R_k orthonormal to {worst:.1e}; omega vs finite differences {worst_w:.1e}");
    assert!(worst < 1e-12 && worst_w < 1e-7);
}

#[test]
fn torques_stay_smooth_at_t0_and_t1_and_the_boundary_conditions_are_why() {
    // The thesis's quintic for comparison: continuous torque, but its slope changes at t0.
    let (_, taus_q, traj_q, k0_q, _) = switch_run_with(pathsnap_control::transition::Shape::Quintic);
    let step_q = |k: usize| (taus_q[k] - taus_q[k - 1]).abs().max();
    let k1_q = k0_q + (traj_q.duration / DT).round() as usize;
    println!(
        "quintic (thesis): largest per-step torque change 1 s before {:.3} Nm, at t0 {:.3} Nm, at t1 {:.3} Nm",
        (k0_q - 1000..k0_q).map(step_q).fold(0.0, f64::max),
        (k0_q..k0_q + 3).map(step_q).fold(0.0, f64::max),
        (k1_q - 2..k1_q + 3).map(step_q).fold(0.0, f64::max)
    );
    let quintic_t0 = (k0_q..k0_q + 3).map(step_q).fold(0.0, f64::max);
    let (l, taus, traj, k0, cap) = switch_run();
    let step = |k: usize| (taus[k] - taus[k - 1]).abs().max();
    let before = (k0 - 1000..k0).map(step).fold(0.0, f64::max);
    let at_t0 = (k0..k0 + 3).map(step).fold(0.0, f64::max);
    let k1 = k0 + (traj.duration / DT).round() as usize;
    let at_t1 = (k1 - 2..k1 + 3).map(step).fold(0.0, f64::max);
    println!("largest per-step torque change: 1 s before {before:.3} Nm, at t0 {at_t0:.3} Nm, at t1 {at_t1:.3} Nm");
    assert!(at_t0 <= 2.0 * before, "t0 jump {at_t0} vs {before}");
    assert!(at_t1 <= 2.0 * before, "t1 jump {at_t1} vs {before}");
    // Matching the torque's rate at t0 makes the start smoother than the thesis's quintic.
    assert!(at_t0 < quintic_t0, "jerk-matched {at_t0} vs quintic {quintic_t0}");
    // Ablation: a trajectory that starts at the path point at rest (no matching conditions).
    let c = cap.expect("captured");
    let st = &c.state;
    let naive_start = pathsnap_control::transition::Boundary {
        pos: st.sample.pos,
        vel: Vector3::zeros(),
        acc: Vector3::zeros(),
        rot: st.rot_d,
        omega: Vector3::zeros(),
        omega_dot: Vector3::zeros(),
        jerk: Vector3::zeros(),
        omega_ddot: Vector3::zeros(),
    };
    let end = traj.eval(traj.t1());
    let end = pathsnap_control::transition::Boundary {
        pos: end.pos,
        vel: end.vel,
        acc: end.acc,
        rot: end.rot,
        omega: end.omega,
        omega_dot: end.omega_dot,
        jerk: Vector3::zeros(),
        omega_ddot: Vector3::zeros(),
    };
    let naive = pathsnap_control::transition::Transition::plan(
        traj.t0,
        traj.duration,
        &naive_start,
        &end,
        c.params.switch.shape,
    );
    let zero = Vector3::zeros();
    let (v_naive, _) = pathsnap_control::boundary::tracking_input(
        &naive, naive.t0, &c.params, &c.y, &c.y_dot, &c.q_t, &c.omega, &zero, &zero,
    );
    let jump = (c.mass * (c.pinv * (v_naive - c.v_pfc))).abs().max();
    println!("ablation (start at the path point at rest): torque jump {jump:.3} Nm at t0");
    assert!(
        jump > 2.0 * before,
        "the ablation should jump more than {:.3} Nm, got {jump:.3}",
        2.0 * before
    );
    // On the new path within 1 s of t1.
    let _ = l;
}

#[test]
fn after_the_transition_the_tcp_is_on_the_new_path() {
    let (mut l, _, traj, _, _) = switch_run();
    assert_eq!(l.ctrl.switch_state().active, 1);
    let _ = traj;
    for _ in 0..10 {
        l.step(Vector6::zeros());
    }
    let st = l.ctrl.path_state(1).expect("state");
    let (e_t, e_r) = (st.xi[1].hypot(st.xi[2]), st.d_r);
    println!("on the new path: transversal error {e_t:.2e} m, rotation error {e_r:.2e}");
    assert!(e_t < 1e-3 && e_r < 5e-3);
}

#[test]
fn an_unreachable_target_is_not_started_and_the_tcp_stays() {
    let q0 = q_before_hole(1);
    let (y, q) = tcp_at(&q0);
    let axis = q * Vector3::z();
    let far = q * Vector3::x();
    // 1.2 m along the TCP's x axis (up and away): outside the workspace.
    let paths = vec![
        line_through("here", y, axis, 0.05, 0.1, q),
        line_through("far", y - 1.2 * far, axis, 0.05, 0.1, q),
        line_through("side", y + 0.3 * (q * Vector3::y()), axis, 0.05, 0.1, q),
    ];
    let mut l = Loop::new(q0, params(Preset::PathSwitch, true), paths, Mode::PathSwitch);
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    let r = push(&mut l, 2.0, |_| -60.0 * far);
    assert!(r.is_none(), "started {r:?}");
    assert!(
        matches!(l.ctrl.signals().last_event, Some(SwitchEvent::Refused { to: 1, .. })),
        "{:?}",
        l.ctrl.signals().last_event
    );
    assert_eq!(l.ctrl.signals().event_count, 1, "refused once, not every step");
    assert!(push(&mut l, 2.0, |_| Vector3::zeros()).is_none());
    let st = l.ctrl.path_state(0).expect("state");
    println!(
        "refused; back on path 0 with transversal error {:.2e} m",
        st.xi[1].hypot(st.xi[2])
    );
    assert!(st.xi[1].hypot(st.xi[2]) < 1e-3 && l.ctrl.switch_state().active == 0);
}

#[test]
fn bad_path_switch_parameters_are_rejected() {
    let model = pathsnap_models::iiwa14(
        pathsnap_models::InertiaSet::LbrstackCad,
        pathsnap_models::ToolKind::Drill,
    )
    .expect("model");
    let paths = drilling_paths();
    let check = |f: &dyn Fn(&mut ControllerParams), needle: &str| {
        let mut p = Preset::PathSwitch.params();
        f(&mut p);
        let e = Controller::new(model.clone(), p, paths.clone(), Mode::PathSwitch)
            .expect_err(needle)
            .to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    };
    check(&|p| p.switch.b_th = 1.0, "switch.b_th");
    check(&|p| p.switch.b_th = 0.0, "switch.b_th");
    check(&|p| p.switch.phi_deg = 95.0, "switch.phi_deg");
    check(&|p| p.switch.phi_deg = 0.0, "switch.phi_deg");
    check(&|p| p.switch.duration_floor = 0.0, "switch.duration_floor");
    check(&|p| p.switch.eps_f = -1.0, "switch.eps_f");
    check(
        &|p| p.switch.trajectory.stiffness[2] = 0.0,
        "switch.trajectory.stiffness[2]",
    );
    check(&|p| p.observer.gain = 0.0, "observer.gain");
    let e = Controller::new(
        model,
        Preset::PathSwitch.params(),
        paths[..1].to_vec(),
        Mode::PathSwitch,
    )
    .expect_err("one path")
    .to_string();
    assert!(e.contains("at least two paths"), "{e}");
}

/// From hole 2 a 60 N sideways push toward hole 3 without a grip: the TCP also slides along its
/// path (feedback off), so the transition starts with the TCP moving at ~0.3 m/s. Returns the
/// largest joint torque, the largest distance of the TCP from the straight line between the
/// start and the target, and whether the transition ended on hole 3's path.
fn ungripped_switch(shape: pathsnap_control::transition::Shape) -> (f64, f64, bool) {
    let mut p = params(Preset::PathSwitch, false);
    p.switch.shape = shape;
    let mut l = Loop::new(q_before_hole(1), p, drilling_paths(), Mode::PathSwitch);
    for _ in 0..500 {
        l.step(Vector6::zeros());
    }
    let y0 = l.out().tcp_pos;
    let target = l.ctrl.paths()[2].sample(l.ctrl.paths()[2].project(&y0, None).theta).pos;
    let u = (target - y0).normalize();
    let t = l.ctrl.path_state(1).expect("state").sample.e_par;
    let dir = (u - t * t.dot(&u)).normalize();
    let (mut started, mut max_tau, mut max_off) = (None, 0.0f64, 0.0f64);
    for k in 0..20_000 {
        let f = if started.is_none_or(|s: usize| k < s + 300) {
            60.0
        } else {
            0.0
        };
        let o = l.step(force(f * dir));
        max_tau = max_tau.max(l.ctrl.tau().abs().max());
        let r = o.tcp_pos - y0;
        max_off = max_off.max((r - u * u.dot(&r)).norm());
        if started.is_none() && l.ctrl.signals().in_transition {
            started = Some(k);
        }
        if started.is_some() && !l.ctrl.signals().in_transition {
            break;
        }
    }
    (
        max_tau,
        max_off,
        l.ctrl.switch_state().active == 2 && !l.ctrl.signals().in_transition,
    )
}

#[test]
fn a_transition_that_starts_moving_stays_close_and_ends_on_the_target() {
    let (tau, off, done) = ungripped_switch(pathsnap_control::transition::Shape::JerkMatched);
    println!("start moving, jerk-matched: largest |tau| {tau:.1} Nm, largest excursion {off:.3} m, done {done}");
    assert!(done, "the transition did not end on hole 3's path");
    assert!(tau < 150.0 && off < 0.1, "tau {tau}, excursion {off}");
    // The thesis's quintic over the same 15 s carries the start velocity through the whole
    // transition, swings out and saturates the joints.
    let (tau_q, off_q, _) = ungripped_switch(pathsnap_control::transition::Shape::Quintic);
    println!("start moving, thesis quintic: largest |tau| {tau_q:.1} Nm, largest excursion {off_q:.3} m");
    assert!(off_q > 3.0 * off, "the quintic should swing out further");
}
