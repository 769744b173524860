//! The generated `modelDescription.xml` of every FMU read back by an independent, strict FMI
//! 2.0 reader (`fmi-schema`, which rejects unknown elements and attributes): the GUID, the
//! model identifier, every variable with its value reference and causality, the output list
//! of the ModelStructure, the log categories and the default experiment all as the variable
//! table says.

use fmi_schema::fmi2::Fmi2ModelDescription;
use fmi_schema::traits::FmiModelDescription;

#[test]
fn every_model_description_parses_with_a_strict_fmi2_reader() {
    for def in pathsnap_fmus::fmus() {
        let spec = def.spec().expect("valid spec");
        let xml = spec.model_description_xml();
        let md = Fmi2ModelDescription::deserialize(&xml)
            .unwrap_or_else(|e| panic!("{}: fmi-schema rejects the XML: {e}\n{xml}", def.model_identifier));
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.guid, spec.guid(), "{}", def.model_identifier);
        let cs = md.co_simulation.as_ref().expect("a Co-Simulation FMU");
        assert_eq!(cs.model_identifier, def.model_identifier);
        assert!(md.model_exchange.is_none());
        let vars = &md.model_variables.variables;
        let table = &spec.info().variables;
        assert_eq!(vars.len(), table.len(), "{}", def.model_identifier);
        let mut outputs = Vec::new();
        for (i, (v, ours)) in vars.iter().zip(table.iter()).enumerate() {
            assert_eq!(v.name, ours.name);
            assert_eq!(spec.vr_of(&v.name), Some(v.value_reference), "{}", v.name);
            if format!("{:?}", v.causality).eq_ignore_ascii_case("output") {
                outputs.push(u32::try_from(i + 1).expect("index"));
            }
        }
        let ours: Vec<u32> = spec
            .outputs()
            .iter()
            .map(|&i| u32::try_from(i + 1).expect("index"))
            .collect();
        assert_eq!(outputs, ours, "{}: the outputs by causality", def.model_identifier);
        let listed: Vec<u32> = md.model_structure.outputs.unknowns.iter().map(|u| u.index).collect();
        assert_eq!(
            listed, outputs,
            "{}: ModelStructure/Outputs lists every output, in order",
            def.model_identifier
        );
        assert!(
            md.model_structure
                .outputs
                .unknowns
                .iter()
                .all(|u| u.dependencies.is_empty()),
            "no direct feed-through"
        );
        let e = md.default_experiment.as_ref().expect("a default experiment");
        assert_eq!(e.step_size, Some(1e-3));
        let categories = md.log_categories.as_ref().map_or(0, |c| c.categories.len());
        assert!(categories >= 4, "{}: {categories} log categories", def.model_identifier);
        eprintln!(
            "{}: {} variables, {} outputs, {categories} log categories",
            def.model_identifier,
            vars.len(),
            listed.len()
        );
    }
}
