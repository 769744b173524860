//! Rebuilds the library when a file of the repository's `scenarios/` (compiled into the cell
//! FMU) is added, removed or changed.
fn main() {
    println!("cargo:rerun-if-changed=../../scenarios");
}
