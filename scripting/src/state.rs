//! The run's state behind the registered functions: the pending cell configuration (until the
//! simulation starts), the cell, the expectations, the `--set` overrides and the output.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use pathsnap_control::{ControllerParams, Mode, Preset};
use pathsnap_sim::recording::{LiveSink, Precision, RecordOptions};
use pathsnap_sim::summary::Expectations;
use pathsnap_sim::{Cell, CellConfig, SimError};
use serde_json::Value;

use crate::convert::{fail, R};
use crate::settings::{self, Override, OverrideError};

/// Progress of a run, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time so far \[s\].
    pub sim_time_s: f64,
    /// Wall time so far \[s\].
    pub wall_time_s: f64,
}

/// Called about every 0.1 s of simulated time.
pub type ProgressFn = Box<dyn FnMut(&Progress)>;

/// Called after every control step with the cell; returning `false` stops the run (as an
/// interruption). Lets a host drive the scenario step by step (the cell FMU).
pub type StepHook = Box<dyn FnMut(&Cell) -> bool>;

pub(crate) struct State {
    pub config: CellConfig,
    pub cell: Option<Cell>,
    pub overrides: Vec<Override>,
    pub script_dir: PathBuf,
    pub script_file: String,
    pub scenario: String,
    pub source: String,
    pub out_dir: Option<PathBuf>,
    pub record: bool,
    pub precision: Precision,
    pub record_every: u64,
    pub interrupt: Option<Arc<AtomicBool>>,
    pub progress: Option<ProgressFn>,
    pub step_hook: Option<StepHook>,
    /// A live viewer of the recording (taken when the recording starts).
    pub live: Option<Box<dyn LiveSink>>,
    pub next_progress: f64,
    pub started: Instant,
    pub expectations: Expectations,
    pub files_written: Vec<String>,
    pub max_sim_time: f64,
    /// Wall-clock limit [s] and recording-size limit [bytes], if any.
    pub max_wall_time: Option<f64>,
    pub max_recording_bytes: Option<u64>,
    /// The recording failed while running (its message count is unknown).
    pub recording_failed: bool,
    /// Which limit ended the run, once one did: no step after.
    pub limit_reached: Option<String>,
    /// Why the run was stopped (Ctrl-C or the host's step hook), once it was: no step after.
    pub stop_reason: Option<String>,
    pub vars_read: BTreeSet<String>,
    pub mcap: Option<PathBuf>,
    /// A controller change of this instant whose result is not valid (yet): a later call at
    /// the same instant may complete it; the simulation does not continue with it.
    pub held: Option<HeldChange>,
    /// The preset the controller parameters come from (for messages).
    pub preset: Option<Preset>,
}

/// A controller change that was not applied because the configuration it leaves is invalid.
pub(crate) struct HeldChange {
    pub mode: Mode,
    pub params: ControllerParams,
    pub preset: Option<Preset>,
    /// Why it is invalid.
    pub error: String,
    /// Where it was made.
    pub pos: rhai::Position,
}

impl State {
    /// Where in the script (for messages): `file:line:col`.
    pub fn at(&self, pos: rhai::Position) -> String {
        match (pos.line(), pos.position()) {
            (Some(l), Some(c)) => format!("{}:{l}:{c}", self.script_file),
            (Some(l), None) => format!("{}:{l}", self.script_file),
            _ => self.script_file.clone(),
        }
    }

    /// Fails if a controller change of this instant was left invalid (the simulation must not
    /// continue with a half-made change, nor silently without it). The change is dropped: a
    /// script that catches the error goes on with the controller as it was before it.
    pub fn check_held(&mut self) -> R<()> {
        match self.held.take() {
            Some(h) => Err(Box::new(rhai::EvalAltResult::ErrorRuntime(
                format!(
                    "{} (controller changes made at one instant are validated together; this one was still invalid when the simulation went on, and was not applied)",
                    h.error
                )
                .into(),
                h.pos,
            ))),
            None => Ok(()),
        }
    }

    /// The configuration, while the simulation has not started.
    pub fn setup(&mut self, what: &str) -> R<&mut CellConfig> {
        if self.cell.is_some() {
            return fail(format!(
                "{what}: the simulation has already started (cell setup must come before the first run, wait or query)"
            ));
        }
        Ok(&mut self.config)
    }

