//! `pathsnap_cell`: the whole drilling cell -- plant, controller, synthetic operator and drill
//! ([`pathsnap_sim::Cell`]) driven by a Rhai scenario ([`pathsnap_scripting::Scenario`]) -- as
//! an FMI 2.0 Co-Simulation FMU. It has no inputs: the scenario is the experiment; the FMU
//! steps it and exposes its signals (every variable: `docs/fmu-variables.md`, generated from
//! the table; [`MAX_PATHS`] path slots as in the controller FMU). The parameters `scenario`
//! (empty = [`DEFAULT_SCENARIO`]), `set` (`pathsnap run --set` overrides), `seed` and
//! `out_dir` (empty: no files) are read at `fmi2ExitInitializationMode`.
//!
//! One tick (1 ms, the scenario's `dt`, checked) is one cell step; the outputs are those after
//! the last step, at `t = 0` the cell's initial state (plant at rest at the start joints,
//! every signal and wrench 0, the initial controller mode). The scenario's clock starts at the
//! experiment's start time.
//!
//! Execution model: the Rhai engine is not `Send`, so `fmi2ExitInitializationMode` starts a
//! worker thread that loads and runs the scenario with a step hook sending each step's
//! outputs through a bounded channel: the worker runs up to [`RUN_AHEAD`] steps ahead (the
//! cell has no inputs, so the master cannot change a step it has not reached). The FMU keeps
//! one step in hand, so at the last step it knows the script has ended (`scenario_done`, the
//! final `expectations_failed`). Initialization waits for the first step: a missing scenario,
//! a bad `set` entry or an early script error fail it with `fmi2Error` and a logged reason.
//! After the end `fmi2DoStep` is `fmi2Discard`; a script failing while running makes that step
//! `fmi2Error` with `file:line:column: reason`. `fmi2Terminate`, `fmi2Reset` and
//! `fmi2FreeInstance` stop and join the worker; a panic there is caught and is `fmi2Error`.
//! The outputs equal the native run of the same scenario, seed and overrides ([`run_native`])
//! bit for bit. A script that ends without a step is done at initialization (outputs all 0,
//! `scenario_done` true, the first `fmi2DoStep` discarded).
//!
//! Logging: the cell's events in `logScenario` (info), failed expectations and warnings as
//! `fmi2Warning`, the end with its outcome. No FMU state. The resources hold the repository's
//! scenarios ([`BUNDLED_FILES`], compiled in from `scenarios/`, a test checks none is left
//! out) and [`SWEEP_SCENARIO`].

use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;

use nalgebra::SVector;
use pathsnap_fmu::adapter::{Access, Get, Rows};
use pathsnap_fmu::ffi::fmi2Status;
use pathsnap_fmu::files::{locate, Found};
use pathsnap_fmu::params::{ParamStore, Parametrized};
use pathsnap_fmu::{
    Causality, DefaultExperiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StepError, Tick, ValueRef,
    Variable,
};
use pathsnap_models::{iiwa14, spatial::quat_wxyz};
use pathsnap_plant::{Plant, PlantState};
use pathsnap_scripting::{ErrorKind, Limits, Override, RunOptions, RunReport, Scenario, StepHook};
use pathsnap_sim::{Cell, EventLevel};

use crate::controller::{MAX_PATHS, TICK};
use crate::slots::{path_weights, six, WRENCH, WXYZ, XYZ};

/// The scenario when `scenario` is empty (resources-relative).
pub const DEFAULT_SCENARIO: &str = "scenarios/path_switch_drilling.rhai";

/// The default experiment's stop time \[s\]: just inside [`DEFAULT_SCENARIO`], which ends at
/// 61.08 s (after the third hole's retract), so that a default run ends with `fmi2OK`: a step
/// past the scenario's end is `fmi2Discard`, which FMU checkers count as an error, and a stop
/// time on the last step itself would depend on how a master accumulates its time. Run to
/// the scenario's end (or past it, ending in `fmi2Discard`) to see `scenario_done`. A test
/// checks that the stop time stays inside the scenario, and at most 0.5 s before its end.
pub const DEFAULT_STOP_TIME: f64 = 61.0;

/// The parameters every output's initial value depends on (`ModelStructure/InitialUnknowns`).
pub const INITIAL_DEPENDENCIES: [&str; 3] = ["scenario", "set", "seed"];

/// Log category of the scenario's events.
pub const LOG_SCENARIO: &str = "logScenario";

/// How many steps the worker may compute beyond the master's last communication point: the
/// step the FMU holds in hand, the channel's `RUN_AHEAD - 2` and the one the worker has just
/// computed while it waits to send it. The cell has no inputs, so running ahead changes no
/// output; it lets the worker step at its own pace instead of waiting for each tick (a thread
/// hand-over per step costs more than the step itself). Only a recording (`out_dir`) shows
/// it: it may extend up to this many steps past the master's last communication point.
pub const RUN_AHEAD: usize = 64;

/// Name of the worker threads (`/proc/<pid>/task/<tid>/comm`).
pub const WORKER_THREAD_NAME: &str = "pathsnap-cell";

macro_rules! bundled {
    ($($rel:literal),+ $(,)?) => {
        &[$(($rel, include_str!(concat!("../../../", $rel)))),+]
    };
}

/// The repository's scenario files as the archive's resources carry them: `(path relative to
/// the resources directory = to the repository root, contents)`.
pub const BUNDLED_FILES: &[(&str, &str)] = bundled![
    "scenarios/README.md",
    "scenarios/path_switch_drilling.rhai",
    "scenarios/snap_in_drilling.rhai",
    "scenarios/teach_in.rhai",
    "scenarios/regression/joint_limit_approach.rhai",
    "scenarios/regression/mode_changes.rhai",
    "scenarios/regression/model_mismatch.rhai",
    "scenarios/regression/near_singular.rhai",
    "scenarios/regression/no_switch_drill_vibration.rhai",
    "scenarios/regression/no_switch_nothing.rhai",
    "scenarios/regression/no_switch_weak_push.rhai",
    "scenarios/regression/orientation_snap.rhai",
    "scenarios/regression/payload_cog.rhai",
    "scenarios/regression/payload_mass.rhai",
    "scenarios/regression/snap_in.rhai",
    "scenarios/regression/snap_out_rotation.rhai",
    "scenarios/regression/snap_out_translation.rhai",
    "scenarios/regression/switch.rhai",
    "scenarios/tasks/reference_tasks.json",
];

