#!/usr/bin/env bash
# Builds the Python package: a manylinux2014 (glibc 2.17), abi3 (CPython >= 3.9) wheel
# DIST_DIR/pathsnap-<version>-cp39-abi3-manylinux_2_17_x86_64.whl carrying the native module
# (python/src, built by maturin with zig in the `fmu` profile), the three FMUs and the
# repository's scenarios.
#
# One release build serves both: the module depends on pathsnap-fmus, whose cdylib
# (libpathsnap_fmus.so, the FMUs' binary) cargo links in the same build, with the same zig and
# glibc 2.17. The script packs the FMUs from it, checks them (scripts/check_fmus.sh: size, glibc
# baseline of the library and the module) and lets maturin package again (no recompilation).
#
# Usage: bash scripts/wheel.sh [DIST_DIR]   (default dist)
# Environment: PATHSNAP_BIN (the pathsnap binary that packs the FMUs; default: built here with
# scripts/build_fmus.sh), BUILD_VENV, PYTHON, CARGO_TARGET_DIR (respected).
set -euo pipefail
cd "$(dirname "$0")/.."

DIST="${1:-dist}"
TRIPLE=x86_64-unknown-linux-gnu
source scripts/build_venv.sh

pkg=python/pathsnap
rm -rf "$pkg/fmus" "$pkg/scenarios"
mkdir -p "$pkg/fmus" "$pkg/scenarios/sweep"
# The scenarios as the cell FMU bundles them (scenarios/ and the sweep scenario).
(cd scenarios && find . -type f \( -name '*.rhai' -o -name '*.json' -o -name '*.md' \) -print0 |
    xargs -0 cp --parents -t "../$pkg/scenarios")
cp fmu/fmus/scenarios/snap_in_release.rhai "$pkg/scenarios/sweep/"

build() {
    maturin build --locked -m python/Cargo.toml --zig --compatibility manylinux2014 \
        --target "$TRIPLE" --interpreter "$BUILD_VENV/bin/python" --out "$1"
}
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
started=$(date +%s)
build "$scratch/first"
echo "maturin build: $(($(date +%s) - started)) s"

target_dir="$(cargo metadata --locked --format-version 1 --no-deps |
    "$BUILD_VENV/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
out="$target_dir/$TRIPLE/fmu"
lib="$out/deps/libpathsnap_fmus.so"
module="$out/lib_pathsnap.so"
if [ -n "${PATHSNAP_BIN:-}" ]; then
    "$PATHSNAP_BIN" fmu --out "$pkg/fmus" --lib "$lib"
    bash scripts/check_fmus.sh "$pkg/fmus" "$lib" "$module"
else
    bash scripts/build_fmus.sh "$scratch/fmus"
    cp "$scratch"/fmus/*.fmu "$pkg/fmus/"
fi

mkdir -p "$DIST"
rm -f "$DIST"/pathsnap-*.whl
build "$DIST"
echo "wheel: $(ls "$DIST"/pathsnap-*.whl) ($(stat -c %s "$DIST"/pathsnap-*.whl) bytes; $(($(date +%s) - started)) s in all)"
