//! `pathsnap_cell`: the drilling cell ([`pathsnap_sim::Cell`]) driven by a Rhai scenario
//! ([`pathsnap_scripting::Scenario`]) as an FMU with no inputs. Parameters `scenario`, `set`,
//! `seed`, `out_dir` (read at `fmi2ExitInitializationMode`); outputs: the cell's readout
//! ([`pathsnap_sim::Readout`], [`MAX_PATHS`] path slots) and the script's counters. Variables:
//! `docs/fmu-variables.md`; behaviour: `fmu/README.md`.
//!
//! One tick (1 ms, the scenario's `dt`, checked) is one cell step. The Rhai engine is not
//! `Send`: a worker thread runs the scenario and streams each communication point
//! ([`pathsnap_fmu::worker::Stream`], up to [`RUN_AHEAD`] steps ahead), read one point ahead so
//! that the last step already shows `scenario_done` and the final `expectations_failed`. The
//! outputs equal [`run_native`] of the same scenario, seed and overrides bit for bit.

use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;

use pathsnap_fmu::adapter::{nth, Get, Rows};
use pathsnap_fmu::ffi::fmi2Status::fmi2Warning;
use pathsnap_fmu::files::{locate_or_embedded, not_found, Source};
use pathsnap_fmu::params::{ParamStore, Parametrized};
use pathsnap_fmu::worker::{Next, Stream, Streamed};
use pathsnap_fmu::{
    DefaultExperiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StepError, Tick, Variable,
};
use pathsnap_scripting::settings::SettingError;
use pathsnap_scripting::{
    collect_rows, run_rows, CollectedRun, ErrorKind, Limits, Observed, ObservedRun, Override, RunOptions, RunReport,
    Scenario, ScenarioError,
};
use pathsnap_sim::{Cell, Event, EventLevel, Readout};

use crate::controller::{MAX_PATHS, TICK};
use crate::slots::{path_slot, path_weights, wrench, WXYZ, XYZ};

/// The scenario when `scenario` is empty (resources-relative).
pub const DEFAULT_SCENARIO: &str = "scenarios/path_switch_drilling.rhai";

/// The default experiment's stop time \[s\]: just inside [`DEFAULT_SCENARIO`] (which ends at
/// 61.08 s), so a default run ends with `fmi2OK` (a step past the end is `fmi2Discard`, which
/// checkers count as an error); a test checks it is at most 0.5 s before the end.
pub const DEFAULT_STOP_TIME: f64 = 61.0;

/// The parameters every output's initial value depends on (`ModelStructure/InitialUnknowns`).
pub const INITIAL_DEPENDENCIES: [&str; 3] = ["scenario", "set", "seed"];

/// Log category of the scenario's events.
pub const LOG_SCENARIO: &str = "logScenario";

/// How many steps the worker may compute beyond the master's last communication point (the
/// point read ahead, the channel's `RUN_AHEAD - 2`, the one waiting to be sent): the cell has no
/// inputs, so this changes no output, only how far a recording (`out_dir`) may extend.
pub const RUN_AHEAD: usize = 64;

/// Name of the worker threads (`/proc/<pid>/task/<tid>/comm`).
pub const WORKER_THREAD_NAME: &str = "pathsnap-cell";

/// The repository's `scenarios/` as compiled into the library (`build.rs` rebuilds it when a
/// file there is added or changed); paths relative to `scenarios/`.
static SCENARIOS: include_dir::Dir<'static> = include_dir::include_dir!("$CARGO_MANIFEST_DIR/../../scenarios");

/// The Snap-In release scenario of `examples/fmpy_sweep.py` (`fmu/fmus/scenarios/`), bundled as
/// `scenarios/sweep/snap_in_release.rhai`.
pub const SWEEP_SCENARIO: (&str, &str) = (
    "scenarios/sweep/snap_in_release.rhai",
    include_str!("../scenarios/snap_in_release.rhai"),
);

