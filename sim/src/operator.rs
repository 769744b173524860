//! The synthetic operator: a hand holding the drill (the plant's [`Hand`]: a spring-damper grip
//! whose target moves along minimum-jerk profiles, with force and torque limits), explicit
//! force/torque profiles (ramp, hold, release, noise) and physiological tremor, all seeded.
//!
//! # The grip
//!
//! The grip wrench is the hand's spring-damper toward its (moving) target,
//!
//! `f = K_h (p_grip - p) + D_h (v_grip - v)`, `n = K_hr log(R_grip R^T) + D_hr (w_grip - w)`,
//!
//! optionally restricted to part of the space ([`GripMode`]): a person pushing a drill along its
//! axis braces it sideways and in rotation but not along the push (`ExceptAxis`); a person
//! pushing the drill sideways holds it along the drilling path (`AlongAxis`). The restricted
//! force is then limited to the hand's `max_force`, the torque to `max_torque` (HandParams:
//! 300 N/m, 40 Ns/m, 15 Nm/rad, 1.5 Nms/rad, 60 N, 6 Nm).
//!
//! # Profiles
//!
//! A [`Profile`] is a wrench `W` (base frame, or along the current drill axis) scaled by a
//! trapezoid level: 0 -> 1 over `ramp_up`, held for `hold` (infinite until released), 1 -> 0
//! over `ramp_down`. [`Operator::release_profile`] starts the ramp-down from the current level.
//! Each profile may add relative noise (white noise low-passed at the tremor cut-off).
//!
//! # Tremor
//!
//! Physiological tremor of a hand holding a tool: a force with independent components,
//! Gaussian white noise through a first-order low-pass at `tremor_hz` (default 10 Hz, the
//! 8-12 Hz band), scaled to the standard deviation `tremor_std` (default 0.5 N: the force
//! tremor of a firm grip is a few tenths of a newton). Two normal draws per component every
//! step, whatever the state, so the stream depends only on the seed and the step count.

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_plant::{Hand, HandParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, SimError};

mod profile;

pub use profile::{Profile, ProfileFrame};

/// Operator parameters besides the hand (documented defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperatorParams {
    /// The hand's grip impedance and limits.
    pub hand: HandParams,
    /// Standard deviation of the tremor force per axis \[N\]. Default 0.5 N. Allowed 0 ..= 20.
    pub tremor_std: f64,
    /// Tremor low-pass cut-off \[Hz\]. Default 10 Hz. Allowed 0.1 ..= 100.
    pub tremor_hz: f64,
    /// Reaction time to a haptic event (breakthrough, the robot starting a transition) \[s\].
    /// Default 0.2 s (simple reaction times to unexpected haptic stimuli are 0.15-0.25 s).
    /// Allowed 0 ..= 5.
    pub reaction_time: f64,
    /// Reflex time after the drill breaks through \[s\]: the arm pushing against the thrust
    /// stops when the load gives way (the long-latency response to an unloading of the arm is
    /// 50-100 ms). Default 0.08 s. Allowed 0 ..= 2.
    pub release_reflex_time: f64,
    /// Grip stiffness while bracing the drill (drilling, pushing for a switch) [N/m] and damping
    /// [Ns/m]: a person co-contracts when pushing a tool hard (arm endpoint stiffness
    /// 300-2000 N/m in the pHRI literature). Default 1000 N/m and 80 Ns/m. Allowed 0 ..= 1e5.
    pub brace_stiffness: f64,
    /// Translational damping of the brace [Ns/m].
    pub brace_damping: f64,
    /// Rotational grip stiffness [Nm/rad] and damping [Nms/rad] while bracing. A pistol-grip
    /// power tool's torque reaction is held through the handle as a lever: hand-arm stiffness
    /// at the handle of 2-5 kN/m (Lin, Radwin et al., power-tool torque-reaction studies) at
    /// a lever of about 0.1 m gives 20-50 Nm/rad about the spindle. Default 30 Nm/rad and
    /// 3 Nms/rad. Allowed 0 ..= 1e4.
    pub brace_rot_stiffness: f64,
    /// Rotational damping of the brace [Nms/rad].
    pub brace_rot_damping: f64,
    /// Time a change of grip takes \[s\]: grasping the drill elsewhere, letting go, bracing or
    /// relaxing. The hand's wrench blends from the old grip's to the new one's over it
    /// (C2 smoothstep) instead of jumping: opening or closing the hand and co-contracting the
    /// arm take 50-150 ms (muscle activation and deactivation time constants of tens of ms).
    /// Default 0.1 s. Allowed 0 ..= 2 (0: instant).
    pub grip_change_time: f64,
}

