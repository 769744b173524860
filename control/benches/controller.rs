//! Controller step cost: `controller_gravity_comp`, `controller_one_path`,
//! `controller_snap_in_3`, `controller_snap_in_20`, `controller_orientation_snap_56`,
//! `controller_spline_hairpin`, `spline_projection_hairpin` (the projection (3.8) alone),
//! `path_switch_following`, `path_switch_accumulating`, `path_switch_transition`, and the
//! one-off `path_switch_planning`. Each step includes the dynamics bundle (FK, J, Jdot qdot,
//! M, C, g), the pseudoinverse and the momentum observer once.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SVector, Vector3};
use pathsnap_control::path::{OrientationSpec, PathSpec, Waypoint};
use pathsnap_control::*;
use pathsnap_models::{iiwa14, Data, InertiaSet, ToolKind};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let q = SVector::<f64, 7>::from([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]);
    let qd = SVector::<f64, 7>::from([0.02, -0.01, 0.03, 0.02, -0.01, 0.02, 0.01]);
    let mut d = Data::new(&model);
    pathsnap_models::forward_kinematics(&model, &mut d, &q);
    let rot = pathsnap_control::rotation::quat_from_matrix(&d.tcp_rot);
    let p = d.tcp_pos;
    let axis = rot * Vector3::z();
    let lines = |n: usize| -> Vec<Path> {
        (0..n)
            .map(|k| {
                let off = Vector3::new(0.0, 0.01 + 0.15 * k as f64, 0.0);
                Path::line(&format!("p{k}"), p + off - 0.1 * axis, p + off + 0.1 * axis, rot).expect("line")
            })
            .collect()
    };
    let input = ControllerInput {
        q,
        qd,
        tau_ext: SVector::zeros(),
    };
    let cases: [(&str, Preset, Vec<Path>, Mode); 5] = [
        (
            "controller_gravity_comp",
            Preset::SnapIn,
            lines(1),
            Mode::GravityCompensation,
        ),
        (
            "controller_one_path",
            Preset::SnapIn,
            lines(1),
            Mode::PathFollowing { path: 0 },
        ),
        ("controller_snap_in_3", Preset::SnapIn, lines(3), Mode::SnapIn),
        ("controller_snap_in_20", Preset::SnapIn, lines(20), Mode::SnapIn),
        (
            "controller_orientation_snap_56",
            Preset::TeachIn,
            vec![],
            Mode::OrientationSnap,
        ),
    ];
    for (name, preset, paths, mode) in cases {
        let mut ctrl = Controller::new(model.clone(), preset.params(), paths, mode).expect("controller");
        c.bench_function(name, |b| {
            b.iter(|| black_box(ctrl.step(black_box(&input)).map(|t| t[0]).unwrap_or(0.0)))
        });
    }
    // A hairpin spline through the TCP whose legs are 3 cm apart (closer than the 4 cm tube):
    // the projection's global search has the other leg to rule out at every step.
    let side = rot * Vector3::y();
    let hairpin = Path::new(PathSpec::Spline {
        name: "hairpin".into(),
        waypoints: [
            (-0.1, 0.0),
            (0.0, 0.0),
            (0.1, 0.0),
            (0.13, 0.015),
            (0.1, 0.03),
            (0.0, 0.03),
            (-0.1, 0.03),
        ]
        .iter()
        .map(|(a, s)| Waypoint {
            pos: (p + *a * axis + *s * side).into(),
            orientation: OrientationSpec::from_quat(&rot),
        })
        .collect(),
        closed: false,
    })
    .expect("hairpin");
    let y = p + 0.005 * side;
    let warm = hairpin.project(&y, None).theta;
    c.bench_function("spline_projection_hairpin", |b| {
        b.iter(|| black_box(hairpin.project(black_box(&y), Some(black_box(warm))).theta))
    });
    let mut ctrl = Controller::new(
        model.clone(),
        Preset::SnapIn.params(),
        vec![hairpin],
        Mode::PathFollowing { path: 0 },
    )
    .expect("controller");
    c.bench_function("controller_spline_hairpin", |b| {
        b.iter(|| black_box(ctrl.step(black_box(&input)).map(|t| t[0]).unwrap_or(0.0)))
    });
}

