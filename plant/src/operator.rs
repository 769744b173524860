//! A synthetic operator's hand: it holds the TCP like a spring-damper and moves its grip toward
//! target poses along minimum-jerk profiles (Flash & Hogan 1985, the thesis's \[34\]), with the
//! force and torque a person can comfortably exert as limits.
//!
//! Parameters (documented defaults, from the pHRI literature on arm impedance during guiding):
//! grip stiffness 300 N/m and 15 Nm/rad, damping 40 Ns/m and 1.5 Nms/rad (a relaxed but firm
//! grip), force limit 60 N and torque limit 6 Nm (sustained one-handed guiding forces).

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, PlantError};

/// Hand impedance and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandParams {
    /// Translational grip stiffness [N/m].
    pub stiffness: f64,
    /// Translational grip damping [Ns/m].
    pub damping: f64,
    /// Rotational grip stiffness [Nm/rad].
    pub rot_stiffness: f64,
    /// Rotational grip damping [Nms/rad].
    pub rot_damping: f64,
    /// Largest force \[N\] the hand exerts.
    pub max_force: f64,
    /// Largest torque \[Nm\] the hand exerts.
    pub max_torque: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self {
            stiffness: 300.0,
            damping: 40.0,
            rot_stiffness: 15.0,
            rot_damping: 1.5,
            max_force: 60.0,
            max_torque: 6.0,
        }
    }
}

impl HandParams {
    /// Checks that every value is finite and non-negative (naming the field).
    pub fn validate(&self) -> Result<(), PlantError> {
        for (name, v) in [
            ("hand.stiffness", self.stiffness),
            ("hand.damping", self.damping),
            ("hand.rot_stiffness", self.rot_stiffness),
            ("hand.rot_damping", self.rot_damping),
            ("hand.max_force", self.max_force),
            ("hand.max_torque", self.max_torque),
        ] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(PlantError::invalid(name, v, ">= 0"));
            }
        }
        Ok(())
    }
}

/// A minimum-jerk move from `from` to `to` over `[t0, t0 + duration]`:
/// `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MinJerk {
    /// Start time \[s\].
    pub t0: f64,
    /// Duration \[s\]; zero or less jumps to the end.
    pub duration: f64,
    /// Start position \[m\].
    pub from_pos: Vector3<f64>,
    /// End position \[m\].
    pub to_pos: Vector3<f64>,
    /// Start orientation.
    pub from_rot: UnitQuaternion<f64>,
    /// End orientation.
    pub to_rot: UnitQuaternion<f64>,
}

impl MinJerk {
    /// `(s, ds/dt)` at time t.
    pub fn profile(&self, t: f64) -> (f64, f64) {
        if self.duration <= 0.0 {
            return (1.0, 0.0);
        }
        let tau = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / self.duration;
        (s, ds)
    }

    /// Grip pose and twist `[v; w]` at time t.
    pub fn at(&self, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>, Vector6<f64>) {
        let (s, ds) = self.profile(t);
        let delta = self.to_pos - self.from_pos;
        let rel = self.to_rot * self.from_rot.inverse();
        let axis_angle = rel.scaled_axis();
        let rot = UnitQuaternion::from_scaled_axis(axis_angle * s) * self.from_rot;
        let v = delta * ds;
        let w = axis_angle * ds;
        (
            self.from_pos + delta * s,
            rot,
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        )
    }

    /// Whether the move has ended at time `t`.
    pub fn done(&self, t: f64) -> bool {
        t >= self.t0 + self.duration
    }
}

/// The hand: grasping (holding the TCP through its grip impedance) or released.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hand {
    /// The grip's impedance and limits.
    pub params: HandParams,
    /// The current move (the grip holds the final pose after it ends); `None` = let go.
    pub motion: Option<MinJerk>,
    /// Translational grip enabled (a hand can push without constraining rotation).
    pub hold_position: bool,
    /// Rotational grip enabled.
    pub hold_orientation: bool,
}

impl Hand {
    /// A hand with `params` (validated), holding both position and orientation, not moving.
    pub fn new(params: HandParams) -> Result<Self, PlantError> {
        params.validate()?;
        Ok(Self {
            params,
            motion: None,
            hold_position: true,
            hold_orientation: true,
        })
    }

    /// Starts a minimum-jerk move of the grip from the current TCP pose (or from where the last
    /// move was heading, if one is under way) to the target.
    #[allow(clippy::too_many_arguments)]
    pub fn move_to(
        &mut self,
        t: f64,
        duration: f64,
        tcp_pos: &Vector3<f64>,
        tcp_rot: &UnitQuaternion<f64>,
        target_pos: Vector3<f64>,
        target_rot: UnitQuaternion<f64>,
    ) -> Result<(), PlantError> {
        check_finite("move.duration", &[duration])?;
        if duration < 0.0 {
            return Err(PlantError::invalid("move.duration", format!("{duration} s"), ">= 0 s"));
        }
        check_finite("move.target_pos", target_pos.as_slice())?;
        let (from_pos, from_rot) = match &self.motion {
            Some(m) => {
                let (p, r, _) = m.at(t);
                (p, r)
            }
            None => (*tcp_pos, *tcp_rot),
        };
        self.motion = Some(MinJerk {
            t0: t,
            duration,
            from_pos,
            to_pos: target_pos,
            from_rot,
            to_rot: target_rot,
        });
        Ok(())
    }

