//! [`ModelSpec`]: a validated model description (identifier + [`ModelInfo`]) with its
//! GUID and resolved `ModelStructure`.
//!
//! # GUID
//!
//! The GUID is a UUID-formatted string (version nibble 8, RFC 9562 "custom") made of the
//! first 128 bits of a SHA-256 over a canonical, length-prefixed encoding of
//! [`GUID_SCHEME`], the model identifier, model name, [`ModelInfo::interface_version`],
//! the tick and step policy, the capability flags, the log category names, the
//! definitions of the units used, and for every variable its value reference, name,
//! type, causality, variability, effective `initial`, start, unit, min, max, nominal and
//! resolved dependencies. Descriptions, author/version/license texts and the default
//! experiment are *not* part of it. Any interface change therefore changes the GUID,
//! and `fmi2Instantiate` rejects a `modelDescription.xml` that does not match the binary.

use crate::info::{ModelInfo, StepPolicy};
use crate::logger::{MAX_LOG_CATEGORIES, STANDARD_LOG_CATEGORIES};
use crate::units::{known_unit, UnitDefinition};
use crate::variables::{
    allowed_initials, combination_allowed, default_initial, is_structured_name, Causality, Initial, Value, ValueRef,
    VarRef, VarType, Variability, Variable,
};
use sha2::{Digest, Sha256};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// Domain-separation tag and version of the GUID derivation (part of every GUID).
pub const GUID_SCHEME: &str = "pathsnap-fmu/fmi2-guid/v1";

/// Validation failure of a [`ModelInfo`]: every problem found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    /// Model identifier the problems belong to.
    pub model_identifier: String,
    /// Human-readable problems.
    pub problems: Vec<String>,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid model description for '{}': {}",
            self.model_identifier,
            self.problems.join("; ")
        )
    }
}

impl std::error::Error for SpecError {}

/// A validated model type: identifier, info (with `initial` made explicit and start
/// values coerced to the variable type), GUID, log categories, used units and the
/// resolved `ModelStructure`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    model_identifier: String,
    info: ModelInfo,
    guid: String,
    log_categories: Vec<(String, String)>,
    units: Vec<UnitDefinition>,
    outputs: Vec<usize>,
    initial_unknowns: Vec<usize>,
    deps: Vec<Option<Vec<usize>>>,
    init_deps: Vec<Option<Vec<usize>>>,
}

impl ModelSpec {
    /// Validates `info` for the given model identifier.
    pub fn new(model_identifier: &str, info: ModelInfo) -> Result<ModelSpec, SpecError> {
        Validator::run(model_identifier, info)
    }

    /// `modelIdentifier`.
    pub fn model_identifier(&self) -> &str {
        &self.model_identifier
    }

    /// The GUID.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The (normalised) model info.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// Variable by value reference.
    pub fn variable(&self, vr: ValueRef) -> Option<&Variable> {
        self.info.variables.get(vr)
    }

    /// Value reference of a variable by name.
    pub fn vr_of(&self, name: &str) -> Option<ValueRef> {
        self.info.variables.vr_of(name)
    }

    /// Declared log categories (standard ones first).
    pub fn log_categories(&self) -> &[(String, String)] {
        &self.log_categories
    }

    /// Unit definitions used by the variables, sorted by name.
    pub fn units(&self) -> &[UnitDefinition] {
        &self.units
    }

    /// 0-based table indices of the outputs (`ModelStructure/Outputs` order).
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }

    /// 0-based table indices of the initial unknowns.
    pub fn initial_unknowns(&self) -> &[usize] {
        &self.initial_unknowns
    }

    /// Resolved (0-based, sorted) Outputs dependencies of variable `index`.
    pub fn dependencies(&self, index: usize) -> Option<&[usize]> {
        self.deps.get(index).and_then(|d| d.as_deref())
    }

    /// Resolved (0-based, sorted) InitialUnknowns dependencies of variable `index`.
    pub fn initial_dependencies(&self, index: usize) -> Option<&[usize]> {
        self.init_deps.get(index).and_then(|d| d.as_deref())
    }

    /// The tick in seconds.
    pub fn tick(&self) -> f64 {
        self.info.tick
    }
}

/// Is `s` a valid C identifier (as required for `modelIdentifier`)?
pub fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

struct Validator {
    problems: Vec<String>,
}

impl Validator {
    fn err(&mut self, msg: String) {
        self.problems.push(msg);
    }

