//! The joint guard: in every mode (free hand guiding included) each joint is stopped short of
//! its position limit and kept below its velocity limit, as industrial hand-guiding
//! controllers do; the plant's end stops stay a last resort the controller does not reach in
//! normal use.
//!
//! Unlike the nullspace barrier (3.44)-(3.45), which only acts in the Jacobian's nullspace
//! and so cannot stop a joint that the task itself (or the operator, through the task) drives
//! into its limit, the guard is a joint torque added to the mode's law. For joint `i` at
//! distance `d` from its nearer limit, moving toward it at `v` (0 when moving away):
//!
//! `tau_i = +- g tau_max,i phi(d) -+ c M_ii psi(d) v -+ c_v M_ii max(0, |qd_i| - f qd_max,i)`
//!
//! `tau_i = +- min(k_i (delta - d), g tau_max,i) -+ c_i psi(d) v -+ c_v,i max(0, |qd_i| - f qd_max,i)`
//!
//! * the spring acts in the zone `delta` before each limit, with the stiffness
//!   `k_i = min(g tau_max,i / (delta - d_f), k_max)`: it reaches the share `g` of the joint's
//!   torque limit at `d_f` (the wrist), or earlier if the cap `k_max` binds (the big joints).
//!   It derives from a potential in `q_i` alone, so it does no net work over a closed motion;
//! * the damping `c_i psi(d)`, `psi(d) = (delta - d) / delta`, acts only toward the limit,
//!   `c_i = min(c M_ii, c_max)` (`c dt` = 0.3 at 1 kHz);
//! * the speed brake acts on any joint faster than the share `f` of its velocity limit,
//!   `c_v,i = min(c_v M_ii, c_max)`.
//!
//! The caps bound how fast the guard's torque can change: by `k qd dt` and `c qdd dt` per
//! step, at most about 1 Nm at the iiwa's joint speeds. The guard's torque is continuous (zero
//! at the zone's edge and at the speed threshold).
//!
//! The dampers only take energy out, so a joint entering the zone with speed `v` toward the
//! limit, pushed toward it by at most the torque `T` by everything else, and with inertia `I`
//! about its axis gets no closer than the `d` with
//!
//! `W(d) = I v^2 / 2 + T (delta - d)`,  `W(d)` the spring's work from `delta` to `d`
//!
//! ([`JointLimitParams::closest_approach`]). What the guard cannot do is exceed the torque
//! limit: a push larger than `g tau_max` wins, as it would on the real robot.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};

/// Parameters of the joint guard.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitParams {
    /// Whether the guard acts.
    pub enabled: bool,
    /// Zone width `delta` before each limit \[rad\].
    pub zone: f64,
    /// Distance `d_f` at which the spring reaches its full torque \[rad\].
    pub full: f64,
    /// Share `g` of the joint's torque limit the spring uses at `d_f`, in (0, 1].
    pub capacity: f64,
    /// Damping `c` toward the limit [1/s] (times the joint's inertia `M_ii`).
    pub damping: f64,
    /// The speed brake acts above this share `f` of each joint's velocity limit, in (0, 1].
    pub speed_fraction: f64,
    /// Damping `c_v` of the speed brake [1/s] (times `M_ii`).
    pub speed_damping: f64,
    /// Largest spring stiffness [Nm/rad] of any joint: the guard's torque
    /// changes by `k qd dt` and `d qdd dt` per step, so these caps keep it below about 1 Nm per
    /// 1 ms step up to the iiwa's joint speeds (1.5-2.4 rad/s) and accelerations of 25 rad/s^2.
    pub max_stiffness: f64,
    /// Largest damping of any joint [Nms/rad] (see `max_stiffness`).
    pub max_damping: f64,
}

impl Default for JointLimitParams {
    /// `delta` = 10 deg, `d_f` = 3 deg, `g` = 0.8 (a fifth of the torque left to the mode's
    /// law), `c` = 300 1/s, `f` = 0.9 of the data-sheet velocity, `c_v` = 100 1/s,
    /// `k_max` = 500 Nm/rad, `c_max` = 40 Nms/rad.
    fn default() -> Self {
        Self {
            enabled: true,
            zone: 10f64.to_radians(),
            full: 3f64.to_radians(),
            capacity: 0.8,
            damping: 300.0,
            speed_fraction: 0.9,
            speed_damping: 100.0,
            max_stiffness: 500.0,
            max_damping: 40.0,
        }
    }
}

