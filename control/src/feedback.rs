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
//! pathsnap feeds back a low-passed wrench `f_f = L(s) f`, `L = w_c / (s + w_c)`. The port
//! impedance of one direction is then
//!
//! `Z(s) = (m s + r D + r K / s) (s + w_c) / (s + r w_c)`,
//!
//! whose real part on `s = j w` is, up to a positive factor,
//! `w^2 (r D - (r - 1) w_c m) + r w_c (r D w_c + (r - 1) K)`. For translation `r > 1`, and
//! both terms are non-negative for all `w` exactly when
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
//! For rotation `r < 1` (the wrist with the drill is ~20 times lighter than `M^d_r` = 1 kg m^2).
//! The same real part then has its second term negative at low frequencies unless
//!
//! `w_c >= (M^d - m) K / (m D)`:
//!
//! a *slow* filter would not be passive, a fast one is. The torque is low-passed at that
//! lowest passive cutoff (from the smallest rotational apparent inertia), about 200-400 rad/s
//! in the drilling cell: enough to turn a one-step jump of the operator's torque into a ramp
//! over a few steps. The nullspace part of `tau_e` is fed back unfiltered (it only cancels
//! itself). In joint space the fed-back torque is
//!
//! `tau_fb = tau_e - J_t^T (f_t - f_f,t) - J_r^T (f_r - f_f,r)`,  `[f_t; f_r] = (J^+)^T tau_e`,
//!
//! i.e. `tau_e` with its task part replaced by the filtered one. Where a mode's impedances ask
//! for both bounds at once in one subspace (the free rotation of the Snap-In, 0.1 kg m^2, can
//! be lighter than the wrist), the lower bound wins: the path impedance's passivity comes
//! first. The analysis is per direction, with the extreme apparent masses; the closed-loop
//! tests add a stiff wall and the drilling experiments.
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
    /// Largest cutoff of the translational low-pass \[Hz\].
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

/// One first-order filter's state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FeedbackState {
    /// The filtered value (None before the first filtered step: the filter starts at the
    /// measurement).
    pub force: Option<Vector3<f64>>,
    /// The cutoff of the last step [rad/s].
    pub cutoff: f64,
}

/// The range `(m_min, m_max)` of the apparent mass (or inertia) `1 / lambda(J_3 M^-1 J_3^T)`
/// of the three task directions `j3` (rows of the Jacobian), from the Cholesky factor `l` of
/// `M` (`m_max` infinite at a singularity of those directions).
pub fn apparent_mass_range<const N: usize>(l: &SMatrix<f64, N, N>, j3: &SMatrix<f64, 3, N>) -> (f64, f64) {
    // M^-1 J_3^T by two triangular solves per column.
    let mut x = j3.transpose();
    for c in 0..3 {
        let mut col: SVector<f64, N> = x.column(c).into_owned();
        pathsnap_models::cholesky_solve(l, &mut col);
        x.set_column(c, &col);
    }
    let a: Matrix3<f64> = j3 * x;
    let ev = (0.5 * (a + a.transpose())).symmetric_eigenvalues();
    let inv = |l: f64| if l > 0.0 { 1.0 / l } else { f64::INFINITY };
    (inv(ev.max()), inv(ev.min()))
}