/// Every scenario file of the archive: (path relative to the resources directory = to the
/// repository root, contents), the repository's `scenarios/` (each directory's files before its
/// subdirectories) and [`SWEEP_SCENARIO`].
pub fn resource_files() -> Vec<(String, &'static [u8])> {
    fn walk(dir: &'static include_dir::Dir<'static>, out: &mut Vec<(String, &'static [u8])>) {
        for f in dir.files() {
            out.push((format!("scenarios/{}", f.path().display()), f.contents()));
        }
        dir.dirs().for_each(|d| walk(d, out));
    }
    let mut files = Vec::new();
    walk(&SCENARIOS, &mut files);
    files.push((SWEEP_SCENARIO.0.to_string(), SWEEP_SCENARIO.1.as_bytes()));
    files
}

/// The embedded copy of a resources-relative file, if bundled.
pub fn bundled(rel: &str) -> Option<&'static str> {
    match rel.trim_start_matches("./") {
        rel if rel == SWEEP_SCENARIO.0 => Some(SWEEP_SCENARIO.1),
        rel => SCENARIOS.get_file(rel.strip_prefix("scenarios/")?)?.contents_utf8(),
    }
}

/// Why a native run of the cell, or the setup of the cell FMU's run, failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// An entry of the `set` parameter is not `NAME=VALUE`.
    #[error("parameter 'set', {0}")]
    Set(#[from] SettingError),
    /// The scenario's control period is not the FMU's tick.
    #[error(
        "the scenario's control period is dt = {dt} s, but the cell FMU steps the cell at its tick of {TICK} s: \
         remove the dt setting (from 'set' or the script's configure)"
    )]
    Period {
        /// The scenario's period \[s\].
        dt: f64,
    },
    /// The scenario could not be loaded, or its run could not start.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// Parses the `set` parameter: `NAME=VALUE` entries separated by `;` (blank entries are
/// skipped), each exactly as `pathsnap run --set NAME=VALUE` ([`Override::parse_list`]).
pub fn parse_set(value: &str) -> Result<Vec<Override>, CellError> {
    Ok(Override::parse_list(value)?)
}

/// Every output of the cell FMU at one communication point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CellOutputs {
    /// The cell after the step (at `t = 0`: as built; before initialization: all 0), with the
    /// controller's per-path signals as the controller FMU reports them.
    pub cell: Readout<MAX_PATHS>,
    /// The scenario's expectations that failed so far.
    pub expectations_failed: i32,
    /// The scenario's script has ended.
    pub scenario_done: bool,
}

fn count<T: TryInto<i32>>(n: T) -> i32 {
    n.try_into().unwrap_or(i32::MAX)
}

impl CellOutputs {
    /// Before initialization: every output 0 (`tcp_quat` = (1, 0, 0, 0)).
    pub fn initial() -> Self {
        Self::default()
    }

    /// The outputs of the scenario's last step once the run has ended: `scenario_done` and the
    /// final count of failed expectations (including those after the last step).
    pub fn finish(&mut self, report: &RunReport) {
        self.scenario_done = true;
        self.expectations_failed = count(report.summary.expectations.failed);
    }

    /// Every output as `(name, value)` in the order of the FMU's variable table (Integers and
    /// Booleans as numbers), e.g. for CSV files.
    pub fn named_values(&self) -> Vec<(String, f64)> {
        rows().output_values(&CellFmu::new(None, Logger::disabled(), *self))
    }
}

/// The outputs of a communication point ([`pathsnap_scripting::run_rows`]): at `t = 0` the cell
/// as built (fails if the cell does not step at the FMU's tick), after a step the cell then,
/// with the failed expectations so far.
fn row(cell: &Cell, o: Option<Observed<'_>>) -> Result<CellOutputs, CellError> {
    let mut out = CellOutputs::default();
    match o {
        None if cell.dt() != TICK => return Err(CellError::Period { dt: cell.dt() }),
        None => out.cell = cell.initial_readout(),
        Some(o) => (out.cell, out.expectations_failed) = (cell.readout(), count(o.expectations_failed)),
    }
    Ok(out)
}

/// A native run of a scenario as the cell FMU runs it (through [`Scenario::run`] with a step
/// hook on the calling thread): the outputs at `t = 0` and after every step, the last one
/// finished with [`CellOutputs::finish`] if the script ended by itself.
pub type NativeRun = CollectedRun<CellOutputs>;