/// The Snap-In release scenario of `examples/fmpy_sweep.py` (`fmu/fmus/scenarios/`), bundled as
/// `scenarios/sweep/snap_in_release.rhai`.
pub const SWEEP_SCENARIO: (&str, &str) = (
    "scenarios/sweep/snap_in_release.rhai",
    include_str!("../scenarios/snap_in_release.rhai"),
);

/// Every scenario file of the archive (resources-relative path, contents).
pub fn resource_files() -> impl Iterator<Item = (&'static str, &'static str)> {
    BUNDLED_FILES.iter().copied().chain(std::iter::once(SWEEP_SCENARIO))
}

/// The embedded copy of a resources-relative file, if bundled.
pub fn bundled(rel: &str) -> Option<&'static str> {
    let rel = rel.trim_start_matches("./");
    resource_files().find(|(p, _)| *p == rel).map(|(_, text)| text)
}

/// Why a native run of the cell, or the setup of the cell FMU's run, failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// An entry (1-based) of the `set` parameter is not `NAME=VALUE`.
    #[error("parameter 'set', entry {entry} ({text:?}): {reason}")]
    SetEntry {
        /// The entry, 1-based.
        entry: usize,
        /// Its text.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The scenario's control period is not the FMU's tick.
    #[error(
        "the scenario's control period is dt = {dt} s, but the cell FMU steps the cell at its tick of {} s: \
         remove the dt setting (from 'set' or the script's configure)",
        TICK
    )]
    Period {
        /// The scenario's period \[s\].
        dt: f64,
    },
    /// The plant of the cell's configuration could not be built (`what`: which part).
    #[error("{what}: {reason}")]
    Plant {
        /// `plant model` or `initial plant`.
        what: &'static str,
        /// The error.
        reason: String,
    },
    /// The scenario could not be loaded, or its run could not start.
    #[error("{0}")]
    Scenario(String),
    /// A relative scenario path is in none of the places looked at.
    #[error(
        "no such file; a relative path is looked up in the working directory, then in the FMU's resources \
         (looked in {}); the FMU bundles the repository's scenarios/ (e.g. scenarios/regression/switch.rhai)",
        .looked.join(" and ")
    )]
    NotFound {
        /// The places looked at.
        looked: Vec<String>,
    },
}

/// Parses the `set` parameter: `NAME=VALUE` entries separated by `;` (blank entries are
/// skipped), each exactly as `pathsnap run --set NAME=VALUE`.
pub fn parse_set(value: &str) -> Result<Vec<Override>, CellError> {
    value
        .split(';')
        .enumerate()
        .filter(|(_, e)| !e.trim().is_empty())
        .map(|(i, e)| {
            Override::parse(e.trim()).map_err(|m| CellError::SetEntry {
                entry: i + 1,
                text: e.trim().to_string(),
                reason: m.to_string(),
            })
        })
        .collect()
}

/// A message for the FMU's log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// The FMI log category the message goes to.
    pub level: EventLevel,
    /// The message.
    pub text: String,
}

impl LogLine {
    /// A cell event as the FMU logs it: `t = 1.234 s, source: message`.
    pub fn of(e: &pathsnap_sim::Event) -> LogLine {
        LogLine {
            level: e.level,
            text: format!("t = {:.3} s, {}: {}", e.t, e.source, e.message),
        }
    }
}

/// Every output of the cell FMU at one communication point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CellOutputs {
    /// Cell time \[s\] (0 at the start of the scenario).
    pub t: f64,
    /// TCP position \[m\] (base frame).
    pub tcp_pos: [f64; 3],
    /// TCP orientation (w, x, y, z), w >= 0.
    pub tcp_quat: [f64; 4],
    /// Joint positions \[rad\] (the plant's measurement).
    pub q: [f64; 7],
    /// The controller's mode code (the `mode` codes of the controller FMU).
    pub mode: i32,
    /// The active path, 1-based, 0 = none.
    pub active_path: i32,
    /// Number of paths of the scenario.
    pub n_paths: i32,
    /// Each path's Snap-In weight `mu_i` (4.11) (entries beyond `n_paths` are 0).
    pub mu: [f64; MAX_PATHS],
    /// Each path's Path Switch belief (4.35).
    pub belief: [f64; MAX_PATHS],
    /// Each path's distance `d_t` from the TCP \[m\].
    pub distance: [f64; MAX_PATHS],
    /// Each path's weighted transversal spring force `mu_t |K_t e_t|` \[N\] (Snap-In; 0 otherwise).
    pub attraction: [f64; MAX_PATHS],
    /// A Path Switch transition is running.
    pub in_transition: bool,
    /// The operator's wrench on the TCP `[force; torque]` [N, Nm] (base frame).
    pub f_operator: [f64; 6],
    /// The drill's wrench on the TCP `[force; torque]` [N, Nm] (base frame).
    pub f_drill: [f64; 6],
    /// The controller's estimate of the external TCP wrench [N, Nm].
    pub f_est: [f64; 6],
    /// Holes drilled through so far.
    pub holes_drilled: i32,
    /// Completed Path Switches so far.
    pub switch_count: i32,
    /// Snap-Ins (a weight above 0.95) so far.
    pub snap_count: i32,
    /// The scenario's expectations that failed so far.
    pub expectations_failed: i32,
    /// The scenario's script has ended.
    pub scenario_done: bool,
}

fn count(n: usize) -> i32 {
    i32::try_from(n).unwrap_or(i32::MAX)
}

impl CellOutputs {
    /// Before initialization: every output 0 (`tcp_quat` = (1, 0, 0, 0)).
    pub fn initial() -> Self {
        Self {
            tcp_quat: [1.0, 0.0, 0.0, 0.0],
            ..Self::default()
        }
    }

