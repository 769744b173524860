//! What every model adapter needs besides its model: the variable table with each row's
//! getter and setter ([`Rows`]), the life cycle of the built model ([`Built`], [`Phase`]) and
//! the panic text of a caught panic ([`panic_message`]).
//!
//! An adapter is a table: one [`Rows::add`] or [`Rows::array`] per variable, carrying the
//! [`Variable`] of the model description and an [`Access`] (the getter and, if the variable
//! can be set, the setter). [`table_accessors!`](crate::table_accessors) then writes the eight
//! typed getters and setters of [`FmuModel`](crate::FmuModel) from the table.
//! Outputs, the bulk of a table, take one line each: [`Rows::output_shape`] declares once how
//! the table's outputs look (causality, dependencies), [`Rows::output_real`],
//! [`Rows::output_int`], [`Rows::output_bool`], [`Rows::output_reals`] and
//! [`Rows::output_array`] add rows in that shape.
//!
//! ```ignore
//! fn rows() -> &'static Rows<PlantFmu> {
//!     static ROWS: OnceLock<Rows<PlantFmu>> = OnceLock::new();
//!     ROWS.get_or_init(|| {
//!         let mut r = Rows::new("pathsnap_plant");
//!         let tau = Access::real_set(|m, i| Ok(m.input.tau[i]), |m, i, v| { m.input.tau[i] = v; Ok(()) });
//!         r.array(Variable::real("tau").input(0.0), 7, tau, |_, v| v);
//!         r
//!     })
//! }
//! impl FmuModel for PlantFmu {
//!     pathsnap_fmu::table_accessors!(rows());
//!     // model_info uses rows().table().clone()
//! }
//! ```

use crate::error::FmuError;
use crate::logger::Logger;
use crate::snapshot::StateReader;
use crate::variables::{Value, ValueRef, Variable, VariableTable};
use std::any::Any;
use std::ops::RangeInclusive;

/// A getter: the model and the 0-based element of the row's array (0 for a scalar).
pub type Get<M, T> = fn(&M, usize) -> Result<T, FmuError>;
/// A setter of a Real, Integer or Boolean: model, element, value.
pub type Set<M, T> = fn(&mut M, usize, T) -> Result<(), FmuError>;
/// A setter of a String.
pub type SetStr<M> = fn(&mut M, usize, &str) -> Result<(), FmuError>;

/// How a model reads and writes one variable.
pub enum Access<M> {
    /// A Real variable.
    Real(Get<M, f64>, Option<Set<M, f64>>),
    /// An Integer variable.
    Integer(Get<M, i32>, Option<Set<M, i32>>),
    /// A Boolean variable.
    Boolean(Get<M, bool>, Option<Set<M, bool>>),
    /// A String variable.
    String(Get<M, String>, Option<SetStr<M>>),
    /// The independent variable (time): the layer answers it, the model never sees it.
    Independent,
}

impl<M> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Access<M> {}

impl<M> Access<M> {
    /// A Real that is only read (an output).
    pub fn real(get: Get<M, f64>) -> Self {
        Access::Real(get, None)
    }
    /// A Real that is read and set (a parameter or an input).
    pub fn real_set(get: Get<M, f64>, set: Set<M, f64>) -> Self {
        Access::Real(get, Some(set))
    }
    /// An Integer that is only read.
    pub fn integer(get: Get<M, i32>) -> Self {
        Access::Integer(get, None)
    }
    /// An Integer that is read and set.
    pub fn integer_set(get: Get<M, i32>, set: Set<M, i32>) -> Self {
        Access::Integer(get, Some(set))
    }
    /// A Boolean that is only read.
    pub fn boolean(get: Get<M, bool>) -> Self {
        Access::Boolean(get, None)
    }
    /// A Boolean that is read and set.
    pub fn boolean_set(get: Get<M, bool>, set: Set<M, bool>) -> Self {
        Access::Boolean(get, Some(set))
    }
    /// A String that is only read.
    pub fn string(get: Get<M, String>) -> Self {
        Access::String(get, None)
    }
    /// A String that is read and set.
    pub fn string_set(get: Get<M, String>, set: SetStr<M>) -> Self {
        Access::String(get, Some(set))
    }
}