/// The passive cutoffs `(lowest, highest)` [rad/s] of a first-order low-pass for a law with
/// the impedances `(M_i, D_i, K_i)` on a robot whose apparent mass there lies in
/// `[m_min, m_max]`: `w_c <= D_i / (m_max - M_i)` where the robot can be heavier than `M_i`,
/// `w_c >= (M_i - m_min) K_i / (m_min D_i)` where it can be lighter (module docs).
pub fn passive_band(m_min: f64, m_max: f64, pairs: impl IntoIterator<Item = (f64, f64, f64)>) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for (mi, di, ki) in pairs {
        if m_max > mi {
            hi = hi.min(di / (m_max - mi));
        }
        if m_min < mi && ki > 0.0 {
            lo = lo.max((mi - m_min) * ki / (m_min * di));
        }
    }
    (lo, hi)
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
    fn the_cutoff_bounds_are_exactly_where_the_port_stops_being_passive() {
        let ws = (0..500).map(|i| 10f64.powf(-3.0 + 0.02 * i as f64));
        let worst = |m: f64, md: f64, d: f64, k: f64, wc: f64| {
            ws.clone()
                .map(|w| re_z(m, md, d, k, wc, w))
                .fold(f64::INFINITY, f64::min)
        };
        // Translation: the robot heavier than M^d, an upper bound.
        let (m, md, d, k) = (8.0, 1.0, 100.0, 1000.0);
        let (lo, hi) = passive_band(m, m, [(md, d, k)]);
        assert!(lo == 0.0 && (hi - d / (m - md)).abs() < 1e-12);
        assert!(worst(m, md, d, k, hi) >= -1e-9, "passive at the bound");
        assert!(worst(m, md, d, k, 0.5 * hi) > 0.0);
        assert!(worst(m, md, d, k, 1.2 * hi) < 0.0, "not passive above it");
        // Rotation: the wrist lighter than M^d, a lower bound.
        let (m, md, d, k) = (0.05, 1.0, 100.0, 1000.0);
        let (lo, hi) = passive_band(m, m, [(md, d, k)]);
        assert!(
            hi == f64::INFINITY && (lo - (md - m) * k / (m * d)).abs() < 1e-9,
            "{lo}"
        );
        assert!(worst(m, md, d, k, lo) >= -1e-6, "passive at the bound");
        assert!(worst(m, md, d, k, 2.0 * lo) > 0.0);
        assert!(worst(m, md, d, k, 0.8 * lo) < 0.0, "not passive below it");
        // A range of masses takes the worst end of each.
        let (lo, hi) = passive_band(0.5, 8.0, [(1.0, 100.0, 1000.0)]);
        assert!((hi - 100.0 / 7.0).abs() < 1e-12 && (lo - 0.5 * 1000.0 / 50.0).abs() < 1e-12);
    }

    #[test]
    fn the_apparent_mass_of_a_point_mass_is_its_mass() {
        // Three joints moving a 2 kg point mass along x, y, z: J = I, M = 2 I.
        let l = SMatrix::<f64, 3, 3>::identity() * 2f64.sqrt();
        let j = SMatrix::<f64, 3, 3>::identity();
        let (lo, hi) = apparent_mass_range(&l, &j);
        assert!((lo - 2.0).abs() < 1e-12 && (hi - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_filter_is_the_exact_discretisation_of_the_first_order_lag() {
        // It starts at the first measurement; after a step to f1 at a constant cutoff the
        // output is f1 + (f0 - f1) exp(-w_c t) at every sample (the zero-order-hold solution).
        let (w_c, dt) = (2.0 * std::f64::consts::PI * 15.0, 1e-3);
        let mut s = FeedbackState::default();
        let f0 = Vector3::new(3.0, -1.0, 0.5);
        assert_eq!(s.filter(&f0, w_c, dt), f0);
        let f1 = Vector3::new(-7.0, 4.0, 2.0);
        for k in 1..=200 {
            let out = s.filter(&f1, w_c, dt);
            let want = f1 + (f0 - f1) * (-w_c * dt * k as f64).exp();
            assert!((out - want).amax() < 1e-12, "step {k}: {out:?} vs {want:?}");
        }
        assert_eq!(s.cutoff, w_c);
    }

    #[test]
    fn the_largest_cutoff_must_be_positive_and_finite() {
        assert!(FeedbackParams::default().validate().is_ok());
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            let p = FeedbackParams {
                max_cutoff_hz: bad,
                ..Default::default()
            };
            let e = p.validate().expect_err("refused").to_string();
            assert!(e.contains("feedback.max_cutoff_hz"), "{bad}: {e}");
        }
    }
}
