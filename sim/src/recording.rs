//! MCAP recording on a second thread.
//!
//! The simulation thread turns each control step into the messages of [`crate::messages`]
//! (every step), Foxglove `FrameTransforms` of the links (every 10th step) and force-arrow
//! `SceneUpdate`s (every 20th step), serialises them to JSON ([`crate::compact`] precision by
//! default) and hands them over in batches through a bounded channel; the writer thread only
//! frames, compresses and writes them. This splits the work about evenly between two cores.
//! The channel keeps the order and the writer thread is the only one touching the file, so the
//! bytes are those a single-threaded writer would produce: deterministic.
//!
//! Failure behaviour: dropping a [`Recording`] (after an error, a panic or Ctrl-C) sends the
//! last batch and closes the channel; the writer thread writes everything it received and
//! finishes the file (summary and footer), so the MCAP holds every step simulated.

use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};
use pathsnap_control::rotation::quat_from_matrix;
use pathsnap_control::{Mode, Signals};
use pathsnap_models::urdf::{frames, iiwa14_urdf, iiwa14_visuals, Geometry};
use pathsnap_models::{forward_kinematics, Data, RobotModel};
use pathsnap_plant::{DrillOutput, DrillPhase, PlantOutput};
use pathsnap_recorder::foxglove::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, LinePrimitive,
    Log, LogLevel, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp,
    Vector3 as FxVector3,
};
use pathsnap_recorder::schemars::{JsonSchema, Schema, SchemaGenerator};
use pathsnap_recorder::{Channel, Recorder, RecorderOptions};
use serde::{Serialize, Serializer};

use crate::compact::Wire;
use crate::error::SimError;
use crate::messages::*;
use crate::operator::OperatorWrench;

/// What one control step `[t, t + dt]` records: the plant state at `t`, the torque the
/// controller computed from it (held over the step), the wrenches applied during the step.
pub struct StepView<'a> {
    pub t: f64,
    pub out: &'a PlantOutput<7>,
    pub tau_cmd: [f64; 7],
    /// From the plant after the step: the motor torques applied, saturation, end stops.
    pub tau_applied: [f64; 7],
    pub torque_saturated: bool,
    pub in_end_stop: bool,
    pub mode: Mode,
    pub signals: &'a Signals,
    pub operator: &'a OperatorWrench,
    pub holding: bool,
    pub grip: Option<([f64; 3], [f64; 4])>,
    pub activity: &'static str,
    pub drill: &'a DrillOutput,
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

/// A pre-serialised message with the JSON Schema of `T`.
pub struct Pre<T> {
    raw: Vec<u8>,
    _t: PhantomData<fn() -> T>,
}

/// serde_json's (feature `raw_value`) marker for a struct whose one field is written verbatim:
/// the protocol of `serde_json::value::RawValue`'s `Serialize`. Used directly because
/// `RawValue::from_string` and `to_raw_value` re-parse the JSON to validate it, which would
/// cost as much as writing it; ours comes straight from serde_json's own serialiser. (Tested:
/// `pre_serialised_messages_are_written_verbatim`.)
const RAW_VALUE_TOKEN: &str = "$serde_json::private::RawValue";

impl<T> Serialize for Pre<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let raw = std::str::from_utf8(&self.raw).map_err(serde::ser::Error::custom)?;
        let mut st = s.serialize_struct(RAW_VALUE_TOKEN, 1)?;
        st.serialize_field(RAW_VALUE_TOKEN, raw)?;
        st.end()
    }
}

impl<T: JsonSchema> JsonSchema for Pre<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> std::borrow::Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        T::json_schema(generator)
    }
}

/// The channels, in a fixed order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Joints,
    Tcp,
    Controller,
    Paths,
    Switch,
    Orientation,
    Wrenches,
    Operator,
    Drill,
    Tf,
    Scene,
    Static,
}

impl Slot {
    const ALL: [Slot; 12] = [
        Slot::Joints,
        Slot::Tcp,
        Slot::Controller,
        Slot::Paths,
        Slot::Switch,
        Slot::Orientation,
        Slot::Wrenches,
        Slot::Operator,
        Slot::Drill,
        Slot::Tf,
        Slot::Scene,
        Slot::Static,
    ];
}

