//! Rebuilds the library when a file of `scenarios/` (compiled into the cell FMU) changes.
fn main() {
    println!("cargo:rerun-if-changed=../../scenarios");
}