    fn run(model_identifier: &str, mut info: ModelInfo) -> Result<ModelSpec, SpecError> {
        let mut v = Validator { problems: Vec::new() };
        if !is_c_identifier(model_identifier) {
            v.err(format!("modelIdentifier '{model_identifier}' is not a C identifier"));
        }
        if info.model_name.trim().is_empty() {
            v.err("modelName is empty".into());
        }
        if !(info.tick.is_finite() && info.tick > 0.0) {
            v.err(format!("tick must be finite and > 0 seconds, got {}", info.tick));
        }
        if info.can_serialize_fmu_state && !info.can_get_and_set_fmu_state {
            v.err("canSerializeFMUstate requires canGetAndSetFMUstate".into());
        }
        let de = info.default_experiment;
        for (name, val) in [
            ("startTime", de.start_time),
            ("stopTime", de.stop_time),
            ("tolerance", de.tolerance),
            ("stepSize", de.step_size),
        ] {
            if let Some(x) = val {
                if !x.is_finite() {
                    v.err(format!("DefaultExperiment {name} is not finite"));
                }
            }
        }
        if let (Some(a), Some(b)) = (de.start_time, de.stop_time) {
            if b < a {
                v.err("DefaultExperiment stopTime < startTime".into());
            }
        }
        for (name, val) in [("tolerance", de.tolerance), ("stepSize", de.step_size)] {
            if matches!(val, Some(x) if x <= 0.0) {
                v.err(format!("DefaultExperiment {name} must be > 0"));
            }
        }

        // Log categories.
        let mut log_categories: Vec<(String, String)> = STANDARD_LOG_CATEGORIES
            .iter()
            .map(|(n, d)| (n.to_string(), d.to_string()))
            .collect();
        for (name, desc) in &info.log_categories {
            if name.is_empty() || name.chars().any(|c| c.is_whitespace() || c.is_control()) {
                v.err(format!("invalid log category name '{name}'"));
            } else if log_categories.iter().any(|(n, _)| n == name) {
                v.err(format!("duplicate log category '{name}'"));
            } else {
                log_categories.push((name.clone(), desc.clone()));
            }
        }
        if log_categories.len() > MAX_LOG_CATEGORIES {
            v.err(format!("at most {MAX_LOG_CATEGORIES} log categories are supported"));
        }

        // Extra units.
        let mut unit_defs: HashMap<String, UnitDefinition> = HashMap::new();
        for u in &info.extra_units {
            if u.name.is_empty() {
                v.err("unit with empty name".into());
            } else if known_unit(&u.name).is_some() {
                v.err(format!("unit '{}' is already a known unit", u.name));
            } else if unit_defs.insert(u.name.clone(), u.clone()).is_some() {
                v.err(format!("duplicate unit definition '{}'", u.name));
            }
            if !(u.base.factor.is_finite() && u.base.factor != 0.0 && u.base.offset.is_finite()) {
                v.err(format!("unit '{}' has an invalid factor/offset", u.name));
            }
        }

        // Variables: per-variable rules, normalisation.
        let n = info.variables.len();
        if n > ValueRef::MAX as usize {
            v.err("too many variables".into());
        }
        let mut names: HashMap<String, usize> = HashMap::new();
        let mut used_units: Vec<UnitDefinition> = Vec::new();
        let mut independent = 0usize;
        for (idx, var) in info.variables.as_slice().iter().enumerate() {
            if names.insert(var.name.clone(), idx).is_some() {
                v.err(format!("duplicate variable name '{}'", var.name));
            }
        }
        for idx in 0..n {
            let Some(var) = info.variables.get_mut(idx as ValueRef) else {
                continue;
            };
            v.check_variable(var, &unit_defs, &mut used_units);
            if var.causality == Causality::Independent {
                independent += 1;
            }
        }
        if independent > 1 {
            v.err("at most one variable may have causality=\"independent\"".into());
        }
        used_units.sort_by(|a, b| a.name.cmp(&b.name));

        // ModelStructure.
        let vars = info.variables.as_slice();
        let outputs: Vec<usize> = (0..n).filter(|&i| vars[i].causality == Causality::Output).collect();
        let initial_unknowns: Vec<usize> = (0..n).filter(|&i| is_initial_unknown(&vars[i])).collect();
        let mut deps = vec![None; n];
        let mut init_deps = vec![None; n];
        for i in 0..n {
            let var = &vars[i];
            if let Some(list) = &var.dependencies {
                if var.causality != Causality::Output {
                    v.err(format!("'{}': dependencies are only allowed on outputs", var.name));
                } else {
                    deps[i] = v.resolve_deps(var, list, vars, &names, false);
                }
            }
            if let Some(list) = &var.initial_dependencies {
                if !is_initial_unknown(var) {
                    v.err(format!(
                        "'{}': initial dependencies are only allowed on initial unknowns \
                         (outputs with initial approx/calculated, calculated parameters)",
                        var.name
                    ));
                } else {
                    init_deps[i] = v.resolve_deps(var, list, vars, &names, true);
                }
            }
        }

        if !v.problems.is_empty() {
            return Err(SpecError {
                model_identifier: model_identifier.to_string(),
                problems: v.problems,
            });
        }
        let guid = compute_guid(model_identifier, &info, &log_categories, &used_units, &deps, &init_deps);
        Ok(ModelSpec {
            model_identifier: model_identifier.to_string(),
            info,
            guid,
            log_categories,
            units: used_units,
            outputs,
            initial_unknowns,
            deps,
            init_deps,
        })
    }

