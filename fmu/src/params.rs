//! The parameters of a model as data: a [`ParamStore`] keyed by value reference, filled from
//! the table's start values, set and read through rows that [`Rows::param`] and
//! [`Rows::param_array`] add, so an adapter writes no parameter struct and no per-parameter
//! getter or setter. The adapter reads the store by name when it (re)builds its model and
//! hears of each change through [`Parametrized::parameter_changed`].
//!
//! ```ignore
//! impl Parametrized for PlantFmu {
//!     pathsnap_fmu::params_in!(params);
//!     fn parameter_changed(&mut self, _vr: ValueRef) -> Result<(), FmuError> { self.rebuild(); Ok(()) }
//! }
//! rows.param(Variable::string("tool").fixed_parameter("drill"));  // in the table
//! let tool: ToolKind = self.params.string("tool")?.parse()?;      // when building
//! ```

use crate::adapter::{Access, Rows};
use crate::error::FmuError;
use crate::snapshot::{StateReader, StateWriter};
use crate::variables::{element_names, ValueRef, VarType, Variable};
use crate::Value;

/// A model whose parameters live in a [`ParamStore`].
pub trait Parametrized: Sized + 'static {
    /// The store.
    fn params(&self) -> &ParamStore;
    /// The store, to change.
    fn params_mut(&mut self) -> &mut ParamStore;
    /// The value of `vr` has just changed in the store. An error refuses the value: the
    /// store gets the old one back and the setter reports the error. The default accepts every
    /// value: for a model that reads its parameters only when it builds (each value is then
    /// checked there, by the error of `fmi2ExitInitializationMode`).
    fn parameter_changed(&mut self, _vr: ValueRef) -> Result<(), FmuError> {
        Ok(())
    }
}

/// Writes [`Parametrized::params`] and [`Parametrized::params_mut`] for a store kept in the
/// field `$field`: `pathsnap_fmu::params_in!(params);` inside the `impl Parametrized`.
#[macro_export]
macro_rules! params_in {
    ($field:ident) => {
        fn params(&self) -> &$crate::params::ParamStore {
            &self.$field
        }
        fn params_mut(&mut self) -> &mut $crate::params::ParamStore {
            &mut self.$field
        }
    };
}

pub use crate::adapter::ParamKey;

/// The current values of a model's stored parameters (in value-reference order).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamStore {
    keys: &'static [ParamKey],
    values: Vec<Value>,
}

/// A Rust type of an FMI scalar: how it sits in a [`Value`].
pub trait Scalar: Sized {
    /// The FMI type name (for messages).
    const TYPE: &'static str;
    /// The value, if it has this type.
    fn of(v: &Value) -> Option<Self>;
    /// As a [`Value`].
    fn into_value(self) -> Value;
}

macro_rules! scalar {
    ($t:ty, $variant:ident, $name:literal, $v:ident => $get:expr) => {
        impl Scalar for $t {
            const TYPE: &'static str = $name;
            fn of(v: &Value) -> Option<Self> {
                match v {
                    Value::$variant($v) => Some($get),
                    _ => None,
                }
            }
            fn into_value(self) -> Value {
                Value::$variant(self)
            }
        }
    };
}
scalar!(f64, Real, "Real", x => *x);
scalar!(i32, Integer, "Integer", x => *x);
scalar!(bool, Boolean, "Boolean", x => *x);
scalar!(String, String, "String", x => x.clone());

impl ParamStore {
    /// Every parameter at its start value.
    pub fn new(keys: &'static [ParamKey]) -> ParamStore {
        ParamStore {
            keys,
            values: keys.iter().map(|k| k.start.clone()).collect(),
        }
    }

    fn index(&self, vr: ValueRef) -> Option<usize> {
        self.keys.binary_search_by_key(&vr, |k| k.vr).ok()
    }

