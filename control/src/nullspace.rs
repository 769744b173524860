//! Nullspace control (3.41)-(3.45): `tau_n = M (I - J^+ J) v_n`, computed once per step for
//! any number of paths (4.16).

use nalgebra::{SMatrix, SVector};

use crate::params::{NullspaceKind, NullspaceParams};

/// Closest distance to a limit at which the barrier is evaluated \[rad\] (beyond it the barrier
/// saturates instead of going to infinity).
pub const BARRIER_MIN_DISTANCE: f64 = 1e-3;

/// The joint-limit barrier spring `tau_kn(q)` (3.44).
pub fn barrier<const N: usize>(
    q: &SVector<f64, N>,
    q_min: &SVector<f64, N>,
    q_max: &SVector<f64, N>,
    p: &NullspaceParams,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let width = p.barrier_fraction * (q_max[i] - q_min[i]);
        let (lo, hi) = (q[i] - q_min[i], q_max[i] - q[i]);
        if lo < width {
            let d = lo.max(BARRIER_MIN_DISTANCE);
            p.k_barrier * (1.0 / (d * d) - 1.0 / (width * width))
        } else if hi < width {
            let d = hi.max(BARRIER_MIN_DISTANCE);
            p.k_barrier * (1.0 / (width * width) - 1.0 / (d * d))
        } else {
            0.0
        }
    })
}

/// The nullspace acceleration input `v_n` (3.43) / (3.45).
pub fn nullspace_input<const N: usize>(
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    q_rest: &SVector<f64, N>,
    q_min: &SVector<f64, N>,
    q_max: &SVector<f64, N>,
    p: &NullspaceParams,
) -> SVector<f64, N> {
    let mut v = -p.damping * qd;
    if matches!(p.kind, NullspaceKind::Pd | NullspaceKind::PdAndBarrier) {
        v -= p.k_pd * (q - q_rest);
    }
    if matches!(p.kind, NullspaceKind::Barrier | NullspaceKind::PdAndBarrier) {
        v += barrier(q, q_min, q_max, p);
    }
    v
}

/// `(I - J^+ J) v_n`: the part of `v_n` that does not move the TCP.
pub fn project<const N: usize>(
    j: &SMatrix<f64, 6, N>,
    pinv: &SMatrix<f64, N, 6>,
    v_n: &SVector<f64, N>,
) -> SVector<f64, N> {
    v_n - pinv * (j * v_n)
}
