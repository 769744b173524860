//! Controller parameters, serde-able and validated; the thesis's presets (Tables A.3-A.5) are
//! in [`crate::presets`].

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};

/// Diagonal impedance `(M^d, D^d, K^d)` of (3.35), entries ordered
/// `[par, perp, bin, rot_x, rot_y, rot_z]` (path frame for translation, base frame for rotation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impedance {
    /// Virtual masses \[kg\] and inertias.
    pub mass: [f64; 6],
    /// Virtual damping [Ns/m], [Nms/rad].
    pub damping: [f64; 6],
    /// Virtual stiffness [N/m]; rotational stiffness acts on the quaternion error vector.
    pub stiffness: [f64; 6],
}

impl Impedance {
    /// Masses > 0 where used (`translation`/`rotation`), damping > 0 where used, stiffness >= 0.
    pub fn validate(&self, field: &str, translation: bool, rotation: bool) -> Result<(), ControlError> {
        // (The names are formatted only for an error: validation allocates nothing when it
        // passes, so a run-time change inside a control step stays allocation-free.)
        for (part, v) in [
            ("mass", &self.mass),
            ("damping", &self.damping),
            ("stiffness", &self.stiffness),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                check_finite(&format!("{field}.{part}"), v)?;
            }
        }
        for i in 0..6 {
            let used = if i < 3 { translation } else { rotation };
            if !used {
                continue;
            }
            if self.mass[i] <= 0.0 {
                return Err(ControlError::invalid(
                    format!("{field}.mass[{i}]"),
                    self.mass[i],
                    "> 0 (a virtual mass the path controller divides by)",
                ));
            }
            if self.damping[i] <= 0.0 {
                return Err(ControlError::invalid(
                    format!("{field}.damping[{i}]"),
                    self.damping[i],
                    "> 0 (positive definite damping)",
                ));
            }
            if self.stiffness[i] < 0.0 {
                return Err(ControlError::invalid(
                    format!("{field}.stiffness[{i}]"),
                    self.stiffness[i],
                    ">= 0 (positive semi-definite stiffness)",
                ));
            }
        }
        Ok(())
    }

    /// Transversal stiffness `k_perp` (the larger of perp and bin).
    pub fn k_transversal(&self) -> f64 {
        self.stiffness[1].max(self.stiffness[2])
    }
    /// Rotational stiffness `k_r` (the largest).
    pub fn k_rotational(&self) -> f64 {
        self.stiffness[3].max(self.stiffness[4]).max(self.stiffness[5])
    }
}

/// How the per-path translational and rotational weights combine into `mu_i` for coupled
/// snapping (4.11). The thesis's (5.1) says `max`; pathsnap uses `min` (docs/thesis.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightCombination {
    /// `mu_i = min(mu_t, mu_r)`: a path snaps only when both the position and the orientation are close (the default).
    #[default]
    Min,
    /// `mu_i = max(mu_t, mu_r)`: either closeness snaps (the thesis's (5.1)).
    Max,
    /// `mu_i = mu_t mu_r`.
    Product,
}

/// Coupled (4.11): translation and rotation lock together; decoupled (4.12): separately.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Translation and rotation snap together with one weight `mu_i` (4.11).
    #[default]
    Coupled,
    /// Translation snaps with `mu_t`, rotation with `mu_r` (4.12).
    Decoupled,
}

