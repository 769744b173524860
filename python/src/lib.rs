//! The native part of the `pathsnap` Python package (`pathsnap._pathsnap`): a scenario run, the
//! model at one state, the replay recording of the FMU pair, and an MCAP reader that turns a
//! recording into columns. The Python wrapper (`python/pathsnap/__init__.py`) makes numpy arrays
//! of them. The functions here are plain Rust (tested with `cargo test`); the bindings are
//! behind the `python` feature, which maturin turns on.
#![deny(missing_docs)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::SVector;
use pathsnap_models::{iiwa14_report, InertiaSet, ToolKind, IIWA_DOF};
use pathsnap_scripting::settings::SettingError;
use pathsnap_scripting::{Override, RunOptions, Scenario, ScenarioError};
use serde_json::Value;

/// Why a call of the package failed; the Python side raises it with this message.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A `set` entry that is not `NAME=VALUE` with a dotted NAME.
    #[error(transparent)]
    Setting(#[from] SettingError),
    /// The scenario could not be read, compiled or run (`file:line:column: reason`).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The robot model refused an argument (an unknown inertia set or tool, a state).
    #[error(transparent)]
    Model(#[from] pathsnap_models::ModelError),
    /// A joint vector of the wrong length.
    #[error("{what}: expected {IIWA_DOF} numbers, got {got}")]
    Length {
        /// The argument (`q`, `dq`, `ddq`).
        what: &'static str,
        /// Its length.
        got: usize,
    },
    /// A joint vector with a NaN or infinite entry.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// The argument (`q`, `dq`, `ddq`).
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The replay recording of the FMU pair failed (the scenario, its settings or a file).
    #[error(transparent)]
    Replay(#[from] pathsnap_fmus::replay::ReplayError),
    /// A recording that cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file that is not an MCAP recording.
    #[error("{}: not an MCAP file: {source}", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// The MCAP reader's reason.
        source: mcap::McapError,
    },
    /// A summary or report that could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// What a run did, for the Python side.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// `summary.json` as JSON text.
    pub summary_json: String,
    /// The recording, if one was made.
    pub mcap: Option<PathBuf>,
    /// The error that ended the run early (`file:line:column: reason`).
    pub error: Option<String>,
    /// As `pathsnap run`: 0 ok, 1 an expectation failed, 2 error or limit, 130 interrupted.
    pub exit_code: u8,
}

/// How to run a scenario (`pathsnap run`'s options).
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// `NAME=VALUE` texts, as `--set`.
    pub overrides: Vec<String>,
    /// The run's random seed (`--seed`).
    pub seed: u64,
    /// Receives `run.mcap` (when `record`) and `summary.json`.
    pub out_dir: PathBuf,
    /// Whether to write `run.mcap` (`--no-record` is false).
    pub record: bool,
    /// Record every n-th control step (`--record-every`).
    pub record_every: u64,
    /// Stop after this much simulated time, in seconds (`--max-sim-time`).
    pub max_sim_time: Option<f64>,
    /// Stop after this much wall time, in seconds (`--max-wall-time`).
    pub max_wall_time: Option<f64>,
}

impl RunRequest {
    /// Defaults of `pathsnap run`: seed 0, recording every step, the scenario's limits.
    pub fn new(out_dir: &Path) -> RunRequest {
        RunRequest {
            overrides: Vec::new(),
            seed: 0,
            out_dir: out_dir.to_path_buf(),
            record: true,
            record_every: 1,
            max_sim_time: None,
            max_wall_time: None,
        }
    }
}

/// Runs a scenario file as `pathsnap run` does. An unreadable or invalid script or `--set` is
/// an `Err` (nothing ran).
pub fn run_scenario(path: &Path, req: &RunRequest) -> Result<RunOutcome, Error> {
    let overrides = req
        .overrides
        .iter()
        .map(|o| Override::parse(o))
        .collect::<Result<Vec<_>, _>>()?;
    let sc = Scenario::load(path)?;
    let report = sc.run(RunOptions {
        out_dir: Some(req.out_dir.clone()),
        record: req.record,
        record_every: req.record_every,
        seed: Some(req.seed),
        overrides,
        max_sim_time: req.max_sim_time,
        max_wall_time: req.max_wall_time,
        ..RunOptions::default()
    })?;
    let mut error = report.error.as_ref().map(ToString::to_string);
    let mut exit_code = report.exit_code();
    if let Some(e) = &report.summary_error {
        error.get_or_insert_with(|| e.clone());
        exit_code = 2;
    }
    Ok(RunOutcome {
        summary_json: serde_json::to_string(&report.summary)?,
        mcap: report.mcap.clone(),
        error,
        exit_code,
    })
}

