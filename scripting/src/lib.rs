//! # pathsnap-scripting
//!
//! Sandboxed Rhai scenarios driving the pathsnap cell ([`pathsnap_sim::Cell`]).
//!
//! A scenario is compiled once ([`Scenario::load`]) in an engine with limits (operations,
//! call depth, expression depth, string/array/map sizes, strict variables, no `eval`, no
//! modules, no clock, no file access except `load_tasks` (read, relative to the script) and
//! `write_tasks` (into the run's output directory)), checked statically (unknown functions,
//! unknown `--set` names) and run ([`Scenario::run`]): the script describes, Rust executes.
//! The API is in [`api`]; `scenarios/README.md` documents every function with an example.
//!
//! Errors (syntax, unknown function, wrong argument type, out-of-range value, runaway loop,
//! deep recursion, a NaN, a failing simulation) end the run with a [`ScenarioError`] naming
//! `file:line:column` and the reason; the MCAP recording and `summary.json` are still written.

#![deny(missing_docs)]

pub mod api;
pub mod convert;
mod engine;
mod error;
mod lint;
pub mod observe;
mod scenario;
pub mod settings;
pub mod state;

pub use engine::{api_function_names, Limits};
pub use error::{ErrorKind, ScenarioError};
pub use observe::{collect_rows, run_hooked, run_observed, run_rows, CollectedRun, Observed, ObservedRun, Observer};
pub use scenario::{RunOptions, RunReport, Scenario};
pub use settings::Override;
pub use state::{Progress, ProgressFn, StepHook};
