//! The controller: a mode, a set of paths and the parameters in; joint torques and every
//! internal signal out, every control step, without allocating.
//!
//! One step is the sequence of the thesis's blocks:
//!
//! 1. model terms at the measured state (FK, `J`, `Jdot qdot`, `M`, `C`, `g`) and the
//!    (damped) pseudoinverse `J^+` (3.30);
//! 2. the momentum observer (4.25)-(4.27) and the force estimate the belief system takes;
//! 3. the fed-back external wrench ([`crate::feedback`]; zero without feedback, as in the
//!    thesis's experiments);
//! 4. the mode's Cartesian virtual input `v`: path following / Path Switch
//!    ([`crate::path_switch`]), Snap-In ([`crate::snap_in`]), Orientation Snap
//!    ([`crate::orientation_snap`]); or the gravity-compensation torque
//!    ([`crate::gravity_comp`]);
//! 5. the law shared by all path modes, (3.32) with the combined input of (4.11)/(4.12),
//!    `tau = n + M (J^+ (v - Jdot qdot) + (I - J^+ J) v_n) - tau_fb`, `n = C qdot + g`, with the
//!    nullspace input `v_n` (3.43)-(3.45) ([`crate::nullspace`]);
//! 6. the joint-limit guard of every mode ([`crate::joint_limits`]);
//! 7. the hand-over blend after a change of the law ([`crate::handover`]);
//! 8. the optional rate limit, the torque limits, the finiteness check.
//!
//! The step works on a copy of the state and commits it only when it succeeded: a rejected
//! step leaves the controller exactly as it was.

use nalgebra::SVector;
use pathsnap_models::{Data, GravityParams, RobotModel};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};
pub use crate::mode::Mode;
use crate::orientation_grid::orientation_paths;
use crate::params::ControllerParams;
use crate::path::Path;
use crate::path_coordinates::PathState;
use crate::path_switch::{Start, SwitchState};
pub use crate::signals::{PathSignals, Signals};
use crate::state::{ControllerState, StepContext, Workspace};

pub use crate::impedance::{tcp_acceleration_of, virtual_input};

pub use crate::step::ControllerInput;

/// The complete evolving state of a controller, for an exact restore (an FMU state): the
/// mode and parameters of the moment and the [`ControllerState`]. Restored with
/// [`Controller::restore`] into a controller built with the same model, paths and grid, the
/// run continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ControllerSnapshot<const N: usize> {
    /// The parameters.
    pub params: ControllerParams,
    /// The mode.
    pub mode: Mode,
    /// Everything else that evolves.
    pub state: ControllerState<N>,
}

/// The controller for an `N`-joint robot.
#[derive(Debug, Clone)]
pub struct Controller<const N: usize> {
    model: RobotModel<N>,
    params: ControllerParams,
    mode: Mode,
    paths: Vec<Path>,
    grid: Vec<Path>,
    ws: Workspace<N>,
    /// Identified gravity parameters replacing the model's g(q) (see
    /// [`Controller::set_gravity_parameters`]).
    gravity: Option<GravityParams<N>>,
    state: ControllerState<N>,
    /// The state a step works on before it commits.
    next: ControllerState<N>,
}

/// The default Orientation Snap grid (Section 5.1): N_phi = 4, N_theta = 5, N_psi = 4.
pub const DEFAULT_GRID: (usize, usize, usize) = (4, 5, 4);

