//! Static checks of a compiled scenario, run by [`Scenario::compile`](crate::Scenario::compile)
//! and so by `pathsnap check` before anything is simulated:
//!
//! * every call of a registered, standard or script-defined function has an argument count
//!   that one of its overloads accepts;
//! * every **literal** argument of a scenario-API function has the right type and, for names
//!   (modes, presets, inertia sets, tools) and hole numbers, an allowed value: `mode("snapin")`,
//!   `run("ten")` or `start_before_hole(4)` are errors before the run starts, with the same
//!   message the run would give. Arguments computed at run time are checked when they are used.
//!
//! The converters are those of the running API ([`crate::convert`]), so a literal is accepted
//! here exactly when the run would accept it.

use std::collections::{BTreeMap, BTreeSet};

use rhai::{Dynamic, Engine, Expr, Position, AST};

use crate::convert::{self, R};

/// What a scenario-API argument must be (checked on literals only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Arg {
    /// Anything (checked at run time).
    Any,
    /// A finite number (integer or float).
    Num,
    /// A duration in seconds, `0 ..= max`.
    Secs(f64),
    /// A string.
    Str,
    /// `true` or `false`.
    Bool,
    /// An array of `n` numbers.
    Nums(usize),
    /// An object map (options).
    Map,
    /// A controller mode name.
    Mode,
    /// A parameter preset name.
    Preset,
    /// An inertia set name.
    Inertia,
    /// A tool name.
    Tool,
    /// A hole number of the reference cell (1-based).
    Hole,
    /// A path: 0-based index or name.
    Path,
}

use Arg::*;

/// Largest single `run`/`wait` duration and operator motion duration [s] (as the API checks).
const MAX_WAIT: f64 = 3600.0;
const MAX_MOVE: f64 = 600.0;