/// Runs `scenario` natively with the `set` overrides and `seed`, for at most `max_steps` steps
/// (the hook then stops the run, as `fmi2Terminate` does), recording nothing: the reference
/// the FMU-in-the-loop tests compare against.
pub fn run_native(scenario: &Path, set: &str, seed: u64, max_steps: Option<u64>) -> Result<NativeRun, CellError> {
    let opts = RunOptions {
        record: false,
        seed: Some(seed),
        overrides: parse_set(set)?,
        ..RunOptions::default()
    };
    let mut run = collect_rows(&Scenario::load(scenario)?, opts, max_steps, row)?;
    if let (false, Some(last)) = (run.stopped(), run.rows.last_mut()) {
        last.finish(&run.report);
    }
    Ok(run)
}

/// The variable table with every row's getter and setter, built once.
fn rows() -> &'static Rows<CellFmu> {
    static ROWS: std::sync::OnceLock<Rows<CellFmu>> = std::sync::OnceLock::new();
    ROWS.get_or_init(table)
}

fn table() -> Rows<CellFmu> {
    let mut b = Rows::<CellFmu>::new("pathsnap_cell");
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
    let seed = "Seed of the run (drill noise, tremor, sensor noise), as `pathsnap run --seed`";
    b.param(Variable::integer("seed").fixed_parameter(0).min(0).description(seed));
    b.param(Variable::string("out_dir").fixed_parameter("").description(
        "Empty = write no files; else a directory (absolute, or relative to the working directory) for \
         run.mcap, summary.json and the files the script writes",
    ));

    // No output depends on an input (the cell has none). The initial outputs (after
    // fmi2ExitInitializationMode: the scenario's first step) depend on the scenario and how it
    // is run; `out_dir` only says where files go.
    b.output_shape(|v| {
        v.output()
            .depends_on_none()
            .initial_depends_on(INITIAL_DEPENDENCIES.map(str::to_string))
    });
    let about = |i| format!("Plant TCP position {} in the base frame", XYZ[i]);
    b.output_reals("tcp_pos", "m", 3, |m, i| Ok(m.outputs.cell.tcp_pos[i]), about);
    let quat = "Plant TCP orientation quaternion, component";
    let about = |i| format!("{quat} {} (w, x, y, z; w >= 0)", WXYZ[i]);
    b.output_reals("tcp_quat", "1", 4, |m, i| Ok(m.outputs.cell.tcp_quat[i]), about);
    let about = nth("Plant position of joint {}");
    b.output_reals("q", "rad", 7, |m, i| Ok(m.outputs.cell.q[i]), about);
    let about = "Controller mode of the last step: 0 gravity compensation, 1 Path Snap-In, 2 Orientation Snap, 3 \
        Path Switch, 4 path following (the controller FMU's encoding)";
    b.output_int("mode", about, |m, _| Ok(m.outputs.cell.mode.code()));
    let about = "Active path (1-based; 0 = none), as the controller FMU's: Snap-In the path whose weight exceeds \
        0.5, Path Switch the path followed (0 during a transition), path following its path";
    b.output_int("active_path", about, |m, _| Ok(path_slot(m.outputs.cell.active_path)));
    let about = "Number of the cell's task paths (the used entries of the per-path outputs)";
    b.output_int("n_paths", about, |m, _| Ok(count(m.outputs.cell.n_paths)));
    let mu: Get<CellFmu, f64> = |m, i| Ok(m.outputs.cell.mu[i]);
    path_weights(&mut b, mu, |m, i| Ok(m.outputs.cell.belief[i]));
    let about = nth("Distance of the TCP from path {} (path modes; 0 otherwise and if unused)");
    b.output_reals("distance", "m", MAX_PATHS, |m, i| Ok(m.outputs.cell.distance[i]), about);
    let about = nth(
        "Snap-In attraction toward path {}: the weighted transversal spring force mu_t |K_t e_t| (path \
        modes; 0 otherwise)",
    );
    let attraction: Get<CellFmu, f64> = |m, i| Ok(m.outputs.cell.attraction[i]);
    b.output_reals("attraction", "N", MAX_PATHS, attraction, about);
    let about = "Path Switch: a transition between paths runs";
    b.output_bool("in_transition", about, |m, _| Ok(m.outputs.cell.in_transition));
    let whose = "Operator's wrench at the TCP during the last step (grip, pushes, tremor)";
    wrench(&mut b, "f_operator", whose, |m, i| Ok(m.outputs.cell.f_operator[i]));
    let whose = "Wrench of the workpiece on the drill bit during the last step";
    wrench(&mut b, "f_drill", whose, |m, i| Ok(m.outputs.cell.f_drill[i]));
    let whose = "Controller's momentum-observer estimate of the external TCP wrench";
    wrench(&mut b, "f_est", whose, |m, i| Ok(m.outputs.cell.f_est[i]));
    let about = "Holes drilled through so far";
    b.output_int("holes_drilled", about, |m, _| Ok(count(m.outputs.cell.holes_drilled)));
    let about = "Completed Path Switches so far";
    b.output_int("switch_count", about, |m, _| Ok(count(m.outputs.cell.switches)));
    let about = "Snap-Ins so far (a path's weight rose above 0.95)";
    b.output_int("snap_count", about, |m, _| Ok(count(m.outputs.cell.snaps)));
    let about = "Failed expectations of the script so far (at the scenario's last step: the final count)";
    b.output_int("expectations_failed", about, |m, _| Ok(m.outputs.expectations_failed));
    let about = "The script has ended after this step: the scenario's last communication point (later steps are \
        discarded)";
    b.output_bool("scenario_done", about, |m, _| Ok(m.outputs.scenario_done));
    b
}