    /// Lets go of the TCP.
    pub fn release(&mut self) {
        self.motion = None;
    }

    /// Whether the hand grasps the TCP (a move is set).
    pub fn is_holding(&self) -> bool {
        self.motion.is_some()
    }

    /// The wrench `[force; torque]` (base frame) the hand applies to the TCP at time t, given
    /// the TCP pose and twist; magnitude-limited (the direction is kept).
    pub fn wrench(
        &self,
        t: f64,
        tcp_pos: &Vector3<f64>,
        tcp_rot: &UnitQuaternion<f64>,
        tcp_twist: &Vector6<f64>,
    ) -> Vector6<f64> {
        let p = &self.params;
        let gains = [p.stiffness, p.damping, p.rot_stiffness, p.rot_damping];
        let Some((spring, damper, n)) = self.spring_damper(t, tcp_pos, tcp_rot, tcp_twist, gains) else {
            return Vector6::zeros();
        };
        self.limit(spring + damper, n)
    }

    /// The hand's spring-damper law at time t with the gains `[K, D, K_r, D_r]` [N/m, Ns/m,
    /// Nm/rad, Nms/rad], before any limit: the spring force `K (p_grip - p)` and the damper
    /// force `D (v_grip - v)` \[N\] (both zero unless the hand holds the position) and the torque
    /// `K_r log(R_grip R^T) + D_r (w_grip - w)` \[Nm\] (zero unless it holds the orientation).
    /// `None` while the hand is released.
    pub fn spring_damper(
        &self,
        t: f64,
        tcp_pos: &Vector3<f64>,
        tcp_rot: &UnitQuaternion<f64>,
        tcp_twist: &Vector6<f64>,
        [k, d, kr, dr]: [f64; 4],
    ) -> Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
        let m = self.motion.as_ref()?;
        let (p, r, tw) = m.at(t);
        let v = Vector3::new(tcp_twist[0], tcp_twist[1], tcp_twist[2]);
        let w = Vector3::new(tcp_twist[3], tcp_twist[4], tcp_twist[5]);
        let (mut spring, mut damper) = (Vector3::zeros(), Vector3::zeros());
        if self.hold_position {
            spring = k * (p - tcp_pos);
            damper = d * (Vector3::new(tw[0], tw[1], tw[2]) - v);
        }
        let mut n = Vector3::zeros();
        if self.hold_orientation {
            let err = (r * tcp_rot.inverse()).scaled_axis();
            n = kr * err + dr * (Vector3::new(tw[3], tw[4], tw[5]) - w);
        }
        Some((spring, damper, n))
    }

    /// The wrench `[f; n]` with the force limited to `max_force` \[N\] and the torque to
    /// `max_torque` \[Nm\], each keeping its direction.
    pub fn limit(&self, f: Vector3<f64>, n: Vector3<f64>) -> Vector6<f64> {
        let limit = |x: Vector3<f64>, max: f64| {
            let nx = x.norm();
            if nx > max {
                x * (max / nx)
            } else {
                x
            }
        };
        let (f, n) = (limit(f, self.params.max_force), limit(n, self.params.max_torque));
        Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_profile_starts_and_ends_at_rest() {
        let m = MinJerk {
            t0: 1.0,
            duration: 2.0,
            from_pos: Vector3::zeros(),
            to_pos: Vector3::x(),
            from_rot: UnitQuaternion::identity(),
            to_rot: UnitQuaternion::identity(),
        };
        assert_eq!(m.profile(1.0), (0.0, 0.0));
        assert_eq!(m.profile(3.0).0, 1.0);
        assert!(m.profile(3.0).1.abs() < 1e-15);
        let (s, ds) = m.profile(2.0);
        assert!((s - 0.5).abs() < 1e-15 && (ds - 1.875 / 2.0).abs() < 1e-12);
        // ds/dt is the derivative of s.
        let h = 1e-6;
        let fd = (m.profile(1.7 + h).0 - m.profile(1.7 - h).0) / (2.0 * h);
        assert!((fd - m.profile(1.7).1).abs() < 1e-8);
    }

    #[test]
    fn hand_force_is_limited_and_zero_when_released() {
        let mut hand = Hand::new(HandParams::default()).unwrap();
        let z = Vector3::zeros();
        let q = UnitQuaternion::identity();
        assert_eq!(hand.wrench(0.0, &z, &q, &Vector6::zeros()), Vector6::zeros());
        hand.move_to(0.0, 0.0, &z, &q, Vector3::new(1.0, 0.0, 0.0), q).unwrap();
        let w = hand.wrench(0.0, &z, &q, &Vector6::zeros());
        assert!((w.norm() - 60.0).abs() < 1e-12 && w[0] > 0.0);
        assert!(Hand::new(HandParams {
            max_force: -1.0,
            ..HandParams::default()
        })
        .is_err());
    }
}
