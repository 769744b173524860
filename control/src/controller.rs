//! The controller: a mode, a set of paths and the parameters in; joint torques and every
//! internal signal out, every control step, without allocating.
//!
//! All path modes share one law, (3.32) with the combined virtual input of (4.11)/(4.12):
//!
//! `tau = n + M (J^+ (v - Jdot qdot) + (I - J^+ J) v_n) [- tau_e]`
//!
//! where `v = [v_t; v_w]` is the Cartesian virtual input, `n = C qdot + g`, and the bracketed
//! term is present only with external-torque feedback. For a single path (path following)
//! `v` is that path's input (3.38) mapped to Cartesian form (see [`crate::path_coordinates`]);
//! this equals (3.39) because `J_hat^+ = J^+ blockdiag(B^-1, I)` (4.15).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3, Vector6};
use pathsnap_models::{compute_all_terms, Data, RobotModel};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};
use crate::nullspace::{nullspace_input, project};
use crate::observer::MomentumObserver;
use crate::orientation_grid::orientation_paths;
use crate::params::{ControllerParams, Coupling};
use crate::path::Path;
use crate::path_coordinates::{path_state, PathState};
use crate::path_switch::{
    end_boundary, reachable, start_boundary, tracking_input, update_beliefs, SwitchEvent, SwitchState,
};
use crate::pseudoinverse::pseudoinverse;
use crate::transition::{duration, Transition};
use crate::weights::{combine, damping_weight, sigmoid_weight};

/// What the controller does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum Mode {
    /// Gravity compensation with Cartesian damping: the free mode the operator starts in.
    GravityCompensation,
    /// Path-following impedance control on one path (Chapter 3), 0-based index.
    PathFollowing { path: usize },
    /// Path Snap-In over all paths with a translational part (4.1.1).
    SnapIn,
    /// Orientation Snap over the orientation grid, translation free and damped (4.1.2).
    OrientationSnap,
    /// Path Switch (4.2): always on one active path (initially the closest), switching on the
    /// operator's push.
    PathSwitch,
}

/// Sensor values for one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerInput<const N: usize> {
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
    /// Measured external joint torques (used only with feedback on).
    pub tau_ext: SVector<f64, N>,
}

/// Per-path internal signals (for logging and checks).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PathSignals {
    pub theta: f64,
    pub xi: [f64; 3],
    pub xi_dot: [f64; 3],
    /// Distance to the path [m] and rotation error norm ||eps|| (4.7).
    pub d_t: f64,
    pub d_r: f64,
    pub mu_t: f64,
    pub mu_r: f64,
    pub mu: f64,
    /// alpha (3.13); the second-order condition is alpha < 1.
    pub alpha: f64,
    /// theta* clamped at an open end with the TCP beyond it.
    pub beyond_end: bool,
    /// Weighted transversal spring term `mu_t |K_t e_transversal|` [N] (Fig. 4.4).
    pub attraction_t: f64,
}

/// Controller-wide internal signals.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Signals {
    pub mode: Option<Mode>,
    /// One entry per task path (path modes), empty otherwise.
    pub paths: Vec<PathSignals>,
    /// Orientation Snap: `mu_r` and `||eps||` per grid orientation.
    pub orientation_mu_r: Vec<f64>,
    pub orientation_d_r: Vec<f64>,
    /// Sums of the weights and the damping weights (4.6), (4.10).
    pub mu_t: f64,
    pub mu_r: f64,
    pub mu: f64,
    pub nu_t: f64,
    pub nu_r: f64,
    /// The path (or grid orientation) whose weight exceeds 0.5, if any.
    pub active: Option<usize>,
    /// Cartesian virtual input `[v_t; v_w]`.
    pub v: [f64; 6],
    /// Estimated TCP wrench `(J^+)^T tau_ext` [N, Nm].
    pub f_ext: [f64; 6],
    pub manipulability: f64,
    pub lambda_sq: f64,
    /// Nullspace torque `tau_n = M (I - J^+ J) v_n` (3.41) (path modes).
    pub tau_n: Vec<f64>,
    /// Momentum-observer estimate of the TCP wrench `(J^+)^T tau_e_est` (4.27) [N, Nm], and
    /// whether its force passes the threshold (Section 4.2.1).
    pub f_est: [f64; 6],
    pub f_est_valid: bool,
    /// Path Switch: beliefs, their rates, candidates (with theta-bar*), switching forces and
    /// force mismatches per path (4.31)-(4.38).
    pub beliefs: Vec<f64>,
    pub belief_rates: Vec<f64>,
    pub candidate: Vec<bool>,
    pub candidate_theta: Vec<f64>,
    pub switching_force: Vec<[f64; 3]>,
    pub force_mismatch: Vec<f64>,
    /// Path Switch: the active path, whether a transition runs, its progress in [0, 1] and the
    /// trajectory point (position, quaternion w, x, y, z).
    pub switch_active: Option<usize>,
    pub in_transition: bool,
    pub transition_progress: f64,
    pub kappa_pos: [f64; 3],
    pub kappa_quat: [f64; 4],
    /// Path Switch events so far, and the latest.
    pub event_count: u64,
    pub last_event: Option<crate::path_switch::SwitchEvent>,
    /// Controller time [s] (sample time times steps).
    pub t: f64,
    pub tcp_pos: [f64; 3],
    pub tcp_quat: [f64; 4],
}

