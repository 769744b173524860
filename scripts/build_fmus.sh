#!/usr/bin/env bash
# Builds the FMUs as they are shipped: libpathsnap_fmus.so (and, unless PATHSNAP_BIN names a
# pathsnap binary to pack with, the pathsnap binary) in the `fmu` profile (release, no debug
# info, stripped), linked against an old glibc with cargo-zigbuild and zig (from PyPI, pinned in
# scripts/build-requirements.txt, installed into .venv-build), so that they load on
# RHEL/CentOS 7+, Ubuntu 18.04+ and every distribution since; then packs the three FMUs and
# checks them (scripts/check_fmus.sh: each .fmu at most 5 MB, no GLIBC symbol version above the
# baseline). scripts/wheel.sh builds the same library as part of the wheel.
#
# Usage: bash scripts/build_fmus.sh [OUT_DIR]   (default dist/fmu)
# Environment: PATHSNAP_GLIBC (baseline, default 2.17), BUILD_VENV (default .venv-build),
# PYTHON (python3, to create the venv), CARGO_TARGET_DIR (respected), PATHSNAP_BIN.
set -euo pipefail
cd "$(dirname "$0")/.."

OUT="${1:-dist/fmu}"
GLIBC="${PATHSNAP_GLIBC:-2.17}"
TRIPLE=x86_64-unknown-linux-gnu

source scripts/build_venv.sh

packages=(-p pathsnap-fmus)
[ -n "${PATHSNAP_BIN:-}" ] || packages+=(-p pathsnap)
started=$(date +%s)
cargo zigbuild --locked --profile fmu --target "$TRIPLE.$GLIBC" "${packages[@]}"
echo "build: $(($(date +%s) - started)) s"

target_dir="$(cargo metadata --locked --format-version 1 --no-deps |
    "$BUILD_VENV/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
bin="$target_dir/$TRIPLE/fmu"
lib="$bin/libpathsnap_fmus.so"
packer="${PATHSNAP_BIN:-$bin/pathsnap}"
checked=("$lib")
[ -n "${PATHSNAP_BIN:-}" ] || checked+=("$bin/pathsnap")
rm -rf "$OUT"
"$packer" fmu --out "$OUT" --lib "$lib"
bash scripts/check_fmus.sh "$OUT" "${checked[@]}"
