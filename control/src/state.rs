//! What a controller carries from step to step ([`ControllerState`]), the per-step scratch
//! space (`Workspace`) and the read-only context of one step (`StepContext`).
//!
//! The split follows the Model / Data / State rule: parameters, paths and the robot model are
//! validated once and immutable between changes; the workspace is allocated once and every
//! step overwrites it before use; the state is everything a snapshot must hold. A step works
//! on a copy of the state (`clone_from`, which reuses the allocations) and commits it only when
//! the whole step succeeded.

use nalgebra::{SVector, Vector6};
use pathsnap_models::{Data, GravityParams, GravityRegressor, RobotModel};
use serde::{Deserialize, Serialize};

use crate::feedback::FeedbackState;
use crate::handover::Handover;
use crate::impedance::Tcp;
use crate::mode::Mode;
use crate::observer::ObserverState;
use crate::params::ControllerParams;
use crate::path::Path;
use crate::path_coordinates::{path_state, PathState};
use crate::reachability::IkSearch;
use crate::signals::Signals;
use crate::switch_state::SwitchState;

/// The read-only inputs of one step besides the measurement.
pub(crate) struct StepContext<'a, const N: usize> {
    pub model: &'a RobotModel<N>,
    pub params: &'a ControllerParams,
    pub mode: Mode,
    pub paths: &'a [Path],
    pub grid: &'a [Path],
    /// Identified gravity parameters that replace the model's g(q), if installed.
    pub gravity: Option<&'a GravityParams<N>>,
}

/// Per-step scratch: model data, the inverse-kinematics scratch and the path states of this
/// step (recomputed before every use).
#[derive(Debug, Clone)]
pub(crate) struct Workspace<const N: usize> {
    pub data: Data<N>,
    pub ik_data: Data<N>,
    pub regressor: GravityRegressor<N>,
    pub states: Vec<Option<PathState>>,
    pub grid_states: Vec<Option<PathState>>,
}

impl<const N: usize> Workspace<N> {
    pub fn new(model: &RobotModel<N>, n_paths: usize, n_grid: usize) -> Self {
        Self {
            data: Data::new(model),
            ik_data: Data::new(model),
            regressor: GravityRegressor::default(),
            states: vec![None; n_paths],
            grid_states: vec![None; n_grid],
        }
    }
}

/// Everything a controller carries from one step to the next: the warm starts, the
/// tangential set points, the rest configuration, the last torque, the observer, the
/// path-holding modes' state, the hand-over blend, the time and the signals of the last step.
/// Together with the mode and the parameters it is the complete state: a controller built
/// with the same model, paths and grid continues bit for bit from it. Signals may hold
/// non-finite values (e.g. `candidate_theta`), so serialize it with a format that keeps them
/// (not JSON). `clone_from` reuses the allocations.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ControllerState<const N: usize> {
    /// theta* of the last step per path (the projection's warm start).
    pub warm: Vec<Option<f64>>,
    /// Per-path tangential set point taken over when a path becomes active (Path Switch).
    pub xi_par_d: Vec<Option<f64>>,
    /// The nullspace rest configuration `q0` of (3.43) (the first step's q by default).
    pub q_rest: Option<SVector<f64, N>>,
    /// The measured joints of the last step.
    pub last_q: Option<SVector<f64, N>>,
    /// The torque of the last step (None before the first).
    pub last_tau: Option<SVector<f64, N>>,
    /// The torque of the last step (zero before the first).
    pub tau: SVector<f64, N>,
    /// The momentum observer (4.25).
    pub observer: ObserverState<N>,
    /// Path following and Path Switch.
    pub switch: SwitchState,
    /// The reachability search of a planned switch.
    pub ik: IkSearch<N>,
    /// The blend that carries the torque over a change of the control law.
    pub handover: Handover<N>,
    /// The passive feedback's filter of the force.
    pub feedback_force: FeedbackState,
    /// The passive feedback's filter of the torque.
    pub feedback_torque: FeedbackState,
    /// Controller time \[s\].
    pub time: f64,
    /// The TCP twist of the previous step (for the acceleration estimate at a transition start).
    pub prev_twist: Option<Vector6<f64>>,
    /// The signals of the last step.
    pub signals: Signals,
}

impl<const N: usize> ControllerState<N> {
    /// The state before the first step, for `n_paths` paths and `n_grid` grid orientations.
    pub fn new(n_paths: usize, n_grid: usize, observer: ObserverState<N>) -> Self {
        Self {
            warm: vec![None; n_paths],
            xi_par_d: vec![None; n_paths],
            q_rest: None,
            last_q: None,
            last_tau: None,
            tau: SVector::zeros(),
            observer,
            switch: SwitchState::new(n_paths),
            ik: IkSearch {
                q: SVector::zeros(),
                iterations: 0,
            },
            handover: Handover::default(),
            feedback_force: FeedbackState::default(),
            feedback_torque: FeedbackState::default(),
            time: 0.0,
            prev_twist: None,
            signals: Signals::new(n_paths, n_grid, N),
        }
    }

    /// The length of every vector, named: a state fits a controller when these equal the
    /// lengths of that controller's fresh state.
    pub fn lengths(&self) -> impl Iterator<Item = (&'static str, usize)> {
        [("warm", self.warm.len()), ("xi_par_d", self.xi_par_d.len())]
            .into_iter()
            .chain(self.switch.lengths())
            .chain(self.signals.lengths())
    }
}

impl<const N: usize> Clone for ControllerState<N> {
    fn clone(&self) -> Self {
        let mut s = Self::new(0, 0, self.observer);
        s.clone_from(self);
        s
    }

    fn clone_from(&mut self, source: &Self) {
        let Self {
            warm,
            xi_par_d,
            q_rest,
            last_q,
            last_tau,
            tau,
            observer,
            switch,
            ik,
            handover,
            feedback_force,
            feedback_torque,
            time,
            prev_twist,
            signals,
        } = source;
        self.warm.clone_from(warm);
        self.xi_par_d.clone_from(xi_par_d);
        self.q_rest = *q_rest;
        self.last_q = *last_q;
        self.last_tau = *last_tau;
        self.tau = *tau;
        self.observer = *observer;
        self.switch.clone_from(switch);
        self.ik = *ik;
        self.handover = *handover;
        self.feedback_force = *feedback_force;
        self.feedback_torque = *feedback_torque;
        self.time = *time;
        self.prev_twist = *prev_twist;
        self.signals.clone_from(signals);
    }
}

/// Updates path `i`'s state and its signals; returns the state.
pub(crate) fn update_path<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    i: usize,
    tcp: &Tcp,
) -> PathState {
    let ps = path_state(&ctx.paths[i], &tcp.pos, &tcp.vel, &tcp.rot, st.warm[i]);
    st.warm[i] = Some(ps.projection.theta);
    ws.states[i] = Some(ps);
    let sig = &mut st.signals.paths[i];
    sig.theta = ps.projection.theta;
    sig.xi = ps.xi.into();
    sig.xi_dot = ps.xi_dot.into();
    sig.d_t = ps.d_t;
    sig.d_r = ps.d_r;
    sig.alpha = ps.projection.alpha;
    sig.beyond_end = ps.projection.clamped_at_end.is_some();
    ps
}