    /// The cell's state at `t = 0`, reconstructed from its configuration (the hook first sees
    /// the cell after its first step): the plant at rest at `q0` exactly as [`Cell::new`]
    /// builds it, the mode of the first step (a script may change the configured one before
    /// it), every signal and wrench 0.
    pub fn at_start(cell: &Cell) -> Result<Self, CellError> {
        let c = cell.config();
        let plant_error = |what, e: &dyn std::fmt::Display| CellError::Plant {
            what,
            reason: e.to_string(),
        };
        let model = iiwa14(c.plant_inertia, c.tool).map_err(|e| plant_error("plant model", &e))?;
        let mut plant_cfg = c.plant.clone();
        plant_cfg.sensor_noise.seed = c.seed;
        let plant = Plant::new(model, plant_cfg, PlantState::at_rest(SVector::from(c.q0)))
            .map_err(|e| plant_error("initial plant", &e))?;
        let o = plant.output();
        Ok(Self {
            tcp_pos: o.tcp_pos.into(),
            tcp_quat: quat_wxyz(&o.tcp_rot),
            q: std::array::from_fn(|i| o.q[i]),
            mode: cell.controller().mode().code(),
            n_paths: count(cell.paths().len()),
            ..Self::initial()
        })
    }

    /// The outputs after a step (`expectations_failed` is kept by [`CellObserver`]).
    pub fn of(cell: &Cell) -> Self {
        let ctrl = cell.controller();
        let o = cell.plant().output();
        let s = ctrl.signals();
        let n = s.paths.len().min(MAX_PATHS);
        let mut distance = [0.0; MAX_PATHS];
        let mut attraction = [0.0; MAX_PATHS];
        for i in 0..n {
            distance[i] = s.paths[i].d_t;
            attraction[i] = s.paths[i].attraction_t;
        }
        let w_op = cell.operator_wrench().total;
        let w_drill = cell.drill_output().wrench;
        Self {
            t: cell.t(),
            tcp_pos: o.tcp_pos.into(),
            tcp_quat: quat_wxyz(&o.tcp_rot),
            q: std::array::from_fn(|i| o.q[i]),
            mode: ctrl.mode().code(),
            active_path: crate::slots::active_slot(s),
            n_paths: count(cell.paths().len()),
            mu: std::array::from_fn(|i| s.path_weight(i)),
            belief: std::array::from_fn(|i| s.path_belief(i)),
            distance,
            attraction,
            in_transition: s.switching(),
            f_operator: std::array::from_fn(|i| w_op[i]),
            f_drill: std::array::from_fn(|i| w_drill[i]),
            f_est: s.f_est,
            holes_drilled: i32::try_from(cell.holes_drilled()).unwrap_or(i32::MAX),
            switch_count: count(cell.switches().iter().filter(|s| s.completed).count()),
            snap_count: count(cell.snaps().iter().filter(|s| s.event == "in").count()),
            expectations_failed: 0,
            scenario_done: false,
        }
    }

    /// The outputs of the scenario's last step once the run has ended: `scenario_done` and the
    /// final count of failed expectations (including those after the last step).
    pub fn finish(&mut self, report: &RunReport) {
        self.scenario_done = true;
        self.expectations_failed = i32::try_from(report.summary.expectations.failed).unwrap_or(i32::MAX);
    }

    /// Every output as `(name, value)` in the order of the FMU's variable table (Integers and
    /// Booleans as numbers), e.g. for CSV files.
    pub fn named_values(&self) -> Vec<(String, f64)> {
        let fmu = CellFmu::showing(*self);
        let r = rows();
        let mut out = Vec::new();
        for (vr, v) in (0..).zip(r.table().iter()) {
            if v.causality != Causality::Output {
                continue;
            }
            let value = r
                .get_real(&fmu, vr)
                .or_else(|_| r.get_integer(&fmu, vr).map(f64::from))
                .or_else(|_| r.get_boolean(&fmu, vr).map(|b| f64::from(u8::from(b))));
            if let Ok(x) = value {
                out.push((v.name.clone(), x));
            }
        }
        out
    }
}

/// What the step hook sees of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The outputs at `t = 0` (on the first step only).
    pub start: Option<CellOutputs>,
    /// The outputs after the step.
    pub outputs: CellOutputs,
    /// The cell's events since the previous step.
    pub events: Vec<LogLine>,
}

/// Follows a run step by step (the cell FMU's step hook, and [`run_native`]): the outputs, the
/// new events and the failed expectations so far.
#[derive(Debug, Clone, Default)]
pub struct CellObserver {
    steps: u64,
    events_seen: usize,
    expectations_failed: i32,
}

impl CellObserver {
    /// Observes the cell after a step. Fails if the cell does not step at the FMU's tick.
    pub fn observe(&mut self, cell: &Cell) -> Result<Observation, CellError> {
        let mut events = Vec::new();
        let start = if self.steps == 0 {
            if cell.dt() != TICK {
                return Err(CellError::Period { dt: cell.dt() });
            }
            if cell.paths().len() > MAX_PATHS {
                events.push(LogLine {
                    level: EventLevel::Warning,
                    text: format!(
                        "the cell has {} paths; the per-path outputs show the first {MAX_PATHS}",
                        cell.paths().len()
                    ),
                });
            }
            Some(CellOutputs::at_start(cell)?)
        } else {
            None
        };
        self.steps += 1;
        for e in cell.events().get(self.events_seen..).unwrap_or_default() {
            if e.source == "expect" && e.level == EventLevel::Error {
                self.expectations_failed = self.expectations_failed.saturating_add(1);
            }
            events.push(LogLine::of(e));
        }
        self.events_seen = cell.events().len();
        let mut outputs = CellOutputs::of(cell);
        outputs.expectations_failed = self.expectations_failed;
        Ok(Observation { start, outputs, events })
    }

    /// Events logged so far.
    pub fn events_seen(&self) -> usize {
        self.events_seen
    }
}

/// Runs `scenario` natively on this thread with the `set` overrides (as the `set` parameter),
/// `seed` and a step hook, recording nothing.
pub fn run_hooked(scenario: &Path, set: &str, seed: u64, hook: StepHook) -> Result<RunReport, CellError> {
    let overrides = parse_set(set)?;
    let sc = Scenario::load(scenario).map_err(|e| CellError::Scenario(e.to_string()))?;
    sc.run(RunOptions {
        record: false,
        seed: Some(seed),
        overrides,
        step_hook: Some(hook),
        ..RunOptions::default()
    })
    .map_err(|e| CellError::Scenario(e.to_string()))
}

/// A native run of a scenario as the cell FMU runs it (through [`Scenario::run`] with a step
/// hook on the calling thread): the outputs at `t = 0` and after every step, the last one
/// finished with [`CellOutputs::finish`] if the script ended by itself.
#[derive(Debug)]
pub struct NativeRun {
    /// The outputs at `t = 0` and after every step.
    pub rows: Vec<CellOutputs>,
    /// The run's report (summary, events, why it stopped).
    pub report: RunReport,
}