/// Everything a controller carries from one step to the next, for an exact restore (an FMU
/// state): the warm starts, the rest configuration and the last torque, the parameters, the
/// mode, the observer, the Path Switch state (beliefs, transition, events), the time and the
/// signals of the last step. Restored with [`Controller::restore`] into a controller built
/// with the same model, paths and grid, the run continues bit for bit. Not included: per-step
/// caches that every step recomputes before use (model data, path states). Signals may hold non-finite values
/// (e.g. `candidate_theta`), so serialize it with a format that keeps them (not JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ControllerSnapshot<const N: usize> {
    pub params: ControllerParams,
    pub mode: Mode,
    pub warm_theta: Vec<Option<f64>>,
    pub xi_par_d: Vec<Option<f64>>,
    pub q_rest: Option<SVector<f64, N>>,
    pub last_tau: Option<SVector<f64, N>>,
    pub tau: SVector<f64, N>,
    pub observer: crate::observer::ObserverState<N>,
    pub switch: SwitchState,
    pub time: f64,
    pub prev_twist: Option<Vector6<f64>>,
    pub signals: Signals,
}

/// The path-following / Snap-In controller for an `N`-joint robot.
#[derive(Debug, Clone)]
pub struct Controller<const N: usize> {
    pub(crate) model: RobotModel<N>,
    pub(crate) data: Data<N>,
    pub(crate) ik_data: Data<N>,
    pub(crate) params: ControllerParams,
    pub(crate) mode: Mode,
    pub(crate) paths: Vec<Path>,
    pub(crate) grid: Vec<Path>,
    pub(crate) states: Vec<Option<PathState>>,
    pub(crate) grid_states: Vec<Option<PathState>>,
    pub(crate) warm: Vec<Option<f64>>,
    /// Per-path tangential set point set when a path becomes active in Path Switch.
    pub(crate) xi_par_d: Vec<Option<f64>>,
    pub(crate) q_rest: Option<SVector<f64, N>>,
    pub(crate) last_tau: Option<SVector<f64, N>>,
    pub(crate) tau: SVector<f64, N>,
    pub(crate) observer: MomentumObserver<N>,
    pub(crate) switch: SwitchState,
    pub(crate) time: f64,
    /// The TCP twist of the previous step (for the acceleration estimate at a transition start).
    pub(crate) prev_twist: Option<Vector6<f64>>,
    pub(crate) signals: Signals,
}

/// The default Orientation Snap grid (Section 5.1): N_phi = 4, N_theta = 5, N_psi = 4.
pub const DEFAULT_GRID: (usize, usize, usize) = (4, 5, 4);

impl<const N: usize> Controller<N> {
    /// A controller with its own robot model (which may differ from the plant's), validated
    /// parameters for `mode`, the task paths and the default orientation grid.
    pub fn new(
        model: RobotModel<N>,
        params: ControllerParams,
        paths: Vec<Path>,
        mode: Mode,
    ) -> Result<Self, ControlError> {
        let grid = orientation_paths(DEFAULT_GRID.0, DEFAULT_GRID.1, DEFAULT_GRID.2)?;
        Self::with_grid(model, params, paths, grid, mode)
    }

    /// As [`Controller::new`] with an explicit set of Orientation Snap targets.
    pub fn with_grid(
        model: RobotModel<N>,
        params: ControllerParams,
        paths: Vec<Path>,
        grid: Vec<Path>,
        mode: Mode,
    ) -> Result<Self, ControlError> {
        if let Some(i) = grid.iter().position(|g| g.has_position()) {
            return Err(ControlError::invalid(
                format!("grid[{i}]"),
                grid[i].name(),
                "fixed orientations only",
            ));
        }
        let n_paths = paths.len();
        let n_grid = grid.len();
        let data = Data::new(&model);
        let ik_data = Data::new(&model);
        let mut c = Self {
            model,
            data,
            ik_data,
            params,
            mode,
            states: vec![None; n_paths],
            grid_states: vec![None; n_grid],
            warm: vec![None; n_paths],
            xi_par_d: vec![None; n_paths],
            paths,
            grid,
            q_rest: None,
            last_tau: None,
            tau: SVector::zeros(),
            observer: MomentumObserver::new(params.observer.gain),
            switch: SwitchState::new(n_paths),
            time: 0.0,
            prev_twist: None,
            signals: Signals {
                paths: vec![PathSignals::default(); n_paths],
                orientation_mu_r: vec![0.0; n_grid],
                orientation_d_r: vec![0.0; n_grid],
                tau_n: vec![0.0; N],
                beliefs: vec![0.0; n_paths],
                belief_rates: vec![0.0; n_paths],
                candidate: vec![false; n_paths],
                candidate_theta: vec![0.0; n_paths],
                switching_force: vec![[0.0; 3]; n_paths],
                force_mismatch: vec![0.0; n_paths],
                ..Signals::default()
            },
        };
        Self::validate(&c.params, &c.mode, &c.paths, &c.grid)?;
        c.signals.mode = Some(mode);
        Ok(c)
    }

