//! The native Path Switch drilling scenario replayed through the FMUs: the compiled
//! `libpathsnap_fmus.so` (dlopen) serving a controller and a plant instance, configured like
//! the scenario's cell ([`pathsnap_fmus::replay`]) and fed, step by step, the operator + drill
//! wrench recorded from the native run, must reproduce the native TCP trajectory to 1e-9 m at
//! every one of its ~61 000 steps (the tolerance; the coupling is the cell's own, so
//! the two are in fact bit-identical, which is asserted too).

mod support;

use std::path::PathBuf;

use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::controller::TICK;
use pathsnap_fmus::replay::{record, Recording};
use pathsnap_fmus::{ControllerFmu, PlantFmu};
use support::{Instance, Library, OK};

fn vr(spec: &ModelSpec, name: &str) -> u32 {
    spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
}

fn arr(spec: &ModelSpec, name: &str, n: usize) -> Vec<u32> {
    (1..=n).map(|i| vr(spec, &format!("{name}[{i}]"))).collect()
}

fn scenario() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/path_switch_drilling.rhai");
    p.canonicalize().unwrap_or(p)
}

/// The FMU pair configured from the recording's setup, run over the recorded wrench; returns
/// the TCP pose (position, quaternion) at every communication point `0..=steps`.
fn replay(rec: &Recording) -> Vec<[f64; 7]> {
    let lib = Library::load();
    let cs = ModelSpec::of::<ControllerFmu>().expect("controller spec");
    let ps = ModelSpec::of::<PlantFmu>().expect("plant spec");
    let s = &rec.setup;
    let ctrl = Instance::new(&lib, cs.guid(), false);
    let plant = Instance::new(&lib, ps.guid(), false);
    assert_eq!(plant.set_reals(&arr(&ps, "q0", 7), &s.q0), OK);
    assert_eq!(plant.set_string(vr(&ps, "inertia_set"), &s.plant_inertia_set), OK);
    assert_eq!(plant.set_string(vr(&ps, "tool"), &s.tool), OK);
    for (name, value) in [
        ("tasks", &s.tasks),
        ("preset", &s.preset),
        ("inertia_set", &s.controller_inertia_set),
        ("tool", &s.tool),
    ] {
        assert_eq!(ctrl.set_string(vr(&cs, name), value), OK, "{name}");
    }
    assert_eq!(ctrl.set_bool(vr(&cs, "tau_ext_feedback"), s.tau_ext_feedback), OK);
    assert_eq!(ctrl.set_bool(vr(&cs, "torque_saturation"), s.torque_saturation), OK);
    let (mode_vr, follow_vr) = (vr(&cs, "mode"), vr(&cs, "follow_path"));
    assert_eq!(ctrl.set_integer(mode_vr, s.mode), OK);
    assert_eq!(ctrl.set_integer(follow_vr, s.follow_path), OK);
    for f in [&ctrl, &plant] {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    }
    let exchange: Vec<(Vec<u32>, Vec<u32>)> = ["q", "dq", "tau_ext"]
        .iter()
        .map(|n| (arr(&ps, n, 7), arr(&cs, n, 7)))
        .collect();
    let (tau_c, tau_p, f_ext) = (arr(&cs, "tau", 7), arr(&ps, "tau", 7), arr(&ps, "f_ext", 6));
    let tcp_vrs = [arr(&ps, "tcp_pos", 3), arr(&ps, "tcp_quat", 4)].concat();
    let plant_to_controller = || {
        for (p, c) in &exchange {
            assert_eq!(ctrl.set_reals(c, &plant.get_reals(p)), OK);
        }
    };
    let tcp = || -> [f64; 7] { plant.get_reals(&tcp_vrs).try_into().expect("7 values") };
    // The initial outputs, as a master exchanges them before the first step.
    plant_to_controller();
    assert_eq!(plant.set_reals(&tau_p, &ctrl.get_reals(&tau_c)), OK);
    let mut out = vec![tcp()];
    let (mut mode, mut follow) = (s.mode, s.follow_path);
    for (k, step) in rec.steps.iter().enumerate() {
        let t = Recording::time(k);
        // follow_path first (it only acts in path following, which the recording keeps it
        // constant outside of), then mode.
        if step.follow_path != follow {
            follow = step.follow_path;
            assert_eq!(ctrl.set_integer(follow_vr, follow), OK, "{}", ctrl.log.dump());
        }
        if step.mode != mode {
            mode = step.mode;
            assert_eq!(ctrl.set_integer(mode_vr, mode), OK, "{}", ctrl.log.dump());
        }
        assert_eq!(ctrl.do_step(t, TICK), OK, "controller at t = {t}:\n{}", ctrl.log.dump());
        assert_eq!(plant.set_reals(&tau_p, &ctrl.get_reals(&tau_c)), OK);
        assert_eq!(plant.set_reals(&f_ext, &step.wrench), OK);
        assert_eq!(plant.do_step(t, TICK), OK, "plant at t = {t}:\n{}", plant.log.dump());
        plant_to_controller();
        out.push(tcp());
    }
    out
}

