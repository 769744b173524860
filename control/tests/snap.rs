//! Path Snap-In and Orientation Snap in closed loop with a synthetic operator's hand
//! (feedback off, as in the thesis's experiments).

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_control::weights::distance_at_weight;
use pathsnap_control::*;
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::{Hand, HandParams};

struct Operator {
    hand: Hand,
}

impl Operator {
    fn new() -> Self {
        Self {
            hand: Hand::new(HandParams::default()).expect("hand"),
        }
    }
    fn wrench(&self, l: &Loop) -> Vector6<f64> {
        let (p, q) = l.tcp();
        self.hand.wrench(l.out().t, &p, &q, &l.out().tcp_twist)
    }
    fn move_to(&mut self, l: &Loop, secs: f64, pos: Vector3<f64>, rot: UnitQuaternion<f64>) {
        let (p, q) = l.tcp();
        self.hand.move_to(l.out().t, secs, &p, &q, pos, rot).expect("move");
    }
}

/// A drilling line along the drill axis, offset sideways from the start TCP by `offset`.
fn offset_line(offset: f64) -> (Path, Vector3<f64>, Vector3<f64>) {
    let (p, q) = tcp_at(&q_start());
    let axis = q * Vector3::z();
    let side = (q * Vector3::x()).normalize();
    let origin = p + offset * side;
    (line_through("hole", origin, axis, 0.15, 0.15, q), origin, side)
}

#[test]
fn a_hand_drags_the_tcp_into_the_tube_it_locks_and_a_pull_releases_it_where_4_5_predicts() {
    let (path, origin, side) = offset_line(0.12);
    let mut l = Loop::new(q_start(), params(Preset::SnapIn, false), vec![path], Mode::SnapIn);
    let mut op = Operator::new();
    let (_, q0) = l.tcp();
    // Drag to 15 mm beside the path over 2 s, then let go.
    op.move_to(&l, 2.0, origin + 0.015 * side, q0);
    let mut max_attraction = 0.0f64;
    let run = |l: &mut Loop, op: &Operator, secs: f64, max_attraction: &mut f64| {
        for _ in 0..(secs / DT) as usize {
            let w = op.wrench(l);
            l.step(w);
            *max_attraction = max_attraction.max(l.ctrl.signals().paths[0].attraction_t);
        }
    };
    run(&mut l, &op, 2.0, &mut max_attraction);
    op.hand.release();
    run(&mut l, &op, 2.0, &mut max_attraction);
    let s = l.ctrl.signals().paths[0];
    println!(
        "locked: mu {:.4}, transversal error {:.2e} m, max attraction {max_attraction:.1} N",
        s.mu,
        s.xi[1].hypot(s.xi[2])
    );
    assert!(s.mu > 0.99, "mu {}", s.mu);
    assert!(s.xi[1].hypot(s.xi[2]) < 1e-3);
    assert_eq!(l.ctrl.signals().active, Some(0));

    // Pull sideways, slowly, to 0.15 m from the path.
    let (p, q) = l.tcp();
    op.move_to(&l, 4.0, p + 0.15 * side, q);
    let mut released_at = None;
    for _ in 0..5000 {
        let w = op.wrench(&l);
        l.step(w);
        let s = l.ctrl.signals().paths[0];
        max_attraction = max_attraction.max(s.attraction_t);
        if released_at.is_none() && s.mu < 0.05 {
            released_at = Some(s.d_t);
        }
    }
    let sp = l.ctrl.params().snap;
    let predicted = distance_at_weight(0.05, sp.d0_t, sp.c_t);
    let d = released_at.expect("never released");
    println!("released at d_t = {d:.4} m, (4.5) predicts {predicted:.4} m; largest attraction {max_attraction:.1} N (f_h,t = {} N)", sp.f_h_t);
    assert!((d - predicted).abs() < 0.1 * predicted);
    assert!(max_attraction <= sp.f_h_t);
    assert_eq!(l.ctrl.signals().active, None);
}

