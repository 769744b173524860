//! Forward dynamics `qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))` by CRBA, RNEA bias and an
//! in-place Cholesky factorisation (allocation-free, fixed size).

use nalgebra::{SMatrix, SVector};

use crate::data::Data;
use crate::robot::RobotModel;

/// The mass matrix (or a matrix derived from it) was not positive definite, which for a
/// validated model only happens with non-finite states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("matrix not positive definite at pivot {pivot} (non-finite state?)")]
pub struct NotPositiveDefinite {
    /// Index of the first pivot of the Cholesky factorisation that was not positive.
    pub pivot: usize,
}

/// Cholesky `A = L L^T` into `l` (lower triangle; the upper triangle is left untouched).
#[inline]
pub fn cholesky<const N: usize>(a: &SMatrix<f64, N, N>, l: &mut SMatrix<f64, N, N>) -> Result<(), NotPositiveDefinite> {
    for j in 0..N {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        // Also rejects NaN.
        if d.is_nan() || d <= 0.0 {
            return Err(NotPositiveDefinite { pivot: j });
        }
        let djj = d.sqrt();
        l[(j, j)] = djj;
        let inv = 1.0 / djj;
        for i in (j + 1)..N {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s * inv;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place.
#[inline]
pub fn cholesky_solve<const N: usize>(l: &SMatrix<f64, N, N>, b: &mut SVector<f64, N>) {
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in (i + 1)..N {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Solves `A x = b` for a symmetric positive definite `A` using the workspace's factor storage.
pub fn solve_spd<const N: usize>(
    data: &mut Data<N>,
    a: &SMatrix<f64, N, N>,
    b: &mut SVector<f64, N>,
) -> Result<(), NotPositiveDefinite> {
    cholesky(a, &mut data.chol)?;
    cholesky_solve(&data.chol, b);
    Ok(())
}

/// The terms of the equations of motion at `(q, qd)`: kinematics, velocities, the mass matrix
/// the bias `C(q, qd) qd + g(q)` (by the RNEA at zero acceleration) and g(q). Writes
/// `data.mass_matrix`, `data.bias`, `data.gravity` and everything [`forward_kinematics`](crate::forward_kinematics) writes.
pub fn dynamics_terms<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) {
    crate::bundle::kinematics_mass_gravity(model, data, q, qd);
    crate::rnea::rnea_at_current(model, data, qd, &SVector::zeros(), true);
    data.bias = data.tau;
}

/// Forward dynamics for joint torques `tau` (which include any external joint torques).
/// Writes `data.qdd` and everything [`dynamics_terms`] writes.
pub fn forward_dynamics<'a, const N: usize>(
    model: &RobotModel<N>,
    data: &'a mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    tau: &SVector<f64, N>,
) -> Result<&'a SVector<f64, N>, NotPositiveDefinite> {
    dynamics_terms(model, data, q, qd);
    let mut rhs = tau - data.bias;
    cholesky(&data.mass_matrix, &mut data.chol)?;
    cholesky_solve(&data.chol, &mut rhs);
    data.qdd = rhs;
    Ok(&data.qdd)
}
