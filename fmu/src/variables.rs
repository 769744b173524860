//! The variable table: one [`VariableTable`] per FMU drives `fmi2Get*`/`fmi2Set*` checks,
//! the GUID and `modelDescription.xml`.
//!
//! Value references are assigned by the table: a variable's value reference **is its
//! position in the table** (0, 1, 2, ...), unique across all types. Models receive that
//! value reference in their getters/setters; [`VariableTable::add`] returns it and
//! [`VariableTable::add_array`] returns the range of an expanded array.
//!
//! ```
//! use pathsnap_fmu::{Variable, VariableTable};
//! let mut t = VariableTable::new();
//! let m = t.add(Variable::real("m").fixed_parameter(1.0).unit("kg"));
//! let tau = t.add_array(Variable::real("tau").input(0.0).unit("N.m"), 7);
//! assert_eq!(m, 0);
//! assert_eq!(tau, 1..8);
//! assert_eq!(t.get(1).map(|v| v.name.as_str()), Some("tau[1]"));
//! assert_eq!(t.get(7).map(|v| v.name.as_str()), Some("tau[7]"));
//! ```

use std::fmt;
use std::ops::Range;

/// A value reference; in this crate equal to the variable's index in its table.
pub type ValueRef = u32;

/// FMI base type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Real>` (`fmi2Real`, f64).
    Real,
    /// `<Integer>` (`fmi2Integer`, i32).
    Integer,
    /// `<Boolean>` (`fmi2Boolean`).
    Boolean,
    /// `<String>` (`fmi2String`).
    String,
}

impl VarType {
    /// XML element name.
    pub fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// FMI 2.0 `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// `parameter`: set by the master (start value required, `initial="exact"`).
    Parameter,
    /// `calculatedParameter`: computed from parameters during initialization.
    CalculatedParameter,
    /// `input`: set by the master at every communication point.
    Input,
    /// `output`: read by the master.
    Output,
    /// `local`: internal, exposed for inspection only.
    Local,
    /// `independent`: the time variable. Its value is answered by the layer (current
    /// communication time); the model is never asked.
    Independent,
}

impl Causality {
    /// XML attribute value.
    pub fn xml_name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI 2.0 `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`: cannot change after initialization.
    Fixed,
    /// `tunable`: may change between communication steps (parameters).
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (Real only).
    Continuous,
}

impl Variability {
    /// XML attribute value.
    pub fn xml_name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// `exact`: the start value is the initial value.
    Exact,
    /// `approx`: the start value is an iteration guess.
    Approx,
    /// `calculated`: computed during initialization (no start value).
    Calculated,
}

impl Initial {
    /// XML attribute value.
    pub fn xml_name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// A typed scalar value (start, min, max).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Real.
    Real(f64),
    /// Integer.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl Value {
    /// The type of this value.
    pub fn var_type(&self) -> VarType {
        match self {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        }
    }

    /// The value as f64 for Real/Integer values.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Real(x) => Some(*x),
            Value::Integer(i) => Some(f64::from(*i)),
            _ => None,
        }
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Self {
        Value::Real(x)
    }
}
impl From<i32> for Value {
    fn from(x: i32) -> Self {
        Value::Integer(x)
    }
}
impl From<bool> for Value {
    fn from(x: bool) -> Self {
        Value::Boolean(x)
    }
}
impl From<&str> for Value {
    fn from(x: &str) -> Self {
        Value::String(x.to_string())
    }
}
impl From<String> for Value {
    fn from(x: String) -> Self {
        Value::String(x)
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{}", format_real(*x)),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s}"),
        }
    }
}

/// The names `name[1]` .. `name[n]` of an array's elements (structured naming, 1-based).
pub fn element_names(name: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{name}[{i}]")).collect()
}

/// Formats an f64 so that it parses back to the same value (`xs:double` lexical form).
pub fn format_real(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.to_string()
    } else {
        // `{:?}` is the shortest round-trip representation and switches to exponent
        // notation for very large/small magnitudes (e.g. `1e-7`, `1e300`).
        format!("{x:?}")
    }
}

