//! Script values in and out: every number from a script is checked here, where it enters
//! (a NaN or infinity is an error naming the argument), and converted to the types the
//! simulation uses.

use nalgebra::{UnitQuaternion, Vector3};
use rhai::{Array, Dynamic, EvalAltResult, Map, Position, FLOAT, INT};
use serde_json::Value;

/// The result of a scenario function: a Rhai error names the argument and the allowed range.
pub type R<T> = Result<T, Box<EvalAltResult>>;

/// A script error (Rhai fills in the call position).
pub fn fail<T>(msg: impl Into<String>) -> R<T> {
    Err(Box::new(EvalAltResult::ErrorRuntime(
        Dynamic::from(msg.into()),
        Position::NONE,
    )))
}

/// A finite number (integer or float).
pub fn num(what: &str, d: &Dynamic) -> R<f64> {
    let x = if let Some(f) = d.clone().try_cast::<FLOAT>() {
        f
    } else if let Some(i) = d.clone().try_cast::<INT>() {
        i as f64
    } else {
        return fail(format!("{what} must be a number, got {}", d.type_name()));
    };
    if !x.is_finite() {
        return fail(format!("{what} must be a finite number, got {x}"));
    }
    Ok(x)
}

/// A finite number in `[lo, hi]`.
pub fn num_in(what: &str, d: &Dynamic, lo: f64, hi: f64, unit: &str) -> R<f64> {
    let x = num(what, d)?;
    if x < lo || x > hi {
        return fail(format!("{what} = {x}{unit} is out of range ({lo} ..= {hi}{unit})"));
    }
    Ok(x)
}

/// An array of `n` finite numbers.
pub fn nums(what: &str, d: &Dynamic, n: usize) -> R<Vec<f64>> {
    let Some(a) = d.clone().try_cast::<Array>() else {
        return fail(format!("{what} must be an array of {n} numbers, got {}", d.type_name()));
    };
    if a.len() != n {
        return fail(format!("{what} must have {n} entries, got {}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| num(&format!("{what}[{i}]"), x))
        .collect()
}

/// A 3-vector argument `[x, y, z]`, each entry a finite number.
pub fn vec3(what: &str, d: &Dynamic) -> R<Vector3<f64>> {
    let v = nums(what, d, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// Euler angles `[phi, theta, psi]` in degrees (`R_z R_y R_z`) to a rotation.
pub fn euler(what: &str, d: &Dynamic) -> R<UnitQuaternion<f64>> {
    let e = nums(what, d, 3)?;
    Ok(pathsnap_sim::reference::quat_from_euler_deg([e[0], e[1], e[2]]))
}

/// A string argument.
pub fn string(what: &str, d: &Dynamic) -> R<String> {
    match d.clone().into_immutable_string() {
        Ok(s) => Ok(s.to_string()),
        Err(t) => fail(format!("{what} must be a string, got {t}")),
    }
}

/// A boolean argument.
pub fn boolean(what: &str, d: &Dynamic) -> R<bool> {
    match d.as_bool() {
        Ok(b) => Ok(b),
        Err(t) => fail(format!("{what} must be true or false, got {t}")),
    }
}

/// An integer argument.
pub fn int(what: &str, d: &Dynamic) -> R<i64> {
    match d.as_int() {
        Ok(i) => Ok(i),
        Err(t) => fail(format!("{what} must be an integer, got {t}")),
    }
}

/// A Rhai array of floats.
pub fn arr(v: &[f64]) -> Dynamic {
    Dynamic::from_array(v.iter().map(|x| Dynamic::from_float(*x)).collect())
}

/// A Rhai array `[x, y, z]`.
pub fn arr3(v: &Vector3<f64>) -> Dynamic {
    arr(v.as_slice())
}

/// A script value as JSON (for options maps and parameter values); numbers must be finite.
pub fn to_json(what: &str, d: &Dynamic) -> R<Value> {
    if d.is_unit() {
        return Ok(Value::Null);
    }
    if let Ok(b) = d.as_bool() {
        return Ok(Value::Bool(b));
    }
    if let Ok(i) = d.as_int() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = d.as_float() {
        return match serde_json::Number::from_f64(f) {
            Some(n) => Ok(Value::Number(n)),
            None => fail(format!("{what} must be a finite number, got {f}")),
        };
    }
    if let Some(s) = d.read_lock::<rhai::ImmutableString>() {
        return Ok(Value::String(s.to_string()));
    }
    if let Some(a) = d.read_lock::<Array>() {
        return a
            .iter()
            .enumerate()
            .map(|(i, x)| to_json(&format!("{what}[{i}]"), x))
            .collect::<R<Vec<_>>>()
            .map(Value::Array);
    }
    if let Some(m) = d.read_lock::<Map>() {
        let mut out = serde_json::Map::new();
        for (k, v) in m.iter() {
            out.insert(k.to_string(), to_json(&format!("{what}.{k}"), v)?);
        }
        return Ok(Value::Object(out));
    }
    fail(format!("{what}: a {} cannot be used here", d.type_name()))
}

/// JSON as a script value (integers as integers, other numbers as floats).
pub fn from_json(v: &Value) -> Dynamic {
    match v {
        Value::Null => Dynamic::UNIT,
        Value::Bool(b) => Dynamic::from_bool(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) if !n.is_f64() => Dynamic::from_int(i),
            _ => Dynamic::from_float(n.as_f64().unwrap_or(0.0)),
        },
        Value::String(s) => Dynamic::from(s.clone()),
        Value::Array(a) => Dynamic::from_array(a.iter().map(from_json).collect()),
        Value::Object(m) => {
            let mut map = Map::new();
            for (k, v) in m {
                map.insert(k.as_str().into(), from_json(v));
            }
            Dynamic::from_map(map)
        }
    }
}

/// An options map into a parameter struct (missing keys keep their defaults; unknown keys and
/// wrong types are errors).
pub fn options<T: serde::de::DeserializeOwned + serde::Serialize>(what: &str, d: &Dynamic, default: T) -> R<T> {
    if d.is_unit() {
        return Ok(default);
    }
    let Some(m) = d.read_lock::<Map>().map(|m| m.clone()) else {
        return fail(format!("{what} must be an options map #{{...}}, got {}", d.type_name()));
    };
    let mut base = serde_json::to_value(&default).map_err(|e| Box::new(EvalAltResult::from(e.to_string())))?;
    let Value::Object(obj) = &mut base else {
        return fail(format!("{what}: internal: defaults are not an object"));
    };
    for (k, v) in m.iter() {
        if !obj.contains_key(k.as_str()) {
            let keys: Vec<&str> = obj.keys().map(String::as_str).collect();
            return fail(format!("{what}: unknown option '{k}' (options: {})", keys.join(", ")));
        }
        obj.insert(k.to_string(), to_json(&format!("{what}.{k}"), v)?);
    }
    serde_json::from_value(base).map_err(|e| Box::new(EvalAltResult::from(format!("{what}: {e}"))))
}
