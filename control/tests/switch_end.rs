//! The end of a Path Switch transition (4.50)-(4.62) in closed loop, feedback on, onto a
//! turning path that is being followed at a set speed: at t1 the trajectory and the TCP move
//! as the target path's point does (position, velocity, centripetal acceleration, orientation,
//! angular velocity), checked against the circle's kinematics by hand. And the end boundary
//! itself on a twisted spline with a set speed and acceleration, against central differences
//! of the moving path point.

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_control::path::{ArcOrientation, OrientationSpec, PathSpec};
use pathsnap_control::*;

/// Set speed along the paths [m/s] (`xi_dot^d`, tangential).
const V: f64 = 0.05;
/// The target arc's radius [m] and half sweep [deg].
const R: f64 = 0.2;
const HALF_SWEEP: f64 = 40.0;

/// TCP position, linear and angular velocity, orientation.
type TcpState = (Vector3<f64>, Vector3<f64>, Vector3<f64>, UnitQuaternion<f64>);

struct Run {
    /// The loop 10 ms after the transition.
    l: Loop,
    traj: pathsnap_control::transition::Transition,
    theta_target: f64,
    /// TCP position, velocity, angular velocity, orientation and acceleration at t1.
    y1: Vector3<f64>,
    v1: Vector3<f64>,
    w1: Vector3<f64>,
    q1: UnitQuaternion<f64>,
    acc1: Vector3<f64>,
    center: Vector3<f64>,
    arc_axis: Vector3<f64>,
}

/// From a drilling line, a 60 N push sideways toward an arc 0.3 m away whose tangent is
/// parallel to the line where it comes closest; the operator holds the drill along the line
/// until the transition starts and lets go over 0.5 s. Orientation turns with the arc's
/// tangent. Feedback on.
fn run() -> Run {
    let q0 = q_before_hole(1);
    let (y, q) = tcp_at(&q0);
    let (x, side, axis) = (q * Vector3::x(), q * Vector3::y(), q * Vector3::z());
    let closest = y + 0.3 * side;
    let center = closest + R * side;
    // Arc axis -x: the tangent at the closest point is +axis (tangent = n x radial).
    let n = -x;
    let start_rot = UnitQuaternion::from_scaled_axis(n * -HALF_SWEEP.to_radians());
    let arc = Path::new(PathSpec::Arc {
        name: "arc".into(),
        center: center.into(),
        axis: n.into(),
        start: (center + start_rot * (-R * side)).into(),
        sweep_deg: 2.0 * HALF_SWEEP,
        orientation: OrientationSpec::from_quat(&(start_rot * q)),
        orientation_mode: ArcOrientation::FollowTangent,
    })
    .expect("arc");
    let mut p = params(Preset::PathSwitch, true);
    p.setpoint.xi_dot[0] = V;
    let paths = vec![line_through("here", y, axis, 0.3, 0.3, q), arc];
    let mut l = Loop::new(q0, p, paths, Mode::PathSwitch);
    let grip = y;
    let mut release: Option<usize> = None;
    let mut t1_step: Option<usize> = None;
    let mut traj = None;
    let mut theta_target = f64::NAN;
    let mut hist: Vec<TcpState> = Vec::new();
    for k in 0..30_000 {
        let t = k as f64 * DT;
        let gain = release.map_or(1.0, |r| 1.0 - ((k - r) as f64 / 500.0).min(1.0));
        let v = l.out().tcp_twist.fixed_rows::<3>(0).into_owned();
        let hold = axis * (2000.0 * axis.dot(&(grip - l.out().tcp_pos)) - 150.0 * axis.dot(&v));
        let push = 60.0 * (t - 1.0).clamp(0.0, 1.0) * side;
        let o = l.step(force(gain * (push + hold)));
        let (yp, qp) = l.tcp();
        hist.push((
            yp,
            o.tcp_twist.fixed_rows::<3>(0).into_owned(),
            o.tcp_twist.fixed_rows::<3>(3).into_owned(),
            qp,
        ));
        if release.is_none() && l.ctrl.signals().in_transition {
            release = Some(k);
            let (tr, target) = l.ctrl.switch_state().transition.expect("transition");
            assert_eq!(target, 1, "the transition goes to the arc");
            traj = Some(tr);
            theta_target = l.ctrl.signals().candidate_theta[1];
        }
        if let Some(tr) = traj {
            if t1_step.is_none() && l.ctrl.signals().t >= tr.t1() - 1e-9 {
                t1_step = Some(k);
            }
        }
        if let Some(k1) = t1_step {
            if k == k1 + 10 {
                let (y1, v1, w1, q1) = hist[k1];
                // A central difference over +-10 ms (the plant's velocity carries a small
                // per-step ripple of the held torque).
                let acc1 = (hist[k1 + 10].1 - hist[k1 - 10].1) / (20.0 * DT);
                return Run {
                    l,
                    traj: traj.expect("transition"),
                    theta_target,
                    y1,
                    v1,
                    w1,
                    q1,
                    acc1,
                    center,
                    arc_axis: n,
                };
            }
        }
    }
    panic!("no completed transition (started: {})", release.is_some());
}