/// Runs `scenario` natively with the `set` overrides and `seed`, for at most `max_steps` steps
/// (the hook then stops the run, as `fmi2Terminate` does), recording nothing: the reference
/// the FMU-in-the-loop tests compare against.
pub fn run_native(scenario: &Path, set: &str, seed: u64, max_steps: Option<u64>) -> Result<NativeRun, CellError> {
    use std::cell::RefCell;
    use std::rc::Rc;
    let rows = Rc::new(RefCell::new(Vec::<CellOutputs>::new()));
    let failure = Rc::new(RefCell::new(None::<CellError>));
    let (r, f) = (rows.clone(), failure.clone());
    let mut observer = CellObserver::default();
    let mut steps = 0u64;
    let hook: StepHook = Box::new(move |cell: &Cell| match observer.observe(cell) {
        Ok(obs) => {
            let mut rows = r.borrow_mut();
            rows.extend(obs.start);
            rows.push(obs.outputs);
            steps += 1;
            max_steps.is_none_or(|m| steps < m)
        }
        Err(e) => {
            *f.borrow_mut() = Some(e);
            false
        }
    });
    let report = run_hooked(scenario, set, seed, hook)?;
    if let Some(e) = failure.borrow_mut().take() {
        return Err(e);
    }
    let mut rows = rows.take();
    let stopped = matches!(&report.error, Some(e) if e.kind == ErrorKind::Interrupted);
    if !stopped {
        if let Some(last) = rows.last_mut() {
            last.finish(&report);
        }
    }
    Ok(NativeRun { rows, report })
}

// ------------------------------------------------------------------------------- variables

type A = Access<CellFmu>;

/// The variable table with every row's getter and setter, built once.
fn rows() -> &'static Rows<CellFmu> {
    static ROWS: std::sync::OnceLock<Rows<CellFmu>> = std::sync::OnceLock::new();
    ROWS.get_or_init(table)
}

fn wrench_element(i: usize, whose: &str) -> (&'static str, String) {
    let (unit, what) = six(i, WRENCH);
    (unit, format!("{whose}, {what} in the base frame"))
}

fn table() -> Rows<CellFmu> {
    let mut b = Rows::new("pathsnap_cell");
    b.time("Simulation time (the scenario's clock starts at the start time)");
    b.param(Variable::string("scenario").fixed_parameter("").description(format!(
        "Scenario .rhai file: absolute, or relative to the FMU's resources directory (which holds the \
         repository's scenarios/, e.g. scenarios/regression/switch.rhai, and {}); empty = {DEFAULT_SCENARIO}",
        SWEEP_SCENARIO.0
    )));
    b.param(Variable::string("set").fixed_parameter("").description(
        "Overrides NAME=VALUE separated by ';', exactly as `pathsnap run --set`: settings (snap.c_t=4, \
         switch.b_th=0.7, operator.hand.stiffness=400, ...) or the script's variables (push_force=60)",
    ));
    b.param(
        Variable::integer("seed")
            .fixed_parameter(0)
            .min(0)
            .description("Seed of the run (drill noise, tremor, sensor noise), as `pathsnap run --seed`"),
    );
    b.param(Variable::string("out_dir").fixed_parameter("").description(
        "Empty = write no files; else a directory (absolute, or relative to the working directory) for \
         run.mcap, summary.json and the files the script writes",
    ));

    // No output depends on an input (the cell has none). The initial outputs (after
    // fmi2ExitInitializationMode: the scenario's first step) depend on the scenario and how it
    // is run; `out_dir` only says where files go.
    let out = |v: Variable| {
        v.output()
            .depends_on_none()
            .initial_depends_on(INITIAL_DEPENDENCIES.map(str::to_string))
    };
    let int_out = |name: &str| out(Variable::integer(name));
    let bool_out = |name: &str| out(Variable::boolean(name).discrete());
    let real = |name: &str| out(Variable::real(name));
    b.array(
        real("tcp_pos").unit("m"),
        3,
        A::real(|m, i| Ok(m.outputs.tcp_pos[i])),
        |i, v| v.description(format!("Plant TCP position {} in the base frame", XYZ[i])),
    );
    b.array(
        real("tcp_quat").unit("1"),
        4,
        A::real(|m, i| Ok(m.outputs.tcp_quat[i])),
        |i, v| {
            v.description(format!(
                "Plant TCP orientation quaternion, component {} (w, x, y, z; w >= 0)",
                WXYZ[i]
            ))
        },
    );
    b.numbered(
        real("q").unit("rad"),
        7,
        A::real(|m, i| Ok(m.outputs.q[i])),
        "Plant position of joint {}",
    );
    b.add(
        int_out("mode").description(
            "Controller mode of the last step: 0 gravity compensation, 1 Path Snap-In, 2 Orientation Snap, 3 Path \
             Switch, 4 path following (the controller FMU's encoding)",
        ),
        A::integer(|m, _| Ok(m.outputs.mode)),
    );
    b.add(
        int_out("active_path").description(
            "Active path (1-based; 0 = none), as the controller FMU's: Snap-In the path whose weight exceeds 0.5, \
             Path Switch the path followed (0 during a transition), path following its path",
        ),
        A::integer(|m, _| Ok(m.outputs.active_path)),
    );
    b.add(
        int_out("n_paths").description("Number of the cell's task paths (the used entries of the per-path outputs)"),
        A::integer(|m, _| Ok(m.outputs.n_paths)),
    );
    let (mu, belief): (Get<CellFmu, f64>, Get<CellFmu, f64>) =
        (|m, i| Ok(m.outputs.mu[i]), |m, i| Ok(m.outputs.belief[i]));
    path_weights(&mut b, real, mu, belief);
    let distance = A::real(|m, i| Ok(m.outputs.distance[i]));
    let about = "Distance of the TCP from path {} (path modes; 0 otherwise and if unused)";
    b.numbered(real("distance").unit("m"), MAX_PATHS, distance, about);
    let attraction = A::real(|m, i| Ok(m.outputs.attraction[i]));
    let about = "Snap-In attraction toward path {}: the weighted transversal spring force mu_t |K_t e_t| (path \
        modes; 0 otherwise)";
    b.numbered(real("attraction").unit("N"), MAX_PATHS, attraction, about);
    b.add(
        bool_out("in_transition").description("Path Switch: a transition between paths runs"),
        A::boolean(|m, _| Ok(m.outputs.in_transition)),
    );
    b.array(
        real("f_operator"),
        6,
        A::real(|m, i| Ok(m.outputs.f_operator[i])),
        |i, v| {
            let (unit, what) = wrench_element(
                i,
                "Operator's wrench at the TCP during the last step (grip, pushes, tremor)",
            );
            v.unit(unit).description(what)
        },
    );
    b.array(real("f_drill"), 6, A::real(|m, i| Ok(m.outputs.f_drill[i])), |i, v| {
        let (unit, what) = wrench_element(i, "Wrench of the workpiece on the drill bit during the last step");
        v.unit(unit).description(what)
    });
    b.array(real("f_est"), 6, A::real(|m, i| Ok(m.outputs.f_est[i])), |i, v| {
        let (unit, what) = wrench_element(i, "Controller's momentum-observer estimate of the external TCP wrench");
        v.unit(unit).description(what)
    });
    b.add(
        int_out("holes_drilled").description("Holes drilled through so far"),
        A::integer(|m, _| Ok(m.outputs.holes_drilled)),
    );
    b.add(
        int_out("switch_count").description("Completed Path Switches so far"),
        A::integer(|m, _| Ok(m.outputs.switch_count)),
    );
    b.add(
        int_out("snap_count").description("Snap-Ins so far (a path's weight rose above 0.95)"),
        A::integer(|m, _| Ok(m.outputs.snap_count)),
    );
    b.add(
        int_out("expectations_failed")
            .description("Failed expectations of the script so far (at the scenario's last step: the final count)"),
        A::integer(|m, _| Ok(m.outputs.expectations_failed)),
    );
    b.add(
        bool_out("scenario_done").description(
            "The script has ended after this step: the scenario's last communication point (later steps are \
             discarded)",
        ),
        A::boolean(|m, _| Ok(m.outputs.scenario_done)),
    );
    b
}