    fn validate(params: &ControllerParams, mode: &Mode, paths: &[Path], grid: &[Path]) -> Result<(), ControlError> {
        params.validate_common()?;
        match *mode {
            Mode::GravityCompensation => Ok(()),
            Mode::PathFollowing { path } => {
                if path >= paths.len() {
                    return Err(ControlError::invalid(
                        "mode.path",
                        path,
                        format!("a path index 0 ..= {} ({} paths)", paths.len() as i64 - 1, paths.len()),
                    ));
                }
                if !paths[path].has_position() {
                    return Err(ControlError::invalid(
                        "mode.path",
                        format!("{path} ({} is an orientation without position)", paths[path].name()),
                        "a path with a position (use the Orientation Snap for orientations)",
                    ));
                }
                params.impedance.validate("impedance", true, true)
            }
            Mode::SnapIn => {
                if !paths.iter().any(Path::has_position) {
                    return Err(ControlError::invalid(
                        "paths",
                        format!("{} paths with a position", 0),
                        "at least one path for Path Snap-In",
                    ));
                }
                params.impedance.validate("impedance", true, true)?;
                params.snap.validate(&params.impedance, true)
            }
            Mode::PathSwitch => {
                let with_pos = paths.iter().filter(|p| p.has_position()).count();
                if with_pos < 2 || with_pos != paths.len() {
                    return Err(ControlError::invalid(
                        "paths",
                        format!("{} paths, {with_pos} with a position", paths.len()),
                        "at least two paths for Path Switch, all with a position",
                    ));
                }
                params.impedance.validate("impedance", true, true)?;
                // The transition ends on the path at rest transversally ((4.57)-(4.62), the
                // thesis's special case of (4.54)-(4.56)).
                let sp = &params.setpoint;
                for (name, v) in [
                    ("setpoint.xi", &sp.xi),
                    ("setpoint.xi_dot", &sp.xi_dot),
                    ("setpoint.xi_ddot", &sp.xi_ddot),
                ] {
                    if v[1] != 0.0 || v[2] != 0.0 {
                        return Err(ControlError::invalid(
                            name,
                            format!("{v:?}"),
                            "zero transversal entries ([1], [2]) in Path Switch (transitions end on the path)",
                        ));
                    }
                }
                params.switch.validate()
            }
            Mode::OrientationSnap => {
                if grid.is_empty() {
                    return Err(ControlError::invalid(
                        "grid",
                        "0 orientations",
                        "at least one orientation",
                    ));
                }
                params.impedance.validate("impedance", false, true)?;
                params.snap.validate(&params.impedance, false)
            }
        }
    }

    pub fn model(&self) -> &RobotModel<N> {
        &self.model
    }
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn paths(&self) -> &[Path] {
        &self.paths
    }
    pub fn grid(&self) -> &[Path] {
        &self.grid
    }
    /// Internal signals of the last step.
    pub fn signals(&self) -> &Signals {
        &self.signals
    }
    /// The torque of the last step.
    pub fn tau(&self) -> &SVector<f64, N> {
        &self.tau
    }
    /// The model data of the last step (kinematics, Jacobian, M, C, g).
    pub fn data(&self) -> &Data<N> {
        &self.data
    }
    /// The last path state of path `i` (path modes).
    pub fn path_state(&self, i: usize) -> Option<&PathState> {
        self.states.get(i).and_then(|s| s.as_ref())
    }