    /// The name of the parameter `vr`, if it is stored.
    pub fn name(&self, vr: ValueRef) -> Option<&'static str> {
        let keys: &'static [ParamKey] = self.keys;
        self.index(vr).map(|i| keys[i].name.as_str())
    }

    /// The value of `vr`, if it is stored.
    pub fn value(&self, vr: ValueRef) -> Option<&Value> {
        self.index(vr).map(|i| &self.values[i])
    }

    /// The value of the parameter `name`.
    pub fn get<T: Scalar>(&self, name: &str) -> Result<T, FmuError> {
        let i = self
            .keys
            .iter()
            .position(|k| k.name == name)
            .ok_or_else(|| FmuError::new(format!("no stored parameter '{name}'")))?;
        T::of(&self.values[i]).ok_or_else(|| FmuError::new(format!("parameter '{name}' is not a {}", T::TYPE)))
    }

    /// A Real parameter.
    pub fn real(&self, name: &str) -> Result<f64, FmuError> {
        self.get(name)
    }
    /// An Integer parameter.
    pub fn integer(&self, name: &str) -> Result<i32, FmuError> {
        self.get(name)
    }
    /// A Boolean parameter.
    pub fn boolean(&self, name: &str) -> Result<bool, FmuError> {
        self.get(name)
    }
    /// A String parameter.
    pub fn string(&self, name: &str) -> Result<&str, FmuError> {
        match self.keys.iter().position(|k| k.name == name).map(|i| &self.values[i]) {
            Some(Value::String(s)) => Ok(s),
            Some(_) => Err(FmuError::new(format!("parameter '{name}' is not a String"))),
            None => Err(FmuError::new(format!("no stored parameter '{name}'"))),
        }
    }
    /// A String parameter parsed as `T` (an error naming the parameter if it does not parse).
    pub fn parse<T: std::str::FromStr>(&self, name: &str) -> Result<T, FmuError>
    where
        T::Err: std::fmt::Display,
    {
        self.string(name)?
            .parse()
            .map_err(|e| FmuError::new(format!("parameter '{name}': {e}")))
    }

    /// The Real array `name[1..=K]`.
    pub fn reals<const K: usize>(&self, name: &str) -> Result<[f64; K], FmuError> {
        let mut out = [0.0; K];
        for (x, name) in out.iter_mut().zip(element_names(name, K)) {
            *x = self.real(&name)?;
        }
        Ok(out)
    }

    /// Replaces the value of `vr` (of the same type); the old value.
    pub fn replace(&mut self, vr: ValueRef, value: Value) -> Result<Value, FmuError> {
        let i = self
            .index(vr)
            .ok_or_else(|| FmuError::new(format!("value reference {vr} is not a stored parameter")))?;
        if value.var_type() != self.values[i].var_type() {
            return Err(FmuError::new(format!(
                "parameter '{}' is a {}, not a {}",
                self.keys[i].name,
                self.values[i].var_type().xml_name(),
                value.var_type().xml_name()
            )));
        }
        Ok(std::mem::replace(&mut self.values[i], value))
    }

    /// Replaces the value of the parameter `name` (of the same type); the old value.
    pub fn set(&mut self, name: &str, value: Value) -> Result<Value, FmuError> {
        let vr = self
            .keys
            .iter()
            .find(|k| k.name == name)
            .map(|k| k.vr)
            .ok_or_else(|| FmuError::new(format!("no stored parameter '{name}'")))?;
        self.replace(vr, value)
    }

    /// Appends the values to an FMU state: a `u32` count, then per value its type code (0 Real,
    /// 1 Integer, 2 Boolean, 3 String) and the value.
    pub fn write(&self, w: &mut StateWriter<'_>) {
        w.u32(u32::try_from(self.values.len()).unwrap_or(u32::MAX));
        for v in &self.values {
            match v {
                Value::Real(x) => w.u8(0).f64(*x),
                Value::Integer(x) => w.u8(1).i32(*x),
                Value::Boolean(x) => w.u8(2).bool(*x),
                Value::String(x) => w.u8(3).str(x),
            };
        }
    }

    /// The values [`ParamStore::write`] wrote, checked against this store's parameters.
    pub fn read(&self, r: &mut StateReader<'_>) -> Result<ParamStore, FmuError> {
        let n = r.u32()?;
        if usize::try_from(n).ok() != Some(self.keys.len()) {
            return Err(FmuError::new(format!(
                "FMU state: {n} parameters, this binary has {}",
                self.keys.len()
            )));
        }
        let mut values = Vec::with_capacity(self.keys.len());
        let types = [VarType::Real, VarType::Integer, VarType::Boolean, VarType::String];
        for k in self.keys {
            let code = r.u8()?;
            let want = k.start.var_type();
            match types.get(usize::from(code)) {
                Some(&ty) if ty == want => {}
                found => {
                    return Err(FmuError::new(format!(
                        "FMU state: parameter '{}' is a {}, the state holds {}",
                        k.name,
                        want.xml_name(),
                        found.map_or(format!("type code {code}"), |t| format!("a {}", t.xml_name()))
                    )))
                }
            }
            values.push(read_value(want, r)?);
        }
        Ok(ParamStore {
            keys: self.keys,
            values,
        })
    }

    /// Sets the parameter `name` to the next value of `r`, read in the parameter's type without
    /// a type code (`f64`, `i32`, `bool` or string as [`StateWriter`] writes them): for FMU
    /// states of a fixed layout.
    pub fn read_named(&mut self, name: &str, r: &mut StateReader<'_>) -> Result<(), FmuError> {
        let i = self
            .keys
            .iter()
            .position(|k| k.name == name)
            .ok_or_else(|| FmuError::new(format!("no stored parameter '{name}'")))?;
        self.values[i] = read_value(self.values[i].var_type(), r)?;
        Ok(())
    }
}