#[test]
fn a_switch_onto_a_turning_path_ends_moving_with_the_path_point() {
    let r = run();
    let target = &r.l.ctrl.paths()[1];
    let s = target.sample(r.theta_target);
    // The circle's kinematics at the target point, moving at V along the tangent: velocity
    // V e_par, centripetal acceleration V^2 / R toward the centre, angular velocity V / R about
    // the arc's axis (the orientation turns with the tangent), no angular acceleration.
    let radial = (s.pos - r.center) / R;
    assert!((radial.norm() - 1.0).abs() < 1e-12, "the target point is on the circle");
    let tangent = r.arc_axis.cross(&radial);
    let want_vel = V * tangent;
    let want_acc = -V * V / R * radial;
    let want_w = V / R * r.arc_axis;
    let k1 = r.traj.eval(r.traj.t1());
    let plan = [
        (k1.pos - s.pos).norm(),
        (k1.vel - want_vel).norm(),
        (k1.acc - want_acc).norm(),
        k1.rot.angle_to(&s.rot),
        (k1.omega - want_w).norm(),
        k1.omega_dot.norm(),
    ];
    println!(
        "trajectory at t1 vs the circle: |dp| {:.1e} m, |dv| {:.1e} m/s, |da| {:.1e} m/s^2 (|a| {:.1e}), \
         angle {:.1e} rad, |dw| {:.1e} rad/s (|w| {:.1e}), |w_dot| {:.1e} rad/s^2",
        plan[0],
        plan[1],
        plan[2],
        want_acc.norm(),
        plan[3],
        plan[4],
        want_w.norm(),
        plan[5]
    );
    // The planner imposes the end conditions exactly (measured: 1e-15); 1e-12 leaves room for
    // the rounding of the polynomial's evaluation at t1.
    assert!(plan.iter().all(|e| *e < 1e-12), "{plan:?}");
    // The TCP in closed loop at t1 (the robot, not the reference).
    let tcp = [
        (r.y1 - k1.pos).norm(),
        (r.v1 - want_vel).norm(),
        (r.acc1 - want_acc).norm(),
        r.q1.angle_to(&s.rot),
        (r.w1 - want_w).norm(),
    ];
    println!(
        "TCP at t1 vs the circle: |dp| {:.1e} m, |dv| {:.1e} m/s, |da| {:.1e} m/s^2, angle {:.1e} rad, |dw| {:.1e} rad/s",
        tcp[0], tcp[1], tcp[2], tcp[3], tcp[4]
    );
    // The TCP follows the trajectory through the impedance (4.44), with what the feedback and
    // the model leave over: measured 2.6e-5 m, 5.3e-6 m/s, 1.4e-3 m/s^2 (11 % of the
    // centripetal 1.25e-2 m/s^2, which the TCP does follow: ending at rest or on a straight
    // motion would miss it whole), 1.2e-4 rad, 1.6e-5 rad/s. The bounds are 2-4x those.
    let bounds = [1e-4, 2e-5, 0.25 * V * V / R, 5e-4, 5e-5];
    for (i, (e, b)) in tcp.iter().zip(bounds).enumerate() {
        assert!(e < &b, "TCP at t1, quantity {i}: {e:e} >= {b:e}");
    }
    // The path controller takes over on the arc and keeps the TCP moving along it at V
    // (measured over the next second: 2.8e-5 m/s, 3.6e-6 m, 1.6e-5; bounds 3x).
    let mut l = r.l;
    assert_eq!(l.ctrl.switch_state().active, 1);
    assert!(!l.ctrl.signals().in_transition);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        l.step(Vector6::zeros());
        let st = l.ctrl.path_state(1).expect("state");
        worst.0 = worst.0.max((st.xi_dot[0] - V).abs());
        worst.1 = worst.1.max(st.xi[1].hypot(st.xi[2]));
        worst.2 = worst.2.max(st.d_r);
    }
    println!(
        "1 s on the arc after t1: |xi_par_dot - V| <= {:.1e} m/s, transversal <= {:.1e} m, rotation <= {:.1e}",
        worst.0, worst.1, worst.2
    );
    assert!(worst.0 < 1e-4 && worst.1 < 1e-5 && worst.2 < 5e-5, "{worst:?}");
}