/// A second consumer of everything recorded, e.g. a live viewer: it is told every channel
/// once (topic, schema name, JSON Schema text exactly as in the MCAP) and then gets every
/// message as the JSON bytes written to the file, in file order, on the writer thread. It may
/// block (to pace a live view); the simulation then waits once the queue between the threads
/// is full (about 3 s of simulation ahead).
pub trait LiveSink: Send {
    /// Registers a channel; the returned id identifies it in [`LiveSink::message`].
    fn channel(&mut self, topic: &str, schema_name: &str, schema: &[u8]) -> usize;
    /// One message on channel `channel` at simulation time `t` [s].
    fn message(&mut self, channel: usize, t: f64, json: &[u8]);
}

/// What to record besides the file: precision, decimation, a live sink.
#[derive(Default)]
pub struct RecordOptions {
    pub precision: Precision,
    /// Record every n-th step (0 is taken as 1).
    pub every: u64,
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

/// One message of a batch: channel, time, JSON (the buffers are recycled between the threads
/// so that neither allocates per message, nor frees what the other allocated).
type Entry = (Slot, f64, Vec<u8>);

enum Item {
    Messages(Vec<Entry>, usize),
    Log {
        t: f64,
        level: LogLevel,
        name: &'static str,
        message: String,
    },
}

/// Static scene: the paths (sampled polylines) and the panels.
#[derive(Debug, Clone)]
pub struct Scene {
    pub path_names: Vec<String>,
    pub path_points: Vec<Vec<[f64; 3]>>,
    pub panels: Vec<PanelMsg>,
}

/// A recording in progress (see the module documentation).
pub struct Recording {
    tx: Option<SyncSender<Item>>,
    /// Emptied batches coming back from the writer.
    recycled: Receiver<Vec<Entry>>,
    /// The batch being filled and how many of its entries are in use.
    batch: Vec<Entry>,
    used: usize,
    thread: Option<JoinHandle<Result<u64, String>>>,
    path: PathBuf,
    precision: Precision,
    model: RobotModel<7>,
    data: Data<7>,
    steps: u64,
    every: u64,
    /// The static scene, serialised once, and when it is due again [s].
    static_json: Vec<u8>,
    next_static: f64,
}

/// Name of the URDF attachment (the output of `pathsnap urdf` for the run's robot and tool).
pub const URDF_ATTACHMENT: &str = "robot.urdf";

/// Batches in flight between the threads (the writer drains the queue on close, so nothing
/// simulated is lost), and messages per batch (about 50 ms of simulation).
const QUEUE: usize = 64;
const BATCH: usize = 500;
/// TF every 10th step (100 Hz at 1 ms), force arrows every 20th (50 Hz).
const TF_EVERY: u64 = 10;
const ARROWS_EVERY: u64 = 20;
/// The static scene (paths, panels, robot geometry) is republished every second of
/// simulation, so that any window of a recording (and a live viewer that connects late) has it.
const STATIC_EVERY_S: f64 = 1.0;

fn ser_into<T: Serialize>(buf: &mut Vec<u8>, msg: T, precision: Precision) -> Result<(), SimError> {
    buf.clear();
    serde_json::to_writer(
        &mut *buf,
        &Wire {
            msg,
            compact: precision == Precision::Compact,
        },
    )
    .map_err(|e| SimError::Record(format!("serialising a message: {e}")))
}

impl Recording {
    /// Creates the MCAP file and starts the writer thread; writes `/setup`, the robot's URDF
    /// (attachment `robot.urdf` and metadata `robot`) and prepares the static scene.
    pub fn start(
        path: &Path,
        model: RobotModel<7>,
        setup: SetupMsg,
        scene: Scene,
        script: Option<(&str, &str)>,
        options: RecordOptions,
    ) -> Result<Self, SimError> {
        let RecordOptions { precision, every, live } = options;
        let every = every.max(1);
        if every > 1000 {
            return Err(SimError::invalid("record_every", every, "1 ..= 1000 steps"));
        }
        let mut rec =
            Recorder::create(path, RecorderOptions::default()).map_err(|e| SimError::Record(e.to_string()))?;
        let err = |e: pathsnap_recorder::Error| SimError::Record(e.to_string());
        rec.metadata(
            "scenario",
            [
                ("name", setup.scenario.clone()),
                ("seed", setup.seed.to_string()),
                ("version", env!("CARGO_PKG_VERSION").to_string()),
            ],
        )
        .map_err(err)?;
        let urdf = iiwa14_urdf(&model);
        rec.metadata(
            "robot",
            [
                ("name", model.name().to_string()),
                ("tool", model.tool().name.clone()),
                ("urdf_attachment", URDF_ATTACHMENT.to_string()),
                ("root_frame", frames::WORLD.to_string()),
                ("tcp_frame", frames::TCP.to_string()),
            ],
        )
        .map_err(err)?;
        if let Some((name, text)) = script {
            rec.attach(0.0, name, "text/plain", text.as_bytes()).map_err(err)?;
        }
        rec.attach(0.0, URDF_ATTACHMENT, "application/xml", urdf.as_bytes())
            .map_err(err)?;
        let data = Data::new(&model);
        let mut static_json = Vec::new();
        ser_into(&mut static_json, static_scene(&model, &scene), precision)?;
        let mut writer = Writer::new(rec, live).map_err(err)?;
        writer.setup(&setup).map_err(err)?;
        let (tx, rx) = sync_channel(QUEUE);
        let (back_tx, back_rx) = sync_channel(QUEUE + 2);
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer.run(rx, back_tx))
            .map_err(|e| SimError::Record(format!("starting the writer thread: {e}")))?;
        Ok(Self {
            tx: Some(tx),
            recycled: back_rx,
            batch: Vec::with_capacity(BATCH + 16),
            used: 0,
            thread: Some(thread),
            path: path.to_path_buf(),
            precision,
            model,
            data,
            steps: 0,
            every,
            static_json,
            next_static: 0.0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn push<T: Serialize>(&mut self, slot: Slot, t: f64, msg: T) -> Result<(), SimError> {
        if self.used == self.batch.len() {
            self.batch.push((slot, t, Vec::with_capacity(1024)));
        }
        let e = &mut self.batch[self.used];
        (e.0, e.1) = (slot, t);
        ser_into(&mut e.2, msg, self.precision)?;
        self.used += 1;
        Ok(())
    }

    fn push_raw(&mut self, slot: Slot, t: f64, raw: &[u8]) {
        if self.used == self.batch.len() {
            self.batch.push((slot, t, Vec::with_capacity(raw.len())));
        }
        let e = &mut self.batch[self.used];
        (e.0, e.1) = (slot, t);
        e.2.clear();
        e.2.extend_from_slice(raw);
        self.used += 1;
    }

    fn send_batch(&mut self) -> Result<(), SimError> {
        if self.used == 0 {
            return Ok(());
        }
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH + 16));
        let batch = std::mem::replace(&mut self.batch, next);
        let used = std::mem::replace(&mut self.used, 0);
        self.send(Item::Messages(batch, used))
    }

