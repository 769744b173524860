//! The controller's gains by their FMU names (`k_t`, `k_r`, ..., the table
//! `pathsnap_control::gains::GAINS`) in `--set`, `set_param` and `param`: each sets exactly what
//! the controller FMU's setter (`Gain::set`) sets on the same parameters, and reads as the
//! largest of its entries.

use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

use pathsnap_control::gains::{gain, GAINS};
use pathsnap_control::ControllerParams;
use pathsnap_scripting::{Override, RunOptions, Scenario};

/// Runs `script` with `--set` `overrides` for its whole length; returns the controller's
/// parameters at its last step and the run's error, if any.
fn run(dir: &Path, script: &str, overrides: &[String]) -> (ControllerParams, Option<String>) {
    let path = dir.join("gains.rhai");
    std::fs::write(&path, script).expect("write");
    let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let last = Rc::new(RefCell::new(None));
    let seen = last.clone();
    let report = sc
        .run(RunOptions {
            out_dir: Some(dir.to_path_buf()),
            record: false,
            overrides: overrides
                .iter()
                .map(|o| Override::parse(o).unwrap_or_else(|e| panic!("{o}: {e}")))
                .collect(),
            step_hook: Some(Box::new(move |cell| {
                *seen.borrow_mut() = Some(*cell.controller().params());
                true
            })),
            ..RunOptions::default()
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let params = last.borrow().expect("at least one step");
    (params, report.error.map(|e| e.to_string()))
}

fn json(p: &ControllerParams) -> serde_json::Value {
    serde_json::to_value(p).expect("json")
}

const BASE: &str = "mode(\"snap_in\", \"snap_in\");\nrun(0.003);\n";

/// A value each gain can take in the Snap-In preset: 5 % above its value there (inside every
/// range and the Snap-In bound (4.20), which leaves more than 5 % margin in the preset), 5 %
/// below for the belief threshold (kept below 1), 1 for a gain that is 0 there (the stiffness
/// along the path, free in Snap-In).
fn new_value(name: &str, now: f64) -> f64 {
    if name == "switch_b_th" {
        now * 0.95
    } else if now == 0.0 {
        1.0
    } else {
        now * 1.05
    }
}

#[test]
fn set_by_gain_name_equals_the_fmu_setter_on_every_field() {
    let dir = tempfile::tempdir().expect("tmp");
    let (base, err) = run(dir.path(), BASE, &[]);
    assert_eq!(err, None);
    for g in &GAINS {
        let v = new_value(g.name, g.get(&base));
        let (got, err) = run(dir.path(), BASE, &[format!("{}={v:?}", g.name)]);
        assert_eq!(err, None, "--set {}={v}", g.name);
        let mut want = base;
        g.set(&mut want, v);
        assert_ne!(want, base, "{} changes", g.name);
        assert_eq!(json(&got), json(&want), "--set {}={v}", g.name);
        assert_eq!(got, want, "--set {}={v}", g.name);
        // The dotted paths the gain stands for, one by one, give the same parameters.
        let paths: Vec<String> = g.set_paths().iter().map(|p| format!("{p}={v:?}")).collect();
        let (by_paths, err) = run(dir.path(), BASE, &paths);
        assert_eq!(err, None, "{paths:?}");
        assert_eq!(by_paths, want, "{paths:?}");
    }
}

#[test]
fn set_param_by_gain_name_equals_the_fmu_setter_on_every_field() {
    let dir = tempfile::tempdir().expect("tmp");
    let (base, err) = run(dir.path(), BASE, &[]);
    assert_eq!(err, None);
    for g in &GAINS {
        let v = new_value(g.name, g.get(&base));
        // At run time: validated and applied by the cell as one change.
        let script = format!("{BASE}set_param({:?}, {v:?});\nrun(0.002);\n", g.name);
        let (got, err) = run(dir.path(), &script, &[]);
        assert_eq!(err, None, "{script}");
        let mut want = base;
        g.set(&mut want, v);
        assert_eq!(json(&got), json(&want), "{script}");
        assert_eq!(got, want, "{script}");
    }
}

#[test]
fn a_gain_reads_as_its_largest_entry_and_dotted_paths_still_set_one_entry() {
    let dir = tempfile::tempdir().expect("tmp");
    let (base, _) = run(dir.path(), BASE, &[]);
    let k = base.impedance.stiffness[1];
    // One entry alone: the other keeps its value; `k_t` reads as the larger of the two, which
    // is what the controller takes (`Impedance::k_transversal`).
    let script = format!(
        "{BASE}set_param(\"impedance.stiffness[2]\", {:?});\nrun(0.002);\n\
         if param(\"k_t\") != {:?} {{ throw `k_t reads ${{param(\"k_t\")}}`; }}\n\
         if param(\"params.k_t\") != {:?} {{ throw \"params.k_t\"; }}\n",
        k * 1.05,
        k * 1.05,
        k * 1.05
    );
    let (got, err) = run(dir.path(), &script, &[]);
    assert_eq!(err, None);
    assert_eq!(got.impedance.stiffness[1], k);
    assert_eq!(got.impedance.stiffness[2], k * 1.05);
    let g = gain("k_t").expect("k_t");
    assert_eq!(g.get(&got), got.impedance.k_transversal());
    // `configure` (cell setup) takes the gains' names too.
    let script = format!(
        "mode(\"snap_in\", \"snap_in\");\nconfigure(\"d_t\", {:?});\nrun(0.003);\n",
        base.impedance.damping[1] * 1.05
    );
    let (got, err) = run(dir.path(), &script, &[]);
    assert_eq!(err, None);
    let mut want = base;
    gain("d_t")
        .expect("d_t")
        .set(&mut want, base.impedance.damping[1] * 1.05);
    assert_ne!(want, base);
    assert_eq!(got, want);
}

#[test]
fn an_unknown_gain_name_is_refused_with_the_list_of_gains() {
    let dir = tempfile::tempdir().expect("tmp");
    let script = format!("{BASE}set_param(\"k_q\", 800.0);\nrun(0.002);\n");
    let (_, err) = run(dir.path(), &script, &[]);
    let err = err.expect("refused");
    assert!(err.contains("set_param: k_q: no parameter 'k_q'"), "{err}");
    for g in &GAINS {
        assert!(err.contains(g.name), "{err} lacks {}", g.name);
    }
    assert!(err.contains("impedance") && err.contains("observer"), "{err}");
    // A gain takes a number.
    let script = format!("{BASE}set_param(\"k_t\", \"stiff\");\nrun(0.002);\n");
    let (_, err) = run(dir.path(), &script, &[]);
    let err = err.expect("refused");
    assert!(err.contains("k_t: expected a number, got a name"), "{err}");
    // An unknown --set name: neither a setting nor a variable of the script.
    let path = dir.path().join("gains.rhai");
    std::fs::write(&path, BASE).expect("write");
    let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let e = sc
        .check(&[Override::parse("k_q=800").expect("override")])
        .expect_err("unknown")
        .to_string();
    assert!(e.contains("--set k_q: not a setting"), "{e}");
    for g in &GAINS {
        assert!(e.contains(g.name), "{e} lacks {}", g.name);
    }
    // --set params.k_q names the parameters and the gains.
    let e = sc
        .check(&[Override::parse("params.k_q=800").expect("override")])
        .expect_err("unknown")
        .to_string();
    assert!(
        e.contains("no parameter 'k_q'") && e.contains("or a gain: k_par, k_t"),
        "{e}"
    );
}