/// The next value of `r` as a `ty`.
fn read_value(ty: VarType, r: &mut StateReader<'_>) -> Result<Value, FmuError> {
    Ok(match ty {
        VarType::Real => Value::Real(r.f64()?),
        VarType::Integer => Value::Integer(r.i32()?),
        VarType::Boolean => Value::Boolean(r.bool()?),
        VarType::String => Value::String(r.string()?),
    })
}

fn get<M: Parametrized, T: Scalar>(m: &M, vr: usize) -> Result<T, FmuError> {
    let vr = ValueRef::try_from(vr).unwrap_or(ValueRef::MAX);
    m.params()
        .value(vr)
        .and_then(T::of)
        .ok_or_else(|| FmuError::new(format!("value reference {vr} is not a stored {}", T::TYPE)))
}

fn set<M: Parametrized, T: Scalar>(m: &mut M, vr: usize, v: T) -> Result<(), FmuError> {
    let vr = ValueRef::try_from(vr).unwrap_or(ValueRef::MAX);
    let old = m.params_mut().replace(vr, v.into_value())?;
    m.parameter_changed(vr).inspect_err(|_| {
        let _ = m.params_mut().replace(vr, old);
    })
}

fn set_str<M: Parametrized>(m: &mut M, vr: usize, v: &str) -> Result<(), FmuError> {
    set::<M, String>(m, vr, v.to_string())
}

impl<M: Parametrized> Rows<M> {
    /// A stored parameter (any causality whose value the model keeps: a parameter, or an input
    /// the model configures itself from): read and set through the [`ParamStore`].
    pub fn param(&mut self, var: Variable) {
        let vr = ValueRef::try_from(self.table.len()).unwrap_or(ValueRef::MAX);
        let access = match var.ty {
            VarType::Real => Access::Real(get::<M, f64>, Some(set::<M, f64>)),
            VarType::Integer => Access::Integer(get::<M, i32>, Some(set::<M, i32>)),
            VarType::Boolean => Access::Boolean(get::<M, bool>, Some(set::<M, bool>)),
            VarType::String => Access::String(get::<M, String>, Some(set_str::<M>)),
        };
        let start = var.start.clone().unwrap_or(match var.ty {
            VarType::Real => Value::Real(0.0),
            VarType::Integer => Value::Integer(0),
            VarType::Boolean => Value::Boolean(false),
            VarType::String => Value::String(String::new()),
        });
        self.keys.push(ParamKey {
            vr,
            name: var.name.clone(),
            start,
        });
        self.add_at(var, vr as usize, access);
    }

    /// The stored parameter array `name[1..=n]` from `template`, `each` adjusting element `i`.
    pub fn param_array(&mut self, template: Variable, n: usize, each: impl Fn(usize, Variable) -> Variable) {
        for (i, name) in element_names(&template.name, n).into_iter().enumerate() {
            self.param(each(
                i,
                Variable {
                    name,
                    ..template.clone()
                },
            ));
        }
    }
}