    fn check_variable(
        &mut self,
        var: &mut Variable,
        extra_units: &HashMap<String, UnitDefinition>,
        used_units: &mut Vec<UnitDefinition>,
    ) {
        let name = var.name.clone();
        if !is_structured_name(&name) {
            self.err(format!(
                "'{name}' is not a legal name for variableNamingConvention=\"structured\""
            ));
        }
        let (c, vb) = (var.causality, var.variability);
        if !combination_allowed(c, vb) {
            self.err(format!(
                "'{name}': causality=\"{}\" with variability=\"{}\" is not allowed",
                c.xml_name(),
                vb.xml_name()
            ));
            return;
        }
        if vb == Variability::Continuous && var.ty != VarType::Real {
            self.err(format!(
                "'{name}': only Real variables can be continuous (use discrete)"
            ));
        }
        if c == Causality::Independent && var.ty != VarType::Real {
            self.err(format!("'{name}': the independent variable must be Real"));
        }
        // initial
        let allowed = allowed_initials(c, vb);
        match var.initial {
            Some(i) if !allowed.contains(&i) => {
                self.err(format!(
                    "'{name}': initial=\"{}\" is not allowed for causality=\"{}\" variability=\"{}\"",
                    i.xml_name(),
                    c.xml_name(),
                    vb.xml_name()
                ));
                return;
            }
            Some(_) => {}
            None => var.initial = default_initial(c, vb),
        }
        // start
        let start_required = matches!(var.initial, Some(Initial::Exact | Initial::Approx)) || c == Causality::Input;
        let start_forbidden = var.initial == Some(Initial::Calculated) || c == Causality::Independent;
        match (&var.start, start_required, start_forbidden) {
            (None, true, _) => self.err(format!("'{name}' needs a start value")),
            (Some(_), _, true) => self.err(format!(
                "'{name}' must not have a start value (initial calculated or independent)"
            )),
            _ => {}
        }
        if let Some(s) = var.start.take() {
            var.start = self.coerce(&name, "start", var.ty, s);
        }
        if let Some(s) = var.min.take() {
            var.min = self.coerce(&name, "min", var.ty, s);
        }
        if let Some(s) = var.max.take() {
            var.max = self.coerce(&name, "max", var.ty, s);
        }
        if matches!(var.ty, VarType::Boolean | VarType::String) && (var.min.is_some() || var.max.is_some()) {
            self.err(format!("'{name}': min/max only apply to Real and Integer"));
        }
        let min = var.min.as_ref().and_then(Value::as_f64);
        let max = var.max.as_ref().and_then(Value::as_f64);
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                self.err(format!("'{name}': min > max"));
            }
        }
        if let Some(s) = var.start.as_ref().and_then(Value::as_f64) {
            if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                self.err(format!("'{name}': start value outside [min, max]"));
            }
        }
        if let Some(nom) = var.nominal {
            if var.ty != VarType::Real {
                self.err(format!("'{name}': nominal only applies to Real"));
            } else if !(nom.is_finite() && nom != 0.0) {
                self.err(format!("'{name}': nominal must be finite and non-zero"));
            }
        }
        if let Some(unit) = &var.unit {
            if var.ty != VarType::Real {
                self.err(format!("'{name}': unit only applies to Real"));
            } else if let Some(def) = extra_units.get(unit).cloned().or_else(|| known_unit(unit)) {
                if !used_units.iter().any(|u| u.name == def.name) {
                    used_units.push(def);
                }
            } else {
                self.err(format!(
                    "'{name}': unknown unit '{unit}' (add it to ModelInfo::extra_units)"
                ));
            }
        }
        if let Some(Value::String(s)) = &var.start {
            if s.contains('\0') {
                self.err(format!("'{name}': string start value contains NUL"));
            }
        }
    }

    fn coerce(&mut self, name: &str, what: &str, ty: VarType, value: Value) -> Option<Value> {
        let out = match (ty, value) {
            (VarType::Real, Value::Real(x)) => Value::Real(x),
            (VarType::Real, Value::Integer(i)) => Value::Real(f64::from(i)),
            (VarType::Integer, Value::Integer(i)) => Value::Integer(i),
            (VarType::Boolean, Value::Boolean(b)) => Value::Boolean(b),
            (VarType::String, Value::String(s)) => Value::String(s),
            (ty, value) => {
                self.err(format!(
                    "'{name}': {what} value {value:?} does not match type {}",
                    ty.xml_name()
                ));
                return None;
            }
        };
        if let Value::Real(x) = out {
            if !x.is_finite() {
                self.err(format!("'{name}': {what} value must be finite"));
                return None;
            }
        }
        Some(out)
    }

    fn resolve_deps(
        &mut self,
        var: &Variable,
        list: &[VarRef],
        vars: &[Variable],
        names: &HashMap<String, usize>,
        initial: bool,
    ) -> Option<Vec<usize>> {
        let mut out = Vec::with_capacity(list.len());
        let mut seen = HashSet::new();
        let mut ok = true;
        for r in list {
            let idx = match r {
                VarRef::Name(n) => names.get(n).copied(),
                VarRef::Vr(vr) => usize::try_from(*vr).ok().filter(|&i| i < vars.len()),
            };
            let Some(idx) = idx else {
                self.err(format!("'{}': dependency {r} does not exist in the table", var.name));
                ok = false;
                continue;
            };
            let d = &vars[idx];
            let legal = if initial {
                d.causality == Causality::Input
                    || d.causality == Causality::Independent
                    || d.initial == Some(Initial::Exact)
            } else {
                d.causality == Causality::Input
            };
            if !legal {
                self.err(format!(
                    "'{}': dependency '{}' is not a known of {} (must be {})",
                    var.name,
                    d.name,
                    if initial { "InitialUnknowns" } else { "Outputs" },
                    if initial {
                        "an input, the independent variable or a variable with initial=\"exact\""
                    } else {
                        "an input"
                    }
                ));
                ok = false;
            }
            if !seen.insert(idx) {
                self.err(format!("'{}': dependency '{}' listed twice", var.name, d.name));
                ok = false;
            }
            out.push(idx);
        }
        out.sort_unstable();
        ok.then_some(out)
    }
}