    /// Switches mode at run time (validated; warm starts are kept).
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), ControlError> {
        Self::validate(&self.params, &mode, &self.paths, &self.grid)?;
        if mode == Mode::PathSwitch && self.mode != Mode::PathSwitch {
            self.switch.needs_init = true;
            self.switch.transition = None;
        }
        if mode != self.mode {
            // Tangential set points taken over in Path Switch do not outlive it.
            self.xi_par_d.fill(None);
            self.signals.in_transition = false;
        }
        self.mode = mode;
        self.signals.mode = Some(mode);
        Ok(())
    }

    /// The Path Switch state (active path, beliefs, transition).
    pub fn switch_state(&self) -> &SwitchState {
        &self.switch
    }

    /// Takes the observer's current estimate as its bias (call at rest without contact).
    pub fn calibrate_observer_bias(&mut self) {
        self.observer.calibrate_bias();
    }

    /// Replaces the parameters at run time (validated for the current mode).
    pub fn set_params(&mut self, params: ControllerParams) -> Result<(), ControlError> {
        Self::validate(&params, &self.mode, &self.paths, &self.grid)?;
        self.params = params;
        self.observer.gain = params.observer.gain;
        Ok(())
    }

    /// The nullspace rest configuration `q0` of (3.43); by default the first step's q.
    pub fn set_rest_configuration(&mut self, q: SVector<f64, N>) -> Result<(), ControlError> {
        check_finite("q_rest", q.as_slice())?;
        self.q_rest = Some(q);
        Ok(())
    }

    /// The complete evolving state (see [`ControllerSnapshot`]).
    pub fn snapshot(&self) -> ControllerSnapshot<N> {
        ControllerSnapshot {
            params: self.params,
            mode: self.mode,
            warm_theta: self.warm.clone(),
            xi_par_d: self.xi_par_d.clone(),
            q_rest: self.q_rest,
            last_tau: self.last_tau,
            tau: self.tau,
            observer: self.observer.state,
            switch: self.switch.clone(),
            time: self.time,
            prev_twist: self.prev_twist,
            signals: self.signals.clone(),
        }
    }

    /// Restores a [`Controller::snapshot`] taken of a controller with the same paths and grid
    /// (validated: the parameters for the mode, and one entry per path / grid orientation);
    /// on error nothing changes.
    pub fn restore(&mut self, s: &ControllerSnapshot<N>) -> Result<(), ControlError> {
        Self::validate(&s.params, &s.mode, &self.paths, &self.grid)?;
        let n = self.paths.len();
        let sig = &s.signals;
        let sw = &s.switch;
        for (field, len, want) in [
            ("snapshot.warm_theta", s.warm_theta.len(), n),
            ("snapshot.xi_par_d", s.xi_par_d.len(), n),
            ("snapshot.switch.beliefs", sw.beliefs.b.len(), n),
            ("snapshot.switch.belief_rates", sw.beliefs.rates.len(), n),
            ("snapshot.switch.bhat", sw.bhat.len(), n),
            ("snapshot.switch.candidates", sw.candidates.len(), n),
            ("snapshot.switch.switching_force", sw.switching_force.len(), n),
            ("snapshot.switch.mismatch", sw.mismatch.len(), n),
            ("snapshot.signals.paths", sig.paths.len(), n),
            ("snapshot.signals.beliefs", sig.beliefs.len(), n),
            ("snapshot.signals.belief_rates", sig.belief_rates.len(), n),
            ("snapshot.signals.candidate", sig.candidate.len(), n),
            ("snapshot.signals.candidate_theta", sig.candidate_theta.len(), n),
            ("snapshot.signals.switching_force", sig.switching_force.len(), n),
            ("snapshot.signals.force_mismatch", sig.force_mismatch.len(), n),
            (
                "snapshot.signals.orientation_mu_r",
                sig.orientation_mu_r.len(),
                self.grid.len(),
            ),
            (
                "snapshot.signals.orientation_d_r",
                sig.orientation_d_r.len(),
                self.grid.len(),
            ),
            ("snapshot.signals.tau_n", sig.tau_n.len(), N),
        ] {
            if len != want {
                return Err(ControlError::invalid(
                    field,
                    format!("{len} entries"),
                    format!(
                        "{want} (this controller has {n} paths, {} grid orientations)",
                        self.grid.len()
                    ),
                ));
            }
        }
        if sw.active >= n.max(1) || sw.transition.is_some_and(|(_, to)| to >= n) {
            return Err(ControlError::invalid(
                "snapshot.switch.active",
                sw.active,
                format!("a path index below {n}"),
            ));
        }
        self.params = s.params;
        self.mode = s.mode;
        self.warm.clone_from(&s.warm_theta);
        self.xi_par_d.clone_from(&s.xi_par_d);
        self.q_rest = s.q_rest;
        self.last_tau = s.last_tau;
        self.tau = s.tau;
        self.observer = MomentumObserver::new(s.params.observer.gain);
        self.observer.state = s.observer;
        self.switch.clone_from(&s.switch);
        self.time = s.time;
        self.prev_twist = s.prev_twist;
        self.signals.clone_from(&s.signals);
        Ok(())
    }

    /// One control step: joint torques for the measured state. Non-finite inputs are rejected;
    /// the controller never returns a non-finite torque.
    pub fn step(&mut self, input: &ControllerInput<N>) -> Result<&SVector<f64, N>, ControlError> {
        if !input
            .q
            .iter()
            .chain(input.qd.iter())
            .chain(input.tau_ext.iter())
            .all(|x| x.is_finite())
        {
            check_finite("input.q", input.q.as_slice())?;
            check_finite("input.qd", input.qd.as_slice())?;
            check_finite("input.tau_ext", input.tau_ext.as_slice())?;
        }
        let (q, qd) = (input.q, input.qd);
        if self.q_rest.is_none() {
            self.q_rest = Some(q);
        }
        compute_all_terms(&self.model, &mut self.data, &q, &qd);
        let pinv = pseudoinverse(&self.data.jacobian, &self.params.pseudoinverse).ok_or_else(|| {
            ControlError::invalid(
                "input.q",
                format!("{:?}", q.as_slice()),
                "a configuration with a finite Jacobian",
            )
        })?;
        let feedback = self.params.tau_ext_feedback;
        let f_ext: Vector6<f64> = pinv.pinv.transpose() * input.tau_ext;
        // Momentum observer (4.25) with the torque commanded over the last period.
        let dt = self.params.sample_time;
        let tau_prev = self.last_tau.unwrap_or_else(SVector::zeros);
        let d = &self.data;
        let tau_est = self
            .observer
            .update(dt, &d.mass_matrix, &d.coriolis, &d.gravity, &qd, &tau_prev);
        let mut f_est: Vector6<f64> = pinv.pinv.transpose() * tau_est;
        let op = self.params.observer;
        if let Some(hz) = op.lowpass_hz {
            let a = 1.0 - (-std::f64::consts::TAU * hz * dt).exp();
            self.observer.state.wrench_filtered += a * (f_est - self.observer.state.wrench_filtered);
            f_est = self.observer.state.wrench_filtered;
        }
        let f_est_t = Vector3::new(f_est[0], f_est[1], f_est[2]);
        let f_mag = (f_est_t.norm() - op.deadband).max(0.0);
        let f_est_valid = f_mag > op.force_threshold;
        let f_belief = if f_est_t.norm() > 0.0 {
            f_est_t * (f_mag / f_est_t.norm())
        } else {
            f_est_t
        };
        self.signals.f_est = f_est.into();
        self.signals.f_est_valid = f_est_valid;
        let d = &self.data;
        let y = d.tcp_pos;
        let y_dot = Vector3::new(d.tcp_twist[0], d.tcp_twist[1], d.tcp_twist[2]);
        let omega = Vector3::new(d.tcp_twist[3], d.tcp_twist[4], d.tcp_twist[5]);
        let q_t = crate::rotation::quat_from_matrix(&d.tcp_rot);
        let f_t = if feedback {
            Vector3::new(f_ext[0], f_ext[1], f_ext[2])
        } else {
            Vector3::zeros()
        };
        let f_r = if feedback {
            Vector3::new(f_ext[3], f_ext[4], f_ext[5])
        } else {
            Vector3::zeros()
        };

        let s = &mut self.signals;
        s.f_ext = f_ext.into();
        s.manipulability = pinv.manipulability;
        s.lambda_sq = pinv.lambda_sq;
        s.tcp_pos = y.into();
        s.tcp_quat = crate::rotation::quat_to_wxyz(&q_t);
        s.active = None;

        let p = self.params;
        let tau = match self.mode {
            Mode::GravityCompensation => {
                let gc = p.gravity_comp;
                let damp = Vector6::new(
                    gc.d_t * y_dot.x,
                    gc.d_t * y_dot.y,
                    gc.d_t * y_dot.z,
                    gc.d_r * omega.x,
                    gc.d_r * omega.y,
                    gc.d_r * omega.z,
                );
                let tau = d.gravity - d.jacobian.transpose() * damp - gc.d_joint * qd;
                self.signals.v = [0.0; 6];
                (
                    self.signals.mu_t,
                    self.signals.mu_r,
                    self.signals.mu,
                    self.signals.nu_t,
                    self.signals.nu_r,
                ) = (0.0, 0.0, 0.0, 1.0, 1.0);
                tau
            }
            mode => {
                let v = match mode {
                    Mode::PathFollowing { path } => {
                        let st = self.update_path(path, &y, &y_dot, &q_t);
                        let (vt, vw) = virtual_input(
                            &st,
                            &p,
                            &omega,
                            &f_t,
                            &f_r,
                            self.paths[path].is_closed(),
                            self.paths[path].length(),
                            self.xi_par_d[path],
                        );
                        let sig = &mut self.signals;
                        (sig.mu_t, sig.mu_r, sig.mu, sig.nu_t, sig.nu_r) = (1.0, 1.0, 1.0, 0.0, 0.0);
                        sig.active = Some(path);
                        sig.paths[path].mu_t = 1.0;
                        sig.paths[path].mu_r = 1.0;
                        sig.paths[path].mu = 1.0;
                        stack(&vt, &vw)
                    }
                    Mode::SnapIn => self.snap_in(&y, &y_dot, &omega, &q_t, &f_t, &f_r),
                    Mode::OrientationSnap => self.orientation_snap(&y_dot, &omega, &q_t, &f_t, &f_r),
                    Mode::PathSwitch => {
                        self.path_switch(&q, &y, &y_dot, &q_t, &omega, &f_t, &f_r, &f_belief, f_est_valid)
                    }
                    Mode::GravityCompensation => Vector6::zeros(),
                };
                self.signals.v = v.into();
                let d = &self.data;
                let q_rest = self.q_rest.unwrap_or(q);
                let v_n = nullspace_input(&q, &qd, &q_rest, self.model.q_min(), self.model.q_max(), &p.nullspace);
                let qdd_n = project(&d.jacobian, &pinv.pinv, &v_n);
                let tau_n = d.mass_matrix * qdd_n;
                self.signals.tau_n.copy_from_slice(tau_n.as_slice());
                let qdd = pinv.pinv * (v - d.jdot_qdot);
                let mut tau = d.coriolis * qd + d.gravity + d.mass_matrix * qdd + tau_n;
                if feedback {
                    tau -= input.tau_ext;
                }
                tau
            }
        };
        let mut tau = tau;
        if let (Some(limit), Some(last)) = (p.torque_rate_limit, self.last_tau) {
            tau = SVector::from_fn(|i, _| last[i] + (tau[i] - last[i]).clamp(-limit, limit));
        }
        if p.torque_saturation {
            let max = self.model.tau_max();
            tau = SVector::from_fn(|i, _| tau[i].clamp(-max[i], max[i]));
        }
        if !tau.iter().all(|x| x.is_finite()) {
            return Err(ControlError::invalid(
                "tau",
                "non-finite",
                "finite torques (the step was rejected)",
            ));
        }
        self.tau = tau;
        self.last_tau = Some(tau);
        self.prev_twist = Some(self.data.tcp_twist);
        self.time += dt;
        self.signals.t = self.time;
        Ok(&self.tau)
    }

    /// Updates path `i`'s state and its signals; returns the state.
    fn update_path(
        &mut self,
        i: usize,
        y: &Vector3<f64>,
        y_dot: &Vector3<f64>,
        q_t: &UnitQuaternion<f64>,
    ) -> PathState {
        let st = path_state(&self.paths[i], y, y_dot, q_t, self.warm[i]);
        self.warm[i] = Some(st.projection.theta);
        self.states[i] = Some(st);
        let sig = &mut self.signals.paths[i];
        sig.theta = st.projection.theta;
        sig.xi = st.xi.into();
        sig.xi_dot = st.xi_dot.into();
        sig.d_t = st.d_t;
        sig.d_r = st.d_r;
        sig.alpha = st.projection.alpha;
        sig.beyond_end = st.projection.clamped_at_end.is_some();
        st
    }

    fn snap_in(
        &mut self,
        y: &Vector3<f64>,
        y_dot: &Vector3<f64>,
        omega: &Vector3<f64>,
        q_t: &UnitQuaternion<f64>,
        f_t: &Vector3<f64>,
        f_r: &Vector3<f64>,
    ) -> Vector6<f64> {
        let p = self.params;
        let sp = p.snap;
        let (mut vt, mut vw) = (Vector3::zeros(), Vector3::zeros());
        let (mut mu_t_sum, mut mu_r_sum, mut mu_sum) = (0.0, 0.0, 0.0);
        let mut best = (0.5, None);
        for i in 0..self.paths.len() {
            let st = self.update_path(i, y, y_dot, q_t);
            let mu_t = if self.paths[i].has_position() {
                sigmoid_weight(st.d_t, sp.d0_t, sp.c_t)
            } else {
                0.0
            };
            let mu_r = sigmoid_weight(st.d_r, sp.d0_r, sp.c_r);
            let mu = combine(mu_t, mu_r, sp.combination);
            let (vt_i, vw_i) = virtual_input(
                &st,
                &p,
                omega,
                f_t,
                f_r,
                self.paths[i].is_closed(),
                self.paths[i].length(),
                None,
            );
            let (wt, wr) = match sp.coupling {
                Coupling::Coupled => (mu, mu),
                Coupling::Decoupled => (mu_t, mu_r),
            };
            vt += wt * vt_i;
            vw += wr * vw_i;
            mu_t_sum += mu_t;
            mu_r_sum += mu_r;
            mu_sum += mu;
            let k = &p.impedance.stiffness;
            let e = st.xi - Vector3::from(p.setpoint.xi);
            let sig = &mut self.signals.paths[i];
            sig.mu_t = mu_t;
            sig.mu_r = mu_r;
            sig.mu = mu;
            sig.attraction_t = wt * (k[1] * e[1]).hypot(k[2] * e[2]);
            let active_weight = if sp.coupling == Coupling::Coupled {
                mu
            } else {
                mu_t.max(mu_r)
            };
            if active_weight > best.0 {
                best = (active_weight, Some(i));
            }
        }
        let (nu_t, nu_r) = match sp.coupling {
            Coupling::Coupled => {
                let nu = damping_weight(mu_sum, sp.c_dam_t);
                (nu, damping_weight(mu_sum, sp.c_dam_r))
            }
            Coupling::Decoupled => (
                damping_weight(mu_t_sum, sp.c_dam_t),
                damping_weight(mu_r_sum, sp.c_dam_r),
            ),
        };
        vt += nu_t * (f_t / sp.free_mass_t - Vector3::from(sp.d_dam_t).component_mul(y_dot));
        vw += nu_r * (f_r / sp.free_inertia_r - Vector3::from(sp.d_dam_r).component_mul(omega));
        let s = &mut self.signals;
        (s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r, s.active) = (mu_t_sum, mu_r_sum, mu_sum, nu_t, nu_r, best.1);
        stack(&vt, &vw)
    }

    /// One Path Switch step; returns the Cartesian virtual input.
    #[allow(clippy::too_many_arguments)]
    fn path_switch(
        &mut self,
        q: &SVector<f64, N>,
        y: &Vector3<f64>,
        y_dot: &Vector3<f64>,
        q_t: &UnitQuaternion<f64>,
        omega: &Vector3<f64>,
        f_t: &Vector3<f64>,
        f_r: &Vector3<f64>,
        f_belief: &Vector3<f64>,
        f_valid: bool,
    ) -> Vector6<f64> {
        let p = self.params;
        let t = self.time;
        let n = self.paths.len();
        // Path states of every path (distances for the belief system, the active PFC).
        for i in 0..n {
            self.update_path(i, y, y_dot, q_t);
        }
        if self.switch.needs_init {
            let closest = (0..n)
                .min_by(|&a, &b| self.signals.paths[a].d_t.total_cmp(&self.signals.paths[b].d_t))
                .unwrap_or(0);
            self.switch.active = closest;
            self.switch.beliefs.reset_to(closest);
            self.switch.needs_init = false;
            self.xi_par_d[closest] = None;
        }
        let v = if let Some((traj, to)) = self.switch.transition {
            if t >= traj.t1() {
                // Hand over to the new path's controller; its tangential set point starts where
                // the TCP is (Section 4.2.2).
                let from = self.switch.active;
                self.switch.active = to;
                self.switch.transition = None;
                self.switch.beliefs.reset_to(to);
                self.switch.refused = None;
                self.xi_par_d[to] = self.states[to].map(|s| s.xi[0]);
                let _ = from;
                self.switch.push_event(SwitchEvent::Completed { t, path: to });
                self.path_following_input(to, omega, f_t, f_r)
            } else {
                let (v, k) = tracking_input(&traj, t, &p, y, y_dot, q_t, omega, f_t, f_r);

                self.signals.kappa_pos = k.pos.into();
                self.signals.kappa_quat = crate::rotation::quat_to_wxyz(&k.rot);
                self.signals.transition_progress = ((t - traj.t0) / traj.duration).clamp(0.0, 1.0);
                v
            }
        } else {
            let active = self.switch.active;
            let states = &self.signals.paths;
            update_beliefs(
                &mut self.switch,
                &self.paths,
                y,
                f_belief,
                f_valid,
                |i| states[i].d_t,
                &p,
                p.sample_time,
            );
            let v = self.path_following_input(active, omega, f_t, f_r);
            // A non-active belief above the threshold starts a transition.
            let winner = self.switch.beliefs.leader();
            if let Some(r) = self.switch.refused {
                if self.switch.beliefs.b[r] <= p.switch.b_th {
                    self.switch.refused = None;
                }
            }
            if winner != active && self.switch.beliefs.b[winner] > p.switch.b_th && self.switch.refused != Some(winner)
            {
                self.start_transition(q, active, winner, y, y_dot, q_t, omega, f_t, f_r);
            }
            v
        };
        let sig = &mut self.signals;
        let sw = &self.switch;
        sig.beliefs.copy_from_slice(&sw.beliefs.b);
        sig.belief_rates.copy_from_slice(&sw.beliefs.rates);
        for i in 0..n {
            sig.candidate[i] = sw.candidates[i].is_some();
            sig.candidate_theta[i] = sw.candidates[i].map_or(f64::NAN, |c| c.theta);
            sig.switching_force[i] = sw.switching_force[i].into();
            sig.force_mismatch[i] = sw.mismatch[i];
            let on = sw.transition.is_none() && i == sw.active;
            sig.paths[i].mu = if on { 1.0 } else { 0.0 };
            sig.paths[i].mu_t = sig.paths[i].mu;
            sig.paths[i].mu_r = sig.paths[i].mu;
        }
        sig.in_transition = sw.transition.is_some();
        if !sig.in_transition {
            sig.transition_progress = 0.0;
        }
        sig.switch_active = if sw.transition.is_some() { None } else { Some(sw.active) };
        sig.active = sig.switch_active;
        sig.event_count = sw.event_count;
        sig.last_event = sw.last_event;
        (sig.mu_t, sig.mu_r, sig.mu, sig.nu_t, sig.nu_r) = if sig.in_transition {
            (0.0, 0.0, 0.0, 0.0, 0.0)
        } else {
            (1.0, 1.0, 1.0, 0.0, 0.0)
        };
        v
    }

    fn path_following_input(
        &self,
        i: usize,
        omega: &Vector3<f64>,
        f_t: &Vector3<f64>,
        f_r: &Vector3<f64>,
    ) -> Vector6<f64> {
        let Some(st) = self.states[i] else {
            return Vector6::zeros();
        };
        let (vt, vw) = virtual_input(
            &st,
            &self.params,
            omega,
            f_t,
            f_r,
            self.paths[i].is_closed(),
            self.paths[i].length(),
            self.xi_par_d[i],
        );
        stack(&vt, &vw)
    }

    /// Plans the transition from `from` to `to` with the boundary conditions (4.47)-(4.62) and
    /// the duration (4.71)-(4.74), unless the target is unreachable.
    #[allow(clippy::too_many_arguments)]
    fn start_transition(
        &mut self,
        q: &SVector<f64, N>,
        from: usize,
        to: usize,
        y: &Vector3<f64>,
        y_dot: &Vector3<f64>,
        q_t: &UnitQuaternion<f64>,
        omega: &Vector3<f64>,
        f_t: &Vector3<f64>,
        f_r: &Vector3<f64>,
    ) {
        let p = self.params;
        let t = self.time;
        let (Some(st), Some(st_to)) = (self.states[from], self.states[to]) else {
            return;
        };
        // The target point: the constrained closest point if the push found one, else the
        // unconstrained projection.
        let theta = self.switch.candidates[to].map_or(st_to.projection.theta, |c| c.theta);
        let end = end_boundary(&self.paths[to], theta, &p);
        if p.switch.check_reachability && !reachable(&self.model, &mut self.ik_data, q, &end.pos, &end.rot) {
            self.switch.push_event(SwitchEvent::Refused { t, to });
            self.switch.refused = Some(to);
            return;
        }
        // The TCP's acceleration now, from the measured twist of this and the last period
        // (the observer's force estimate lags too much for the light wrist).
        let xdd = match self.prev_twist {
            Some(prev) => (self.data.tcp_twist - prev) / p.sample_time,
            None => self.path_following_input(from, omega, f_t, f_r),
        };
        let start = start_boundary(
            &self.paths[from],
            &st,
            &p,
            y,
            y_dot,
            q_t,
            omega,
            &xdd,
            f_t,
            f_r,
            self.xi_par_d[from],
        );

        let eps_to = crate::rotation::quat_error(q_t, &end.rot);
        let dur = duration(
            p.switch.c_t,
            (end.pos - y).norm(),
            p.switch.c_r,
            eps_to.norm(),
            p.switch.duration_floor,
        );
        let traj = Transition::plan(t, dur, &start, &end, p.switch.shape);

        self.switch.transition = Some((traj, to));
        // The trajectory point of this (first) transition step, so that every step with
        // `in_transition` reports the point it tracks (at t0: the matched start pose).
        let k = traj.eval(t);
        self.signals.kappa_pos = k.pos.into();
        self.signals.kappa_quat = crate::rotation::quat_to_wxyz(&k.rot);
        self.signals.transition_progress = 0.0;
        self.switch.push_event(SwitchEvent::Started {
            t0: t,
            t1: t + dur,
            from,
            to,
        });
    }

    fn orientation_snap(
        &mut self,
        y_dot: &Vector3<f64>,
        omega: &Vector3<f64>,
        q_t: &UnitQuaternion<f64>,
        f_t: &Vector3<f64>,
        f_r: &Vector3<f64>,
    ) -> Vector6<f64> {
        let p = self.params;
        let sp = p.snap;
        let mut vw = Vector3::zeros();
        let mut mu_r_sum = 0.0;
        let mut best = (0.5, None);
        let zero = Vector3::zeros();
        for i in 0..self.grid.len() {
            let st = path_state(&self.grid[i], &zero, &zero, q_t, None);
            let mu_r = sigmoid_weight(st.d_r, sp.d0_r, sp.c_r);
            self.signals.orientation_mu_r[i] = mu_r;
            self.signals.orientation_d_r[i] = st.d_r;
            self.grid_states[i] = Some(st);
            mu_r_sum += mu_r;
            if mu_r > 1e-12 {
                vw += mu_r * rotational_input(&st, &p, omega, f_r);
            }
            if mu_r > best.0 {
                best = (mu_r, Some(i));
            }
        }
        // No translational path: mu_t = 0, so the translation is only damped (4.12).
        let nu_t = damping_weight(0.0, sp.c_dam_t);
        let nu_r = damping_weight(mu_r_sum, sp.c_dam_r);
        let vt = nu_t * (f_t / sp.free_mass_t - Vector3::from(sp.d_dam_t).component_mul(y_dot));
        vw += nu_r * (f_r / sp.free_inertia_r - Vector3::from(sp.d_dam_r).component_mul(omega));
        let s = &mut self.signals;
        (s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r, s.active) = (0.0, mu_r_sum, mu_r_sum, nu_t, nu_r, best.1);
        stack(&vt, &vw)
    }
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// The rotational virtual input of (3.38): `omega_D_dot + (M_r)^-1 (f_r - D_r (w - w_D) - K_r eps)`.
fn rotational_input(st: &PathState, p: &ControllerParams, omega: &Vector3<f64>, f_r: &Vector3<f64>) -> Vector3<f64> {
    let imp = &p.impedance;
    let dw = omega - st.omega_d;
    Vector3::from_fn(|i, _| {
        st.omega_d_dot[i] + (f_r[i] - imp.damping[3 + i] * dw[i] - imp.stiffness[3 + i] * st.eps[i]) / imp.mass[3 + i]
    })
}