    /// Applies the `--set` settings to a configuration. Each setting is checked on its own, so
    /// an error names the `--set` that caused it and the values it allows.
    pub fn apply_overrides(overrides: &[Override], config: &mut CellConfig) -> Result<(), OverrideError> {
        if !overrides.iter().any(|o| o.config_path().is_some()) {
            return Ok(());
        }
        let mut v = serde_json::to_value(&*config).map_err(OverrideError::Config)?;
        for o in overrides {
            if let Some(path) = o.config_path() {
                settings::set(&mut v, &path, o.value.clone()).map_err(|source| OverrideError::Setting {
                    name: o.name.clone(),
                    source,
                })?;
                if let Err(source) = serde_json::from_value::<CellConfig>(v.clone()) {
                    return Err(OverrideError::Value {
                        name: o.name.clone(),
                        text: o.text.clone(),
                        source,
                    });
                }
            }
        }
        *config = serde_json::from_value(v).map_err(OverrideError::Config)?;
        Ok(())
    }

    /// The controller parameters with the `--set` settings applied.
    pub fn with_param_overrides(&self, params: ControllerParams) -> R<ControllerParams> {
        Self::param_overrides(&self.overrides, params)
    }

    /// [`State::with_param_overrides`] as a function that owns the settings.
    pub fn with_param_overrides_fn(&self) -> impl Fn(ControllerParams) -> R<ControllerParams> {
        let overrides = self.overrides.clone();
        move |params| Self::param_overrides(&overrides, params)
    }

    fn param_overrides(overrides: &[Override], params: ControllerParams) -> R<ControllerParams> {
        let mut v = serde_json::to_value(params).map_err(|e| e.to_string())?;
        let mut any = false;
        for o in overrides {
            if let Some(path) = o.config_path() {
                if let Some(rest) = path.strip_prefix("params.") {
                    any = true;
                    if let Err(e) = settings::set(&mut v, rest, o.value.clone()) {
                        return fail(format!("--set {}: {e}", o.name));
                    }
                    if let Err(e) = serde_json::from_value::<ControllerParams>(v.clone()) {
                        return fail(format!("--set {}={}: {}", o.name, o.text, settings::serde_message(&e)));
                    }
                }
            }
        }
        if !any {
            return Ok(params);
        }
        serde_json::from_value(v).or_else(|e| fail(format!("--set: {}", settings::serde_message(&e))))
    }

    /// The cell, built on first use (with the overrides, and the recording if configured).
    pub fn cell(&mut self) -> R<&mut Cell> {
        if self.cell.is_none() {
            let mut config = self.config.clone();
            if let Err(e) = Self::apply_overrides(&self.overrides, &mut config) {
                return fail(e.to_string());
            }
            let mut cell = match Cell::new(config) {
                Ok(c) => c,
                Err(e) => return fail(format!("cell: {e}")),
            };
            if let Some(flag) = &self.interrupt {
                cell.set_interrupt(flag.clone());
            }
            if let (true, Some(dir)) = (self.record, &self.out_dir) {
                let path = dir.join("run.mcap");
                let script = (self.script_file.as_str(), self.source.as_str());
                let options = RecordOptions {
                    precision: self.precision,
                    every: self.record_every,
                    live: self.live.take(),
                };
                if let Err(e) = cell.record_to(&path, &self.scenario, Some(script), options) {
                    return fail(format!("recording to {}: {e}", path.display()));
                }
                self.mcap = Some(path);
            }
            if cell.config().payload_identification {
                let t = cell.t();
                cell.identify_load(&pathsnap_sim::IdentifyOptions::default())
                    .or_else(|e| fail(format!("payload_identification at t = {t:.3} s: {e}")))?;
            }
            self.cell = Some(cell);
        }
        match self.cell.as_mut() {
            Some(c) => Ok(c),
            None => fail("cell: not built"),
        }
    }