/// One parameter a [`ParamStore`](crate::params::ParamStore) keeps: its value reference, name, type and start value.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamKey {
    /// The value reference.
    pub vr: ValueRef,
    /// The variable's name (`q0[3]` for an array element).
    pub name: String,
    /// The start value (its type is the variable's).
    pub start: Value,
}

/// The variable table of a model with the access of every row (row `i` = value reference `i`).
pub struct Rows<M> {
    model: &'static str,
    pub(crate) table: VariableTable,
    access: Vec<(Access<M>, usize)>,
    /// The rows kept in a [`ParamStore`](crate::params::ParamStore) ([`Rows::param`]).
    pub(crate) keys: Vec<ParamKey>,
    /// What makes a variable one of this table's outputs ([`Rows::output_shape`]).
    shape: fn(Variable) -> Variable,
}

impl<M> std::fmt::Debug for Rows<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rows")
            .field("model", &self.model)
            .field("rows", &self.access.len())
            .finish_non_exhaustive()
    }
}

impl<M> Rows<M> {
    /// An empty table of the model `model` (its identifier, used in error messages).
    pub fn new(model: &'static str) -> Self {
        Rows {
            model,
            table: VariableTable::new(),
            access: Vec::new(),
            keys: Vec::new(),
            shape: Variable::output,
        }
    }

    /// How the output rows added from here on ([`Rows::output`], [`Rows::output_real`], ...)
    /// are declared: `shape` turns a bare variable into an output with the table's causality and
    /// dependencies, e.g. `|v| v.output().depends_on_none()` for outputs without direct
    /// feed-through (the default is [`Variable::output`]).
    pub fn output_shape(&mut self, shape: fn(Variable) -> Variable) {
        self.shape = shape;
    }

    /// An output: `var` (a bare variable: name, type, unit, description) in the table's
    /// [output shape](Rows::output_shape), read by `access`.
    pub fn output(&mut self, var: Variable, access: Access<M>) {
        self.add((self.shape)(var), access);
    }

    /// A Real output `name` in `unit`, described by `description`, read by `get`.
    pub fn output_real(&mut self, name: &str, unit: &str, description: impl Into<String>, get: Get<M, f64>) {
        self.output(
            Variable::real(name).unit(unit).description(description),
            Access::real(get),
        );
    }

    /// An Integer output `name`, described by `description`, read by `get`.
    pub fn output_int(&mut self, name: &str, description: impl Into<String>, get: Get<M, i32>) {
        self.output(Variable::integer(name).description(description), Access::integer(get));
    }

    /// A Boolean output `name` (discrete), described by `description`, read by `get`.
    pub fn output_bool(&mut self, name: &str, description: impl Into<String>, get: Get<M, bool>) {
        self.output(
            Variable::boolean(name).discrete().description(description),
            Access::boolean(get),
        );
    }

    /// The Real outputs `name[1..=n]` in the table's output shape, read by `get` (it gets the
    /// 0-based element), `each` adjusting element `i` (its unit, description, dependencies).
    pub fn output_array(&mut self, name: &str, n: usize, get: Get<M, f64>, each: impl Fn(usize, Variable) -> Variable) {
        self.array((self.shape)(Variable::real(name)), n, Access::real(get), each);
    }

    /// The Real outputs `name[1..=n]` in `unit`, element `i` (0-based) described by
    /// `about(i)` (e.g. [`nth`]`("Commanded torque of joint {}")`), read by `get`.
    pub fn output_reals(
        &mut self,
        name: &str,
        unit: &str,
        n: usize,
        get: Get<M, f64>,
        about: impl Fn(usize) -> String,
    ) {
        self.output_array(name, n, get, |i, v| v.unit(unit).description(about(i)));
    }

    /// The independent variable `time` (s), described by `description`.
    pub fn time(&mut self, description: &str) {
        self.add(
            Variable::real("time").independent().unit("s").description(description),
            Access::Independent,
        );
    }

    /// One scalar variable.
    pub fn add(&mut self, var: Variable, access: Access<M>) {
        self.table.add(var);
        self.access.push((access, 0));
    }

    /// A scalar variable of a family sharing accessors: they get `index`.
    pub fn add_at(&mut self, var: Variable, index: usize, access: Access<M>) {
        self.table.add(var);
        self.access.push((access, index));
    }

