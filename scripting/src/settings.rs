//! `--set NAME=VALUE` overrides and dotted parameter paths.
//!
//! A NAME is either a **setting** of the cell or a **script variable**:
//!
//! * a setting is a dotted path into the cell configuration ([`pathsnap_sim::CellConfig`] as
//!   JSON): `plant_inertia`, `controller_inertia`, `tool`, `seed`, `dt`, `grid`, `q0`,
//!   `plant.integrator`, `plant.sensor_noise.q_std`, `plant.tool_mass_error`,
//!   `payload_identification`, `drill.bit_diameter`,
//!   `operator.hand.stiffness`, `operator.reaction_time`, `params.snap.c_t`, ... Paths into
//!   the controller parameters may leave out `params.`: `switch.b_th=0.7`, `snap.c_t=4`,
//!   `impedance.stiffness[1]=800`, `tau_ext_feedback=true` (the first segment is one of
//!   `impedance`, `snap`, `nullspace`, `pseudoinverse`, `gravity_comp`, `setpoint`, `switch`,
//!   `observer`, `sample_time`, `tau_ext_feedback`, `torque_saturation`, `torque_rate_limit`).
//!   Array entries are addressed with `[i]`. The controller's gains may be given by their
//!   FMU names ([`pathsnap_control::gains::GAINS`]: `k_t`, `k_r`, `snap_c_t`, ..., with or
//!   without `params.`): setting one sets every entry it stands for (`k_t` both transversal
//!   stiffness entries), as the controller FMU's setter does; reading one gives the largest.
//!   The value must have the type of what it replaces
//!   (a number for a number, `true`/`false` for a flag, a name for an enumeration, JSON for an
//!   array or object, `null` to switch an optional value off); the changed configuration is
//!   validated as a whole (ranges, the Snap-In safety bound (4.20), ...).
//! * a script variable is a name the scenario reads with `variable("name", default)`; the value is
//!   converted to the type of the default.
//!
//! Settings win over the script: they are applied when the cell is built and again after
//! every `preset(...)` and `set_param(...)` of the script.

use pathsnap_control::gains::{gain, Gain, GAINS};
use serde_json::Value;

/// First path segments that address the controller parameters without `params.`.
pub const PARAM_KEYS: [&str; 12] = [
    "impedance",
    "snap",
    "nullspace",
    "pseudoinverse",
    "gravity_comp",
    "setpoint",
    "switch",
    "observer",
    "sample_time",
    "tau_ext_feedback",
    "torque_saturation",
    "torque_rate_limit",
];

