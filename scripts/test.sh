#!/usr/bin/env bash
# The project's whole test suite: formatting, lints, every Rust test (unit, property,
# closed-loop, end-to-end) and, where present, the Python tests in their own venv.
# This is the README's test command; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "docs refer only to the repository"
bash scripts/check_docs.sh

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, warnings are errors)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "cargo test (workspace)"
cargo test --workspace --locked

step "Python tests of the FMUs (fmpy, venv)"
bash scripts/python_tests.sh

step "all tests passed"