    /// `name[1..=n]` from `template`, `each` adjusting element `i` (0-based); the accessors
    /// get `i`.
    pub fn array(
        &mut self,
        template: Variable,
        n: usize,
        access: Access<M>,
        each: impl Fn(usize, Variable) -> Variable,
    ) {
        self.table.add_array_with(template, n, each);
        self.access.extend((0..n).map(|i| (access, i)));
    }

    /// [`Rows::array`] with element `i` described by `description` with its first `{}`
    /// replaced by the 1-based index `i + 1` ("Measured position of joint {}").
    pub fn numbered(&mut self, template: Variable, n: usize, access: Access<M>, description: &str) {
        self.array(template, n, access, |i, v| v.description(nth(description)(i)));
    }

    /// The variable table (for [`ModelInfo`](crate::ModelInfo)).
    pub fn table(&self) -> &VariableTable {
        &self.table
    }

    /// Every output of `m` as `(name, value)` in table order, Integers and Booleans as numbers
    /// (e.g. for CSV files or a comparison with a native run); String outputs and outputs
    /// whose getter fails are left out.
    pub fn output_values(&self, m: &M) -> Vec<(String, f64)> {
        let rows = self.access.iter().zip(self.table.iter());
        let outputs = rows.filter(|(_, v)| v.causality == crate::Causality::Output);
        let value = |a: &Access<M>, i| match a {
            Access::Real(get, _) => get(m, i).ok(),
            Access::Integer(get, _) => get(m, i).ok().map(f64::from),
            Access::Boolean(get, _) => get(m, i).ok().map(|b| f64::from(u8::from(b))),
            Access::Independent | Access::String(..) => None,
        };
        outputs
            .filter_map(|((a, i), v)| value(a, *i).map(|x| (v.name.clone(), x)))
            .collect()
    }

    fn row(&self, vr: ValueRef) -> Result<(&Access<M>, usize), FmuError> {
        usize::try_from(vr)
            .ok()
            .and_then(|i| self.access.get(i))
            .map(|(a, i)| (a, *i))
            .ok_or_else(|| FmuError::new(format!("{}: no variable {vr}", self.model)))
    }

    fn name(&self, vr: ValueRef) -> &str {
        self.table.get(vr).map_or("?", |v| v.name.as_str())
    }

    fn wrong_type(&self, vr: ValueRef, ty: &str) -> FmuError {
        FmuError::new(format!(
            "{}: {} (value reference {vr}) is not a {ty}",
            self.model,
            self.name(vr)
        ))
    }

    fn not_settable(&self, vr: ValueRef) -> FmuError {
        FmuError::new(format!(
            "{}: {} (value reference {vr}) is not settable",
            self.model,
            self.name(vr)
        ))
    }