/// One communication point from the worker: the outputs and the events since the one before.
type Point = (CellOutputs, Vec<Event>);

/// How the run ended; or why it failed (start-up, the step hook, a panic), the message.
type End = Result<Box<ObservedRun>, String>;

/// What the worker thread runs: it sends every communication point and returns the end.
type JobBody = Box<dyn FnOnce(SyncSender<Streamed<Point, End>>) -> End + Send>;

/// The scenario run on the worker thread: load `source`, run it with `opts` sending every
/// communication point (it blocks while `RUN_AHEAD` wait unread; a dropped receiver, the FMU
/// stopping the run, ends it), report the end.
fn run_scenario(source: &Source, opts: RunOptions, tx: SyncSender<Streamed<Point, End>>) -> End {
    let shown = source.path().display().to_string();
    let sc = match source {
        Source::File(p) => Scenario::load(p),
        Source::Embedded(p, text) => Scenario::compile(p, text, Limits::default()),
    };
    let sc = sc.map_err(|e| format!("parameter 'scenario' ({shown}): {e}"))?;
    let out_dir = opts.out_dir.clone();
    let send = move |o, events: &[Event]| tx.send(Streamed::Step((o, events.to_vec()))).is_ok();
    match run_rows(&sc, opts, row, send) {
        Ok(f) => Ok(Box::new(f)),
        Err(CellError::Scenario(e)) => Err(match (e.kind, &out_dir) {
            (ErrorKind::Io, Some(dir)) => format!("parameter 'out_dir' ({}): {e}", dir.display()),
            _ => format!("parameter 'set': {e}"),
        }),
        Err(e) => Err(format!("scenario {shown}: {e}")),
    }
}

/// The cell FMU.
pub struct CellFmu {
    params: ParamStore,
    resources: Option<PathBuf>,
    logger: Logger,
    outputs: CellOutputs,
    /// The running scenario's worker, read one communication point ahead.
    run: Option<Stream<Point, End>>,
    /// The end of the run, once known.
    finished: Option<Box<ObservedRun>>,
    /// Test hook: replaces the scenario run on the worker.
    body: Option<JobBody>,
}

/// Where the scenario `rel` is, and how it was found (for the log): absolute as it is, relative
/// in the master's working directory `cwd`, else in the FMU's `resources`, else the copy
/// compiled into the library ([`bundled`]). The error names every place looked at.
fn resolve_scenario(rel: &str, cwd: Option<&Path>, resources: Option<&Path>) -> Result<(Source, String), String> {
    let dirs = [("the working directory", cwd), ("the FMU's resources", resources)];
    locate_or_embedded(rel, &dirs, bundled(rel)).map_err(|looked| {
        let why = not_found(&dirs, &looked, "no working directory and no resources directory");
        format!("{why}; the FMU bundles the repository's scenarios/ (e.g. scenarios/regression/switch.rhai)")
    })
}