#[test]
fn decoupled_snapping_locks_the_orientation_while_the_translation_stays_free() {
    let mut l = snapped_decoupled(false);
    let s = l.ctrl.signals().paths[0];
    println!(
        "decoupled: mu_t {:.2e} mu_r {:.4} rotation error {:.2e}",
        s.mu_t, s.mu_r, s.d_r
    );
    assert!(s.mu_t < 1e-3 && s.mu_r > 0.99 && s.d_r < 5e-3);
    let (moved, mu_r, d_r) = push_freely(
        &mut l,
        Vector3::new(10.0, 0.0, 0.0),
        |l| l.ctrl.signals().paths[0].mu_r,
        |l| l.ctrl.signals().paths[0].d_r,
    );
    println!("feedback off: a 10 N push moved the TCP {moved:.3} m in 1 s; mu_r {mu_r:.3}, rotation error {d_r:.3}");
    assert!(moved > 0.05, "moved {moved}");
}

/// Decoupled Snap-In for 2 s at rest next to a path 0.2 m away whose orientation is 3.4
/// degrees off the TCP's: the orientation snaps, the translation does not.
fn snapped_decoupled(feedback: bool) -> Loop {
    let (p, q) = tcp_at(&q_start());
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(0.04, -0.04, 0.0));
    let path = line_through("far", p + Vector3::new(0.0, 0.2, 0.0), Vector3::z(), 0.1, 0.1, tilt * q);
    let mut params = params(Preset::SnapIn, feedback);
    params.snap.coupling = Coupling::Decoupled;
    let mut l = Loop::new(q_start(), params, vec![path], Mode::SnapIn);
    for _ in 0..2000 {
        l.step(Vector6::zeros());
    }
    l
}

/// Pushes the TCP with `f` for 1 s; returns how far it moved and `(mu_r, d_r)` at the end.
fn push_freely(
    l: &mut Loop,
    f: Vector3<f64>,
    mu_r: impl Fn(&Loop) -> f64,
    d_r: impl Fn(&Loop) -> f64,
) -> (f64, f64, f64) {
    let start = l.out().tcp_pos;
    let mut worst_d_r = 0.0f64;
    for _ in 0..1000 {
        l.step(force(f));
        worst_d_r = worst_d_r.max(d_r(l));
    }
    ((l.out().tcp_pos - start).norm(), mu_r(l), worst_d_r)
}

#[test]
fn with_feedback_a_push_at_the_tip_does_not_unlock_a_snapped_orientation() {
    // Without feedback a force at the drill tip also turns the wrist (the apparent inertia
    // couples translation and rotation), so a 10 N push releases the orientation (see the test
    // above). With ideal torque sensing the rotational impedance sees no torque at the TCP.
    let mut l = snapped_decoupled(true);
    // 6 N: with feedback the free TCP has the free mass of the parameters (5 kg, 10 1/s), so
    // 10 N would drive it at 0.2 m/s and joint 4 to 90 % of its velocity limit, where the
    // joint guard's speed brake starts acting in joint space.
    let (moved, mu_r, d_r) = push_freely(
        &mut l,
        Vector3::new(6.0, 0.0, 0.0),
        |l| l.ctrl.signals().paths[0].mu_r,
        |l| l.ctrl.signals().paths[0].d_r,
    );
    println!(
        "feedback on: a 6 N push moved the TCP {moved:.3} m in 1 s; mu_r {mu_r:.3}, worst rotation error {d_r:.2e}"
    );
    assert!(moved > 0.05 && mu_r > 0.99 && d_r < 5e-3);
}

/// Turns the drill to 0.08 rad from the nearest grid orientation, lets go, waits, then pushes
/// with 10 N for 1 s. Returns (snap error after settling, distance moved, mu_r and worst
/// rotation error during the push).
fn orientation_snap_run(feedback: bool) -> (f64, f64, f64, f64) {
    let mut l = Loop::new(
        q_start(),
        params(Preset::TeachIn, feedback),
        vec![],
        Mode::OrientationSnap,
    );
    assert_eq!(l.ctrl.grid().len(), 56);
    let (p, q) = l.tcp();
    let nearest = l
        .ctrl
        .grid()
        .iter()
        .map(|g| g.start_orientation())
        .min_by(|a, b| a.angle_to(&q).total_cmp(&b.angle_to(&q)))
        .expect("grid");
    let target = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.08, 0.0)) * nearest;
    let mut op = Operator::new();
    op.move_to(&l, 2.0, p, target);
    for _ in 0..2500 {
        let w = op.wrench(&l);
        l.step(w);
    }
    op.hand.release();
    for _ in 0..2500 {
        l.step(Vector6::zeros());
    }
    let s = l.ctrl.signals();
    let i = s.active.expect("snapped");
    assert!(
        l.ctrl.grid()[i].start_orientation().angle_to(&nearest) < 1e-9,
        "snapped to the wrong orientation"
    );
    let settled = s.orientation_d_r[i];
    println!(
        "feedback {feedback}: snapped to {} with error {settled:.2e}, mu_r {:.4}",
        l.ctrl.grid()[i].name(),
        s.orientation_mu_r[i]
    );
    let (moved, mu_r, d_r) = push_freely(
        &mut l,
        Vector3::new(0.0, 10.0, 0.0),
        |l| l.ctrl.signals().orientation_mu_r[i],
        |l| l.ctrl.signals().orientation_d_r[i],
    );
    println!(
        "feedback {feedback}, 10 N push: moved {moved:.3} m in 1 s, mu_r {mu_r:.3}, worst rotation error {d_r:.2e}"
    );
    (settled, moved, mu_r, d_r)
}