/// The arguments of the scenario API's functions, per overload (by argument count): the label
/// the API uses in its messages and the kind. Functions not listed take no arguments or only
/// arguments checked at run time; a test checks that every entry is a registered function with
/// that argument count.
pub(crate) const API_ARGS: &[(&str, &[(&str, Arg)])] = &[
    ("plant_inertia", &[("", Inertia)]),
    ("controller_inertia", &[("", Inertia)]),
    ("tool", &[("", Tool)]),
    ("start_joints_deg", &[("", Nums(7))]),
    ("start_before_hole", &[("", Hole)]),
    ("configure", &[("key", Str), ("value", Any)]),
    (
        "add_line",
        &[
            ("name", Str),
            ("start", Nums(3)),
            ("end", Nums(3)),
            ("orientation", Nums(3)),
        ],
    ),
    (
        "add_drilling_path",
        &[("name", Str), ("tip", Nums(3)), ("orientation", Nums(3))],
    ),
    ("load_tasks", &[("file", Str)]),
    ("add_panel", &[("spec", Map)]),
    ("orientation_grid", &[("n_phi", Num), ("n_theta", Num), ("n_psi", Num)]),
    ("variable", &[("name", Str), ("default", Any)]),
    ("write_tasks", &[("file", Str)]),
    ("mode", &[("", Mode)]),
    // mode(name, preset) or mode("path_following", path): the second is checked below.
    ("mode", &[("", Mode), ("", Any)]),
    ("preset", &[("", Preset)]),
    ("set_param", &[("key", Str), ("value", Any)]),
    ("param", &[("key", Str)]),
    (
        "move_to",
        &[("pos", Nums(3)), ("orientation", Nums(3)), ("seconds", Secs(MAX_MOVE))],
    ),
    ("move_tip_to", &[("pos", Nums(3)), ("seconds", Secs(MAX_MOVE))]),
    ("move_by", &[("delta", Nums(3)), ("seconds", Secs(MAX_MOVE))]),
    ("turn_to", &[("orientation", Nums(3)), ("seconds", Secs(MAX_MOVE))]),
    ("turn_by", &[("rotation vector", Nums(3)), ("seconds", Secs(MAX_MOVE))]),
    ("hold_orientation", &[("", Bool)]),
    ("hold_position", &[("", Bool)]),
    ("brace", &[("", Bool)]),
    ("wait_move", &[("timeout", Secs(MAX_WAIT))]),
    ("apply_force", &[("vector", Nums(3))]),
    ("apply_force", &[("vector", Nums(3)), ("options", Map)]),
    ("apply_torque", &[("vector", Nums(3))]),
    ("apply_torque", &[("vector", Nums(3)), ("options", Map)]),
    (
        "vibrate",
        &[("amplitude", Nums(3)), ("frequency", Num), ("options", Map)],
    ),
    ("push_along_drill", &[("force", Num), ("options", Map)]),
    ("stop_push", &[("id", Num)]),
    ("push_level", &[("id", Num)]),
    ("push_toward", &[("path", Path), ("options", Map)]),
    ("switch_to", &[("path", Path)]),
    ("switch_to", &[("path", Path), ("options", Map)]),
    ("teach", &[("name", Str)]),
    ("spindle", &[("", Bool)]),
    ("start_drilling", &[("options", Map)]),
    ("drill_hole", &[("options", Map)]),
    ("identify_load", &[("options", Map)]),
    ("run", &[("seconds", Secs(MAX_WAIT))]),
    ("wait_until", &[("condition", Any), ("timeout", Secs(MAX_WAIT))]),
    ("path_name", &[("path", Path)]),
    ("path_point", &[("path", Path), ("distance", Num)]),
    ("path_euler", &[("path", Path)]),
    ("path_axis", &[("path", Path)]),
    ("path_length", &[("path", Path)]),
    ("hole_pos", &[("", Hole)]),
    ("hole_euler", &[("", Hole)]),
    ("hole_axis", &[("", Hole)]),
    ("xi", &[("path", Path)]),
    ("orientation_mu", &[("orientation", Nums(3))]),
    ("orientation_error", &[("orientation", Nums(3))]),
    ("expect", &[("condition", Bool), ("message", Str)]),
    (
        "expect_near",
        &[("value", Any), ("expected", Any), ("tolerance", Num), ("message", Str)],
    ),
    ("expect_below", &[("value", Num), ("limit", Num), ("message", Str)]),
    ("expect_above", &[("value", Num), ("limit", Num), ("message", Str)]),
    ("note", &[("message", Str)]),
];

/// Argument counts accepted by each function the engine knows (registered and standard), from
/// its signatures.
pub(crate) fn engine_arities(e: &Engine) -> BTreeMap<String, BTreeSet<usize>> {
    let mut out: BTreeMap<String, BTreeSet<usize>> = BTreeMap::new();
    for sig in e.gen_fn_signatures(true) {
        let sig = sig
            .strip_prefix("get$")
            .or_else(|| sig.strip_prefix("set$"))
            .unwrap_or(&sig);
        let Some((name, rest)) = sig.split_once('(') else {
            continue;
        };
        out.entry(name.trim().to_string())
            .or_default()
            .insert(count_params(rest));
    }
    out
}

/// The number of parameters in `a: T, b: U) -> R` (commas at nesting depth 0 before `)`).
fn count_params(rest: &str) -> usize {
    let mut depth = 0usize;
    let mut n = 0;
    let mut any = false;
    for c in rest.chars() {
        match c {
            '(' | '<' | '[' => depth += 1,
            ')' if depth == 0 => break,
            ')' | '>' | ']' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => n += 1,
            c if !c.is_whitespace() => any = true,
            _ => {}
        }
    }
    if any {
        n + 1
    } else {
        0
    }
}

/// A problem found: position and message.
pub(crate) type Finding = (Position, String);

