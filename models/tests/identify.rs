//! Identification from static torques (`models::identify`) against independent computations:
//! the normal equations for least squares, the model's own gravity for noise-free fits, a
//! Monte-Carlo spread for the standard deviations, and a brute-force search for the
//! D-optimal pose selection.

use nalgebra::{DMatrix, DVector, SVector, Vector3};
use pathsnap_models::identify::base_gravity;
use pathsnap_models::iiwa14::{DRILL_COG, DRILL_MASS};
use pathsnap_models::*;

type V7 = SVector<f64, 7>;

fn drill() -> Iiwa14 {
    iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model")
}

/// Samples at rest: `tau = g(q)` of `model` plus uniform noise of amplitude `noise` [Nm].
fn samples(model: &Iiwa14, n: usize, seed: u64, noise: f64) -> Vec<StaticSample<7>> {
    let mut rng = UniformStream::new(seed);
    let mut d = Data::new(model);
    (0..n)
        .map(|_| {
            let q = rng.pose(model);
            let g = *gravity(model, &mut d, &q);
            let tau = g + V7::from_fn(|_, _| noise * (2.0 * rng.next_f64() - 1.0));
            StaticSample { q, tau }
        })
        .collect()
}

#[test]
fn least_squares_is_the_normal_equations_solution_with_its_covariance() {
    // A 40 x 5 regressor and y = W x + noise: x, s^2 (W^T W)^-1, the residual statistics and
    // the condition number against the normal equations solved by Cholesky and the
    // eigenvalues of W^T W.
    let mut rng = UniformStream::new(11);
    let (m, n) = (40, 5);
    let w = DMatrix::from_fn(m, n, |_, _| 2.0 * rng.next_f64() - 1.0);
    let x_true = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0, -0.25]);
    let y = &w * &x_true + DVector::from_fn(m, |_, _| 0.1 * (2.0 * rng.next_f64() - 1.0));
    let fit = least_squares("test", &w, &y).expect("fit");
    let wtw = w.transpose() * &w;
    let chol = wtw.clone().cholesky().expect("W^T W is positive definite");
    let x = chol.solve(&(w.transpose() * &y));
    assert!((&fit.x - &x).amax() < 1e-12, "{} vs {}", fit.x, x);
    let r = &y - &w * &x;
    let s2 = r.norm_squared() / (m - n) as f64;
    let cov = chol.inverse() * s2;
    assert!((&fit.covariance - &cov).amax() < 1e-12 * cov.amax(), "covariance");
    for i in 0..n {
        assert!((fit.std[i] - cov[(i, i)].sqrt()).abs() < 1e-12, "std[{i}]");
    }
    assert!((fit.residual_rms - (r.norm_squared() / m as f64).sqrt()).abs() < 1e-14);
    assert!((fit.residual_max - r.amax()).abs() < 1e-14);
    let ev = wtw.symmetric_eigenvalues();
    let condition = (ev.max() / ev.min()).sqrt();
    assert!(
        (fit.condition - condition).abs() < 1e-9 * condition,
        "{} vs {condition}",
        fit.condition
    );
    // A repeated column: no unique solution, refused with the condition number.
    let mut dup = w.clone();
    dup.set_column(4, &w.column(1).into_owned());
    match least_squares("dup", &dup, &y) {
        Err(IdentificationError::RankDeficient { what: "dup", condition }) => assert!(condition > 1e8),
        other => panic!("{other:?}"),
    }
}

