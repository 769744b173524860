//! Run-time changes of mode and parameters (`Controller::configure`, `set_mode`,
//! `set_params`): each does what it says, refuses a path it cannot reach, and changes nothing
//! when it refuses.

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use pathsnap_control::*;

/// A drilling line through the start TCP (reachable) and one 2 m away (out of reach).
fn near_and_far() -> Vec<Path> {
    let (p, q) = tcp_at(&q_start());
    let axis = q * Vector3::z();
    vec![
        line_through("near", p, axis, 0.1, 0.1, q),
        line_through(
            "far",
            Vector3::new(2.0, 0.0, 0.5),
            Vector3::z(),
            0.1,
            0.1,
            UnitQuaternion::identity(),
        ),
    ]
}

fn at_rest() -> ControllerInput<7> {
    ControllerInput {
        q: q_start(),
        qd: V7::zeros(),
        tau_ext: V7::zeros(),
    }
}

fn controller(mode: Mode) -> Controller<7> {
    let model = pathsnap_models::iiwa14(
        pathsnap_models::InertiaSet::LbrstackCad,
        pathsnap_models::ToolKind::Drill,
    )
    .expect("model");
    Controller::new(model, params(Preset::SnapIn, false), near_and_far(), mode).expect("controller")
}

#[test]
fn set_mode_and_set_params_change_what_they_say_and_nothing_else() {
    let mut c = controller(Mode::GravityCompensation);
    c.step(&at_rest()).expect("step");
    let p0 = *c.params();
    let mut p1 = p0;
    p1.impedance.stiffness[1] *= 0.5;
    assert_ne!(p1, p0);
    c.set_params(p1).expect("new gains");
    assert_eq!((*c.params(), c.mode()), (p1, Mode::GravityCompensation));
    assert!(c.state().handover.requested, "a change of the law is blended");
    c.step(&at_rest()).expect("step");
    c.set_mode(Mode::SnapIn).expect("snap-in");
    assert_eq!((*c.params(), c.mode()), (p1, Mode::SnapIn));
    c.step(&at_rest()).expect("step");
    // The same mode and parameters again: nothing to change, no blend.
    c.configure(Mode::SnapIn, p1).expect("no change");
    assert!(!c.state().handover.requested);
    // New gains in a path-holding mode do not plan a transition onto the path again.
    c.set_mode(Mode::PathFollowing { path: 0 })
        .expect("enter the near path");
    for _ in 0..2000 {
        c.step(&at_rest()).expect("step");
    }
    assert!(
        !c.signals().in_transition && c.switch_state().following == Some(0),
        "on the path"
    );
    let mut p2 = *c.params();
    p2.impedance.damping[1] *= 1.5;
    assert_ne!(p2, *c.params());
    c.set_params(p2).expect("new damping");
    c.step(&at_rest()).expect("step");
    assert!(!c.signals().in_transition, "a change of gains plans no transition");
    assert_eq!((*c.params(), c.mode()), (p2, Mode::PathFollowing { path: 0 }));
}

#[test]
fn entering_a_path_out_of_reach_is_refused_naming_it_and_changes_nothing() {
    let mut c = controller(Mode::GravityCompensation);
    // Before the first step there is no measured configuration to check from.
    c.set_mode(Mode::PathFollowing { path: 1 })
        .expect("nothing to check yet");
    c.set_mode(Mode::GravityCompensation).expect("back");
    c.step(&at_rest()).expect("step");
    let before = (*c.params(), c.mode());
    let e = c.set_mode(Mode::PathFollowing { path: 1 }).expect_err("2 m away");
    let text = e.to_string();
    assert!(
        text.contains("mode") && text.contains("far") && text.contains("reachable"),
        "{text}"
    );
    assert_eq!((*c.params(), c.mode()), before, "a refused change changes nothing");
    assert!(!c.state().handover.requested);
    // The near path (and the Path Switch, whose target is the nearest path) are entered.
    c.set_mode(Mode::PathFollowing { path: 0 }).expect("the near path");
    c.set_mode(Mode::GravityCompensation).expect("back");
    c.set_mode(Mode::PathSwitch).expect("the nearest path is the near one");
}

