//! Identification from joint torques measured at rest: least squares for the base gravity
//! parameters ([`fit_base_parameters`]) and for the tool's load data, mass and centre of mass
//! ([`fit_load_data`]), each with standard deviations, the residual and the condition number
//! of its regressor.
//!
//! At rest `tau = g(q) = Y_g(q) pi` (no velocity, no acceleration, no external force), so `m`
//! poses give `N m` linear equations. With the residual variance
//! `s^2 = |tau - W x|^2 / (N m - n)` the parameter covariance is `s^2 (W^T W)^-1`.

use nalgebra::{DMatrix, DVector, SVector, Vector3, Vector4};

use crate::data::Data;
use crate::regressor::{gravity_regressor, BaseParameters, GravityParams, GravityRegressor};
use crate::robot::RobotModel;

/// One static measurement: the (averaged) joint positions and joint torques at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSample<const N: usize> {
    /// \[rad\]
    pub q: SVector<f64, N>,
    /// \[Nm\]
    pub tau: SVector<f64, N>,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentificationError {
    /// Fewer poses than parameters: the least-squares problem is under-determined.
    #[error("{what}: {samples} poses give {rows} equations for {params} parameters; at least {need} poses are needed")]
    TooFewPoses {
        /// What was being identified (names the fit in the message).
        what: &'static str,
        /// Number of poses given.
        samples: usize,
        /// Number of equations (rows of the stacked regressor) they give.
        rows: usize,
        /// Number of unknown parameters.
        params: usize,
        /// Minimum number of poses for this fit.
        need: usize,
    },
    /// The stacked regressor is rank deficient: some parameter is not excited by the poses.
    #[error("{what}: the regressor of the poses is rank deficient (condition number {condition:e}); choose poses that excite every parameter")]
    RankDeficient {
        /// What was being identified.
        what: &'static str,
        /// Condition number of the stacked regressor.
        condition: f64,
    },
    /// The fit gave a tool mass that is zero or negative (poses too noisy or too few).
    #[error("{what}: the identified tool mass {mass} kg is not positive")]
    NoMass {
        /// What was being identified.
        what: &'static str,
        /// The identified mass \[kg\].
        mass: f64,
    },
}

/// A linear least-squares estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFit {
    /// The estimate.
    pub x: DVector<f64>,
    /// Its standard deviations.
    pub std: DVector<f64>,
    /// `s^2 (W^T W)^-1`.
    pub covariance: DMatrix<f64>,
    /// RMS of the residual torques \[Nm\].
    pub residual_rms: f64,
    /// Largest residual torque \[Nm\].
    pub residual_max: f64,
    /// Ratio of the largest to the smallest singular value of the regressor.
    pub condition: f64,
}

/// Largest condition number accepted.
const MAX_CONDITION: f64 = 1e8;

/// Solves `min |W x - y|` by SVD; `what` names the fit in errors.
pub fn least_squares(what: &'static str, w: &DMatrix<f64>, y: &DVector<f64>) -> Result<LinearFit, IdentificationError> {
    let (m, n) = w.shape();
    let svd = w.clone().svd(true, true);
    let sv = &svd.singular_values;
    let (max, min) = (sv.max(), sv.min());
    let condition = if min > 0.0 { max / min } else { f64::INFINITY };
    if condition > MAX_CONDITION {
        return Err(IdentificationError::RankDeficient { what, condition });
    }
    let x = svd
        .solve(y, 0.0)
        .map_err(|_| IdentificationError::RankDeficient { what, condition })?;
    let r = y - w * &x;
    let dof = (m - n).max(1) as f64;
    let s2 = r.norm_squared() / dof;
    // (W^T W)^-1 = V S^-2 V^T
    let v_t = svd
        .v_t
        .as_ref()
        .ok_or(IdentificationError::RankDeficient { what, condition })?;
    let inv_s2 = DMatrix::from_diagonal(&sv.map(|s| 1.0 / (s * s)));
    let covariance = v_t.transpose() * inv_s2 * v_t * s2;
    let std = DVector::from_fn(n, |i, _| covariance[(i, i)].max(0.0).sqrt());
    Ok(LinearFit {
        x,
        std,
        covariance,
        residual_rms: (r.norm_squared() / m as f64).sqrt(),
        residual_max: r.amax(),
        condition,
    })
}

fn stack_samples<const N: usize>(samples: &[StaticSample<N>]) -> DVector<f64> {
    DVector::from_fn(N * samples.len(), |r, _| samples[r / N].tau[r % N])
}

/// The base gravity parameters `beta` (in the order of `base.independent`) from static
/// samples: `tau = Y_b(q) beta`. `model` gives the kinematics and gravity only.
pub fn fit_base_parameters<const N: usize>(
    model: &RobotModel<N>,
    base: &BaseParameters<N>,
    samples: &[StaticSample<N>],
) -> Result<LinearFit, IdentificationError> {
    let what = "base gravity parameters";
    let need = base.len().div_ceil(N) + 1;
    if samples.len() < need {
        return Err(IdentificationError::TooFewPoses {
            what,
            samples: samples.len(),
            rows: N * samples.len(),
            params: base.len(),
            need,
        });
    }
    let poses: Vec<_> = samples.iter().map(|s| s.q).collect();
    let w = base.base_columns(&crate::regressor::stacked_regressor(model, &poses));
    least_squares(what, &w, &stack_samples(samples))
}