    /// Records one step.
    pub fn step(&mut self, v: &StepView) -> Result<(), SimError> {
        let k = self.steps;
        self.steps += 1;
        if k % self.every != 0 {
            return Ok(());
        }
        if v.t >= self.next_static - 1e-9 {
            let raw = std::mem::take(&mut self.static_json);
            self.push_raw(Slot::Static, v.t, &raw);
            self.static_json = raw;
            self.next_static += STATIC_EVERY_S;
        }
        self.step_messages(v)?;
        if k % TF_EVERY == 0 {
            let tf = self.tf(v);
            self.push(Slot::Tf, v.t, tf)?;
        }
        if k % ARROWS_EVERY == 0 {
            self.push(Slot::Scene, v.t, arrows(v))?;
        }
        if self.used >= BATCH {
            self.send_batch()?;
        }
        Ok(())
    }

    /// Queues a `/log` message.
    pub fn log(&mut self, t: f64, level: LogLevel, name: &'static str, message: String) -> Result<(), SimError> {
        // Keep the order: the steps before the event first.
        self.send_batch()?;
        self.send(Item::Log {
            t,
            level,
            name,
            message,
        })
    }

    fn send(&mut self, item: Item) -> Result<(), SimError> {
        let Some(tx) = &self.tx else {
            return Err(SimError::Record("the recording is finished".into()));
        };
        if tx.send(item).is_err() {
            // The writer stopped: report its error.
            return Err(SimError::Record(
                self.join().err().unwrap_or_else(|| "writer stopped".into()),
            ));
        }
        Ok(())
    }

