//! `modelDescription.xml` generation (FMI 2.0, Co-Simulation only).
//!
//! Written by hand (no schema crate) with attribute escaping of `& < > " '` and of
//! control characters. The layout follows `fmi2ModelDescription.xsd` element order:
//! `CoSimulation`, `UnitDefinitions`, `LogCategories`, `DefaultExperiment`,
//! `ModelVariables`, `ModelStructure` (`Outputs`, `InitialUnknowns`).
//!
//! Rules applied (validated earlier by [`crate::ModelSpec`]):
//! * `initial` is written whenever the FMI allows it (explicit default), never for
//!   inputs or the independent variable;
//! * `start` is written iff present (required for parameters, inputs and
//!   `initial` exact/approx, forbidden for `initial="calculated"` and independent);
//! * `ModelStructure/Outputs` lists every output in table order,
//!   `ModelStructure/InitialUnknowns` every output with `initial` approx/calculated and
//!   every calculated parameter, with the model-declared dependencies as 1-based
//!   indices into `ModelVariables` (attribute omitted when the model declared none).

use crate::spec::ModelSpec;
use crate::variables::{format_real, Value, VarType};
use std::fmt::Write as _;

/// Escapes a string for use inside a double-quoted XML attribute.
pub fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            // Other control characters are not representable in XML 1.0: drop them.
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

struct Attrs<'a>(&'a mut String);

impl Attrs<'_> {
    fn add(&mut self, name: &str, value: &str) -> &mut Self {
        let _ = write!(self.0, " {name}=\"{}\"", escape_attr(value));
        self
    }
    fn opt(&mut self, name: &str, value: Option<&str>) -> &mut Self {
        if let Some(v) = value {
            self.add(name, v);
        }
        self
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Real(x) => format_real(*x),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::String(s) => s.clone(),
    }
}

fn bool_str(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

fn index_list(list: &[usize]) -> String {
    list.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(" ")
}

impl ModelSpec {
    /// Generates `modelDescription.xml` (see [`crate::xml`]).
    pub fn model_description_xml(&self) -> String {
        model_description(self)
    }
}

/// Generates the complete `modelDescription.xml` for `spec`.
pub fn model_description(spec: &ModelSpec) -> String {
    let info = spec.info();
    let mut x = String::with_capacity(4096 + 256 * info.variables.len());
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<fmiModelDescription");
    Attrs(&mut x)
        .add("fmiVersion", "2.0")
        .add("modelName", &info.model_name)
        .add("guid", spec.guid())
        .opt("description", info.description.as_deref())
        .opt("author", info.author.as_deref())
        .opt("version", info.version.as_deref())
        .opt("copyright", info.copyright.as_deref())
        .opt("license", info.license.as_deref())
        .add("generationTool", concat!("pathsnap-fmu ", env!("CARGO_PKG_VERSION")))
        .add("variableNamingConvention", "structured")
        .add("numberOfEventIndicators", "0");
    x.push_str(">\n");

    // CoSimulation
    x.push_str("  <CoSimulation");
    Attrs(&mut x)
        .add("modelIdentifier", spec.model_identifier())
        .add("needsExecutionTool", "false")
        .add("canHandleVariableCommunicationStepSize", "true")
        .add("canInterpolateInputs", "false")
        .add("maxOutputDerivativeOrder", "0")
        .add("canRunAsynchronuously", "false")
        .add("canBeInstantiatedOnlyOncePerProcess", "false")
        .add("canNotUseMemoryManagementFunctions", "true")
        .add("canGetAndSetFMUstate", bool_str(info.can_get_and_set_fmu_state))
        .add("canSerializeFMUstate", bool_str(info.can_serialize_fmu_state))
        .add("providesDirectionalDerivative", "false");
    x.push_str("/>\n");

    // UnitDefinitions
    if !spec.units().is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in spec.units() {
            x.push_str("    <Unit");
            Attrs(&mut x).add("name", &u.name);
            x.push_str(">\n      <BaseUnit");
            let mut a = Attrs(&mut x);
            for (name, value) in u.base.attributes() {
                a.add(name, &value);
            }
            x.push_str("/>\n    </Unit>\n");
        }
        x.push_str("  </UnitDefinitions>\n");
    }

    // LogCategories
    x.push_str("  <LogCategories>\n");
    for (name, desc) in spec.log_categories() {
        x.push_str("    <Category");
        Attrs(&mut x).add("name", name).add("description", desc);
        x.push_str("/>\n");
    }
    x.push_str("  </LogCategories>\n");

    // DefaultExperiment
    let de = info.default_experiment;
    x.push_str("  <DefaultExperiment");
    {
        let mut a = Attrs(&mut x);
        if let Some(t) = de.start_time {
            a.add("startTime", &format_real(t));
        }
        if let Some(t) = de.stop_time {
            a.add("stopTime", &format_real(t));
        }
        if let Some(t) = de.tolerance {
            a.add("tolerance", &format_real(t));
        }
        a.add("stepSize", &format_real(de.step_size.unwrap_or(info.tick)));
    }
    x.push_str("/>\n");

    // ModelVariables
    x.push_str("  <ModelVariables>\n");
    for (i, v) in info.variables.iter().enumerate() {
        let _ = writeln!(x, "    <!-- Index {} -->", i + 1);
        x.push_str("    <ScalarVariable");
        Attrs(&mut x)
            .add("name", &v.name)
            .add("valueReference", &i.to_string())
            .opt("description", v.description.as_deref())
            .add("causality", v.causality.xml_name())
            .add("variability", v.variability.xml_name())
            .opt("initial", v.initial.map(|i| i.xml_name()));
        x.push_str(">\n      <");
        x.push_str(v.ty.xml_name());
        {
            let mut a = Attrs(&mut x);
            if v.ty == VarType::Real {
                a.opt("unit", v.unit.as_deref());
            }
            if let Some(m) = &v.min {
                a.add("min", &value_text(m));
            }
            if let Some(m) = &v.max {
                a.add("max", &value_text(m));
            }
            if let Some(n) = v.nominal {
                a.add("nominal", &format_real(n));
            }
            if let Some(s) = &v.start {
                a.add("start", &value_text(s));
            }
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");

    // ModelStructure
    x.push_str("  <ModelStructure>\n");
    if !spec.outputs().is_empty() {
        x.push_str("    <Outputs>\n");
        for &i in spec.outputs() {
            x.push_str("      <Unknown");
            let deps = spec.dependencies(i).map(index_list);
            Attrs(&mut x)
                .add("index", &(i + 1).to_string())
                .opt("dependencies", deps.as_deref());
            x.push_str("/>\n");
        }
        x.push_str("    </Outputs>\n");
    }
    if !spec.initial_unknowns().is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for &i in spec.initial_unknowns() {
            x.push_str("      <Unknown");
            let deps = spec.initial_dependencies(i).map(index_list);
            Attrs(&mut x)
                .add("index", &(i + 1).to_string())
                .opt("dependencies", deps.as_deref());
            x.push_str("/>\n");
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attribute_escaping() {
        assert_eq!(escape_attr("a<b>&\"c'\n\u{1}"), "a&lt;b&gt;&amp;&quot;c&apos;&#10;");
    }
}