/// A `--set` or parameter path that does not fit the configuration: the message names the
/// setting, the value and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SettingError {
    /// An entry (1-based) of a `;`-separated list of overrides ([`Override::parse_list`]).
    #[error("entry {entry} ({text:?}): {source}")]
    Entry {
        /// The entry, 1-based (blank entries count).
        entry: usize,
        /// Its text, trimmed.
        text: String,
        /// What is wrong with it.
        source: Box<SettingError>,
    },
    /// A `--set` argument without `=`.
    #[error("--set {arg:?}: expected NAME=VALUE")]
    NotAssignment {
        /// The argument as given.
        arg: String,
    },
    /// A `--set` NAME with characters a dotted path does not have.
    #[error("--set {arg:?}: NAME must be a dotted path of letters, digits, '_' and [i]")]
    BadName {
        /// The argument as given.
        arg: String,
    },
    /// A script variable's value that does not have the type of the script's default.
    #[error("--set {name}={text}: expected {expected} (the type of the default)")]
    VariableType {
        /// The variable.
        name: String,
        /// The value as given.
        text: String,
        /// The type the default has (`an integer`, `a number`, `true or false`).
        expected: &'static str,
    },
    /// A dotted path that cannot be read as one (`{path:?}: empty name`, `missing ']'`, ...).
    #[error("{path:?}: {problem}")]
    Syntax {
        /// The path.
        path: String,
        /// What is wrong with it.
        problem: PathProblem,
    },
    /// A key that the object at that place does not have.
    #[error("{path}: no parameter '{key}' (there are: {}{})", keys.join(", "), gain_list(*gains))]
    UnknownKey {
        /// The path.
        path: String,
        /// The key that is not there.
        key: String,
        /// The keys there are.
        keys: Vec<String>,
        /// The object is the controller parameters, which also take the gains' names.
        gains: bool,
    },
    /// An array index past the end.
    #[error("{path}: index {index} out of range (0 ..= {})", *len as i64 - 1)]
    OutOfRange {
        /// The path.
        path: String,
        /// The index given.
        index: usize,
        /// The array's length.
        len: usize,
    },
    /// A key on a value that has no fields.
    #[error("{path}: '{key}' does not exist ({kind} has no fields)")]
    NoFields {
        /// The path.
        path: String,
        /// The key.
        key: String,
        /// What the value there is (`a number`, ...).
        kind: &'static str,
    },
    /// An index on a value that is not an array.
    #[error("{path}: [{index}] on {kind} (not an array)")]
    NotAnArray {
        /// The path.
        path: String,
        /// The index.
        index: usize,
        /// What the value there is.
        kind: &'static str,
    },
    /// A value of another JSON type than the one it replaces.
    #[error("{path}: expected {expected}, got {got} ({value})")]
    Type {
        /// The path.
        path: String,
        /// What the replaced value is.
        expected: &'static str,
        /// What the new value is.
        got: &'static str,
        /// The new value.
        value: Value,
    },
    /// An array of another length than the one it replaces.
    #[error("{path}: expected {expected} entries, got {got}")]
    Length {
        /// The path.
        path: String,
        /// The replaced array's length.
        expected: usize,
        /// The new array's length.
        got: usize,
    },
}

/// A `--set` setting that cannot be applied to the cell configuration.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// The setting's path does not fit the configuration.
    #[error("--set {name}: {source}")]
    Setting {
        /// The setting's name as given.
        name: String,
        /// Why.
        source: SettingError,
    },
    /// The value does not fit the setting (the message names the allowed values).
    #[error("--set {name}={text}: {}", serde_message(source))]
    Value {
        /// The setting's name as given.
        name: String,
        /// The value as given.
        text: String,
        /// serde's reason.
        source: serde_json::Error,
    },
    /// The configuration with every setting applied is not one.
    #[error("--set: {}", serde_message(.0))]
    Config(serde_json::Error),
}

/// What is wrong with the syntax of a dotted path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathProblem {
    /// It starts with `.` or `[`, or is empty.
    #[error("empty name")]
    EmptyName,
    /// A `[` without its `]`.
    #[error("missing ']'")]
    MissingBracket,
    /// The text between `[` and `]` is not a non-negative integer.
    #[error("'{0}' is not an index")]
    NotAnIndex(String),
    /// Text after a `]` that is neither `.` nor `[`.
    #[error("unexpected '{0}'")]
    Unexpected(String),
}

/// `; or a gain: k_par, k_t, ...` after the keys of the controller parameters.
fn gain_list(gains: bool) -> String {
    if !gains {
        return String::new();
    }
    let names: Vec<&str> = GAINS.iter().map(|g| g.name).collect();
    format!("; or a gain: {}", names.join(", "))
}

/// One `--set NAME=VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The setting's dotted name (`impedance.stiffness[1]`, `seed`, a gain's name such as `k_t`,
    /// or a script variable).
    pub name: String,
    /// The value, as JSON.
    pub value: Value,
    /// The text as given.
    pub text: String,
}

impl Override {
    /// Parses `NAME=VALUE`. VALUE is JSON when it parses as JSON (numbers, `true`, `false`,
    /// `null`, arrays, objects, quoted strings), else a plain string.
    pub fn parse(arg: &str) -> Result<Self, SettingError> {
        let Some((name, text)) = arg.split_once('=') else {
            return Err(SettingError::NotAssignment { arg: arg.to_string() });
        };
        let name = name.trim();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
        {
            return Err(SettingError::BadName { arg: arg.to_string() });
        }
        let text = text.trim().to_string();
        let value = serde_json::from_str::<Value>(&text).unwrap_or_else(|_| Value::String(text.clone()));
        Ok(Self {
            name: name.to_string(),
            value,
            text,
        })
    }