/// Identified load data of the tool.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadData {
    /// \[kg\]
    pub mass: f64,
    /// One standard deviation of `mass` \[kg\], from the residual and the regressor's covariance.
    pub mass_std: f64,
    /// Centre of mass in the flange frame \[m\].
    pub cog: Vector3<f64>,
    /// One standard deviation of each coordinate of `cog` \[m\].
    pub cog_std: Vector3<f64>,
    /// The fit of `[m, m c]`.
    pub fit: LinearFit,
}

/// The tool's mass and centre of mass from static samples, taking `model`'s links as known:
/// `tau - Y_links(q) pi_links = Y_tool(q) [m; m c]` (KUKA's load data determination, Franka's
/// payload estimation). The tool of `model` is ignored. The standard deviation of `c = (m c)/m`
/// is propagated to first order.
pub fn fit_load_data<const N: usize>(
    model: &RobotModel<N>,
    samples: &[StaticSample<N>],
) -> Result<LoadData, IdentificationError> {
    let what = "tool load data";
    if samples.len() < 2 {
        return Err(IdentificationError::TooFewPoses {
            what,
            samples: samples.len(),
            rows: N * samples.len(),
            params: 4,
            need: 2,
        });
    }
    let mut arm = GravityParams::of_model(model);
    arm.tool = Vector4::zeros();
    let mut data = Data::new(model);
    let mut y = GravityRegressor::default();
    let mut w = DMatrix::zeros(N * samples.len(), 4);
    let mut rhs = DVector::zeros(N * samples.len());
    for (k, s) in samples.iter().enumerate() {
        gravity_regressor(model, &mut data, &s.q, &mut y);
        let g_arm = y.torques(&arm);
        for j in 0..N {
            rhs[k * N + j] = s.tau[j] - g_arm[j];
            for c in 0..4 {
                w[(k * N + j, c)] = y.tool[(j, c)];
            }
        }
    }
    let fit = least_squares(what, &w, &rhs)?;
    let mass = fit.x[0];
    if mass <= 0.0 {
        return Err(IdentificationError::NoMass { what, mass });
    }
    let h = Vector3::new(fit.x[1], fit.x[2], fit.x[3]);
    let cog = h / mass;
    // d c / d [m, h] = [-h/m^2, I/m]
    let mut jac = DMatrix::zeros(3, 4);
    for i in 0..3 {
        jac[(i, 0)] = -h[i] / (mass * mass);
        jac[(i, i + 1)] = 1.0 / mass;
    }
    let cov_c = &jac * &fit.covariance * jac.transpose();
    Ok(LoadData {
        mass,
        mass_std: fit.std[0],
        cog,
        cog_std: Vector3::from_fn(|i, _| cov_c[(i, i)].max(0.0).sqrt()),
        fit,
    })
}

/// Gravity torques of identified base parameters at `q` (for checks; the controller uses the
/// allocation-free [`GravityRegressor::torques`] with [`BaseParameters::equivalent`]).
pub fn base_gravity<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    equivalent: &GravityParams<N>,
    q: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut y = GravityRegressor::default();
    gravity_regressor(model, data, q, &mut y);
    y.torques(equivalent)
}

/// Picks `count` of `candidates` for identification, greedily maximising the information
/// `log det(Y_b^T Y_b + Y_t^T Y_t)` of the base parameters and the tool's load data (D-optimal
/// design: each next pose adds the most information to those already chosen), after `fixed`
/// poses that are taken anyway. Returns indices into `candidates` in the order chosen.
pub fn select_poses<const N: usize>(
    model: &RobotModel<N>,
    base: &BaseParameters<N>,
    fixed: &[SVector<f64, N>],
    candidates: &[SVector<f64, N>],
    count: usize,
) -> Vec<usize> {
    let nb = base.len();
    let n = nb + 4;
    let rows = |q: &SVector<f64, N>| {
        let w = crate::regressor::stacked_regressor(model, std::slice::from_ref(q));
        let mut r = DMatrix::zeros(N, n);
        for j in 0..N {
            for (c, &k) in base.independent.iter().enumerate() {
                r[(j, c)] = w[(j, k)];
            }
            for c in 0..4 {
                r[(j, nb + c)] = w[(j, GravityParams::<N>::LEN - 4 + c)];
            }
        }
        r
    };
    let cand: Vec<DMatrix<f64>> = candidates.iter().map(rows).collect();
    // A small ridge keeps the first picks comparable while the information is still singular.
    let mut info = DMatrix::identity(n, n) * 1e-6;
    for q in fixed {
        let r = rows(q);
        info += r.transpose() * &r;
    }
    let mut chosen = Vec::new();
    while chosen.len() < count.min(candidates.len()) {
        let mut best = (f64::NEG_INFINITY, usize::MAX);
        for (i, r) in cand.iter().enumerate() {
            if chosen.contains(&i) {
                continue;
            }
            let m = &info + r.transpose() * r;
            let ld = m
                .cholesky()
                .map_or(f64::NEG_INFINITY, |c| 2.0 * c.l().diagonal().map(f64::ln).sum());
            if ld > best.0 {
                best = (ld, i);
            }
        }
        if best.1 == usize::MAX {
            break;
        }
        info += cand[best.1].transpose() * &cand[best.1];
        chosen.push(best.1);
    }
    chosen
}
