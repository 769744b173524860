//! The controller's internal signals of one step (for logging, recordings and checks), and the
//! Path Switch's events.

use serde::{Deserialize, Serialize};

use crate::mode::Mode;

/// Something the Path Switch did (0-based paths).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum SwitchEvent {
    /// A transition from `from` to `to` started at `t0` and will end at `t1`.
    Started {
        /// Start time \[s\].
        t0: f64,
        /// Planned end time \[s\].
        t1: f64,
        /// The path the TCP leaves.
        from: usize,
        /// The path the TCP goes to.
        to: usize,
    },
    /// The transition ended; `path` is active.
    Completed {
        /// End time \[s\].
        t: f64,
        /// The path now followed.
        path: usize,
    },
    /// A transition that enters path `to` from off the paths (after a mode change) started
    /// at `t0` and will end at `t1`.
    Entering {
        /// Start time \[s\].
        t0: f64,
        /// Planned end time \[s\].
        t1: f64,
        /// The path the TCP goes to.
        to: usize,
    },
    /// The entry transition ended; `path` is active.
    Entered {
        /// End time \[s\].
        t: f64,
        /// The path now followed.
        path: usize,
    },
    /// A transition to `to` was not started: its target pose is unreachable.
    Refused {
        /// Time of the refusal \[s\].
        t: f64,
        /// The refused target path.
        to: usize,
    },
}

impl SwitchEvent {
    /// The event in words, paths 1-based with their names (`name` of a 0-based path), e.g.
    /// "Path Switch transition 2 -> 3 (hole2 -> hole3) from 1.2 s to 1.7 s": the wording of
    /// the controller FMU's log and of a cell's events.
    pub fn describe(&self, name: impl Fn(usize) -> String) -> String {
        let on = |i: usize| format!("path {} ({})", i + 1, name(i));
        match *self {
            SwitchEvent::Started { t0, t1, from, to } => format!(
                "Path Switch transition {} -> {} ({} -> {}) from {t0} s to {t1} s",
                from + 1,
                to + 1,
                name(from),
                name(to)
            ),
            SwitchEvent::Completed { path, .. } => format!("Path Switch on {}", on(path)),
            SwitchEvent::Entering { t0, t1, to } => {
                format!("transition onto {} after a mode change, from {t0} s to {t1} s", on(to))
            }
            SwitchEvent::Entered { path, .. } => format!("on {}", on(path)),
            SwitchEvent::Refused { to, .. } => format!("Path Switch to {} refused: target pose unreachable", on(to)),
        }
    }
}

/// Per-path internal signals.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PathSignals {
    /// The path parameter theta* (3.8).
    pub theta: f64,
    /// Path coordinates `xi` (3.26) \[m\].
    pub xi: [f64; 3],
    /// Their rates (3.27) [m/s].
    pub xi_dot: [f64; 3],
    /// Distance to the path \[m\].
    pub d_t: f64,
    /// Rotation error norm ||eps|| (4.7).
    pub d_r: f64,
    /// Translational weight `mu_t` (4.5).
    pub mu_t: f64,
    /// Rotational weight `mu_r` (4.5).
    pub mu_r: f64,
    /// Combined weight `mu_i`.
    pub mu: f64,
    /// alpha (3.13); the second-order condition is alpha < 1.
    pub alpha: f64,
    /// theta* clamped at an open end with the TCP beyond it.
    pub beyond_end: bool,
    /// Weighted transversal spring term `mu_t |K_t e_transversal|` \[N\] (Fig. 4.4), the weight
    /// scaled by `1 / max(1, sum mu)` where tubes overlap (4.6).
    pub attraction_t: f64,
}

