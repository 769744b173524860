//! The reachability check of a transition's target: damped least-squares inverse kinematics
//! with joint-centring in the nullspace, within the joint limits less a margin.

mod common;

use common::*;
use nalgebra::{SMatrix, UnitQuaternion, Vector3, Vector6};
use pathsnap_control::reachability::*;
use pathsnap_models::{forward_kinematics, iiwa14, kinematics::tcp_jacobian, Data, InertiaSet, ToolKind};

fn model() -> pathsnap_models::Iiwa14 {
    iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model")
}

fn pose(model: &pathsnap_models::Iiwa14, q: &V7) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    (d.tcp_pos, pathsnap_control::rotation::quat_from_matrix(&d.tcp_rot))
}

/// `(lo, hi)`: the joint limits less the margin.
fn limits(model: &pathsnap_models::Iiwa14) -> (V7, V7) {
    (
        model.q_min().add_scalar(IK_LIMIT_MARGIN),
        model.q_max().add_scalar(-IK_LIMIT_MARGIN),
    )
}

#[test]
fn the_start_is_clamped_into_the_limits_less_the_margin() {
    let m = model();
    let (lo, hi) = limits(&m);
    assert_eq!(IkSearch::new(&m, m.q_max()).q, hi);
    assert_eq!(IkSearch::new(&m, m.q_min()).q, lo);
    assert_eq!(IkSearch::new(&m, &q_start()).q, q_start());
    assert!((IK_LIMIT_MARGIN - 2f64.to_radians()).abs() < 1e-17);
}

#[test]
fn poses_of_configurations_within_the_limits_are_found_from_elsewhere() {
    // Targets: the poses of 24 configurations spread over the ranges (within the margin),
    // one of them the start's position with the drill turned by 0.3 rad; the search starts
    // at q_start, and once at the stretched (singular) arm q = 0, where J J^T is singular and
    // only the damping makes the step defined.
    let m = model();
    let (lo, hi) = limits(&m);
    let mut d = Data::new(&m);
    let mut cases: Vec<(V7, Vector3<f64>, UnitQuaternion<f64>)> = Vec::new();
    for k in 0..24 {
        // Configurations within the middle 60 % of each range, around the start pose.
        let q = V7::from_fn(|i, _| {
            let s = 0.3 * ((1.7 * (k as f64 + 1.0) * (i as f64 + 1.0)).sin());
            (q_start()[i] + s * (hi[i] - lo[i]) * 0.5).clamp(lo[i] + 0.2, hi[i] - 0.2)
        });
        let (p, r) = pose(&m, &q);
        cases.push((q_start(), p, r));
    }
    let (p0, r0) = pose(&m, &q_start());
    cases.push((
        q_start(),
        p0,
        UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.0, 0.0)) * r0,
    ));
    cases.push((V7::zeros(), p0, r0));
    for (i, (start, p, r)) in cases.iter().enumerate() {
        let mut s = IkSearch::new(&m, start);
        assert_eq!(s.iterate(&m, &mut d, p, r, IK_ITERATIONS), Reach::Reachable, "case {i}");
        let (pf, rf) = pose(&m, &s.q);
        assert!(
            (pf - p).norm() < 1e-4,
            "case {i}: position off by {:.2e} m",
            (pf - p).norm()
        );
        assert!(
            rf.angle_to(r) < 1e-3,
            "case {i}: rotation off by {:.2e} rad",
            rf.angle_to(r)
        );
        assert!(
            (0..7).all(|j| s.q[j] >= lo[j] && s.q[j] <= hi[j]),
            "case {i}: solution outside the limits less the margin: {:?}",
            s.q.as_slice()
        );
        assert!(s.iterations <= IK_ITERATIONS);
        assert!(
            reachable(&m, &mut d, start, p, r),
            "case {i}: the whole search disagrees"
        );
    }
}