    /// Parses `NAME=VALUE` entries separated by `;` (blank entries are skipped), each as
    /// [`Override::parse`]: one string for many overrides (the cell FMU's `set` parameter).
    pub fn parse_list(list: &str) -> Result<Vec<Self>, SettingError> {
        let entries = list
            .split(';')
            .map(str::trim)
            .enumerate()
            .filter(|(_, e)| !e.is_empty());
        entries
            .map(|(i, e)| {
                Self::parse(e).map_err(|source| SettingError::Entry {
                    entry: i + 1,
                    text: e.to_string(),
                    source: Box::new(source),
                })
            })
            .collect()
    }

    /// The path into the cell configuration, if NAME is a setting.
    pub fn config_path(&self) -> Option<String> {
        config_path(&self.name)
    }
}

/// The value of script variable `name` given as `--set name=...` (`o`), converted to the type
/// of the script's default: an integer, a finite number, `true`/`false`, a string, or anything
/// JSON for other defaults. The error names the variable, the value and the expected type.
pub fn variable_value(name: &str, default: &rhai::Dynamic, o: &Override) -> Result<rhai::Dynamic, SettingError> {
    use rhai::Dynamic;
    let bad = |expected: &'static str| SettingError::VariableType {
        name: name.to_string(),
        text: o.text.clone(),
        expected,
    };
    if default.is_int() {
        o.value.as_i64().map(Dynamic::from_int).ok_or_else(|| bad("an integer"))
    } else if default.is_float() {
        match o.value.as_f64() {
            Some(x) if x.is_finite() => Ok(Dynamic::from_float(x)),
            _ => Err(bad("a number")),
        }
    } else if default.is_bool() {
        o.value
            .as_bool()
            .map(Dynamic::from_bool)
            .ok_or_else(|| bad("true or false"))
    } else if default.is_string() {
        Ok(Dynamic::from(o.text.trim_matches('"').to_string()))
    } else {
        Ok(crate::convert::from_json(&o.value))
    }
}

/// serde's message for a value that does not fit, in the words of the `--set` documentation:
/// the allowed names of an enumeration, "a non-negative integer" for an unsigned field, without
/// serde's JSON line and column (the JSON is the program's, not the user's).
pub fn serde_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let text = match text.find(" at line ") {
        Some(i) => text[..i].to_string(),
        None => text,
    };
    let strip = |s: &str| s.replace('`', "");
    if let Some(rest) = text.strip_prefix("unknown variant ") {
        if let Some((got, allowed)) = rest.split_once(", expected ") {
            let allowed = allowed.trim_start_matches("one of ");
            let allowed = strip(allowed).replace(" or ", ", ");
            return format!("unknown value \"{}\" (allowed: {allowed})", strip(got));
        }
    }
    for prefix in ["invalid value: ", "invalid type: "] {
        if let Some(rest) = text.strip_prefix(prefix) {
            if let Some((got, want)) = rest.split_once(", expected ") {
                let got = strip(got);
                let got = got.split_once(' ').map_or(got.as_str(), |(_, v)| v).to_string();
                let want = match want {
                    "u8" | "u16" | "u32" | "u64" | "usize" => format!("an integer in 0 ..= {}", max_of(want)),
                    "i8" | "i16" | "i32" | "i64" | "isize" => "an integer".to_string(),
                    "f32" | "f64" => "a number".to_string(),
                    "a boolean" => "true or false".to_string(),
                    other => strip(other),
                };
                return format!("{got} is not allowed (expected {want})");
            }
        }
    }
    text
}

fn max_of(t: &str) -> String {
    match t {
        "u8" => u8::MAX.to_string(),
        "u16" => u16::MAX.to_string(),
        "u32" => u32::MAX.to_string(),
        _ => u64::MAX.to_string(),
    }
}