// ---------------------------------------------------------------------------------- worker

/// The end of a run, as the worker reports it.
#[derive(Debug, Clone, PartialEq)]
struct Finished {
    /// Cell time at the end [s].
    t: f64,
    outcome: String,
    /// The error that ended the run (`file:line:column: reason`), and its kind.
    error: Option<(ErrorKind, String)>,
    passed: u64,
    failed: u64,
    messages: Vec<String>,
    /// Events after the last observed step.
    tail_events: Vec<LogLine>,
    /// The final count of failed expectations for the last step's outputs.
    final_failed: i32,
}

impl Finished {
    fn of(report: &RunReport, events_seen: usize) -> Finished {
        let e = &report.summary.expectations;
        Finished {
            t: report.summary.sim_time_s,
            outcome: report.summary.outcome.clone(),
            error: report.error.as_ref().map(|e| (e.kind, e.to_string())),
            passed: e.passed,
            failed: e.failed,
            messages: e.messages.clone(),
            tail_events: report
                .events
                .get(events_seen..)
                .unwrap_or_default()
                .iter()
                .map(LogLine::of)
                .collect(),
            final_failed: i32::try_from(e.failed).unwrap_or(i32::MAX),
        }
    }

    fn summary(&self) -> String {
        let mut s = format!(
            "scenario finished at t = {} s: {}; expectations: {} passed, {} failed",
            self.t, self.outcome, self.passed, self.failed
        );
        if !self.messages.is_empty() {
            s.push_str(&format!(" ({})", self.messages.join("; ")));
        }
        s
    }
}

/// Worker -> FMU.
#[derive(Debug)]
enum FromWorker {
    /// The outputs at `t = 0` (sent just before the first step's).
    Start(Box<CellOutputs>),
    /// A step's outputs and the events since the previous one.
    Step(Box<CellOutputs>, Vec<LogLine>),
    /// The run ended.
    Finished(Box<Finished>),
    /// The run could not start, the hook failed, or the worker panicked.
    Failed(String),
}

/// Where the scenario comes from.
#[derive(Debug, Clone, PartialEq)]
enum Source {
    File(PathBuf),
    /// The embedded copy of a bundled file (no resources directory): path for messages, text.
    Embedded(PathBuf, &'static str),
}

/// Everything the worker needs (all `Send`).
#[derive(Debug, Clone)]
struct Job {
    source: Source,
    overrides: Vec<Override>,
    seed: u64,
    out_dir: Option<PathBuf>,
}

type JobBody = Box<dyn FnOnce(Job, SyncSender<FromWorker>) -> FromWorker + Send>;

/// The scenario run on the worker thread: load, run with the sending hook, report the end.
fn run_scenario(job: Job, tx: SyncSender<FromWorker>) -> FromWorker {
    let loaded = match &job.source {
        Source::File(p) => Scenario::load(p),
        Source::Embedded(p, text) => Scenario::compile(p, text, Limits::default()),
    };
    let shown = match &job.source {
        Source::File(p) | Source::Embedded(p, _) => p.display().to_string(),
    };
    let sc = match loaded {
        Ok(s) => s,
        Err(e) => return FromWorker::Failed(format!("parameter 'scenario' ({shown}): {e}")),
    };
    let seen = std::rc::Rc::new(std::cell::Cell::new(0usize));
    let seen_by_hook = seen.clone();
    let hook_tx = tx.clone();
    let mut observer = CellObserver::default();
    let hook: StepHook = Box::new(move |cell: &Cell| {
        let obs = match observer.observe(cell) {
            Ok(o) => o,
            Err(e) => {
                let _ = hook_tx.send(FromWorker::Failed(format!("scenario {shown}: {e}")));
                return false;
            }
        };
        seen_by_hook.set(observer.events_seen());
        if let Some(start) = obs.start {
            if hook_tx.send(FromWorker::Start(Box::new(start))).is_err() {
                return false;
            }
        }
        // Blocks while RUN_AHEAD steps wait unread; a dropped receiver (the FMU stopped the
        // run) ends the run.
        hook_tx
            .send(FromWorker::Step(Box::new(obs.outputs), obs.events))
            .is_ok()
    });
    let record = job.out_dir.is_some();
    let report = sc.run(RunOptions {
        out_dir: job.out_dir.clone(),
        record,
        seed: Some(job.seed),
        overrides: job.overrides,
        step_hook: Some(hook),
        ..RunOptions::default()
    });
    match report {
        Ok(r) => FromWorker::Finished(Box::new(Finished::of(&r, seen.get()))),
        Err(e) => FromWorker::Failed(match (e.kind, &job.out_dir) {
            (ErrorKind::Io, Some(dir)) => format!("parameter 'out_dir' ({}): {e}", dir.display()),
            _ => format!("parameter 'set': {e}"),
        }),
    }
}

/// The worker thread of a run.
type Worker = pathsnap_fmu::worker::Worker<FromWorker>;

/// Starts the worker of `job` running `body` (the scenario run, or a test's stand-in).
fn spawn(job: Job, body: JobBody) -> Result<Worker, FmuError> {
    let panicked = |m: String| FromWorker::Failed(format!("the scenario worker thread panicked: {m}"));
    Worker::spawn(WORKER_THREAD_NAME, RUN_AHEAD - 2, move |tx| body(job, tx), panicked)
}

/// The worker's next message (a vanished worker is a failure).
fn recv(worker: &Worker) -> FromWorker {
    worker
        .recv()
        .unwrap_or_else(|| FromWorker::Failed("the scenario worker thread ended without reporting (a bug)".to_string()))
}

// ------------------------------------------------------------------------------------- FMU

/// The running scenario: its worker and the step in hand.
struct Run {
    worker: Worker,
    pending: Option<FromWorker>,
}

/// The cell FMU.
pub struct CellFmu {
    params: ParamStore,
    resources: Option<PathBuf>,
    logger: Logger,
    outputs: CellOutputs,
    run: Option<Run>,
    /// The end of the run, once known.
    finished: Option<Box<Finished>>,
    /// Test hook: replaces the scenario run on the worker.
    body: Option<JobBody>,
}

impl std::fmt::Debug for CellFmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CellFmu")
            .field("params", &self.params)
            .field("outputs", &self.outputs)
            .field("running", &self.run.is_some())
            .finish_non_exhaustive()
    }
}

