//! The algorithms allocate nothing after the model and workspace are built.

use nalgebra::{SVector, Vector6};
use pathsnap_models::*;
use pathsnap_testutil::{allocations_during, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn ten_thousand_dynamics_calls_allocate_nothing() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&model);
    let mut y = GravityRegressor::default();
    let pi = GravityParams::of_model(&model);
    let n = allocations_during(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            let s = k as f64 * 1e-4;
            let q = SVector::<f64, 7>::from_fn(|i, _| (s + i as f64).sin());
            let qd = SVector::<f64, 7>::from_fn(|i, _| (s * 2.0 + i as f64).cos());
            forward_kinematics(&model, &mut d, &q);
            acc += tcp_jacobian(&model, &mut d, &q)[(0, 0)];
            acc += jdot_qdot(&model, &mut d, &q, &qd)[0];
            acc += rnea(&model, &mut d, &q, &qd, &qd)[0];
            acc += crba(&model, &mut d, &q)[(0, 0)];
            acc += coriolis_matrix(&model, &mut d, &q, &qd)[(0, 0)];
            acc += gravity(&model, &mut d, &q)[0];
            compute_all_terms(&model, &mut d, &q, &qd);
            acc += forward_dynamics(&model, &mut d, &q, &qd, &qd)
                .map(|x| x[0])
                .unwrap_or(0.0);
            acc += tcp_wrench_torques(&d, &Vector6::repeat(1.0))[0];
            acc += d.tcp_quat_wxyz()[0];
            gravity_regressor(&model, &mut d, &q, &mut y);
            acc += y.torques(&pi)[1];
        }
        acc
    });
    assert_eq!(n, 0, "allocations in 10,000 dynamics calls");
}

#[test]
fn the_counter_sees_allocations() {
    // Guards the test above against a counter that never counts.
    let n = allocations_during(|| vec![1u8; 16]);
    assert!(n >= 1);
}