/// `switch.b_th` -> `params.switch.b_th`, a gain's name `k_t` -> `params.k_t`; cell keys
/// unchanged; anything else is not a setting.
pub fn config_path(name: &str) -> Option<String> {
    let first = name.split(['.', '[']).next().unwrap_or("");
    if PARAM_KEYS.contains(&first) || gain(name).is_some() {
        return Some(format!("params.{name}"));
    }
    const CELL_KEYS: [&str; 15] = [
        "plant_inertia",
        "controller_inertia",
        "tool",
        "plant",
        "q0",
        "panels",
        "drill",
        "paths",
        "grid",
        "mode",
        "params",
        "operator",
        "seed",
        "dt",
        "payload_identification",
    ];
    CELL_KEYS.contains(&first).then(|| name.to_string())
}

enum Seg {
    Key(String),
    Index(usize),
}

fn segments(path: &str) -> Result<Vec<Seg>, SettingError> {
    let syntax = |problem| SettingError::Syntax {
        path: path.to_string(),
        problem,
    };
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && out.is_empty() {
            return Err(syntax(PathProblem::EmptyName));
        }
        if !key.is_empty() {
            out.push(Seg::Key(key.to_string()));
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| syntax(PathProblem::MissingBracket))?;
            let idx: usize = rest[1..close]
                .parse()
                .map_err(|_| syntax(PathProblem::NotAnIndex(rest[1..close].to_string())))?;
            out.push(Seg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(syntax(PathProblem::Unexpected(rest.to_string())));
            }
        }
    }
    Ok(out)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a flag (true/false)",
        Value::Number(_) => "a number",
        Value::String(_) => "a name",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The first key of a dotted path (`impedance` of `impedance.stiffness[1]`).
fn head(path: &str) -> &str {
    path.split(['.', '[']).next().unwrap_or(path)
}

/// Is `m` the controller parameters (it has the first key of every gain's path)?
fn is_params(m: &serde_json::Map<String, Value>) -> bool {
    GAINS.iter().all(|g| m.contains_key(head(g.path)))
}

/// The gain named `key`, if `cur` is the controller parameters and has no field of that name.
fn gain_at(cur: &Value, key: &str) -> Option<&'static Gain> {
    match cur {
        Value::Object(m) if !m.contains_key(key) && is_params(m) => gain(key),
        _ => None,
    }
}

/// The value at `path` in `root` (for reading a parameter). In the controller parameters a
/// gain's name (`k_t`, [`GAINS`]) reads as the largest of the entries it stands for.
pub fn get<'a>(root: &'a Value, path: &str) -> Result<&'a Value, SettingError> {
    let segs = segments(path)?;
    let last = segs.len().saturating_sub(1);
    let mut cur = root;
    for (n, seg) in segs.into_iter().enumerate() {
        if let (true, Seg::Key(k)) = (n == last, &seg) {
            if let Some(g) = gain_at(cur, k) {
                return get_gain(cur, g);
            }
        }
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Object(m)) => m.get(&k).ok_or_else(|| unknown_key(path, &k, m))?,
            (Seg::Index(i), Value::Array(a)) => a.get(i).ok_or_else(|| SettingError::OutOfRange {
                path: path.to_string(),
                index: i,
                len: a.len(),
            })?,
            (seg, other) => return Err(no_such_entry(path, seg, other)),
        };
    }
    Ok(cur)
}

/// The largest of the entries gain `g` stands for in the controller parameters `params`.
fn get_gain<'a>(params: &'a Value, g: &Gain) -> Result<&'a Value, SettingError> {
    let mut best: Option<(&Value, f64)> = None;
    for p in g.set_paths() {
        let v = get(params, &p)?;
        let x = v.as_f64().unwrap_or(f64::NEG_INFINITY);
        if best.is_none_or(|(_, b)| x > b) {
            best = Some((v, x));
        }
    }
    best.map(|(v, _)| v)
        .ok_or_else(|| unknown_key(g.name, g.name, &serde_json::Map::new()))
}

