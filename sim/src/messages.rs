//! The recorded signals: one struct per MCAP channel (JSON with the JSON Schema `schemars`
//! derives), written at every control step unless noted. Field names are a stable interface
//! (the plotter and users' notebooks read them); extend, never rename. Vectors are
//! `[linear; angular]`, wrenches `[force; torque]`, all in the base frame, SI units;
//! quaternions `(w, x, y, z)`. Per-path arrays are indexed by the 0-based path index (the
//! order of the `/scene/static` paths and of `paths` in `summary.json`).

// The message structs keep the documentation they have: `schemars` writes each doc comment
// into the channel's JSON Schema, which the recording carries, so documenting a field here
// would change every recording's bytes. docs/interfaces.md lists each channel's fields. For
// the same reason their unit brackets (`[m]`, read by rustdoc as links) stay unescaped.
#![allow(missing_docs, rustdoc::broken_intra_doc_links)]

use pathsnap_plant::DrillPhase;
use pathsnap_recorder::schemars::{self, JsonSchema};
use serde::{Deserialize, Serialize};

/// The topic names (one list for the recording and its readers).
pub use pathsnap_recorder::topics;

/// `/robot/joints`: the plant's joint state and torques.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct JointsMsg {
    pub t: f64,
    /// Measured joint positions [rad] and velocities [rad/s].
    pub q: [f64; 7],
    pub dq: [f64; 7],
    /// Controller command and the torque the motors applied (after saturation) [Nm].
    pub tau_cmd: [f64; 7],
    pub tau_applied: [f64; 7],
    /// External joint torques as the joint torque sensors report them [Nm].
    pub tau_ext: [f64; 7],
    /// Nullspace torque of the controller [Nm].
    pub tau_n: [f64; 7],
    pub in_end_stop: bool,
    pub torque_saturated: bool,
}

/// `/robot/tcp`: TCP pose and twist.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct TcpMsg {
    pub t: f64,
    pub pos: [f64; 3],
    pub quat: [f64; 4],
    /// `[v; w]` [m/s, rad/s].
    pub twist: [f64; 6],
}

/// `/controller/state`: mode and controller-wide signals.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ControllerMsg {
    pub t: f64,
    /// `gravity_compensation`, `path_following`, `snap_in`, `orientation_snap`, `path_switch`.
    pub mode: String,
    /// The active path (Snap-In: weight above 0.5; Path Switch: the followed path; none during
    /// a transition), 0-based.
    pub active: Option<usize>,
    /// Sums of the weights (4.6) and the damping weights (4.10).
    pub mu_t: f64,
    pub mu_r: f64,
    pub mu: f64,
    pub nu_t: f64,
    pub nu_r: f64,
    /// Cartesian virtual input `[v_t; v_w]`.
    pub v: [f64; 6],
    pub manipulability: f64,
    /// Damped-least-squares damping in use (0 = exact pseudoinverse).
    pub lambda_sq: f64,
    pub in_transition: bool,
    pub transition_progress: f64,
    /// The transition trajectory's point (valid while `in_transition`).
    pub kappa_pos: [f64; 3],
    pub kappa_quat: [f64; 4],
}

/// `/controller/paths`: per-path signals (one entry per path).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct PathsMsg {
    pub t: f64,
    pub theta: Vec<f64>,
    /// Path coordinates `[xi_par, xi_perp, xi_bin]` (3.26) and their rates.
    pub xi: Vec<[f64; 3]>,
    pub xi_dot: Vec<[f64; 3]>,
    /// Distance to the path [m] and rotation error `||eps||` (4.7).
    pub d_t: Vec<f64>,
    pub d_r: Vec<f64>,
    pub mu_t: Vec<f64>,
    pub mu_r: Vec<f64>,
    pub mu: Vec<f64>,
    /// Weighted transversal spring term [N].
    pub attraction_t: Vec<f64>,
    pub beyond_end: Vec<bool>,
}

/// `/controller/switch`: Path Switch signals.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SwitchMsg {
    pub t: f64,
    pub beliefs: Vec<f64>,
    pub belief_rates: Vec<f64>,
    pub candidate: Vec<bool>,
    pub candidate_theta: Vec<f64>,
    pub switching_force: Vec<[f64; 3]>,
    pub force_mismatch: Vec<f64>,
    /// Momentum-observer TCP wrench estimate and whether it passed the 5 N threshold.
    pub f_est: [f64; 6],
    pub f_est_valid: bool,
    pub event_count: u64,
}

/// `/controller/orientation_snap`: the Orientation Snap grid (only in that mode).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct OrientationSnapMsg {
    pub t: f64,
    pub mu_r: Vec<f64>,
    pub d_r: Vec<f64>,
    pub active: Option<usize>,
}

/// `/wrenches`: the external wrenches at the TCP, true and estimated.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct WrenchesMsg {
    pub t: f64,
    /// The operator's hand and pushes, the drill's workpiece forces, their sum.
    pub operator: [f64; 6],
    pub drill: [f64; 6],
    pub total: [f64; 6],
    /// Momentum-observer estimate (4.27) and the projection of the measured `tau_ext`.
    pub estimated: [f64; 6],
    pub measured: [f64; 6],
}

/// `/operator`: the synthetic operator.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct OperatorMsg {
    pub t: f64,
    pub holding: bool,
    /// The hand's grip target (valid while holding).
    pub grip_pos: [f64; 3],
    pub grip_quat: [f64; 4],
    /// What the operator is doing, e.g. `idle`, `guiding`, `pushing`, `drilling`.
    pub activity: String,
}

/// `/drill`: the drill and the workpiece.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct DrillMsg {
    pub t: f64,
    pub spindle_on: bool,
    /// `free`, `contact`, `drilling`, `breakthrough`, `retracting`.
    pub phase: String,
    pub panel: Option<usize>,
    pub hole_depth: f64,
    pub thrust: f64,
    pub torque: f64,
    pub feed_rate: f64,
}

/// `/setup` (once): what the run is about.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SetupMsg {
    pub scenario: String,
    pub seed: u64,
    pub path_names: Vec<String>,
    /// Each path's polyline (sampled) for plotting [m].
    pub path_points: Vec<Vec<[f64; 3]>>,
    /// Panels: centre of the front surface, outward normal, in-plane axis, size, thickness.
    pub panels: Vec<PanelMsg>,
    pub controller_inertia: String,
    pub plant_inertia: String,
    pub tool: String,
    /// The controller parameters as JSON.
    pub params: serde_json::Value,
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct PanelMsg {
    pub center: [f64; 3],
    pub normal: [f64; 3],
    pub u_axis: [f64; 3],
    pub size: [f64; 2],
    pub thickness: f64,
}

/// The snake_case name of a drill phase.
pub fn phase_name(p: DrillPhase) -> &'static str {
    match p {
        DrillPhase::Free => "free",
        DrillPhase::Contact => "contact",
        DrillPhase::Drilling => "drilling",
        DrillPhase::Breakthrough => "breakthrough",
        DrillPhase::Retracting => "retracting",
    }
}
