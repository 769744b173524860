//! The Python package's native functions without Python: a run's summary and recording, the
//! MCAP columns against the raw messages (read independently with the mcap crate), the model
//! document against `pathsnap-models`.

use std::path::Path;

use _pathsnap::{column, model_json, read_mcap, run_scenario, Column, RunRequest};
use serde_json::{json, Value};

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn columns_are_numeric_when_rectangular_and_fall_back_otherwise() {
    let rows = [json!([1.0, 2.0, 3.0]), json!([4, 5, 6])];
    let refs: Vec<&Value> = rows.iter().collect();
    assert_eq!(
        column(&refs),
        Column::F64 {
            values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            shape: vec![3]
        }
    );
    // An optional index: null where absent.
    let rows = [json!(null), json!(2), json!(null)];
    let refs: Vec<&Value> = rows.iter().collect();
    match column(&refs) {
        Column::F64 { values, shape } => {
            assert!(shape.is_empty());
            assert!(values[0].is_nan() && values[1] == 2.0 && values[2].is_nan());
        }
        other => panic!("{other:?}"),
    }
    // Nested rectangular arrays keep their shape.
    let rows = [json!([[1, 2, 3], [4, 5, 6]]), json!([[7, 8, 9], [0, 1, 2]])];
    let refs: Vec<&Value> = rows.iter().collect();
    assert!(matches!(column(&refs), Column::F64 { shape, .. } if shape == vec![2, 3]));
    // Ragged arrays and objects stay JSON; flags and strings have their own kinds.
    let rows = [json!([1, 2]), json!([1, 2, 3])];
    let refs: Vec<&Value> = rows.iter().collect();
    assert!(matches!(column(&refs), Column::Json(_)));
    let rows = [json!(true), json!(false)];
    let refs: Vec<&Value> = rows.iter().collect();
    assert_eq!(
        column(&refs),
        Column::Bool {
            values: vec![true, false],
            shape: vec![]
        }
    );
    let rows = [json!("a"), json!("b")];
    let refs: Vec<&Value> = rows.iter().collect();
    assert_eq!(column(&refs), Column::Str(vec!["a".into(), "b".into()]));
}

#[test]
fn a_run_and_its_recording_as_columns() {
    let dir = tempfile::tempdir().expect("dir");
    let script = repo().join("scenarios/regression/snap_in.rhai");
    let req = RunRequest {
        overrides: vec!["operator.tremor_std=0.0".into()],
        seed: 3,
        ..RunRequest::new(dir.path())
    };
    let r = run_scenario(&script, &req).expect("runs");
    assert_eq!(r.exit_code, 0, "{:?}", r.error);
    let summary: Value = serde_json::from_str(&r.summary_json).expect("json");
    assert_eq!(summary["outcome"], "ok");
    assert_eq!(summary["seed"], 3);
    let steps = summary["steps"].as_u64().expect("steps") as usize;
    let mcap = r.mcap.expect("recorded");
    let ch = read_mcap(&mcap).expect("reads");
    assert!(ch.truncated.is_none());
    let joints = &ch.channels["/robot/joints"];
    let field = |name: &str| &joints.iter().find(|(n, _)| n == name).expect(name).1;
    let Column::F64 { values: q, shape } = field("q") else {
        panic!("q is numeric")
    };
    assert_eq!(shape, &vec![7]);
    assert_eq!(q.len(), steps * 7, "one row per step");
    let Column::Bool { values: sat, .. } = field("torque_saturated") else {
        panic!("flags")
    };
    assert_eq!(sat.len(), steps);
    // Row k equals the k-th raw message, read independently.
    let bytes = std::fs::read(&mcap).expect("mcap");
    let raw: Vec<Value> = mcap::MessageStream::new(&bytes)
        .expect("mcap")
        .filter_map(Result::ok)
        .filter(|m| m.channel.topic == "/robot/joints")
        .map(|m| serde_json::from_slice(&m.data).expect("json"))
        .collect();
    assert_eq!(raw.len(), steps);
    for k in [0, steps / 2, steps - 1] {
        for j in 0..7 {
            assert_eq!(
                q[k * 7 + j],
                raw[k]["q"][j].as_f64().expect("number"),
                "step {k} joint {j}"
            );
        }
    }
    // Strings and optional indices.
    let state = &ch.channels["/controller/state"];
    assert!(state
        .iter()
        .any(|(n, c)| n == "mode" && matches!(c, Column::Str(v) if v.len() == steps && v[0] == "snap_in")));
    assert!(state
        .iter()
        .any(|(n, c)| n == "active" && matches!(c, Column::F64 { values, .. } if values.len() == steps)));
}

#[test]
fn errors_name_the_cause() {
    let dir = tempfile::tempdir().expect("dir");
    let req = RunRequest {
        overrides: vec!["plant_inertia=foo".into()],
        record: false,
        ..RunRequest::new(dir.path())
    };
    let e = run_scenario(&repo().join("scenarios/regression/snap_in.rhai"), &req)
        .expect_err("invalid setting")
        .to_string();
    assert!(e.contains("plant_inertia=foo") && e.contains("drake_menagerie"), "{e}");
    let e = run_scenario(&dir.path().join("missing.rhai"), &RunRequest::new(dir.path()))
        .expect_err("no file")
        .to_string();
    assert!(e.contains("missing.rhai"), "{e}");
    let e = model_json(&[0.0; 6], &[0.0; 7], &[0.0; 7], "lbrstack_cad", "drill")
        .expect_err("6 joints")
        .to_string();
    assert!(e.contains("expected 7"), "{e}");
    let e = model_json(&[0.0; 7], &[0.0; 7], &[0.0; 7], "cad", "drill")
        .expect_err("inertia set")
        .to_string();
    assert!(e.contains("lbrstack_cad"), "{e}");
}

#[test]
fn the_model_document_is_the_models_crate() {
    let q = [0.1, 0.5, -0.2, -1.0, 0.3, 1.0, 0.2];
    let doc: Value = serde_json::from_str(&model_json(&q, &[0.0; 7], &[0.0; 7], "lbrstack_cad", "drill").expect("ok"))
        .expect("json");
    let m = pathsnap_models::iiwa14(
        pathsnap_models::InertiaSet::LbrstackCad,
        pathsnap_models::ToolKind::Drill,
    )
    .expect("model");
    let mut d = pathsnap_models::Data::new(&m);
    let g = *pathsnap_models::gravity(&m, &mut d, &nalgebra::SVector::from(q));
    for j in 0..7 {
        assert_eq!(doc["gravity"][j].as_f64().expect("g"), g[j]);
    }
    assert_eq!(doc["jacobian"].as_array().expect("rows").len(), 6);
}
