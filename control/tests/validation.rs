//! Bad paths, parameters and inputs are rejected with the value and the bound named.

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use pathsnap_control::path::{OrientationSpec, PathSpec, Waypoint};
use pathsnap_control::*;
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};

fn model() -> pathsnap_models::Iiwa14 {
    iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model")
}

fn a_line() -> Path {
    Path::line(
        "l",
        Vector3::new(0.5, 0.0, 0.3),
        Vector3::new(0.5, 0.0, 0.1),
        UnitQuaternion::identity(),
    )
    .expect("line")
}

fn err(r: Result<Controller<7>, ControlError>) -> String {
    r.expect_err("must be rejected").to_string()
}

#[test]
fn the_snap_in_safety_bound_is_enforced_naming_both_numbers() {
    let mut p = Preset::SnapIn.params();
    p.snap.d0_t = 0.2; // 0.2 m * 500 N/m = 100 N > 80 N
    let e = err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn));
    assert!(
        e.contains("snap.d0_t") && e.contains("0.2") && e.contains("80") && e.contains("500") && e.contains("0.16"),
        "{e}"
    );
    let mut p = Preset::SnapIn.params();
    p.snap.d0_r = 0.2; // 0.2 * 500 = 100 > f_h,r = 80
    let e = err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn));
    assert!(e.contains("snap.d0_r") && e.contains("(4.20b)"), "{e}");
    // Every preset is admissible in its own mode.
    assert!(Controller::new(model(), Preset::SnapIn.params(), vec![a_line()], Mode::SnapIn).is_ok());
    assert!(Controller::new(model(), Preset::TeachIn.params(), vec![], Mode::OrientationSnap).is_ok());
    assert!(Controller::new(
        model(),
        Preset::PathSwitch.params(),
        vec![a_line()],
        Mode::PathFollowing { path: 0 }
    )
    .is_ok());
}

#[test]
fn zero_virtual_masses_and_non_positive_gains_are_rejected_where_used() {
    // Table A.3 has zero translational masses: fine for the Orientation Snap, not for a path.
    let e = err(Controller::new(
        model(),
        Preset::TeachIn.params(),
        vec![a_line()],
        Mode::PathFollowing { path: 0 },
    ));
    assert!(
        e.contains("impedance.mass[0..3]") && e.contains("> 0") && e.contains("path following on path 1"),
        "{e}"
    );
    // One zero mass among the three is named by its index.
    let mut p = Preset::SnapIn.params();
    p.impedance.mass[1] = 0.0;
    let e = err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn));
    assert!(e.contains("impedance.mass[1]") && e.contains("Path Snap-In"), "{e}");
    let mut p = Preset::SnapIn.params();
    p.impedance.damping[4] = -1.0;
    assert!(err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn)).contains("impedance.damping[4]"));
    let mut p = Preset::SnapIn.params();
    p.impedance.stiffness[1] = -5.0;
    assert!(err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn)).contains("impedance.stiffness[1]"));
    let mut p = Preset::SnapIn.params();
    p.nullspace.damping = f64::NAN;
    assert!(err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn)).contains("nullspace.damping"));
}

#[test]
fn empty_or_missing_paths_in_a_path_mode_are_rejected() {
    let e = err(Controller::new(model(), Preset::SnapIn.params(), vec![], Mode::SnapIn));
    assert!(e.contains("paths"), "{e}");
    let e = err(Controller::new(
        model(),
        Preset::SnapIn.params(),
        vec![a_line()],
        Mode::PathFollowing { path: 3 },
    ));
    assert!(e.contains("mode.path") && e.contains('3'), "{e}");
    let only_orientation = vec![Path::orientation("o", UnitQuaternion::identity()).expect("o")];
    assert!(Controller::new(model(), Preset::SnapIn.params(), only_orientation, Mode::SnapIn).is_err());
}