/// Controller-wide internal signals.
/// `Clone::clone_from` reuses the vectors' allocations (the transactional step relies on it).
#[derive(Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Signals {
    /// The mode of the step.
    pub mode: Option<Mode>,
    /// One entry per task path (path modes), empty otherwise.
    pub paths: Vec<PathSignals>,
    /// Orientation Snap: `mu_r` per grid orientation.
    pub orientation_mu_r: Vec<f64>,
    /// Orientation Snap: `||eps||` per grid orientation.
    pub orientation_d_r: Vec<f64>,
    /// Sum of the translational weights (4.6).
    pub mu_t: f64,
    /// Sum of the rotational weights.
    pub mu_r: f64,
    /// Sum of the combined weights.
    pub mu: f64,
    /// Translational damping weight (4.10).
    pub nu_t: f64,
    /// Rotational damping weight (4.10).
    pub nu_r: f64,
    /// The path (or grid orientation) whose weight exceeds 0.5, if any.
    pub active: Option<usize>,
    /// Cartesian virtual input `[v_t; v_w]` [m/s^2, rad/s^2].
    pub v: [f64; 6],
    /// Estimated TCP wrench `(J^+)^T tau_ext` from the measured external torque [N, Nm].
    pub f_ext: [f64; 6],
    /// Manipulability `sqrt(det J J^T)`.
    pub manipulability: f64,
    /// Damping of the damped least-squares pseudoinverse.
    pub lambda_sq: f64,
    /// Nullspace torque `tau_n = M (I - J^+ J) v_n` (3.41) (path modes) \[Nm\].
    pub tau_n: Vec<f64>,
    /// Momentum-observer estimate of the TCP wrench `(J^+)^T tau_e_est` (4.27) [N, Nm].
    pub f_est: [f64; 6],
    /// Whether the estimate's force passes the threshold (Section 4.2.1).
    pub f_est_valid: bool,
    /// Path Switch: beliefs per path.
    pub beliefs: Vec<f64>,
    /// Path Switch: belief rates per path [1/s].
    pub belief_rates: Vec<f64>,
    /// Path Switch: whether each path is a candidate (4.31).
    pub candidate: Vec<bool>,
    /// Path Switch: theta-bar* of each candidate (NaN if none) (4.30).
    pub candidate_theta: Vec<f64>,
    /// Path Switch: switching forces (4.37) \[N\].
    pub switching_force: Vec<[f64; 3]>,
    /// Path Switch: force mismatches (4.38) \[N\].
    pub force_mismatch: Vec<f64>,
    /// Path Switch: the active path (None during a transition).
    pub switch_active: Option<usize>,
    /// Whether a transition (TTC) runs.
    pub in_transition: bool,
    /// Transition progress in [0, 1].
    pub transition_progress: f64,
    /// The transition's trajectory point: position \[m\].
    pub kappa_pos: [f64; 3],
    /// The transition's trajectory point: orientation (w, x, y, z).
    pub kappa_quat: [f64; 4],
    /// Path Switch events so far.
    pub event_count: u64,
    /// The latest Path Switch event.
    pub last_event: Option<SwitchEvent>,
    /// Controller time \[s\] (sample time times steps).
    pub t: f64,
    /// TCP position \[m\].
    pub tcp_pos: [f64; 3],
    /// TCP orientation (w, x, y, z).
    pub tcp_quat: [f64; 4],
    /// Hand-over blend weight in [0, 1] of the torque difference carried over from the last
    /// control-law change (0: no blend running); see [`crate::handover`].
    pub handover_weight: f64,
    /// Joint-limit guard torque of this step (every mode) \[Nm\]; see [`crate::joint_limits`].
    pub tau_limit: Vec<f64>,
}

impl Signals {
    /// Signals sized for `n_paths` paths, `n_grid` grid orientations and `n_joints` joints.
    pub fn new(n_paths: usize, n_grid: usize, n_joints: usize) -> Self {
        Signals {
            paths: vec![PathSignals::default(); n_paths],
            orientation_mu_r: vec![0.0; n_grid],
            orientation_d_r: vec![0.0; n_grid],
            tau_n: vec![0.0; n_joints],
            beliefs: vec![0.0; n_paths],
            belief_rates: vec![0.0; n_paths],
            candidate: vec![false; n_paths],
            candidate_theta: vec![0.0; n_paths],
            switching_force: vec![[0.0; 3]; n_paths],
            force_mismatch: vec![0.0; n_paths],
            tau_limit: vec![0.0; n_joints],
            ..Signals::default()
        }
    }

