//! External-torque feedback that stays passive in contact.
//!
//! The thesis's law with feedback, (3.32) and (3.38), cancels the measured external torque
//! and lets the force act on the virtual mass `M^d`: per task direction, with the robot's
//! apparent mass `m` there and `r = m / M^d`,
//!
//! `u = r (f - D x_dot - K x) - f`
//!
//! (the task-space force the torque produces). With `f` measured exactly and instantly this is
//! the desired impedance `M^d x_ddot + D x_dot + K x = f`. But for translation `r` is 3-15
//! (the iiwa with the drill has an apparent TCP mass of several kg, `M^d` = 1 kg), so a force
//! step — the bit touching the panel — becomes an `(r - 1)`-fold torque step at once (115 Nm
//! in the Path Switch experiment), and the drill's thrust ripple is amplified into chatter.
//!
//! pathsnap feeds back a low-passed translational force `f_f = L(s) f`, `L = w_c / (s + w_c)`.
//! The port impedance of one direction is then
//!
//! `Z(s) = (m s + r D + r K / s) (s + w_c) / (s + r w_c)`,
//!
//! whose real part on `s = j w` is, up to a positive factor,
//! `w^2 (r D - (r - 1) w_c m) + r w_c (r D w_c + (r - 1) K)`. For `r > 1` both terms are
//! non-negative for all `w` exactly when
//!
//! `w_c <= D / (m - M^d)`:
//!
//! the controller is passive, hence stable against any passive environment (the plywood, a
//! stiff wall, a person's arm), and the force's high-frequency content no longer reaches the
//! torque directly. At low frequencies (`w << w_c`) the impedance is the desired one, so
//! `K e = f` holds statically (without feedback it is `K e = M^d Lambda^-1 f`). The cutoff is
//! computed every step from the largest apparent mass `m = 1 / lambda_min(J_t M^-1 J_t^T)` and
//! the smallest `D_i / (m - M_i)` of the translational impedances the mode's law uses (path,
//! trajectory and free-motion gains), capped at [`FeedbackParams::max_cutoff_hz`]. Near a
//! singularity `m` grows and the feedback fades out by itself.
//!
//! For rotation `r < 1` (the wrist with the drill is ~20 times lighter than `M^d_r` = 1 kg m^2):
//! exact feedback is then passive, while a low-pass would not be (the same real part is
//! negative at low frequencies unless `w_c >= (1/r - 1) K / D`), so the torque and the
//! nullspace part of `tau_e` are fed back unfiltered. In joint space the fed-back torque is
//!
//! `tau_fb = tau_e - J_t^T (f_t - f_f)`,  `f = (J^+)^T tau_e`,
//!
//! i.e. `tau_e` with its translational task part replaced by the filtered one.
//! [`FeedbackParams::passive`] = false gives the thesis's unfiltered law (ideal sensing; the
//! closed-loop tests of the impedance use it).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};

/// How the measured external torque is fed back (when `tau_ext_feedback` is on).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackParams {
    /// Low-pass the translational force with the passivity-bounded cutoff (else feed it back
    /// unfiltered, as (3.32) and (3.38) do).
    pub passive: bool,
    /// Largest cutoff of the translational low-pass [Hz].
    pub max_cutoff_hz: f64,
}

impl Default for FeedbackParams {
    /// Passive, at most 20 Hz (below the drill's 23 Hz spindle ripple).
    fn default() -> Self {
        Self {
            passive: true,
            max_cutoff_hz: 20.0,
        }
    }
}

impl FeedbackParams {
    /// `max_cutoff_hz` finite and > 0.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_finite("feedback.max_cutoff_hz", &[self.max_cutoff_hz])?;
        if self.max_cutoff_hz <= 0.0 {
            return Err(ControlError::invalid(
                "feedback.max_cutoff_hz",
                self.max_cutoff_hz,
                "> 0 Hz",
            ));
        }
        Ok(())
    }
}

