//! The controller FMU's `identified_model` parameter, through the compiled library (dlopen):
//! the FMU with an identified model computes the torques of the native controller with the
//! same model installed, bit for bit; at rest its gravity compensation is the gravity torque
//! of the robot the model describes; an FMU state restores it into a fresh instance; bad input
//! is `fmi2Error` naming the problem.

mod support;

use nalgebra::{SVector, Vector3};
use pathsnap_control::{ControllerInput, Mode};
use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::controller::{default_controller, TICK};
use pathsnap_fmus::ControllerFmu;
use pathsnap_models::{gravity, iiwa14, BaseParameters, Data, GravityParams, InertiaSet, RobotModel, ToolKind};
use pathsnap_sim::{IdentifiedModel, IDENTIFIED_MODEL_FORMAT};
use support::{Instance, Library, ERROR, OK};

type V7 = SVector<f64, 7>;

fn spec() -> ModelSpec {
    ModelSpec::of::<ControllerFmu>().expect("valid controller FMU")
}

fn vr(spec: &ModelSpec, name: &str) -> u32 {
    spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
}

fn arr(spec: &ModelSpec, name: &str) -> Vec<u32> {
    (1..=7).map(|i| vr(spec, &format!("{name}[{i}]"))).collect()
}

/// The robot an identification would find in a mismatched cell: Drake's link inertias (the
/// controller runs on the CAD set) and a drill 25 % heavier with its centre of mass 2 cm
/// further along the flange's x and 1 cm along z.
fn true_robot() -> RobotModel<7> {
    let m = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    let mut tool = m.tool().clone();
    let b = tool.inertia.expect("the drill has mass");
    tool.inertia = Some(
        pathsnap_models::RigidBodyInertia::new(
            "test tool",
            1.25 * b.mass,
            b.com + Vector3::new(0.02, 0.0, 0.01),
            b.inertia_com * 1.25,
        )
        .expect("inertia"),
    );
    m.with_tool(tool).expect("tool")
}

/// The identified model of `true_robot` (exact: its parameters projected on the base set of
/// the controller's nominal model), as `pathsnap identify` writes it (with a `report`).
fn identified() -> (IdentifiedModel, String) {
    let nominal = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let truth = true_robot();
    let base = BaseParameters::of_model(&nominal);
    let beta = base.project(&GravityParams::of_model(&truth));
    let b = truth.tool().inertia.expect("tool");
    let model = IdentifiedModel {
        format: IDENTIFIED_MODEL_FORMAT.into(),
        tool_mass: b.mass,
        tool_cog: [b.com.x, b.com.y, b.com.z],
        base_names: base.names(),
        base_params: beta.iter().copied().collect(),
    };
    let mut doc = serde_json::to_value(&model).expect("json");
    doc["report"] = serde_json::json!({"residual_nm": 0.1, "condition": 12.0});
    (model, serde_json::to_string_pretty(&doc).expect("json"))
}