#[test]
fn orientation_snap_pulls_the_tool_into_the_nearest_grid_orientation() {
    // Feedback off (the thesis): the snap holds to < 0.005 and a 10 N push moves the TCP freely
    // (the push at the tip also turns the wrist and releases the snap: reported, see above).
    let (settled, moved, _, _) = orientation_snap_run(false);
    assert!(settled < 5e-3 && moved > 0.05);
    // Feedback on: the orientation also stays snapped during the push.
    let (settled, moved, mu_r, d_r) = orientation_snap_run(true);
    assert!(settled < 5e-3 && moved > 0.05 && mu_r > 0.99 && d_r < 5e-3);
}

#[test]
fn orientation_snap_reports_weights_that_follow_4_12() {
    // Decoupled (4.12) over the grid: mu_r = sum of the grid weights, nu_r = nu(mu_r) and
    // nu_t = nu(0) (no translational path), while the operator turns the tool through the
    // nearest grid orientation's tube.
    let mut l = Loop::new(q_start(), params(Preset::TeachIn, false), vec![], Mode::OrientationSnap);
    let sp = l.ctrl.params().snap;
    let (p, q) = l.tcp();
    let nearest = l
        .ctrl
        .grid()
        .iter()
        .map(|g| g.start_orientation())
        .min_by(|a, b| a.angle_to(&q).total_cmp(&b.angle_to(&q)))
        .expect("grid");
    let mut op = Operator::new();
    op.move_to(&l, 2.0, p, nearest);
    let (mut inside, mut worst) = (0, 0.0f64);
    for _ in 0..2500 {
        let w = op.wrench(&l);
        l.step(w);
        let s = l.ctrl.signals();
        let sum: f64 = s.orientation_mu_r.iter().sum();
        let errs = [
            (s.mu_r - sum).abs(),
            (s.nu_r - pathsnap_control::weights::damping_weight(sum, sp.c_dam_r)).abs(),
            (s.nu_t - pathsnap_control::weights::damping_weight(0.0, sp.c_dam_t)).abs(),
        ];
        worst = worst.max(errs.iter().cloned().fold(0.0, f64::max));
        assert!(
            errs.iter().all(|e| *e < 1e-12),
            "{errs:?} (sum of the grid weights {sum})"
        );
        if sum > 0.5 {
            inside += 1;
        }
    }
    println!("orientation snap weights vs (4.12): {worst:.1e}; {inside} steps with sum mu_r > 0.5");
    assert!(inside > 100, "the run must enter the tube");
}

