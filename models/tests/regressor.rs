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

#[test]
fn the_flat_parameter_order_reads_writes_and_names_each_body_s_four() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let pi = GravityParams::of_model(&model);
    let spec = model.spec();
    let tool = spec.tool.inertia.expect("the drill");
    for k in 0..GravityParams::<7>::LEN {
        let (b, p) = (k / 4, k % 4);
        let (mass, com) = if b < 7 {
            (spec.links[b].mass, spec.links[b].com)
        } else {
            (tool.mass, tool.com)
        };
        let want = if p == 0 { mass } else { mass * com[p - 1] };
        assert!(
            (pi.get(k) - want).abs() < 1e-15,
            "parameter {k}: {} vs {want}",
            pi.get(k)
        );
    }
    let v = pi.to_vector();
    assert_eq!(GravityParams::<7>::from_slice(v.as_slice()), Some(pi));
    assert_eq!(GravityParams::<7>::from_slice(&v.as_slice()[1..]), None);
    assert_eq!(GravityParams::<7>::from_slice(&[0.0; 33]), None);
    let names: Vec<String> = (0..GravityParams::<7>::LEN).map(GravityParams::<7>::name).collect();
    assert_eq!(
        (names[0].as_str(), names[9].as_str(), names[27].as_str()),
        ("links[0].m", "links[2].mx", "links[6].mz")
    );
    assert_eq!((names[28].as_str(), names[31].as_str()), ("tool.m", "tool.mz"));
    let base = BaseParameters::of_model(&model);
    let want: Vec<String> = base.independent.iter().map(|&k| GravityParams::<7>::name(k)).collect();
    assert_eq!(base.names(), want);
    assert!(!base.is_empty());
}

#[test]
fn the_base_set_does_not_depend_on_the_regressor_s_scale_and_a_zero_one_has_none() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let w = stacked_regressor(&model, &poses(&model, 60, 5));
    let reference = BaseParameters::<7>::from_stacked(&w);
    for scale in [1e-6, 1e6] {
        assert_eq!(
            BaseParameters::<7>::from_stacked(&(&w * scale)).independent,
            reference.independent,
            "x {scale}"
        );
    }
    let none = BaseParameters::<7>::from_stacked(&DMatrix::zeros(14, GravityParams::<7>::LEN));
    assert_eq!(none.len(), 0);
    assert!(none.is_empty());
}

#[test]
fn the_uniform_stream_is_splitmix64_and_poses_cover_the_joint_ranges() {
    // The first three outputs of SplitMix64 from seed 0 (Steele, Lea and Flood 2014; the
    // values of its reference implementation), as 53-bit fractions.
    let mut s = UniformStream::new(0);
    for want in [0xe220_a839_7b1d_cdafu64, 0x6e78_9e6a_a1b9_65f4, 0x06c4_5d18_8009_454f] {
        assert_eq!(s.next_f64(), (want >> 11) as f64 / (1u64 << 53) as f64);
    }
    // 4000 poses: inside the limits, reaching within 1 % of each end, mean in the middle
    // (within 4 standard errors of a uniform distribution).
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let qs = poses(&model, 4000, 8);
    for j in 0..7 {
        let (lo, hi) = (model.q_min()[j], model.q_max()[j]);
        let (mut min, mut max, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for q in &qs {
            assert!(q[j] >= lo && q[j] < hi, "joint {j}: {} outside [{lo}, {hi})", q[j]);
            (min, max, sum) = (min.min(q[j]), max.max(q[j]), sum + q[j]);
        }
        let range = hi - lo;
        assert!(
            min < lo + 0.01 * range && max > hi - 0.01 * range,
            "joint {j}: {min} .. {max}"
        );
        let se = range / 12f64.sqrt() / (qs.len() as f64).sqrt();
        assert!(
            (sum / qs.len() as f64 - (lo + hi) / 2.0).abs() < 4.0 * se,
            "joint {j}: mean"
        );
    }
}