/// An initialized controller FMU with the given string parameters and mode.
fn fmu<'a>(lib: &'a Library, strings: &[(&str, &str)], mode: i32) -> (Instance<'a>, i32) {
    let s = spec();
    let f = Instance::new(lib, s.guid(), true);
    for (name, value) in strings {
        assert_eq!(f.set_string(vr(&s, name), value), OK);
    }
    assert_eq!(f.set_integer(vr(&s, "mode"), mode), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    let status = f.exit_init();
    (f, status)
}

/// Joint states along a slow sinusoid around the pose before hole 1 (tick `k`).
fn input(k: usize) -> (V7, V7) {
    let q0 = V7::from(pathsnap_fmus::tasks::q_before_hole(0));
    let t = k as f64 * TICK;
    let q = q0 + V7::from_fn(|i, _| 0.05 * (t * (1.0 + i as f64)).sin());
    let qd = V7::from_fn(|i, _| 0.05 * (1.0 + i as f64) * (t * (1.0 + i as f64)).cos());
    (q, qd)
}

#[test]
fn identified_model_gives_the_native_controllers_torques_bit_for_bit() {
    let lib = Library::load();
    let s = spec();
    let (model, json) = identified();
    let dir = std::env::temp_dir().join(format!("pathsnap-identified-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("identified.json");
    std::fs::write(&file, &json).expect("write");
    let (qv, dqv, tau) = (arr(&s, "q"), arr(&s, "dq"), arr(&s, "tau"));

    for (mode, code) in [(Mode::SnapIn, 1), (Mode::GravityCompensation, 0)] {
        // Inline JSON and the file give the same instance.
        for value in [json.clone(), file.display().to_string()] {
            let (f, status) = fmu(&lib, &[("identified_model", &value)], code);
            assert_eq!(status, OK, "{}", f.log.dump());
            assert!(
                f.log.has(OK, &["with the identified model from"]),
                "the log says which model: {}",
                f.log.dump()
            );
            let mut native = default_controller("snap_in", mode).expect("native");
            model.install(&mut native, true, true).expect("install");
            let mut nominal = default_controller("snap_in", mode).expect("nominal");
            let mut largest_change = 0.0_f64;
            for k in 0..300 {
                let (q, qd) = input(k);
                assert_eq!(f.set_reals(&qv, q.as_slice()), OK);
                assert_eq!(f.set_reals(&dqv, qd.as_slice()), OK);
                assert_eq!(f.do_step(k as f64 * TICK, TICK), OK, "{}", f.log.dump());
                let inp = ControllerInput {
                    q,
                    qd,
                    tau_ext: V7::zeros(),
                };
                native.step(&inp).expect("native step");
                nominal.step(&inp).expect("nominal step");
                let got = f.get_reals(&tau);
                let want: Vec<f64> = native.tau().iter().copied().collect();
                assert_eq!(got, want, "tick {k}, {mode:?}: FMU and native differ");
                largest_change = largest_change.max((native.tau() - nominal.tau()).amax());
            }
            // The model matters: a drill 25 % heavier and Drake's links change the torques by
            // Newton metres (so equal torques are not equal by accident of ignoring it).
            assert!(largest_change > 1.0, "{mode:?}: change {largest_change} Nm");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn at_rest_the_gravity_compensation_is_the_identified_robots_gravity() {
    let lib = Library::load();
    let s = spec();
    let (_, json) = identified();
    let (f, status) = fmu(&lib, &[("identified_model", &json)], 0);
    assert_eq!(status, OK, "{}", f.log.dump());
    let truth = true_robot();
    let mut data = Data::new(&truth);
    let mut stream = pathsnap_models::UniformStream::new(7);
    let mut worst = 0.0_f64;
    for k in 0..20 {
        // Inside 70 % of the (symmetric) joint ranges, clear of the joint-limit guard.
        let q = stream.pose(&truth) * 0.7;
        assert_eq!(f.set_reals(&arr(&s, "q"), q.as_slice()), OK);
        assert_eq!(f.set_reals(&arr(&s, "dq"), &[0.0; 7]), OK);
        assert_eq!(f.do_step(k as f64 * TICK, TICK), OK, "{}", f.log.dump());
        let tau = V7::from_vec(f.get_reals(&arr(&s, "tau")));
        let g = *gravity(&truth, &mut data, &q);
        // Saturation does not bite: the iiwa's gravity torques stay below its limits.
        worst = worst.max((tau - g).amax());
    }
    // The base parameters reproduce the full model's gravity to rounding (the regressor's
    // own test: 1e-12 relative to torques of ~100 Nm).
    assert!(
        worst < 1e-9,
        "gravity compensation vs RNEA gravity of the identified robot: {worst} Nm"
    );
}

#[test]
fn the_fmu_state_carries_the_identified_model() {
    let lib = Library::load();
    let s = spec();
    let (_, json) = identified();
    let (f, status) = fmu(&lib, &[("identified_model", &json)], 1);
    assert_eq!(status, OK, "{}", f.log.dump());
    let (qv, dqv, tau) = (arr(&s, "q"), arr(&s, "dq"), arr(&s, "tau"));
    let drive = |g: &Instance<'_>, k: usize| {
        let (q, qd) = input(k);
        assert_eq!(g.set_reals(&qv, q.as_slice()), OK);
        assert_eq!(g.set_reals(&dqv, qd.as_slice()), OK);
        assert_eq!(g.do_step(k as f64 * TICK, TICK), OK, "{}", g.log.dump());
        g.get_reals(&tau)
    };
    for k in 0..50 {
        drive(&f, k);
    }
    let state = f.save();
    // A fresh instance with default parameters (no identified model) restores it.
    let (g, status) = fmu(&lib, &[], 1);
    assert_eq!(status, OK);
    assert_eq!(g.restore(&state), OK, "{}", g.log.dump());
    assert_eq!(g.get_string(vr(&s, "identified_model")), json);
    for k in 50..100 {
        assert_eq!(drive(&f, k), drive(&g, k), "tick {k}");
    }
}

#[test]
fn bad_identified_models_are_refused_naming_the_problem() {
    let lib = Library::load();
    let (model, _) = identified();
    let with = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = serde_json::to_value(&model).expect("json");
        edit(&mut v);
        v.to_string()
    };
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        ("{ not json".into(), vec!["identified_model", "not JSON"], "drill"),
        (
            with(&|v| v["format"] = "something-else/1".into()),
            vec!["identified_model", "format", "pathsnap-identified-model/1"],
            "drill",
        ),
        (
            with(&|v| {
                v["base_params"].as_array_mut().expect("array").pop();
            }),
            vec!["identified_model", "base_names", "12 names, 11 values"],
            "drill",
        ),
        (
            // Another robot: the base set of a 6-link arm's names.
            with(&|v| {
                v["base_names"].as_array_mut().expect("array").remove(0);
                v["base_params"].as_array_mut().expect("array").remove(0);
            }),
            vec!["identified_model", "base_names", "11 names", "links[1].mx"],
            "drill",
        ),
        (
            with(&|v| v["tool_mass"] = (-1.0).into()),
            vec!["identified_model", "tool_mass -1 kg", "allowed"],
            "drill",
        ),
        (
            with(&|v| v["extra"] = 1.into()),
            vec!["identified_model", "unknown field `extra`"],
            "drill",
        ),
        (
            serde_json::to_value(&model).expect("json").to_string(),
            vec!["identified_model", "no tool", "tool = drill"],
            "none",
        ),
        (
            "/nonexistent/identified.json".into(),
            vec!["identified_model", "/nonexistent/identified.json", "cannot read"],
            "drill",
        ),
        (
            "no-such-identified.json".into(),
            vec!["identified_model", "no-such-identified.json", "working directory"],
            "drill",
        ),
    ];
    for (value, needles, tool) in cases {
        let (f, status) = fmu(&lib, &[("identified_model", &value), ("tool", tool)], 0);
        assert_eq!(status, ERROR, "{value} accepted");
        assert!(
            f.log.has(ERROR, &needles),
            "{value}: expected {needles:?} in\n{}",
            f.log.dump()
        );
    }
}