#[test]
fn calibrating_the_observer_takes_its_estimate_as_the_bias() {
    let mut c = controller(Mode::GravityCompensation);
    // Joint velocities that do not integrate to the (constant) positions: the observer sees
    // an inconsistent motion and estimates a torque.
    for k in 0..50 {
        let input = ControllerInput {
            qd: V7::from_fn(|i, _| 0.2 * ((k + i) as f64 * 0.1).sin()),
            ..at_rest()
        };
        c.step(&input).expect("step");
    }
    let est = c.state().observer.tau_est;
    assert!(est.amax() > 1e-3, "the test needs an estimate to calibrate: {est:?}");
    assert_eq!(c.state().observer.bias, V7::zeros());
    c.calibrate_observer_bias();
    assert_eq!(c.state().observer.bias, est);
}

#[test]
fn new_gains_are_taken_whatever_the_path_being_entered() {
    // The reachability check belongs to entering a path-holding mode, not to a change of
    // gains within one: a controller told before its first step to follow the far path
    // (nothing to check then) still takes new gains on the way there.
    let mut c = controller(Mode::GravityCompensation);
    c.set_mode(Mode::PathFollowing { path: 1 })
        .expect("nothing to check yet");
    for _ in 0..10 {
        c.step(&at_rest()).expect("step");
    }
    assert!(c.signals().in_transition && c.switch_state().following.is_none());
    let mut p = *c.params();
    p.impedance.damping[1] *= 1.5;
    c.set_params(p).expect("new gains");
    assert_eq!(*c.params(), p);
}

#[test]
fn the_path_modes_report_the_followed_path_and_the_transition() {
    // Outside a transition the followed path has weight 1 and the others 0 (all paths are
    // reported in the Path Switch, the followed one in path following); during one every
    // weight is 0, no path is active and the progress runs; after it the progress is 0.
    let (p, q) = tcp_at(&q_start());
    let side = q * Vector3::x();
    let axis = q * Vector3::z();
    let paths = vec![
        line_through("here", p, axis, 0.1, 0.1, q),
        line_through("beside", p + 0.05 * side, axis, 0.1, 0.1, q),
    ];
    let model = pathsnap_models::iiwa14(
        pathsnap_models::InertiaSet::LbrstackCad,
        pathsnap_models::ToolKind::Drill,
    )
    .expect("model");
    let mut c = Controller::new(model, params(Preset::PathSwitch, false), paths, Mode::PathSwitch).expect("controller");
    let followed = |c: &Controller<7>, i: usize, mus: &[f64]| {
        let s = c.signals();
        assert_eq!(
            (s.in_transition, s.active, s.transition_progress),
            (false, Some(i), 0.0)
        );
        assert_eq!((s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r), (1.0, 1.0, 1.0, 0.0, 0.0));
        for (k, &mu) in mus.iter().enumerate() {
            let x = &s.paths[k];
            assert_eq!((x.mu, x.mu_t, x.mu_r), (mu, mu, mu), "path {k}");
        }
    };
    let run_transition = |c: &mut Controller<7>, reported: &[usize]| {
        c.step(&at_rest()).expect("step");
        let Some(SwitchEvent::Entering { t0, t1, .. }) = c.signals().last_event else {
            panic!("entering: {:?}", c.signals().last_event)
        };
        let (mut steps, mut progress) = (0, 0.0f64);
        while c.signals().in_transition {
            let s = c.signals();
            assert_eq!((s.active, s.switch_active), (None, None));
            assert_eq!((s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r), (0.0, 0.0, 0.0, 0.0, 0.0));
            assert!((0.0..1.0).contains(&s.transition_progress), "{}", s.transition_progress);
            progress = progress.max(s.transition_progress);
            for &k in reported {
                assert_eq!(s.paths[k].mu, 0.0, "path {k} during the transition");
            }
            c.step(&at_rest()).expect("step");
            steps += 1;
            assert!(steps < 20_000, "the transition ends");
        }
        // It ends at the t1 it announced (within two control periods: the hand-over step,
        // reported with the time after it), with the progress having run up to it.
        let t = c.signals().t;
        assert!(t >= t1 && t - t1 <= 2.5e-3, "announced {t0} .. {t1}, ended at {t}");
        assert!(progress > 0.99, "{progress}");
        steps
    };
    c.step(&at_rest()).expect("step");
    followed(&c, 0, &[1.0, 0.0]);
    c.set_mode(Mode::PathFollowing { path: 1 }).expect("the path beside");
    assert!(run_transition(&mut c, &[1]) > 10);
    followed(&c, 1, &[]);
    assert_eq!(c.signals().paths[1].mu, 1.0);
    // Back to the Path Switch: it takes the nearest path (the TCP, held at rest, is on the
    // first), with both paths at 0 on the way.
    c.set_mode(Mode::PathSwitch).expect("the Path Switch");
    assert!(run_transition(&mut c, &[0, 1]) > 10);
    followed(&c, 0, &[1.0, 0.0]);
}