fn is_initial_unknown(var: &Variable) -> bool {
    (var.causality == Causality::Output && matches!(var.initial, Some(Initial::Approx | Initial::Calculated)))
        || var.causality == Causality::CalculatedParameter
}

struct GuidHasher(Sha256);

impl GuidHasher {
    fn bytes(&mut self, b: &[u8]) {
        self.0.update((b.len() as u64).to_le_bytes());
        self.0.update(b);
    }
    fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.update(x.to_le_bytes());
    }
    fn opt_str(&mut self, s: Option<&str>) {
        match s {
            None => self.u64(0),
            Some(s) => {
                self.u64(1);
                self.str(s);
            }
        }
    }
    fn value(&mut self, v: Option<&Value>) {
        match v {
            None => self.u64(0),
            Some(Value::Real(x)) => {
                self.u64(1);
                self.u64(x.to_bits());
            }
            Some(Value::Integer(i)) => {
                self.u64(2);
                self.u64(*i as i64 as u64);
            }
            Some(Value::Boolean(b)) => {
                self.u64(3);
                self.u64(u64::from(*b));
            }
            Some(Value::String(s)) => {
                self.u64(4);
                self.str(s);
            }
        }
    }
    fn deps(&mut self, d: Option<&Vec<usize>>) {
        match d {
            None => self.u64(u64::MAX),
            Some(list) => {
                self.u64(list.len() as u64);
                for i in list {
                    self.u64(*i as u64);
                }
            }
        }
    }
}