    /// The length of every vector field, named (a restored snapshot must match).
    pub fn lengths(&self) -> [(&'static str, usize); 11] {
        [
            ("signals.paths", self.paths.len()),
            ("signals.orientation_mu_r", self.orientation_mu_r.len()),
            ("signals.orientation_d_r", self.orientation_d_r.len()),
            ("signals.tau_n", self.tau_n.len()),
            ("signals.beliefs", self.beliefs.len()),
            ("signals.belief_rates", self.belief_rates.len()),
            ("signals.candidate", self.candidate.len()),
            ("signals.candidate_theta", self.candidate_theta.len()),
            ("signals.switching_force", self.switching_force.len()),
            ("signals.force_mismatch", self.force_mismatch.len()),
            ("signals.tau_limit", self.tau_limit.len()),
        ]
    }
}

/// What a step reports per path and per mode: the conventions of the controller's outputs
/// (the FMUs' `active_path`, `mu[..]`, `belief[..]`, `in_transition`, ..., and native runs).
/// Each reads the step's [`Signals::mode`]; a path index beyond the paths reports nothing.
impl Signals {
    /// The active path (0-based) in the modes that follow paths: Snap-In the path whose weight
    /// exceeds 0.5, Path Switch the path followed (none during a transition), path following
    /// its path; none in gravity compensation and Orientation Snap.
    pub fn active_path(&self) -> Option<usize> {
        let path_mode = !matches!(
            self.mode,
            None | Some(Mode::GravityCompensation | Mode::OrientationSnap)
        );
        self.active.filter(|&a| path_mode && a < self.paths.len())
    }

    /// Orientation Snap: the grid orientation (0-based) whose weight exceeds 0.5; none in the
    /// other modes.
    pub fn active_orientation(&self) -> Option<usize> {
        self.active.filter(|_| self.mode == Some(Mode::OrientationSnap))
    }

    /// Path `i`'s weight: its Snap-In weight `mu_i` (4.11) in Snap-In and Path Switch, 1 on the
    /// followed path in path following, 0 otherwise.
    pub fn path_weight(&self, i: usize) -> f64 {
        match (self.mode, self.paths.get(i)) {
            (Some(Mode::SnapIn | Mode::PathSwitch), Some(p)) => p.mu,
            (Some(Mode::PathFollowing { path }), Some(_)) => f64::from(u8::from(i == path)),
            _ => 0.0,
        }
    }

    /// Path `i`'s Path Switch belief (4.35); 0 in the other modes.
    pub fn path_belief(&self, i: usize) -> f64 {
        match self.mode {
            Some(Mode::PathSwitch) => self.beliefs.get(i).copied().unwrap_or(0.0),
            _ => 0.0,
        }
    }

    /// Path Switch: a transition between paths runs (an entry transition of path following
    /// is not reported).
    pub fn switching(&self) -> bool {
        self.mode == Some(Mode::PathSwitch) && self.in_transition
    }

    /// Path Switch: the running transition's progress in [0, 1]; 0 in the other modes.
    pub fn switch_progress(&self) -> f64 {
        match self.mode {
            Some(Mode::PathSwitch) => self.transition_progress,
            _ => 0.0,
        }
    }

    /// `f` of the active path's signals ([`Signals::active_path`]); 0 when there is none.
    pub fn on_active_path(&self, f: impl FnOnce(&PathSignals) -> f64) -> f64 {
        self.active_path().map_or(0.0, |a| f(&self.paths[a]))
    }
}

crate::clone_reusing!(Signals {
    mode,
    paths,
    orientation_mu_r,
    orientation_d_r,
    mu_t,
    mu_r,
    mu,
    nu_t,
    nu_r,
    active,
    v,
    f_ext,
    manipulability,
    lambda_sq,
    tau_n,
    f_est,
    f_est_valid,
    beliefs,
    belief_rates,
    candidate,
    candidate_theta,
    switching_force,
    force_mismatch,
    switch_active,
    in_transition,
    transition_progress,
    kappa_pos,
    kappa_quat,
    event_count,
    last_event,
    t,
    tcp_pos,
    tcp_quat,
    handover_weight,
    tau_limit,
});

#[cfg(test)]
mod tests {
    use super::{Mode, PathSignals, Signals, SwitchEvent};

