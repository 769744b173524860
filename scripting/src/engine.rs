//! The sandboxed Rhai engine: its limits, the API registered against a run's state, and a
//! fresh state for a script.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

use pathsnap_sim::recording::Precision;
use pathsnap_sim::summary::Expectations;
use pathsnap_sim::CellConfig;
use rhai::{Engine, OptimizationLevel};

use crate::api;
use crate::state::State;

/// Engine limits (documented in `scenarios/README.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Script operations per run (a runaway loop stops here: about 1-3 s of wall time).
    pub max_operations: u64,
    /// Function call depth (runaway recursion stops here).
    pub max_call_levels: usize,
    /// Expression nesting depth at the top level.
    pub max_expr_depth: usize,
    /// Expression nesting depth inside functions.
    pub max_function_expr_depth: usize,
    /// Longest string \[bytes\].
    pub max_string_size: usize,
    /// Largest array \[entries\].
    pub max_array_size: usize,
    /// Largest object map \[entries\].
    pub max_map_size: usize,
    /// Simulated time a run may reach \[s\].
    pub max_sim_time: f64,
    /// Largest script file \[bytes\].
    pub max_script_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_operations: 20_000_000,
            max_call_levels: 48,
            max_expr_depth: 64,
            max_function_expr_depth: 32,
            max_string_size: 64 * 1024,
            max_array_size: 100_000,
            max_map_size: 10_000,
            max_sim_time: 3600.0,
            max_script_bytes: 1 << 20,
        }
    }
}

/// A sandboxed engine with the API registered against `state`.
pub(crate) fn engine(limits: &Limits, state: &Rc<RefCell<State>>) -> Engine {
    let mut e = Engine::new();
    e.set_max_operations(limits.max_operations)
        .set_max_call_levels(limits.max_call_levels)
        .set_max_expr_depths(limits.max_expr_depth, limits.max_function_expr_depth)
        .set_max_string_size(limits.max_string_size)
        .set_max_array_size(limits.max_array_size)
        .set_max_map_size(limits.max_map_size)
        .set_strict_variables(true)
        .set_optimization_level(OptimizationLevel::Simple);
    e.disable_symbol("eval");
    let s = state.clone();
    e.on_print(move |text| {
        if let Ok(mut st) = s.try_borrow_mut() {
            if let Some(c) = st.cell.as_mut() {
                c.event(pathsnap_sim::EventLevel::Info, "script", text.to_string());
            }
        }
    });
    let s = state.clone();
    e.on_debug(move |text, _, pos| {
        if let Ok(mut st) = s.try_borrow_mut() {
            let at = st.at(pos);
            if let Some(c) = st.cell.as_mut() {
                c.event(pathsnap_sim::EventLevel::Info, "script", format!("{at}: {text}"));
            }
        }
    });
    api::register(&mut e, state);
    e
}

/// The names of the scenario API's functions (sorted, each once).
pub fn api_function_names() -> Vec<String> {
    let limits = Limits::default();
    let state = Rc::new(RefCell::new(new_state(Path::new("x.rhai"), "x.rhai", "", &limits)));
    let e = engine(&limits, &state);
    let mut names: Vec<String> = e
        .gen_fn_signatures(false)
        .iter()
        .filter_map(|s| s.split('(').next().map(|n| n.trim().to_string()))
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Functions that are part of the language rather than registered.
pub(crate) const KEYWORD_FUNCTIONS: [&str; 11] = [
    "Fn",
    "call",
    "curry",
    "type_of",
    "print",
    "debug",
    "is_def_var",
    "is_def_fn",
    "is_shared",
    "eval",
    "this",
];

pub(crate) fn new_state(path: &Path, file: &str, source: &str, limits: &Limits) -> State {
    State {
        config: CellConfig::default(),
        cell: None,
        overrides: Vec::new(),
        script_dir: path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        script_file: file.to_string(),
        scenario: String::new(),
        source: source.to_string(),
        out_dir: None,
        record: false,
        precision: Precision::Compact,
        record_every: 1,
        interrupt: None,
        progress: None,
        step_hook: None,
        live: None,
        next_progress: 0.0,
        started: Instant::now(),
        expectations: Expectations::default(),
        files_written: Vec::new(),
        max_sim_time: limits.max_sim_time,
        max_wall_time: None,
        max_recording_bytes: None,
        limit_reached: None,
        recording_failed: false,
        stop_reason: None,
        vars_read: BTreeSet::new(),
        mcap: None,
        held: None,
        preset: None,
    }
}
