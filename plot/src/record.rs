//! Reading a recording: mirrors of the JSON messages of `pathsnap_sim::messages` (only the
//! fields the figures use) and a column store filled by a streaming MCAP reader.
//!
//! The mirrors are deliberately local instead of a dependency on `pathsnap-sim`: the plotter
//! must read recordings of older and newer simulator versions (fields are only ever added,
//! never renamed), must not be broken by work in progress on the simulator, and must not pull
//! the whole control stack into its build. Every field is `#[serde(default)]`, so a message
//! that lacks a field still decodes (the value is NaN, i.e. unknown), and numbers may be JSON
//! `null` (how `serde_json` writes a non-finite float).

use std::collections::HashMap;

use serde::{Deserialize, Deserializer};

use crate::PlotError;

use pathsnap_recorder::topics;

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A number that may be `null` (NaN) or missing (NaN).
#[derive(Debug, Clone, Copy)]
struct Num(f64);

impl Default for Num {
    fn default() -> Self {
        Num(f64::NAN)
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Option::<f64>::deserialize(d).map(|v| Num(v.unwrap_or(f64::NAN)))
    }
}

fn arr<const N: usize>(a: [Num; N]) -> [f64; N] {
    a.map(|n| n.0)
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct TcpMsg {
    pos: [Num; 3],
    quat: [Num; 4],
    twist: [Num; 6],
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct ControllerMsg {
    mode: String,
    active: Option<usize>,
    mu_r: Num,
    mu: Num,
    nu_r: Num,
    in_transition: bool,
    kappa_pos: [Num; 3],
    kappa_quat: [Num; 4],
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct PathsMsg {
    xi: Vec<[Num; 3]>,
    xi_dot: Vec<[Num; 3]>,
    d_t: Vec<Num>,
    d_r: Vec<Num>,
    mu: Vec<Num>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct SwitchMsg {
    beliefs: Vec<Num>,
    f_est: [Num; 6],
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct OrientationSnapMsg {
    mu_r: Vec<Num>,
    d_r: Vec<Num>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct WrenchesMsg {
    operator: [Num; 6],
    drill: [Num; 6],
    total: [Num; 6],
    estimated: [Num; 6],
    measured: [Num; 6],
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct DrillMsg {
    phase: String,
    hole_depth: Num,
    thrust: Num,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct SetupMsg {
    scenario: String,
    path_names: Vec<String>,
    path_points: Vec<Vec<[Num; 3]>>,
    panels: Vec<PanelMsg>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct PanelMsg {
    center: [Num; 3],
    normal: [Num; 3],
    u_axis: [Num; 3],
    size: [Num; 2],
}

/// The controller mode of `/controller/state`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Mode {
    GravityCompensation,
    PathFollowing,
    SnapIn,
    OrientationSnap,
    PathSwitch,
    Other,
}

impl Mode {
    fn parse(s: &str) -> Self {
        match s {
            "gravity_compensation" => Mode::GravityCompensation,
            "path_following" => Mode::PathFollowing,
            "snap_in" => Mode::SnapIn,
            "orientation_snap" => Mode::OrientationSnap,
            "path_switch" => Mode::PathSwitch,
            _ => Mode::Other,
        }
    }

    pub(crate) fn as_str(self) -> &'static str {
        match self {
            Mode::GravityCompensation => "gravity_compensation",
            Mode::PathFollowing => "path_following",
            Mode::SnapIn => "snap_in",
            Mode::OrientationSnap => "orientation_snap",
            Mode::PathSwitch => "path_switch",
            Mode::Other => "other",
        }
    }

    pub(crate) fn title(self) -> &'static str {
        match self {
            Mode::GravityCompensation => "Gravity compensation",
            Mode::PathFollowing => "Path following",
            Mode::SnapIn => "Path Snap-In",
            Mode::OrientationSnap => "Orientation Snap (teach-in)",
            Mode::PathSwitch => "Path Switch",
            Mode::Other => "Run",
        }
    }
}

/// The phase of the drill (`/drill` phase).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DrillPhase {
    Free,
    Contact,
    Drilling,
    Breakthrough,
    Retracting,
    Unknown,
}

impl DrillPhase {
    fn parse(s: &str) -> Self {
        match s {
            "free" => DrillPhase::Free,
            "contact" => DrillPhase::Contact,
            "drilling" => DrillPhase::Drilling,
            "breakthrough" => DrillPhase::Breakthrough,
            "retracting" => DrillPhase::Retracting,
            _ => DrillPhase::Unknown,
        }
    }
}

/// Columns of one per-path (or per-orientation) signal, aligned with the channel's times;
/// entries a message did not have are NaN.
#[derive(Debug, Default)]
pub(crate) struct Columns {
    pub cols: Vec<Vec<f64>>,
}

impl Columns {
    /// Appends row `row` (the channel's `row`-th message) from `values`.
    fn push(&mut self, row: usize, values: impl ExactSizeIterator<Item = f64>) {
        let n = values.len();
        while self.cols.len() < n {
            self.cols.push(vec![f64::NAN; row]);
        }
        for (col, v) in self.cols.iter_mut().zip(values) {
            col.push(v);
        }
        for col in self.cols.iter_mut().skip(n) {
            col.push(f64::NAN);
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.cols.len()
    }
}

#[derive(Debug, Default)]
pub(crate) struct TcpData {
    pub t: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
    pub quat: Vec<[f64; 4]>,
    pub twist: Vec<[f64; 6]>,
}

#[derive(Debug, Default)]
pub(crate) struct ControllerData {
    pub t: Vec<f64>,
    pub mode: Vec<Mode>,
    pub active: Vec<Option<usize>>,
    pub mu: Vec<f64>,
    pub mu_r: Vec<f64>,
    pub nu_r: Vec<f64>,
    pub in_transition: Vec<bool>,
    pub kappa_pos: Vec<[f64; 3]>,
    pub kappa_quat: Vec<[f64; 4]>,
}

#[derive(Debug, Default)]
pub(crate) struct PathsData {
    pub t: Vec<f64>,
    /// `xi[k]` is `[xi_par, xi_perp, xi_bin]` of path `k`, as three columns `3k..3k+3`.
    pub xi: Columns,
    pub xi_dot: Columns,
    pub d_t: Columns,
    pub d_r: Columns,
    pub mu: Columns,
}

impl PathsData {
    pub(crate) fn n_paths(&self) -> usize {
        (self.xi.len() / 3).max(self.mu.len()).max(self.d_t.len())
    }

    /// Column `c` (0 = par, 1 = perp, 2 = bin) of path `k`'s `xi`, if recorded.
    pub(crate) fn xi(&self, k: usize, c: usize) -> Option<&[f64]> {
        self.xi.cols.get(3 * k + c).map(Vec::as_slice)
    }

    pub(crate) fn xi_dot(&self, k: usize, c: usize) -> Option<&[f64]> {
        self.xi_dot.cols.get(3 * k + c).map(Vec::as_slice)
    }
}

#[derive(Debug, Default)]
pub(crate) struct SwitchData {
    pub t: Vec<f64>,
    pub beliefs: Columns,
    pub f_est: Vec<[f64; 6]>,
}

#[derive(Debug, Default)]
pub(crate) struct OrientationSnapData {
    pub t: Vec<f64>,
    pub mu_r: Columns,
    pub d_r: Columns,
}

#[derive(Debug, Default)]
pub(crate) struct WrenchData {
    pub t: Vec<f64>,
    pub operator: Vec<[f64; 6]>,
    pub drill: Vec<[f64; 6]>,
    pub total: Vec<[f64; 6]>,
    pub estimated: Vec<[f64; 6]>,
    pub measured: Vec<[f64; 6]>,
}

#[derive(Debug, Default)]
pub(crate) struct DrillData {
    pub t: Vec<f64>,
    pub phase: Vec<DrillPhase>,
    pub hole_depth: Vec<f64>,
    pub thrust: Vec<f64>,
}

#[derive(Debug, Clone)]
pub(crate) struct Panel {
    pub center: [f64; 3],
    pub normal: [f64; 3],
    pub u_axis: [f64; 3],
    pub size: [f64; 2],
}

impl Panel {
    /// The four corners of the panel's front surface.
    pub(crate) fn corners(&self) -> Option<[[f64; 3]; 4]> {
        let n = normalize(self.normal)?;
        // Make u orthogonal to n (the recorded u_axis should already be).
        let u0 = self.u_axis;
        let un = dot(u0, n);
        let u = normalize([u0[0] - un * n[0], u0[1] - un * n[1], u0[2] - un * n[2]])?;
        let v = cross(n, u);
        let (a, b) = (self.size[0] / 2.0, self.size[1] / 2.0);
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        let c = self.center;
        let p = |s: f64, r: f64| [0, 1, 2].map(|i| c[i] + s * a * u[i] + r * b * v[i]);
        Some([p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)])
    }
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm3(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm3(a);
    (n.is_finite() && n > 1e-12).then(|| a.map(|x| x / n))
}

#[derive(Debug, Default, Clone)]
pub(crate) struct Setup {
    pub scenario: String,
    pub path_names: Vec<String>,
    pub path_points: Vec<Vec<[f64; 3]>>,
    pub panels: Vec<Panel>,
}

/// A decoding problem on one topic: how many messages failed, and the first error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeErrors {
    /// The topic.
    pub topic: String,
    /// Messages on it that could not be decoded (they are left out).
    pub count: usize,
    /// The first error.
    pub first: String,
}

/// Everything the figures need from one recording.
#[derive(Debug, Default)]
pub(crate) struct Recording {
    pub tcp: TcpData,
    pub controller: ControllerData,
    pub paths: PathsData,
    pub switch: SwitchData,
    pub orientation_snap: OrientationSnapData,
    pub wrenches: WrenchData,
    pub drill: DrillData,
    pub setup: Option<Setup>,
    /// Messages read (on all topics, including those the plotter ignores).
    pub messages: usize,
    /// Why reading stopped before the end of a complete file, if it did.
    pub truncated: Option<String>,
    pub decode_errors: Vec<DecodeErrors>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Topic {
    Tcp,
    Controller,
    Paths,
    Switch,
    OrientationSnap,
    Wrenches,
    Drill,
    Setup,
    Ignored,
}

impl Topic {
    fn of(name: &str) -> Self {
        match name {
            topics::TCP => Topic::Tcp,
            topics::CONTROLLER => Topic::Controller,
            topics::PATHS => Topic::Paths,
            topics::SWITCH => Topic::Switch,
            topics::ORIENTATION_SNAP => Topic::OrientationSnap,
            topics::WRENCHES => Topic::Wrenches,
            topics::DRILL => Topic::Drill,
            topics::SETUP => Topic::Setup,
            _ => Topic::Ignored,
        }
    }
}

fn nums(v: &[Num]) -> impl ExactSizeIterator<Item = f64> + '_ {
    v.iter().map(|n| n.0)
}

impl Recording {
    /// Reads the recording at `path` (see [`Recording::from_bytes`]).
    pub(crate) fn read(path: &std::path::Path) -> Result<Self, PlotError> {
        let bytes = std::fs::read(path).map_err(|source| PlotError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes).map_err(|reason| match reason {
            FromBytesError::NotMcap => PlotError::NotMcap {
                path: path.to_path_buf(),
            },
            FromBytesError::NoMessages(reason) => PlotError::NoMessages {
                path: path.to_path_buf(),
                reason,
            },
        })
    }

    /// Reads every message that is valid. A finished file (with its summary) is read chunk by
    /// chunk through the chunk index, skipping chunks that are damaged (CRC mismatch,
    /// undecodable compression) and reporting them; a file without a summary (a killed run,
    /// or a copy cut short) is read in file order with a streaming reader up to its first
    /// broken record. Either way [`Recording::truncated`] says where and why the data ends.
    pub(crate) fn from_bytes(bytes: &[u8]) -> Result<Self, FromBytesError> {
        if !bytes.starts_with(MCAP_MAGIC) {
            return Err(FromBytesError::NotMcap);
        }
        let mut rec = Recording::default();
        let mut errors: HashMap<Topic, (String, usize, String)> = HashMap::new();
        let mut topic_of: HashMap<u16, Topic> = HashMap::new();
        let mut last_t: Option<f64> = None;
        let mut ingest = |rec: &mut Recording, msg: mcap::Message<'_>| {
            rec.messages += 1;
            let channel = &msg.channel;
            let topic = *topic_of.entry(channel.id).or_insert_with(|| {
                if channel.message_encoding == "json" {
                    Topic::of(&channel.topic)
                } else {
                    Topic::Ignored
                }
            });
            let t = msg.log_time as f64 * 1e-9;
            last_t = Some(last_t.map_or(t, |l: f64| l.max(t)));
            if topic == Topic::Ignored {
                return;
            }
            if let Err(e) = rec.push(topic, t, &msg.data) {
                let entry = errors
                    .entry(topic)
                    .or_insert_with(|| (channel.topic.clone(), 0, e.to_string()));
                entry.1 += 1;
            }
        };
        let summary = mcap::Summary::read(bytes)
            .ok()
            .flatten()
            .filter(|s| !s.chunk_indexes.is_empty());
        if let Some(summary) = summary {
            let mut chunks: Vec<&mcap::records::ChunkIndex> = summary.chunk_indexes.iter().collect();
            chunks.sort_by_key(|c| c.chunk_start_offset);
            let mut bad: Vec<(&mcap::records::ChunkIndex, String)> = Vec::new();
            for ci in &chunks {
                if let Err(why) = check_chunk(bytes, ci) {
                    bad.push((ci, why.to_string()));
                    continue;
                }
                match summary.stream_chunk(bytes, ci) {
                    Ok(messages) => {
                        for m in messages {
                            match m {
                                Ok(m) => ingest(&mut rec, m),
                                Err(e) => {
                                    bad.push((ci, e.to_string()));
                                    break;
                                }
                            }
                        }
                    }
                    Err(e) => bad.push((ci, e.to_string())),
                }
            }
            if let Some((first, why)) = bad.first() {
                let total = summary.stats.as_ref().map(|s| s.message_count);
                let end = summary.stats.as_ref().map(|s| s.message_end_time as f64 * 1e-9);
                let missing = total.map_or(String::new(), |n| {
                    format!(
                        ", {} of {} messages lost",
                        group(n.saturating_sub(rec.messages as u64)),
                        group(n)
                    )
                });
                rec.truncated = Some(format!(
                    "damaged: {} of {} chunks unreadable, the first at byte {} (t = {:.1}-{:.1} s): {why}; read the rest up to t = {:.1} s{}{missing}",
                    bad.len(),
                    chunks.len(),
                    group(first.chunk_start_offset),
                    first.message_start_time as f64 * 1e-9,
                    first.message_end_time as f64 * 1e-9,
                    last_t.unwrap_or(0.0),
                    end.map_or(String::new(), |e| format!(" of {e:.1} s")),
                ));
            }
        } else {
            let stream = mcap::MessageStream::new(bytes).map_err(|e| FromBytesError::NoMessages(e.to_string()))?;
            for item in stream {
                match item {
                    Ok(msg) => ingest(&mut rec, msg),
                    Err(e) => {
                        rec.truncated = Some(format!(
                            "truncated at {} bytes, t = {:.1} s (no summary: the end of the run is missing); the reader stopped at: {e}",
                            group(bytes.len() as u64),
                            last_t.unwrap_or(0.0),
                        ));
                        break;
                    }
                }
            }
        }
        if rec.messages == 0 {
            return Err(FromBytesError::NoMessages(
                rec.truncated
                    .unwrap_or_else(|| "the file holds no messages".to_string()),
            ));
        }
        let mut decode_errors: Vec<_> = errors
            .into_values()
            .map(|(topic, count, first)| DecodeErrors { topic, count, first })
            .collect();
        decode_errors.sort_by(|a, b| a.topic.cmp(&b.topic));
        rec.decode_errors = decode_errors;
        Ok(rec)
    }

    fn push(&mut self, topic: Topic, t: f64, data: &[u8]) -> Result<(), serde_json::Error> {
        match topic {
            Topic::Tcp => {
                let m: TcpMsg = serde_json::from_slice(data)?;
                let d = &mut self.tcp;
                d.t.push(t);
                d.pos.push(arr(m.pos));
                d.quat.push(arr(m.quat));
                d.twist.push(arr(m.twist));
            }
            Topic::Controller => {
                let m: ControllerMsg = serde_json::from_slice(data)?;
                let d = &mut self.controller;
                d.t.push(t);
                d.mode.push(Mode::parse(&m.mode));
                d.active.push(m.active);
                d.mu.push(m.mu.0);
                d.mu_r.push(m.mu_r.0);
                d.nu_r.push(m.nu_r.0);
                d.in_transition.push(m.in_transition);
                d.kappa_pos.push(arr(m.kappa_pos));
                d.kappa_quat.push(arr(m.kappa_quat));
            }
            Topic::Paths => {
                let m: PathsMsg = serde_json::from_slice(data)?;
                let d = &mut self.paths;
                let row = d.t.len();
                d.t.push(t);
                let flat = |v: &[[Num; 3]]| v.iter().flat_map(|a| a.map(|n| n.0)).collect::<Vec<_>>();
                d.xi.push(row, flat(&m.xi).into_iter());
                d.xi_dot.push(row, flat(&m.xi_dot).into_iter());
                d.d_t.push(row, nums(&m.d_t));
                d.d_r.push(row, nums(&m.d_r));
                d.mu.push(row, nums(&m.mu));
            }
            Topic::Switch => {
                let m: SwitchMsg = serde_json::from_slice(data)?;
                let d = &mut self.switch;
                let row = d.t.len();
                d.t.push(t);
                d.beliefs.push(row, nums(&m.beliefs));
                d.f_est.push(arr(m.f_est));
            }
            Topic::OrientationSnap => {
                let m: OrientationSnapMsg = serde_json::from_slice(data)?;
                let d = &mut self.orientation_snap;
                let row = d.t.len();
                d.t.push(t);
                d.mu_r.push(row, nums(&m.mu_r));
                d.d_r.push(row, nums(&m.d_r));
            }
            Topic::Wrenches => {
                let m: WrenchesMsg = serde_json::from_slice(data)?;
                let d = &mut self.wrenches;
                d.t.push(t);
                d.operator.push(arr(m.operator));
                d.drill.push(arr(m.drill));
                d.total.push(arr(m.total));
                d.estimated.push(arr(m.estimated));
                d.measured.push(arr(m.measured));
            }
            Topic::Drill => {
                let m: DrillMsg = serde_json::from_slice(data)?;
                let d = &mut self.drill;
                d.t.push(t);
                d.phase.push(DrillPhase::parse(&m.phase));
                d.hole_depth.push(m.hole_depth.0);
                d.thrust.push(m.thrust.0);
            }
            Topic::Setup => {
                let m: SetupMsg = serde_json::from_slice(data)?;
                self.setup = Some(Setup {
                    scenario: m.scenario,
                    path_names: m.path_names,
                    path_points: m
                        .path_points
                        .into_iter()
                        .map(|p| p.into_iter().map(arr).collect())
                        .collect(),
                    panels: m
                        .panels
                        .into_iter()
                        .map(|p| Panel {
                            center: arr(p.center),
                            normal: arr(p.normal),
                            u_axis: arr(p.u_axis),
                            size: arr(p.size),
                        })
                        .collect(),
                });
            }
            Topic::Ignored => {}
        }
        Ok(())
    }

    /// The run's controller mode: the most frequent mode other than gravity compensation
    /// (which every scenario may start or end with), else gravity compensation; without a
    /// controller channel, guessed from the mode-specific channels.
    pub(crate) fn mode(&self) -> Option<Mode> {
        let mut counts: HashMap<Mode, usize> = HashMap::new();
        for &m in &self.controller.mode {
            *counts.entry(m).or_default() += 1;
        }
        let best = counts
            .iter()
            .filter(|(m, _)| **m != Mode::GravityCompensation && **m != Mode::Other)
            .max_by_key(|(m, n)| (**n, std::cmp::Reverse(**m)))
            .map(|(m, _)| *m);
        if best.is_some() {
            return best;
        }
        if counts.contains_key(&Mode::GravityCompensation) {
            return Some(Mode::GravityCompensation);
        }
        if !self.switch.t.is_empty() {
            Some(Mode::PathSwitch)
        } else if !self.orientation_snap.t.is_empty() {
            Some(Mode::OrientationSnap)
        } else if !self.paths.t.is_empty() {
            Some(Mode::SnapIn)
        } else {
            None
        }
    }

    /// The display name of path `k` (0-based): "Σ1 name" or "Σ1".
    pub(crate) fn path_label(&self, k: usize) -> String {
        let name = self
            .setup
            .as_ref()
            .and_then(|s| s.path_names.get(k))
            .filter(|n| !n.is_empty());
        match name {
            Some(n) => format!("Σ{} {}", k + 1, n),
            None => format!("Σ{}", k + 1),
        }
    }

    /// The time span covered by the recording's messages.
    pub(crate) fn time_range(&self) -> Option<(f64, f64)> {
        let chans: [&[f64]; 7] = [
            &self.tcp.t,
            &self.controller.t,
            &self.paths.t,
            &self.switch.t,
            &self.orientation_snap.t,
            &self.wrenches.t,
            &self.drill.t,
        ];
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for t in chans {
            if let (Some(a), Some(b)) = (t.first(), t.last()) {
                lo = lo.min(*a);
                hi = hi.max(*b);
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// Why a chunk of a damaged recording is skipped (checked before it is parsed).
#[derive(Debug, thiserror::Error)]
enum ChunkError {
    #[error("{0}")]
    Offset(#[from] std::num::TryFromIntError),
    #[error("the chunk lies beyond the end of the file")]
    BeyondEnd,
    #[error("chunk header does not match the chunk index")]
    Header,
    #[error("short chunk")]
    Short,
    #[error("bad compression name")]
    CompressionName,
    #[error("chunk records beyond the chunk")]
    RecordsBeyond,
    #[error("zstd: {0}")]
    Zstd(std::io::Error),
    #[error("lz4: {0}")]
    Lz4(std::io::Error),
    #[error("unknown chunk compression {0:?}")]
    Compression(String),
    #[error("chunk decompresses to {got} bytes, the index says {index}")]
    Size { got: usize, index: usize },
    #[error("chunk CRC mismatch (expected {expected:08X}, got {got:08X})")]
    Crc { expected: u32, got: u32 },
}

/// Checks the chunk that `ci` (from the file's intact summary) points at before it is parsed:
/// its header must match the index, and its records, decompressed to the size the index
/// gives, must have the header's CRC. (Parsing a damaged chunk could ask for any amount of
/// memory: a flipped length field.)
fn check_chunk(bytes: &[u8], ci: &mcap::records::ChunkIndex) -> Result<(), ChunkError> {
    let start = usize::try_from(ci.chunk_start_offset)?;
    let len = usize::try_from(ci.chunk_length)?;
    let rec = start
        .checked_add(len)
        .and_then(|end| bytes.get(start..end))
        .ok_or(ChunkError::BeyondEnd)?;
    let u64_at = |o: usize| {
        rec.get(o..o + 8)
            .and_then(|b| b.try_into().ok())
            .map(u64::from_le_bytes)
    };
    let u32_at = |o: usize| {
        rec.get(o..o + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
    };
    let header_ok = rec.first() == Some(&0x06)
        && u64_at(1) == Some(ci.chunk_length - 9)
        && u64_at(9) == Some(ci.message_start_time)
        && u64_at(17) == Some(ci.message_end_time)
        && u64_at(25) == Some(ci.uncompressed_size);
    if !header_ok {
        return Err(ChunkError::Header);
    }
    let crc = u32_at(33).ok_or(ChunkError::Short)?;
    let clen = u32_at(37).ok_or(ChunkError::Short)? as usize;
    let compression = rec
        .get(41..41 + clen)
        .and_then(|b| std::str::from_utf8(b).ok())
        .ok_or(ChunkError::CompressionName)?;
    let rlen = u64_at(41 + clen).ok_or(ChunkError::Short)?;
    let data = usize::try_from(rlen)
        .ok()
        .and_then(|n| rec.get(49 + clen..49 + clen + n))
        .ok_or(ChunkError::RecordsBeyond)?;
    let size = usize::try_from(ci.uncompressed_size)?;
    let plain: std::borrow::Cow<'_, [u8]> = match compression {
        "" => std::borrow::Cow::Borrowed(data),
        "zstd" => std::borrow::Cow::Owned(zstd::bulk::decompress(data, size).map_err(ChunkError::Zstd)?),
        "lz4" => {
            let mut out = Vec::with_capacity(size);
            let dec = lz4::Decoder::new(data).map_err(ChunkError::Lz4)?;
            std::io::Read::read_to_end(&mut std::io::Read::take(dec, size as u64 + 1), &mut out)
                .map_err(ChunkError::Lz4)?;
            std::borrow::Cow::Owned(out)
        }
        other => return Err(ChunkError::Compression(other.to_string())),
    };
    if plain.len() != size {
        return Err(ChunkError::Size {
            got: plain.len(),
            index: size,
        });
    }
    let got = crc32fast::hash(&plain);
    if crc != 0 && got != crc {
        return Err(ChunkError::Crc { expected: crc, got });
    }
    Ok(())
}

/// `5000000` as `5,000,000`.
fn group(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Why [`Recording::from_bytes`] found nothing to plot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum FromBytesError {
    NotMcap,
    NoMessages(String),
}