impl Default for OperatorParams {
    fn default() -> Self {
        Self {
            hand: HandParams::default(),
            tremor_std: 0.5,
            tremor_hz: 10.0,
            reaction_time: 0.2,
            release_reflex_time: 0.08,
            brace_stiffness: 1000.0,
            brace_damping: 80.0,
            brace_rot_stiffness: 30.0,
            brace_rot_damping: 3.0,
            grip_change_time: 0.1,
        }
    }
}

/// An error of the operator's hand model (from `pathsnap-plant`), named as the operator's
/// setting (`operator.hand.stiffness`), not as a plant error.
fn hand_error(e: pathsnap_plant::PlantError) -> SimError {
    match e {
        pathsnap_plant::PlantError::Invalid { field, value, allowed } => SimError::Invalid {
            field: format!("operator.{field}"),
            value,
            allowed,
        },
        other => SimError::invalid("operator.hand", other, "a valid hand configuration"),
    }
}

impl OperatorParams {
    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<(), SimError> {
        self.hand.validate().map_err(hand_error)?;
        let range = |name: &str, v: f64, lo: f64, hi: f64| -> Result<(), SimError> {
            check_finite(name, &[v])?;
            if v < lo || v > hi {
                return Err(SimError::invalid(name, v, format!("{lo} ..= {hi}")));
            }
            Ok(())
        };
        range("operator.tremor_std", self.tremor_std, 0.0, 20.0)?;
        range("operator.tremor_hz", self.tremor_hz, 0.1, 100.0)?;
        range("operator.reaction_time", self.reaction_time, 0.0, 5.0)?;
        range("operator.brace_stiffness", self.brace_stiffness, 0.0, 1e5)?;
        range("operator.release_reflex_time", self.release_reflex_time, 0.0, 2.0)?;
        range("operator.brace_damping", self.brace_damping, 0.0, 1e5)?;
        range("operator.brace_rot_stiffness", self.brace_rot_stiffness, 0.0, 1e4)?;
        range("operator.brace_rot_damping", self.brace_rot_damping, 0.0, 1e4)?;
        range("operator.grip_change_time", self.grip_change_time, 0.0, 2.0)
    }
}

/// Which part of the grip acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GripMode {
    /// Position and orientation (as far as the hand holds them).
    Full,
    /// Only the force component along the unit axis (and the torque).
    AlongAxis(Vector3<f64>),
    /// Everything except the spring force along the unit axis: the arm pushes along the axis by
    /// an explicit profile and only damps motion along it.
    ExceptAxis(Vector3<f64>),
}

/// What the operator is doing (the `/operator` channel's `activity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// Not touching the drill.
    #[default]
    Idle,
    /// Holding the drill where it is.
    Holding,
    /// Moving the drill to a target pose.
    Guiding,
    /// Pushing toward another path.
    Pushing,
    /// Pushing the drill into the panel.
    Drilling,
    /// Pulling the drill back out.
    Retracting,
}

impl Activity {
    /// The snake_case name, as the `/operator` channel writes it.
    pub fn name(self) -> &'static str {
        match self {
            Activity::Idle => "idle",
            Activity::Holding => "holding",
            Activity::Guiding => "guiding",
            Activity::Pushing => "pushing",
            Activity::Drilling => "drilling",
            Activity::Retracting => "retracting",
        }
    }
}

/// TCP pose and twist as the operator feels them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpState {
    /// TCP position, base frame \[m\].
    pub pos: Vector3<f64>,
    /// TCP orientation, base frame.
    pub rot: UnitQuaternion<f64>,
    /// TCP twist `[v; w]`, base frame [m/s, rad/s].
    pub twist: Vector6<f64>,
}

impl TcpState {
    /// Linear velocity [m/s].
    pub fn vel(&self) -> Vector3<f64> {
        Vector3::new(self.twist[0], self.twist[1], self.twist[2])
    }
    /// Angular velocity [rad/s].
    pub fn omega(&self) -> Vector3<f64> {
        Vector3::new(self.twist[3], self.twist[4], self.twist[5])
    }
    /// The drill axis (the TCP's z axis), a unit vector.
    pub fn axis(&self) -> Vector3<f64> {
        self.rot * Vector3::z()
    }
}