/// The filter's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeedbackState {
    /// `f_f` [N] (None before the first filtered step: the filter starts at the measurement).
    pub force: Option<Vector3<f64>>,
    /// The cutoff of the last step [rad/s].
    pub cutoff: f64,
}

impl Default for FeedbackState {
    fn default() -> Self {
        Self {
            force: None,
            cutoff: 0.0,
        }
    }
}

/// The largest translational apparent mass `1 / lambda_min(J_t M^-1 J_t^T)` [kg], from the
/// Cholesky factor `l` of `M` (infinite at a translational singularity).
pub fn largest_apparent_mass<const N: usize>(l: &SMatrix<f64, N, N>, j_t: &SMatrix<f64, 3, N>) -> f64 {
    // M^-1 J_t^T by two triangular solves per column.
    let mut x = j_t.transpose();
    for c in 0..3 {
        let mut col: SVector<f64, N> = x.column(c).into_owned();
        pathsnap_models::cholesky_solve(l, &mut col);
        x.set_column(c, &col);
    }
    let a: Matrix3<f64> = j_t * x;
    let a = 0.5 * (a + a.transpose());
    let lambda_min = a.symmetric_eigenvalues().min();
    if lambda_min > 0.0 {
        1.0 / lambda_min
    } else {
        f64::INFINITY
    }
}

/// The passivity bound `min_i D_i / (m - M_i)` [rad/s] over `(M_i, D_i)` pairs (infinite when
/// every `M_i >= m`).
pub fn passive_cutoff(m: f64, pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    pairs
        .into_iter()
        .filter(|(mi, _)| m > *mi)
        .map(|(mi, di)| di / (m - mi))
        .fold(f64::INFINITY, f64::min)
}

impl FeedbackState {
    /// One filter step over `dt` with cutoff `w_c` [rad/s] toward the measured force `f`;
    /// returns `f_f`.
    pub fn filter(&mut self, f: &Vector3<f64>, w_c: f64, dt: f64) -> Vector3<f64> {
        self.cutoff = w_c;
        let prev = self.force.unwrap_or(*f);
        let a = 1.0 - (-w_c * dt).exp();
        let out = prev + a * (f - prev);
        self.force = Some(out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Re Z(j w)` of the 1-DOF model in the module docs.
    fn re_z(m: f64, md: f64, d: f64, k: f64, wc: f64, w: f64) -> f64 {
        let r = m / md;
        let s = nalgebra::Complex::new(0.0, w);
        let z = (s * m + r * d + r * k / s) * (s + wc) / (s + r * wc);
        z.re
    }

    #[test]
    fn the_cutoff_bound_is_exactly_where_the_port_stops_being_passive() {
        let (m, md, d, k) = (8.0, 1.0, 100.0, 1000.0);
        let wc = passive_cutoff(m, [(md, d)]);
        assert!((wc - d / (m - md)).abs() < 1e-12);
        let ws = (0..400).map(|i| 10f64.powf(-2.0 + 0.02 * i as f64));
        let worst = |wc: f64| {
            ws.clone()
                .map(|w| re_z(m, md, d, k, wc, w))
                .fold(f64::INFINITY, f64::min)
        };
        assert!(worst(wc) >= -1e-9, "passive at the bound");
        assert!(worst(0.5 * wc) > 0.0);
        assert!(worst(1.2 * wc) < 0.0, "not passive above it");
        // Rotation-like (m < M^d): no bound from this pair.
        assert_eq!(passive_cutoff(0.05, [(1.0, 100.0)]), f64::INFINITY);
    }

    #[test]
    fn the_apparent_mass_of_a_point_mass_is_its_mass() {
        // Three joints moving a 2 kg point mass along x, y, z: J = I, M = 2 I.
        let l = SMatrix::<f64, 3, 3>::identity() * 2f64.sqrt();
        let j = SMatrix::<f64, 3, 3>::identity();
        assert!((largest_apparent_mass(&l, &j) - 2.0).abs() < 1e-12);
    }
}