/// Checks argument counts and literal arguments of every function call in `ast`.
/// `arities` are the engine's; the script's own functions are added here. Functions whose
/// name the engine and the script do not know are left to the unknown-function check.
pub(crate) fn check_calls(ast: &AST, arities: &BTreeMap<String, BTreeSet<usize>>, skip: &[&str]) -> Option<Finding> {
    let mut arities = arities.clone();
    let script_fns: BTreeSet<String> = ast.iter_functions().map(|f| f.name.to_string()).collect();
    for f in ast.iter_functions() {
        arities.entry(f.name.to_string()).or_default().insert(f.params.len());
    }
    let mut found: Option<Finding> = None;
    ast.walk(&mut |nodes| {
        let call = match nodes.last() {
            Some(rhai::ASTNode::Expr(Expr::FnCall(f, pos)) | rhai::ASTNode::Stmt(rhai::Stmt::FnCall(f, pos)))
                if !f.is_operator_call() =>
            {
                Some((f, *pos))
            }
            _ => None,
        };
        if let Some((f, pos)) = call {
            let name = f.name.as_str();
            if !skip.contains(&name) {
                if let Some(counts) = arities.get(name) {
                    if !counts.contains(&f.args.len()) {
                        let mut msg = arity_message(name, f.args.len(), counts);
                        if !script_fns.contains(name) {
                            msg.push_str(" (see scenarios/README.md for the scenario API)");
                        }
                        found = Some((pos, msg));
                    } else if let Some((p, m)) = check_literals(name, &f.args) {
                        found = Some((if p.is_none() { pos } else { p }, m));
                    }
                }
            }
        }
        found.is_none()
    });
    found
}

fn arity_message(name: &str, got: usize, counts: &BTreeSet<usize>) -> String {
    let plural = |n: usize| if n == 1 { "argument" } else { "arguments" };
    let want: Vec<String> = counts.iter().map(usize::to_string).collect();
    let want = match want.len() {
        1 => format!("{} {}", want[0], plural(counts.iter().next().copied().unwrap_or(0))),
        _ => format!("{} arguments", want.join(" or ")),
    };
    format!("{name}: called with {got} {}, takes {want}", plural(got))
}

/// The value of a literal argument, if it is one (constants, arrays and maps of constants).
fn literal(e: &Expr) -> Option<Dynamic> {
    match e {
        Expr::Map(..) | Expr::Array(..) | Expr::DynamicConstant(..) | Expr::Unit(..) => e.get_literal_value(None),
        _ if e.is_constant() => e.get_literal_value(None),
        _ => None,
    }
}

/// The first literal argument that the API would reject: the message (the call's position is
/// the run's: errors point at the call).
fn check_literals(name: &str, args: &[Expr]) -> Option<Finding> {
    let spec = API_ARGS
        .iter()
        .find(|(n, kinds)| *n == name && kinds.len() == args.len())
        .map(|(_, kinds)| *kinds)?;
    let lits: Vec<Option<Dynamic>> = args.iter().map(literal).collect();
    let problem = |e: &rhai::EvalAltResult, v: &Dynamic| {
        let msg = message_of(e);
        let lit = format!("{v:?}");
        let msg = if msg.contains(&lit) {
            msg
        } else {
            format!("{msg} (the literal {lit})")
        };
        Some((Position::NONE, msg))
    };
    for ((label, kind), lit) in spec.iter().zip(&lits) {
        let Some(v) = lit else { continue };
        let what = if label.is_empty() {
            name.to_string()
        } else {
            format!("{name} {label}")
        };
        if let Err(e) = check_arg(name, &what, *kind, v) {
            return problem(&e, v);
        }
    }
    // mode(name, x): a preset, or a path for path_following.
    if name == "mode" && args.len() == 2 {
        if let (Some(m), Some(x)) = (&lits[0], &lits[1]) {
            let m = m
                .clone()
                .into_immutable_string()
                .map(|s| s.to_string())
                .unwrap_or_default();
            let (kind, what) = if m == "path_following" {
                (Path, "mode path")
            } else {
                (Preset, "mode preset")
            };
            if let Err(e) = check_arg(name, what, kind, x) {
                return problem(&e, x);
            }
        }
    }
    None
}