#[test]
fn away_from_every_grid_orientation_the_rotation_is_free_with_the_damping_of_4_9() {
    // Orientation Snap with tubes so narrow (d_0,r = 1 mrad) that no grid orientation attracts
    // (every mu_r,i < 1e-12): the Cartesian input is then the free motion of (4.9) alone,
    // `v = nu (f / m_free - D_dam v)` for the translation (nu_t = nu(0)) and the rotation
    // (nu_r = nu(sum mu_r)), with f the fed-back wrench (feedback on, unfiltered) and the
    // TCP's twist `J q_dot` computed here from the model.
    let mut p = params(Preset::TeachIn, true);
    p.snap.d0_r = 1e-3;
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut c = Controller::new(model.clone(), p, vec![], Mode::OrientationSnap).expect("controller");
    let sp = c.params().snap;
    let mut d = pathsnap_models::Data::new(&model);
    for k in 0..5 {
        let q = q_start() + V7::from_fn(|i, _| 0.02 * ((k + i) as f64).sin());
        let qd = V7::from_fn(|i, _| 0.3 * ((2 * k + i) as f64).cos());
        let tau_ext = V7::from_fn(|i, _| 4.0 * ((k * 3 + i) as f64).sin());
        c.step(&ControllerInput { q, qd, tau_ext }).expect("step");
        let s = c.signals();
        let biggest = s.orientation_mu_r.iter().cloned().fold(0.0, f64::max);
        assert!(
            biggest < 1e-12,
            "step {k}: a grid orientation attracts (mu_r {biggest:e})"
        );
        pathsnap_models::compute_all_terms(&model, &mut d, &q, &qd);
        let twist = d.jacobian * qd;
        let f = Vector6::from(s.f_ext);
        assert!(
            f.fixed_rows::<3>(3).norm() > 0.5,
            "step {k}: the test needs a torque to feed back"
        );
        let nu_r = pathsnap_control::weights::damping_weight(s.mu_r, sp.c_dam_r);
        let nu_t = pathsnap_control::weights::damping_weight(0.0, sp.c_dam_t);
        assert!((s.nu_r - nu_r).abs() < 1e-15 && (s.nu_t - nu_t).abs() < 1e-15);
        let want = Vector6::from_fn(|r, _| {
            let (nu, m, d_dam) = if r < 3 {
                (nu_t, sp.free_mass_t, sp.d_dam_t[r])
            } else {
                (nu_r, sp.free_inertia_r, sp.d_dam_r[r - 3])
            };
            nu * (f[r] / m - d_dam * twist[r])
        });
        let v = Vector6::from(s.v);
        let err = (v - want).amax();
        println!("step {k}: |v - free motion (4.9)| = {err:.1e} of |v| {:.2}", v.amax());
        assert!(err < 1e-13 * want.amax().max(1.0), "step {k}: v {v:?}, want {want:?}");
    }
}

/// A controller in Snap-In with the given paths after one step at `q` with joint velocities
/// `qd` and measured external torques `tau_ext`; returns it and the TCP twist `J q_dot`.
fn snap_in_step(p: ControllerParams, paths: Vec<Path>, k: usize) -> (Controller<7>, Vector6<f64>) {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut c = Controller::new(model.clone(), p, paths, Mode::SnapIn).expect("controller");
    let q = q_start() + V7::from_fn(|i, _| 0.01 * ((k + i) as f64).sin());
    let qd = V7::from_fn(|i, _| 0.2 * ((2 * k + i) as f64).cos());
    let tau_ext = V7::from_fn(|i, _| 3.0 * ((3 * k + i) as f64).sin());
    c.step(&ControllerInput { q, qd, tau_ext }).expect("step");
    let mut d = pathsnap_models::Data::new(&model);
    pathsnap_models::compute_all_terms(&model, &mut d, &q, &qd);
    (c, d.jacobian * qd)
}