    /// One control step, with the run-time limits, progress and interruption.
    pub fn step(&mut self) -> R<()> {
        self.check_held()?;
        // Once interrupted, stopped by the host or at a limit, no further step (a script that
        // catches the error must not run on).
        if let Some(msg) = &self.limit_reached {
            return fail(msg.clone());
        }
        if self.stop_reason.is_some() {
            let t = self.cell.as_ref().map_or(0.0, |c| c.t());
            return fail(format!("the run was stopped at t = {t:.3} s"));
        }
        if let Some(msg) = self.check_limits()? {
            self.limit_reached = Some(msg.clone());
            return fail(msg);
        }
        let cell = self.cell()?;
        match cell.step() {
            Ok(()) => {}
            Err(SimError::Interrupted { t }) => {
                let msg = format!("interrupted at t = {t:.3} s");
                self.stop_reason = Some(msg.clone());
                return fail(msg);
            }
            Err(SimError::Record(e)) => {
                let t = cell.t();
                self.recording_failed = true;
                return fail(format!(
                    "{e}: the recording failed at t = {t:.3} s and the run stopped there; the recording is \
                     readable up to its last complete chunk, summary.json covers 0 ..= {t:.3} s"
                ));
            }
            Err(e) => return fail(format!("simulation failed at t = {:.3} s: {e}", cell.t())),
        }
        let t = cell.t();
        if let (Some(hook), Some(cell)) = (&mut self.step_hook, &self.cell) {
            if !hook(cell) {
                let msg = format!("stopped by the host at t = {t:.3} s");
                self.stop_reason = Some(msg.clone());
                return fail(msg);
            }
        }
        if t >= self.next_progress {
            self.next_progress = t + 0.1;
            let p = Progress {
                sim_time_s: t,
                wall_time_s: self.started.elapsed().as_secs_f64(),
            };
            if let Some(f) = &mut self.progress {
                f(&p);
            }
        }
        Ok(())
    }

    /// The message of the first limit the run has reached, if any. Wall time and recording size
    /// are looked at every 64 steps (a few microseconds).
    fn check_limits(&mut self) -> R<Option<String>> {
        let max = self.max_sim_time;
        let cell = self.cell()?;
        let t = cell.t();
        if t >= max - 0.5 * cell.dt() {
            return Ok(Some(format!(
                "the run reached the simulated-time limit of {max} s (--max-sim-time): a runaway loop of \
                 run() or wait_until()? The recording and summary.json cover 0 ..= {t:.3} s"
            )));
        }
        if cell.steps() % 64 != 0 {
            return Ok(None);
        }
        if let Some(limit) = self.max_wall_time {
            let wall = self.started.elapsed().as_secs_f64();
            if wall >= limit {
                return Ok(Some(format!(
                    "the run reached the wall-time limit of {limit} s (--max-wall-time) at t = {t:.3} s \
                     simulated: a runaway loop? The recording and summary.json cover 0 ..= {t:.3} s"
                )));
            }
        }
        if let (Some(limit), Some(path)) = (self.max_recording_bytes, &self.mcap) {
            let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
            if bytes >= limit {
                return Ok(Some(format!(
                    "the recording {} reached the size limit of {:.1} MB (--max-recording-mb) at t = {t:.3} s; \
                     record fewer steps (--record-every N) or raise the limit. The recording and summary.json \
                     cover 0 ..= {t:.3} s",
                    path.display(),
                    limit as f64 / 1e6
                )));
            }
        }
        Ok(None)
    }

    /// Runs for `secs` seconds of simulated time.
    pub fn run_for(&mut self, secs: f64) -> R<()> {
        let dt = self.cell()?.dt();
        let n = (secs / dt).round() as u64;
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// A value of the configuration as JSON (a dotted path).
    pub fn config_value(&self, path: &str) -> R<Value> {
        let cfg = match &self.cell {
            Some(c) => {
                let mut cfg = c.config().clone();
                cfg.params = *c.controller().params();
                cfg.mode = c.controller().mode();
                cfg
            }
            None => self.config.clone(),
        };
        let v = serde_json::to_value(&cfg).map_err(|e| e.to_string())?;
        match settings::get(&v, path) {
            Ok(x) => Ok(x.clone()),
            Err(e) => fail(e.to_string()),
        }
    }
}
