//! Gravity compensation, the torque-rate limit and the damped pseudoinverse near a singularity.

mod common;

use common::*;
use nalgebra::{Vector3, Vector6};
use pathsnap_control::*;

#[test]
fn gravity_compensation_holds_the_arm_and_a_push_moves_it_damped() {
    let mut l = Loop::new(
        q_start(),
        params(Preset::SnapIn, false),
        vec![],
        Mode::GravityCompensation,
    );
    for _ in 0..2000 {
        l.step(Vector6::zeros());
    }
    let drift = (l.out().q - q_start()).abs().max();
    println!("gravity compensation: joint drift after 2 s {drift:.2e} rad");
    assert!(drift < 1e-6, "drift {drift}");
    // A 20 N push moves the TCP; once released the damping brings it to rest.
    let start = l.out().tcp_pos;
    for _ in 0..500 {
        l.step(force(Vector3::new(0.0, 20.0, 0.0)));
    }
    let moved = (l.out().tcp_pos - start).norm();
    for _ in 0..3000 {
        l.step(Vector6::zeros());
    }
    let speed = l.out().tcp_twist.fixed_rows::<3>(0).norm();
    println!("a 20 N push for 0.5 s moved the TCP {moved:.3} m; 3 s after release it moves at {speed:.2e} m/s");
    assert!(moved > 0.02 && speed < 1e-3);
}

#[test]
fn the_torque_rate_limit_bounds_every_per_step_change() {
    let (p, q) = tcp_at(&q_start());
    let path = line_through("l", p + Vector3::new(0.0, 0.005, 0.0), q * Vector3::z(), 0.1, 0.1, q);
    let mut params = params(Preset::PathSwitch, false);
    params.torque_rate_limit = Some(0.5);
    let unlimited = {
        let mut p2 = params;
        p2.torque_rate_limit = None;
        p2
    };
    // The largest per-step torque change over 1.5 s of following, and the distance then.
    let largest_change = |p: ControllerParams| {
        let mut l = Loop::new(q_start(), p, vec![path.clone()], Mode::PathFollowing { path: 0 });
        let mut last: Option<V7> = None;
        let mut worst = 0.0f64;
        for _ in 0..1500 {
            l.step(Vector6::zeros());
            let tau = *l.ctrl.tau();
            if let Some(prev) = last {
                worst = worst.max((tau - prev).abs().max());
            }
            last = Some(tau);
        }
        (worst, l.ctrl.signals().paths[0].d_t)
    };
    let (free, _) = largest_change(unlimited);
    println!("largest per-step torque change without a limit: {free:.3} Nm");
    assert!(free > 0.5, "the limit would not be active");
    let (worst, d) = largest_change(params);
    // The path starts 5 mm away: the unlimited controller's first steps change the torque by
    // more than the limit, so the limit is active.
    println!("largest per-step torque change with a 0.5 Nm limit: {worst:.4} Nm");
    assert!(worst <= 0.5 + 1e-12);
    println!("distance to the path after 1.5 s: {d:.2e} m");
    assert!(d < 1e-3, "the TCP should still reach the path");
}

#[test]
fn near_a_singularity_the_damped_pseudoinverse_keeps_torques_bounded() {
    // The elbow almost stretched (q4 = 0.02 rad): the TCP Jacobian loses rank.
    let q0 = V7::from([0.0, 0.3, 0.0, 0.02, 0.0, 0.5, 0.0]);
    let (p, q) = tcp_at(&q0);
    let path = line_through("l", p, q * Vector3::x(), 0.2, 0.2, q);
    let mut l = Loop::new(
        q0,
        params(Preset::SnapIn, false),
        vec![path],
        Mode::PathFollowing { path: 0 },
    );
    let mut worst = 0.0f64;
    let mut damped = false;
    for k in 0..2000 {
        let f = if k < 1000 {
            Vector3::new(0.0, 0.0, 10.0)
        } else {
            Vector3::zeros()
        };
        let o = l.step(force(f));
        worst = worst.max(l.ctrl.tau().abs().max());
        damped |= l.ctrl.signals().lambda_sq > 0.0;
        assert!(o.q.iter().all(|x| x.is_finite()));
    }
    let w = l.ctrl.signals().manipulability;
    println!("near-singular: manipulability {w:.2e}, damping engaged {damped}, largest |tau| {worst:.1} Nm");
    assert!(damped, "the damping should engage");
    assert!(worst < 150.0, "torques {worst}");
}

#[test]
fn entering_a_path_mode_plans_a_transition_and_leaving_it_drops_the_transition() {
    // From gravity compensation 3 cm beside a line, path following starts with a transition
    // onto it (no torque step toward the path); back to gravity compensation, the transition
    // is dropped at once and no later step resumes it.
    let (p, q) = tcp_at(&q_start());
    let path = line_through("l", p + Vector3::new(0.0, 0.03, 0.0), q * Vector3::z(), 0.1, 0.1, q);
    let mut l = Loop::new(
        q_start(),
        params(Preset::SnapIn, false),
        vec![path],
        Mode::GravityCompensation,
    );
    for _ in 0..100 {
        l.step(Vector6::zeros());
    }
    assert!(l.ctrl.switch_state().transition.is_none());
    l.ctrl
        .set_mode(Mode::PathFollowing { path: 0 })
        .expect("enter path following");
    l.step(Vector6::zeros());
    assert!(
        l.ctrl.signals().in_transition,
        "entering path following plans a transition"
    );
    let (traj, to) = l.ctrl.switch_state().transition.expect("transition");
    assert_eq!(to, 0);
    assert!(traj.duration > 0.0);
    for _ in 0..100 {
        l.step(Vector6::zeros());
    }
    assert!(l.ctrl.signals().in_transition, "still on the way after 0.1 s");
    for mode in [Mode::GravityCompensation, Mode::SnapIn] {
        l.ctrl
            .set_mode(Mode::PathFollowing { path: 0 })
            .expect("back to path following");
        l.step(Vector6::zeros());
        l.ctrl.set_mode(mode).expect("leave");
        assert!(
            l.ctrl.switch_state().transition.is_none() && !l.ctrl.signals().in_transition,
            "{mode:?}: the transition is dropped with the mode"
        );
        for _ in 0..10 {
            l.step(Vector6::zeros());
            assert!(!l.ctrl.signals().in_transition, "{mode:?}: no transition after leaving");
        }
    }
}
