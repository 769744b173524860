//! Bumpless transfer between control laws: the torque difference at a change is carried over
//! and blended out.
//!
//! Whenever the law that computes the torque changes discontinuously — a mode change, new
//! parameters (a preset), the start or the end of a transition — the new law's torque
//! `tau_new(t_c)` generally differs from the last commanded torque `tau(t_c - dt)`. The
//! controller then commands
//!
//! `tau(t) = tau_new(t) + w(s) Delta`,  `Delta = tau(t_c - dt) - tau_new(t_c)`,
//! `s = (t - t_c) / T_h`,  `w(s) = 1 - (10 s^3 - 15 s^4 + 6 s^5)`  (0 after `T_h`),
//!
//! so the torque at the change equals the last one and the difference fades with a C2
//! profile. `|dw/ds| <= 15/8`, so the blend itself changes the torque by at most
//! `15/8 |Delta|_inf dt / T_h` per step; the blend's length is chosen to keep that within
//! [`HandoverParams::step_budget`]:
//!
//! `T_h = max(T_min, 15/8 |Delta|_inf dt / budget)`.
//!
//! A change during a running blend starts a new one from the torque actually commanded, so
//! the output stays continuous under any sequence of changes. Where the new law has to reach
//! a path (entering path following or the Path Switch from elsewhere), a transition takes the
//! TCP there first ([`crate::path_switch`]); the blend then only carries the small remainder
//! (the nullspace part and the gains' difference).

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};

/// Largest slope of the blend profile, `max |dw/ds| = 15/8`.
pub const MAX_SLOPE: f64 = 1.875;

/// Parameters of the hand-over blend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandoverParams {
    /// Shortest blend `T_min` \[s\].
    pub min_duration: f64,
    /// Largest torque change per step the blend itself may add \[Nm\].
    pub step_budget: f64,
}

impl Default for HandoverParams {
    /// 0.3 s at least (about a human's reaction time, so the change is felt as a smooth
    /// yield rather than a jolt), and at most 0.2 Nm per 1 ms step from the blend: a fifth of
    /// the 1 Nm the smoothness checks allow in all.
    fn default() -> Self {
        Self {
            min_duration: 0.3,
            step_budget: 0.2,
        }
    }
}

impl HandoverParams {
    /// Both > 0 and finite.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("handover.min_duration", self.min_duration),
            ("handover.step_budget", self.step_budget),
        ] {
            check_finite(name, &[v])?;
            if v <= 0.0 {
                return Err(ControlError::invalid(name, v, "> 0"));
            }
        }
        Ok(())
    }
}

/// The running blend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Handover<const N: usize> {
    /// `Delta` \[Nm\].
    pub offset: SVector<f64, N>,
    /// `t_c` \[s\].
    pub t0: f64,
    /// `T_h` \[s\] (0: no blend running).
    pub duration: f64,
    /// A change of the law happened since the last step: the next step starts a blend.
    pub requested: bool,
}

impl<const N: usize> Default for Handover<N> {
    fn default() -> Self {
        Self {
            offset: SVector::zeros(),
            t0: 0.0,
            duration: 0.0,
            requested: false,
        }
    }
}

impl<const N: usize> Handover<N> {
    /// Marks a change of the control law: the next [`Handover::apply`] starts a blend.
    pub fn request(&mut self) {
        self.requested = true;
    }

    /// `w` at time `t` (0 when no blend runs).
    pub fn weight(&self, t: f64) -> f64 {
        if self.duration <= 0.0 {
            return 0.0;
        }
        let s = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        1.0 - s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    }