/// The operator's wrench of one step, by source.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatorWrench {
    /// The grip's spring-damper wrench [N, Nm].
    pub grip: Vector6<f64>,
    /// The sum of the explicit profiles [N, Nm].
    pub profiles: Vector6<f64>,
    /// The physiological tremor \[N\].
    pub tremor: Vector6<f64>,
    /// Everything the operator applies to the TCP [N, Nm].
    pub total: Vector6<f64>,
}

/// The synthetic operator.
#[derive(Debug, Clone)]
pub struct Operator {
    /// The operator's parameters.
    pub params: OperatorParams,
    /// The hand: its grip target and what it holds.
    pub hand: Hand,
    /// Which part of the grip acts.
    pub grip: GripMode,
    /// Bracing: the grip uses the brace impedance of [`OperatorParams`] instead of the hand's
    /// (kept across moves; letting go ends it).
    pub braced: bool,
    /// The explicit force/torque profiles running.
    pub profiles: Vec<Profile>,
    /// What the operator is doing.
    pub activity: Activity,
    next_id: u64,
    rng: ChaCha8Rng,
    tremor_state: Vector3<f64>,
    profile_noise_state: Vector3<f64>,
    last: OperatorWrench,
    /// The grip of the last step (a change starts a blend).
    grip_key: GripKey,
    /// A running grip change: its start time and the wrench difference it blends out.
    grip_blend: Option<(f64, Vector6<f64>)>,
}

/// What determines the grip's law: holding, bracing, the grip mode and the hand's move.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GripKey {
    holding: bool,
    braced: bool,
    grip: GripMode,
    hold: (bool, bool),
    move_start: Option<(u64, u64)>,
}

