//! A compiled scenario: loading, checking and running it.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use pathsnap_sim::recording::Precision;
use pathsnap_sim::summary::Summary;
use pathsnap_sim::CellConfig;
use rhai::{Engine, Position, AST};

use crate::engine::{engine, new_state, Limits, KEYWORD_FUNCTIONS};
use crate::error::{describe, position_of, ErrorKind, ScenarioError};
use crate::lint;
use crate::settings::{self, Override};
use crate::state::{ProgressFn, State, StepHook};

/// How to run.
pub struct RunOptions {
    /// Where `run.mcap`, `summary.json` and files the script writes go; `None`: nowhere.
    pub out_dir: Option<PathBuf>,
    /// Record the MCAP (needs `out_dir`).
    pub record: bool,
    /// How the recording writes numbers.
    pub precision: Precision,
    /// Record every n-th control step (1 = every step).
    pub record_every: u64,
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// `--set` overrides of the cell configuration and the script's variables.
    pub overrides: Vec<Override>,
    /// A flag that, once set, stops the run (Ctrl-C).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Called about every 0.1 s of simulated time.
    pub progress: Option<ProgressFn>,
    /// Called after every control step (see [`StepHook`]).
    pub step_hook: Option<StepHook>,
    /// Simulated time a run may reach \[s\] (default: the scenario's [`Limits::max_sim_time`]).
    pub max_sim_time: Option<f64>,
    /// Wall-clock time a run may take \[s\] (default: no limit).
    pub max_wall_time: Option<f64>,
    /// Size the MCAP recording may reach \[bytes\] (default: no limit).
    pub max_recording_bytes: Option<u64>,
    /// Also hand every recorded message to this sink (a live viewer); needs `record`.
    pub live: Option<Box<dyn pathsnap_sim::recording::LiveSink>>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out_dir: None,
            record: true,
            precision: Precision::Compact,
            record_every: 1,
            seed: None,
            overrides: Vec::new(),
            interrupt: None,
            progress: None,
            step_hook: None,
            max_sim_time: None,
            max_wall_time: None,
            max_recording_bytes: None,
            live: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// What the run did.
    pub summary: Summary,
    /// The error that ended the run early, if any.
    pub error: Option<ScenarioError>,
    /// The MCAP file written, if any.
    pub mcap: Option<PathBuf>,
    /// The `summary.json` written, if any.
    pub summary_path: Option<PathBuf>,
    /// Why `summary.json` could not be written (the summary is still in [`RunReport::summary`]).
    pub summary_error: Option<String>,
    /// Files the script wrote (`write_tasks`).
    pub files: Vec<String>,
    /// Events of the run (also in `/log`), with their level and source; [`RunReport::event_lines`]
    /// formats them.
    pub events: Vec<pathsnap_sim::Event>,
}

impl RunReport {
    /// The events as `pathsnap run --events` prints them: time, source, message.
    pub fn event_lines(&self) -> impl Iterator<Item = String> + '_ {
        self.events
            .iter()
            .map(|ev| format!("{:9.3} s  {:<10} {}", ev.t, ev.source, ev.message))
    }

    /// How the run ended, in one line: `scenario finished at t = 2.5 s: ok; expectations: 3
    /// passed, 0 failed`, then the failed expectations' messages in parentheses.
    pub fn ending(&self) -> String {
        let (s, e) = (&self.summary, &self.summary.expectations);
        let mut line = format!(
            "scenario finished at t = {} s: {}; expectations: {} passed, {} failed",
            s.sim_time_s, s.outcome, e.passed, e.failed
        );
        if !e.messages.is_empty() {
            line.push_str(&format!(" ({})", e.messages.join("; ")));
        }
        line
    }

    /// 0 when every expectation held, 1 when one failed, 2 on an error, 130 when interrupted.
    pub fn exit_code(&self) -> u8 {
        match &self.error {
            Some(e) => e.exit_code(),
            None if self.summary.expectations.failed > 0 => 1,
            None => 0,
        }
    }
}