/// Reference to another variable in a dependency list: by name or by value reference.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum VarRef {
    /// By (full, expanded) name, e.g. `"tau[3]"`.
    Name(String),
    /// By value reference.
    Vr(ValueRef),
}

impl From<&str> for VarRef {
    fn from(s: &str) -> Self {
        VarRef::Name(s.to_string())
    }
}
impl From<String> for VarRef {
    fn from(s: String) -> Self {
        VarRef::Name(s)
    }
}
impl From<ValueRef> for VarRef {
    fn from(vr: ValueRef) -> Self {
        VarRef::Vr(vr)
    }
}
impl From<&String> for VarRef {
    fn from(s: &String) -> Self {
        VarRef::Name(s.clone())
    }
}

impl fmt::Display for VarRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VarRef::Name(n) => write!(f, "'{n}'"),
            VarRef::Vr(vr) => write!(f, "value reference {vr}"),
        }
    }
}

/// One scalar variable of the table. Build it with the constructors and the chained
/// setters; defaults: causality `local`, variability `continuous` for Real and
/// `discrete` otherwise, `initial` per the FMI 2.0 default for the combination.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name (structured naming convention, e.g. `q0[3]`, `arm.link[2].mass`).
    pub name: String,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`; `None` means the FMI default for the causality/variability combination.
    pub initial: Option<Initial>,
    /// Description.
    pub description: Option<String>,
    /// Start value (required for parameters, inputs and `initial` exact/approx).
    pub start: Option<Value>,
    /// Unit (Real only), e.g. `"N.m"`; must be a known unit or one of
    /// [`crate::ModelInfo::extra_units`].
    pub unit: Option<String>,
    /// Minimum (Real/Integer). Values set by the master below it are rejected.
    pub min: Option<Value>,
    /// Maximum (Real/Integer). Values set by the master above it are rejected.
    pub max: Option<Value>,
    /// Nominal value (Real only).
    pub nominal: Option<f64>,
    /// `ModelStructure/Outputs` dependencies (outputs only; must be inputs). `None`
    /// omits the attribute (= depends on all knowns); `Some(vec![])` declares none.
    pub dependencies: Option<Vec<VarRef>>,
    /// `ModelStructure/InitialUnknowns` dependencies (outputs with initial
    /// approx/calculated and calculated parameters; must be inputs, the independent
    /// variable or variables with `initial="exact"`). `None` omits the attribute.
    pub initial_dependencies: Option<Vec<VarRef>>,
}

impl Variable {
    /// New variable of the given type (local, continuous/discrete).
    pub fn new(name: impl Into<String>, ty: VarType) -> Variable {
        Variable {
            name: name.into(),
            ty,
            causality: Causality::Local,
            variability: if ty == VarType::Real {
                Variability::Continuous
            } else {
                Variability::Discrete
            },
            initial: None,
            description: None,
            start: None,
            unit: None,
            min: None,
            max: None,
            nominal: None,
            dependencies: None,
            initial_dependencies: None,
        }
    }

    /// New Real variable.
    pub fn real(name: impl Into<String>) -> Variable {
        Variable::new(name, VarType::Real)
    }
    /// New Integer variable.
    pub fn integer(name: impl Into<String>) -> Variable {
        Variable::new(name, VarType::Integer)
    }
    /// New Boolean variable.
    pub fn boolean(name: impl Into<String>) -> Variable {
        Variable::new(name, VarType::Boolean)
    }
    /// New String variable.
    pub fn string(name: impl Into<String>) -> Variable {
        Variable::new(name, VarType::String)
    }

    /// Sets the causality.
    pub fn causality(mut self, c: Causality) -> Variable {
        self.causality = c;
        self
    }
    /// Sets the variability.
    pub fn variability(mut self, v: Variability) -> Variable {
        self.variability = v;
        self
    }
    /// Sets `initial` explicitly.
    pub fn initial(mut self, i: Initial) -> Variable {
        self.initial = Some(i);
        self
    }
    /// Sets the description.
    pub fn description(mut self, d: impl Into<String>) -> Variable {
        self.description = Some(d.into());
        self
    }
    /// Sets the start value.
    pub fn start(mut self, v: impl Into<Value>) -> Variable {
        self.start = Some(v.into());
        self
    }
    /// Sets the unit.
    pub fn unit(mut self, u: impl Into<String>) -> Variable {
        self.unit = Some(u.into());
        self
    }
    /// Sets the minimum.
    pub fn min(mut self, v: impl Into<Value>) -> Variable {
        self.min = Some(v.into());
        self
    }
    /// Sets the maximum.
    pub fn max(mut self, v: impl Into<Value>) -> Variable {
        self.max = Some(v.into());
        self
    }
    /// Sets the nominal value.
    pub fn nominal(mut self, v: f64) -> Variable {
        self.nominal = Some(v);
        self
    }
    /// Declares the `ModelStructure/Outputs` dependencies (inputs only).
    pub fn depends_on<I, R>(mut self, deps: I) -> Variable
    where
        I: IntoIterator<Item = R>,
        R: Into<VarRef>,
    {
        self.dependencies = Some(deps.into_iter().map(Into::into).collect());
        self
    }
    /// Declares that the output depends on no input directly (`dependencies=""`).
    pub fn depends_on_none(mut self) -> Variable {
        self.dependencies = Some(Vec::new());
        self
    }
    /// Declares the `ModelStructure/InitialUnknowns` dependencies.
    pub fn initial_depends_on<I, R>(mut self, deps: I) -> Variable
    where
        I: IntoIterator<Item = R>,
        R: Into<VarRef>,
    {
        self.initial_dependencies = Some(deps.into_iter().map(Into::into).collect());
        self
    }

    /// `causality="parameter" variability="fixed"` with a start value: settable only
    /// before `fmi2ExitInitializationMode`.
    pub fn fixed_parameter(self, start: impl Into<Value>) -> Variable {
        self.causality(Causality::Parameter)
            .variability(Variability::Fixed)
            .start(start)
    }
    /// `causality="parameter" variability="tunable"` with a start value: settable also
    /// while stepping.
    pub fn tunable_parameter(self, start: impl Into<Value>) -> Variable {
        self.causality(Causality::Parameter)
            .variability(Variability::Tunable)
            .start(start)
    }
    /// `causality="calculatedParameter" variability="fixed"`, computed by the model.
    pub fn calculated_parameter(self) -> Variable {
        self.causality(Causality::CalculatedParameter)
            .variability(Variability::Fixed)
    }
    /// `causality="input"` with its (required) start value.
    pub fn input(self, start: impl Into<Value>) -> Variable {
        self.causality(Causality::Input).start(start)
    }
    /// `causality="output"` (initial calculated unless set otherwise).
    pub fn output(self) -> Variable {
        self.causality(Causality::Output)
    }
    /// `causality="local"`.
    pub fn local(self) -> Variable {
        self.causality(Causality::Local)
    }
    /// `causality="independent" variability="continuous"` (the time variable).
    pub fn independent(self) -> Variable {
        self.causality(Causality::Independent)
            .variability(Variability::Continuous)
    }
    /// `variability="discrete"`.
    pub fn discrete(self) -> Variable {
        self.variability(Variability::Discrete)
    }
}

/// Ordered table of scalar variables; value reference = index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VariableTable {
    vars: Vec<Variable>,
}

impl VariableTable {
    /// Empty table.
    pub fn new() -> VariableTable {
        VariableTable::default()
    }

    /// Appends a variable and returns its value reference.
    pub fn add(&mut self, var: Variable) -> ValueRef {
        let vr = self.next_vr();
        self.vars.push(var);
        vr
    }

    /// Appends `n` variables `name[1]` .. `name[n]` (1-based, structured naming) copied
    /// from `template`, with consecutive value references; returns their range.
    pub fn add_array(&mut self, template: Variable, n: usize) -> Range<ValueRef> {
        self.add_array_with(template, n, |_, v| v)
    }

    /// Like [`add_array`](Self::add_array), but `f(i, var)` (with 0-based `i`) may
    /// customise each element (start value, description, dependencies...).
    pub fn add_array_with<F>(&mut self, template: Variable, n: usize, mut f: F) -> Range<ValueRef>
    where
        F: FnMut(usize, Variable) -> Variable,
    {
        let first = self.next_vr();
        for (i, name) in element_names(&template.name, n).into_iter().enumerate() {
            let v = Variable {
                name,
                ..template.clone()
            };
            self.vars.push(f(i, v));
        }
        first..self.next_vr()
    }

    fn next_vr(&self) -> ValueRef {
        ValueRef::try_from(self.vars.len()).unwrap_or(ValueRef::MAX)
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.vars.len()
    }

    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    /// Variable with value reference `vr`.
    pub fn get(&self, vr: ValueRef) -> Option<&Variable> {
        self.vars.get(usize::try_from(vr).ok()?)
    }

    /// Mutable access (e.g. to tweak a variable after `add_array`).
    pub fn get_mut(&mut self, vr: ValueRef) -> Option<&mut Variable> {
        self.vars.get_mut(usize::try_from(vr).ok()?)
    }

    /// Value reference of the variable called `name`.
    pub fn vr_of(&self, name: &str) -> Option<ValueRef> {
        self.vars
            .iter()
            .position(|v| v.name == name)
            .and_then(|i| ValueRef::try_from(i).ok())
    }

    /// All variables in value-reference order.
    pub fn iter(&self) -> std::slice::Iter<'_, Variable> {
        self.vars.iter()
    }

    /// All variables as a slice.
    pub fn as_slice(&self) -> &[Variable] {
        &self.vars
    }

    /// The table as Markdown for a reference page: one row per variable with its value
    /// reference, causality, variability, type, unit, start value, range and description.
    pub fn markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|");
        let opt = |v: &Option<Value>| v.as_ref().map_or(String::new(), |v| cell(&v.to_string()));
        let mut out = String::from(
            "| vr | name | causality | variability | type | unit | start | min | max | description |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for (vr, v) in self.vars.iter().enumerate() {
            out.push_str(&format!(
                "| {vr} | `{}` | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                v.name,
                v.causality.xml_name(),
                v.variability.xml_name(),
                v.ty.xml_name(),
                v.unit.as_deref().unwrap_or(""),
                opt(&v.start),
                opt(&v.min),
                opt(&v.max),
                cell(v.description.as_deref().unwrap_or(""))
            ));
        }
        out
    }
}

impl<'a> IntoIterator for &'a VariableTable {
    type Item = &'a Variable;
    type IntoIter = std::slice::Iter<'a, Variable>;
    fn into_iter(self) -> Self::IntoIter {
        self.vars.iter()
    }
}

/// The FMI 2.0 default `initial` for a causality/variability combination, or `None`
/// where `initial` is not allowed (inputs, independent).
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Input, _) | (C::Independent, _) => None,
        (_, V::Constant) => Some(Initial::Exact),
        (C::Parameter, _) => Some(Initial::Exact),
        (C::CalculatedParameter, _) => Some(Initial::Calculated),
        (C::Local, V::Fixed | V::Tunable) => Some(Initial::Calculated),
        (C::Output | C::Local, _) => Some(Initial::Calculated),
    }
}

/// Is the causality/variability combination legal (FMI 2.0, section 2.2.7 table)?
pub fn combination_allowed(c: Causality, v: Variability) -> bool {
    use Causality as C;
    use Variability as V;
    matches!(
        (c, v),
        (C::Output | C::Local, V::Constant)
            | (C::Parameter | C::CalculatedParameter | C::Local, V::Fixed | V::Tunable)
            | (C::Input | C::Output | C::Local, V::Discrete | V::Continuous)
            | (C::Independent, V::Continuous)
    )
}

/// The `initial` values allowed for a legal causality/variability combination
/// (empty: the attribute must be absent).
pub fn allowed_initials(c: Causality, v: Variability) -> &'static [Initial] {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v) {
        (C::Input, _) | (C::Independent, _) => &[],
        (_, V::Constant) => &[I::Exact],
        (C::Parameter, _) => &[I::Exact],
        (C::CalculatedParameter, _) | (C::Local, V::Fixed | V::Tunable) => &[I::Calculated, I::Approx],
        (C::Output | C::Local, _) => &[I::Calculated, I::Exact, I::Approx],
    }
}

/// Checks a name against the FMI 2.0 `structured` naming convention (identifiers with
/// optional `[i,j]` indices joined by `.`, quoted names `'...'`, or `der(name[,n])`).
pub fn is_structured_name(name: &str) -> bool {
    fn parse_identifier(s: &str) -> bool {
        // identifier := bname arrayindices? ("." bname arrayindices?)*
        let b = s.as_bytes();
        let mut i = 0;
        loop {
            // bname
            if i < b.len() && b[i] == b'\'' {
                i += 1;
                let start = i;
                while i < b.len() && b[i] != b'\'' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                if i >= b.len() || i == start {
                    return false;
                }
                i += 1;
            } else {
                if i >= b.len() || !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
                    return false;
                }
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
            }
            // arrayindices
            if i < b.len() && b[i] == b'[' {
                i += 1;
                loop {
                    let start = i;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                    if i == start {
                        return false;
                    }
                    if i < b.len() && b[i] == b',' {
                        i += 1;
                        continue;
                    }
                    break;
                }
                if i >= b.len() || b[i] != b']' {
                    return false;
                }
                i += 1;
            }
            if i == b.len() {
                return true;
            }
            if b[i] != b'.' {
                return false;
            }
            i += 1;
        }
    }
    if let Some(inner) = name.strip_prefix("der(").and_then(|r| r.strip_suffix(')')) {
        let (ident, order) = match inner.rsplit_once(',') {
            Some((id, n)) if !n.is_empty() && n.bytes().all(|c| c.is_ascii_digit()) => (id, true),
            _ => (inner, false),
        };
        let _ = order;
        return parse_identifier(ident);
    }
    parse_identifier(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_markdown_table_has_one_row_per_variable_and_escapes_pipes() {
        let mut t = VariableTable::new();
        t.add(Variable::real("time").independent().unit("s"));
        t.add_array_with(Variable::integer("n").fixed_parameter(3).min(1).max(9), 2, |i, v| {
            v.description(format!("count {} of |a|", i + 1))
        });
        assert_eq!(element_names("n", 2), ["n[1]", "n[2]"]);
        let md = t.markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines.len(), 2 + 3, "header, rule and one row per variable");
        assert_eq!(
            lines[2],
            "| 0 | `time` | independent | continuous | Real | s |  |  |  |  |"
        );
        assert_eq!(
            lines[4],
            "| 2 | `n[2]` | parameter | fixed | Integer |  | 3 | 1 | 9 | count 2 of \\|a\\| |"
        );
        // Cell borders: every '|' but the escaped ones.
        let columns = |l: &str| l.matches('|').count() - l.matches("\\|").count();
        assert!(lines.iter().all(|l| columns(l) == columns(lines[0])), "{md}");
    }

    #[test]
    fn structured_names() {
        for ok in [
            "x",
            "tau[1]",
            "q0[3]",
            "a.b[2].c",
            "M[1,2]",
            "_x1",
            "der(x)",
            "der(a.b[1],2)",
            "'quoted name'",
        ] {
            assert!(is_structured_name(ok), "{ok}");
        }
        for bad in ["", "1x", "tau[]", "tau[1", "a..b", "a.", "x y", "tau[a]", "''"] {
            assert!(!is_structured_name(bad), "{bad}");
        }
    }

    #[test]
    fn array_expansion() {
        let mut t = VariableTable::new();
        let a = t.add(Variable::real("a").output());
        let q0 = t.add_array_with(Variable::real("q0").fixed_parameter(0.0), 3, |i, v| v.start(i as f64));
        assert_eq!(a, 0);
        assert_eq!(q0, 1..4);
        assert_eq!(t.vr_of("q0[3]"), Some(3));
        assert_eq!(t.get(3).and_then(|v| v.start.clone()), Some(Value::Real(2.0)));
    }

    #[test]
    fn real_formatting_round_trips() {
        for x in [0.0, 1.0, -2.5, 1e-3, 1e-7, 1e300, 0.1 + 0.2, f64::MIN_POSITIVE] {
            let s = format_real(x);
            assert_eq!(s.parse::<f64>().ok(), Some(x), "{s}");
        }
    }
}
