//! Mathematical identities of the rigid-body algorithms, checked at random states against
//! finite differences and against each other.
//!
//! Finite-difference tolerances: central differences with step h have truncation error
//! ~h^2/6 |f'''| and round-off ~eps |f| / h. With h = 1e-5 and quantities of order 1-100
//! (M entries up to ~5 kg m^2, g up to ~100 Nm), both are below ~1e-8; the tolerances below are
//! 1e-6 relative to the quantity's scale, far below any modelling error (a wrong sign, axis or
//! lever arm shows up at >= 1e-3).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};
use pathsnap_models::spatial::stack;
use pathsnap_models::*;
use proptest::prelude::*;

type V7 = SVector<f64, 7>;
const H: f64 = 1e-5;

fn models() -> Vec<Iiwa14> {
    let mut v = Vec::new();
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            v.push(iiwa14(set, tool).expect("model"));
        }
    }
    v
}

fn arb_state() -> impl Strategy<Value = (V7, V7, V7)> {
    let q = proptest::array::uniform7(-2.0f64..2.0);
    let v = proptest::array::uniform7(-1.5f64..1.5);
    let a = proptest::array::uniform7(-3.0f64..3.0);
    (q, v, a).prop_map(|(q, v, a)| (V7::from(q), V7::from(v), V7::from(a)))
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 48,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// vee(A) for a (near) skew-symmetric A.
fn vee(a: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(a[(2, 1)] - a[(1, 2)], a[(0, 2)] - a[(2, 0)], a[(1, 0)] - a[(0, 1)])
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn jacobian_matches_finite_differences_of_fk((q, _v, _a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let j = *tcp_jacobian(&model, &mut d, &q);
            let rot = d.tcp_rot;
            for i in 0..7 {
                let mut qp = q; qp[i] += H;
                let mut qm = q; qm[i] -= H;
                forward_kinematics(&model, &mut d, &qp);
                let (pp, rp) = (d.tcp_pos, d.tcp_rot);
                forward_kinematics(&model, &mut d, &qm);
                let (pm, rm) = (d.tcp_pos, d.tcp_rot);
                let dp = (pp - pm) / (2.0 * H);
                // [w]x = Rdot R^T (2.7)
                let w = vee(&((rp - rm) / (2.0 * H) * rot.transpose()));
                let fd = stack(&dp, &w);
                let err = (fd - j.column(i)).abs().max();
                prop_assert!(err < 1e-8, "{}: column {i} error {err:e}", model.name());
            }
        }
    }

    #[test]
    fn jdot_qdot_matches_finite_difference_of_j_qdot((q, v, _a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let jd = *jdot_qdot(&model, &mut d, &q, &v);
            let jp = *tcp_jacobian(&model, &mut d, &(q + H * v));
            let jm = *tcp_jacobian(&model, &mut d, &(q - H * v));
            let fd: Vector6<f64> = (jp * v - jm * v) / (2.0 * H);
            let err = (fd - jd).abs().max();
            prop_assert!(err < 1e-6 * (1.0 + jd.norm()), "{}: error {err:e}", model.name());
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((q, _v, _a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let m = *crba(&model, &mut d, &q);
            prop_assert!((m - m.transpose()).abs().max() == 0.0);
            let eig = m.symmetric_eigenvalues();
            prop_assert!(eig.min() > 1e-4, "{}: smallest eigenvalue {}", model.name(), eig.min());
        }
    }

    #[test]
    fn coriolis_satisfies_mdot_equals_c_plus_ct((q, v, _a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let c = *coriolis_matrix(&model, &mut d, &q, &v);
            let mp = *crba(&model, &mut d, &(q + H * v));
            let mm = *crba(&model, &mut d, &(q - H * v));
            let mdot: SMatrix<f64, 7, 7> = (mp - mm) / (2.0 * H);
            // Entry-wise Mdot = C + C^T, hence qd^T (Mdot - 2C) qd = 0.
            let err = (mdot - c - c.transpose()).abs().max();
            prop_assert!(err < 1e-7, "{}: Mdot - C - C^T = {err:e}", model.name());
            let skew = v.dot(&((mdot - 2.0 * c) * v));
            prop_assert!(skew.abs() < 1e-7 * (1.0 + v.norm_squared()), "{}: qd^T(Mdot-2C)qd = {skew:e}", model.name());
        }
    }

    #[test]
    fn rnea_equals_m_qdd_plus_c_qd_plus_g_and_forward_dynamics_inverts_it((q, v, a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let tau = *rnea(&model, &mut d, &q, &v, &a);
            compute_all_terms(&model, &mut d, &q, &v);
            let sum = d.mass_matrix * a + d.coriolis * v + d.gravity;
            let err = (tau - sum).abs().max();
            prop_assert!(err < 1e-10 * (1.0 + tau.norm()), "{}: {err:e}", model.name());
            let qdd = *forward_dynamics(&model, &mut d, &q, &v, &tau).expect("spd");
            let err = (qdd - a).abs().max();
            prop_assert!(err < 1e-9, "{}: fd(rnea(a)) - a = {err:e}", model.name());
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy((q, _v, _a) in arb_state()) {
        for model in models() {
            let mut d = Data::new(&model);
            let g = *gravity(&model, &mut d, &q);
            for i in 0..7 {
                let mut qp = q; qp[i] += H;
                let mut qm = q; qm[i] -= H;
                let fd = (potential_energy(&model, &mut d, &qp) - potential_energy(&model, &mut d, &qm)) / (2.0 * H);
                prop_assert!((fd - g[i]).abs() < 1e-6, "{}: joint {i}: fd {fd} vs g {}", model.name(), g[i]);
            }
        }
    }

    #[test]
    fn tool_weight_adds_exactly_j_cog_transpose_times_weight((q, _v, _a) in arb_state()) {
        for set in InertiaSet::ALL {
            let bare = iiwa14(set, ToolKind::None).expect("model");
            let drill = iiwa14(set, ToolKind::Drill).expect("model");
            let mut d = Data::new(&drill);
            let g_bare = *gravity(&bare, &mut d, &q);
            let g_drill = *gravity(&drill, &mut d, &q);
            // J_cog^T W for the tool's weight W = m g (downwards) acting at its COG on the last link.
            forward_kinematics(&drill, &mut d, &q);
            let cog = d.link_pos[6] + d.link_rot[6] * drill.tool_cog_in_last_link().expect("tool");
            let weight = iiwa14::DRILL_MASS * drill.gravity();
            let mut jt_f = V7::zeros();
            add_point_wrench_torques(&d, 6, &cog, &stack(&weight, &Vector3::zeros()), &mut jt_f);
            // g = dV/dq is the torque that *holds* the weight: g_drill - g_bare = -J_cog^T (m g).
            let err = (g_drill - g_bare + jt_f).abs().max();
            prop_assert!(err < 1e-12, "{set:?}: {err:e}");
        }
    }

    #[test]
    fn tcp_wrench_gives_j_transpose_f((q, _v, _a) in arb_state(), f in proptest::array::uniform6(-50.0f64..50.0)) {
        for model in models() {
            let mut d = Data::new(&model);
            let j = *tcp_jacobian(&model, &mut d, &q);
            let w = Vector6::from(f);
            let tau = tcp_wrench_torques(&d, &w);
            let err = (tau - j.transpose() * w).abs().max();
            prop_assert!(err < 1e-12, "{}: {err:e}", model.name());
        }
    }
}

#[test]
fn flange_at_zero_configuration_is_at_1332_mm() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::None).expect("model");
    let mut d = Data::new(&model);
    forward_kinematics(&model, &mut d, &V7::zeros());
    assert!(
        (d.flange_pos - Vector3::new(0.0, 0.0, 1.332)).norm() < 1e-12,
        "{}",
        d.flange_pos
    );
    let drill = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    forward_kinematics(&drill, &mut d, &V7::zeros());
    assert!(
        (d.tcp_pos - Vector3::new(0.0, 0.0, 1.462)).norm() < 1e-12,
        "{}",
        d.tcp_pos
    );
}

#[test]
fn a_wrench_on_a_link_moves_only_the_joints_before_it_and_a_link_past_the_last_is_the_last() {
    // `J_p^T w` for a point on link k: the joints after k carry nothing; the columns up to k
    // are the TCP Jacobian's when the point is the TCP. A link index past the last one is
    // taken as the last link.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&model);
    let q = V7::from([0.3, -0.7, 0.4, 1.2, -0.5, 0.8, 0.2]);
    let j = *tcp_jacobian(&model, &mut d, &q);
    let w = Vector6::new(3.0, -7.0, 11.0, 0.5, -1.5, 2.0);
    let full = j.transpose() * w;
    for link in 0..7 {
        let mut tau = V7::zeros();
        add_point_wrench_torques(&d, link, &d.tcp_pos, &w, &mut tau);
        for i in 0..7 {
            let want = if i <= link { full[i] } else { 0.0 };
            assert!(
                (tau[i] - want).abs() < 1e-12,
                "link {link}, joint {i}: {} vs {want}",
                tau[i]
            );
        }
    }
    for link in [7, 8, 100] {
        let mut tau = V7::zeros();
        add_point_wrench_torques(&d, link, &d.tcp_pos, &w, &mut tau);
        assert!((tau - full).amax() < 1e-12, "link {link}");
    }
}