    /// The Real `vr` of `m`.
    pub fn get_real(&self, m: &M, vr: ValueRef) -> Result<f64, FmuError> {
        match self.row(vr)? {
            (Access::Real(get, _), i) => get(m, i),
            _ => Err(self.wrong_type(vr, "Real")),
        }
    }
    /// Sets the Real `vr` of `m`.
    pub fn set_real(&self, m: &mut M, vr: ValueRef, value: f64) -> Result<(), FmuError> {
        match self.row(vr)? {
            (Access::Real(_, Some(set)), i) => set(m, i, value),
            (Access::Real(_, None), _) => Err(self.not_settable(vr)),
            _ => Err(self.wrong_type(vr, "Real")),
        }
    }
    /// The Integer `vr` of `m`.
    pub fn get_integer(&self, m: &M, vr: ValueRef) -> Result<i32, FmuError> {
        match self.row(vr)? {
            (Access::Integer(get, _), i) => get(m, i),
            _ => Err(self.wrong_type(vr, "Integer")),
        }
    }
    /// Sets the Integer `vr` of `m`.
    pub fn set_integer(&self, m: &mut M, vr: ValueRef, value: i32) -> Result<(), FmuError> {
        match self.row(vr)? {
            (Access::Integer(_, Some(set)), i) => set(m, i, value),
            (Access::Integer(_, None), _) => Err(self.not_settable(vr)),
            _ => Err(self.wrong_type(vr, "Integer")),
        }
    }
    /// The Boolean `vr` of `m`.
    pub fn get_boolean(&self, m: &M, vr: ValueRef) -> Result<bool, FmuError> {
        match self.row(vr)? {
            (Access::Boolean(get, _), i) => get(m, i),
            _ => Err(self.wrong_type(vr, "Boolean")),
        }
    }
    /// Sets the Boolean `vr` of `m`.
    pub fn set_boolean(&self, m: &mut M, vr: ValueRef, value: bool) -> Result<(), FmuError> {
        match self.row(vr)? {
            (Access::Boolean(_, Some(set)), i) => set(m, i, value),
            (Access::Boolean(_, None), _) => Err(self.not_settable(vr)),
            _ => Err(self.wrong_type(vr, "Boolean")),
        }
    }
    /// The String `vr` of `m`.
    pub fn get_string(&self, m: &M, vr: ValueRef) -> Result<String, FmuError> {
        match self.row(vr)? {
            (Access::String(get, _), i) => get(m, i),
            _ => Err(self.wrong_type(vr, "String")),
        }
    }
    /// Sets the String `vr` of `m`.
    pub fn set_string(&self, m: &mut M, vr: ValueRef, value: &str) -> Result<(), FmuError> {
        match self.row(vr)? {
            (Access::String(_, Some(set)), i) => set(m, i, value),
            (Access::String(_, None), _) => Err(self.not_settable(vr)),
            _ => Err(self.wrong_type(vr, "String")),
        }
    }
}

/// The description of element `i` (0-based) of a numbered family: `template` with its first
/// `{}` replaced by the 1-based index `i + 1` (`nth("Position of joint {}")(0)` is
/// "Position of joint 1").
pub fn nth(template: &str) -> impl Fn(usize) -> String + '_ {
    move |i| template.replacen("{}", &(i + 1).to_string(), 1)
}

/// Writes the eight typed getters and setters of [`FmuModel`](crate::FmuModel) from a
/// [`Rows`] table: `pathsnap_fmu::table_accessors!(rows());` inside the `impl FmuModel`.
#[macro_export]
macro_rules! table_accessors {
    ($rows:expr) => {
        fn get_real(&self, vr: $crate::ValueRef) -> ::std::result::Result<f64, $crate::FmuError> {
            $rows.get_real(self, vr)
        }
        fn set_real(&mut self, vr: $crate::ValueRef, value: f64) -> ::std::result::Result<(), $crate::FmuError> {
            $rows.set_real(self, vr, value)
        }
        fn get_integer(&self, vr: $crate::ValueRef) -> ::std::result::Result<i32, $crate::FmuError> {
            $rows.get_integer(self, vr)
        }
        fn set_integer(&mut self, vr: $crate::ValueRef, value: i32) -> ::std::result::Result<(), $crate::FmuError> {
            $rows.set_integer(self, vr, value)
        }
        fn get_boolean(&self, vr: $crate::ValueRef) -> ::std::result::Result<bool, $crate::FmuError> {
            $rows.get_boolean(self, vr)
        }
        fn set_boolean(&mut self, vr: $crate::ValueRef, value: bool) -> ::std::result::Result<(), $crate::FmuError> {
            $rows.set_boolean(self, vr, value)
        }
        fn get_string(&self, vr: $crate::ValueRef) -> ::std::result::Result<String, $crate::FmuError> {
            $rows.get_string(self, vr)
        }
        fn set_string(&mut self, vr: $crate::ValueRef, value: &str) -> ::std::result::Result<(), $crate::FmuError> {
            $rows.set_string(self, vr, value)
        }
    };
}

/// Where an instance is in its life cycle (the layer tracks the FMI state; this is what the
/// model needs of it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// Before `fmi2EnterInitializationMode`: nothing built yet.
    #[default]
    Instantiated,
    /// Initialization mode: the model is rebuilt whenever a parameter changes.
    Initializing,
    /// Initialized: fixed parameters are fixed, the model steps.
    Running,
}

