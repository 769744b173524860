//! Load-data and gravity identification in the cell, with 0.1 Nm joint torque sensor noise:
//! the drill's mass within 1 % and centre of mass within 2 mm under a payload error, and the
//! other inertia set's gravity torques within 0.2 Nm per joint over random poses.

use nalgebra::{SVector, Vector3};
use pathsnap_models::{gravity, iiwa14, Data, GravityRegressor, InertiaSet, ToolKind, UniformStream};
use pathsnap_sim::{Cell, CellConfig, IdentifyOptions};

fn cell(plant: InertiaSet, mass_error: f64, cog_error: [f64; 3]) -> Cell {
    let mut c = CellConfig {
        plant_inertia: plant,
        seed: 5,
        ..CellConfig::default()
    };
    assert_eq!(c.plant.sensor_noise.tau_std, 0.1, "the cell's joint torque sensors");
    c.plant.tool_mass_error = mass_error;
    c.plant.tool_cog_error = Vector3::from(cog_error);
    Cell::new(c).expect("cell")
}

#[test]
fn payload_error_is_identified_within_one_percent_and_two_millimetres() {
    let mut cell = cell(InertiaSet::LbrstackCad, 0.25, [0.02, 0.0, 0.0]);
    let q_start = cell.plant().output().q;
    let r = cell.identify_load(&IdentifyOptions::default()).expect("identify");
    let true_mass = 1.96 * 1.25;
    let true_cog = Vector3::new(0.054 + 0.02, 0.0, 0.119);
    let cog = Vector3::from(r.cog);
    eprintln!(
        "mass {:.5} (std {:.5}) vs {true_mass}, cog {:?} (std {:?}), cog error {:.3} mm, condition {:.1} / load {:.1}, residual {:.4} Nm, load residual {:.4} Nm, {} poses, {:.1} s, max speed measuring {:.2e}",
        r.mass, r.mass_std, r.cog, r.cog_std, (cog - true_cog).norm() * 1e3, r.condition, r.load_condition, r.residual_nm, r.load_residual_nm, r.poses.len(), r.duration, r.max_speed_measuring
    );
    assert!((r.mass - true_mass).abs() < 0.01 * true_mass, "mass {}", r.mass);
    assert!((cog - true_cog).norm() < 2e-3, "cog {:?}", r.cog);
    // The reported standard deviations are consistent with the errors (within 5 sigma).
    assert!((r.mass - true_mass).abs() < 5.0 * r.mass_std.max(1e-4));
    // Back where it started, at rest, with the identified tool installed.
    let o = cell.plant().output();
    assert!(
        (o.q - q_start).amax() < 2e-3,
        "back at the start pose: {}",
        (o.q - q_start).amax()
    );
    assert!(o.qd.amax() < 1e-2);
    let tool = cell.controller().model().tool().inertia.expect("tool");
    assert!((tool.mass - r.mass).abs() < 1e-12);
    // The drive was gentle: no torque step above 2 Nm.
    eprintln!("largest torque step {:.3} Nm", cell.summary().max_torque_step_nm);
    assert!(
        cell.summary().max_torque_step_nm < 2.0,
        "{}",
        cell.summary().max_torque_step_nm
    );
}

#[test]
fn the_other_inertia_sets_gravity_is_identified_within_0_2_nm() {
    let mut cell = cell(InertiaSet::DrakeMenagerie, 0.0, [0.0; 3]);
    let r = cell.identify_load(&IdentifyOptions::default()).expect("identify");
    eprintln!(
        "condition {:.1}, residual {:.4} Nm, {} poses, base {:?} +- {:?}",
        r.condition,
        r.residual_nm,
        r.poses.len(),
        r.base_params,
        r.base_std
    );
    let truth = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    let mut d = Data::new(&truth);
    let ctrl = cell.controller();
    let pi = ctrl.gravity_parameters().expect("installed");
    let mut y = GravityRegressor::default();
    let mut s = UniformStream::new(77);
    let mut worst = SVector::<f64, 7>::zeros();
    let mut worst_before = 0.0f64;
    let nominal = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut dn = Data::new(&nominal);
    for _ in 0..500 {
        let q = s.pose(&truth);
        let g = *gravity(&truth, &mut d, &q);
        pathsnap_models::gravity_regressor(ctrl.model(), &mut d, &q, &mut y);
        let e = (y.torques(pi) - g).abs();
        worst = worst.sup(&e);
        worst_before = worst_before.max((gravity(&nominal, &mut dn, &q) - g).amax());
    }
    eprintln!("worst gravity error per joint {worst:?} (nominal model: {worst_before:.3} Nm)");
    assert!(worst.amax() < 0.2, "{worst:?}");
    assert!(worst_before > 1.0, "the sets differ");
}
