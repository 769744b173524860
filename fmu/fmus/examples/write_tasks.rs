//! Writes the controller FMU's bundled tasks file `fmu/fmus/resources/tasks_drilling.json`
//! from the reference drilling cell table (`pathsnap_fmus::tasks::HOLES`), or to the path
//! given as the first argument. A unit test checks the committed file against the code.
//!
//! `cargo run -p pathsnap-fmus --example write_tasks [-- OUT.json]`

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = match std::env::args_os().nth(1) {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("resources")
            .join(pathsnap_fmus::tasks::BUNDLED_TASKS_FILE),
    };
    std::fs::write(&out, pathsnap_fmus::tasks::drilling_tasks_json())?;
    println!("wrote {}", out.display());
    Ok(())
}
