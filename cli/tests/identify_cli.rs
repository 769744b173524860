//! `pathsnap identify`: the identified model as JSON, installable in a controller.

use std::process::Command;

use pathsnap_sim::{Cell, CellConfig, IdentifiedModel};

fn pathsnap() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathsnap"))
}

#[test]
fn identify_writes_a_model_a_controller_accepts() {
    let dir = tempfile::tempdir().expect("dir");
    let file = dir.path().join("model.json");
    let out = pathsnap()
        .args([
            "identify",
            "--set",
            "plant.tool_mass_error=0.25",
            "--poses",
            "8",
            "--out",
        ])
        .arg(&file)
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&file).expect("json");
    let doc: serde_json::Value = serde_json::from_str(&text).expect("json");
    let mut model_doc = doc.clone();
    model_doc.as_object_mut().expect("object").remove("report");
    let model: IdentifiedModel = serde_json::from_value(model_doc).expect("an IdentifiedModel");
    // The drill is 25 % heavier: 2.45 kg, identified within 1 % (0.1 Nm sensor noise).
    assert!((model.tool_mass - 2.45).abs() < 0.0245, "{}", model.tool_mass);
    assert!((model.tool_cog[0] - 0.054).abs() < 0.002 && (model.tool_cog[2] - 0.119).abs() < 0.002);
    assert_eq!(model.base_params.len(), 12);
    assert!(doc["report"]["condition"].as_f64().expect("condition") < 100.0);
    // A fresh controller takes it: its tool mass is the identified one.
    let mut cell = Cell::new(CellConfig::default()).expect("cell");
    model.install(cell.controller_mut(), true, true).expect("install");
    let tool = cell.controller().model().tool().inertia.expect("tool");
    assert_eq!(tool.mass, model.tool_mass);
    assert!(cell.controller().gravity_parameters().is_some());
    // A wrong format or base set is refused with the reason.
    let mut bad = model.clone();
    bad.base_names.pop();
    let e = bad.install(cell.controller_mut(), true, true).unwrap_err().to_string();
    assert!(e.contains("base_names"), "{e}");
    bad = model;
    bad.format = "other".into();
    let e = bad.install(cell.controller_mut(), true, true).unwrap_err().to_string();
    assert!(e.contains("pathsnap-identified-model/1"), "{e}");
}

#[test]
fn identify_refuses_what_is_not_a_setting() {
    let out = pathsnap().args(["identify", "--set", "speed=3"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--set speed") && err.contains("not a setting"), "{err}");
    let out = pathsnap()
        .args(["identify", "--set", "plant.tool_cog_error=[0,0,0.5]"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("tool_cog_error[2]"), "{err}");
}
