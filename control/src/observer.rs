//! Momentum observer (4.24)-(4.27) for the external joint torque, and the TCP wrench estimate.
//!
//! With `p = M(q) qdot` and `Mdot = C + C^T`, `pdot = C^T qdot - g + tau + tau_e` (4.24). The
//! observer `p_est_dot = C^T qdot - g + tau + tau_e_est`, `tau_e_est = K_O (p - p_est)` (4.25)
//! gives `tau_e_est_dot = K_O (tau_e - tau_e_est)` (4.26): a first-order lag with time constant
//! `1/K_O`. In discrete time, with the torque `tau` applied over the last period `dt`,
//!
//! `tau_e_raw = (p_k - p_{k-1}) / dt - (d_k + d_{k-1}) / 2 - tau`,  `d = C^T qdot - g`,
//! `tau_e_est_k = e^{-K_O dt} tau_e_est_{k-1} + (1 - e^{-K_O dt}) tau_e_raw`,
//!
//! the exact discretisation of the lag (the Euler form of (4.25) has factor `1 - K_O dt`),
//! with the drift integrated by the trapezoidal rule.

use nalgebra::{SMatrix, SVector, Vector6};
use serde::{Deserialize, Serialize};

/// Observer state (what a snapshot stores).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ObserverState<const N: usize> {
    /// Momentum `M q_dot` of the previous step \[Nms\] (None before the first step).
    pub p_prev: Option<SVector<f64, N>>,
    /// The drift term `C^T q_dot - g + tau` of the previous step \[Nm\] (4.24).
    pub drift_prev: SVector<f64, N>,
    /// The estimate `tau_e_est`.
    pub tau_est: SVector<f64, N>,
    /// The bias removed from the estimate (see [`MomentumObserver::calibrate_bias`]).
    pub bias: SVector<f64, N>,
    /// Low-passed TCP wrench estimate (when the low-pass is on).
    pub wrench_filtered: Vector6<f64>,
}

impl<const N: usize> ObserverState<N> {
    /// The state before the first step.
    pub fn new() -> Self {
        Self {
            p_prev: None,
            drift_prev: SVector::zeros(),
            tau_est: SVector::zeros(),
            bias: SVector::zeros(),
            wrench_filtered: Vector6::zeros(),
        }
    }

    /// One observer step with gain `K_O = gain I` at the measured state: `mass`, `coriolis`,
    /// `gravity` at `(q, qdot)`, `tau_applied` the torque commanded over the last period of
    /// length `dt`. Returns the estimated external joint torque (bias removed).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        gain: f64,
        dt: f64,
        mass: &SMatrix<f64, N, N>,
        coriolis: &SMatrix<f64, N, N>,
        gravity: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau_applied: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let p = mass * qd;
        let drift = coriolis.tr_mul(qd) - gravity;
        if let Some(p_prev) = self.p_prev {
            let raw = (p - p_prev) / dt - 0.5 * (drift + self.drift_prev) - tau_applied;
            let alpha = 1.0 - (-gain * dt).exp();
            self.tau_est += alpha * (raw - self.tau_est);
        }
        self.p_prev = Some(p);
        self.drift_prev = drift;
        self.tau_est - self.bias
    }
}

impl<const N: usize> Default for ObserverState<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// The momentum observer (a gain and its state; the controller keeps the two apart).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentumObserver<const N: usize> {
    /// Observer gain `K_O = k I` [1/s].
    pub gain: f64,
    /// Its state (momentum, drift, estimate, bias).
    pub state: ObserverState<N>,
}

impl<const N: usize> MomentumObserver<N> {
    /// An observer with gain `K_O = gain I` [1/s] before its first step.
    pub fn new(gain: f64) -> Self {
        Self {
            gain,
            state: ObserverState::new(),
        }
    }

    /// One observer step at the measured state: `mass`, `coriolis`, `gravity` at `(q, qdot)`,
    /// `tau_applied` the torque commanded over the last period of length `dt`. Returns the
    /// estimated external joint torque (bias removed).
    pub fn update(
        &mut self,
        dt: f64,
        mass: &SMatrix<f64, N, N>,
        coriolis: &SMatrix<f64, N, N>,
        gravity: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau_applied: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.state
            .update(self.gain, dt, mass, coriolis, gravity, qd, tau_applied)
    }

    /// Takes the current estimate as a constant bias (call at rest with no contact): model
    /// errors then cancel in later estimates.
    pub fn calibrate_bias(&mut self) {
        self.state.bias = self.state.tau_est;
    }

    /// Back to the state before the first step, keeping the gain (bias and estimate zero).
    pub fn reset(&mut self) {
        *self = Self::new(self.gain);
    }
}
/// Parameters of the estimate handed to the belief system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverParams {
    /// `K_O` [1/s]. The thesis gives no value; 25/s (time constant 40 ms) passes a human push
    /// within ~0.1 s and attenuates a 23 Hz drill ripple (1400 rpm) to ~17 %.
    pub gain: f64,
    /// Translational force below which no force is considered applied (Section 4.2.1: 5 N).
    pub force_threshold: f64,
    /// Optional deadband \[N\] subtracted from the force magnitude before the belief system.
    pub deadband: f64,
    /// Optional first-order low-pass \[Hz\] on the TCP wrench estimate (None = off).
    pub lowpass_hz: Option<f64>,
}

impl Default for ObserverParams {
    fn default() -> Self {
        Self {
            gain: 25.0,
            force_threshold: 5.0,
            deadband: 0.0,
            lowpass_hz: None,
        }
    }
}