impl Operator {
    /// A validated operator whose tremor stream is seeded with `seed`.
    pub fn new(params: OperatorParams, seed: u64) -> Result<Self, SimError> {
        params.validate()?;
        Ok(Self {
            hand: Hand::new(params.hand).map_err(hand_error)?,
            params,
            grip: GripMode::Full,
            braced: false,
            profiles: Vec::new(),
            activity: Activity::Idle,
            next_id: 1,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6f70_6572_6174_6f72),
            tremor_state: Vector3::zeros(),
            profile_noise_state: Vector3::zeros(),
            last: OperatorWrench::default(),
            grip_key: GripKey {
                holding: false,
                braced: false,
                grip: GripMode::Full,
                hold: (true, true),
                move_start: None,
            },
            grip_blend: None,
        })
    }

    fn grip_key(&self) -> GripKey {
        GripKey {
            holding: self.hand.is_holding(),
            braced: self.braced,
            grip: self.grip,
            hold: (self.hand.hold_position, self.hand.hold_orientation),
            move_start: self
                .hand
                .motion
                .as_ref()
                .map(|m| (m.t0.to_bits(), m.duration.to_bits())),
        }
    }

    /// The grip wrench with a change of grip blended in: `new + w(s) (old - new(t_c))`,
    /// `w(s) = 1 - (10 s^3 - 15 s^4 + 6 s^5)`, `s = (t - t_c) / grip_change_time`.
    fn blended_grip(&mut self, t: f64, tcp: &TcpState) -> Vector6<f64> {
        let new = self.grip_wrench(t, tcp);
        let key = self.grip_key();
        let tb = self.params.grip_change_time;
        if key != self.grip_key {
            self.grip_key = key;
            let offset = self.last.grip - new;
            self.grip_blend = (tb > 0.0 && offset.amax() > 0.0).then_some((t, offset));
        }
        let Some((t0, offset)) = self.grip_blend else {
            return new;
        };
        let s = ((t - t0) / tb).clamp(0.0, 1.0);
        if s >= 1.0 {
            self.grip_blend = None;
            return new;
        }
        new + offset * (1.0 - s * s * s * (10.0 + s * (-15.0 + 6.0 * s)))
    }

    /// Grips the TCP where it is (no force at first).
    pub fn grab(&mut self, t: f64, tcp: &TcpState) -> Result<(), SimError> {
        self.hand.hold_position = true;
        self.hand.hold_orientation = true;
        self.hand.motion = None;
        self.hand
            .move_to(t, 0.0, &tcp.pos, &tcp.rot, tcp.pos, tcp.rot)
            .map_err(hand_error)?;
        self.grip = GripMode::Full;
        if self.activity == Activity::Idle {
            self.activity = Activity::Holding;
        }
        Ok(())
    }

    /// Moves the grip to a target pose along a minimum-jerk profile (grabbing first if the
    /// hand is free).
    pub fn move_to(
        &mut self,
        t: f64,
        tcp: &TcpState,
        secs: f64,
        pos: Vector3<f64>,
        rot: UnitQuaternion<f64>,
    ) -> Result<(), SimError> {
        check_finite("move.pos", pos.as_slice())?;
        check_finite("move.secs", &[secs])?;
        if !(0.0..=600.0).contains(&secs) {
            return Err(SimError::invalid("move.secs", format!("{secs} s"), "0 ..= 600 s"));
        }
        if !self.hand.is_holding() {
            self.grab(t, tcp)?;
        }
        self.hand
            .move_to(t, secs, &tcp.pos, &tcp.rot, pos, rot)
            .map_err(hand_error)?;
        self.grip = GripMode::Full;
        self.activity = Activity::Guiding;
        Ok(())
    }

    /// Lets go of the drill.
    pub fn release(&mut self) {
        self.hand.release();
        self.grip = GripMode::Full;
        self.braced = false;
        self.activity = if self.profiles.is_empty() {
            Activity::Idle
        } else {
            Activity::Pushing
        };
    }

    /// Starts a profile; returns its id.
    #[allow(clippy::too_many_arguments)]
    pub fn add_profile(
        &mut self,
        t: f64,
        wrench: Vector6<f64>,
        frame: ProfileFrame,
        ramp_up: f64,
        hold: f64,
        ramp_down: f64,
        noise: f64,
    ) -> Result<u64, SimError> {
        if self.profiles.len() >= 64 {
            return Err(SimError::invalid("push", "64 active profiles", "at most 64 at once"));
        }
        let id = self.next_id;
        self.profiles
            .push(Profile::new(id, wrench, frame, t, ramp_up, hold, ramp_down, noise)?);
        self.next_id += 1;
        Ok(id)
    }

    /// Makes profile `id` a zero-mean vibration at `hz` (0.1 ..= 200 Hz).
    pub fn set_profile_frequency(&mut self, id: u64, hz: f64) -> Result<(), SimError> {
        check_finite("vibrate.hz", &[hz])?;
        if !(0.1..=200.0).contains(&hz) {
            return Err(SimError::invalid("vibrate.hz", format!("{hz} Hz"), "0.1 ..= 200 Hz"));
        }
        if let Some(p) = self.profiles.iter_mut().find(|p| p.id == id) {
            p.hz = hz;
        }
        Ok(())
    }

    /// Ramps a profile down from its current level; false if there is no such profile.
    pub fn release_profile(&mut self, t: f64, id: u64) -> bool {
        match self.profiles.iter_mut().find(|p| p.id == id) {
            Some(p) => {
                if p.released.is_none() {
                    p.released = Some((t, p.level(t)));
                }
                true
            }
            None => false,
        }
    }

    /// Ramps every profile down.
    pub fn release_all_profiles(&mut self, t: f64) {
        for p in &mut self.profiles {
            if p.released.is_none() {
                p.released = Some((t, p.level(t)));
            }
        }
    }

    /// The profile's level now (None if it has ended or never existed).
    pub fn profile_level(&self, t: f64, id: u64) -> Option<f64> {
        self.profiles.iter().find(|p| p.id == id).map(|p| p.level(t))
    }

    /// The grip target pose now (while holding).
    pub fn grip_target(&self, t: f64) -> Option<(Vector3<f64>, UnitQuaternion<f64>)> {
        self.hand.motion.as_ref().map(|m| {
            let (p, r, _) = m.at(t);
            (p, r)
        })
    }

    /// The wrench of one step at time t (advances the noise stream by one step of `dt`).
    pub fn wrench(&mut self, t: f64, dt: f64, tcp: &TcpState) -> OperatorWrench {
        let mut out = OperatorWrench {
            grip: self.blended_grip(t, tcp),
            ..OperatorWrench::default()
        };
        // Noise: always the same number of draws per step.
        let a = 1.0 - (-std::f64::consts::TAU * self.params.tremor_hz * dt).exp();
        // Scaling so the stationary standard deviation of the low-passed noise is 1:
        // var = a / (2 - a) for unit white input.
        let gain = ((2.0 - a) / a).sqrt();
        let mut draw = || -> f64 { StandardNormal.sample(&mut self.rng) };
        let w1 = Vector3::new(draw(), draw(), draw());
        let w2 = Vector3::new(draw(), draw(), draw());
        self.tremor_state += a * (gain * w1 - self.tremor_state);
        self.profile_noise_state += a * (gain * w2 - self.profile_noise_state);
        if self.hand.is_holding() || !self.profiles.is_empty() {
            let f = self.params.tremor_std * self.tremor_state;
            out.tremor = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
        }
        let axis = tcp.axis();
        for p in &self.profiles {
            let level = p.level(t);
            if level == 0.0 {
                continue;
            }
            let w = match p.frame {
                ProfileFrame::World => p.wrench,
                ProfileFrame::DrillAxis => {
                    let f = axis * p.wrench[0];
                    let n = axis * p.wrench[3];
                    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
                }
            };
            let osc = if p.hz > 0.0 {
                (std::f64::consts::TAU * p.hz * (t - p.t0)).sin()
            } else {
                1.0
            };
            let mut w = w * (level * osc);
            if p.noise > 0.0 {
                let f = w.fixed_rows::<3>(0).norm() * p.noise * self.profile_noise_state;
                w += Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
            }
            out.profiles += w;
        }
        self.profiles.retain(|p| !p.finished(t));
        out.total = out.grip + out.profiles + out.tremor;
        self.last = out;
        out
    }

    /// The last step's wrench.
    pub fn last_wrench(&self) -> &OperatorWrench {
        &self.last
    }

    /// The hand's spring-damper law ([`Hand::spring_damper`]) with the hand's or the brace's
    /// gains, restricted by the [`GripMode`] and limited ([`Hand::limit`]).
    fn grip_wrench(&self, t: f64, tcp: &TcpState) -> Vector6<f64> {
        let hp = &self.params.hand;
        let op = &self.params;
        let gains = if self.braced {
            [
                op.brace_stiffness,
                op.brace_damping,
                op.brace_rot_stiffness,
                op.brace_rot_damping,
            ]
        } else {
            [hp.stiffness, hp.damping, hp.rot_stiffness, hp.rot_damping]
        };
        let Some((mut spring, mut damper, n)) = self.hand.spring_damper(t, &tcp.pos, &tcp.rot, &tcp.twist, gains)
        else {
            return Vector6::zeros();
        };
        let mut f = Vector3::zeros();
        if self.hand.hold_position {
            match self.grip {
                GripMode::Full => {}
                GripMode::AlongAxis(a) => {
                    spring = a * a.dot(&spring);
                    damper = a * a.dot(&damper);
                }
                // The arm still damps motion along the push (no spring there).
                GripMode::ExceptAxis(a) => spring -= a * a.dot(&spring),
            }
            f = spring + damper;
        }
        self.hand.limit(f, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trapezoid_ramps_holds_and_releases_from_the_current_level() {
        let mut p = Profile::new(1, Vector6::x() * 10.0, ProfileFrame::World, 1.0, 1.0, 2.0, 0.5, 0.0).unwrap();
        assert_eq!(p.level(0.5), 0.0);
        assert!((p.level(1.5) - 0.5).abs() < 1e-12);
        assert_eq!(p.level(3.0), 1.0);
        assert!((p.level(4.25) - 0.5).abs() < 1e-12);
        assert!(p.finished(4.5) && !p.finished(4.4));
        p.released = Some((1.5, p.level(1.5)));
        assert!((p.level(1.75) - 0.25).abs() < 1e-12);
        assert!(p.finished(2.0));
    }

    #[test]
    fn tremor_has_the_configured_standard_deviation_and_depends_only_on_the_seed() {
        let tcp = TcpState {
            pos: Vector3::zeros(),
            rot: UnitQuaternion::identity(),
            twist: Vector6::zeros(),
        };
        let run = |seed| {
            let mut op = Operator::new(OperatorParams::default(), seed).unwrap();
            op.grab(0.0, &tcp).unwrap();
            (0..20000)
                .map(|k| op.wrench(k as f64 * 1e-3, 1e-3, &tcp).tremor[0])
                .collect::<Vec<_>>()
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert_ne!(a, run(8));
        let std = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        assert!((std - 0.5).abs() < 0.1, "{std}");
    }

    #[test]
    fn bad_profiles_are_rejected() {
        let w = Vector6::x();
        assert!(Profile::new(1, w * f64::NAN, ProfileFrame::World, 0.0, 1.0, 1.0, 1.0, 0.0).is_err());
        assert!(Profile::new(1, w * 5000.0, ProfileFrame::World, 0.0, 1.0, 1.0, 1.0, 0.0).is_err());
        assert!(Profile::new(1, w, ProfileFrame::World, 0.0, -1.0, 1.0, 1.0, 0.0).is_err());
        assert!(Profile::new(1, w, ProfileFrame::World, 0.0, 1.0, f64::INFINITY, 1.0, 0.0).is_ok());
    }
}