/// `pathsnap model --json` at one state, as JSON text.
pub fn model_json(q: &[f64], dq: &[f64], ddq: &[f64], inertia: &str, tool: &str) -> Result<String, Error> {
    let vec7 = |what: &'static str, v: &[f64]| -> Result<SVector<f64, IIWA_DOF>, Error> {
        if v.len() != IIWA_DOF {
            return Err(Error::Length { what, got: v.len() });
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what,
                index,
                value: v[index],
            });
        }
        Ok(SVector::from_column_slice(v))
    };
    let inertia: InertiaSet = inertia.parse::<InertiaSet>()?;
    let tool: ToolKind = tool.parse::<ToolKind>()?;
    let r = iiwa14_report(inertia, tool, &vec7("q", q)?, &vec7("dq", dq)?, &vec7("ddq", ddq)?)?;
    Ok(serde_json::to_string(&r)?)
}

/// Records what the plant and controller FMUs need to replay a scenario
/// (`examples/fmpy_cosim.py --replay DIR`): `setup.json`, `wrench.csv`, `tcp.csv` in `dir`.
pub fn record_replay(scenario: &Path, set: &str, seed: u64, dir: &Path) -> Result<usize, Error> {
    let rec = pathsnap_fmus::replay::record(scenario, set, seed)?;
    rec.write(dir)?;
    Ok(rec.steps.len())
}

/// One field of a channel over all its messages.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers (`null` = NaN), row-major, `shape` per message.
    F64 {
        /// The numbers of every message, concatenated.
        values: Vec<f64>,
        /// The shape of one message's value (empty for a scalar).
        shape: Vec<usize>,
    },
    /// Flags, row-major, `shape` per message.
    Bool {
        /// The flags of every message, concatenated.
        values: Vec<bool>,
        /// The shape of one message's value (empty for a scalar).
        shape: Vec<usize>,
    },
    /// One string per message.
    Str(Vec<String>),
    /// Anything else (objects, ragged arrays): one JSON text per message.
    Json(Vec<String>),
}

/// The shape of a number (or `null`) or a nested array of them, if rectangular.
fn numeric_shape(v: &Value) -> Option<Vec<usize>> {
    match v {
        Value::Number(_) | Value::Null => Some(Vec::new()),
        Value::Array(a) => {
            let inner = match a.first() {
                None => Vec::new(),
                Some(first) => {
                    let s = numeric_shape(first)?;
                    if a.iter().skip(1).any(|x| numeric_shape(x).as_ref() != Some(&s)) {
                        return None;
                    }
                    s
                }
            };
            let mut shape = vec![a.len()];
            shape.extend(inner);
            Some(shape)
        }
        _ => None,
    }
}

fn push_numbers(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
        Value::Array(a) => a.iter().for_each(|x| push_numbers(x, out)),
        _ => out.push(f64::NAN),
    }
}

fn bool_shape(v: &Value) -> Option<Vec<usize>> {
    match v {
        Value::Bool(_) => Some(Vec::new()),
        Value::Array(a) if !a.is_empty() && a.iter().all(Value::is_boolean) => Some(vec![a.len()]),
        _ => None,
    }
}

fn push_bools(v: &Value, out: &mut Vec<bool>) {
    match v {
        Value::Bool(b) => out.push(*b),
        Value::Array(a) => a.iter().for_each(|x| push_bools(x, out)),
        _ => out.push(false),
    }
}

/// Turns the values of one field over all messages into a column: numeric when every message
/// has a number (or array of numbers) of the same shape, flags likewise, strings, else JSON.
pub fn column(values: &[&Value]) -> Column {
    let first = values.first().copied().unwrap_or(&Value::Null);
    if let Some(shape) = numeric_shape(first) {
        let same = values.iter().all(|v| numeric_shape(v).as_ref() == Some(&shape));
        // An all-null field (an Option that is always None) is numeric too (NaN).
        if same {
            let mut out = Vec::with_capacity(values.len() * shape.iter().product::<usize>().max(1));
            values.iter().for_each(|v| push_numbers(v, &mut out));
            return Column::F64 { values: out, shape };
        }
        // Numbers mixed with nulls of an optional field: scalars with NaN.
        if shape.is_empty() && values.iter().all(|v| v.is_number() || v.is_null()) {
            let out = values.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect();
            return Column::F64 { values: out, shape };
        }
    }
    if let Some(shape) = bool_shape(first) {
        if values.iter().all(|v| bool_shape(v).as_ref() == Some(&shape)) {
            let mut out = Vec::with_capacity(values.len());
            values.iter().for_each(|v| push_bools(v, &mut out));
            return Column::Bool { values: out, shape };
        }
    }
    if values.iter().all(|v| v.is_string()) {
        return Column::Str(
            values
                .iter()
                .map(|v| v.as_str().unwrap_or_default().to_string())
                .collect(),
        );
    }
    // Optional numbers: null where absent (e.g. the active path).
    Column::Json(values.iter().map(|v| v.to_string()).collect())
}

/// Every JSON channel of a recording, as columns per field (message order), plus `log_time`
/// (the MCAP log time in seconds). Messages are read up to where the file ends or is damaged:
/// `truncated` says whether that happened before the end.
pub struct Channels {
    /// Topic -> its fields as `(name, column)`, in the messages' field order.
    pub channels: BTreeMap<String, Vec<(String, Column)>>,
    /// Why reading stopped before the end of the file, if it did.
    pub truncated: Option<String>,
}