#[test]
fn degenerate_paths_are_rejected() {
    let q = UnitQuaternion::identity();
    let p = Vector3::new(0.5, 0.0, 0.3);
    assert!(Path::line("l", p, p, q)
        .expect_err("zero length")
        .to_string()
        .contains("length"));
    let wp = |x: f64| Waypoint {
        pos: [x, 0.0, 0.3],
        orientation: OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]),
    };
    let e = Path::new(PathSpec::Spline {
        name: "s".into(),
        waypoints: vec![wp(0.0), wp(0.0), wp(0.1)],
        closed: false,
    })
    .expect_err("coincident");
    assert!(e.to_string().contains("waypoints[1].pos"), "{e}");
    let e = Path::new(PathSpec::Spline {
        name: "s".into(),
        waypoints: vec![wp(0.0)],
        closed: false,
    })
    .expect_err("one waypoint");
    assert!(e.to_string().contains("at least 2"), "{e}");
    let e = Path::new(PathSpec::Line {
        name: "l".into(),
        start: [0.0; 3],
        end: [0.1, 0.0, 0.0],
        orientation: OrientationSpec::QuatWxyz([1.0, 0.1, 0.0, 0.0]),
    })
    .expect_err("non-unit");
    assert!(e.to_string().contains("unit quaternion"), "{e}");
    let e = Path::new(PathSpec::Line {
        name: "l".into(),
        start: [0.0, f64::NAN, 0.0],
        end: [0.1, 0.0, 0.0],
        orientation: OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]),
    })
    .expect_err("nan");
    assert!(e.to_string().contains("start[1]"), "{e}");
    let e = TaskFile::parse(r#"{"paths": [{"type": "line", "name": "x", "start": [0,0,0], "end": [0,0,0], "orientation": {"quat_wxyz": [1,0,0,0]}}]}"#).expect_err("zero length");
    assert!(e.to_string().contains("paths[0]"), "{e}");
    assert!(TaskFile::parse(r#"{"paths": [{"type": "lime"}]}"#).is_err());
    // A hairpin (out and straight back) violates regularity (3.3).
    let hairpin = vec![wp(0.0), wp(0.1), wp(0.0)];
    let e = Path::new(PathSpec::Spline {
        name: "s".into(),
        waypoints: hairpin,
        closed: false,
    })
    .expect_err("hairpin");
    assert!(e.to_string().contains("regular"), "{e}");
}

#[test]
fn a_spline_orientation_turning_too_far_from_the_first_is_refused_naming_it() {
    // The rotation-vector chart is singular at 180 deg; a waypoint may turn at most 162 deg
    // (0.9 pi) from the first. 160 deg about z is accepted, 170 deg refused, naming the waypoint.
    let turned = |deg: f64| {
        Path::new(PathSpec::Spline {
            name: "s".into(),
            waypoints: [(0.0, 0.0), (0.1, deg / 2.0), (0.2, deg)]
                .iter()
                .map(|&(x, a): &(f64, f64)| Waypoint {
                    pos: [0.4 + x, 0.0, 0.3],
                    orientation: OrientationSpec::from_quat(&UnitQuaternion::from_axis_angle(
                        &Vector3::z_axis(),
                        a.to_radians(),
                    )),
                })
                .collect(),
            closed: false,
        })
    };
    assert!(turned(160.0).is_ok());
    let e = turned(170.0).expect_err("170 deg").to_string();
    assert!(
        e.contains("waypoints[2].orientation") && e.contains("170.0 deg") && e.contains("at most 162 deg"),
        "{e}"
    );
}

#[test]
fn mode_specific_restrictions_are_enforced() {
    let orientation = vec![Path::orientation("o", UnitQuaternion::identity()).expect("o")];
    let e = err(Controller::new(
        model(),
        Preset::SnapIn.params(),
        orientation,
        Mode::PathFollowing { path: 0 },
    ));
    assert!(e.contains("orientation without position"), "{e}");
    let mut p = Preset::PathSwitch.params();
    p.setpoint.xi[1] = 0.01;
    let two = vec![
        a_line(),
        Path::line(
            "m",
            Vector3::new(0.5, 0.3, 0.3),
            Vector3::new(0.5, 0.3, 0.1),
            UnitQuaternion::identity(),
        )
        .expect("line"),
    ];
    let e = err(Controller::new(model(), p, two, Mode::PathSwitch));
    assert!(e.contains("setpoint.xi") && e.contains("transversal"), "{e}");
}

#[test]
fn a_tasks_file_round_trips() {
    let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    let paths = vec![
        Path::line("a", Vector3::new(0.5, 0.0, 0.3), Vector3::new(0.5, 0.0, 0.1), q).expect("line"),
        Path::orientation("o", q).expect("o"),
    ];
    let json = TaskFile::to_json(&paths);
    let back = TaskFile::parse(&json).expect("parse");
    assert_eq!(back.len(), 2);
    assert_eq!(back[0].spec(), paths[0].spec());
    assert!((back[0].sample(0.1).pos - paths[0].sample(0.1).pos).norm() < 1e-15);
}

#[test]
fn non_finite_inputs_are_rejected_and_no_torque_is_non_finite() {
    let mut c = Controller::new(model(), Preset::SnapIn.params(), vec![a_line()], Mode::SnapIn).expect("controller");
    let mut input = ControllerInput {
        q: q_start(),
        qd: V7::zeros(),
        tau_ext: V7::zeros(),
    };
    assert!(c.step(&input).is_ok());
    input.qd[4] = f64::NAN;
    let e = c.step(&input).expect_err("nan").to_string();
    assert!(e.contains("input.qd[4]"), "{e}");
    let e = c
        .set_mode(Mode::PathFollowing { path: 9 })
        .expect_err("index")
        .to_string();
    assert!(e.contains("mode.path"));
    assert!(Preset::ALL.iter().all(|p| p.name().parse::<Preset>().ok() == Some(*p)));
    assert!("fast".parse::<Preset>().is_err());
}

fn two_lines() -> Vec<Path> {
    let other = Path::line(
        "m",
        Vector3::new(0.5, 0.3, 0.3),
        Vector3::new(0.5, 0.3, 0.1),
        UnitQuaternion::identity(),
    )
    .expect("line");
    vec![a_line(), other]
}

fn invalid_field(e: ControlError) -> String {
    match e {
        ControlError::Invalid { field, .. } => field,
        other => panic!("not an invalid-value error: {other}"),
    }
}

#[test]
fn a_non_finite_scalar_is_named_without_an_index_and_a_vector_entry_with_one() {
    let mut p = Preset::PathSwitch.params();
    p.switch.b_th = f64::NAN;
    let e = Controller::new(model(), p, two_lines(), Mode::PathSwitch).expect_err("nan");
    assert_eq!(invalid_field(e), "switch.b_th");
    let mut p = Preset::PathSwitch.params();
    p.setpoint.xi_dot[2] = f64::INFINITY;
    let e = Controller::new(model(), p, two_lines(), Mode::PathSwitch).expect_err("inf");
    assert_eq!(invalid_field(e), "setpoint.xi_dot[2]");
}

#[test]
fn a_snapshot_with_a_signal_vector_of_the_wrong_length_is_refused_naming_it() {
    let mut c =
        Controller::new(model(), Preset::PathSwitch.params(), two_lines(), Mode::PathSwitch).expect("controller");
    let input = ControllerInput {
        q: q_start(),
        qd: V7::zeros(),
        tau_ext: V7::zeros(),
    };
    c.step(&input).expect("step");
    let good = c.snapshot();
    c.restore(&good).expect("the controller's own snapshot fits");
    type Grow = fn(&mut pathsnap_control::signals::Signals);
    let cases: [(&str, Grow); 11] = [
        ("paths", |s| s.paths.push(Default::default())),
        ("orientation_mu_r", |s| s.orientation_mu_r.push(0.0)),
        ("orientation_d_r", |s| s.orientation_d_r.push(0.0)),
        ("tau_n", |s| s.tau_n.push(0.0)),
        ("beliefs", |s| s.beliefs.push(0.0)),
        ("belief_rates", |s| s.belief_rates.push(0.0)),
        ("candidate", |s| s.candidate.push(false)),
        ("candidate_theta", |s| s.candidate_theta.push(0.0)),
        ("switching_force", |s| s.switching_force.push([0.0; 3])),
        ("force_mismatch", |s| s.force_mismatch.push(0.0)),
        ("tau_limit", |s| s.tau_limit.push(0.0)),
    ];
    for (name, grow) in cases {
        let mut bad = good.clone();
        grow(&mut bad.state.signals);
        let e = c.restore(&bad).expect_err(name);
        assert_eq!(invalid_field(e), format!("snapshot.signals.{name}"));
    }
    // The state's own per-path vectors.
    let mut bad = good.clone();
    bad.state.warm.push(None);
    assert_eq!(invalid_field(c.restore(&bad).expect_err("warm")), "snapshot.warm");
    let mut bad = good.clone();
    bad.state.xi_par_d.pop();
    assert_eq!(
        invalid_field(c.restore(&bad).expect_err("xi_par_d")),
        "snapshot.xi_par_d"
    );
}

#[test]
fn a_cloned_controller_and_a_restored_snapshot_continue_exactly_as_the_original() {
    let mut c =
        Controller::new(model(), Preset::PathSwitch.params(), two_lines(), Mode::PathSwitch).expect("controller");
    let input = |k: usize| ControllerInput {
        q: q_start() + V7::from_fn(|i, _| 1e-3 * ((k + i) as f64).sin()),
        qd: V7::from_fn(|i, _| 0.05 * ((k * (i + 1)) as f64 * 0.01).cos()),
        tau_ext: V7::from_fn(|i, _| 0.5 * i as f64),
    };
    for k in 0..200 {
        c.step(&input(k)).expect("step");
    }
    let mut twin = c.clone();
    let snap = c.snapshot();
    let mut restored =
        Controller::new(model(), Preset::PathSwitch.params(), two_lines(), Mode::PathSwitch).expect("controller");
    restored.restore(&snap).expect("restore");
    for k in 200..400 {
        let t = *c.step(&input(k)).expect("step");
        assert_eq!(*twin.step(&input(k)).expect("twin step"), t, "clone, step {k}");
        assert_eq!(
            *restored.step(&input(k)).expect("restored step"),
            t,
            "restored, step {k}"
        );
    }
}

#[test]
fn each_impedance_entry_is_checked_by_the_part_it_belongs_to() {
    // The Orientation Snap uses the rotational impedance only (entries 3..6): the teach-in
    // preset's zero translational masses pass, a zero rotational mass does not, down to the
    // first rotational entry.
    let teach = Preset::TeachIn.params();
    assert!(teach.impedance.mass[..3].iter().all(|m| *m == 0.0));
    assert!(Controller::new(model(), teach, vec![], Mode::OrientationSnap).is_ok());
    let mut p = teach;
    p.impedance.mass[3] = 0.0;
    let e = Controller::new(model(), p, vec![], Mode::OrientationSnap).expect_err("zero rotational mass");
    assert_eq!(invalid_field(e), "impedance.mass[3]");
    // A vector with no finite entry at all is refused as non-finite.
    let mut p = Preset::SnapIn.params();
    p.impedance.damping = [f64::NAN; 6];
    let e = err(Controller::new(model(), p, vec![a_line()], Mode::SnapIn));
    assert!(e.contains("impedance.damping"), "{e}");
}

/// A Snap-In controller on one line with the Snap-In preset changed by `f`.
fn snap_in_with(f: &dyn Fn(&mut ControllerParams)) -> Result<Controller<7>, ControlError> {
    let mut p = Preset::SnapIn.params();
    f(&mut p);
    Controller::new(model(), p, vec![a_line()], Mode::SnapIn)
}

#[test]
fn nullspace_gains_may_be_zero_and_the_barrier_fraction_lies_strictly_between_0_and_one_half() {
    let with = snap_in_with;
    // Zero gains switch a term off.
    assert!(with(&|p| p.nullspace.k_pd = 0.0).is_ok());
    assert!(with(&|p| p.nullspace.k_barrier = 0.0).is_ok());
    assert!(with(&|p| p.nullspace.damping = 0.0).is_ok());
    let e = with(&|p| p.nullspace.k_pd = -1.0).expect_err("negative gain");
    assert_eq!(invalid_field(e), "nullspace.k_pd");
    for fraction in [0.0, 0.5, 0.6, -0.1] {
        let e = with(&|p| p.nullspace.barrier_fraction = fraction).expect_err("fraction outside (0, 0.5)");
        assert_eq!(invalid_field(e), "nullspace.barrier_fraction", "{fraction}");
    }
    assert!(with(&|p| p.nullspace.barrier_fraction = 0.49).is_ok());
}

#[test]
fn every_mode_s_parameters_are_refused_outside_their_range_naming_the_field() {
    let refused = |f: &dyn Fn(&mut ControllerParams), field: &str| {
        let e = snap_in_with(f).expect_err(field);
        assert_eq!(invalid_field(e), field);
    };
    // The damped pseudoinverse's threshold and damping: > 0.
    refused(&|p| p.pseudoinverse.lambda_max = 0.0, "pseudoinverse.lambda_max");
    refused(
        &|p| p.pseudoinverse.manipulability_threshold = -1e-3,
        "pseudoinverse.manipulability_threshold",
    );
    // Gravity compensation's dampings: >= 0.
    assert!(snap_in_with(&|p| p.gravity_comp.damping_joint = 0.0).is_ok());
    refused(&|p| p.gravity_comp.damping_t = -1.0, "gravity_comp.d_t");
    // The sample time: 0 < dt <= 0.1 s.
    assert!(snap_in_with(&|p| p.sample_time = 0.1).is_ok());
    refused(&|p| p.sample_time = 0.0, "sample_time");
    refused(&|p| p.sample_time = 0.2, "sample_time");
    // The observer's threshold and deadband: >= 0 N, each named; a low-pass corner > 0 Hz.
    assert!(snap_in_with(&|p| {
        p.observer.force_threshold = 0.0;
        p.observer.deadband = 0.0;
    })
    .is_ok());
    refused(&|p| p.observer.force_threshold = -1.0, "observer.force_threshold");
    refused(&|p| p.observer.deadband = -1.0, "observer.deadband");
    assert!(snap_in_with(&|p| p.observer.lowpass_hz = Some(10.0)).is_ok());
    refused(&|p| p.observer.lowpass_hz = Some(0.0), "observer.lowpass_hz");
}