impl Phase {
    /// The code in an FMU state payload.
    pub fn code(self) -> u8 {
        match self {
            Phase::Instantiated => 0,
            Phase::Initializing => 1,
            Phase::Running => 2,
        }
    }
    /// The phase of a payload code.
    pub fn from_code(c: u8) -> Result<Phase, FmuError> {
        match c {
            0 => Ok(Phase::Instantiated),
            1 => Ok(Phase::Initializing),
            2 => Ok(Phase::Running),
            _ => Err(FmuError::new(format!("FMU state: invalid phase code {c}"))),
        }
    }
}

/// The model an adapter builds from its parameters, with the life-cycle rules every adapter
/// follows: nothing is built before initialization mode; in initialization mode the model
/// follows each parameter change (an invalid value is remembered and reported by
/// `fmi2ExitInitializationMode` and by the output getters, not by the setter); from
/// `fmi2ExitInitializationMode` on it runs.
#[derive(Debug, Clone, Default)]
pub struct Built<S> {
    phase: Phase,
    built: Option<S>,
    /// Why the model could not be built from the current parameters.
    invalid: Option<String>,
}

impl<S> Built<S> {
    /// Nothing built, [`Phase::Instantiated`].
    pub fn new() -> Self {
        Built {
            phase: Phase::Instantiated,
            built: None,
            invalid: None,
        }
    }

    /// Restored from an FMU state: `invalid` is asked only if nothing is built in
    /// initialization mode (why the saved parameters did not build).
    pub fn restored(phase: Phase, built: Option<S>, invalid: impl FnOnce() -> Option<String>) -> Self {
        let invalid = match (&built, phase) {
            (None, Phase::Initializing) => invalid(),
            _ => None,
        };
        Built { phase, built, invalid }
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The built model, if any.
    pub fn as_ref(&self) -> Option<&S> {
        self.built.as_ref()
    }

    /// The built model, if any.
    pub fn as_mut(&mut self) -> Option<&mut S> {
        self.built.as_mut()
    }

    /// The built model to tick (an error naming `model` if nothing is built).
    pub fn running(&mut self, model: &str) -> Result<&mut S, FmuError> {
        self.built
            .as_mut()
            .ok_or_else(|| FmuError::new(format!("{model}: tick before initialization")))
    }

    /// The built model, or why the outputs are unavailable.
    pub fn get(&self) -> Result<&S, FmuError> {
        self.built.as_ref().ok_or_else(|| {
            FmuError::new(match &self.invalid {
                Some(why) => format!("outputs unavailable: {why}"),
                None => "outputs unavailable before initialization".to_string(),
            })
        })
    }

    /// Replaces the model by what `build` made (nothing, and the reason kept, on error).
    pub fn rebuild(&mut self, build: Result<S, FmuError>) -> Result<(), FmuError> {
        match build {
            Ok(s) => {
                self.built = Some(s);
                self.invalid = None;
                Ok(())
            }
            Err(e) => {
                self.built = None;
                self.invalid = Some(e.message().to_string());
                Err(e)
            }
        }
    }

    /// A parameter changed: in initialization mode the model follows it (an invalid value
    /// is reported later); otherwise nothing happens.
    pub fn parameter_changed(&mut self, build: impl FnOnce() -> Result<S, FmuError>) {
        if self.phase == Phase::Initializing {
            let _ = self.rebuild(build());
        }
    }

    /// `fmi2EnterInitializationMode`: builds the model; an invalid parameter is a warning
    /// now (it may still be corrected) and an error at `fmi2ExitInitializationMode`.
    pub fn enter_initialization(&mut self, logger: &Logger, build: Result<S, FmuError>) {
        self.phase = Phase::Initializing;
        if let Err(e) = self.rebuild(build) {
            logger.warning(&format!(
                "{e}; set a valid value before fmi2ExitInitializationMode (outputs are unavailable until then)"
            ));
        }
    }

    /// `fmi2ExitInitializationMode`: the model built from the final parameters runs.
    pub fn exit_initialization(&mut self, build: Result<S, FmuError>) -> Result<(), FmuError> {
        self.rebuild(build)?;
        self.phase = Phase::Running;
        Ok(())
    }
}

/// The payload version at the start of an FMU state of `model`, if this binary reads it.
pub fn read_version(r: &mut StateReader<'_>, model: &str, reads: RangeInclusive<u32>) -> Result<u32, FmuError> {
    let version = r.u32()?;
    if !reads.contains(&version) {
        let reads = match (reads.start(), reads.end()) {
            (a, b) if a == b => a.to_string(),
            (a, b) => format!("{a} ..= {b}"),
        };
        return Err(FmuError::new(format!(
            "{model}: FMU state payload version {version}, this binary reads {reads}"
        )));
    }
    Ok(version)
}

/// Logs `message()` in the category `logEvents` (status OK) if the logger passes such a
/// message on; otherwise nothing is formatted (or allocated), so a step may call it.
pub fn log_event(logger: &Logger, message: impl FnOnce() -> String) {
    if logger.is_enabled(crate::ffi::fmi2Status::fmi2OK, crate::logger::LOG_EVENTS) {
        logger.info(crate::logger::LOG_EVENTS, &message());
    }
}

/// Stores `value` in `slot`: the body of a setter that only keeps the value (an input the
/// model reads at its next tick), `|m, i, v| put(&mut m.tau[i], v)`.
pub fn put<T>(slot: &mut T, value: T) -> Result<(), FmuError> {
    *slot = value;
    Ok(())
}

/// The message of a caught panic's payload.
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "<non-string panic payload>".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Toy {
        x: [f64; 3],
        n: i32,
    }