/// A key on a value without fields, or an index on a value that is not an array.
fn no_such_entry(path: &str, seg: Seg, v: &Value) -> SettingError {
    let (path, kind) = (path.to_string(), kind(v));
    match seg {
        Seg::Key(key) => SettingError::NoFields { path, key, kind },
        Seg::Index(index) => SettingError::NotAnArray { path, index, kind },
    }
}

fn unknown_key(path: &str, key: &str, m: &serde_json::Map<String, Value>) -> SettingError {
    SettingError::UnknownKey {
        path: path.to_string(),
        key: key.to_string(),
        keys: m.keys().cloned().collect(),
        gains: is_params(m),
    }
}

/// Replaces the value at `path` in `root` by `value`, which must have the same JSON type
/// (numbers for numbers, ...; `null` and a number are interchangeable for optional values).
/// In the controller parameters a gain's name (`k_t`, [`GAINS`]) sets every entry it stands
/// for to `value` (a number), as [`Gain::set`] does.
pub fn set(root: &mut Value, path: &str, value: Value) -> Result<(), SettingError> {
    let segs = segments(path)?;
    let last = segs.len().saturating_sub(1);
    let mut cur = root;
    for (n, seg) in segs.into_iter().enumerate() {
        if let (true, Seg::Key(k)) = (n == last, &seg) {
            if let Some(g) = gain_at(cur, k) {
                return set_gain(cur, g, path, value);
            }
        }
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Object(m)) => {
                if !m.contains_key(&k) {
                    return Err(unknown_key(path, &k, m));
                }
                // The key is there: the entry is the existing value.
                m.entry(k).or_insert(Value::Null)
            }
            (Seg::Index(i), Value::Array(a)) => {
                let len = a.len();
                a.get_mut(i).ok_or_else(|| SettingError::OutOfRange {
                    path: path.to_string(),
                    index: i,
                    len,
                })?
            }
            (seg, other) => return Err(no_such_entry(path, seg, other)),
        };
    }
    let compatible = matches!(
        (&*cur, &value),
        (Value::Bool(_), Value::Bool(_))
            | (Value::Number(_), Value::Number(_))
            | (Value::String(_), Value::String(_))
            | (Value::Array(_), Value::Array(_))
            | (Value::Object(_), Value::Object(_))
            | (Value::Null, _)
            | (_, Value::Null)
    );
    if !compatible {
        return Err(SettingError::Type {
            path: path.to_string(),
            expected: kind(cur),
            got: kind(&value),
            value,
        });
    }
    if let (Value::Array(old), Value::Array(new)) = (&*cur, &value) {
        if old.len() != new.len() {
            return Err(SettingError::Length {
                path: path.to_string(),
                expected: old.len(),
                got: new.len(),
            });
        }
    }
    *cur = value;
    Ok(())
}

