//! Installing an identified model between steps: the model's own gravity parameters change
//! nothing, identified ones replace g(q), a model with other kinematics is refused.

mod common;

use common::*;
use nalgebra::{SVector, Vector3};
use pathsnap_control::*;
use pathsnap_models::{iiwa14, BaseParameters, GravityParams, InertiaSet, ToolKind};

fn run(l: &mut Loop, n: usize) -> SVector<f64, 7> {
    for _ in 0..n {
        l.step(force(Vector3::new(3.0, 0.0, -2.0)));
    }
    *l.ctrl.tau()
}

#[test]
fn the_models_own_gravity_parameters_change_nothing() {
    let mk = || {
        Loop::new(
            q_start(),
            params(Preset::SnapIn, false),
            Vec::new(),
            Mode::GravityCompensation,
        )
    };
    let (mut a, mut b) = (mk(), mk());
    // In the form identification installs: base parameters, the others zero.
    let base = BaseParameters::of_model(b.ctrl.model());
    let beta = base.project(&GravityParams::of_model(b.ctrl.model()));
    let eq = base.equivalent(beta.as_slice()).expect("length");
    b.ctrl.set_gravity_parameters(Some(eq)).expect("install");
    let (ta, tb) = (run(&mut a, 500), run(&mut b, 500));
    // Y_b beta = g to round-off; 500 closed-loop steps keep it at ~1e-10 Nm.
    assert!((ta - tb).amax() < 1e-8, "{ta} vs {tb}");
    assert!(b.ctrl.gravity_parameters().is_some());
}

#[test]
fn installed_gravity_parameters_replace_the_models_gravity() {
    let other = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    let mut d = pathsnap_models::Data::new(&other);
    // The step's model data has the installed gravity at the measured q.
    let mut l2 = Loop::new(
        q_start(),
        params(Preset::SnapIn, false),
        Vec::new(),
        Mode::GravityCompensation,
    );
    l2.ctrl
        .set_gravity_parameters(Some(GravityParams::of_model(&other)))
        .expect("install");
    let q0 = l2.out().q;
    l2.step(force(Vector3::zeros()));
    let g0 = *pathsnap_models::gravity(&other, &mut d, &q0);
    assert!((l2.ctrl.data().gravity - g0).amax() < 1e-12);
    let own = l2.ctrl.model().clone();
    assert!(
        (*pathsnap_models::gravity(&own, &mut d, &q0) - g0).amax() > 1.0,
        "the sets differ"
    );
    // Removing it brings the model's gravity back.
    l2.ctrl.set_gravity_parameters(None).expect("remove");
    let q1 = l2.out().q;
    l2.step(force(Vector3::zeros()));
    let g_own = *pathsnap_models::gravity(&own, &mut d, &q1);
    assert!((l2.ctrl.data().gravity - g_own).amax() < 1e-12);
    // Non-finite parameters are refused, naming the parameter.
    let mut bad = GravityParams::of_model(&other);
    bad.tool[0] = f64::NAN;
    let e = l2.ctrl.set_gravity_parameters(Some(bad)).unwrap_err().to_string();
    assert!(e.contains("tool.m"), "{e}");
}

#[test]
fn a_model_with_other_kinematics_is_refused() {
    let mut l = Loop::new(
        q_start(),
        params(Preset::SnapIn, false),
        Vec::new(),
        Mode::GravityCompensation,
    );
    let bare = iiwa14(InertiaSet::LbrstackCad, ToolKind::None).expect("model");
    let e = l.ctrl.set_model(bare).unwrap_err().to_string();
    assert!(e.contains("only masses may change"), "{e}");
    let other = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    l.ctrl.set_model(other.clone()).expect("same kinematics");
    assert_eq!(l.ctrl.model(), &other);
}