impl<const N: usize> Controller<N> {
    /// A controller with its own robot model (which may differ from the plant's), validated
    /// parameters for `mode`, the task paths and the default orientation grid. It starts the
    /// mode's law at the first step (a path mode: the path controller at once).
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
        crate::config::validate(&params, &mode, &paths, &grid)?;
        let ws = Workspace::new(&model, paths.len(), grid.len());
        let mut state = ControllerState::new(paths.len(), grid.len(), Default::default());
        state.signals.mode = Some(mode);
        Ok(Self {
            model,
            params,
            mode,
            paths,
            grid,
            ws,
            gravity: None,
            next: state.clone(),
            state,
        })
    }

    /// Replaces the robot model between steps, e.g. by one with identified load data
    /// ([`RobotModel::with_tool`]). The kinematics (joints, flange, TCP, limits, gravity) must
    /// be the same: only mass properties may change.
    pub fn set_model(&mut self, model: RobotModel<N>) -> Result<(), ControlError> {
        let (a, b) = (self.model.spec(), model.spec());
        let same = a.joints == b.joints
            && a.limits == b.limits
            && a.flange_d_z == b.flange_d_z
            && a.gravity == b.gravity
            && a.tool.flange_tcp_pos == b.tool.flange_tcp_pos
            && a.tool.flange_tcp_rot == b.tool.flange_tcp_rot;
        if !same {
            return Err(ControlError::invalid(
                "model",
                b.name.clone(),
                format!(
                    "a model with the kinematics, limits, gravity and TCP of {:?} (only masses may change)",
                    a.name
                ),
            ));
        }
        self.model = model;
        Ok(())
    }

    /// Installs (or with `None` removes) gravity parameters that replace the model's g(q) by
    /// `Y_g(q) pi` at every step, e.g. identified base parameters in the form of
    /// [`pathsnap_models::BaseParameters::equivalent`]. Non-finite entries are rejected.
    pub fn set_gravity_parameters(&mut self, pi: Option<GravityParams<N>>) -> Result<(), ControlError> {
        if let Some(p) = &pi {
            for k in 0..GravityParams::<N>::LEN {
                if !p.get(k).is_finite() {
                    return Err(ControlError::invalid(
                        format!("gravity parameter {}", GravityParams::<N>::name(k)),
                        p.get(k),
                        "a finite number",
                    ));
                }
            }
        }
        self.gravity = pi;
        Ok(())
    }

    /// The installed gravity parameters, if any.
    pub fn gravity_parameters(&self) -> Option<&GravityParams<N>> {
        self.gravity.as_ref()
    }

    /// The controller's robot model.
    pub fn model(&self) -> &RobotModel<N> {
        &self.model
    }
    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The task paths.
    pub fn paths(&self) -> &[Path] {
        &self.paths
    }
    /// The Orientation Snap targets.
    pub fn grid(&self) -> &[Path] {
        &self.grid
    }
    /// Internal signals of the last step.
    pub fn signals(&self) -> &Signals {
        &self.state.signals
    }
    /// The torque of the last step.
    pub fn tau(&self) -> &SVector<f64, N> {
        &self.state.tau
    }

    /// Its configuration, for a log: "mode 3 (Path Switch), tau_ext_feedback false,
    /// torque_saturation true, k_par 1500, ..." (the gains: [`crate::gains::listed`]).
    pub fn configuration(&self) -> String {
        let (m, p) = (self.mode, &self.params);
        let (feedback, saturation) = (p.tau_ext_feedback, p.torque_saturation);
        let gains = crate::gains::listed(p);
        let (code, label) = (m.code(), m.label());
        format!("mode {code} ({label}), tau_ext_feedback {feedback}, torque_saturation {saturation}, {gains}")
    }
    /// The model data of the last step (kinematics, Jacobian, M, C, g).
    pub fn data(&self) -> &Data<N> {
        &self.ws.data
    }
    /// The last path state of path `i` (path modes).
    pub fn path_state(&self, i: usize) -> Option<&PathState> {
        self.ws.states.get(i).and_then(|s| s.as_ref())
    }
    /// The state of the path-holding modes (active path, beliefs, transition).
    pub fn switch_state(&self) -> &SwitchState {
        &self.state.switch
    }
    /// The evolving state.
    pub fn state(&self) -> &ControllerState<N> {
        &self.state
    }

    /// Changes mode and parameters at run time as one change: validated as a whole (only
    /// the resulting configuration counts), applied entirely or not at all. Entering path
    /// following or the Path Switch from another mode plans a transition onto the path at the
    /// next step; its target must be reachable from the last measured configuration. Any
    /// change of the law is blended ([`crate::handover`]).
    pub fn configure(&mut self, mode: Mode, params: ControllerParams) -> Result<(), ControlError> {
        crate::config::validate(&params, &mode, &self.paths, &self.grid)?;
        let mode_changed = mode != self.mode;
        if !mode_changed && params == self.params {
            return Ok(());
        }
        if mode_changed && mode.holds_a_path() {
            self.check_entry(mode)?;
        }
        let st = &mut self.state;
        if mode_changed {
            let sw = &mut st.switch;
            sw.planning = None;
            if mode.holds_a_path() {
                sw.start = Some(if st.last_tau.is_some() {
                    Start::Enter
                } else {
                    Start::Direct
                });
            } else {
                sw.transition = None;
                sw.entering = false;
                sw.following = None;
                sw.start = None;
                st.signals.in_transition = false;
            }
        }
        st.handover.request();
        st.signals.mode = Some(mode);
        self.mode = mode;
        self.params = params;
        Ok(())
    }

    /// Switches mode at run time (see [`Controller::configure`]).
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), ControlError> {
        self.configure(mode, self.params)
    }

    /// Replaces the parameters at run time (see [`Controller::configure`]).
    pub fn set_params(&mut self, params: ControllerParams) -> Result<(), ControlError> {
        self.configure(self.mode, params)
    }

    /// Refuses to enter a path-holding mode whose target point is out of reach from the last
    /// measured configuration (nothing to check before the first step).
    fn check_entry(&mut self, mode: Mode) -> Result<(), ControlError> {
        let Some(q) = self.state.last_q else { return Ok(()) };
        let d = &mut self.ws.ik_data;
        pathsnap_models::forward_kinematics(&self.model, d, &q);
        let (y, rot) = (d.tcp_pos, crate::rotation::quat_from_matrix(&d.tcp_rot));
        let target = match mode {
            Mode::PathFollowing { path } => path,
            _ => (0..self.paths.len())
                .min_by(|&a, &b| {
                    let da = self.paths[a].project(&y, self.state.warm[a]).distance;
                    let db = self.paths[b].project(&y, self.state.warm[b]).distance;
                    da.total_cmp(&db)
                })
                .unwrap_or(0),
        };
        if self.state.switch.following == Some(target) {
            return Ok(());
        }
        let path = &self.paths[target];
        let s = path.sample(path.project(&y, self.state.warm[target]).theta);
        let _ = rot;
        if crate::reachability::reachable(&self.model, &mut self.ws.ik_data, &q, &s.pos, &s.rot) {
            Ok(())
        } else {
            Err(ControlError::invalid(
                "mode",
                format!("{} (target: the closest point of {})", mode.label(), path.name()),
                "a path point reachable within the joint limits from the current configuration",
            ))
        }
    }

    /// Takes the observer's current estimate as its bias (call at rest without contact).
    pub fn calibrate_observer_bias(&mut self) {
        let o = &mut self.state.observer;
        o.bias = o.tau_est;
    }

    /// The nullspace rest configuration `q0` of (3.43); by default the first step's q.
    pub fn set_rest_configuration(&mut self, q: SVector<f64, N>) -> Result<(), ControlError> {
        check_finite("q_rest", q.as_slice())?;
        self.state.q_rest = Some(q);
        Ok(())
    }

    /// The complete evolving state (see [`ControllerSnapshot`]).
    pub fn snapshot(&self) -> ControllerSnapshot<N> {
        ControllerSnapshot {
            params: self.params,
            mode: self.mode,
            state: self.state.clone(),
        }
    }

    /// Restores a [`Controller::snapshot`] taken of a controller with the same paths and grid
    /// (validated: the parameters for the mode, the size of every vector, the path indices);
    /// on error nothing changes.
    pub fn restore(&mut self, s: &ControllerSnapshot<N>) -> Result<(), ControlError> {
        crate::config::validate(&s.params, &s.mode, &self.paths, &self.grid)?;
        let fresh = ControllerState::<N>::new(self.paths.len(), self.grid.len(), Default::default());
        for ((field, len), (_, want)) in s.state.lengths().zip(fresh.lengths()) {
            if len != want {
                return Err(ControlError::invalid(
                    format!("snapshot.{field}"),
                    format!("{len} entries"),
                    format!(
                        "{want} (this controller has {} paths, {} grid orientations)",
                        self.paths.len(),
                        self.grid.len()
                    ),
                ));
            }
        }
        let n = self.paths.len();
        let sw = &s.state.switch;
        let indices = [
            Some(sw.active),
            sw.transition.map(|(_, to)| to),
            sw.following,
            sw.refused,
            sw.planning.map(|(to, _)| to),
        ];
        if let Some(bad) = indices.into_iter().flatten().find(|i| *i >= n.max(1)) {
            return Err(ControlError::invalid(
                "snapshot.switch (a path index)",
                bad,
                format!("a path index below {n}"),
            ));
        }
        self.params = s.params;
        self.mode = s.mode;
        self.state.clone_from(&s.state);
        Ok(())
    }

    /// One control step: joint torques for the measured state. Non-finite inputs are rejected;
    /// the controller never returns a non-finite torque, and a rejected step changes nothing.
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
        self.next.clone_from(&self.state);
        let ctx = StepContext {
            model: &self.model,
            params: &self.params,
            mode: self.mode,
            paths: &self.paths,
            grid: &self.grid,
            gravity: self.gravity.as_ref(),
        };
        crate::step::run(&ctx, &mut self.ws, &mut self.next, input)?;
        std::mem::swap(&mut self.state, &mut self.next);
        Ok(&self.state.tau)
    }
}