/// Reads every JSON channel of the recording at `path` into columns; a damaged or truncated
/// file gives what was read before the damage, with `truncated` set.
pub fn read_mcap(path: &Path) -> Result<Channels, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|source| Error::NotMcap {
        path: path.to_path_buf(),
        source,
    })?;
    let mut msgs: BTreeMap<String, (Vec<f64>, Vec<Value>)> = BTreeMap::new();
    let mut truncated = None;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                truncated = Some(format!(
                    "{}: the recording ends early ({e}); read up to there",
                    path.display()
                ));
                break;
            }
        };
        if m.channel.message_encoding != "json" {
            continue;
        }
        let Ok(v) = serde_json::from_slice::<Value>(&m.data) else {
            continue;
        };
        let e = msgs.entry(m.channel.topic.clone()).or_default();
        e.0.push(m.log_time as f64 * 1e-9);
        e.1.push(v);
    }
    let mut channels = BTreeMap::new();
    for (topic, (times, values)) in msgs {
        let mut fields: Vec<String> = Vec::new();
        for v in &values {
            if let Value::Object(o) = v {
                for k in o.keys() {
                    if !fields.contains(k) {
                        fields.push(k.clone());
                    }
                }
            }
        }
        let mut cols = vec![(
            "log_time".to_string(),
            Column::F64 {
                values: times,
                shape: Vec::new(),
            },
        )];
        for f in fields {
            let col: Vec<&Value> = values.iter().map(|v| v.get(&f).unwrap_or(&Value::Null)).collect();
            cols.push((f, column(&col)));
        }
        channels.insert(topic, cols);
    }
    Ok(Channels { channels, truncated })
}

#[cfg(feature = "python")]
mod bindings {
    use std::path::PathBuf;

    use pyo3::exceptions::{PyRuntimeError, PyValueError};
    use pyo3::prelude::*;
    use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

    use super::Column;

    /// Runs a scenario file; returns `(summary JSON, mcap path or None, error or None, exit code)`.
    #[pyfunction]
    #[pyo3(signature = (path, overrides, seed, out_dir, record=true, record_every=1, max_sim_time=None, max_wall_time=None))]
    #[allow(clippy::too_many_arguments)]
    fn run_scenario(
        path: PathBuf,
        overrides: Vec<String>,
        seed: u64,
        out_dir: PathBuf,
        record: bool,
        record_every: u64,
        max_sim_time: Option<f64>,
        max_wall_time: Option<f64>,
    ) -> PyResult<(String, Option<String>, Option<String>, u8)> {
        let req = super::RunRequest {
            overrides,
            seed,
            out_dir,
            record,
            record_every,
            max_sim_time,
            max_wall_time,
        };
        let r = super::run_scenario(&path, &req).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((
            r.summary_json,
            r.mcap.map(|p| p.display().to_string()),
            r.error,
            r.exit_code,
        ))
    }

    /// The model at one state as JSON text (the keys of `pathsnap model --json`).
    #[pyfunction]
    fn model_json(q: Vec<f64>, dq: Vec<f64>, ddq: Vec<f64>, inertia: &str, tool: &str) -> PyResult<String> {
        super::model_json(&q, &dq, &ddq, inertia, tool).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes the replay recording of a scenario for the plant + controller FMUs; returns the steps.
    #[pyfunction]
    fn record_replay(scenario: PathBuf, set: &str, seed: u64, out_dir: PathBuf) -> PyResult<usize> {
        super::record_replay(&scenario, set, seed, &out_dir).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// `{topic: {field: (kind, payload, shape)}}` and the truncation warning (or None): kind
    /// `f64` / `bool` with little-endian bytes, `str` / `json` with a list of strings.
    #[pyfunction]
    fn read_mcap<'py>(py: Python<'py>, path: PathBuf) -> PyResult<(Bound<'py, PyDict>, Option<String>)> {
        let ch = super::read_mcap(&path).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let out = PyDict::new(py);
        for (topic, cols) in ch.channels {
            let d = PyDict::new(py);
            for (name, col) in cols {
                let item: Bound<'py, PyTuple> = match col {
                    Column::F64 { values, shape } => {
                        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
                        ("f64", PyBytes::new(py, &bytes), shape).into_pyobject(py)?
                    }
                    Column::Bool { values, shape } => {
                        let bytes: Vec<u8> = values.iter().map(|&b| u8::from(b)).collect();
                        ("bool", PyBytes::new(py, &bytes), shape).into_pyobject(py)?
                    }
                    Column::Str(v) => ("str", PyList::new(py, v)?, Vec::<usize>::new()).into_pyobject(py)?,
                    Column::Json(v) => ("json", PyList::new(py, v)?, Vec::<usize>::new()).into_pyobject(py)?,
                };
                d.set_item(name, item)?;
            }
            out.set_item(topic, d)?;
        }
        Ok((out, ch.truncated))
    }

    #[pymodule]
    fn _pathsnap(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
        m.add_function(wrap_pyfunction!(model_json, m)?)?;
        m.add_function(wrap_pyfunction!(record_replay, m)?)?;
        m.add_function(wrap_pyfunction!(read_mcap, m)?)?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