/// Nothing to follow when a parameter changes: the cell reads them at `fmi2ExitInitializationMode`.
impl Parametrized for CellFmu {
    pathsnap_fmu::params_in!(params);
}

impl CellFmu {
    /// An FMU at rest (nothing running) that shows `outputs`.
    fn new(resources: Option<PathBuf>, logger: Logger, outputs: CellOutputs) -> CellFmu {
        CellFmu {
            params: rows().defaults(),
            resources,
            logger,
            outputs,
            run: None,
            finished: None,
            body: None,
        }
    }

    /// The worker's run of the scenario the parameters give (its source, overrides, seed and
    /// output directory), and what they are for the log.
    fn job(&self) -> Result<(JobBody, String), FmuError> {
        let (value, set) = (self.params.string("scenario")?.trim(), self.params.string("set")?);
        let rel = if value.is_empty() { DEFAULT_SCENARIO } else { value };
        let cwd = std::env::current_dir().ok();
        let (source, how) = resolve_scenario(rel, cwd.as_deref(), self.resources.as_deref())
            .map_err(|e| FmuError::new(format!("parameter 'scenario' = '{value}': {e}")))?;
        self.logger.info(LOG_SCENARIO, &format!("scenario '{rel}': {how}"));
        let overrides = parse_set(set).map_err(|e| FmuError::new(e.to_string()))?;
        let seed = self.params.integer("seed")?;
        let seed =
            u64::try_from(seed).map_err(|_| FmuError::new(format!("parameter 'seed' = {seed} (allowed: >= 0)")))?;
        let out_dir = self.params.string("out_dir")?.trim();
        let out_dir = (!out_dir.is_empty()).then(|| PathBuf::from(out_dir));
        let files = out_dir.as_ref().map(|d| format!("out_dir {}", d.display()));
        let files = files.unwrap_or("no files written".into());
        let described = format!("scenario {source}, set {set:?}, seed {seed}, {files}");
        let opts = move || RunOptions {
            record: out_dir.is_some(),
            out_dir,
            seed: Some(seed),
            overrides,
            ..RunOptions::default()
        };
        Ok((Box::new(move |tx| run_scenario(&source, opts(), tx)), described))
    }

    fn stop(&mut self) {
        if let Some(mut run) = self.run.take() {
            run.stop();
        }
    }

    fn log_events(&self, events: &[Event]) {
        for e in events {
            let warn = e.level != EventLevel::Info;
            self.logger.info_or_warning(warn, LOG_SCENARIO, &e.to_string());
        }
    }

    /// The run has ended after the step shown (known one step ahead): the outputs are the
    /// scenario's last (`scenario_done`, the final count of failed expectations); log the end.
    fn ended(&mut self, f: Box<ObservedRun>) {
        self.outputs.finish(&f.report);
        self.log_events(f.report.events.get(f.events_seen..).unwrap_or_default());
        let failed = f.report.summary.expectations.failed > 0 || f.report.error.is_some();
        self.logger.info_or_warning(failed, LOG_SCENARIO, &f.report.ending());
        self.finished = Some(f);
    }