/// Sets every entry gain `g` stands for in the controller parameters `params` to `value`.
fn set_gain(params: &mut Value, g: &Gain, path: &str, value: Value) -> Result<(), SettingError> {
    if !value.is_number() {
        return Err(SettingError::Type {
            path: path.to_string(),
            expected: "a number",
            got: kind(&value),
            value,
        });
    }
    for p in g.set_paths() {
        set(params, &p, value.clone())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn dotted_paths_set_and_get_with_type_checks() {
        let mut v = json!({"params": {"switch": {"b_th": 0.8, "shape": "jerk_matched"}, "k": [1.0, 2.0], "lim": null}});
        set(&mut v, "params.switch.b_th", json!(0.7)).unwrap();
        set(&mut v, "params.k[1]", json!(5.0)).unwrap();
        set(&mut v, "params.lim", json!(2.0)).unwrap();
        assert_eq!(get(&v, "params.switch.b_th").unwrap(), &json!(0.7));
        assert_eq!(get(&v, "params.k[1]").unwrap(), &json!(5.0));
        let e = set(&mut v, "params.switch.bth", json!(0.7)).unwrap_err().to_string();
        assert!(e.contains("no parameter 'bth'") && e.contains("b_th"), "{e}");
        assert!(set(&mut v, "params.switch.b_th", json!("high"))
            .unwrap_err()
            .to_string()
            .contains("expected a number"));
        assert!(set(&mut v, "params.k[5]", json!(1.0))
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        assert!(set(&mut v, "params.k", json!([1.0]))
            .unwrap_err()
            .to_string()
            .contains("2 entries"));
    }

    #[test]
    fn names_are_settings_or_variables() {
        assert_eq!(config_path("switch.b_th").as_deref(), Some("params.switch.b_th"));
        assert_eq!(
            config_path("impedance.stiffness[1]").as_deref(),
            Some("params.impedance.stiffness[1]")
        );
        assert_eq!(config_path("plant_inertia").as_deref(), Some("plant_inertia"));
        assert_eq!(config_path("push_force"), None);
        let o = Override::parse("snap.c_t=4").unwrap();
        assert_eq!(o.value, json!(4));
        assert_eq!(Override::parse("tool=none").unwrap().value, json!("none"));
        assert!(Override::parse("novalue").is_err());
        assert!(Override::parse("bad name=1").is_err());
    }

    #[test]
    fn a_list_of_overrides_is_split_at_semicolons_and_names_its_bad_entry() {
        let o = Override::parse_list(" snap.c_t=4; ;push_force = 60;").expect("valid");
        let got: Vec<(&str, &Value)> = o.iter().map(|o| (o.name.as_str(), &o.value)).collect();
        assert_eq!(got, [("snap.c_t", &json!(4)), ("push_force", &json!(60))]);
        assert!(Override::parse_list(" ; ").expect("blank").is_empty());
        let e = Override::parse_list("a=1; ;b").expect_err("entry 3").to_string();
        assert_eq!(e, "entry 3 (\"b\"): --set \"b\": expected NAME=VALUE");
    }

    #[test]
    fn a_gain_name_addresses_its_entries_in_the_controller_parameters_only() {
        assert_eq!(config_path("k_t").as_deref(), Some("params.k_t"));
        assert_eq!(config_path("observer_gain").as_deref(), Some("params.observer_gain"));
        assert_eq!(config_path("k_q"), None);
        let p = pathsnap_control::Preset::PathSwitch.params();
        let mut v = json!({ "params": serde_json::to_value(p).unwrap(), "plant": {"k": 1.0} });
        v["params"]["impedance"]["stiffness"][4] = json!(70.0);
        // Reading: the largest entry, as the FMU's getter.
        let mut q = p;
        q.impedance.stiffness[4] = 70.0;
        let k_r = gain("k_r").unwrap();
        assert_eq!(get(&v, "params.k_r").unwrap(), &json!(k_r.get(&q)));
        // Setting: every entry, as the FMU's setter.
        set(&mut v, "params.k_r", json!(12.5)).unwrap();
        k_r.set(&mut q, 12.5);
        assert_eq!(v["params"], serde_json::to_value(q).unwrap());
        // Elsewhere a gain's name is no key.
        let e = set(&mut v, "plant.k_r", json!(1.0)).unwrap_err().to_string();
        assert_eq!(e, "plant.k_r: no parameter 'k_r' (there are: k)");
        let e = set(&mut v, "params.k_q", json!(1.0)).unwrap_err().to_string();
        assert!(e.ends_with("; or a gain: k_par, k_t, k_r, d_par, d_t, d_r, snap_d0_t, snap_c_t, snap_d0_r, snap_c_r, switch_b_th, switch_eps_f, switch_eps_d, observer_gain)"), "{e}");
        assert!(matches!(
            set(&mut v, "params.k_t", json!(true)),
            Err(SettingError::Type {
                expected: "a number",
                got: "a flag (true/false)",
                ..
            })
        ));
        assert!(matches!(
            set(&mut v, "params.k_q", json!(1.0)),
            Err(SettingError::UnknownKey { gains: true, .. })
        ));
        assert!(matches!(
            get(&v, "params.impedance.stiffness[6]"),
            Err(SettingError::OutOfRange { index: 6, len: 6, .. })
        ));
    }
}