    fn join(&mut self) -> Result<u64, String> {
        if self.used > 0 {
            if let Some(tx) = &self.tx {
                let batch = std::mem::take(&mut self.batch);
                let used = std::mem::replace(&mut self.used, 0);
                // A closed writer reports its error below.
                let _ = tx.send(Item::Messages(batch, used));
            }
        }
        self.tx = None;
        match self.thread.take() {
            None => Ok(0),
            Some(h) => match h.join() {
                Ok(r) => r,
                Err(_) => Err("the writer thread panicked".into()),
            },
        }
    }

    /// Sends what is queued, waits for the writer to finish the file; returns the message count.
    pub fn finish(mut self) -> Result<u64, SimError> {
        self.join().map_err(SimError::Record)
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        if let Err(e) = self.join() {
            log::error!("MCAP recording {}: {e}", self.path.display());
        }
    }
}

struct Channels {
    joints: Channel<Pre<JointsMsg>>,
    tcp: Channel<Pre<TcpMsg>>,
    controller: Channel<Pre<ControllerMsg>>,
    paths: Channel<Pre<PathsMsg>>,
    switch: Channel<Pre<SwitchMsg>>,
    orientation: Channel<Pre<OrientationSnapMsg>>,
    wrenches: Channel<Pre<WrenchesMsg>>,
    operator: Channel<Pre<OperatorMsg>>,
    drill: Channel<Pre<DrillMsg>>,
    tf: Channel<Pre<FrameTransforms>>,
    scene: Channel<Pre<SceneUpdate>>,
    scene_static: Channel<Pre<SceneUpdate>>,
    setup: Channel<SetupMsg>,
    log: Channel<Log>,
}

/// The live sink and its ids of the channels (in [`Slot::ALL`] order, then `/setup`, `/log`).
struct Live {
    sink: Box<dyn LiveSink>,
    ids: [usize; Slot::ALL.len()],
    setup: usize,
    log: usize,
}

struct Writer {
    rec: Recorder,
    ch: Channels,
    live: Option<Live>,
    buf: Vec<u8>,
}

fn fx_quat(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion::new(q.i, q.j, q.k, q.w)
}

fn fx_vec(v: &Vector3<f64>) -> FxVector3 {
    FxVector3::new(v.x, v.y, v.z)
}

/// The snake_case name of a controller mode.
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::GravityCompensation => "gravity_compensation",
        Mode::PathFollowing { .. } => "path_following",
        Mode::SnapIn => "snap_in",
        Mode::OrientationSnap => "orientation_snap",
        Mode::PathSwitch => "path_switch",
    }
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

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn arr6(v: &Vector6<f64>) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

