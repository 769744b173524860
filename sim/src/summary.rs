//! `summary.json`: what a run did, in the keys of `docs/interfaces.md` (schema: `docs/summary.schema.json`).
//!
//! Definitions (per control step `[t, t + dt]`, from the controller's signals at `t`):
//!
//! * A path is **active** in Path Snap-In while its weight `mu_i > 0.95` (the thesis's
//!   criterion in Figure 5.8), in Path Switch while it is the followed path outside a
//!   transition, in path following always; never in gravity compensation or Orientation Snap.
//! * A path's **drilling window** runs from the start of a drilling operation on it (the
//!   operator's approach to the panel) to the end of the retract (the four phases of
//!   Figure 5.7).
//! * `max_transversal_error_m` is the largest `sqrt(xi_perp^2 + xi_bin^2)` (the thesis's
//!   `xi~_i`, Figures 5.8 and 5.11) and `max_rotation_error` the largest `||eps||` (the norm of
//!   the quaternion error's vector part) over the steps in which the path is active *and* in a
//!   drilling window: the thesis's "error during a single drilling process". A path that was
//!   never drilled reports them over all its active steps. `*_active` report them over all
//!   active steps (they include snapping in and out, where the error is by definition near the
//!   release distance).
//! * **Snaps** (Path Snap-In and Orientation Snap): `in` when a path's (or grid orientation's)
//!   weight rises above 0.95, `out` when it then falls below 0.05 (hysteresis: one `in`, one
//!   `out`).
//! * **Switches** (Path Switch): `t0_s` when the transition started, `t1_s` when the new path's
//!   controller took over (the planned end while it runs).
//! * `max_torque_step_nm`: the largest `|tau_k - tau_{k-1}|` of any joint of the controller's
//!   command over the run (the first step, from rest, excluded).
//! * `min_joint_margin_deg`: the smallest distance of any joint to its limit over the run.
//! * `max_operator_force_n`: the largest norm of the operator's force (grip, pushes, tremor).

use serde::{Deserialize, Serialize};

/// Expectation results.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Expectations {
    /// Expectations that held.
    pub passed: u64,
    /// Expectations that failed.
    pub failed: u64,
    /// The failed expectations' messages, with time and script position.
    pub messages: Vec<String>,
}

/// Per-path results.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PathSummary {
    /// The path's name.
    pub name: String,
    /// Time the path was active \[s\].
    pub active_time_s: f64,
    /// Time the path was active in a drilling window \[s\].
    pub drilling_time_s: f64,
    /// Largest transversal error while drilling on the path (over all active steps if never drilled) \[m\].
    pub max_transversal_error_m: f64,
    /// Largest rotation error `||eps||` while drilling on the path (over all active steps if never drilled).
    pub max_rotation_error: f64,
    /// Largest transversal error over all active steps \[m\].
    pub max_transversal_error_active_m: f64,
    /// Largest rotation error `||eps||` over all active steps.
    pub max_rotation_error_active: f64,
    /// Holes drilled through while this path was active.
    pub holes_drilled: u64,
}

/// A Path Switch transition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwitchSummary {
    /// When the transition started \[s\].
    pub t0_s: f64,
    /// When the new path's controller took over (the planned end while it runs) \[s\].
    pub t1_s: f64,
    /// The path switched from.
    pub from: String,
    /// The path switched to.
    pub to: String,
    /// Whether the transition completed.
    pub completed: bool,
}

/// A snap event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SnapSummary {
    /// When it happened \[s\].
    pub t_s: f64,
    /// The path (or grid orientation) snapped.
    pub path: String,
    /// `in` or `out`.
    pub event: String,
}

/// A taught pose and the drilling path made of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaughtPath {
    /// The taught path's name.
    pub name: String,
    /// When it was taught \[s\].
    pub t_s: f64,
    /// The taught TCP position \[m\].
    pub pos: [f64; 3],
    /// The taught TCP orientation (w, x, y, z).
    pub quat: [f64; 4],
    /// The closest reference hole (1-based) and the distance / angle to its drill point.
    pub reference_hole: usize,
    /// Distance to the closest reference hole's drill point \[m\].
    pub position_error_m: f64,
    /// Angle to the closest reference hole's drill orientation \[deg\].
    pub orientation_error_deg: f64,
}

/// The whole summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// The seed of the run.
    pub seed: u64,
    /// Simulated time \[s\].
    pub sim_time_s: f64,
    /// Wall time of the run \[s\].
    pub wall_time_s: f64,
    /// Control periods stepped.
    pub steps: u64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// The expectations' results.
    pub expectations: Expectations,
    /// Per path, in path order (0-based).
    pub paths: Vec<PathSummary>,
    /// The Path Switches, in order.
    pub switches: Vec<SwitchSummary>,
    /// The snaps, in order.
    pub snaps: Vec<SnapSummary>,
    /// The largest per-step change of any joint's torque command \[Nm\].
    pub max_torque_step_nm: f64,
    /// The smallest distance of any joint to its limit over the run \[deg\].
    #[serde(default)]
    pub min_joint_margin_deg: f64,
    /// The largest norm of the operator's force \[N\].
    pub max_operator_force_n: f64,
    /// The largest norm of the drill's workpiece force \[N\].
    pub max_drill_force_n: f64,
    /// The paths taught in, in order.
    pub taught_paths: Vec<TaughtPath>,
    /// Holes drilled through (an existing hole does not count).
    pub holes_drilled: u64,
    /// `ok`, `expectation_failed`, `error`, `interrupted`.
    pub outcome: String,
    /// The error that ended the run, if any (file:line:column: reason).
    pub error: Option<String>,
    /// The MCAP file written, if any.
    pub mcap: Option<String>,
    /// Its size \[bytes\].
    pub mcap_bytes: Option<u64>,
    /// Its message count.
    pub mcap_messages: Option<u64>,
}