fn message_of(e: &rhai::EvalAltResult) -> String {
    match e {
        rhai::EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        other => other.to_string(),
    }
}

fn check_arg(name: &str, what: &str, kind: Arg, v: &Dynamic) -> R<()> {
    match kind {
        Any => Ok(()),
        Num => convert::num(what, v).map(drop),
        Secs(max) => convert::num_in(what, v, 0.0, max, " s").map(drop),
        Str => convert::string(what, v).map(drop),
        Bool => convert::boolean(what, v).map(drop),
        Nums(n) => convert::nums(what, v, n).map(drop),
        Map => {
            if v.is_map() || v.is_unit() {
                Ok(())
            } else {
                convert::fail(format!("{what} must be an options map #{{...}}, got {}", v.type_name()))
            }
        }
        Mode => {
            let s = convert::string(what, v)?;
            if name == "mode" && s == "path_following" {
                return Ok(());
            }
            crate::api::mode_of(name, &s, None).map(drop)
        }
        Preset => {
            let s = convert::string(what, v)?;
            crate::api::preset_of(what, &s).map(drop)
        }
        Inertia => {
            let s = convert::string(what, v)?;
            s.parse::<pathsnap_models::InertiaSet>()
                .map(drop)
                .or_else(|e| convert::fail(format!("{name}: {e}")))
        }
        Tool => {
            let s = convert::string(what, v)?;
            s.parse::<pathsnap_models::ToolKind>()
                .map(drop)
                .or_else(|e| convert::fail(format!("{name}: {e}")))
        }
        Hole => {
            let n = convert::num(what, v)?;
            let holes = pathsnap_sim::reference::HOLES.len();
            if n.fract() != 0.0 || n < 1.0 || n > holes as f64 {
                return convert::fail(format!("{name}: hole {n} out of range (1 ..= {holes})"));
            }
            Ok(())
        }
        Path => {
            if v.is_string() {
                return Ok(()); // names are known only once the paths are set up
            }
            match v.as_int() {
                Ok(i) if i >= 0 => Ok(()),
                Ok(i) => convert::fail(format!("{what}: path index {i} out of range (0-based)")),
                Err(t) => convert::fail(format!("{what}: a path is an index or a name, got {t}")),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;
    use std::path::Path;
    use std::rc::Rc;

    fn arities() -> BTreeMap<String, BTreeSet<usize>> {
        let limits = crate::engine::Limits::default();
        let state = Rc::new(RefCell::new(crate::engine::new_state(
            Path::new("x.rhai"),
            "x.rhai",
            "",
            &limits,
        )));
        engine_arities(&crate::engine::engine(&limits, &state))
    }

    #[test]
    fn every_argument_spec_is_a_registered_overload() {
        let a = arities();
        for (name, kinds) in API_ARGS {
            let counts = a.get(*name).unwrap_or_else(|| panic!("{name} is not registered"));
            assert!(
                counts.contains(&kinds.len()),
                "{name} has no overload with {} arguments ({counts:?})",
                kinds.len()
            );
        }
        // The engine's own signatures parse to the argument counts the API documents.
        assert_eq!(a["run"], BTreeSet::from([1]));
        assert_eq!(a["mode"], BTreeSet::from([1, 2]));
        assert_eq!(a["grab"], BTreeSet::from([0]));
        assert_eq!(a["expect_near"], BTreeSet::from([4]));
    }

    #[test]
    fn parameter_lists_are_counted_at_depth_zero() {
        assert_eq!(count_params(") -> int"), 0);
        assert_eq!(count_params("x: int) -> int"), 1);
        assert_eq!(
            count_params("a: Dynamic, b: Dynamic) -> Result<Dynamic, Box<EvalAltResult>>"),
            2
        );
        assert_eq!(count_params("f: FnPtr, m: Map<String, Dynamic>, x: int)"), 3);
    }
}