/// Where the scenario `rel` comes from, and how it was found (for the log):
///
/// 1. an absolute path: that file;
/// 2. a relative path: the master's working directory `cwd` if the file exists there, else
///    the FMU's resources directory `resources` (which holds the repository's `scenarios/`),
///    else the copy of a bundled file compiled into the library (a master that gives no
///    resource location).
///
/// The error names every place looked at.
fn resolve_scenario(rel: &str, cwd: Option<&Path>, resources: Option<&Path>) -> Result<(Source, String), CellError> {
    let dirs = [("the working directory", cwd), ("the FMU's resources", resources)];
    match locate(rel, &dirs) {
        Ok(Found { path, dir: None, .. }) => {
            let how = format!("absolute path {}", path.display());
            Ok((Source::File(path), how))
        }
        Ok(Found {
            path,
            dir: Some(dir),
            missed,
        }) => {
            let mut how = format!("found in {dir}: {}", path.display());
            if !missed.is_empty() {
                how.push_str(&format!(" (not in {})", missed.join(", ")));
            }
            Ok((Source::File(path), how))
        }
        Err(looked) => match bundled(rel) {
            Some(text) => {
                let not_in = if looked.is_empty() {
                    "the working directory".to_string()
                } else {
                    looked.join(", ")
                };
                let how =
                    format!("running the copy compiled into the FMU (fmuResourceLocation not given; not in {not_in})");
                Ok((Source::Embedded(PathBuf::from(rel), text), how))
            }
            None if looked.is_empty() => Err(CellError::NotFound {
                looked: vec!["no working directory and no resources directory".to_string()],
            }),
            None => Err(CellError::NotFound { looked }),
        },
    }
}

impl Parametrized for CellFmu {
    pathsnap_fmu::params_in!(params);
    /// Nothing to follow: the cell reads its parameters at `fmi2ExitInitializationMode`.
    fn parameter_changed(&mut self, _: ValueRef) -> Result<(), FmuError> {
        Ok(())
    }
}

impl CellFmu {
    /// An FMU at rest (nothing running) that shows `outputs`.
    fn showing(outputs: CellOutputs) -> CellFmu {
        CellFmu {
            params: rows().defaults(),
            resources: None,
            logger: Logger::disabled(),
            outputs,
            run: None,
            finished: None,
            body: None,
        }
    }

    /// The scenario source, the overrides and the output directory from the parameters.
    fn job(&self) -> Result<Job, FmuError> {
        let (value, set) = (self.params.string("scenario")?.trim(), self.params.string("set")?);
        let rel = if value.is_empty() { DEFAULT_SCENARIO } else { value };
        let (source, how) = resolve_scenario(rel, std::env::current_dir().ok().as_deref(), self.resources.as_deref())
            .map_err(|e| FmuError::new(format!("parameter 'scenario' = '{value}': {e}")))?;
        self.logger.info(LOG_SCENARIO, &format!("scenario '{rel}': {how}"));
        let overrides = parse_set(set).map_err(|e| FmuError::new(e.to_string()))?;
        let seed = self.params.integer("seed")?;
        let seed =
            u64::try_from(seed).map_err(|_| FmuError::new(format!("parameter 'seed' = {seed} (allowed: >= 0)")))?;
        let out_dir = self.params.string("out_dir")?.trim();
        let out_dir = (!out_dir.is_empty()).then(|| PathBuf::from(out_dir));
        Ok(Job {
            source,
            overrides,
            seed,
            out_dir,
        })
    }

    fn stop(&mut self) {
        if let Some(mut run) = self.run.take() {
            run.worker.stop();
        }
    }

    fn log_events(&self, events: &[LogLine]) {
        for e in events {
            let status = match e.level {
                EventLevel::Info => fmi2Status::fmi2OK,
                EventLevel::Warning | EventLevel::Error => fmi2Status::fmi2Warning,
            };
            self.logger.log(status, LOG_SCENARIO, &e.text);
        }
    }

    /// The run has ended (known one step ahead): log it, remember it.
    fn ended(&mut self, f: Box<Finished>) {
        self.log_events(&f.tail_events);
        let status = if f.failed > 0 || f.error.is_some() {
            fmi2Status::fmi2Warning
        } else {
            fmi2Status::fmi2OK
        };
        self.logger.log(status, LOG_SCENARIO, &f.summary());
        self.finished = Some(f);
    }

