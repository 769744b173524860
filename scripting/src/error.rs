//! A scenario's errors: what went wrong and where in the script.

use rhai::{EvalAltResult, Position};

/// What went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The file could not be read, or the output not written.
    Io,
    /// Syntax error.
    Compile,
    /// Unknown function, bad `--set` name (found before running).
    Check,
    /// An error while running (bad argument, out-of-range value, runaway loop, a failing
    /// simulation step).
    Runtime,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// A run-time limit was reached: simulated time, wall time or recording size
    /// ([`RunOptions`](crate::RunOptions)).
    Limit,
}

/// A scenario error with its place in the script.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct ScenarioError {
    /// What went wrong (it decides the exit code).
    pub kind: ErrorKind,
    /// `file:line:column` (or just the file).
    pub location: String,
    /// The reason, in prose.
    pub message: String,
}

impl ScenarioError {
    pub(crate) fn new(kind: ErrorKind, location: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            kind,
            location: location.into(),
            message: message.into(),
        }
    }

    /// The process exit code for this error: 130 for an interruption, else 2.
    pub fn exit_code(&self) -> u8 {
        match self.kind {
            ErrorKind::Interrupted => 130,
            _ => 2,
        }
    }
}

pub(crate) fn position_of(file: &str, pos: Position) -> String {
    match (pos.line(), pos.position()) {
        (Some(l), Some(c)) => format!("{file}:{l}:{c}"),
        (Some(l), None) => format!("{file}:{l}"),
        _ => file.to_string(),
    }
}

/// The innermost error with a position, and the call chain around it.
pub(crate) fn describe(file: &str, err: &EvalAltResult) -> (String, String) {
    let mut chain = Vec::new();
    let mut cur = err;
    let mut pos = err.position();
    while let EvalAltResult::ErrorInFunctionCall(name, _, inner, p) = cur {
        if !name.starts_with("anon$") {
            chain.push(format!("in call to function '{name}'"));
        } else {
            chain.push("in closure".to_string());
        }
        if !p.is_none() {
            pos = *p;
        }
        cur = inner;
        if !cur.position().is_none() {
            pos = cur.position();
        }
    }
    let msg = match cur {
        EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        EvalAltResult::ErrorTooManyOperations(_) => {
            "too many operations: the script ran away (an endless loop?); limit exceeded".to_string()
        }
        EvalAltResult::ErrorStackOverflow(_) => "call stack too deep (runaway recursion?)".to_string(),
        other => {
            let text = other.to_string();
            let suffix = format!(" ({})", other.position());
            text.strip_suffix(&suffix).map_or(text.clone(), str::to_string)
        }
    };
    let msg = if chain.is_empty() {
        msg
    } else {
        format!("{msg} ({})", chain.join(", "))
    };
    (position_of(file, pos), msg)
}