/// Path Switch on three parallel lines (0.3 m apart), in closed loop with the plant to reach
/// the states to measure.
fn path_switch(c: &mut Criterion) {
    use pathsnap_plant::{Plant, PlantConfig, PlantInput, PlantState};
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let q0 = SVector::<f64, 7>::from([5.7, 10.8, 0.5, -71.3, -5.5, 53.2, 7.6].map(f64::to_radians));
    let mut d = Data::new(&model);
    pathsnap_models::forward_kinematics(&model, &mut d, &q0);
    let rot = pathsnap_control::rotation::quat_from_matrix(&d.tcp_rot);
    let (y, axis, side) = (d.tcp_pos, rot * Vector3::z(), rot * Vector3::y());
    let line =
        |n: &str, off: Vector3<f64>| Path::line(n, y + off - 0.05 * axis, y + off + 0.1 * axis, rot).expect("line");
    let paths = vec![
        line("here", Vector3::zeros()),
        line("side", 0.3 * side),
        line("other", -0.35 * side),
    ];
    let params = ControllerParams {
        tau_ext_feedback: true,
        ..Preset::PathSwitch.params()
    };
    let mut ctrl = Controller::new(model.clone(), params, paths, Mode::PathSwitch).expect("controller");
    let mut plant = Plant::new(model, PlantConfig::default(), PlantState::at_rest(q0)).expect("plant");
    let step = |ctrl: &mut Controller<7>, plant: &mut Plant<7>, f: f64| {
        let o = *plant.output();
        let tau = *ctrl
            .step(&ControllerInput {
                q: o.q,
                qd: o.qd,
                tau_ext: o.tau_ext,
            })
            .expect("step");
        let w = side * f;
        plant
            .step(
                1e-3,
                &PlantInput {
                    tau,
                    tcp_wrench: nalgebra::Vector6::new(w.x, w.y, w.z, 0.0, 0.0, 0.0),
                    ..PlantInput::default()
                },
            )
            .expect("plant");
        o
    };
    for _ in 0..500 {
        step(&mut ctrl, &mut plant, 0.0);
    }
    let o = *plant.output();
    let still = ControllerInput {
        q: o.q,
        qd: o.qd,
        tau_ext: o.tau_ext,
    };
    let mut following = ctrl.clone();
    c.bench_function("path_switch_following", |b| {
        b.iter(|| black_box(following.step(black_box(&still)).map(|t| t[0]).unwrap_or(0.0)))
    });
    // Pushing at 30 N: a valid force, candidates searched, beliefs updated (no switch below 40 N).
    for _ in 0..300 {
        step(&mut ctrl, &mut plant, 30.0);
    }
    let pushed = step(&mut ctrl, &mut plant, 30.0);
    assert!(ctrl.signals().f_est_valid && ctrl.signals().candidate.iter().any(|x| *x));
    let input = ControllerInput {
        q: pushed.q,
        qd: pushed.qd,
        tau_ext: pushed.tau_ext,
    };
    bench_step_of(c, "path_switch_accumulating", &ctrl, &input);
    // Push at 60 N until the transition starts.
    while !ctrl.signals().in_transition {
        step(&mut ctrl, &mut plant, 60.0);
    }
    let o = step(&mut ctrl, &mut plant, 60.0);
    let input = ControllerInput {
        q: o.q,
        qd: o.qd,
        tau_ext: o.tau_ext,
    };
    bench_step_of(c, "path_switch_transition", &ctrl, &input);
    // The one-off planning: both boundaries (with the jerk matching), the reachability check
    // and the polynomial.
    let st = *following.path_state(0).expect("state");
    let p = *following.params();
    let dd = following.data().clone();
    let (yy, yd) = (dd.tcp_pos, dd.tcp_twist.fixed_rows::<3>(0).into_owned());
    let om = dd.tcp_twist.fixed_rows::<3>(3).into_owned();
    let qt = pathsnap_control::rotation::quat_from_matrix(&dd.tcp_rot);
    let target = following.paths()[1].clone();
    let here = following.paths()[0].clone();
    let model = following.model().clone();
    let mut scratch = Data::new(&model);
    let z = Vector3::zeros();
    c.bench_function("path_switch_planning", |b| {
        b.iter(|| {
            let start = pathsnap_control::boundary::start_boundary(
                &here,
                &st,
                &p,
                &yy,
                &yd,
                &qt,
                &om,
                &nalgebra::Vector6::zeros(),
                &z,
                &z,
                None,
            );
            let end = pathsnap_control::boundary::end_boundary(&target, 0.05, &p);
            let ok = pathsnap_control::reachability::reachable(&model, &mut scratch, &o.q, &end.pos, &end.rot);
            let traj = pathsnap_control::transition::Transition::plan(0.0, 5.0, &start, &end, p.switch.shape);
            black_box((ok, traj.a_t[3]))
        })
    });
}

criterion_group! {
    name = controller;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench, path_switch
}
criterion_main!(controller);

/// Times one step of a clone of `ctrl` at `input` (the state the step changes is set up
/// again for each; the clone and its drop are not timed).
fn bench_step_of(c: &mut Criterion, name: &str, ctrl: &Controller<7>, input: &ControllerInput<7>) {
    c.bench_function(name, |b| {
        b.iter_batched(
            || ctrl.clone(),
            |mut k| {
                let r = k.step(black_box(input)).map(|t| t[0]).unwrap_or(0.0);
                (k, r)
            },
            criterion::BatchSize::SmallInput,
        )
    });
}