/// Path Snap-In weights (4.5), damping (4.9)-(4.10) and the human force limits of (4.20).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SnapParams {
    /// `d_0,t` \[m\] and slope `c_t`.
    pub d0_t: f64,
    /// Slope `c_t` of the translational sigmoid (4.5), dimensionless (it multiplies `d / d0`).
    pub c_t: f64,
    /// `d_0,r` (dimensionless, a quaternion-vector norm) and slope `c_r`.
    pub d0_r: f64,
    /// Slope `c_r` of the rotational sigmoid (4.5), dimensionless.
    pub c_r: f64,
    /// `D_dam,t` [1/s], `c_dam,t`: the damping (4.9) is a virtual input, an acceleration
    /// `-nu D_dam v` (Table A.4's "Ns/m" is per unit virtual mass).
    pub d_dam_t: [f64; 3],
    /// Slope `c_dam,t` of the translational damping weight (4.10), dimensionless (it acts on `mu`).
    pub c_dam_t: f64,
    /// `D_dam,r` [1/s], `c_dam,r` (an angular acceleration `-nu D_dam,r omega`).
    pub d_dam_r: [f64; 3],
    /// Slope `c_dam,r` of the rotational damping weight (4.10), dimensionless.
    pub c_dam_r: f64,
    /// Largest admissible human force `f_h,t` \[N\] (Table A.5: 80 N).
    pub f_h_t: f64,
    /// Largest admissible rotational spring term `f_h,r`, in the units of `K^d_r eps`. The thesis
    /// gives no value; 80 (numerically equal to `f_h,t`) admits its presets (Table A.4 needs
    /// > 50, Table A.3 > 20).
    pub f_h_r: f64,
    /// Coupled (4.11) or decoupled (4.12) snapping.
    pub coupling: Coupling,
    /// How `mu_t` and `mu_r` combine into `mu_i` when coupled.
    pub combination: WeightCombination,
    /// With external-torque feedback on, the free (nu-weighted) motion is
    /// `nu (f_ext / m_free - D_dam v)`: the virtual mass \[kg\] and rotational inertia [kg m^2]
    /// of the free TCP. (Without feedback the robot's own inertia plays this role, as in the
    /// thesis.) Defaults: about the iiwa's apparent TCP mass and wrist inertia with the drill.
    pub free_mass_t: f64,
    /// The free TCP's rotational inertia [kg m^2] (see `free_mass_t`).
    pub free_inertia_r: f64,
}

impl SnapParams {
    /// Checks every value (finite, positive) and the safety bound (4.20) against the impedance `imp`; `translation` is false when every path is a fixed orientation.
    pub fn validate(&self, imp: &Impedance, translation: bool) -> Result<(), ControlError> {
        for (name, v) in [
            ("snap.d0_t", self.d0_t),
            ("snap.c_t", self.c_t),
            ("snap.d0_r", self.d0_r),
            ("snap.c_r", self.c_r),
            ("snap.c_dam_t", self.c_dam_t),
            ("snap.c_dam_r", self.c_dam_r),
            ("snap.f_h_t", self.f_h_t),
            ("snap.f_h_r", self.f_h_r),
            ("snap.free_mass_t", self.free_mass_t),
            ("snap.free_inertia_r", self.free_inertia_r),
        ] {
            check_finite(name, &[v])?;
            if v <= 0.0 {
                return Err(ControlError::invalid(name, v, "> 0"));
            }
        }
        check_finite("snap.d_dam_t", &self.d_dam_t)?;
        check_finite("snap.d_dam_r", &self.d_dam_r)?;
        for (name, d) in [("snap.d_dam_t", self.d_dam_t), ("snap.d_dam_r", self.d_dam_r)] {
            if let Some(i) = d.iter().position(|x| *x <= 0.0) {
                return Err(ControlError::invalid(
                    format!("{name}[{i}]"),
                    d[i],
                    "> 0 (positive definite damping)",
                ));
            }
        }
        // Safety bound (4.20): the attracting spring force never exceeds the human limit.
        let k_perp = imp.k_transversal();
        if translation && k_perp > 0.0 && self.d0_t >= self.f_h_t / k_perp {
            return Err(ControlError::invalid(
                "snap.d0_t",
                format!("{} m (k_perp = {k_perp} N/m, f_h,t = {} N)", self.d0_t, self.f_h_t),
                format!("d0_t < f_h,t / k_perp = {} m (4.20a)", self.f_h_t / k_perp),
            ));
        }
        let k_r = imp.k_rotational();
        if k_r > 0.0 && self.d0_r >= self.f_h_r / k_r {
            return Err(ControlError::invalid(
                "snap.d0_r",
                format!("{} (k_r = {k_r}, f_h,r = {})", self.d0_r, self.f_h_r),
                format!("d0_r < f_h,r / k_r = {} (4.20b)", self.f_h_r / k_r),
            ));
        }
        Ok(())
    }
}