#[test]
fn snap_in_reports_the_summed_weights_and_the_damping_of_its_coupling() {
    // Two parallel lines 1 cm and 2.5 cm beside the TCP, turned by 0.05 rad: both tubes
    // overlap the TCP, translationally and rotationally. The reported mu_t, mu_r, mu are the
    // sums of the paths' weights (4.6); nu_t, nu_r are nu of the summed mu (coupled, (4.11))
    // or of the summed mu_t and mu_r (decoupled, (4.12)).
    let (p0, r0) = tcp_at(&q_start());
    let axis = r0 * Vector3::z();
    let side = r0 * Vector3::x();
    let turned = UnitQuaternion::from_scaled_axis(0.05 * side) * r0;
    let paths = || {
        vec![
            line_through("a", p0 + 0.01 * side, axis, 0.2, 0.2, turned),
            line_through("b", p0 + 0.025 * side, axis, 0.2, 0.2, r0),
        ]
    };
    for coupling in [Coupling::Coupled, Coupling::Decoupled] {
        let mut p = params(Preset::SnapIn, false);
        p.snap.coupling = coupling;
        for k in 0..3 {
            let (c, _) = snap_in_step(p, paths(), k);
            let s = c.signals();
            let sum = |f: fn(&PathSignals) -> f64| s.paths.iter().map(f).sum::<f64>();
            let (mu_t, mu_r, mu) = (sum(|x| x.mu_t), sum(|x| x.mu_r), sum(|x| x.mu));
            assert!(
                s.paths.iter().all(|x| x.mu_t > 0.05 && x.mu_r > 0.05),
                "{coupling:?}: both tubes"
            );
            let sp = &p.snap;
            let nu = |m_t: f64, m_r: f64| {
                (
                    pathsnap_control::weights::damping_weight(m_t, sp.c_dam_t),
                    pathsnap_control::weights::damping_weight(m_r, sp.c_dam_r),
                )
            };
            let (nu_t, nu_r) = match coupling {
                Coupling::Coupled => nu(mu, mu),
                Coupling::Decoupled => nu(mu_t, mu_r),
            };
            let got = [s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r];
            let want = [mu_t, mu_r, mu, nu_t, nu_r];
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-15, "{coupling:?}, step {k}: {got:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn away_from_every_tube_snap_in_is_the_free_motion_of_4_9() {
    // A path 0.5 m away (mu_t ~ 1e-25 with d_0 = 4 cm, c = 2.5; coupled, so the rotation's
    // weight mu = min(mu_t, mu_r) is as small): the input is the free motion
    // `nu (f / m_free - D_dam v)` of the fed-back wrench (feedback on, unfiltered) and the
    // TCP twist, with nu_t for the translation and nu_r for the rotation.
    let (p0, r0) = tcp_at(&q_start());
    let far = line_through("far", p0 + Vector3::new(0.0, 0.5, 0.0), Vector3::z(), 0.1, 0.1, r0);
    let p = params(Preset::SnapIn, true);
    assert_eq!(p.snap.coupling, Coupling::Coupled);
    let sp = p.snap;
    for k in 0..4 {
        let (c, twist) = snap_in_step(p, vec![far.clone()], k);
        let s = c.signals();
        assert!(s.paths[0].mu < 1e-20, "{}", s.paths[0].mu);
        let f = Vector6::from(s.f_ext);
        assert!(
            f.fixed_rows::<3>(0).norm() > 1.0 && f.fixed_rows::<3>(3).norm() > 0.1,
            "the test needs a wrench to feed back: {f:?}"
        );
        let v = Vector6::from(s.v);
        let want = Vector6::from_fn(|r, _| {
            let (nu, m, d_dam) = if r < 3 {
                (s.nu_t, sp.free_mass_t, sp.d_dam_t[r])
            } else {
                (s.nu_r, sp.free_inertia_r, sp.d_dam_r[r - 3])
            };
            nu * (f[r] / m - d_dam * twist[r])
        });
        let err = (v - want).amax();
        println!("step {k}: |v - free motion (4.9)| = {err:.1e} of {:.2}", want.amax());
        assert!(err < 1e-13 * want.amax().max(1.0), "step {k}: {v:?} vs {want:?}");
    }
}

#[test]
fn the_reported_attraction_is_the_spring_force_from_the_transversal_set_point() {
    // `|(k_perp e_perp, k_b e_b)|` weighted, with e = xi - xi_d: a transversal set point of
    // 5 mm moves the spring's rest point off the path.
    let (p0, r0) = tcp_at(&q_start());
    let side = r0 * Vector3::x();
    let line = line_through("a", p0 + 0.01 * side, r0 * Vector3::z(), 0.2, 0.2, r0);
    let mut p = params(Preset::SnapIn, false);
    p.setpoint.xi = [0.0, 0.005, -0.003];
    let (c, _) = snap_in_step(p, vec![line], 0);
    let s = &c.signals().paths[0];
    let k = &p.impedance.stiffness;
    let e = [s.xi[1] - p.setpoint.xi[1], s.xi[2] - p.setpoint.xi[2]];
    let w = match p.snap.coupling {
        Coupling::Coupled => s.mu,
        Coupling::Decoupled => s.mu_t,
    };
    // One path: its weights are at most 1, so the (4.6) scaling is 1.
    let want = w * (k[1] * e[0]).hypot(k[2] * e[1]);
    assert!(
        s.xi[1].abs() > 1e-3 || s.xi[2].abs() > 1e-3,
        "the TCP is off the path: {:?}",
        s.xi
    );
    assert!(
        (s.attraction_t - want).abs() < 1e-12 * want.max(1.0),
        "{} vs {want}",
        s.attraction_t
    );
}