/// The path's virtual input (3.38) in Cartesian form (4.4): `(v_t, v_w)`. `xi_par_d`
/// overrides the tangential set point.
#[allow(clippy::too_many_arguments)]
pub fn virtual_input(
    st: &PathState,
    p: &ControllerParams,
    omega: &Vector3<f64>,
    f_t: &Vector3<f64>,
    f_r: &Vector3<f64>,
    closed: bool,
    length: f64,
    xi_par_d: Option<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let vw = rotational_input(st, p, omega, f_r);
    if st.d_t.is_infinite() {
        return (Vector3::zeros(), vw);
    }
    let imp = &p.impedance;
    let sp = &p.setpoint;
    let e = crate::path_coordinates::path_error(st, &Vector3::from(sp.xi), xi_par_d, closed, length);
    let ed = st.xi_dot - Vector3::from(sp.xi_dot);
    let f_hat = st.b_inv_t(f_t);
    let v_xi = Vector3::from_fn(|i, _| {
        sp.xi_ddot[i] + (f_hat[i] - imp.damping[i] * ed[i] - imp.stiffness[i] * e[i]) / imp.mass[i]
    });
    (st.b_inv(&(v_xi - st.bdot_ydot)), vw)
}

/// `J M^-1 tau` for checks: the TCP acceleration a torque causes.
pub fn tcp_acceleration_of<const N: usize>(data: &Data<N>, tau: &SVector<f64, N>) -> Vector6<f64> {
    let mut l = SMatrix::<f64, N, N>::zeros();
    let mut x = *tau;
    if pathsnap_models::cholesky(&data.mass_matrix, &mut l).is_ok() {
        pathsnap_models::cholesky_solve(&l, &mut x);
    }
    data.jacobian * x
}