fn compute_guid(
    model_identifier: &str,
    info: &ModelInfo,
    categories: &[(String, String)],
    units: &[UnitDefinition],
    deps: &[Option<Vec<usize>>],
    init_deps: &[Option<Vec<usize>>],
) -> String {
    let mut h = GuidHasher(Sha256::new());
    h.str(GUID_SCHEME);
    h.str(model_identifier);
    h.str(&info.model_name);
    h.u64(u64::from(info.interface_version));
    h.u64(info.tick.to_bits());
    h.u64(match info.step_policy {
        StepPolicy::SampleAndHold => 0,
        StepPolicy::RequireMultiple => 1,
    });
    h.u64(u64::from(info.can_get_and_set_fmu_state));
    h.u64(u64::from(info.can_serialize_fmu_state));
    h.u64(categories.len() as u64);
    for (name, _) in categories {
        h.str(name);
    }
    h.u64(units.len() as u64);
    for u in units {
        h.str(&u.name);
        for attr in u.base.attributes() {
            h.str(attr.0);
            h.str(&attr.1);
        }
    }
    h.u64(info.variables.len() as u64);
    for (i, v) in info.variables.iter().enumerate() {
        h.u64(i as u64);
        h.str(&v.name);
        h.str(v.ty.xml_name());
        h.str(v.causality.xml_name());
        h.str(v.variability.xml_name());
        h.opt_str(v.initial.map(Initial::xml_name));
        h.value(v.start.as_ref());
        h.opt_str(v.unit.as_deref());
        h.value(v.min.as_ref());
        h.value(v.max.as_ref());
        h.value(v.nominal.map(Value::Real).as_ref());
        h.deps(deps.get(i).and_then(|d| d.as_ref()));
        h.deps(init_deps.get(i).and_then(|d| d.as_ref()));
    }
    let digest = h.0.finalize();
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8 (custom)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC variant
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::VariableTable;

    fn table() -> VariableTable {
        let mut t = VariableTable::new();
        t.add(Variable::real("k").tunable_parameter(1.0).unit("N/m"));
        t.add(Variable::real("f").input(0.0).unit("N"));
        t.add(Variable::real("x").output().unit("m").depends_on(["f"]));
        t
    }

    #[test]
    fn valid_spec_and_guid_format() {
        let spec = ModelSpec::new("toy", ModelInfo::new("Toy", 1e-3, table())).expect("valid");
        let g = spec.guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(&g[15..16], "8");
        assert_eq!(spec.outputs(), &[2]);
        assert_eq!(spec.initial_unknowns(), &[2]);
        assert_eq!(spec.dependencies(2), Some(&[1usize][..]));
        assert_eq!(spec.variable(0).and_then(|v| v.initial), Some(Initial::Exact));
    }

    #[test]
    fn guid_tracks_interface() {
        let base = ModelSpec::new("toy", ModelInfo::new("Toy", 1e-3, table())).expect("valid");
        let same = ModelSpec::new("toy", ModelInfo::new("Toy", 1e-3, table())).expect("valid");
        assert_eq!(base.guid(), same.guid());
        let desc = ModelSpec::new(
            "toy",
            ModelInfo::new("Toy", 1e-3, table()).with_description("only text"),
        )
        .expect("valid");
        assert_eq!(base.guid(), desc.guid());
        let other_id = ModelSpec::new("toy2", ModelInfo::new("Toy", 1e-3, table())).expect("valid");
        assert_ne!(base.guid(), other_id.guid());
        let bumped =
            ModelSpec::new("toy", ModelInfo::new("Toy", 1e-3, table()).with_interface_version(2)).expect("valid");
        assert_ne!(base.guid(), bumped.guid());
        let mut t = table();
        if let Some(v) = t.get_mut(0) {
            v.unit = Some("N.s/m".into());
        }
        let unit = ModelSpec::new("toy", ModelInfo::new("Toy", 1e-3, t)).expect("valid");
        assert_ne!(base.guid(), unit.guid());
    }

    #[test]
    fn invalid_combinations_are_reported() {
        let mut t = VariableTable::new();
        t.add(Variable::real("a").input(0.0).variability(Variability::Fixed));
        t.add(Variable::real("b").fixed_parameter(0.0).initial(Initial::Calculated));
        t.add(Variable::real("c").output().initial(Initial::Exact));
        t.add(Variable::integer("d").output().variability(Variability::Continuous));
        t.add(Variable::real("e").output().start(1.0));
        t.add(Variable::real("f").output().unit("furlong"));
        t.add(Variable::real("g").output().depends_on(["e"]));
        t.add(Variable::real("h h").output());
        t.add(Variable::real("h h").output());
        let err = ModelSpec::new("bad id", ModelInfo::new("", 0.0, t)).expect_err("invalid");
        let all = err.problems.join("\n");
        for needle in [
            "not a C identifier",
            "modelName is empty",
            "tick must be",
            "'a': causality=\"input\" with variability=\"fixed\"",
            "'b': initial=\"calculated\" is not allowed",
            "'c' needs a start value",
            "'d': only Real variables can be continuous",
            "'e' must not have a start value",
            "unknown unit 'furlong'",
            "'g': dependency 'e' is not a known of Outputs",
            "duplicate variable name 'h h'",
            "'h h' is not a legal name",
        ] {
            assert!(all.contains(needle), "missing {needle:?} in:\n{all}");
        }
    }
}
