//! The gravity regressor against the gravity algorithm, Pinocchio's gravity torques and a
//! finite difference of the potential energy; the base parameters' rank and projection.

use nalgebra::{DMatrix, SVector};
use pathsnap_models::*;
use serde_json::Value;

type Q = SVector<f64, 7>;

fn models() -> Vec<(String, Iiwa14)> {
    let mut v = Vec::new();
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            v.push((
                format!("{}/{}", set.name(), tool.name()),
                iiwa14(set, tool).expect("model"),
            ));
        }
    }
    v
}

fn poses(model: &Iiwa14, n: usize, seed: u64) -> Vec<Q> {
    let mut s = UniformStream::new(seed);
    (0..n).map(|_| s.pose(model)).collect()
}

#[test]
fn regressor_times_parameters_is_the_gravity_of_both_inertia_sets() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut y = GravityRegressor::default();
        let pi = GravityParams::of_model(&model);
        for q in poses(&model, 200, 7) {
            gravity_regressor(&model, &mut data, &q, &mut y);
            let yp = y.torques(&pi);
            let g = *gravity(&model, &mut data, &q);
            let err = (yp - g).abs().max();
            assert!(err < 1e-12, "{name}: |Y pi - g| = {err:e} at {q}");
        }
    }
}

#[test]
fn regressor_matches_pinocchio_gravity() {
    let path = format!("{}/tests/fixtures/pinocchio_reference.json", env!("CARGO_MANIFEST_DIR"));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json");
    let mut checked = 0;
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            let model = iiwa14(set, tool).expect("model");
            let mut data = Data::new(&model);
            let mut y = GravityRegressor::default();
            let pi = GravityParams::of_model(&model);
            let states = doc["sets"][set.name()]["tools"][tool.name()]["states"]
                .as_array()
                .expect("states");
            for s in states {
                let v = |k: &str| Q::from_fn(|i, _| s[k][i].as_f64().expect("number"));
                gravity_regressor(&model, &mut data, &v("q"), &mut y);
                let err = (y.torques(&pi) - v("gravity")).abs().max();
                assert!(
                    err < 1e-10,
                    "{}/{}: |Y pi - g_pinocchio| = {err:e}",
                    set.name(),
                    tool.name()
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 48);
}

#[test]
fn regressor_columns_are_derivatives_of_the_potential_energy() {
    // g_j = dV/dq_j, and V is linear in the parameters: perturbing one parameter by d changes
    // g by d * column. Check Y pi against a central difference of V (independent of the
    // composite-inertia gravity algorithm).
    let model = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    let mut data = Data::new(&model);
    let mut y = GravityRegressor::default();
    let pi = GravityParams::of_model(&model);
    let h = 1e-6;
    for q in poses(&model, 20, 11) {
        gravity_regressor(&model, &mut data, &q, &mut y);
        let yp = y.torques(&pi);
        for j in 0..7 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let fd = (potential_energy(&model, &mut data, &qp) - potential_energy(&model, &mut data, &qm)) / (2.0 * h);
            // Central difference: truncation ~h^2 |V'''| ~ 1e-11, round-off ~1e-16 * 100 J / h.
            assert!((fd - yp[j]).abs() < 1e-7, "joint {j}: fd {fd} vs Y pi {}", yp[j]);
        }
    }
}

fn rank(w: &DMatrix<f64>) -> (usize, f64) {
    let sv = w.clone().svd(false, false).singular_values;
    let max = sv.max();
    let r = sv.iter().filter(|&&s| s > 1e-9 * max).count();
    let min = sv
        .iter()
        .copied()
        .filter(|&s| s > 1e-9 * max)
        .fold(f64::INFINITY, f64::min);
    (r, max / min)
}

#[test]
fn base_parameters_have_full_rank_and_reproduce_the_gravity() {
    for (name, model) in models() {
        let base = BaseParameters::of_model(&model);
        // Fresh poses, not the ones the base set was found from.
        let test_poses = poses(&model, 100, 99);
        let w = stacked_regressor(&model, &test_poses);
        let (r_full, _) = rank(&w);
        assert_eq!(base.len(), r_full, "{name}: base set size = rank of the full regressor");
        let wb = base.base_columns(&w);
        let (r_base, cond) = rank(&wb);
        assert_eq!(r_base, base.len(), "{name}: base regressor full column rank");
        assert!(cond.is_finite());
        // Y pi = Y_b (K pi) = Y pi_eq on the fresh poses.
        let pi = GravityParams::of_model(&model);
        let beta = base.project(&pi);
        let g_full = &w * pi.to_vector();
        let g_base = &wb * &beta;
        let err = (&g_full - &g_base).abs().max();
        assert!(err < 1e-10, "{name}: |Y pi - Y_b beta| = {err:e}");
        let eq = base.equivalent(beta.as_slice()).expect("length");
        let err = (&w * eq.to_vector() - &g_full).abs().max();
        assert!(err < 1e-10, "{name}: |Y pi_eq - Y pi| = {err:e}");
        // Link 1 turns about the vertical: none of its parameters is identifiable.
        assert!(base.independent.iter().all(|&k| k >= 4), "{name}: {:?}", base.names());
    }
}

#[test]
fn the_base_set_depends_on_the_kinematics_only() {
    // The regressor does not contain a single inertial number, so every inertia set and tool
    // has the same base set; for the iiwa it is 12 parameters (of 32), the rank an SVD finds on
    // a different pose set.
    let all: Vec<_> = models().iter().map(|(_, m)| BaseParameters::of_model(m)).collect();
    for b in &all[1..] {
        assert_eq!(b.independent, all[0].independent);
        assert!((&b.projection - &all[0].projection).abs().max() < 1e-9);
    }
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let (r, _) = rank(&stacked_regressor(&model, &poses(&model, 300, 1234)));
    assert_eq!(r, 12);
    assert_eq!(all[0].len(), 12, "{:?}", all[0].names());
    // The tool's four parameters are identifiable on their own (kept, not folded).
    let tool: Vec<usize> = (28..32).collect();
    assert!(tool.iter().all(|k| all[0].independent.contains(k)));
}
