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
//!   Array entries are addressed with `[i]`. The value must have the type of what it replaces
//!   (a number for a number, `true`/`false` for a flag, a name for an enumeration, JSON for an
//!   array or object, `null` to switch an optional value off); the changed configuration is
//!   validated as a whole (ranges, the Snap-In safety bound (4.20), ...).
//! * a script variable is a name the scenario reads with `variable("name", default)`; the value is
//!   converted to the type of the default.
//!
//! Settings win over the script: they are applied when the cell is built and again after
//! every `preset(...)` and `set_param(...)` of the script.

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
#[error("{0}")]
pub struct SettingError(pub String);

impl std::ops::Deref for SettingError {
    type Target = str;
    /// The message.
    fn deref(&self) -> &str {
        &self.0
    }
}

/// One `--set NAME=VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The setting's dotted name (`impedance.stiffness[1]`, `seed`, or a script variable).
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
        Self::parse_text(arg).map_err(SettingError)
    }

    fn parse_text(arg: &str) -> Result<Self, String> {
        let Some((name, text)) = arg.split_once('=') else {
            return Err(format!("--set {arg:?}: expected NAME=VALUE"));
        };
        let name = name.trim();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
        {
            return Err(format!(
                "--set {arg:?}: NAME must be a dotted path of letters, digits, '_' and [i]"
            ));
        }
        let text = text.trim().to_string();
        let value = serde_json::from_str::<Value>(&text).unwrap_or_else(|_| Value::String(text.clone()));
        Ok(Self {
            name: name.to_string(),
            value,
            text,
        })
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
    variable_value_text(name, default, o).map_err(SettingError)
}

fn variable_value_text(name: &str, default: &rhai::Dynamic, o: &Override) -> Result<rhai::Dynamic, String> {
    use rhai::Dynamic;
    let bad = |want: &str| format!("--set {name}={}: expected {want} (the type of the default)", o.text);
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

/// `switch.b_th` -> `params.switch.b_th`; cell keys unchanged; anything else is not a setting.
pub fn config_path(name: &str) -> Option<String> {
    let first = name.split(['.', '[']).next().unwrap_or("");
    if PARAM_KEYS.contains(&first) {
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

fn segments(path: &str) -> Result<Vec<Seg>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && out.is_empty() {
            return Err(format!("{path:?}: empty name"));
        }
        if !key.is_empty() {
            out.push(Seg::Key(key.to_string()));
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("{path:?}: missing ']'"))?;
            let idx: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("{path:?}: '{}' is not an index", &rest[1..close]))?;
            out.push(Seg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("{path:?}: unexpected '{rest}'"));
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

/// The value at `path` in `root` (for reading a parameter).
pub fn get<'a>(root: &'a Value, path: &str) -> Result<&'a Value, SettingError> {
    get_text(root, path).map_err(SettingError)
}

fn get_text<'a>(root: &'a Value, path: &str) -> Result<&'a Value, String> {
    let mut cur = root;
    for seg in segments(path)? {
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Object(m)) => m.get(&k).ok_or_else(|| unknown_key(path, &k, m))?,
            (Seg::Index(i), Value::Array(a)) => a
                .get(i)
                .ok_or_else(|| format!("{path}: index {i} out of range (0 ..= {})", a.len() as i64 - 1))?,
            (Seg::Key(k), other) => {
                return Err(format!("{path}: '{k}' does not exist ({} has no fields)", kind(other)))
            }
            (Seg::Index(i), other) => return Err(format!("{path}: [{i}] on {} (not an array)", kind(other))),
        };
    }
    Ok(cur)
}

fn unknown_key(path: &str, key: &str, m: &serde_json::Map<String, Value>) -> String {
    let keys: Vec<&str> = m.keys().map(String::as_str).collect();
    format!("{path}: no parameter '{key}' (there are: {})", keys.join(", "))
}

/// Replaces the value at `path` in `root` by `value`, which must have the same JSON type
/// (numbers for numbers, ...; `null` and a number are interchangeable for optional values).
pub fn set(root: &mut Value, path: &str, value: Value) -> Result<(), SettingError> {
    set_text(root, path, value).map_err(SettingError)
}

fn set_text(root: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let segs = segments(path)?;
    let mut cur = root;
    for seg in segs {
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Object(m)) => {
                if !m.contains_key(&k) {
                    return Err(unknown_key(path, &k, m));
                }
                m.get_mut(&k).ok_or_else(|| format!("{path}: '{k}' vanished"))?
            }
            (Seg::Index(i), Value::Array(a)) => {
                let n = a.len();
                a.get_mut(i)
                    .ok_or_else(|| format!("{path}: index {i} out of range (0 ..= {})", n as i64 - 1))?
            }
            (Seg::Key(k), other) => {
                return Err(format!("{path}: '{k}' does not exist ({} has no fields)", kind(other)))
            }
            (Seg::Index(i), other) => return Err(format!("{path}: [{i}] on {} (not an array)", kind(other))),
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
        return Err(format!(
            "{path}: expected {}, got {} ({value})",
            kind(cur),
            kind(&value)
        ));
    }
    if let (Value::Array(old), Value::Array(new)) = (&*cur, &value) {
        if old.len() != new.len() {
            return Err(format!("{path}: expected {} entries, got {}", old.len(), new.len()));
        }
    }
    *cur = value;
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
        let e = set(&mut v, "params.switch.bth", json!(0.7)).unwrap_err();
        assert!(e.contains("no parameter 'bth'") && e.contains("b_th"), "{e}");
        assert!(set(&mut v, "params.switch.b_th", json!("high"))
            .unwrap_err()
            .contains("expected a number"));
        assert!(set(&mut v, "params.k[5]", json!(1.0))
            .unwrap_err()
            .contains("out of range"));
        assert!(set(&mut v, "params.k", json!([1.0])).unwrap_err().contains("2 entries"));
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
}