    fn rows() -> Rows<Toy> {
        let mut r = Rows::new("toy");
        r.add(Variable::real("time").independent(), Access::Independent);
        let x = Access::real_set(
            |m: &Toy, i| Ok(m.x[i]),
            |m: &mut Toy, i, v| {
                m.x[i] = v;
                Ok(())
            },
        );
        r.array(Variable::real("x").input(0.0), 3, x, |_, v| v);
        r.add(Variable::integer("n").output(), Access::integer(|m: &Toy, _| Ok(m.n)));
        r
    }

    #[test]
    fn rows_dispatch_by_value_reference_and_name_the_variable_in_errors() {
        let r = rows();
        assert_eq!(r.table().len(), 5);
        let mut m = Toy::default();
        r.set_real(&mut m, 3, 2.5).expect("x[3] is settable");
        assert_eq!(m.x, [0.0, 0.0, 2.5]);
        assert_eq!(r.get_real(&m, 3), Ok(2.5));
        m.n = 7;
        assert_eq!(r.get_integer(&m, 4), Ok(7));
        let e = r.set_integer(&mut m, 4, 1).expect_err("an output");
        assert_eq!(e.message(), "toy: n (value reference 4) is not settable");
        let e = r.get_real(&m, 4).expect_err("an Integer");
        assert_eq!(e.message(), "toy: n (value reference 4) is not a Real");
        assert!(r.get_real(&m, 0).is_err(), "the layer answers time");
        assert_eq!(r.get_real(&m, 5).expect_err("no row").message(), "toy: no variable 5");
    }

    #[test]
    fn the_output_values_are_the_outputs_in_table_order_as_numbers() {
        let mut r = rows();
        r.add(
            Variable::boolean("on").output(),
            Access::boolean(|m: &Toy, _| Ok(m.n > 0)),
        );
        let failing = Access::real(|_: &Toy, _| Err(FmuError::new("unavailable")));
        r.add(Variable::real("later").output(), failing);
        r.add(
            Variable::real("y").output(),
            Access::real(|m: &Toy, _| Ok(m.x[2] * 2.0)),
        );
        let m = Toy {
            x: [0.0, 0.0, 1.5],
            n: -3,
        };
        let named = |v: &[(&str, f64)]| v.iter().map(|(n, x)| (n.to_string(), *x)).collect::<Vec<_>>();
        assert_eq!(r.output_values(&m), named(&[("n", -3.0), ("on", 0.0), ("y", 3.0)]));
        let m = Toy { n: 2, ..m };
        assert_eq!(r.output_values(&m), named(&[("n", 2.0), ("on", 1.0), ("y", 3.0)]));
    }