#[test]
fn a_pose_out_of_reach_is_refused_after_the_whole_budget_spread_over_steps() {
    let m = model();
    let mut d = Data::new(&m);
    let far = Vector3::new(2.0, 0.0, 0.5);
    let r = UnitQuaternion::identity();
    assert!(!reachable(&m, &mut d, &q_start(), &far, &r));
    // IK_ITERATIONS_PER_STEP per control step: pending until the budget is spent.
    let mut s = IkSearch::new(&m, &q_start());
    let steps = IK_ITERATIONS / IK_ITERATIONS_PER_STEP;
    for k in 1..steps {
        assert_eq!(
            s.iterate(&m, &mut d, &far, &r, IK_ITERATIONS_PER_STEP),
            Reach::Pending,
            "step {k}"
        );
        assert_eq!(s.iterations, k * IK_ITERATIONS_PER_STEP);
    }
    assert_eq!(
        s.iterate(&m, &mut d, &far, &r, IK_ITERATIONS_PER_STEP),
        Reach::Unreachable
    );
    assert_eq!(s.iterations, IK_ITERATIONS);
    assert_eq!(s.iterate(&m, &mut d, &far, &r, 1), Reach::Unreachable);
}

#[test]
fn one_iteration_is_the_damped_least_squares_step_with_joint_centring() {
    // dq = J_l^+ e + (I - J_l^+ J) c, J_l^+ = V diag(s / (s^2 + 1e-4)) U^T (the damped
    // pseudoinverse from the SVD), e = [p - y; log(R R_y^T)], c = (mid - q) / (2 range^2),
    // then scaled to at most 0.2 rad on any joint and clamped into the limits less the margin.
    let m = model();
    let (lo, hi) = limits(&m);
    let mut d = Data::new(&m);
    let (p0, r0) = pose(&m, &q_start());
    for (k, (dp, dr)) in [
        (Vector3::new(0.01, -0.02, 0.005), Vector3::new(0.02, 0.0, -0.03)),
        (Vector3::new(-0.3, 0.2, -0.1), Vector3::new(0.0, 0.5, 0.0)),
    ]
    .into_iter()
    .enumerate()
    {
        let (p, r) = (p0 + dp, UnitQuaternion::from_scaled_axis(dr) * r0);
        let q = q_start() + V7::from_fn(|i, _| 0.1 * ((i + k) as f64).cos());
        let mut s = IkSearch::new(&m, &q);
        assert_eq!(s.iterate(&m, &mut d, &p, &r, 1), Reach::Pending);
        let j: SMatrix<f64, 6, 7> = *tcp_jacobian(&m, &mut d, &q);
        let (y, ry) = pose(&m, &q);
        let e_r = (r * ry.inverse()).scaled_axis();
        let e = Vector6::new(p.x - y.x, p.y - y.y, p.z - y.z, e_r.x, e_r.y, e_r.z);
        let svd = j.svd(true, true);
        let sigma = svd.singular_values.map(|x| x / (x * x + 1e-4));
        let jl = svd.v_t.expect("V").transpose()
            * SMatrix::<f64, 6, 6>::from_diagonal(&sigma)
            * svd.u.expect("U").transpose();
        let mid = 0.5 * (lo + hi);
        let c = (mid - q).component_div(&(hi - lo).map(|x| 2.0 * x * x));
        let mut dq = jl * e + (SMatrix::<f64, 7, 7>::identity() - jl * j) * c;
        let big = dq.amax();
        if big > 0.2 {
            dq *= 0.2 / big;
        }
        assert_eq!(big > 0.2, k == 1, "case {k}: the step {big} is (not) scaled");
        let want = (q + dq).zip_zip_map(&lo, &hi, |x, l, h| x.clamp(l, h));
        let err = (s.q - want).amax();
        println!("case {k}: |q1 - DLS step| = {err:.1e} (step {big:.3} rad)");
        assert!(err < 1e-13, "case {k}: {:?} vs {:?}", s.q.as_slice(), want.as_slice());
        assert!((s.q - q).amax() <= 0.2 + 1e-15);
    }
}