#[test]
fn the_fmu_pair_fed_the_recorded_wrench_reproduces_the_native_path_switch_run() {
    let rec = record(&scenario(), "", 0).expect("the default scenario records");
    let r = &rec.report.summary;
    assert_eq!(
        r.expectations.failed, 0,
        "the native run passes: {:?}",
        r.expectations.messages
    );
    let n = rec.steps.len();
    assert!(n > 50_000, "the whole experiment: {n} steps");
    assert!(
        rec.steps.iter().all(|s| s.mode == 3),
        "Path Switch throughout (the FMU pair is fed the mode anyway)"
    );
    let peak_force = rec
        .steps
        .iter()
        .map(|s| s.wrench[..3].iter().map(|f| f * f).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    assert!(
        peak_force > 30.0,
        "the recorded wrench carries the pushes and the drilling: {peak_force} N"
    );

    let fmu = replay(&rec);
    assert_eq!(fmu.len(), n + 1);
    let (mut worst_pos, mut worst_quat, mut at) = (0.0f64, 0.0f64, 0);
    for (k, f) in fmu.iter().enumerate() {
        let (p, q) = rec.tcp(k);
        let dp = (0..3).map(|i| (f[i] - p[i]).abs()).fold(0.0, f64::max);
        let dq = (0..4).map(|i| (f[3 + i] - q[i]).abs()).fold(0.0, f64::max);
        // Finite and `dp <= tol` (a NaN fails the comparison).
        assert!(
            f.iter().all(|x| x.is_finite()) && dp <= 1e-9,
            "TCP deviates by {dp:e} m at t = {} s",
            Recording::time(k)
        );
        if dp > worst_pos {
            (worst_pos, at) = (dp, k);
        }
        worst_quat = worst_quat.max(dq);
    }
    let travelled: f64 = (1..=n)
        .map(|k| {
            let (a, b) = (rec.tcp(k - 1).0, rec.tcp(k).0);
            (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt()
        })
        .sum();
    eprintln!(
        "{} replayed through pathsnap_controller + pathsnap_plant over dlopen: {n} steps ({:.1} s), TCP path \
         {travelled:.2} m, peak wrench {peak_force:.1} N; max |TCP_fmu - TCP_native| = {worst_pos:e} m (step {at}), \
         quaternion {worst_quat:e}",
        rec.setup.scenario,
        n as f64 * TICK
    );
    assert!(travelled > 0.5, "the TCP moved through the cell: {travelled} m");
    assert_eq!(
        max_position_deviation(&rec, &fmu),
        0.0,
        "the coupling is the cell's own: expected bit-identical poses"
    );
}

/// 0 when the FMU pair's TCP poses equal the recording bit for bit; else the largest
/// deviation (at least the smallest positive double, also for a -0.0 vs 0.0 difference).
/// Any non-finite output fails.
fn max_position_deviation(rec: &Recording, fmu: &[[f64; 7]]) -> f64 {
    let mut worst = 0.0f64;
    for (k, f) in fmu.iter().enumerate() {
        let (p, q) = rec.tcp(k);
        for (a, b) in f.iter().zip(p.iter().chain(&q)) {
            assert!(a.is_finite(), "non-finite FMU output at step {k}");
            if a.to_bits() != b.to_bits() {
                worst = worst.max((a - b).abs()).max(f64::MIN_POSITIVE);
            }
        }
    }
    worst
}

#[test]
fn mode_changes_are_replayed_too() {
    let dir = std::env::temp_dir().join(format!("pathsnap-replay-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("modes.rhai");
    // Every mode the snap_in preset allows, path following on two paths, with the operator
    // guiding the drill while the mode changes under it.
    std::fs::write(
        &file,
        "mode(\"path_following\", 1);\nstart_before_hole(2);\nrun(0.3);\ngrab();\n\
         move_tip_to([0.50, 0.05, 0.45], 2.0);\nrun(0.4);\nmode(\"snap_in\");\nrun(0.4);\n\
         mode(\"gravity_compensation\");\nrun(0.4);\nmode(\"path_following\", 0);\nrun(0.4);\n\
         mode(\"path_following\", 1);\nrun(0.4);\nmode(\"orientation_snap\");\nrun(0.4);\n\
         release();\nrun(0.3);\n",
    )
    .expect("write");
    let rec = record(&file, "", 0).expect("records");
    let mut changes: Vec<(i32, i32)> = rec.steps.iter().map(|s| (s.mode, s.follow_path)).collect();
    changes.dedup();
    assert_eq!(
        changes,
        vec![(4, 2), (1, 2), (0, 2), (4, 1), (4, 2), (2, 2)],
        "follow_path is kept outside path following"
    );
    let fmu = replay(&rec);
    let worst = max_position_deviation(&rec, &fmu);
    eprintln!(
        "{} steps, mode changes {changes:?}: max TCP deviation {worst:e} m",
        rec.steps.len()
    );
    assert_eq!(worst, 0.0, "bit-identical through every mode change");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_the_fmu_pair_cannot_express_is_refused_with_the_reason() {
    // A plant configured away from the plant FMU's defaults: refused at the first step.
    let e = record(&scenario(), "plant.integrator=semi_implicit_euler", 0)
        .expect_err("not the FMU's plant")
        .to_string();
    assert!(
        e.contains("configures the plant") && e.contains("semi_implicit_euler"),
        "{e}"
    );
    // Controller parameters changed while running.
    let dir = std::env::temp_dir().join(format!("pathsnap-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("retune.rhai");
    std::fs::write(
        &file,
        "mode(\"path_switch\", \"path_switch\");\nstart_before_hole(1);\nrun(0.01);\n\
         set_param(\"switch.b_th\", 0.7);\nrun(0.01);\n",
    )
    .expect("write");
    let e = record(&file, "", 0).expect_err("parameters change").to_string();
    assert!(e.contains("changes controller parameters at t = 0.010 s"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
