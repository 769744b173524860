#!/usr/bin/env bash
# Builds the Python package: a manylinux2014 (glibc 2.17), abi3 (CPython >= 3.9) wheel
# dist/pathsnap-<version>-cp39-abi3-manylinux_2_17_x86_64.whl carrying the native module
# (python/src, built by maturin with zig in the `fmu` profile), the three FMUs
# (scripts/build_fmus.sh) and the repository's scenarios.
#
# Usage: bash scripts/wheel.sh [DIST_DIR]   (default dist)
# Environment: as scripts/build_fmus.sh (BUILD_VENV, PYTHON, CARGO_TARGET_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."

DIST="${1:-dist}"
source scripts/build_venv.sh

fmus="$(mktemp -d)"
trap 'rm -rf "$fmus"' EXIT
bash scripts/build_fmus.sh "$fmus"

pkg=python/pathsnap
rm -rf "$pkg/fmus" "$pkg/scenarios"
mkdir -p "$pkg/fmus" "$pkg/scenarios/sweep"
cp "$fmus"/*.fmu "$pkg/fmus/"
# The scenarios as the cell FMU bundles them (scenarios/ and the sweep scenario).
(cd scenarios && find . -type f \( -name '*.rhai' -o -name '*.json' -o -name '*.md' \) -print0 |
    xargs -0 cp --parents -t "../$pkg/scenarios")
cp fmu/fmus/scenarios/snap_in_release.rhai "$pkg/scenarios/sweep/"

mkdir -p "$DIST"
rm -f "$DIST"/pathsnap-*.whl
started=$(date +%s)
maturin build --locked -m python/Cargo.toml --zig --compatibility manylinux2014 \
    --target x86_64-unknown-linux-gnu --interpreter "$BUILD_VENV/bin/python" --out "$DIST"
echo "wheel: $(ls "$DIST"/pathsnap-*.whl) ($(stat -c %s "$DIST"/pathsnap-*.whl) bytes; maturin $(($(date +%s) - started)) s)"