impl Recording {
    fn step_messages(&mut self, v: &StepView) -> Result<(), SimError> {
        let t = v.t;
        let s = v.signals;
        let o = v.out;
        self.push(
            Slot::Joints,
            t,
            JointsMsg {
                t,
                q: o.q.into(),
                dq: o.qd.into(),
                tau_cmd: v.tau_cmd,
                tau_applied: v.tau_applied,
                tau_ext: o.tau_ext.into(),
                tau_n: if s.tau_n.len() == 7 {
                    std::array::from_fn(|i| s.tau_n[i])
                } else {
                    [0.0; 7]
                },
                in_end_stop: v.in_end_stop,
                torque_saturated: v.torque_saturated,
            },
        )?;
        let q_tcp = quat_from_matrix(&o.tcp_rot);
        self.push(
            Slot::Tcp,
            t,
            TcpMsg {
                t,
                pos: arr3(&o.tcp_pos),
                quat: pathsnap_control::rotation::quat_to_wxyz(&q_tcp),
                twist: arr6(&o.tcp_twist),
            },
        )?;
        self.push(
            Slot::Controller,
            t,
            ControllerMsg {
                t,
                mode: mode_name(v.mode).into(),
                active: s.active,
                mu_t: s.mu_t,
                mu_r: s.mu_r,
                mu: s.mu,
                nu_t: s.nu_t,
                nu_r: s.nu_r,
                v: s.v,
                manipulability: s.manipulability,
                lambda_sq: s.lambda_sq,
                in_transition: s.in_transition,
                transition_progress: s.transition_progress,
                kappa_pos: s.kappa_pos,
                kappa_quat: s.kappa_quat,
            },
        )?;
        let ps = &s.paths;
        self.push(
            Slot::Paths,
            t,
            PathsMsg {
                t,
                theta: ps.iter().map(|p| p.theta).collect(),
                xi: ps.iter().map(|p| p.xi).collect(),
                xi_dot: ps.iter().map(|p| p.xi_dot).collect(),
                // A fixed orientation has no distance: -1.
                d_t: ps
                    .iter()
                    .map(|p| if p.d_t.is_finite() { p.d_t } else { -1.0 })
                    .collect(),
                d_r: ps.iter().map(|p| p.d_r).collect(),
                mu_t: ps.iter().map(|p| p.mu_t).collect(),
                mu_r: ps.iter().map(|p| p.mu_r).collect(),
                mu: ps.iter().map(|p| p.mu).collect(),
                attraction_t: ps.iter().map(|p| p.attraction_t).collect(),
                beyond_end: ps.iter().map(|p| p.beyond_end).collect(),
            },
        )?;
        self.push(
            Slot::Switch,
            t,
            SwitchMsg {
                t,
                beliefs: s.beliefs.clone(),
                belief_rates: s.belief_rates.clone(),
                candidate: s.candidate.clone(),
                // Not a candidate: 0 (see `candidate`), so the message stays valid JSON.
                candidate_theta: s
                    .candidate_theta
                    .iter()
                    .map(|x| if x.is_finite() { *x } else { 0.0 })
                    .collect(),
                switching_force: s.switching_force.clone(),
                force_mismatch: s.force_mismatch.clone(),
                f_est: s.f_est,
                f_est_valid: s.f_est_valid,
                event_count: s.event_count,
            },
        )?;
        if v.mode == Mode::OrientationSnap {
            self.push(
                Slot::Orientation,
                t,
                OrientationSnapMsg {
                    t,
                    mu_r: s.orientation_mu_r.clone(),
                    d_r: s.orientation_d_r.clone(),
                    active: s.active,
                },
            )?;
        }
        let op = arr6(&v.operator.total);
        let dr = arr6(&v.drill.wrench);
        self.push(
            Slot::Wrenches,
            t,
            WrenchesMsg {
                t,
                operator: op,
                drill: dr,
                total: std::array::from_fn(|i| op[i] + dr[i]),
                estimated: s.f_est,
                measured: s.f_ext,
            },
        )?;
        let (grip_pos, grip_quat) = v.grip.unwrap_or(([0.0; 3], [1.0, 0.0, 0.0, 0.0]));
        self.push(
            Slot::Operator,
            t,
            OperatorMsg {
                t,
                holding: v.holding,
                grip_pos,
                grip_quat,
                activity: v.activity.into(),
            },
        )?;
        let ds = &v.drill.state;
        self.push(
            Slot::Drill,
            t,
            DrillMsg {
                t,
                spindle_on: v.spindle_on,
                phase: phase_name(ds.phase).into(),
                panel: ds.panel,
                hole_depth: ds.hole_depth,
                thrust: ds.thrust,
                torque: ds.torque,
                feed_rate: ds.feed_rate,
            },
        )
    }

