//! A scenario run recorded for replay through the plant and controller FMUs.
//!
//! The cell of a scenario ([`pathsnap_sim::Cell`]) couples plant and controller exactly as a
//! co-simulation master couples `pathsnap_plant.fmu` and `pathsnap_controller.fmu`
//! (controller first with the plant's outputs, then the plant with that torque and the TCP
//! wrench of the step). The synthetic operator and the drill are the only other inputs of the
//! loop: both act on the plant as one wrench at the TCP. [`record`] runs a scenario natively
//! and records, for every control step, that wrench (operator + drill, summed as the cell sums
//! them), the controller mode of the step and the plant's TCP pose after it; plus a
//! [`ReplaySetup`] that configures the two FMUs like the cell (start joints, inertia sets, tool,
//! the cell's paths as inline tasks JSON, its controller parameters as inline preset JSON).
//!
//! A master that feeds the recorded wrench to the FMU pair must then reproduce the recorded
//! TCP trajectory (the Rust FMU-in-the-loop test `tests/scenario_replay.rs` and
//! `examples/fmpy_cosim.py --replay DIR` check it to 1e-9 m at every step; both are in fact
//! bit-identical). Scenarios that the FMU pair cannot express are refused with the reason: a
//! plant configured away from the plant FMU's defaults (integrator, friction, noise, ...),
//! controller parameters changed while running, a control period other than the FMUs' tick,
//! more paths than the controller FMU's slots.
//!
//! Files ([`Recording::write`], read by `examples/fmpy_cosim.py --replay DIR`):
//!
//! * `setup.json`: [`ReplaySetup`] (serde; `preset` and `tasks` are the JSON texts to give the
//!   controller FMU's string parameters of those names);
//! * `wrench.csv`: `t,fx,fy,fz,tx,ty,tz,mode,follow_path`: row `k` is the step starting at
//!   `t = k * 1 ms` (the wrench in N and N.m, base frame, at the TCP; the controller FMU's
//!   `mode` and `follow_path` inputs of that step; a master that replays them sets
//!   `follow_path` before `mode`, see [`mode_inputs`]);
//! * `tcp.csv`: `t,tcp_pos[1..3],tcp_quat[1..4]`: the plant's TCP pose at `t = k * 1 ms`,
//!   `k = 0..=steps` (quaternion w, x, y, z with w >= 0, as the plant FMU reports it).
//!
//! Numbers are written in Rust's shortest round-trip form: a reader gets the exact doubles.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use pathsnap_control::{ControllerParams, Mode, TaskFile};
use pathsnap_models::spatial::quat_wxyz;
use pathsnap_plant::PlantConfig;
use pathsnap_scripting::{RunReport, StepHook};
use pathsnap_sim::Cell;
use serde::{Deserialize, Serialize};

use crate::cell::{parse_set, CellError};
use crate::controller::{MAX_PATHS, TICK};

/// How to configure the two FMUs like the recorded cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySetup {
    /// The scenario file the recording came from (for messages).
    pub scenario: String,
    /// The plant FMU's `q0` \[rad\] (at rest).
    pub q0: [f64; 7],
    /// The plant FMU's `inertia_set`.
    pub plant_inertia_set: String,
    /// The controller FMU's `inertia_set`.
    pub controller_inertia_set: String,
    /// Both FMUs' `tool`.
    pub tool: String,
    /// The controller FMU's `tasks`: the cell's paths as inline tasks JSON.
    pub tasks: String,
    /// The controller FMU's `preset`: the cell's controller parameters as inline JSON.
    pub preset: String,
    /// The controller FMU's `tau_ext_feedback` (the FMU parameter overrides the preset's).
    pub tau_ext_feedback: bool,
    /// The controller FMU's `torque_saturation` (likewise).
    pub torque_saturation: bool,
    /// The controller FMU's `mode` and `follow_path` inputs of the first step.
    pub mode: i32,
    /// The controller FMU's `follow_path` input during the step (1-based).
    pub follow_path: i32,
    /// Number of recorded steps.
    pub steps: usize,
}

/// One recorded control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordedStep {
    /// The step's TCP wrench (operator + drill) `[force; torque]`, base frame [N, N.m].
    pub wrench: [f64; 6],
    /// The controller FMU's `mode` and `follow_path` inputs during the step.
    pub mode: i32,
    /// The controller FMU's `follow_path` input of the first step.
    pub follow_path: i32,
    /// The plant's TCP position \[m\] and quaternion (w, x, y, z) after the step.
    pub tcp_pos: [f64; 3],
    /// The plant's TCP quaternion (w, x, y, z) after the step.
    pub tcp_quat: [f64; 4],
}