    /// The torque to command at time `t` for the law's torque `tau`; `last` is the torque
    /// commanded one step before (None at the first step, where there is nothing to carry).
    pub fn apply(
        &mut self,
        t: f64,
        dt: f64,
        tau: &SVector<f64, N>,
        last: Option<&SVector<f64, N>>,
        p: &HandoverParams,
    ) -> SVector<f64, N> {
        if std::mem::take(&mut self.requested) {
            if let Some(last) = last {
                self.offset = last - tau;
                self.t0 = t;
                let big = self.offset.amax();
                self.duration = if big > 0.0 {
                    p.min_duration.max(MAX_SLOPE * big * dt / p.step_budget)
                } else {
                    0.0
                };
            }
        }
        let w = self.weight(t);
        if w <= 0.0 {
            self.duration = 0.0;
            self.offset = SVector::zeros();
            return *tau;
        }
        tau + self.offset * w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn the_blend_starts_at_the_last_torque_and_keeps_within_its_budget() {
        let p = HandoverParams::default();
        let dt = 1e-3;
        let mut h = Handover::<3>::default();
        let last = Vector3::new(120.0, -40.0, 3.0);
        let law = Vector3::new(-200.0, 10.0, 0.0);
        h.request();
        let mut prev = last;
        let mut worst: f64 = 0.0;
        let mut k = 0;
        loop {
            let out = h.apply(k as f64 * dt, dt, &law, Some(&prev), &p);
            worst = worst.max((out - prev).amax());
            if k == 0 {
                assert_eq!(out, last, "the first step of the new law commands the last torque");
            }
            prev = out;
            if h.duration == 0.0 {
                break;
            }
            k += 1;
        }
        assert_eq!(prev, law, "the blend ends on the new law");
        // |Delta| = 320 Nm: T_h = 15/8 320 1e-3 / 0.2 = 3 s, 3001 steps.
        assert_eq!(k, 3000);
        assert!(worst <= p.step_budget * (1.0 + 1e-9), "{worst}");
        assert!(worst > 0.99 * p.step_budget, "{worst}: the bound is tight at mid-blend");
        // A small difference blends over T_min.
        let mut h = Handover::<3>::default();
        h.request();
        let small = law + Vector3::new(1.0, 0.0, 0.0);
        h.apply(0.0, dt, &law, Some(&small), &p);
        assert_eq!(h.duration, p.min_duration);
        // Nothing to carry at the first step.
        let mut h = Handover::<3>::default();
        h.request();
        assert_eq!(h.apply(0.0, dt, &law, None, &p), law);
        assert_eq!(h.duration, 0.0);
    }

    #[test]
    fn the_weight_is_the_quintic_of_the_time_since_the_change() {
        // A blend started at t_c = 7 s over 2 s: w(s) = 1 - (10 s^3 - 15 s^4 + 6 s^5).
        let h = Handover::<3> {
            offset: Vector3::new(1.0, 0.0, 0.0),
            t0: 7.0,
            duration: 2.0,
            requested: false,
        };
        for (t, s) in [(7.0, 0.0), (7.5, 0.25), (8.0, 0.5), (8.5, 0.75), (9.0, 1.0)] {
            let want = 1.0 - (10.0 * s * s * s - 15.0 * s * s * s * s + 6.0 * s * s * s * s * s);
            assert!((h.weight(t) - want).abs() < 1e-15, "t {t}: {} vs {want}", h.weight(t));
        }
        assert_eq!(h.weight(8.0), 0.5);
        assert_eq!((h.weight(6.0), h.weight(10.0)), (1.0, 0.0));
    }

    #[test]
    fn the_parameters_must_be_positive_and_finite() {
        assert!(HandoverParams::default().validate().is_ok());
        for (name, bad) in [
            (
                "handover.min_duration",
                HandoverParams {
                    min_duration: 0.0,
                    ..Default::default()
                },
            ),
            (
                "handover.step_budget",
                HandoverParams {
                    step_budget: -0.1,
                    ..Default::default()
                },
            ),
            (
                "handover.step_budget",
                HandoverParams {
                    step_budget: f64::NAN,
                    ..Default::default()
                },
            ),
        ] {
            let e = bad.validate().expect_err(name).to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