    /// The frames of the URDF as a tree: `world` -> `iiwa_link_0` -> ... -> `iiwa_link_7` ->
    /// `iiwa_link_ee` (-> `tool`) -> `tcp`, each relative to its parent (the joint transforms
    /// at the measured q), so a URDF loaded beside the recording attaches to the same frames.
    fn tf(&mut self, v: &StepView) -> FrameTransforms {
        forward_kinematics(&self.model, &mut self.data, &v.out.q);
        let ts = Timestamp::from_secs(v.t);
        let d = &self.data;
        let frame = |parent: &str, child: &str, pos: &Vector3<f64>, rot: &Matrix3<f64>| FrameTransform {
            timestamp: ts,
            parent_frame_id: parent.into(),
            child_frame_id: child.into(),
            translation: fx_vec(pos),
            rotation: fx_quat(&quat_from_matrix(rot)),
        };
        let mut transforms = Vec::with_capacity(12);
        transforms.push(frame(
            frames::WORLD,
            frames::LINKS[0],
            &Vector3::zeros(),
            &Matrix3::identity(),
        ));
        let (mut r_prev, mut p_prev) = (Matrix3::identity(), Vector3::zeros());
        for i in 0..7 {
            let (r, p) = (d.link_rot[i], d.link_pos[i]);
            let rel_r = r_prev.transpose() * r;
            let rel_p = r_prev.transpose() * (p - p_prev);
            transforms.push(frame(frames::LINKS[i], frames::LINKS[i + 1], &rel_p, &rel_r));
            (r_prev, p_prev) = (r, p);
        }
        let id = Matrix3::identity();
        transforms.push(frame(
            frames::LINKS[7],
            frames::FLANGE,
            &self.model.flange_in_last_link(),
            &id,
        ));
        let tool = self.model.tool();
        let tcp_parent = if has_tool_link(&self.model) {
            transforms.push(frame(frames::FLANGE, frames::TOOL, &Vector3::zeros(), &id));
            frames::TOOL
        } else {
            frames::FLANGE
        };
        transforms.push(frame(
            tcp_parent,
            frames::TCP,
            &tool.flange_tcp_pos,
            &tool.flange_tcp_rot,
        ));
        FrameTransforms { transforms }
    }
}

/// Whether the URDF has a `tool` link (as [`iiwa14_urdf`] decides).
fn has_tool_link(model: &RobotModel<7>) -> bool {
    let t = model.tool();
    !(t.name == "none" && t.inertia.is_none())
}

fn fx_color(c: [f64; 4]) -> Color {
    Color::rgba(c[0], c[1], c[2], c[3])
}

