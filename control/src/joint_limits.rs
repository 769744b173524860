//! The joint-limit guard: in every mode (free hand guiding included) each joint is stopped
//! short of its limit, as industrial hand-guiding controllers do; the plant's end stops stay a
//! last resort that the controller never reaches in normal use.
//!
//! Unlike the nullspace barrier (3.44)-(3.45), which only acts in the Jacobian's nullspace
//! and so cannot stop a joint that the task itself drives into its limit, the guard acts in
//! the full joint space. It commands the joint acceleration `a` through `tau_lim = M(q) a`,
//! which adds exactly `a` to the closed loop's `q_ddot` whatever the mode's law is. Within the
//! zone `delta` of a limit, at distance `d` (`d_min` = 1 mrad floor):
//!
//! `a = +- k (1/d^2 - 1/delta^2) -+ c (1 - d/delta)^2 max(0, q_dot toward the limit)`,
//!
//! zero outside the zone, continuous at its edge. The spring part derives from the potential
//! `U(d) = k (1/d + d/delta^2 - 2/delta)` (per unit of inertia), so a joint that enters the
//! zone with speed `v` toward the limit while the rest of the closed loop (task, operator)
//! accelerates it toward the limit by at most `A` gets no closer than the `d` with
//!
//! `k (1/d - 1/delta - (delta - d)/delta^2) = v^2 / 2 + A (delta - d)`
//!
//! (the damping only takes energy out). [`JointLimitParams::closest_approach`] evaluates it.
//! The torque limits of the robot bound what the guard can command, so `A` must stay within
//! what the remaining torque can resist; the soak tests check the margin in closed loop.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};

/// Closest distance at which the guard's spring is evaluated [rad].
pub const MIN_DISTANCE: f64 = 1e-3;

/// Parameters of the joint-limit guard.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitParams {
    /// Whether the guard acts.
    pub enabled: bool,
    /// Zone width `delta` before each limit [rad].
    pub zone: f64,
    /// Spring gain `k` [rad^3/s^2].
    pub stiffness: f64,
    /// Damping gain `c` [1/s].
    pub damping: f64,
}

impl Default for JointLimitParams {
    /// `delta` = 10 deg, `k` = 2 rad^3/s^2 (at 2 deg from a limit the guard commands
    /// 1.6e3 rad/s^2, at 5 deg 200, at 8 deg 30: felt as a wall in the last few degrees),
    /// `c` = 60 1/s (`c dt` = 0.06 at 1 kHz, far from the explicit-damping limit 2).
    fn default() -> Self {
        Self {
            enabled: true,
            zone: 10f64.to_radians(),
            stiffness: 2.0,
            damping: 60.0,
        }
    }
}

impl JointLimitParams {
    /// Finite, `0 < zone < 0.5 rad`, `stiffness >= 0`, `damping >= 0`.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_finite("joint_limits.zone", &[self.zone])?;
        if !(self.zone > MIN_DISTANCE && self.zone < 0.5) {
            return Err(ControlError::invalid(
                "joint_limits.zone",
                format!("{} rad", self.zone),
                "1 mrad < zone < 0.5 rad",
            ));
        }
        for (name, v) in [
            ("joint_limits.stiffness", self.stiffness),
            ("joint_limits.damping", self.damping),
        ] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(ControlError::invalid(name, v, ">= 0"));
            }
        }
        Ok(())
    }

    /// The guard's spring acceleration at distance `d` inside the zone (0 outside).
    pub fn spring(&self, d: f64) -> f64 {
        if d >= self.zone {
            return 0.0;
        }
        let d = d.max(MIN_DISTANCE);
        self.stiffness * (1.0 / (d * d) - 1.0 / (self.zone * self.zone))
    }

    /// The work per unit of inertia the spring does from the zone's edge to distance `d`:
    /// `k (1/d - 1/delta - (delta - d)/delta^2)`.
    pub fn work(&self, d: f64) -> f64 {
        let z = self.zone;
        self.stiffness * (1.0 / d - 1.0 / z - (z - d) / (z * z))
    }

    /// The closest distance to a limit a joint reaches when it enters the zone at speed `v`
    /// toward the limit under a constant extra acceleration `a` toward it (damping ignored):
    /// the root of `work(d) = v^2/2 + a (delta - d)` (bisection; `MIN_DISTANCE` if the guard
    /// cannot stop it before its spring saturates).
    pub fn closest_approach(&self, v: f64, a: f64) -> f64 {
        let need = |d: f64| self.work(d) - 0.5 * v * v - a * (self.zone - d);
        let (mut lo, mut hi) = (MIN_DISTANCE, self.zone);
        if need(lo) < 0.0 {
            return MIN_DISTANCE;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if need(mid) >= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The guard's joint accelerations `a` at `(q, qd)` for the limits `q_min`, `q_max`.
pub fn guard_acceleration<const N: usize>(
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    q_min: &SVector<f64, N>,
    q_max: &SVector<f64, N>,
    p: &JointLimitParams,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let (lo, hi) = (q[i] - q_min[i], q_max[i] - q[i]);
        let mut a = 0.0;
        if lo < p.zone {
            let s = 1.0 - lo.max(0.0) / p.zone;
            a += p.spring(lo) - p.damping * s * s * qd[i].min(0.0);
        }
        if hi < p.zone {
            let s = 1.0 - hi.max(0.0) / p.zone;
            a -= p.spring(hi) + p.damping * s * s * qd[i].max(0.0);
        }
        a
    })
}

