//! Every scenario of `scenarios/` (the thesis experiments and the regression scenarios) runs
//! and every expectation in it holds.

mod common;

use common::*;

fn check(rel: &str) {
    check_with(rel, &[]);
}

fn check_with(rel: &str, overrides: &[&str]) {
    let out = tempfile::tempdir().expect("tempdir");
    let report = run_file_with(&scenario(rel), out.path(), overrides);
    if let Some(e) = &report.error {
        panic!("{rel}: {e}");
    }
    assert!(
        report.summary.expectations.failed == 0,
        "{rel}: failed expectations:\n{}",
        report.summary.expectations.messages.join("\n")
    );
    assert!(report.summary.expectations.passed > 0, "{rel} states no expectation");
    assert_eq!(report.exit_code(), 0);
}

macro_rules! scenarios {
    ($($name:ident => $file:literal),* $(,)?) => {
        $(#[test] fn $name() { check($file); })*
        const ALL: &[&str] = &[$($file),*];
    };
}

scenarios! {
    teach_in => "scenarios/teach_in.rhai",
    snap_in_drilling => "scenarios/snap_in_drilling.rhai",
    path_switch_drilling => "scenarios/path_switch_drilling.rhai",
    regression_snap_in => "scenarios/regression/snap_in.rhai",
    regression_snap_out_translation => "scenarios/regression/snap_out_translation.rhai",
    regression_snap_out_rotation => "scenarios/regression/snap_out_rotation.rhai",
    regression_orientation_snap => "scenarios/regression/orientation_snap.rhai",
    regression_switch => "scenarios/regression/switch.rhai",
    regression_no_switch_weak_push => "scenarios/regression/no_switch_weak_push.rhai",
    regression_no_switch_nothing => "scenarios/regression/no_switch_nothing.rhai",
    regression_no_switch_drill_vibration => "scenarios/regression/no_switch_drill_vibration.rhai",
    regression_joint_limit_approach => "scenarios/regression/joint_limit_approach.rhai",
    regression_near_singular => "scenarios/regression/near_singular.rhai",
    regression_model_mismatch => "scenarios/regression/model_mismatch.rhai",
    regression_mode_changes => "scenarios/regression/mode_changes.rhai",
    regression_payload_mass => "scenarios/regression/payload_mass.rhai",
    regression_payload_cog => "scenarios/regression/payload_cog.rhai",
}

/// The model-error scenarios with identification first (`identify=true` sets
/// `payload_identification`): each asserts the thesis's bounds then, and the error without.
#[test]
fn regression_model_mismatch_identified() {
    check_with("scenarios/regression/model_mismatch.rhai", &["identify=true"]);
}

#[test]
fn regression_payload_mass_identified() {
    check_with("scenarios/regression/payload_mass.rhai", &["identify=true"]);
}

#[test]
fn regression_payload_cog_identified() {
    check_with("scenarios/regression/payload_cog.rhai", &["identify=true"]);
}

/// Both drilling experiments on Drake's inertias with the controller on the nominal ones pass
/// every expectation of the thesis's figures once the gravity model and load data are
/// identified (without, they miss the rotation bound 0.01 on every hole).
#[test]
fn path_switch_drilling_on_the_other_inertia_set_identified() {
    check_with(
        "scenarios/path_switch_drilling.rhai",
        &["plant_inertia=drake_menagerie", "payload_identification=true"],
    );
}

#[test]
fn snap_in_drilling_on_the_other_inertia_set_identified() {
    check_with(
        "scenarios/snap_in_drilling.rhai",
        &["plant_inertia=drake_menagerie", "payload_identification=true"],
    );
}

/// The drilling experiments with the measured external torque fed back (passive feedback,
/// `control::feedback`): every expectation of the thesis's figures holds as without it,
/// drill contact and breakthrough included (the torque-step expectation is 2 Nm).
#[test]
fn path_switch_drilling_with_tau_ext_feedback() {
    check_with("scenarios/path_switch_drilling.rhai", &["tau_ext_feedback=true"]);
}

#[test]
fn snap_in_drilling_with_tau_ext_feedback() {
    check_with("scenarios/snap_in_drilling.rhai", &["tau_ext_feedback=true"]);
}

#[test]
fn every_scenario_file_is_run_by_a_test() {
    for dir in ["scenarios", "scenarios/regression"] {
        for e in std::fs::read_dir(repo().join(dir)).expect("scenarios dir") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "rhai") {
                let rel = format!("{dir}/{}", p.file_name().expect("name").to_string_lossy());
                assert!(ALL.contains(&rel.as_str()), "{rel} is not in the scenario tests");
            }
        }
    }
}

#[test]
fn the_teach_in_writes_tasks_the_drilling_scenarios_can_load() {
    let out = tempfile::tempdir().expect("tempdir");
    let report = run_file(&scenario("scenarios/teach_in.rhai"), out.path());
    assert_eq!(report.exit_code(), 0, "{:?}", report.summary.expectations.messages);
    let tasks = out.path().join("taught_tasks.json");
    let paths =
        pathsnap_control::TaskFile::parse(&std::fs::read_to_string(&tasks).expect("tasks")).expect("valid tasks JSON");
    assert_eq!(paths.len(), 3);
    // Each taught path runs along its drill axis through the taught point, 10 cm long.
    for (p, t) in paths.iter().zip(&report.summary.taught_paths) {
        assert!((p.length() - 0.10).abs() < 1e-9);
        let tip = nalgebra::Vector3::from(t.pos);
        assert!((p.sample(0.06).pos - tip).norm() < 1e-9);
    }
}