impl<M: Parametrized> Rows<M> {
    /// Every stored parameter at its start value (what an instance starts with).
    pub fn defaults(&'static self) -> ParamStore {
        ParamStore::new(&self.keys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::OnceLock;

    /// A toy whose `k` must stay below 10 (a refused value is rolled back).
    struct Toy {
        params: ParamStore,
        changed: Vec<ValueRef>,
    }

    impl Parametrized for Toy {
        crate::params_in!(params);
        fn parameter_changed(&mut self, vr: ValueRef) -> Result<(), FmuError> {
            if self.params.real("k")? >= 10.0 {
                return Err(FmuError::new("parameter 'k' >= 10"));
            }
            self.changed.push(vr);
            Ok(())
        }
    }

    fn rows() -> &'static Rows<Toy> {
        static ROWS: OnceLock<Rows<Toy>> = OnceLock::new();
        ROWS.get_or_init(|| {
            let mut r = Rows::new("toy");
            r.time("time");
            r.param(Variable::real("k").fixed_parameter(2.5));
            r.param_array(Variable::integer("n").fixed_parameter(0), 2, |i, v| {
                v.start(i32::try_from(i).unwrap_or(0) + 7)
            });
            r.param(Variable::string("name").fixed_parameter("a"));
            r.add(Variable::boolean("b").output(), Access::boolean(|_, _| Ok(true)));
            r
        })
    }

    fn toy() -> Toy {
        Toy {
            params: rows().defaults(),
            changed: Vec::new(),
        }
    }

    #[test]
    fn the_store_starts_at_the_start_values_and_reads_by_name() {
        let t = toy();
        assert_eq!(t.params.real("k"), Ok(2.5));
        assert_eq!(
            t.params.reals::<1>("k").map_err(|e| e.message().to_string()),
            Err("no stored parameter 'k[1]'".into())
        );
        assert_eq!(t.params.integer("n[2]"), Ok(8));
        assert_eq!(t.params.string("name"), Ok("a"));
        assert_eq!(
            t.params.boolean("k").expect_err("a Real").message(),
            "parameter 'k' is not a Boolean"
        );
        assert_eq!(
            t.params.real("b").expect_err("an output is not stored").message(),
            "no stored parameter 'b'"
        );
        assert_eq!(rows().get_integer(&t, 2), Ok(7), "vr 2 is n[1]");
    }

    #[test]
    fn setters_store_the_value_tell_the_model_and_roll_a_refused_value_back() {
        let mut t = toy();
        rows().set_real(&mut t, 1, 4.0).expect("k = 4 is accepted");
        rows().set_string(&mut t, 4, "b").expect("a string");
        assert_eq!((t.params.real("k"), t.params.string("name")), (Ok(4.0), Ok("b")));
        assert_eq!(t.changed, [1, 4]);
        let e = rows().set_real(&mut t, 1, 12.0).expect_err("k = 12 is refused");
        assert_eq!(e.message(), "parameter 'k' >= 10");
        assert_eq!(t.params.real("k"), Ok(4.0), "the old value is back");
        assert_eq!(t.changed, [1, 4]);
        assert!(
            rows().set_boolean(&mut t, 5, false).is_err(),
            "an output is not settable"
        );
        assert_eq!(
            t.params
                .replace(1, Value::Integer(1))
                .expect_err("wrong type")
                .message(),
            "parameter 'k' is a Real, not a Integer"
        );
    }

    #[test]
    fn the_state_round_trip_is_exact_and_a_foreign_payload_is_refused() {
        let mut t = toy();
        rows().set_real(&mut t, 1, 0.1 + 0.2).expect("k");
        rows().set_integer(&mut t, 3, -5).expect("n[2]");
        let mut bytes = Vec::new();
        t.params.write(&mut StateWriter::new(&mut bytes));
        let back = rows().defaults().read(&mut StateReader::new(&bytes)).expect("read");
        assert_eq!(back, t.params);
        assert_eq!(back.real("k").map(f64::to_bits), Ok((0.1f64 + 0.2).to_bits()));
        // The first value's type code (byte 4) changed from Real to Boolean.
        let mut bad = bytes.clone();
        bad[4] = 2;
        let e = rows().defaults().read(&mut StateReader::new(&bad)).expect_err("type");
        assert_eq!(
            e.message(),
            "FMU state: parameter 'k' is a Real, the state holds a Boolean"
        );
        bad[4] = 9;
        let e = rows().defaults().read(&mut StateReader::new(&bad)).expect_err("code");
        assert_eq!(
            e.message(),
            "FMU state: parameter 'k' is a Real, the state holds type code 9"
        );
        bad[0] = 3;
        let e = rows().defaults().read(&mut StateReader::new(&bad)).expect_err("count");
        assert_eq!(e.message(), "FMU state: 3 parameters, this binary has 4");
    }

    #[test]
    fn read_named_reads_a_fixed_layout_in_each_parameters_type() {
        let mut bytes = Vec::new();
        StateWriter::new(&mut bytes).str("zz").i32(-3).f64(0.1 + 0.2);
        let (mut p, mut r) = (rows().defaults(), StateReader::new(&bytes));
        for name in ["name", "n[2]", "k"] {
            p.read_named(name, &mut r).expect(name);
        }
        r.finish().expect("every byte read");
        assert_eq!((p.string("name"), p.integer("n[2]")), (Ok("zz"), Ok(-3)));
        assert_eq!(p.real("k").map(f64::to_bits), Ok((0.1f64 + 0.2).to_bits()));
        assert_eq!(p.integer("n[1]"), Ok(7), "untouched");
        let e = p.read_named("k", &mut r).expect_err("nothing left");
        assert_eq!(e.message(), "state data truncated");
        let e = p
            .read_named("b", &mut StateReader::new(&bytes))
            .expect_err("not stored");
        assert_eq!(e.message(), "no stored parameter 'b'");
    }
}