    /// Takes a message that ends the run (start-up or after the last step).
    fn failure(msg: FromWorker) -> Option<FmuError> {
        match msg {
            FromWorker::Failed(m) => Some(FmuError::new(m)),
            FromWorker::Finished(f) => f.error.as_ref().map(|(_, e)| FmuError::new(format!("scenario: {e}"))),
            _ => None,
        }
    }

    /// `next` is the message after the step in hand: if the run ended there, the step in hand
    /// is the scenario's last (its outputs get `scenario_done` and the final count of failed
    /// expectations). Returns what to keep pending.
    fn look_ahead(&mut self, next: FromWorker) -> Result<FromWorker, FmuError> {
        match next {
            FromWorker::Finished(f) => {
                self.outputs.scenario_done = true;
                self.outputs.expectations_failed = f.final_failed;
                self.ended(f.clone());
                Ok(FromWorker::Finished(f))
            }
            FromWorker::Start(_) => Err(FmuError::new(
                "pathsnap_cell: the worker restarted the scenario (a bug)",
            )),
            other => Ok(other),
        }
    }
}

impl FmuModel for CellFmu {
    const MODEL_IDENTIFIER: &'static str = "pathsnap_cell";

    pathsnap_fmu::table_accessors!(rows());

    fn model_info() -> ModelInfo {
        ModelInfo::new("pathsnap drilling cell", TICK, rows().table().clone())
            .with_description(
                "The pathsnap drilling cell -- KUKA LBR iiwa 14 plant with drill, path-following impedance \
                 controller (Path Snap-In, Orientation Snap, Path Switch), synthetic operator and drill model -- \
                 driven by a Rhai scenario (default: Path Switch drilling of three holes); one 1 ms tick = one \
                 control step",
            )
            .with_fmu_state(false, false)
            .with_log_category(
                LOG_SCENARIO,
                "Scenario events: snaps, switches, drilling, script notes, failed expectations, the end of the run",
            )
            .with_default_experiment(DefaultExperiment::span(0.0, DEFAULT_STOP_TIME, TICK))
    }

    fn instantiate(ctx: &InstantiateContext<'_>) -> Result<Self, FmuError> {
        Ok(CellFmu {
            params: rows().defaults(),
            resources: ctx.resources.map(Path::to_path_buf),
            logger: ctx.logger.clone(),
            outputs: CellOutputs::initial(),
            run: None,
            finished: None,
            body: None,
        })
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.stop();
        let job = self.job()?;
        let described = format!(
            "scenario {}, set {:?}, seed {}, {}",
            match &job.source {
                Source::File(p) => p.display().to_string(),
                Source::Embedded(p, _) => format!("{} (embedded)", p.display()),
            },
            self.params.string("set")?,
            job.seed,
            job.out_dir.as_ref().map_or_else(
                || "no files written".to_string(),
                |d| format!("out_dir {}", d.display())
            )
        );
        let body = self.body.take().unwrap_or_else(|| Box::new(run_scenario));
        let worker = spawn(job, body)?;
        // The first step (the worker runs the script up to its first control step).
        let first = recv(&worker);
        let mut run = Run { worker, pending: None };
        match first {
            FromWorker::Start(o) => {
                self.outputs = *o;
                let step = recv(&run.worker);
                if let FromWorker::Step(..) = step {
                    run.pending = Some(step);
                } else if let Some(e) = Self::failure(step) {
                    return Err(e);
                } else {
                    return Err(FmuError::new("pathsnap_cell: no first step after the start (a bug)"));
                }
            }
            FromWorker::Finished(f) if f.error.is_none() => {
                // A script that never steps: done at once.
                self.outputs = CellOutputs::initial();
                self.outputs.scenario_done = true;
                self.outputs.expectations_failed = f.final_failed;
                self.ended(f.clone());
                run.pending = Some(FromWorker::Finished(f));
            }
            other => {
                return Err(Self::failure(other)
                    .unwrap_or_else(|| FmuError::new("pathsnap_cell: a step before the start (a bug)")));
            }
        }
        self.logger.info(
            pathsnap_fmu::logger::LOG_EVENTS,
            &format!(
                "cell initialized: {described}; {} paths, mode {}",
                self.outputs.n_paths, self.outputs.mode
            ),
        );
        self.run = Some(run);
        Ok(())
    }