/// Nullspace stabilisation (3.41)-(3.45).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NullspaceKind {
    /// `v_n = -D_n qd - K_n (q - q0)` (3.43).
    Pd,
    /// `v_n = -D_n qd + tau_kn(q)` with the joint-limit barrier (3.44)-(3.45).
    Barrier,
    /// Both springs together (the thesis lists K_n and k_n in every table).
    #[default]
    PdAndBarrier,
}

/// Nullspace stabilisation gains (3.41)-(3.45), accelerations as in (3.41).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullspaceParams {
    /// Which nullspace law.
    pub kind: NullspaceKind,
    /// `K_n = k_pd I` [1/s^2] (the thesis's "N/m": (3.43) is an acceleration, `v_n`).
    pub k_pd: f64,
    /// Barrier gain `k_n` of (3.44) [rad^3/s^2]: `k_n / d^2` is a joint acceleration.
    pub k_barrier: f64,
    /// `D_n = d I` [1/s] (the thesis's "Ns/m").
    pub damping: f64,
    /// Barrier width `Delta q_i` as a fraction of each joint's range (Tables: 0.2).
    pub barrier_fraction: f64,
}

impl NullspaceParams {
    /// Checks that every gain is finite and non-negative and the barrier fraction in (0, 0.5).
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("nullspace.k_pd", self.k_pd),
            ("nullspace.k_barrier", self.k_barrier),
            ("nullspace.damping", self.damping),
        ] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(ControlError::invalid(name, v, ">= 0"));
            }
        }
        check_finite("nullspace.barrier_fraction", &[self.barrier_fraction])?;
        if !(self.barrier_fraction > 0.0 && self.barrier_fraction < 0.5) {
            return Err(ControlError::invalid(
                "nullspace.barrier_fraction",
                self.barrier_fraction,
                "0 < fraction < 0.5",
            ));
        }
        Ok(())
    }
}

/// Damped least squares for the right pseudoinverse near singularities:
/// `J^+ = J^T (J J^T + lambda^2 I)^-1` with `lambda^2 = lambda_max^2 (1 - (w / w0)^2)` when the
/// manipulability `w = sqrt(det(J J^T))` falls below `w0`, and `lambda = 0` otherwise (exact
/// pseudoinverse).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PseudoinverseParams {
    /// Manipulability threshold `w0` (units m^3 rad^3 for the 6x7 TCP Jacobian).
    pub manipulability_threshold: f64,
    /// Largest damping `lambda_max`.
    pub lambda_max: f64,
}

impl PseudoinverseParams {
    /// Checks that both values are finite and positive.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("pseudoinverse.manipulability_threshold", self.manipulability_threshold),
            ("pseudoinverse.lambda_max", self.lambda_max),
        ] {
            check_finite(name, &[v])?;
            if v <= 0.0 {
                return Err(ControlError::invalid(name, v, "> 0"));
            }
        }
        Ok(())
    }
}

/// Gravity compensation with Cartesian damping:
/// `tau = g(q) - J^T diag(damping_t, damping_r) [v; w] - damping_joint qd`. The settings keep
/// their short names (`gravity_comp.d_t`, `.d_r`, `.d_joint`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityCompParams {
    /// Translational TCP damping [Ns/m] (setting `gravity_comp.d_t`).
    #[serde(rename = "d_t")]
    pub damping_t: f64,
    /// Rotational TCP damping [Nms/rad] (setting `gravity_comp.d_r`).
    #[serde(rename = "d_r")]
    pub damping_r: f64,
    /// Joint damping [Nms/rad] (setting `gravity_comp.d_joint`; keeps the elbow from drifting).
    #[serde(rename = "d_joint")]
    pub damping_joint: f64,
}