    /// The error of a run that ended at start-up.
    fn failure(end: End) -> FmuError {
        match end.as_ref().map(|f| &f.report.error) {
            Err(m) => FmuError::new(m.clone()),
            Ok(Some(e)) => FmuError::new(format!("scenario: {e}")),
            Ok(None) => FmuError::new("pathsnap_cell: no first step after the start (a bug)"),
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
        let resources = ctx.resources.map(Path::to_path_buf);
        Ok(CellFmu::new(resources, ctx.logger.clone(), CellOutputs::initial()))
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.stop();
        let (job, described) = self.job()?;
        let body = self.body.take().unwrap_or(job);
        let panicked = |m: String| Err(format!("the scenario worker thread panicked: {m}"));
        let lost = || Err("the scenario worker thread ended without reporting (a bug)".to_string());
        let mut run = Stream::spawn(WORKER_THREAD_NAME, RUN_AHEAD - 2, body, panicked, lost)?;
        // The outputs at t = 0 (the worker runs the script up to its first control step).
        match run.take() {
            Next::Step((o, _), None) => self.outputs = o,
            // A script that never steps: done at once.
            Next::End(Ok(f)) if f.report.error.is_none() => {
                self.outputs = CellOutputs::initial();
                self.ended(f);
            }
            Next::Step(_, Some(end)) | Next::End(end) => return Err(Self::failure(end)),
        }
        let (n, mode) = (self.outputs.cell.n_paths, self.outputs.cell.mode.code());
        if n > MAX_PATHS {
            let shown = format!("the cell has {n} paths; the per-path outputs show the first {MAX_PATHS}");
            self.logger.log(fmi2Warning, LOG_SCENARIO, &shown);
        }
        let initialized = format!("cell initialized: {described}; {n} paths, mode {mode}");
        self.logger.info(pathsnap_fmu::logger::LOG_EVENTS, &initialized);
        self.run = Some(run);
        Ok(())
    }

    fn tick(&mut self, _tick: &Tick) -> Result<(), StepError> {
        let Some(run) = self.run.as_mut() else {
            return Err(match &self.finished {
                Some(f) => StepError::Discard(f.report.ending()),
                None => FmuError::new("pathsnap_cell: tick without a running scenario").into(),
            });
        };
        match run.take() {
            Next::Step((o, events), last) => {
                self.outputs = o;
                self.log_events(&events);
                if let Some(Ok(f)) = last {
                    self.ended(f);
                }
                Ok(())
            }
            Next::End(end) => {
                self.stop();
                let f = self.finished.insert(end.map_err(FmuError::new)?);
                Err(match &f.report.error {
                    Some(e) if e.kind != ErrorKind::Interrupted => {
                        let t = f.report.summary.sim_time_s;
                        FmuError::new(format!("scenario failed at t = {t} s: {e}")).into()
                    }
                    _ => StepError::Discard(f.report.ending()),
                })
            }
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
    fn the_bundle_holds_every_committed_scenario_file_and_the_sweep_scenario() {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let git = std::process::Command::new("git")
            .args(["ls-files", "scenarios"])
            .current_dir(&repo)
            .output()
            .expect("git ls-files");
        assert!(git.status.success(), "{}", String::from_utf8_lossy(&git.stderr));
        let mut committed: Vec<String> = String::from_utf8(git.stdout)
            .expect("utf-8")
            .lines()
            .map(String::from)
            .collect();
        assert!(committed.len() > 10 && committed.contains(&DEFAULT_SCENARIO.to_string()));
        committed.push(SWEEP_SCENARIO.0.to_string());
        committed.sort();
        let files = resource_files();
        let mut names: Vec<String> = files.iter().map(|(p, _)| p.clone()).collect();
        names.sort();
        assert_eq!(
            names, committed,
            "the bundle is the committed scenarios/ and the sweep scenario"
        );
        for (rel, data) in &files {
            let disk = match rel.as_str() {
                rel if rel == SWEEP_SCENARIO.0 => std::fs::read(repo.join("fmu/fmus/scenarios/snap_in_release.rhai")),
                rel => std::fs::read(repo.join(rel)),
            };
            assert_eq!(disk.expect("read").as_slice(), *data, "{rel}");
            assert_eq!(bundled(rel).map(str::as_bytes), Some(*data), "{rel}");
        }
        assert_eq!(
            bundled("./scenarios/regression/switch.rhai"),
            bundled("scenarios/regression/switch.rhai")
        );
        assert_eq!(
            (bundled("scenarios/none.rhai"), bundled("regression/switch.rhai")),
            (None, None)
        );
    }

    #[test]
    fn a_control_period_other_than_the_tick_is_refused_naming_both() {
        assert_eq!(
            CellError::Period { dt: 0.002 }.to_string(),
            "the scenario's control period is dt = 0.002 s, but the cell FMU steps the cell at its tick of 0.001 s: \
             remove the dt setting (from 'set' or the script's configure)"
        );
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
        let mut fmu = fmu_with(Box::new(|_| panic!("boom before the start")));
        let e = fmu.exit_initialization_mode().expect_err("panicked");
        assert!(e.message().contains("panicked") && e.message().contains("boom"), "{e}");
        // While running: the tick that needs the step fails.
        let mut fmu = fmu_with(Box::new(|tx: SyncSender<Streamed<Point, End>>| {
            for _ in 0..3 {
                let _ = tx.send(Streamed::Step((CellOutputs::initial(), Vec::new())));
            }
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
