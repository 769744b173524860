//! The cell's own bookkeeping, checked by brute force from outside: the statistics of
//! `summary.json` against the signals read after every step, the drilling task's outcome, and
//! the recording's edge cases (empty, interrupted and panicking runs still leave a readable
//! MCAP holding every step simulated).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pathsnap_control::Mode;
use pathsnap_sim::recording::RecordOptions;
use pathsnap_sim::{Cell, CellConfig, DrillStage, DrillTaskParams, PushParams, SimError};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cell_run").join(name);
    std::fs::create_dir_all(&dir).expect("output directory");
    dir
}

/// Messages per topic of an MCAP file, read with the `mcap` crate (every JSON message parsed).
fn topics(path: &Path) -> BTreeMap<String, u64> {
    let data = std::fs::read(path).expect("mcap file");
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&data).expect("mcap header") {
        let m = m.expect("a complete message");
        if m.channel.message_encoding == "json" {
            serde_json::from_slice::<serde_json::Value>(&m.data).expect("JSON message");
        }
        *out.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    out
}

/// The reference cell following hole 1, the operator pushing the drill across the path.
fn following_cell(seed: u64) -> Cell {
    let config = CellConfig {
        mode: Mode::PathFollowing { path: 0 },
        seed,
        ..CellConfig::default()
    };
    let mut cell = Cell::new(config).expect("reference cell");
    let t = cell.t();
    let tcp = cell.tcp();
    cell.operator_mut().grab(t, &tcp).expect("grab");
    let id = cell
        .operator_mut()
        .add_profile(
            0.0,
            nalgebra::Vector6::new(0.0, 15.0, 0.0, 0.0, 0.0, 0.0),
            pathsnap_sim::ProfileFrame::World,
            0.2,
            0.3,
            0.2,
            0.0,
        )
        .expect("profile");
    assert!(id > 0);
    cell
}