impl GravityCompParams {
    /// Checks that the dampings are finite and non-negative.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("gravity_comp.d_t", self.damping_t),
            ("gravity_comp.d_r", self.damping_r),
            ("gravity_comp.d_joint", self.damping_joint),
        ] {
            check_finite(name, &[v])?;
            if v < 0.0 {
                return Err(ControlError::invalid(name, v, ">= 0"));
            }
        }
        Ok(())
    }
}

/// Desired path coordinates `xi^d`, `xi_dot^d`, `xi_ddot^d` (Tables A.4/A.5: all zero).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSetpoint {
    /// `xi^d` \[m\].
    pub xi: [f64; 3],
    /// `xi_dot^d` [m/s].
    pub xi_dot: [f64; 3],
    /// `xi_ddot^d` [m/s^2].
    pub xi_ddot: [f64; 3],
}

/// Path Switch (Section 4.2, Table A.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSwitchParams {
    /// Trajectory-tracking impedance `(M_k, D_k, K_k)` of (4.44), base-frame axes
    /// `[x, y, z, rot_x, rot_y, rot_z]`.
    pub trajectory: Impedance,
    /// Distance-based adaptation gain `eps_d` [1/(m s)] (4.34).
    pub eps_d: f64,
    /// Force-based adaptation gain `eps_f` [1/(N s)] (4.38).
    pub eps_f: f64,
    /// Belief threshold `b_th` that starts a transition, in (0, 1).
    pub b_th: f64,
    /// Admissible human force `f_h,t` \[N\] scaling the switching forces (4.37).
    pub f_h_t: f64,
    /// Cone half-angle `phi` \[deg\] of the candidate search (4.29), in (0, 90].
    pub phi_deg: f64,
    /// Duration parameters `c_t` [s/m] and `c_r` \[s\] (4.71)-(4.72).
    pub c_t: f64,
    /// Duration parameter `c_r` \[s\] (4.72).
    pub c_r: f64,
    /// Shortest transition \[s\] ((4.74) goes to zero for a close target; docs/thesis.md).
    pub duration_floor: f64,
    /// Check by inverse kinematics that the target pose is reachable within the joint limits
    /// before starting a transition.
    pub check_reachability: bool,
    /// The transition polynomial: the thesis's quintic, or degree 7 with the torque's rate of
    /// change also matched at t0 (default).
    pub shape: crate::transition::Shape,
}

impl PathSwitchParams {
    /// Checks every value's range (named in the error) and the trajectory impedance.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.trajectory.validate("switch.trajectory", true, true)?;
        if let Some(i) = self.trajectory.stiffness.iter().position(|k| *k <= 0.0) {
            return Err(ControlError::invalid(
                format!("switch.trajectory.stiffness[{i}]"),
                self.trajectory.stiffness[i],
                "> 0 (the trajectory controller tracks all six directions)",
            ));
        }
        for (name, v) in [
            ("switch.eps_d", self.eps_d),
            ("switch.eps_f", self.eps_f),
            ("switch.f_h_t", self.f_h_t),
            ("switch.c_t", self.c_t),
            ("switch.c_r", self.c_r),
            ("switch.duration_floor", self.duration_floor),
        ] {
            check_finite(name, &[v])?;
            if v <= 0.0 {
                return Err(ControlError::invalid(name, v, "> 0"));
            }
        }
        check_finite("switch.b_th", &[self.b_th])?;
        if !(self.b_th > 0.0 && self.b_th < 1.0) {
            return Err(ControlError::invalid("switch.b_th", self.b_th, "0 < b_th < 1"));
        }
        check_finite("switch.phi_deg", &[self.phi_deg])?;
        if !(self.phi_deg > 0.0 && self.phi_deg <= 90.0) {
            return Err(ControlError::invalid(
                "switch.phi_deg",
                format!("{} deg", self.phi_deg),
                "0 < phi <= 90 deg",
            ));
        }
        Ok(())
    }
}