#[test]
fn the_end_conditions_are_the_motion_of_the_path_point_at_the_set_speed_and_acceleration() {
    // (4.57)-(4.62) on a twisted spline with a changing orientation, set speed 0.2 m/s and
    // tangential acceleration 0.5 m/s^2: the end boundary against central differences of the
    // point that moves along the path with arc length s(t) = v t + a t^2 / 2, its parameter
    // integrated from d theta / dt = s_dot / |sigma'(theta)| (RK4, 1e-5 s steps).
    let path = twisted_spline(false);
    let (v, a) = (0.2, 0.5);
    let mut p = Preset::PathSwitch.params();
    p.setpoint.xi_dot[0] = v;
    p.setpoint.xi_ddot[0] = a;
    let theta_at = |theta0: f64, t: f64| {
        let n = (t.abs() / 1e-5).ceil().max(1.0) as usize;
        let dt = t / n as f64;
        let f = |tt: f64, th: f64| (v + a * tt) / path.sample(th).d1.norm();
        let mut th = theta0;
        for i in 0..n {
            let tt = i as f64 * dt;
            let k1 = f(tt, th);
            let k2 = f(tt + 0.5 * dt, th + 0.5 * dt * k1);
            let k3 = f(tt + 0.5 * dt, th + 0.5 * dt * k2);
            let k4 = f(tt + dt, th + dt * k3);
            th += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        th
    };
    let (lo, hi) = path.domain();
    let h = 1e-3;
    let mut worst = [0.0f64; 5];
    for f in [0.2, 0.45, 0.7] {
        let theta = lo + f * (hi - lo);
        let b = pathsnap_control::boundary::end_boundary(&path, theta, &p);
        let at = |t: f64| path.sample(theta_at(theta, t));
        let (sm, s0, sp) = (at(-h), at(0.0), at(h));
        let vel = (sp.pos - sm.pos) / (2.0 * h);
        let acc = (sp.pos - 2.0 * s0.pos + sm.pos) / (h * h);
        let omega_at = |t: f64| {
            let (ra, rb) = (at(t - 0.1 * h).rot, at(t + 0.1 * h).rot);
            (rb * ra.inverse()).scaled_axis() / (0.2 * h)
        };
        let w0 = omega_at(0.0);
        let w_dot = (omega_at(h) - omega_at(-h)) / (2.0 * h);
        let errs = [
            (b.pos - s0.pos).norm() + b.rot.angle_to(&s0.rot),
            (b.vel - vel).norm(),
            (b.acc - acc).norm(),
            (b.omega - w0).norm(),
            (b.omega_dot - w_dot).norm(),
        ];
        assert!(
            acc.norm() > 0.3 && w0.norm() > 0.1 && w_dot.norm() > 0.1,
            "the case must turn"
        );
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
    }
    println!(
        "end boundary vs the moving path point: pose {:.1e}, velocity {:.1e} m/s, acceleration {:.1e} m/s^2, \
         omega {:.1e} rad/s, omega_dot {:.1e} rad/s^2",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
    // What is left is the differences' truncation error: with h = 2e-3 s the four errors are
    // 4.0x those with 1e-3 s (1.9e-6, 6.4e-6, 5.0e-8, 2.8e-5), i.e. they scale with h^2. The
    // bounds are ~2.5x the h = 1e-3 s values.
    let bounds = [1e-12, 1.2e-6, 4e-6, 3e-8, 2e-5];
    for (i, (e, b)) in worst.iter().zip(bounds).enumerate() {
        assert!(e < &b, "end boundary quantity {i}: {e:e} >= {b:e}");
    }
}