    fn tick(&mut self, _tick: &Tick) -> Result<(), StepError> {
        let Some(run) = self.run.as_mut() else {
            return Err(match &self.finished {
                Some(f) => StepError::Discard(f.summary()),
                None => FmuError::new("pathsnap_cell: tick without a running scenario").into(),
            });
        };
        let msg = match run.pending.take() {
            Some(m) => m,
            None => recv(&run.worker),
        };
        match msg {
            FromWorker::Step(o, events) => {
                let next = recv(&run.worker);
                self.outputs = *o;
                self.log_events(&events);
                let pending = self.look_ahead(next)?;
                if let Some(run) = self.run.as_mut() {
                    run.pending = Some(pending);
                }
                Ok(())
            }
            FromWorker::Finished(f) => {
                self.stop();
                let result = match &f.error {
                    Some((kind, e)) if *kind != ErrorKind::Interrupted => {
                        Err(FmuError::new(format!("scenario failed at t = {} s: {e}", f.t)).into())
                    }
                    _ => Err(StepError::Discard(f.summary())),
                };
                self.finished = Some(f);
                result
            }
            FromWorker::Failed(m) => {
                self.stop();
                Err(FmuError::new(m).into())
            }
            FromWorker::Start(_) => Err(FmuError::new("pathsnap_cell: unexpected start message (a bug)").into()),
        }
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.stop();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_scenarios_are_looked_up_in_the_working_directory_then_the_resources() {
        let dir = std::env::temp_dir().join(format!("pathsnap_resolve_{}", std::process::id()));
        let (cwd, res) = (dir.join("cwd"), dir.join("res"));
        for d in [&cwd, &res] {
            std::fs::create_dir_all(d.join("scenarios")).expect("mkdir");
        }
        std::fs::write(cwd.join("scenarios/mine.rhai"), "run(0.1);").expect("write");
        std::fs::write(res.join("scenarios/mine.rhai"), "run(0.2);").expect("write");
        std::fs::write(res.join("scenarios/theirs.rhai"), "run(0.3);").expect("write");
        let found = |rel: &str, cwd: Option<&Path>, res: Option<&Path>| resolve_scenario(rel, cwd, res);
        // The working directory wins.
        let (src, how) = found("scenarios/mine.rhai", Some(&cwd), Some(&res)).expect("found");
        assert_eq!(src, Source::File(cwd.join("scenarios/mine.rhai")));
        assert!(how.starts_with("found in the working directory"), "{how}");
        // Else the resources, saying where else it looked.
        let (src, how) = found("scenarios/theirs.rhai", Some(&cwd), Some(&res)).expect("found");
        assert_eq!(src, Source::File(res.join("scenarios/theirs.rhai")));
        assert!(
            how.contains("FMU's resources") && how.contains(&cwd.display().to_string()),
            "{how}"
        );
        // Else the compiled-in copy of a bundled scenario.
        let (src, how) = found(DEFAULT_SCENARIO, Some(&dir), None).expect("bundled");
        assert!(matches!(src, Source::Embedded(..)), "{src:?}");
        assert!(how.contains("compiled into the FMU"), "{how}");
        // Absolute paths are taken as they are; a missing file names every place looked at.
        let abs = res.join("scenarios/theirs.rhai");
        let (src, _) = found(&abs.display().to_string(), Some(&cwd), None).expect("absolute");
        assert_eq!(src, Source::File(abs));
        let e = found("scenarios/none.rhai", Some(&cwd), Some(&res))
            .expect_err("missing")
            .to_string();
        assert!(
            e.contains(&cwd.display().to_string()) && e.contains(&res.display().to_string()),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_bundle_holds_every_committed_scenario_file() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut on_disk = Vec::new();
        for (dir, keep) in [
            (
                "",
                (|n: &str| n.ends_with(".rhai") || n == "README.md") as fn(&str) -> bool,
            ),
            ("regression", |n: &str| n.ends_with(".rhai")),
            ("tasks", |_: &str| true),
        ] {
            for entry in std::fs::read_dir(root.join(dir)).expect("scenarios dir") {
                let entry = entry.expect("entry");
                let name = entry.file_name().to_string_lossy().into_owned();
                if entry.path().is_file() && keep(&name) {
                    let rel = if dir.is_empty() {
                        format!("scenarios/{name}")
                    } else {
                        format!("scenarios/{dir}/{name}")
                    };
                    on_disk.push(rel);
                }
            }
        }
        on_disk.sort();
        let mut bundled_names: Vec<String> = BUNDLED_FILES.iter().map(|(p, _)| p.to_string()).collect();
        bundled_names.sort();
        assert_eq!(
            bundled_names, on_disk,
            "fmu/fmus/src/cell.rs BUNDLED_FILES must list exactly the files of scenarios/ (add new ones there)"
        );
        for (rel, text) in BUNDLED_FILES {
            let disk = std::fs::read_to_string(root.join("..").join(rel)).expect("read");
            assert_eq!(&disk, text, "{rel}");
        }
        assert!(bundled(DEFAULT_SCENARIO).is_some());
        assert!(bundled(SWEEP_SCENARIO.0).is_some());
    }

    #[test]
    fn set_entries_parse_like_the_command_line() {
        let o = parse_set(" snap.c_t=4; ;push_force = 60;").expect("valid");
        assert_eq!(o.len(), 2);
        assert_eq!(o[0].name, "snap.c_t");
        assert_eq!(o[1].name, "push_force");
        assert_eq!(o[1].value, serde_json::json!(60));
        let e = parse_set("snap.c_t=4;novalue").expect_err("bad entry").to_string();
        assert!(e.contains("entry 2") && e.contains("novalue"), "{e}");
        assert!(parse_set("").expect("empty").is_empty());
    }

    #[test]
    fn every_output_has_a_value_and_the_names_follow_the_table() {
        let named = CellOutputs::initial().named_values();
        let outputs = rows()
            .table()
            .iter()
            .filter(|v| v.causality == pathsnap_fmu::Causality::Output)
            .count();
        assert_eq!(named.len(), outputs);
        assert_eq!(named[0].0, "tcp_pos[1]");
        assert!(named.iter().any(|(n, v)| n == "tcp_quat[1]" && *v == 1.0));
        assert!(named.iter().any(|(n, _)| n == "scenario_done"));
    }

    fn fmu_with(body: JobBody) -> CellFmu {
        let spec = pathsnap_fmu::ModelSpec::of::<CellFmu>().expect("valid spec");
        let logger = Logger::disabled();
        let ctx = InstantiateContext {
            instance_name: "test",
            resources: None,
            visible: false,
            logger: &logger,
            spec: &spec,
        };
        let mut fmu = CellFmu::instantiate(&ctx).expect("instantiate");
        fmu.body = Some(body);
        fmu
    }

    fn tick(n: u64) -> Tick {
        Tick {
            index: n,
            time: n as f64 * TICK,
            dt: TICK,
        }
    }

    #[test]
    fn a_panic_on_the_worker_is_an_error_not_a_crash() {
        // Before the first step: initialization fails.
        let mut fmu = fmu_with(Box::new(|_, _| panic!("boom before the start")));
        let e = fmu.exit_initialization_mode().expect_err("panicked");
        assert!(e.message().contains("panicked") && e.message().contains("boom"), "{e}");
        // While running: the tick that needs the step fails.
        let mut fmu = fmu_with(Box::new(|_, tx: SyncSender<FromWorker>| {
            let _ = tx.send(FromWorker::Start(Box::new(CellOutputs::initial())));
            let _ = tx.send(FromWorker::Step(Box::new(CellOutputs::initial()), Vec::new()));
            let _ = tx.send(FromWorker::Step(Box::new(CellOutputs::initial()), Vec::new()));
            panic!("boom at step 3");
        }));
        fmu.exit_initialization_mode().expect("started");
        fmu.tick(&tick(0)).expect("step 1");
        // Step 2 is in hand, the panic is what follows it: reported at the next tick.
        fmu.tick(&tick(1)).expect("step 2");
        match fmu.tick(&tick(2)) {
            Err(StepError::Error(e)) => assert!(e.message().contains("boom at step 3"), "{e}"),
            other => panic!("expected an error, got {other:?}"),
        }
        assert!(fmu.run.is_none(), "the worker was joined");
    }
}