    /// Three paths with weights 0.1, 0.7, 0.2 and beliefs 0.3, 0.6, 0.1, a running transition
    /// at 40 %, path 1 (0-based) active, in `mode`.
    fn three_paths(mode: Mode) -> Signals {
        let mut s = Signals::new(3, 2, 7);
        for (p, mu) in s.paths.iter_mut().zip([0.1, 0.7, 0.2]) {
            *p = PathSignals {
                mu,
                d_t: 10.0 * mu,
                ..PathSignals::default()
            };
        }
        s.beliefs = vec![0.3, 0.6, 0.1];
        (s.mode, s.active, s.in_transition, s.transition_progress) = (Some(mode), Some(1), true, 0.4);
        s
    }

    #[test]
    fn each_mode_reports_what_it_does_per_path() {
        let report = |s: &Signals| {
            let per_path = |f: &dyn Fn(usize) -> f64| (0..4).map(f).collect::<Vec<_>>();
            (
                s.active_path(),
                s.active_orientation(),
                per_path(&|i| s.path_weight(i)),
                per_path(&|i| s.path_belief(i)),
                (s.switching(), s.switch_progress(), s.on_active_path(|p| p.d_t)),
            )
        };
        let none = vec![0.0; 4];
        let mu = vec![0.1, 0.7, 0.2, 0.0];
        let cases = [
            (
                Mode::GravityCompensation,
                (None, None, none.clone(), none.clone(), (false, 0.0, 0.0)),
            ),
            (
                Mode::OrientationSnap,
                (None, Some(1), none.clone(), none.clone(), (false, 0.0, 0.0)),
            ),
            (
                Mode::SnapIn,
                (Some(1), None, mu.clone(), none.clone(), (false, 0.0, 7.0)),
            ),
            (
                Mode::PathSwitch,
                (Some(1), None, mu, vec![0.3, 0.6, 0.1, 0.0], (true, 0.4, 7.0)),
            ),
            (
                Mode::PathFollowing { path: 2 },
                (Some(1), None, vec![0.0, 0.0, 1.0, 0.0], none, (false, 0.0, 7.0)),
            ),
        ];
        for (mode, want) in cases {
            assert_eq!(report(&three_paths(mode)), want, "{mode:?}");
        }
        // An active index beyond the paths, or no mode yet, reports no active path.
        let mut s = three_paths(Mode::SnapIn);
        s.active = Some(3);
        assert_eq!((s.active_path(), s.on_active_path(|p| p.d_t)), (None, 0.0));
        s.mode = None;
        s.active = Some(1);
        assert_eq!((s.active_path(), s.path_weight(1)), (None, 0.0));
    }

    #[test]
    fn an_event_names_its_paths_one_based_with_their_names() {
        let name = |i: usize| ["hole1", "hole2", "hole3"][i].to_string();
        let cases = [
            (
                SwitchEvent::Started {
                    t0: 1.5,
                    t1: 2.25,
                    from: 1,
                    to: 2,
                },
                "Path Switch transition 2 -> 3 (hole2 -> hole3) from 1.5 s to 2.25 s",
            ),
            (
                SwitchEvent::Completed { t: 2.25, path: 2 },
                "Path Switch on path 3 (hole3)",
            ),
            (
                SwitchEvent::Entering {
                    t0: 0.5,
                    t1: 1.0,
                    to: 0,
                },
                "transition onto path 1 (hole1) after a mode change, from 0.5 s to 1 s",
            ),
            (SwitchEvent::Entered { t: 1.0, path: 0 }, "on path 1 (hole1)"),
            (
                SwitchEvent::Refused { t: 3.0, to: 1 },
                "Path Switch to path 2 (hole2) refused: target pose unreachable",
            ),
        ];
        for (event, words) in cases {
            assert_eq!(event.describe(name), words);
        }
    }
}