#[test]
fn noise_free_torques_give_base_parameters_that_predict_the_gravity_elsewhere() {
    let model = drill();
    let base = BaseParameters::of_model(&model);
    let fit = identify::fit_base_parameters(&model, &base, &samples(&model, 12, 3, 0.0)).expect("fit");
    assert!(fit.residual_max < 1e-9, "residual {:e}", fit.residual_max);
    let eq = base.equivalent(fit.x.as_slice()).expect("equivalent parameters");
    let mut d = Data::new(&model);
    let mut rng = UniformStream::new(99);
    for _ in 0..20 {
        let q = rng.pose(&model);
        let err = (base_gravity(&model, &mut d, &eq, &q) - *gravity(&model, &mut d, &q)).amax();
        assert!(err < 1e-9, "gravity predicted off by {err:e} Nm");
    }
    // Too few poses: 12 parameters on 7 joints need ceil(12 / 7) + 1 = 3.
    assert_eq!(base.len(), 12);
    match identify::fit_base_parameters(&model, &base, &samples(&model, 2, 3, 0.0)) {
        Err(IdentificationError::TooFewPoses {
            samples: 2,
            rows: 14,
            params: 12,
            need: 3,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    identify::fit_base_parameters(&model, &base, &samples(&model, 3, 3, 0.0)).expect("3 poses are enough");
}

#[test]
fn the_drill_s_load_data_are_found_and_their_spread_is_what_the_fit_reports() {
    let model = drill();
    // Noise-free: the drill's mass and centre of mass (flange frame) exactly.
    let exact = fit_load_data(&model, &samples(&model, 8, 5, 0.0)).expect("fit");
    assert!((exact.mass - DRILL_MASS).abs() < 1e-10, "{}", exact.mass);
    assert!((exact.cog - Vector3::from(DRILL_COG)).amax() < 1e-10, "{}", exact.cog);
    // With 0.2 Nm of uniform noise: over 300 fits the spread of mass and centre of mass is
    // the standard deviation the fits report (their mean; to 12 %: the spread estimated from
    // 300 fits is itself uncertain by ~4 %, and c = h / m is propagated to first order).
    let poses = samples(&model, 10, 7, 0.0);
    let mut rng = UniformStream::new(13);
    let (mut m, mut c): (Vec<f64>, Vec<Vector3<f64>>) = (Vec::new(), Vec::new());
    let mut reported = (0.0, Vector3::<f64>::zeros());
    for _ in 0..300 {
        let noisy: Vec<_> = poses
            .iter()
            .map(|s| StaticSample {
                q: s.q,
                tau: s.tau + V7::from_fn(|_, _| 0.2 * (2.0 * rng.next_f64() - 1.0)),
            })
            .collect();
        let f = fit_load_data(&model, &noisy).expect("fit");
        m.push(f.mass);
        c.push(f.cog);
        reported.0 += f.mass_std / 300.0;
        reported.1 += f.cog_std / 300.0;
    }
    let spread = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let ratio = |got: f64, want: f64| (got / want - 1.0).abs();
    let sm = spread(&m);
    println!("mass: reported {:.4} kg, spread {sm:.4} kg", reported.0);
    assert!(
        ratio(reported.0, sm) < 0.12,
        "mass: reported {:.4} kg, spread {sm:.4} kg",
        reported.0
    );
    for i in 0..3 {
        let ci: Vec<f64> = c.iter().map(|v| v[i]).collect();
        let sc = spread(&ci);
        println!("cog[{i}]: reported {:.3e} m, spread {sc:.3e} m", reported.1[i]);
        assert!(
            ratio(reported.1[i], sc) < 0.12,
            "cog[{i}]: reported {:.2e} m, spread {sc:.2e} m",
            reported.1[i]
        );
    }
    // No tool (the arm's own torques minus a drill's): the mass comes out negative.
    let bare = iiwa14(InertiaSet::LbrstackCad, ToolKind::None).expect("model");
    let mut d = Data::new(&model);
    let neg: Vec<_> = poses
        .iter()
        .map(|s| StaticSample {
            q: s.q,
            tau: 2.0 * *gravity(&bare, &mut d, &s.q) - s.tau,
        })
        .collect();
    match fit_load_data(&model, &neg) {
        Err(IdentificationError::NoMass { mass, .. }) => assert!((mass + DRILL_MASS).abs() < 1e-9, "{mass}"),
        other => panic!("{other:?}"),
    }
    match fit_load_data(&model, &poses[..1]) {
        Err(IdentificationError::TooFewPoses {
            samples: 1,
            rows: 7,
            params: 4,
            need: 2,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match fit_load_data(&model, &[]) {
        Err(IdentificationError::TooFewPoses {
            samples: 0, rows: 0, ..
        }) => {}
        other => panic!("{other:?}"),
    }
    fit_load_data(&model, &poses[..2]).expect("2 poses are enough");
}

#[test]
fn the_centre_of_mass_spread_is_the_covariance_propagated_through_c_equals_h_over_m() {
    // cov_c = J cov J^T with J = d(h / m) / d[m, h], here by central differences.
    let model = drill();
    let mut rng = UniformStream::new(17);
    let noisy: Vec<_> = samples(&model, 10, 19, 0.0)
        .into_iter()
        .map(|s| StaticSample {
            q: s.q,
            tau: s.tau + V7::from_fn(|_, _| 0.3 * (2.0 * rng.next_f64() - 1.0)),
        })
        .collect();
    let f = fit_load_data(&model, &noisy).expect("fit");
    let x = f.fit.x.clone();
    let c = |x: &DVector<f64>| Vector3::new(x[1], x[2], x[3]) / x[0];
    let mut jac = DMatrix::zeros(3, 4);
    for k in 0..4 {
        let h = 1e-6 * x[k].abs().max(1e-3);
        let (mut a, mut b) = (x.clone(), x.clone());
        a[k] += h;
        b[k] -= h;
        jac.set_column(k, &((c(&a) - c(&b)) / (2.0 * h)));
    }
    let cov = &jac * &f.fit.covariance * jac.transpose();
    for i in 0..3 {
        let want = cov[(i, i)].sqrt();
        assert!(
            (f.cog_std[i] - want).abs() < 1e-6 * want,
            "cog_std[{i}] {} vs {want}",
            f.cog_std[i]
        );
    }
    assert_eq!(f.mass_std, f.fit.std[0]);
}

/// Checks each of `select_poses`'s `count` picks from `candidates` after `fixed` against a
/// brute-force search: the information `1e-6 I + sum R^T R` of the fixed and chosen poses (R:
/// the pose's rows of the base-parameter and tool regressor, assembled here), each pick
/// maximising log det with nalgebra's determinant.
fn check_greedy_choice(model: &Iiwa14, base: &BaseParameters<7>, fixed: &[V7], candidates: &[V7], count: usize) {
    let rows = |q: &V7| {
        let w = stacked_regressor(model, std::slice::from_ref(q));
        let nb = base.len();
        DMatrix::from_fn(7, nb + 4, |j, c| {
            if c < nb {
                w[(j, base.independent[c])]
            } else {
                w[(j, GravityParams::<7>::LEN - 4 + (c - nb))]
            }
        })
    };
    let chosen = select_poses(model, base, fixed, candidates, count);
    assert_eq!(chosen.len(), count);
    let n = base.len() + 4;
    let mut info = DMatrix::<f64>::identity(n, n) * 1e-6;
    for q in fixed {
        info += rows(q).transpose() * rows(q);
    }
    for (step, &pick) in chosen.iter().enumerate() {
        let best = (0..candidates.len())
            .filter(|i| !chosen[..step].contains(i))
            .map(|i| {
                let r = rows(&candidates[i]);
                (i, (&info + r.transpose() * &r).determinant().ln())
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("candidates left");
        assert_eq!(
            pick, best.0,
            "step {step}: picked {pick}, the most informative is {}",
            best.0
        );
        info += rows(&candidates[pick]).transpose() * rows(&candidates[pick]);
    }
}

#[test]
fn each_pose_selected_adds_the_most_information_to_those_before_it() {
    // Greedy D-optimal design (brute force in `check_greedy_choice`): 12 of 40 after one fixed
    // pose, and, where the ridge still dominates and every column of the regressor counts
    // (the tool's included), the first 4 of 8 with nothing fixed, for 12 other draws.
    let model = drill();
    let base = BaseParameters::of_model(&model);
    let mut rng = UniformStream::new(21);
    let candidates: Vec<V7> = (0..40).map(|_| rng.pose(&model)).collect();
    let fixed = [rng.pose(&model)];
    check_greedy_choice(&model, &base, &fixed, &candidates, 12);
    for seed in 100..112 {
        let mut rng = UniformStream::new(seed);
        let few: Vec<V7> = (0..8).map(|_| rng.pose(&model)).collect();
        check_greedy_choice(&model, &base, &[], &few, 4);
    }
    // Asking for more than there are gives each candidate once.
    let all = select_poses(&model, &base, &fixed, &candidates[..4], 10);
    let mut sorted = all.clone();
    sorted.sort();
    assert_eq!(sorted, vec![0, 1, 2, 3]);
}