#[test]
fn summary_statistics_match_the_signals_of_every_step() {
    let mut cell = following_cell(3);
    let steps = 1000;
    let (mut margin, mut e_t, mut e_r, mut f_op, mut tau_step) = (f64::INFINITY, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut last_tau: Option<nalgebra::SVector<f64, 7>> = None;
    for _ in 0..steps {
        // The cell measures the joint margin at the start of each step.
        margin = margin.min(cell.joint_margin());
        cell.step().expect("step");
        let p = cell.controller().signals().paths[0];
        e_t = e_t.max(p.xi[1].hypot(p.xi[2]));
        e_r = e_r.max(p.d_r);
        f_op = f_op.max(cell.operator_wrench().total.fixed_rows::<3>(0).norm());
        let tau = *cell.controller().tau();
        if let Some(l) = last_tau {
            tau_step = tau_step.max((tau - l).abs().max());
        }
        last_tau = Some(tau);
    }
    let s = cell.summary();
    assert_eq!(s.steps, steps);
    assert!((s.sim_time_s - steps as f64 * 1e-3).abs() < 1e-9, "{}", s.sim_time_s);
    // Path following on hole 1: hole 1 active at every step, the others never.
    assert!(
        (s.paths[0].active_time_s - 1.0).abs() < 1e-9,
        "{}",
        s.paths[0].active_time_s
    );
    assert_eq!(s.paths[1].active_time_s, 0.0);
    assert_eq!(s.paths[2].active_time_s, 0.0);
    // No drilling: the reported errors are those while active, equal to the brute-force maxima.
    assert_eq!(s.paths[0].drilling_time_s, 0.0);
    assert_eq!(s.paths[0].max_transversal_error_active_m, e_t);
    assert_eq!(s.paths[0].max_transversal_error_m, e_t);
    assert_eq!(s.paths[0].max_rotation_error_active, e_r);
    // The push moved the TCP off the path by more than a tenth of a millimetre.
    assert!(e_t > 1e-4, "transversal error {e_t} m");
    assert_eq!(s.max_operator_force_n, f_op);
    assert!(f_op > 10.0, "operator force {f_op} N");
    assert_eq!(s.max_torque_step_nm, tau_step);
    assert!((s.min_joint_margin_deg - margin.to_degrees()).abs() < 1e-12);
    assert!(s.switches.is_empty() && s.snaps.is_empty() && s.holes_drilled == 0);
}

#[test]
fn drilling_the_hole_ahead_goes_through_panel_1_and_counts_on_hole_1() {
    let mut cell = following_cell(5);
    cell.operator_mut().release_all_profiles(0.0);
    cell.start_drilling(DrillTaskParams::default()).expect("a panel ahead");
    // One drilling operation at a time.
    let err = cell.start_drilling(DrillTaskParams::default()).unwrap_err().to_string();
    assert!(err.contains("one at a time"), "{err}");
    let mut through = None;
    for _ in 0..60_000 {
        cell.step().expect("step");
        if let Some(DrillStage::Done { through: t }) = cell.drill_task().map(|d| d.stage) {
            through = Some(t);
            break;
        }
    }
    assert_eq!(through, Some(true), "drilling finished through the panel");
    let task = cell.drill_task().expect("task");
    assert_eq!(task.panel, 0);
    assert_eq!(task.path, Some(0));
    assert!(task.breakthrough_at.is_some_and(|t| t > task.started));
    assert_eq!(cell.holes_drilled(), 1);
    assert_eq!(cell.drill().holes(0).len(), 1);
    let s = cell.summary();
    assert_eq!(s.paths[0].holes_drilled, 1);
    assert!(s.paths[0].drilling_time_s > 0.0);
    // While drilling, the errors reported are those of the drilling time, within those active.
    assert!(s.paths[0].max_transversal_error_m <= s.paths[0].max_transversal_error_active_m);
    assert!(s.max_drill_force_n > 1.0, "drill force {} N", s.max_drill_force_n);
    assert!(cell
        .events()
        .iter()
        .any(|e| e.message.starts_with("breakthrough: panel 1")));
}

#[test]
fn a_push_toward_a_path_that_does_not_exist_names_the_range() {
    let mut cell = following_cell(1);
    let err = cell
        .start_push_toward(3, PushParams::default())
        .unwrap_err()
        .to_string();
    assert_eq!(err, "invalid push_toward.path: 3 (allowed: 0 ..= 2)");
    assert!(cell.push_task().is_none());
}

#[test]
fn an_empty_run_leaves_a_readable_recording_with_its_setup() {
    let path = out_dir("empty").join("run.mcap");
    let mut cell = following_cell(1);
    cell.record_to(&path, "empty", None, RecordOptions::default())
        .expect("record");
    let count = cell.finish_recording().expect("finish").expect("a recording");
    let t = topics(&path);
    assert_eq!(t.get("/setup"), Some(&1), "{t:?}");
    assert_eq!(t.get("/robot/joints"), None, "{t:?}");
    assert_eq!(t.values().sum::<u64>(), count);
    // Recording after the first step is refused.
    let mut cell = following_cell(1);
    cell.step().expect("step");
    let err = cell
        .record_to(&path, "late", None, RecordOptions::default())
        .unwrap_err();
    assert!(err.to_string().contains("before the first step"), "{err}");
}

#[test]
fn an_interrupted_run_keeps_every_step_before_the_interrupt() {
    let path = out_dir("interrupted").join("run.mcap");
    let mut cell = following_cell(2);
    let flag = Arc::new(AtomicBool::new(false));
    cell.set_interrupt(flag.clone());
    cell.record_to(&path, "interrupted", None, RecordOptions::default())
        .expect("record");
    for _ in 0..137 {
        cell.step().expect("step");
    }
    flag.store(true, Ordering::Relaxed);
    match cell.step() {
        Err(SimError::Interrupted { t }) => assert!((t - 0.137).abs() < 1e-9, "{t}"),
        other => panic!("expected an interrupt, got {other:?}"),
    }
    assert_eq!(cell.steps(), 137);
    // Dropped without finishing, as a run that ends in an error.
    drop(cell);
    let t = topics(&path);
    assert_eq!(t.get("/robot/joints"), Some(&137), "{t:?}");
    assert_eq!(t.get("/controller/state"), Some(&137), "{t:?}");
    // TF every 10th step: steps 0, 10, ..., 130.
    assert_eq!(t.get("/tf"), Some(&14), "{t:?}");
}

#[test]
fn a_run_that_panics_leaves_a_complete_recording() {
    let path = out_dir("panic").join("run.mcap");
    let p = path.clone();
    let result = std::panic::catch_unwind(move || {
        let mut cell = following_cell(4);
        cell.record_to(&p, "panics", None, RecordOptions::default())
            .expect("record");
        for k in 0..250 {
            if k == 123 {
                panic!("a failure in the middle of the run");
            }
            cell.step().expect("step");
        }
    });
    assert!(result.is_err());
    let t = topics(&path);
    assert_eq!(t.get("/robot/joints"), Some(&123), "{t:?}");
    assert_eq!(t.get("/wrenches"), Some(&123), "{t:?}");
}
