//! `pathsnap model` as an external tool sees it: JSON keys, values against the golden
//! Pinocchio numbers, negative-number syntax and exit code 2 on malformed vectors.

use std::process::Command;

use serde_json::Value;

fn pathsnap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pathsnap"))
        .args(args)
        .output()
        .expect("run pathsnap")
}

fn golden() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/tests/fixtures/golden_iiwa14_thesis_frames.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("golden")).expect("json")
}

fn csv(v: &Value) -> String {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| format!("{:?}", x.as_f64().expect("number")))
        .collect::<Vec<_>>()
        .join(",")
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(n) => vec![n.as_f64().expect("f64")],
        _ => panic!("not numeric: {v}"),
    }
}

fn max_err(a: &Value, b: &Value) -> f64 {
    let (a, b) = (flat(a), flat(b));
    assert_eq!(a.len(), b.len());
    a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn json_matches_golden_values_for_both_inertia_sets() {
    let g = golden();
    for set in ["lbrstack_cad", "drake_menagerie"] {
        for s in g["sets"][set]["samples"].as_array().expect("samples").iter().take(3) {
            let (q, dq, ddq) = (csv(&s["q"]), csv(&s["v"]), csv(&s["a"]));
            // Both spellings of negative vectors must work.
            let out = pathsnap(&[
                "model",
                &format!("--q={q}"),
                "--dq",
                &dq,
                "--ddq",
                &ddq,
                "--inertia",
                set,
                "--tool",
                "none",
                "--json",
            ]);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let r: Value = serde_json::from_slice(&out.stdout).expect("json");
            assert!(max_err(&r["tau_rnea"], &s["tau_rnea"]) < 1e-10);
            assert!(max_err(&r["mass_matrix"], &s["M"]) < 1e-10);
            assert!(max_err(&r["coriolis_matrix"], &s["C"]) < 1e-10);
            assert!(max_err(&r["gravity"], &s["g"]) < 1e-10);
            let j = r["jacobian"].as_array().expect("jacobian");
            assert_eq!((j.len(), j[0].as_array().expect("row").len()), (6, 7));
            let quat = flat(&r["tcp_quat"]);
            assert!((quat.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12 && quat[0] >= 0.0);
            assert_eq!(flat(&r["tcp_pos"]).len(), 3);
        }
    }
}

#[test]
fn missing_velocities_count_as_zero_and_the_tool_moves_the_tcp() {
    let q = "0,0,0,0,0,0,0";
    let none: Value =
        serde_json::from_slice(&pathsnap(&["model", "--q", q, "--tool", "none", "--json"]).stdout).expect("json");
    let drill: Value =
        serde_json::from_slice(&pathsnap(&["model", "--q", q, "--tool", "drill", "--json"]).stdout).expect("json");
    assert!((flat(&none["tcp_pos"])[2] - 1.332).abs() < 1e-12);
    assert!((flat(&drill["tcp_pos"])[2] - 1.462).abs() < 1e-12);
    // With dq = ddq = 0 the inverse dynamics is gravity alone.
    assert!(max_err(&none["tau_rnea"], &none["gravity"]) < 1e-12);
}

#[test]
fn malformed_vectors_exit_2_with_the_reason() {
    for (args, needle) in [
        (
            vec!["model", "--q", "1,2,3"],
            "expected 7 comma-separated numbers, got 3",
        ),
        (
            vec!["model", "--q", "-0.1,0,0,0,0,0,abc"],
            "entry 7 (\"abc\") is not a number",
        ),
        (
            vec!["model", "--q=0,0,0,0,0,0,0", "--dq", "0,0,0,0,0,0,inf"],
            "not finite",
        ),
        (vec!["model", "--q=0,0,0,0,0,0,0", "--inertia", "urdf"], "lbrstack_cad"),
        (vec!["model"], "--q"),
    ] {
        let out = pathsnap(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn table_output_is_the_default() {
    let out = pathsnap(&["model", "--q", "-0.5,0.3,0,-1,0,0.5,0"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("mass_matrix") && text.contains("tcp_pos"));
}

#[test]
fn urdf_prints_the_model_s_urdf_with_and_without_the_drill() {
    let out = pathsnap(&["urdf"]);
    assert!(out.status.success());
    let drill = String::from_utf8(out.stdout).expect("utf-8");
    assert!(drill.starts_with("<?xml") && drill.trim_end().ends_with("</robot>"));
    for name in [
        "iiwa_link_0",
        "iiwa_link_7",
        "iiwa_link_ee",
        "\"tool\"",
        "\"tcp\"",
        "iiwa_joint_7",
    ] {
        assert!(drill.contains(name), "{name}");
    }
    // The drill tip is 130 mm from the flange (Table A.2).
    assert!(drill.contains(r#"<origin xyz="0 0 0.13" rpy="0 0 0"/>"#));
    let out = pathsnap(&["urdf", "--tool", "none"]);
    assert!(out.status.success());
    let none = String::from_utf8(out.stdout).expect("utf-8");
    assert!(!none.contains("\"tool\"") && none.contains("\"tcp\""));
    let out = pathsnap(&["urdf", "--tool", "hammer"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("\"drill\" or \"none\""));
}