/// The guard's torque `tau_lim = M a` (zero when disabled or every joint is outside its zone).
pub fn guard_torque<const N: usize>(
    mass: &SMatrix<f64, N, N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    q_min: &SVector<f64, N>,
    q_max: &SVector<f64, N>,
    p: &JointLimitParams,
) -> SVector<f64, N> {
    if !p.enabled {
        return SVector::zeros();
    }
    let a = guard_acceleration(q, qd, q_min, q_max, p);
    if a.iter().all(|x| *x == 0.0) {
        return SVector::zeros();
    }
    mass * a
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn the_guard_is_zero_outside_its_zone_and_pushes_away_inside() {
        let p = JointLimitParams::default();
        let (lo, hi) = (Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0));
        let z = p.zone;
        let a = guard_acceleration(&Vector2::new(0.0, 2.0 - z - 1e-9), &Vector2::zeros(), &lo, &hi, &p);
        assert_eq!(a, Vector2::zeros());
        // Continuous at the zone's edge.
        let a = guard_acceleration(
            &Vector2::new(-1.0 + z - 1e-9, 2.0 - z + 1e-9),
            &Vector2::zeros(),
            &lo,
            &hi,
            &p,
        );
        assert!(a.amax() < 1e-5, "{a}");
        let a = guard_acceleration(
            &Vector2::new(-1.0 + 0.02, 2.0 - 0.02),
            &Vector2::new(-0.5, 0.5),
            &lo,
            &hi,
            &p,
        );
        let spring = p.stiffness * (1.0 / (0.02 * 0.02) - 1.0 / (z * z));
        let damp = p.damping * (1.0 - 0.02 / z).powi(2) * 0.5;
        assert!(
            (a[0] - (spring + damp)).abs() < 1e-9 && (a[1] + spring + damp).abs() < 1e-9,
            "{a}"
        );
        // Moving away from the limit is not damped.
        let a = guard_acceleration(&Vector2::new(-1.0 + 0.02, 0.0), &Vector2::new(0.5, 0.0), &lo, &hi, &p);
        assert!((a[0] - spring).abs() < 1e-9);
    }

    #[test]
    fn the_closest_approach_solves_the_energy_balance() {
        let p = JointLimitParams::default();
        // The work is the integral of the spring over [d, delta] (trapezoid check).
        let d = 0.05;
        let n = 20_000;
        let h = (p.zone - d) / n as f64;
        let mut w = 0.5 * (p.spring(d) + p.spring(p.zone));
        for k in 1..n {
            w += p.spring(d + k as f64 * h);
        }
        assert!((w * h - p.work(d)).abs() < 1e-6 * p.work(d));
        // From 1.5 rad/s with 300 rad/s^2 pushing: stops more than a degree short.
        let d = p.closest_approach(1.5, 300.0);
        assert!(d > 1f64.to_radians(), "{}", d.to_degrees());
        assert!((p.work(d) - (1.125 + 300.0 * (p.zone - d))).abs() < 1e-6);
    }
}
