//! `docs/fmu-variables.md` is the variable tables of the three FMUs as their code declares
//! them (value reference, causality, variability, type, unit, start, range, description):
//! regenerated from the tables here and compared, so the page cannot drift from the FMUs.
//! `PATHSNAP_WRITE_DOCS=1 cargo test -p pathsnap-fmus --test variables_doc` rewrites it.

fn rendered() -> String {
    let mut out = String::from(
        "# FMU variables\n\n\
         Generated from the variable tables of the FMUs (`fmu/fmus/src/`) by\n\
         `PATHSNAP_WRITE_DOCS=1 cargo test -p pathsnap-fmus --test variables_doc`; a test checks\n\
         that it is current. `vr` is the value reference; a parameter's `start` is its default.\n\
         What the variables mean together: [`fmu/README.md`](../fmu/README.md) and\n\
         [`interfaces.md`](interfaces.md).\n",
    );
    for def in pathsnap_fmus::fmus() {
        let spec = def.spec().expect("valid spec");
        out.push_str(&format!("\n## `{}`\n\n", def.model_identifier));
        out.push_str(&spec.info().variables.markdown());
    }
    out
}

#[test]
fn the_variables_page_is_the_fmus_variable_tables() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/fmu-variables.md");
    let want = rendered();
    if std::env::var_os("PATHSNAP_WRITE_DOCS").is_some() {
        std::fs::write(&path, &want).expect("write docs/fmu-variables.md");
    }
    let have = std::fs::read_to_string(&path).expect("docs/fmu-variables.md exists");
    let first = have.lines().zip(want.lines()).position(|(a, b)| a != b);
    assert!(
        have == want,
        "docs/fmu-variables.md is stale (first differing line {:?}); regenerate it with \
         PATHSNAP_WRITE_DOCS=1 cargo test -p pathsnap-fmus --test variables_doc",
        first.map(|i| i + 1)
    );
}
