//! The step hook sees every control step, in order, and can stop the run.

mod common;

use std::cell::RefCell;
use std::rc::Rc;

use pathsnap_scripting::{RunOptions, Scenario};

#[test]
fn the_hook_sees_every_step_and_can_stop_the_run() {
    let path = common::scenario("scenarios/regression/snap_in.rhai");
    let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let out = tempfile::tempdir().expect("tmp");
    // Unhooked reference: how many steps the whole scenario takes.
    let full = common::run_file(&path, out.path());
    let seen = Rc::new(RefCell::new(Vec::new()));
    let s2 = seen.clone();
    let report = sc
        .run(RunOptions {
            out_dir: Some(out.path().to_path_buf()),
            record: false,
            step_hook: Some(Box::new(move |cell| {
                s2.borrow_mut().push((cell.steps(), cell.t()));
                true
            })),
            ..RunOptions::default()
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let seen = seen.borrow();
    assert_eq!(seen.len() as u64, full.summary.steps, "one call per step");
    assert!(
        seen.windows(2).all(|w| w[1].0 == w[0].0 + 1 && w[1].1 > w[0].1),
        "in order"
    );
    assert_eq!(report.summary.expectations.failed, 0);
    // Returning false stops the run as an interruption.
    let report = sc
        .run(RunOptions {
            out_dir: Some(out.path().to_path_buf()),
            record: false,
            step_hook: Some(Box::new(|cell| cell.steps() < 100)),
            ..RunOptions::default()
        })
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.summary.steps, 100);
    let e = report.error.expect("stopped");
    assert!(e.to_string().contains("stopped by the host"), "{e}");
}

#[test]
fn a_script_that_catches_the_stop_does_not_step_on() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("stubborn.rhai");
    std::fs::write(
        &path,
        "mode(\"path_switch\", \"path_switch\");\nstart_before_hole(1);\n\
         for i in 0..50 { try { run(1.0); } catch (e) { note(`caught: ${e}`); } }\n",
    )
    .expect("write");
    let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let calls = Rc::new(RefCell::new(0u64));
    let c2 = calls.clone();
    let report = sc
        .run(RunOptions {
            record: false,
            step_hook: Some(Box::new(move |cell| {
                *c2.borrow_mut() += 1;
                cell.steps() < 100
            })),
            ..RunOptions::default()
        })
        .unwrap_or_else(|e| panic!("{e}"));
    // The script caught the stop 50 times, but no further step was taken.
    assert_eq!(report.summary.steps, 100, "no step after the host stopped the run");
    assert_eq!(*calls.borrow(), 100);
    let e = report.error.expect("stopped");
    assert_eq!(e.kind, pathsnap_scripting::ErrorKind::Interrupted, "{e}");
}
