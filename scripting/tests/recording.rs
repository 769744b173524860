//! The recording: deterministic bytes, complete up to the last step of a run that fails
//! halfway, every channel of `sim/src/messages.rs`, and `summary.json` with the keys of
//! `docs/interfaces.md`.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::*;
use pathsnap_scripting::{RunOptions, Scenario};

fn record(rel: &str, out: &Path, seed: Option<u64>) -> pathsnap_scripting::RunReport {
    Scenario::load(&scenario(rel))
        .expect("compiles")
        .run(RunOptions {
            out_dir: Some(out.to_path_buf()),
            seed,
            ..RunOptions::default()
        })
        .expect("runs")
}

/// `(topic, count, last log time [ns])` of every channel, read with the `mcap` crate.
fn topics(path: &Path) -> BTreeMap<String, (u64, u64)> {
    let data = std::fs::read(path).expect("mcap");
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&data).expect("mcap header") {
        let m = m.expect("message");
        let e = out.entry(m.channel.topic.clone()).or_insert((0, 0));
        e.0 += 1;
        e.1 = e.1.max(m.log_time);
        if m.channel.message_encoding == "json" {
            serde_json::from_slice::<serde_json::Value>(&m.data).expect("JSON message");
        }
    }
    out
}

#[test]
fn the_same_script_and_seed_give_the_same_bytes_and_another_seed_others() {
    let (a, b, c) = (
        tempfile::tempdir().expect("dir"),
        tempfile::tempdir().expect("dir"),
        tempfile::tempdir().expect("dir"),
    );
    let rel = "scenarios/regression/snap_in.rhai";
    let ra = record(rel, a.path(), Some(7));
    let rb = record(rel, b.path(), Some(7));
    assert_eq!(rb.summary.steps, ra.summary.steps);
    let rc = record(rel, c.path(), Some(8));
    assert_eq!(ra.exit_code(), 0);
    let bytes = |d: &Path| std::fs::read(d.join("run.mcap")).expect("mcap");
    let (ba, bb, bc) = (bytes(a.path()), bytes(b.path()), bytes(c.path()));
    println!(
        "{} bytes, {} messages; identical for seed 7 twice: {}",
        ba.len(),
        ra.summary.mcap_messages.unwrap_or(0),
        ba == bb
    );
    assert!(ba.len() > 100_000);
    assert!(ba == bb, "two runs with the same seed differ");
    assert!(ba != bc, "the seed changes nothing (tremor, drill noise)");
    assert_eq!(rc.summary.steps, ra.summary.steps);
}

#[test]
fn every_channel_is_recorded_at_every_step() {
    let dir = tempfile::tempdir().expect("dir");
    let src = r#"mode("orientation_snap", "teach_in"); clear_paths(); run(0.5); note("done");"#;
    let r = run_source(
        &scenario("scenarios/inline.rhai"),
        src,
        RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            ..RunOptions::default()
        },
    );
    assert_eq!(r.exit_code(), 0);
    let t = topics(&dir.path().join("run.mcap"));
    for topic in [
        "/robot/joints",
        "/robot/tcp",
        "/controller/state",
        "/controller/paths",
        "/controller/switch",
        "/controller/orientation_snap",
        "/wrenches",
        "/operator",
        "/drill",
    ] {
        assert_eq!(t[topic].0, 500, "{topic}");
        assert_eq!(t[topic].1, 499_000_000, "{topic}");
    }
    assert_eq!(t["/tf"].0, 50);
    assert_eq!(t["/scene"].0, 25);
    assert_eq!(t["/scene/static"].0, 1);
    assert_eq!(t["/setup"].0, 1);
    assert!(t["/log"].0 >= 1);
}

#[test]
fn a_run_that_fails_halfway_leaves_a_complete_recording_and_summary() {
    let dir = tempfile::tempdir().expect("dir");
    let report = Scenario::load(&repo().join("scripting/tests/data/fails_halfway.rhai"))
        .expect("compiles")
        .run(RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            ..RunOptions::default()
        })
        .expect("report");
    let e = report.error.as_ref().expect("an error");
    println!("{e}");
    assert_eq!(report.exit_code(), 2);
    assert!(e.location.ends_with("fails_halfway.rhai:5:1"), "{}", e.location);
    assert!(
        e.message.contains("switch.b_th") && e.message.contains("0 < b_th < 1"),
        "{}",
        e.message
    );
    // Every step up to the error: 1000 steps of 1 ms, the last one starting at 0.999 s.
    let t = topics(&dir.path().join("run.mcap"));
    assert_eq!(t["/robot/joints"], (1000, 999_000_000));
    assert_eq!(t["/wrenches"], (1000, 999_000_000));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["outcome"], "error");
    assert!(summary["error"]
        .as_str()
        .expect("error text")
        .contains("fails_halfway.rhai:5:1"));
    assert_eq!(summary["steps"], 1000);
}

#[test]
fn summary_json_has_the_keys_of_the_design() {
    let dir = tempfile::tempdir().expect("dir");
    let report = record("scenarios/regression/switch.rhai", dir.path(), None);
    assert_eq!(report.exit_code(), 0);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"))
            .expect("json");
    for k in [
        "scenario",
        "sim_time_s",
        "wall_time_s",
        "steps",
        "expectations",
        "paths",
        "switches",
        "snaps",
        "max_torque_step_nm",
        "min_joint_margin_deg",
        "max_operator_force_n",
        "taught_paths",
    ] {
        assert!(s.get(k).is_some(), "summary.json lacks {k}");
    }
    for k in ["passed", "failed", "messages"] {
        assert!(s["expectations"].get(k).is_some(), "expectations.{k}");
    }
    for k in ["name", "active_time_s", "max_transversal_error_m", "max_rotation_error"] {
        assert!(s["paths"][0].get(k).is_some(), "paths[].{k}");
    }
    let sw = &s["switches"][0];
    for k in ["t0_s", "t1_s", "from", "to"] {
        assert!(sw.get(k).is_some(), "switches[].{k}");
    }
    assert_eq!(sw["from"], "hole1");
    assert_eq!(sw["to"], "hole2");
    assert!(sw["t1_s"].as_f64() > sw["t0_s"].as_f64());
    assert_eq!(s["scenario"], "switch");
    assert!(s["steps"].as_u64().expect("steps") > 10_000);
}

#[test]
fn an_interrupt_stops_the_run_and_keeps_the_recording() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let dir = tempfile::tempdir().expect("dir");
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let report = Scenario::compile(
        &scenario("scenarios/inline.rhai"),
        "run(10.0);",
        pathsnap_scripting::Limits::default(),
    )
    .expect("compiles")
    .run(RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        interrupt: Some(flag),
        // "Ctrl-C" after 0.3 s of simulated time.
        progress: Some(Box::new(move |p| {
            if p.sim_time_s >= 0.3 {
                f.store(true, Ordering::Relaxed);
            }
        })),
        ..RunOptions::default()
    })
    .expect("report");
    assert_eq!(report.exit_code(), 130);
    assert_eq!(report.summary.outcome, "interrupted");
    let t = topics(&dir.path().join("run.mcap"));
    let (n, last) = t["/robot/joints"];
    assert_eq!(n, report.summary.steps);
    assert!((300..=310).contains(&n), "{n} steps");
    assert_eq!(last, (n - 1) * 1_000_000);
}