/// The static scene: the paths (line strips) and panels (boxes) in `world`, and the robot's
/// visual primitives of [`iiwa14_visuals`], each entity locked to its link's frame.
fn static_scene(model: &RobotModel<7>, scene: &Scene) -> SceneUpdate {
    let ts = Timestamp::from_secs(0.0);
    let palette = [
        Color::rgb(0.85, 0.2, 0.2),
        Color::rgb(0.2, 0.6, 0.2),
        Color::rgb(0.2, 0.35, 0.85),
        Color::rgb(0.8, 0.6, 0.1),
        Color::rgb(0.6, 0.2, 0.7),
    ];
    let mut entities = Vec::new();
    for (i, (name, pts)) in scene.path_names.iter().zip(&scene.path_points).enumerate() {
        let points = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        entities.push(SceneEntity {
            timestamp: ts,
            frame_id: frames::WORLD.into(),
            id: format!("path/{name}"),
            lines: vec![LinePrimitive::strip(points, 0.003, palette[i % palette.len()])],
            ..SceneEntity::default()
        });
    }
    for (i, p) in scene.panels.iter().enumerate() {
        let n = Vector3::from(p.normal);
        let u = Vector3::from(p.u_axis);
        let v = n.cross(&u);
        let rot = quat_from_matrix(&Matrix3::from_columns(&[u, v, n]));
        // The box's centre is half a thickness behind the front surface.
        let c = Vector3::from(p.center) - 0.5 * p.thickness * n;
        entities.push(SceneEntity {
            timestamp: ts,
            frame_id: frames::WORLD.into(),
            id: format!("panel/{}", i + 1),
            cubes: vec![CubePrimitive {
                pose: Pose::new(fx_vec(&c), fx_quat(&rot)),
                size: FxVector3::new(p.size[0], p.size[1], p.thickness),
                color: Color::rgba(0.82, 0.68, 0.45, 0.8),
            }],
            ..SceneEntity::default()
        });
    }
    for link in iiwa14_visuals(model) {
        let mut e = SceneEntity {
            timestamp: ts,
            frame_id: link.frame.into(),
            id: format!("robot/{}", link.frame),
            frame_locked: true,
            ..SceneEntity::default()
        };
        for sh in &link.shapes {
            let pose = Pose::new(
                fx_vec(&sh.position),
                fx_quat(&UnitQuaternion::from_rotation_matrix(&sh.rotation)),
            );
            let color = fx_color(sh.color);
            match sh.geometry {
                Geometry::Box { size } => e.cubes.push(CubePrimitive {
                    pose,
                    size: FxVector3::new(size[0], size[1], size[2]),
                    color,
                }),
                Geometry::Cylinder { radius, length } => e.cylinders.push(CylinderPrimitive {
                    pose,
                    size: FxVector3::new(2.0 * radius, 2.0 * radius, length),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color,
                }),
                Geometry::Sphere { radius } => e.spheres.push(SpherePrimitive {
                    pose,
                    size: FxVector3::new(2.0 * radius, 2.0 * radius, 2.0 * radius),
                    color,
                }),
            }
        }
        entities.push(e);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// Force arrows at the TCP: operator (blue), drill (brown), estimated (green); 1 cm per 2 N,
/// ending at the TCP and pointing along the force.
fn arrows(v: &StepView) -> SceneUpdate {
    let ts = Timestamp::from_secs(v.t);
    let tip = v.out.tcp_pos;
    let arrow = |f: Vector3<f64>, color: Color| -> Option<ArrowPrimitive> {
        let n = f.norm();
        if n < 0.5 {
            return None;
        }
        let len = 0.005 * n;
        let dir = f / n;
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &dir)
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
        Some(ArrowPrimitive {
            pose: Pose::new(fx_vec(&(tip - dir * len)), fx_quat(&rot)),
            shaft_length: 0.8 * len,
            shaft_diameter: 0.004,
            head_length: 0.2 * len,
            head_diameter: 0.01,
            color,
        })
    };
    let v3 = |w: &[f64]| Vector3::new(w[0], w[1], w[2]);
    let entities = [
        (
            "force/operator",
            v3(v.operator.total.as_slice()),
            Color::rgb(0.1, 0.4, 0.9),
        ),
        ("force/drill", v3(v.drill.wrench.as_slice()), Color::rgb(0.6, 0.35, 0.1)),
        ("force/estimated", v3(&v.signals.f_est), Color::rgb(0.1, 0.75, 0.2)),
    ]
    .into_iter()
    .map(|(id, f, color)| SceneEntity {
        timestamp: ts,
        frame_id: frames::WORLD.into(),
        id: id.into(),
        lifetime: Duration::from_secs(0.0),
        arrows: arrow(f, color).into_iter().collect(),
        ..SceneEntity::default()
    })
    .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

impl Writer {
    fn new(mut rec: Recorder, sink: Option<Box<dyn LiveSink>>) -> pathsnap_recorder::Result<Self> {
        let ch = Channels {
            setup: rec.channel(topics::SETUP)?,
            joints: rec.channel(topics::JOINTS)?,
            tcp: rec.channel(topics::TCP)?,
            controller: rec.channel(topics::CONTROLLER)?,
            paths: rec.channel(topics::PATHS)?,
            switch: rec.channel(topics::SWITCH)?,
            orientation: rec.channel(topics::ORIENTATION_SNAP)?,
            wrenches: rec.channel(topics::WRENCHES)?,
            operator: rec.channel(topics::OPERATOR)?,
            drill: rec.channel(topics::DRILL)?,
            tf: rec.channel(topics::TF)?,
            scene: rec.channel(topics::SCENE)?,
            scene_static: rec.channel(topics::SCENE_STATIC)?,
            log: rec.channel(pathsnap_recorder::LOG_TOPIC)?,
        };
        let live = sink.map(|mut sink| {
            let mut reg = |info: Option<(&str, &str, &[u8])>| match info {
                Some((topic, name, schema)) => sink.channel(topic, name, schema),
                None => usize::MAX,
            };
            let ids = Slot::ALL.map(|slot| match slot {
                Slot::Joints => reg(rec.channel_info(&ch.joints)),
                Slot::Tcp => reg(rec.channel_info(&ch.tcp)),
                Slot::Controller => reg(rec.channel_info(&ch.controller)),
                Slot::Paths => reg(rec.channel_info(&ch.paths)),
                Slot::Switch => reg(rec.channel_info(&ch.switch)),
                Slot::Orientation => reg(rec.channel_info(&ch.orientation)),
                Slot::Wrenches => reg(rec.channel_info(&ch.wrenches)),
                Slot::Operator => reg(rec.channel_info(&ch.operator)),
                Slot::Drill => reg(rec.channel_info(&ch.drill)),
                Slot::Tf => reg(rec.channel_info(&ch.tf)),
                Slot::Scene => reg(rec.channel_info(&ch.scene)),
                Slot::Static => reg(rec.channel_info(&ch.scene_static)),
            });
            let setup = reg(rec.channel_info(&ch.setup));
            let log = reg(rec.channel_info(&ch.log));
            Live { sink, ids, setup, log }
        });
        Ok(Self {
            rec,
            ch,
            live,
            buf: Vec::new(),
        })
    }

    fn setup(&mut self, setup: &SetupMsg) -> pathsnap_recorder::Result<()> {
        self.rec.write(&self.ch.setup, 0.0, setup)?;
        if let Some(live) = &mut self.live {
            if let Ok(json) = serde_json::to_vec(setup) {
                live.sink.message(live.setup, 0.0, &json);
            }
        }
        self.rec.flush()
    }

    fn run(mut self, rx: Receiver<Item>, back: SyncSender<Vec<Entry>>) -> Result<u64, String> {
        let result = (|| -> pathsnap_recorder::Result<()> {
            while let Ok(item) = rx.recv() {
                match item {
                    Item::Messages(mut batch, used) => {
                        for e in &mut batch[..used] {
                            let raw = std::mem::take(&mut e.2);
                            e.2 = self.write(e.0, e.1, raw)?;
                        }
                        // Back to the simulation thread for reuse (dropped if it has enough).
                        let _ = back.try_send(batch);
                    }
                    Item::Log {
                        t,
                        level,
                        name,
                        message,
                    } => {
                        self.rec.log(t, level, name, &message)?;
                        if let Some(live) = &mut self.live {
                            let log = Log {
                                timestamp: Timestamp::from_nanos(
                                    pathsnap_recorder::seconds_to_nanos(t).unwrap_or_default(),
                                ),
                                level,
                                message,
                                name: name.into(),
                                file: String::new(),
                                line: 0,
                            };
                            self.buf.clear();
                            if serde_json::to_writer(&mut self.buf, &log).is_ok() {
                                live.sink.message(live.log, t, &self.buf);
                            }
                        }
                    }
                }
            }
            Ok(())
        })();
        // Finish whatever happened (the recorder also finishes on drop).
        let fin = self.rec.finish();
        result.map_err(|e| e.to_string())?;
        fin.map_err(|e| e.to_string())?;
        Ok(self.rec.message_count())
    }

    /// Writes one message (and hands it to the live sink); returns its buffer for reuse.
    fn write(&mut self, slot: Slot, t: f64, raw: Vec<u8>) -> pathsnap_recorder::Result<Vec<u8>> {
        macro_rules! put {
            ($ch:ident) => {{
                let pre = Pre { raw, _t: PhantomData };
                self.rec.write(&self.ch.$ch, t, &pre)?;
                pre.raw
            }};
        }
        let raw = match slot {
            Slot::Joints => put!(joints),
            Slot::Tcp => put!(tcp),
            Slot::Controller => put!(controller),
            Slot::Paths => put!(paths),
            Slot::Switch => put!(switch),
            Slot::Orientation => put!(orientation),
            Slot::Wrenches => put!(wrenches),
            Slot::Operator => put!(operator),
            Slot::Drill => put!(drill),
            Slot::Tf => put!(tf),
            Slot::Scene => put!(scene),
            Slot::Static => put!(scene_static),
        };
        if let Some(live) = &mut self.live {
            live.sink.message(live.ids[slot as usize], t, &raw);
        }
        Ok(raw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pre_serialised_messages_are_written_verbatim() {
        let mut raw = Vec::new();
        ser_into(
            &mut raw,
            TcpMsg {
                t: 0.5,
                pos: [0.1, 0.2, 0.3],
                quat: [1.0, 0.0, 0.0, 0.0],
                twist: [0.0; 6],
            },
            Precision::Compact,
        )
        .unwrap();
        let pre: Pre<TcpMsg> = Pre {
            raw: raw.clone(),
            _t: PhantomData,
        };
        assert_eq!(serde_json::to_vec(&pre).unwrap(), raw);
        assert_eq!(
            String::from_utf8(raw).unwrap(),
            r#"{"t":0.5,"pos":[0.1,0.2,0.3],"quat":[1.0,0.0,0.0,0.0],"twist":[0.0,0.0,0.0,0.0,0.0,0.0]}"#
        );
        // The recorder registers the message type's own schema.
        assert_eq!(Pre::<TcpMsg>::schema_name(), TcpMsg::schema_name());
    }
}
