//! Helpers for the scenario tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use pathsnap_scripting::{RunOptions, RunReport, Scenario};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn scenario(rel: &str) -> PathBuf {
    repo().join(rel)
}

/// Runs a scenario file without recording; prints the summary line.
pub fn run_file(path: &Path, out: &Path) -> RunReport {
    run_file_with(path, out, &[])
}

/// [`run_file`] with `--set` overrides (`NAME=VALUE`).
pub fn run_file_with(path: &Path, out: &Path, overrides: &[&str]) -> RunReport {
    let sc = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    let overrides = overrides
        .iter()
        .map(|o| pathsnap_scripting::Override::parse(o).unwrap_or_else(|e| panic!("{o}: {e}")))
        .collect();
    let report = sc
        .run(RunOptions {
            out_dir: Some(out.to_path_buf()),
            record: false,
            overrides,
            ..RunOptions::default()
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let s = &report.summary;
    println!(
        "{}: {:.1} s simulated, {} passed, {} failed, switches {}, snaps {}, max torque step {:.3} Nm, max operator force {:.1} N",
        s.scenario,
        s.sim_time_s,
        s.expectations.passed,
        s.expectations.failed,
        s.switches.len(),
        s.snaps.len(),
        s.max_torque_step_nm,
        s.max_operator_force_n
    );
    for p in &s.paths {
        println!(
            "  {}: active {:.2} s, drilling {:.2} s, transversal {:.2} mm, rotation {:.4}",
            p.name,
            p.active_time_s,
            p.drilling_time_s,
            p.max_transversal_error_m * 1e3,
            p.max_rotation_error
        );
    }
    for t in &s.taught_paths {
        println!(
            "  taught {}: {:.2} mm, {:.3} deg",
            t.name,
            t.position_error_m * 1e3,
            t.orientation_error_deg
        );
    }
    report
}

/// Runs source text as if it were the file `path`.
pub fn run_source(path: &Path, source: &str, opts: RunOptions) -> RunReport {
    let sc = Scenario::compile(path, source, pathsnap_scripting::Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    sc.run(opts).unwrap_or_else(|e| panic!("{e}"))
}
