//! The in-place Cholesky factorisation and solve against their definitions, and the Coriolis
//! matrix against the RNEA's velocity terms (`C(q, qd) qd = RNEA(q, qd, 0) - g(q)`: the
//! identity Mdot = C + C^T leaves any skew-symmetric error of C unseen).

use nalgebra::{SMatrix, SVector};
use pathsnap_models::*;

type V7 = SVector<f64, 7>;

#[test]
fn the_coriolis_matrix_times_qd_is_the_rnea_velocity_term() {
    let mut s = UniformStream::new(3);
    let mut worst = 0.0f64;
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            let model = iiwa14(set, tool).expect("model");
            let mut d = Data::new(&model);
            for _ in 0..10 {
                let q = s.pose(&model);
                let v = V7::from_fn(|_, _| 4.0 * s.next_f64() - 2.0);
                let bias = *rnea(&model, &mut d, &q, &v, &V7::zeros());
                let g = *gravity(&model, &mut d, &q);
                let cv = *coriolis_matrix(&model, &mut d, &q, &v) * v;
                let err = (cv - (bias - g)).norm() / (bias - g).norm();
                worst = worst.max(err);
                assert!(
                    err < 1e-10,
                    "{set:?} {tool:?}: |C qd - (rnea(q, qd, 0) - g)| = {err:e} (relative)"
                );
            }
        }
    }
    println!("C qd vs the RNEA's velocity terms: {worst:.1e} (relative)");
}

#[test]
fn cholesky_factors_and_solves_spd_matrices_and_refuses_the_others() {
    let mut s = UniformStream::new(9);
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&model);
    for _ in 0..10 {
        // The mass matrix at a random pose: symmetric positive definite.
        let q = s.pose(&model);
        let m = *crba(&model, &mut d, &q);
        let mut l = SMatrix::<f64, 7, 7>::zeros();
        cholesky(&m, &mut l).expect("spd");
        let lower = l.lower_triangle();
        let e_factor = (lower * lower.transpose() - m).norm() / m.norm();
        assert!(e_factor < 1e-14, "|L L^T - M| / |M| = {e_factor:e}");
        let b = V7::from_fn(|_, _| 2.0 * s.next_f64() - 1.0);
        let mut x = b;
        solve_spd(&mut d, &m, &mut x).expect("spd");
        let e_solve = (m * x - b).norm() / b.norm();
        assert!(e_solve < 1e-12, "|M x - b| / |b| = {e_solve:e}");
    }
    // Not positive definite: the failing pivot is named; NaN is refused too.
    let mut a = SMatrix::<f64, 3, 3>::identity();
    a[(1, 1)] = -1.0;
    let mut l = SMatrix::<f64, 3, 3>::zeros();
    assert_eq!(cholesky(&a, &mut l), Err(NotPositiveDefinite { pivot: 1 }));
    a[(1, 1)] = 1.0;
    a[(2, 2)] = f64::NAN;
    assert_eq!(cholesky(&a, &mut l), Err(NotPositiveDefinite { pivot: 2 }));
}
