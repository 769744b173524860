//! What a recording is given: the view of one step, the static scene, the options and the
//! live sink.

use pathsnap_control::{Mode, Signals};
use pathsnap_plant::{DrillOutput, PlantOutput};

use crate::messages::PanelMsg;
use crate::operator::OperatorWrench;

/// What one control step `[t, t + dt]` records: the plant state at `t`, the torque the
/// controller computed from it (held over the step), the wrenches applied during the step.
pub struct StepView<'a> {
    /// Start of the step \[s\].
    pub t: f64,
    /// The plant's output at `t`.
    pub out: &'a PlantOutput<7>,
    /// The controller's torque command \[Nm\].
    pub tau_cmd: [f64; 7],
    /// From the plant after the step: the motor torques applied, saturation, end stops.
    pub tau_applied: [f64; 7],
    /// A motor torque was saturated during the step.
    pub torque_saturated: bool,
    /// A joint was in its end stop during the step.
    pub in_end_stop: bool,
    /// The controller's mode.
    pub mode: Mode,
    /// The controller's signals of the step.
    pub signals: &'a Signals,
    /// The operator's wrench over the step [N, Nm].
    pub operator: &'a OperatorWrench,
    /// Whether the operator's hand holds the drill.
    pub holding: bool,
    /// The grip target: position \[m\] and quaternion (w, x, y, z), if holding.
    pub grip: Option<([f64; 3], [f64; 4])>,
    /// What the operator does (`Activity::name`).
    pub activity: &'static str,
    /// The drill model's output over the step.
    pub drill: &'a DrillOutput,
    /// Whether the spindle turns.
    pub spindle_on: bool,
}

/// How the per-step JSON channels write numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// `f32` digits (see [`crate::compact`]): the default.
    #[default]
    Compact,
    /// Every double with all its digits.
    Full,
}

/// A second consumer of everything recorded, e.g. a live viewer: it is told every channel
/// once (topic, schema name, JSON Schema text exactly as in the MCAP) and then gets every
/// message as the JSON bytes written to the file, in file order, on the writer thread. It may
/// block (to pace a live view); the simulation then waits once the queue between the threads
/// is full (about 3 s of simulation ahead).
pub trait LiveSink: Send {
    /// Registers a channel; the returned id identifies it in [`LiveSink::message`].
    fn channel(&mut self, topic: &str, schema_name: &str, schema: &[u8]) -> usize;
    /// One message on channel `channel` at simulation time `t` \[s\].
    fn message(&mut self, channel: usize, t: f64, json: &[u8]);
}

/// What to record besides the file: precision, decimation, a live sink.
#[derive(Default)]
pub struct RecordOptions {
    /// How the per-step channels write numbers.
    pub precision: Precision,
    /// Record every n-th step (0 is taken as 1).
    pub every: u64,
    /// A second consumer of every message (a live viewer).
    pub live: Option<Box<dyn LiveSink>>,
}

impl std::fmt::Debug for RecordOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordOptions")
            .field("precision", &self.precision)
            .field("every", &self.every)
            .field("live", &self.live.is_some())
            .finish()
    }
}

/// Static scene: the paths (sampled polylines) and the panels.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The paths' names (0-based).
    pub path_names: Vec<String>,
    /// Each path as a polyline \[m\].
    pub path_points: Vec<Vec<[f64; 3]>>,
    /// The panels.
    pub panels: Vec<PanelMsg>,
}