impl JointLimitParams {
    /// Finite; `0 < full < zone < 0.5 rad`; `0 < capacity <= 1`; `0 < speed_fraction <= 1`;
    /// dampings `>= 0`.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("joint_limits.zone", self.zone),
            ("joint_limits.full", self.full),
            ("joint_limits.capacity", self.capacity),
            ("joint_limits.damping", self.damping),
            ("joint_limits.speed_fraction", self.speed_fraction),
            ("joint_limits.speed_damping", self.speed_damping),
            ("joint_limits.max_stiffness", self.max_stiffness),
            ("joint_limits.max_damping", self.max_damping),
        ] {
            check_finite(name, &[v])?;
        }
        if !(self.full > 0.0 && self.full < self.zone && self.zone < 0.5) {
            return Err(ControlError::invalid(
                "joint_limits.zone",
                format!("zone {} rad, full {} rad", self.zone, self.full),
                "0 < full < zone < 0.5 rad",
            ));
        }
        for (name, v) in [
            ("joint_limits.capacity", self.capacity),
            ("joint_limits.speed_fraction", self.speed_fraction),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(ControlError::invalid(name, v, "0 < x <= 1"));
            }
        }
        for (name, v) in [
            ("joint_limits.damping", self.damping),
            ("joint_limits.speed_damping", self.speed_damping),
            ("joint_limits.max_stiffness", self.max_stiffness),
            ("joint_limits.max_damping", self.max_damping),
        ] {
            if v < 0.0 {
                return Err(ControlError::invalid(name, v, ">= 0 1/s"));
            }
        }
        Ok(())
    }

    /// The spring's stiffness for a joint with torque limit `tau_max` [Nm/rad]:
    /// `min(g tau_max / (delta - d_f), k_max)`.
    pub fn stiffness(&self, tau_max: f64) -> f64 {
        (self.capacity * tau_max / (self.zone - self.full)).min(self.max_stiffness)
    }

    /// The spring's torque at distance `d` \[Nm\]: `min(k (delta - d), g tau_max)` in the zone.
    pub fn spring(&self, d: f64, tau_max: f64) -> f64 {
        if d >= self.zone {
            return 0.0;
        }
        (self.stiffness(tau_max) * (self.zone - d)).min(self.capacity * tau_max)
    }

    /// The work the spring does from the zone's edge to distance `d` \[J\]
    /// (`int_d^delta spring`).
    pub fn spring_work(&self, d: f64, tau_max: f64) -> f64 {
        if d >= self.zone {
            return 0.0;
        }
        let k = self.stiffness(tau_max);
        let f = self.capacity * tau_max;
        // The linear part up to where the spring saturates, then constant.
        let d_sat = self.zone - f / k;
        if d >= d_sat {
            0.5 * k * (self.zone - d).powi(2)
        } else {
            0.5 * f * (self.zone - d_sat) + f * (d_sat - d)
        }
    }

    /// The closest distance to the limit of a joint with inertia `inertia` [kg m^2] and
    /// torque limit `tau_max` that enters the zone at speed `v` toward the limit under a
    /// constant extra torque `t_ext` toward it (dampers ignored): the root of
    /// `g tau_max W(d) = I v^2 / 2 + T (delta - d)` (bisection; negative if even the limit
    /// itself does not stop it: the energy left at the limit, over `g tau_max`).
    pub fn closest_approach(&self, v: f64, inertia: f64, tau_max: f64, t_ext: f64) -> f64 {
        let f = self.capacity * tau_max;
        let need = |d: f64| self.spring_work(d, tau_max) - 0.5 * inertia * v * v - t_ext * (self.zone - d);
        if need(0.0) < 0.0 {
            return need(0.0) / f;
        }
        let (mut lo, mut hi) = (0.0, self.zone);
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

/// The guard's joint torques at `(q, qd)` for the limits and the joints' inertias `M_ii`.
#[allow(clippy::too_many_arguments)]
pub fn guard_torque<const N: usize>(
    mass: &SMatrix<f64, N, N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    q_min: &SVector<f64, N>,
    q_max: &SVector<f64, N>,
    qd_max: &SVector<f64, N>,
    tau_max: &SVector<f64, N>,
    p: &JointLimitParams,
) -> SVector<f64, N> {
    if !p.enabled {
        return SVector::zeros();
    }
    SVector::from_fn(|i, _| {
        let m = mass[(i, i)];
        let (lo, hi) = (q[i] - q_min[i], q_max[i] - q[i]);
        let mut tau = 0.0;
        let c = (p.damping * m).min(p.max_damping);
        let ramp = |d: f64| 1.0 - (d.max(0.0) / p.zone).min(1.0);
        if lo < p.zone {
            tau += p.spring(lo, tau_max[i]) - c * ramp(lo) * qd[i].min(0.0);
        }
        if hi < p.zone {
            tau -= p.spring(hi, tau_max[i]) + c * ramp(hi) * qd[i].max(0.0);
        }
        let over = qd[i].abs() - p.speed_fraction * qd_max[i];
        if over > 0.0 {
            tau -= (p.speed_damping * m).min(p.max_damping) * over * qd[i].signum();
        }
        tau
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    fn guard2(q: [f64; 2], qd: [f64; 2], p: &JointLimitParams) -> Vector2<f64> {
        guard_torque(
            &Matrix2::new(0.5, 0.1, 0.1, 0.02),
            &Vector2::from(q),
            &Vector2::from(qd),
            &Vector2::new(-1.0, -2.0),
            &Vector2::new(1.0, 2.0),
            &Vector2::new(1.5, 2.3),
            &Vector2::new(320.0, 40.0),
            p,
        )
    }

    #[test]
    fn the_guard_is_zero_outside_its_zone_continuous_and_pushes_away_inside() {
        let p = JointLimitParams::default();
        let z = p.zone;
        assert_eq!(guard2([0.0, 2.0 - z - 1e-9], [0.5, 0.5], &p), Vector2::zeros());
        // Continuous at the zone's edge (value and damping start at zero).
        let t = guard2([-1.0 + z - 1e-9, 2.0 - z + 1e-9], [-0.5, 0.5], &p);
        assert!(t.amax() < 1e-4, "{t}");
        // The wrist joint (40 Nm) reaches g tau_max at d_f; the big joint's stiffness is capped.
        let d = p.full;
        let t = guard2([-1.0 + d, 2.0 - d], [0.0, 0.0], &p);
        let big = p.max_stiffness * (z - d);
        assert!((t[0] - big).abs() < 1e-9 && (t[1] + 0.8 * 40.0).abs() < 1e-9, "{t}");
        let t = guard2([-1.0 + 0.08, 0.0], [-1.0, 0.0], &p);
        let spring = p.max_stiffness * (z - 0.08);
        let damp = (p.damping * 0.5).min(p.max_damping) * (1.0 - 0.08 / z);
        assert!((t[0] - (spring + damp)).abs() < 1e-9, "{t}");
        // Moving away is not damped; the speed brake acts above 0.9 qd_max.
        let t = guard2([-1.0 + 0.08, 0.0], [1.0, 2.2], &p);
        assert!((t[0] - spring).abs() < 1e-9);
        assert!((t[1] + p.speed_damping * 0.02 * (2.2 - 0.9 * 2.3)).abs() < 1e-12, "{t}");
        // Stiffness and damping respect their caps for every joint of the iiwa.
        for tau_max in [320.0, 176.0, 110.0, 40.0] {
            assert!(p.stiffness(tau_max) <= p.max_stiffness);
        }
    }

    /// The closest distance to the upper limit (+1 rad) a 1-DOF joint reaches when it enters
    /// the zone at `v` under the constant push `t_ext`, at 1 kHz with the torque held over
    /// each step; `first_turn` stops at the first turning point.
    fn drive(p: &JointLimitParams, inertia: f64, tau_max: f64, v: f64, t_ext: f64, first_turn: bool, dt: f64) -> f64 {
        let (mut q, mut qd) = (1.0 - p.zone, v);
        let mut closest = f64::INFINITY;
        for _ in 0..(3.0 / dt) as usize {
            let g = guard_torque(
                &SMatrix::<f64, 1, 1>::new(inertia),
                &SVector::<f64, 1>::new(q),
                &SVector::<f64, 1>::new(qd),
                &SVector::<f64, 1>::new(-1.0),
                &SVector::<f64, 1>::new(1.0),
                &SVector::<f64, 1>::new(10.0),
                &SVector::<f64, 1>::new(tau_max),
                p,
            )[0];
            for _ in 0..10 {
                qd += (g + t_ext) / inertia * dt / 10.0;
                q += qd * dt / 10.0;
            }
            closest = closest.min(1.0 - q);
            if first_turn && qd <= 0.0 {
                break;
            }
        }
        closest
    }

    #[test]
    fn the_closest_approach_is_what_a_joint_driven_into_the_guard_reaches() {
        // Undamped: the first turning point is the energy balance's, up to the error of holding
        // the torque over a step, which is first order in the step: at 1 kHz it is below
        // 0.3 deg, and ten times finer steps cut it at least sevenfold.
        let undamped = JointLimitParams {
            damping: 0.0,
            speed_damping: 0.0,
            ..JointLimitParams::default()
        };
        let (inertia, tau_max) = (0.02, 40.0);
        for (v, t_ext) in [(2.0, 0.0), (2.0, 10.0), (3.0, 5.0), (1.0, 15.0)] {
            let predicted = undamped.closest_approach(v, inertia, tau_max, t_ext);
            let coarse = drive(&undamped, inertia, tau_max, v, t_ext, true, 1e-3);
            let fine = drive(&undamped, inertia, tau_max, v, t_ext, true, 1e-4);
            println!(
                "v {v} T {t_ext}: predicted {:.4} deg, reached {:.4} deg at 1 kHz, {:.4} deg at 10 kHz",
                predicted.to_degrees(),
                coarse.to_degrees(),
                fine.to_degrees()
            );
            assert!(predicted > 0.0);
            let (e1, e2) = (predicted - coarse, predicted - fine);
            assert!(e1 >= 0.0 && e1 < 0.3f64.to_radians(), "{coarse} vs {predicted}");
            assert!(e2.abs() < e1 / 7.0 + 1e-6, "not first order: {e1} then {e2}");
        }
        // A push of 78 % of the spring's capacity carries an undamped joint past its limit
        // (a suddenly applied constant force overshoots an undamped spring); the guard's
        // damper stops it more than a degree short, and holds it there.
        let (v, t_ext) = (0.5, 25.0);
        assert!(undamped.closest_approach(v, inertia, tau_max, t_ext) < 0.0);
        let damped = drive(&JointLimitParams::default(), inertia, tau_max, v, t_ext, false, 1e-3);
        println!("v {v} T {t_ext}: damped closest {:.3} deg", damped.to_degrees());
        assert!(damped > 1f64.to_radians(), "{}", damped.to_degrees());
        // The work is the integral of the spring (trapezoid check), for a capped and an
        // uncapped joint.
        let p = undamped;
        for tau_max in [320.0, 40.0] {
            let n = 100_000;
            let h = p.zone / n as f64;
            let mut w = 0.5 * (p.spring(0.0, tau_max) + p.spring(p.zone, tau_max));
            for k in 1..n {
                w += p.spring(k as f64 * h, tau_max);
            }
            let exact = p.spring_work(0.0, tau_max);
            assert!((w * h - exact).abs() < 1e-6 * exact, "{} vs {exact}", w * h);
        }
    }

    /// The field a refused parameter set names (`None`: accepted).
    fn refused(change: impl FnOnce(&mut JointLimitParams)) -> Option<String> {
        let mut p = JointLimitParams::default();
        change(&mut p);
        match p.validate() {
            Ok(()) => None,
            Err(ControlError::Invalid { field, .. }) => Some(field),
            Err(e) => panic!("not an invalid field: {e}"),
        }
    }

    #[test]
    fn each_range_is_checked_on_both_sides_naming_the_field() {
        assert_eq!(refused(|_| ()), None, "the defaults");
        let zone = Some("joint_limits.zone".to_string());
        // 0 < full < zone < 0.5 rad, each bound alone.
        assert_eq!(refused(|p| p.full = 0.0), zone);
        assert_eq!(refused(|p| p.full = 1e-6), None);
        assert_eq!(refused(|p| p.full = p.zone), zone);
        assert_eq!(refused(|p| p.full = p.zone * (1.0 - 1e-9)), None);
        assert_eq!(refused(|p| p.zone = 0.5), zone);
        assert_eq!(refused(|p| p.zone = 0.5 - 1e-9), None);
        assert_eq!(refused(|p| p.zone = 0.6), zone, "too wide with full inside");
        for (name, set) in [
            (
                "joint_limits.capacity",
                (|p, v| p.capacity = v) as fn(&mut JointLimitParams, f64),
            ),
            ("joint_limits.speed_fraction", |p, v| p.speed_fraction = v),
        ] {
            assert_eq!(refused(|p| set(p, 0.0)), Some(name.to_string()));
            assert_eq!(refused(|p| set(p, 1e-9)), None, "{name}");
            assert_eq!(refused(|p| set(p, 1.0)), None, "{name}");
            assert_eq!(refused(|p| set(p, 1.0 + 1e-9)), Some(name.to_string()));
        }
        for (name, set) in [
            (
                "joint_limits.damping",
                (|p, v| p.damping = v) as fn(&mut JointLimitParams, f64),
            ),
            ("joint_limits.speed_damping", |p, v| p.speed_damping = v),
            ("joint_limits.max_stiffness", |p, v| p.max_stiffness = v),
            ("joint_limits.max_damping", |p, v| p.max_damping = v),
        ] {
            assert_eq!(refused(|p| set(p, 0.0)), None, "{name} = 0");
            assert_eq!(refused(|p| set(p, -1e-9)), Some(name.to_string()));
            assert_eq!(refused(|p| set(p, f64::NAN)), Some(name.to_string()), "not finite");
        }
        assert_eq!(refused(|p| p.zone = f64::INFINITY), zone, "not finite");
    }

    #[test]
    fn the_spring_the_damper_and_the_work_follow_their_formulas_inside_the_zone() {
        let p = JointLimitParams::default();
        let (z, g) = (p.zone, p.capacity);
        // The wrist (40 Nm): stiffness g tau_max / (delta - d_f), below the cap; linear up to d_f.
        let k = g * 40.0 / (z - p.full);
        assert!(k < p.max_stiffness);
        assert!((p.stiffness(40.0) - k).abs() <= 1e-12 * k);
        let d = 0.5 * (z + p.full);
        assert!((p.spring(d, 40.0) - k * (z - d)).abs() < 1e-12);
        assert_eq!(p.stiffness(320.0), p.max_stiffness, "the big joint's is capped");
        // The work from d to the zone's edge is the integral of the spring (trapezoid with
        // 10^5 steps), in the linear part and where the spring saturates.
        for tau_max in [320.0, 40.0] {
            for d in [0.01, 0.03, 0.06, 0.1, z] {
                let n = 100_000;
                let h = (z - d) / n as f64;
                let mut w = 0.5 * (p.spring(d, tau_max) + p.spring(z, tau_max));
                for j in 1..n {
                    w += p.spring(d + j as f64 * h, tau_max);
                }
                let exact = p.spring_work(d, tau_max);
                assert!(
                    (w * h - exact).abs() <= 1e-6 * exact.max(1e-9),
                    "{tau_max} Nm, d {d}: {} vs {exact}",
                    w * h
                );
            }
        }
        // The damping toward the limit of the light joint (M_22 = 0.02, uncapped: c M_22 = 6
        // Nms/rad), 0.08 rad below its upper limit moving toward it at 1 rad/s.
        let t = guard2([0.0, 2.0 - 0.08], [0.0, 1.0], &p);
        let damp = p.damping * 0.02 * (1.0 - 0.08 / z);
        assert!(p.damping * 0.02 < p.max_damping);
        assert!((t[1] + p.spring(0.08, 40.0) + damp).abs() < 1e-12, "{t}");
        // Beyond what the limit can stop, the closest approach is the energy left at the limit
        // over the spring's largest torque.
        let undamped = JointLimitParams { damping: 0.0, ..p };
        let (v, inertia, t_ext) = (3.0, 0.5, 20.0);
        let left = undamped.spring_work(0.0, 40.0) - 0.5 * inertia * v * v - t_ext * z;
        assert!(left < 0.0);
        let got = undamped.closest_approach(v, inertia, 40.0, t_ext);
        assert!(
            (got - left / (g * 40.0)).abs() < 1e-15,
            "{got} vs {}",
            left / (g * 40.0)
        );
    }
}
