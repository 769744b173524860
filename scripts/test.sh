#!/usr/bin/env bash
# The project's whole test suite: formatting, lints, every Rust test (unit, property,
# closed-loop, end-to-end) and, where present, the Python tests in their own venv.
# This is the README's test command; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "docs refer only to the repository"
bash scripts/check_docs.sh

step "no import circles between the modules of a crate"
python3 scripts/check_module_cycles.py

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, warnings are errors)"
cargo clippy --workspace --all-targets --locked --features pathsnap-python/python -- -D warnings

step "cargo doc (every crate's documentation builds; warnings, e.g. broken links, are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "cargo test (workspace)"
cargo test --workspace --locked

step "Python tests of the FMUs (fmpy, venv)"
bash scripts/python_tests.sh

step "FMUs as shipped (size, glibc baseline) and the Python package in a fresh venv"
# scripts/wheel.sh builds the FMU library for glibc 2.17 (scripts/build_fmus.sh checks each
# .fmu's size and the library's highest GLIBC symbol version) and the wheel; the tests then
# install it into a new venv. The FMUs are packed with the test build's pathsnap.
PATHSNAP_BIN="$(cargo metadata --locked --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')/debug/pathsnap" \
    bash scripts/python_pkg_tests.sh

step "all tests passed"