#[test]
fn a_run_time_entry_starts_from_the_acceleration_the_last_torque_commands() {
    // Entering a path at run time, the transition's start puts the task acceleration the
    // previous torque commands at this state, `J M^-1 (tau_prev - C qdot - g + tau_fb) + Jdot
    // qdot`, into the trajectory spring: `kappa(t0) = y + K_k^-1 (M_k y_ddot - f)`, with the
    // fed-back torque `tau_fb` and force `f` (the measured ones with ideal feedback, zero
    // without). Computed here from the controller's model data of the entering step.
    let (p0, q) = tcp_at(&q_start());
    let line = line_through("beside", p0 + 0.02 * (q * Vector3::y()), q * Vector3::z(), 0.2, 0.2, q);
    for feedback in [false, true] {
        let params = params(Preset::PathSwitch, feedback);
        let mut l = Loop::new(q_start(), params, vec![line.clone()], Mode::GravityCompensation);
        let push = force(Vector3::new(3.0, -2.0, -8.0));
        for _ in 0..300 {
            l.step(push);
        }
        let tau_prev = *l.ctrl.tau();
        l.ctrl
            .configure(Mode::PathFollowing { path: 0 }, params)
            .expect("the line is in reach");
        let (qd, tau_ext) = (l.out().qd, l.out().tau_ext);
        l.step(push);
        let (traj, _) = l.ctrl.switch_state().transition.expect("entering with a transition");
        let d = l.ctrl.data();
        let (tau_fb, f) = if feedback {
            let w = l.ctrl.signals().f_ext;
            (tau_ext, Vector3::new(w[0], w[1], w[2]))
        } else {
            (V7::zeros(), Vector3::zeros())
        };
        let x = d
            .mass_matrix
            .cholesky()
            .expect("positive definite")
            .solve(&(tau_prev - d.coriolis * qd - d.gravity + tau_fb));
        let acc = d.jacobian * x + d.jdot_qdot;
        let tr = &params.switch.trajectory;
        let want = d.tcp_pos + Vector3::from_fn(|i, _| (tr.mass[i] * acc[i] - f[i]) / tr.stiffness[i]);
        let got = traj.eval(traj.t0).pos;
        let offset = (want - d.tcp_pos).norm();
        println!(
            "entry, feedback {feedback}: |y_ddot| {:.3} m/s^2, |f| {:.2} N, spring offset {offset:.2e} m, kappa(t0) off by {:.1e} m",
            acc.fixed_rows::<3>(0).norm(),
            f.norm(),
            (got - want).norm()
        );
        assert!(offset > 1e-4, "the spring should be offset: {offset} m");
        assert!((got - want).norm() < 1e-12, "kappa(t0) {got:?} vs {want:?}");
    }
}

#[test]
fn the_configuration_names_the_mode_the_switches_and_every_gain_as_configured() {
    let mut c = controller(Mode::GravityCompensation);
    c.step(&at_rest()).expect("step");
    let mut p = *c.params();
    p.tau_ext_feedback = true;
    p.impedance.stiffness[1] = 777.0;
    p.impedance.stiffness[2] = 777.0;
    c.configure(Mode::PathFollowing { path: 0 }, p).expect("near path");
    let text = c.configuration();
    let (head, gains) = text.split_at(text.find(", k_par").expect("gains follow"));
    assert_eq!(
        head,
        format!(
            "mode 4 (path following on path 1), tau_ext_feedback true, torque_saturation {}",
            p.torque_saturation
        )
    );
    assert!(gains.contains(", k_t 777,"), "{gains}");
    assert_eq!(&gains[2..], pathsnap_control::gains::listed(c.params()));
}
