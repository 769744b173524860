//! Reading an identified model from the JSON `pathsnap identify --out` writes: the model comes
//! back as written, its report is ignored, and each kind of bad text is refused naming what
//! is wrong.

use pathsnap_sim::{IdentifiedModel, IdentifiedModelError, IDENTIFIED_MODEL_FORMAT};

fn model() -> IdentifiedModel {
    IdentifiedModel {
        format: IDENTIFIED_MODEL_FORMAT.into(),
        tool_mass: 2.45,
        tool_cog: [0.074, -0.001, 0.119],
        base_names: vec!["links[6].mx".into(), "links[6].my".into()],
        base_params: vec![0.125, -3.5e-3],
    }
}

#[test]
fn the_written_model_comes_back_with_or_without_its_report() {
    let mut doc = serde_json::to_value(model()).expect("json");
    assert_eq!(IdentifiedModel::from_json(&doc.to_string()), Ok(model()));
    doc["report"] = serde_json::json!({ "mass": 2.45, "poses": [[0.0, 1.0]] });
    assert_eq!(IdentifiedModel::from_json(&doc.to_string()), Ok(model()));
}

#[test]
fn bad_texts_are_refused_naming_the_problem() {
    let with = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = serde_json::to_value(model()).expect("json");
        edit(&mut v);
        IdentifiedModel::from_json(&v.to_string()).expect_err("refused")
    };
    let e = IdentifiedModel::from_json("{ not json").expect_err("not JSON");
    assert!(matches!(e, IdentifiedModelError::NotJson(_)), "{e:?}");
    assert!(e.to_string().starts_with("not JSON: key must be a string"), "{e}");
    assert_eq!(
        IdentifiedModel::from_json("[1, 2]"),
        Err(IdentifiedModelError::NotAnObject)
    );
    let e = with(&|v| v["extra"] = 1.into());
    assert!(e.to_string().contains("unknown field `extra`"), "{e}");
    let e = with(&|v| {
        v.as_object_mut().expect("object").remove("tool_cog");
    });
    assert!(e.to_string().contains("missing field `tool_cog`"), "{e}");
    for mass in [0.0, -1.0] {
        let e = with(&|v| v["tool_mass"] = mass.into());
        let cog = model().tool_cog;
        assert_eq!(e, IdentifiedModelError::Load { mass, cog });
        assert!(e.to_string().contains(&format!("tool_mass {mass} kg")), "{e}");
    }
    // JSON has no NaN or infinity: an overflowing number is refused as not JSON.
    let text = serde_json::to_string(&model()).expect("json").replace("0.119", "1e999");
    let e = IdentifiedModel::from_json(&text).expect_err("overflow");
    assert!(matches!(e, IdentifiedModelError::NotJson(_)), "{e:?}");
}
