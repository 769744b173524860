//! Bad model input is rejected with an error naming the field, the value and the range.

use nalgebra::{Matrix3, Vector3};
use pathsnap_models::*;

fn spec() -> RobotSpec<7> {
    iiwa14_spec(InertiaSet::LbrstackCad, ToolKind::Drill)
}

fn err(s: RobotSpec<7>) -> ModelError {
    RobotModel::new(s).expect_err("must be rejected")
}

#[test]
fn both_inertia_sets_and_tools_build() {
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            let m = iiwa14(set, tool).expect("valid model");
            assert_eq!(m.tool().name, tool.name());
        }
    }
}

#[test]
fn non_finite_values_are_rejected() {
    let mut s = spec();
    s.joints[2].d_y = f64::NAN;
    assert_eq!(err(s).field, "joints[2].d_y");
    let mut s = spec();
    s.links[4].com.y = f64::INFINITY;
    assert_eq!(err(s).field, "links[4].com[1]");
    let mut s = spec();
    s.gravity.z = f64::NAN;
    assert_eq!(err(s).field, "gravity[2]");
}

#[test]
fn masses_must_be_positive() {
    for m in [0.0, -1.0] {
        let mut s = spec();
        s.links[1].mass = m;
        let e = err(s);
        assert_eq!(e.field, "links[1].mass");
        assert!(e.allowed.contains("> 0"), "{e}");
    }
    let mut s = spec();
    if let Some(t) = s.tool.inertia.as_mut() {
        t.mass = 0.0;
    }
    assert_eq!(err(s).field, "tool.inertia.mass");
}

#[test]
fn inertias_must_be_positive_definite_and_satisfy_the_triangle_inequality() {
    let mut s = spec();
    s.links[3].inertia_com = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.0));
    let e = err(s);
    assert_eq!(e.field, "links[3].inertia_com");
    assert!(e.to_string().contains("positive definite"), "{e}");
    let mut s = spec();
    s.links[0].inertia_com = Matrix3::from_diagonal(&Vector3::new(0.05, 0.01, 0.01));
    let e = err(s);
    assert!(e.to_string().contains("triangle"), "{e}");
}

#[test]
fn limits_need_min_below_max_and_positive_rates() {
    let mut s = spec();
    s.limits[5].position_min = s.limits[5].position_max;
    let e = err(s);
    assert_eq!(e.field, "limits[5].position_min");
    assert!(e.allowed.contains("position_min < position_max"));
    let mut s = spec();
    s.limits[0].velocity_max = 0.0;
    assert_eq!(err(s).field, "limits[0].velocity_max");
    let mut s = spec();
    s.limits[6].torque_max = -40.0;
    let e = err(s);
    assert_eq!(e.field, "limits[6].torque_max");
    assert!(e.to_string().contains("-40"), "{e}");
}

#[test]
fn the_tcp_rotation_must_be_a_rotation() {
    let mut s = spec();
    s.tool.flange_tcp_rot = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert_eq!(err(s).field, "tool.flange_tcp_rot");
}

#[test]
fn names_parse_and_unknown_names_are_reported() {
    assert_eq!(
        "drake_menagerie".parse::<InertiaSet>().ok(),
        Some(InertiaSet::DrakeMenagerie)
    );
    assert_eq!("none".parse::<ToolKind>().ok(), Some(ToolKind::None));
    let e = "urdf".parse::<InertiaSet>().unwrap_err();
    assert!(e.to_string().contains("lbrstack_cad"), "{e}");
}

#[test]
fn the_spec_round_trips_through_json() {
    let s = spec();
    let text = serde_json::to_string(&s).expect("json");
    let back: RobotSpec<7> = serde_json::from_str(&text).expect("json");
    assert_eq!(
        RobotModel::new(back).expect("model"),
        RobotModel::new(s).expect("model")
    );
}

#[test]
fn each_inertia_set_gives_the_model_its_own_name() {
    let names: Vec<String> = pathsnap_models::InertiaSet::ALL
        .iter()
        .map(|&set| {
            let m = pathsnap_models::iiwa14(set, pathsnap_models::ToolKind::Drill).expect("model");
            assert_eq!(m.name(), format!("kuka_lbr_iiwa14_r820/{}", set.name()));
            m.name().to_string()
        })
        .collect();
    assert_ne!(names[0], names[1]);
}