/// A compiled scenario.
pub struct Scenario {
    /// The script's file.
    pub(crate) path: PathBuf,
    /// The file as error messages name it.
    pub(crate) file: String,
    /// The script's text.
    pub(crate) source: String,
    /// The compiled script.
    pub(crate) ast: AST,
    /// The engine's limits.
    pub(crate) limits: Limits,
}

impl Scenario {
    /// Reads and compiles a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(path, Limits::default())
    }

    /// Reads and compiles a scenario file with the given engine limits.
    pub fn load_with(path: &Path, limits: Limits) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(|e| ScenarioError::new(ErrorKind::Io, &file, e.to_string()))?;
        if meta.len() > limits.max_script_bytes {
            return Err(ScenarioError::new(
                ErrorKind::Io,
                &file,
                format!(
                    "the script is {} bytes (at most {})",
                    meta.len(),
                    limits.max_script_bytes
                ),
            ));
        }
        let source =
            std::fs::read_to_string(path).map_err(|e| ScenarioError::new(ErrorKind::Io, &file, e.to_string()))?;
        Self::compile(path, &source, limits)
    }

    /// Compiles source text (`path` names it in messages and anchors `load_tasks`).
    pub fn compile(path: &Path, source: &str, limits: Limits) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let state = Rc::new(RefCell::new(new_state(path, &file, source, &limits)));
        let e = engine(&limits, &state);
        let ast = e.compile(source).map_err(|err| {
            let mut msg = err.0.to_string();
            if msg.is_empty() {
                msg = "syntax error".into();
            }
            ScenarioError::new(
                ErrorKind::Compile,
                position_of(&file, err.1),
                format!("syntax error: {msg}"),
            )
        })?;
        let sc = Self {
            path: path.to_path_buf(),
            file,
            source: source.to_string(),
            ast,
            limits,
        };
        sc.check_functions(&e)?;
        Ok(sc)
    }

    /// The script's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The scenario's name: the file stem.
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
    }

    /// The names the script reads with `variable("name", ...)` (string literals).
    pub fn variables(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.ast.walk(&mut |nodes| {
            if let Some(rhai::ASTNode::Expr(rhai::Expr::FnCall(f, _)) | rhai::ASTNode::Stmt(rhai::Stmt::FnCall(f, _))) =
                nodes.last()
            {
                if f.name == "variable" {
                    if let Some(rhai::Expr::StringConstant(s, _)) = f.args.first() {
                        out.insert(s.to_string());
                    }
                }
            }
            true
        });
        out
    }

    /// Every called function must exist: registered, standard, or defined in the script.
    fn check_functions(&self, e: &Engine) -> Result<(), ScenarioError> {
        let mut known: BTreeSet<String> = e
            .gen_fn_signatures(true)
            .iter()
            .filter_map(|s| {
                let s = s.strip_prefix("get$").or_else(|| s.strip_prefix("set$")).unwrap_or(s);
                s.split('(').next().map(|n| n.trim().to_string())
            })
            .collect();
        known.extend(KEYWORD_FUNCTIONS.iter().map(|s| s.to_string()));
        known.extend(self.ast.iter_functions().map(|f| f.name.to_string()));
        let mut unknown: Option<(String, Position)> = None;
        self.ast.walk(&mut |nodes| {
            let call = match nodes.last() {
                Some(
                    rhai::ASTNode::Expr(rhai::Expr::FnCall(f, pos)) | rhai::ASTNode::Stmt(rhai::Stmt::FnCall(f, pos)),
                ) if !f.is_operator_call() => Some((f, pos)),
                Some(rhai::ASTNode::Expr(rhai::Expr::MethodCall(f, pos))) => Some((f, pos)),
                _ => None,
            };
            if let Some((f, pos)) = call {
                if !known.contains(f.name.as_str()) {
                    unknown = Some((f.name.to_string(), *pos));
                }
            }
            unknown.is_none()
        });
        if let Some((name, pos)) = unknown {
            return Err(ScenarioError::new(
                ErrorKind::Check,
                position_of(&self.file, pos),
                format!("unknown function '{name}' (see scenarios/README.md for the scenario API)"),
            ));
        }
        if let Some((pos, msg)) = lint::check_calls(&self.ast, &lint::engine_arities(e), &KEYWORD_FUNCTIONS) {
            return Err(ScenarioError::new(ErrorKind::Check, position_of(&self.file, pos), msg));
        }
        Ok(())
    }

    /// The literal defaults of the script's `variable("name", default)` calls, by name (the
    /// first literal default of each name).
    fn variable_defaults(&self) -> std::collections::BTreeMap<String, (rhai::Dynamic, Position)> {
        let mut out = std::collections::BTreeMap::new();
        self.ast.walk(&mut |nodes| {
            if let Some(
                rhai::ASTNode::Expr(rhai::Expr::FnCall(f, pos)) | rhai::ASTNode::Stmt(rhai::Stmt::FnCall(f, pos)),
            ) = nodes.last()
            {
                if let (true, [rhai::Expr::StringConstant(name, _), default]) =
                    (f.name == "variable", f.args.as_slice())
                {
                    if let Some(v) = default.get_literal_value(None) {
                        out.entry(name.to_string()).or_insert((v, *pos));
                    }
                }
            }
            true
        });
        out
    }

    /// Validates `--set` names and values without running: every name must be a setting
    /// (whose value must fit, checked against the default configuration) or a variable the
    /// script reads with `var`.
    pub fn check(&self, overrides: &[Override]) -> Result<(), ScenarioError> {
        let vars = self.variables();
        for o in overrides {
            if o.config_path().is_none() && !vars.contains(&o.name) {
                let list: Vec<&str> = vars.iter().map(String::as_str).collect();
                return Err(ScenarioError::new(
                    ErrorKind::Check,
                    &self.file,
                    format!(
                        "--set {}: not a setting, and the scenario reads no variable of that name (its variables: {}); the controller's gains are settings too: {}",
                        o.name,
                        if list.is_empty() {
                            "none".to_string()
                        } else {
                            list.join(", ")
                        },
                        pathsnap_control::gains::GAINS.map(|g| g.name).join(", ")
                    ),
                ));
            }
        }
        let defaults = self.variable_defaults();
        for o in overrides.iter().filter(|o| o.config_path().is_none()) {
            if let Some((default, pos)) = defaults.get(&o.name) {
                settings::variable_value(&o.name, default, o)
                    .map(drop)
                    .map_err(|e| ScenarioError::new(ErrorKind::Check, position_of(&self.file, *pos), e.to_string()))?;
            }
        }
        let mut cfg = CellConfig::default();
        let bad = |e: String| ScenarioError::new(ErrorKind::Check, &self.file, format!("--set: {e}"));
        State::apply_overrides(overrides, &mut cfg)
            .map_err(|e| ScenarioError::new(ErrorKind::Check, &self.file, e.to_string()))?;
        // Every parameter group, whichever mode the script will use (the cell validates the
        // active mode's again when it is built and at every change).
        let p = &cfg.params;
        p.validate_common()
            .and_then(|()| p.switch.validate())
            .and_then(|()| p.impedance.validate("impedance", true, true))
            .and_then(|()| p.snap.validate(&p.impedance, true))
            .map_err(|e| bad(e.to_string()))?;
        pathsnap_sim::Cell::new(cfg).map_err(|e| bad(e.to_string()))?;
        Ok(())
    }

    /// Runs the scenario. Always returns a report (with `error` set when the run ended
    /// early), unless the output directory cannot be created.
    pub fn run(&self, opts: RunOptions) -> Result<RunReport, ScenarioError> {
        self.check(&opts.overrides)?;
        if let Some(dir) = &opts.out_dir {
            std::fs::create_dir_all(dir)
                .map_err(|e| ScenarioError::new(ErrorKind::Io, dir.display().to_string(), e.to_string()))?;
        }
        let started = Instant::now();
        let mut st = new_state(&self.path, &self.file, &self.source, &self.limits);
        st.name_scenario(&self.name());
        if let Some(seed) = opts.seed {
            st.config.seed = seed;
        }
        st.overrides = opts.overrides;
        st.out_dir = opts.out_dir.clone();
        st.record = opts.record;
        st.precision = opts.precision;
        st.record_every = opts.record_every;
        st.interrupt = opts.interrupt;
        st.progress = opts.progress;
        st.step_hook = opts.step_hook;
        if let Some(t) = opts.max_sim_time {
            st.max_sim_time = t;
        }
        st.max_wall_time = opts.max_wall_time;
        st.max_recording_bytes = opts.max_recording_bytes;
        st.live = opts.live;
        st.started = started;
        let state = Rc::new(RefCell::new(st));
        let e = engine(&self.limits, &state);
        let result = e.run_ast(&self.ast).and_then(|_| state.borrow_mut().check_held());
        drop(e);
        let mut st = state.borrow_mut();
        let mut error = result.err().map(|err| {
            let (loc, msg) = describe(&self.file, &err);
            let kind = if st.stop_reason.is_some() {
                ErrorKind::Interrupted
            } else if st.limit_reached.is_some() {
                ErrorKind::Limit
            } else {
                ErrorKind::Runtime
            };
            ScenarioError::new(kind, loc, msg)
        });
        if let (None, Some(msg)) = (&error, &st.stop_reason) {
            // The script caught the stop and ended by itself: still an interrupted run.
            error = Some(ScenarioError::new(ErrorKind::Interrupted, &self.file, msg.clone()));
        }
        if let (None, Some(msg)) = (&error, &st.limit_reached) {
            error = Some(ScenarioError::new(ErrorKind::Limit, &self.file, msg.clone()));
        }
        if st.cell.is_none() && error.is_none() {
            // A scenario that never simulated still gets its (empty) recording and summary.
            if let Err(err) = st.cell() {
                let (loc, msg) = describe(&self.file, &err);
                error = Some(ScenarioError::new(ErrorKind::Runtime, loc, msg));
            }
        }
        let mut summary = st.cell.as_ref().map(|c| c.summary()).unwrap_or_default();
        let events = st.cell.as_ref().map_or_else(Vec::new, |c| c.events().to_vec());
        let mut mcap = None;
        if let Some(cell) = st.cell.as_mut() {
            match cell.finish_recording() {
                Ok(Some(n)) => {
                    summary.mcap_messages = (!st.recording_failed).then_some(n);
                    mcap = st.mcap.clone();
                }
                Ok(None) => {}
                Err(err) => {
                    let t = cell.t();
                    let msg = format!(
                        "{err}: the recording could not be completed; it is readable up to its last complete chunk \
                         (at most up to t = {t:.3} s), summary.json covers the whole run"
                    );
                    mcap = st.mcap.clone();
                    if error.is_none() {
                        error = Some(ScenarioError::new(ErrorKind::Io, &self.file, msg));
                    }
                }
            }
        }
        summary.scenario = self.name();
        summary.seed = st.config.seed;
        summary.wall_time_s = started.elapsed().as_secs_f64();
        summary.real_time_factor = if summary.wall_time_s > 0.0 {
            summary.sim_time_s / summary.wall_time_s
        } else {
            0.0
        };
        summary.expectations = std::mem::take(&mut st.expectations);
        if let Some(p) = &mcap {
            summary.mcap = Some(p.display().to_string());
            summary.mcap_bytes = std::fs::metadata(p).ok().map(|m| m.len());
        }
        summary.outcome = match &error {
            Some(e) if e.kind == ErrorKind::Interrupted => "interrupted",
            Some(_) => "error",
            None if summary.expectations.failed > 0 => "expectation_failed",
            None => "ok",
        }
        .into();
        summary.error = error.as_ref().map(|e| e.to_string());
        let mut summary_path = None;
        let mut summary_error = None;
        if let Some(dir) = &opts.out_dir {
            let path = dir.join("summary.json");
            let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
            match write_file(&path, (text + "\n").as_bytes()) {
                Ok(()) => summary_path = Some(path),
                Err(e) => summary_error = Some(format!("cannot write {}: {e}", path.display())),
            }
        }
        Ok(RunReport {
            summary,
            error,
            mcap,
            summary_path,
            summary_error,
            files: std::mem::take(&mut st.files_written),
            events,
        })
    }
}

/// Writes a whole file and syncs it, so that a full disk shows up here and not later.
fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut f = std::fs::File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

impl State {
    fn name_scenario(&mut self, name: &str) {
        self.scenario = name.to_string();
    }
}