/// A recorded scenario run.
#[derive(Debug, Clone)]
pub struct Recording {
    /// What the plant and controller FMUs are set up with.
    pub setup: ReplaySetup,
    /// The plant's TCP pose at `t = 0`.
    pub tcp0: ([f64; 3], [f64; 4]),
    /// Every control step.
    pub steps: Vec<RecordedStep>,
    /// The run's report.
    pub report: RunReport,
}

/// The controller FMU's `(mode, follow_path)` inputs for a controller mode. `follow_path`
/// only matters in path following; other modes keep `last_follow` (the previous step's), so a
/// master that replays the inputs never changes `follow_path` outside path following and never
/// passes through a path-following mode the cell did not run.
pub fn mode_inputs(mode: Mode, last_follow: i32) -> (i32, i32) {
    let follow = match mode {
        Mode::PathFollowing { path } => i32::try_from(path + 1).unwrap_or(i32::MAX),
        _ => last_follow,
    };
    (mode.code(), follow)
}

/// Why a scenario could not be recorded for the replay, or the recording not written.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The scenario could not be run (a missing file, a bad `set` entry, ...).
    #[error(transparent)]
    Run(#[from] CellError),
    /// The scenario does something the plant and controller FMUs cannot express.
    #[error("{}: cannot replay through the FMUs: {reason}", .scenario.display())]
    NotReplayable {
        /// The scenario file.
        scenario: PathBuf,
        /// What it does.
        reason: String,
    },
    /// The run ended with an error.
    #[error("{}: the run ended with an error: {reason}", .scenario.display())]
    Failed {
        /// The scenario file.
        scenario: PathBuf,
        /// The run's error.
        reason: String,
    },
    /// The script ended before its first control step.
    #[error("{}: the scenario made no control step", .0.display())]
    NoStep(PathBuf),
    /// A file of the recording could not be written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file (or directory).
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// What the FMU pair cannot replay, checked at the first step.
fn check_replayable(cell: &Cell) -> Result<(), String> {
    let c = cell.config();
    if cell.dt() != TICK {
        return Err(format!(
            "the scenario's control period is {} s; the FMUs tick at {TICK} s",
            cell.dt()
        ));
    }
    let mut plant = c.plant.clone();
    let defaults = PlantConfig::<7>::default();
    plant.sensor_noise.seed = defaults.sensor_noise.seed;
    // The joint torque sensors' noise (the cell's 0.1 Nm) only affects `tau_measured`, which
    // neither the controller nor the replay reads.
    plant.sensor_noise.tau_std = defaults.sensor_noise.tau_std;
    if plant != defaults {
        return Err(format!(
            "the scenario configures the plant ({}); the replay uses the plant FMU with its default \
             configuration ({})",
            serde_json::to_string(&c.plant).unwrap_or_default(),
            serde_json::to_string(&defaults).unwrap_or_default()
        ));
    }
    if c.payload_identification || cell.controller().gravity_parameters().is_some() {
        return Err(
            "the scenario identifies the load data (payload_identification): the replay starts at the \
             scenario's first step and does not reproduce the identification's drive through its poses \
             (to run the controller FMU on an identified model, give it the JSON of `pathsnap identify` \
             as its parameter identified_model)"
                .into(),
        );
    }
    if cell.paths().len() > MAX_PATHS {
        return Err(format!(
            "the cell has {} paths; the controller FMU has {MAX_PATHS} path slots",
            cell.paths().len()
        ));
    }
    Ok(())
}

fn setup_of(cell: &Cell, scenario: &Path, params: &ControllerParams) -> Result<ReplaySetup, String> {
    let c = cell.config();
    let (mode, follow_path) = mode_inputs(cell.controller().mode(), 1);
    Ok(ReplaySetup {
        scenario: scenario.display().to_string(),
        q0: c.q0,
        plant_inertia_set: c.plant_inertia.name().to_string(),
        controller_inertia_set: c.controller_inertia.name().to_string(),
        tool: c.tool.name().to_string(),
        tasks: TaskFile::to_json(cell.paths()),
        preset: serde_json::to_string(params).map_err(|e| format!("controller parameters as JSON: {e}"))?,
        tau_ext_feedback: params.tau_ext_feedback,
        torque_saturation: params.torque_saturation,
        mode,
        follow_path,
        steps: 0,
    })
}

/// Runs `scenario` natively with the `set` overrides (`;`-separated, as the cell FMU's `set`)
/// and `seed`, recording nothing to disk, and returns every step's wrench, mode and TCP pose.
/// The run must end without an error (failed expectations are fine: the replay reproduces
/// whatever the scenario did).
pub fn record(scenario: &Path, set: &str, seed: u64) -> Result<Recording, ReplayError> {
    #[derive(Default)]
    struct Acc {
        setup: Option<ReplaySetup>,
        params: Option<ControllerParams>,
        tcp0: ([f64; 3], [f64; 4]),
        steps: Vec<RecordedStep>,
        failure: Option<String>,
    }
    let acc = Rc::new(RefCell::new(Acc::default()));
    let a = acc.clone();
    let path = scenario.to_path_buf();
    let hook: StepHook = Box::new(move |cell: &Cell| {
        let mut a = a.borrow_mut();
        let params = *cell.controller().params();
        if a.setup.is_none() {
            let first = check_replayable(cell).and_then(|()| {
                let s = setup_of(cell, &path, &params)?;
                Ok((s, cell.initial_readout::<0>()))
            });
            match first {
                Ok((s, start)) => {
                    a.tcp0 = (start.tcp_pos, start.tcp_quat);
                    a.setup = Some(s);
                    a.params = Some(params);
                }
                Err(e) => {
                    a.failure = Some(e);
                    return false;
                }
            }
        } else if a.params.as_ref() != Some(&params) {
            a.failure = Some(format!(
                "the scenario changes controller parameters at t = {:.3} s; the replay gives the controller FMU \
                 one parameter set",
                cell.t() - cell.dt()
            ));
            return false;
        }
        let w = cell.operator_wrench().total + cell.drill_output().wrench;
        let last_follow = a
            .steps
            .last()
            .map_or(a.setup.as_ref().map_or(1, |s| s.follow_path), |s| s.follow_path);
        let (mode, follow_path) = mode_inputs(cell.controller().mode(), last_follow);
        let o = cell.plant().output();
        a.steps.push(RecordedStep {
            wrench: std::array::from_fn(|i| w[i]),
            mode,
            follow_path,
            tcp_pos: o.tcp_pos.into(),
            tcp_quat: quat_wxyz(&o.tcp_rot),
        });
        true
    });
    let report = pathsnap_scripting::run_hooked(scenario, parse_set(set)?, seed, hook).map_err(CellError::from)?;
    let mut acc = acc.take();
    let scenario = scenario.to_path_buf();
    if let Some(reason) = acc.failure.take() {
        return Err(ReplayError::NotReplayable { scenario, reason });
    }
    if let Some(e) = &report.error {
        let reason = e.to_string();
        return Err(ReplayError::Failed { scenario, reason });
    }
    let mut setup = acc.setup.ok_or(ReplayError::NoStep(scenario))?;
    setup.steps = acc.steps.len();
    Ok(Recording {
        setup,
        tcp0: acc.tcp0,
        steps: acc.steps,
        report,
    })
}

impl Recording {
    /// Time at the start of step `k` \[s\] (the FMUs' communication points).
    pub fn time(k: usize) -> f64 {
        k as f64 * TICK
    }

    /// The TCP pose at communication point `k` (`0..=steps`).
    pub fn tcp(&self, k: usize) -> ([f64; 3], [f64; 4]) {
        if k == 0 {
            self.tcp0
        } else {
            let s = &self.steps[k - 1];
            (s.tcp_pos, s.tcp_quat)
        }
    }

    /// `wrench.csv` (see the module docs).
    pub fn wrench_csv(&self) -> String {
        let mut out = String::from("t,fx,fy,fz,tx,ty,tz,mode,follow_path\n");
        for (k, s) in self.steps.iter().enumerate() {
            let _ = write!(out, "{}", Self::time(k));
            for w in s.wrench {
                let _ = write!(out, ",{w}");
            }
            let _ = writeln!(out, ",{},{}", s.mode, s.follow_path);
        }
        out
    }

    /// `tcp.csv` (see the module docs).
    pub fn tcp_csv(&self) -> String {
        let mut out =
            String::from("t,tcp_pos[1],tcp_pos[2],tcp_pos[3],tcp_quat[1],tcp_quat[2],tcp_quat[3],tcp_quat[4]\n");
        for k in 0..=self.steps.len() {
            let (p, q) = self.tcp(k);
            let _ = write!(out, "{}", Self::time(k));
            for v in p.iter().chain(&q) {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        out
    }

    /// Writes `setup.json`, `wrench.csv` and `tcp.csv` into `dir` (created if missing).
    pub fn write(&self, dir: &Path) -> Result<(), ReplayError> {
        let io = |what: &str, source| ReplayError::Io {
            path: dir.join(what),
            source,
        };
        std::fs::create_dir_all(dir).map_err(|e| io("", e))?;
        let setup = serde_json::to_string_pretty(&self.setup).map_err(|e| io("setup.json", e.into()))?;
        std::fs::write(dir.join("setup.json"), setup).map_err(|e| io("setup.json", e))?;
        std::fs::write(dir.join("wrench.csv"), self.wrench_csv()).map_err(|e| io("wrench.csv", e))?;
        std::fs::write(dir.join("tcp.csv"), self.tcp_csv()).map_err(|e| io("tcp.csv", e))?;
        Ok(())
    }
}