    #[test]
    fn the_output_builders_give_the_rows_the_long_form_gives() {
        let shape = |v: Variable| v.output().depends_on_none().initial_depends_on(["x[1]"]);
        let mut long = rows();
        long.add(
            shape(Variable::real("y").unit("m").description("twice x[3]")),
            Access::real(|m: &Toy, _| Ok(m.x[2] * 2.0)),
        );
        long.add(
            shape(Variable::integer("k").description("minus n")),
            Access::integer(|m: &Toy, _| Ok(-m.n)),
        );
        long.add(
            shape(Variable::boolean("on").discrete().description("n > 0")),
            Access::boolean(|m: &Toy, _| Ok(m.n > 0)),
        );
        let about = |i: usize| format!("x[{}] plus 1", i + 1);
        let z = Access::real(|m: &Toy, i| Ok(m.x[i] + 1.0));
        long.array(shape(Variable::real("z")).unit("1"), 3, z, |i, v| {
            v.description(about(i))
        });
        let mut short = rows();
        short.output_shape(|v| v.output().depends_on_none().initial_depends_on(["x[1]"]));
        short.output_real("y", "m", "twice x[3]", |m, _| Ok(m.x[2] * 2.0));
        short.output_int("k", "minus n", |m, _| Ok(-m.n));
        short.output_bool("on", "n > 0", |m, _| Ok(m.n > 0));
        short.output_reals("z", "1", 3, |m, i| Ok(m.x[i] + 1.0), nth("x[{}] plus 1"));
        assert_eq!(short.table(), long.table(), "the same variables");
        let m = Toy {
            x: [0.5, -1.0, 1.5],
            n: 4,
        };
        let values = short.output_values(&m);
        assert_eq!(values, long.output_values(&m), "the same getters");
        let names: Vec<_> = values.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["n", "y", "k", "on", "z[1]", "z[2]", "z[3]"]);
        assert_eq!(
            values.iter().map(|(_, x)| *x).collect::<Vec<_>>(),
            [4.0, 3.0, -4.0, 1.0, 1.5, 0.0, 2.5]
        );
        let mut plain = Rows::new("toy");
        plain.output_int("n", "the count", |m: &Toy, _| Ok(m.n));
        let n = plain.table().get(0).expect("one row");
        assert_eq!(n.causality, crate::Causality::Output, "the default shape is an output");
        assert_eq!(n.description.as_deref(), Some("the count"));
        assert_eq!(nth("joint {} of {}")(6), "joint 7 of {}");
    }

    #[test]
    fn a_state_of_another_version_is_refused_naming_what_this_binary_reads() {
        let mut bytes = Vec::new();
        crate::StateWriter::new(&mut bytes).u32(4);
        let read = |reads| read_version(&mut StateReader::new(&bytes), "toy", reads);
        assert_eq!(read(4..=4), Ok(4));
        assert_eq!(read(1..=5), Ok(4));
        assert_eq!(
            read(3..=3).expect_err("4 is not 3").message(),
            "toy: FMU state payload version 4, this binary reads 3"
        );
        assert_eq!(
            read(1..=3).expect_err("above the range").message(),
            "toy: FMU state payload version 4, this binary reads 1 ..= 3"
        );
    }

    #[test]
    fn built_follows_parameters_only_in_initialization_mode() {
        let mut b: Built<i32> = Built::new();
        b.parameter_changed(|| Ok(1));
        assert_eq!(
            b.get().expect_err("nothing built").message(),
            "outputs unavailable before initialization"
        );
        b.enter_initialization(&Logger::disabled(), Err(FmuError::new("parameter 'k': bad")));
        assert_eq!(
            b.get().expect_err("invalid").message(),
            "outputs unavailable: parameter 'k': bad"
        );
        b.parameter_changed(|| Ok(2));
        assert_eq!(b.get(), Ok(&2));
        assert!(b.exit_initialization(Err(FmuError::new("no"))).is_err());
        assert_eq!(b.phase(), Phase::Initializing);
        assert_eq!(
            b.running("toy").expect_err("nothing built").message(),
            "toy: tick before initialization"
        );
        b.exit_initialization(Ok(3)).expect("valid");
        assert_eq!(b.running("toy").map(|s| *s), Ok(3));
        assert_eq!(b.phase(), Phase::Running);
        b.parameter_changed(|| Ok(4));
        assert_eq!(b.get(), Ok(&3), "a running model is not rebuilt");
        for p in [Phase::Instantiated, Phase::Initializing, Phase::Running] {
            assert_eq!(Phase::from_code(p.code()), Ok(p));
        }
        assert!(Phase::from_code(3).is_err());
    }
}