/// Everything the controller needs besides the model and the paths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// The path impedance (3.38): `M`, `D`, `K` in path axes.
    pub impedance: Impedance,
    /// Path Snap-In.
    pub snap: SnapParams,
    /// Nullspace stabilisation.
    pub nullspace: NullspaceParams,
    /// The damped pseudoinverse.
    pub pseudoinverse: PseudoinverseParams,
    /// Gravity compensation mode's damping.
    pub gravity_comp: GravityCompParams,
    /// The desired path coordinates.
    pub setpoint: PathSetpoint,
    /// Path Switch.
    pub switch: PathSwitchParams,
    /// The momentum observer and the force estimate it hands to the belief system.
    pub observer: crate::observer::ObserverParams,
    /// Control period \[s\] (the observer and the transition timing use it).
    pub sample_time: f64,
    /// Feed the measured external torque back ((3.32), (3.38)); the thesis ran without.
    pub tau_ext_feedback: bool,
    /// Saturate the output at the robot's torque limits.
    pub torque_saturation: bool,
    /// Optional largest per-step change of any joint torque \[Nm\]; off for replication. A
    /// safety net only: the hand-over blend keeps the torque smooth without it.
    pub torque_rate_limit: Option<f64>,
    /// How the measured external torque is fed back when `tau_ext_feedback` is on.
    #[serde(default)]
    pub feedback: crate::feedback::FeedbackParams,
    /// The blend that carries the torque over a change of the control law.
    #[serde(default)]
    pub handover: crate::handover::HandoverParams,
    /// The joint-limit guard of every mode.
    #[serde(default)]
    pub joint_limits: crate::joint_limits::JointLimitParams,
}

impl ControllerParams {
    /// The checks every mode needs.
    pub fn validate_common(&self) -> Result<(), ControlError> {
        self.nullspace.validate()?;
        self.feedback.validate()?;
        self.handover.validate()?;
        self.joint_limits.validate()?;
        self.pseudoinverse.validate()?;
        self.gravity_comp.validate()?;
        check_finite("setpoint.xi", &self.setpoint.xi)?;
        check_finite("setpoint.xi_dot", &self.setpoint.xi_dot)?;
        check_finite("setpoint.xi_ddot", &self.setpoint.xi_ddot)?;
        check_finite("sample_time", &[self.sample_time])?;
        if !(self.sample_time > 0.0 && self.sample_time <= 0.1) {
            return Err(ControlError::invalid(
                "sample_time",
                format!("{} s", self.sample_time),
                "0 < sample_time <= 0.1 s",
            ));
        }
        let o = &self.observer;
        for (name, v) in [
            ("observer.gain", o.gain),
            ("observer.force_threshold", o.force_threshold),
            ("observer.deadband", o.deadband),
        ] {
            check_finite(name, &[v])?;
        }
        if o.gain <= 0.0 {
            return Err(ControlError::invalid("observer.gain", o.gain, "> 0 1/s"));
        }
        for (name, v) in [
            ("observer.force_threshold", o.force_threshold),
            ("observer.deadband", o.deadband),
        ] {
            if v < 0.0 {
                return Err(ControlError::invalid(name, v, ">= 0 N"));
            }
        }
        if let Some(hz) = o.lowpass_hz {
            check_finite("observer.lowpass_hz", &[hz])?;
            if hz <= 0.0 {
                return Err(ControlError::invalid("observer.lowpass_hz", hz, "> 0 Hz"));
            }
        }
        if let Some(r) = self.torque_rate_limit {
            check_finite("torque_rate_limit", &[r])?;
            if r <= 0.0 {
                return Err(ControlError::invalid("torque_rate_limit", r, "> 0 Nm per step"));
            }
        }
        Ok(())
    }
}
