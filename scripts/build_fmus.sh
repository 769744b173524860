#!/usr/bin/env bash
# Builds the FMUs as they are shipped: libpathsnap_fmus.so and the pathsnap binary in the `fmu`
# profile (release, no debug info, stripped), linked against an old glibc with cargo-zigbuild
# and zig (from PyPI, pinned in scripts/build-requirements.txt, installed into .venv-build), so
# that they load on Ubuntu 18.04+, RHEL/CentOS 7+ and every distribution since; then packs the
# three FMUs and checks them:
#   * each .fmu is at most PATHSNAP_FMU_MAX_BYTES (default 5 MB) with its bundled scenarios;
#   * the highest GLIBC symbol version the library needs (objdump -T) is at most the baseline.
#
# Usage: bash scripts/build_fmus.sh [OUT_DIR]   (default dist/fmu)
# Environment: PATHSNAP_GLIBC (baseline, default 2.17), BUILD_VENV (default .venv-build),
# PYTHON (python3, to create the venv), CARGO_TARGET_DIR (respected), PATHSNAP_BIN (a pathsnap
# binary to pack the FMUs with, e.g. the test build's; default: build one here too, also for
# the glibc baseline).
set -euo pipefail
cd "$(dirname "$0")/.."

OUT="${1:-dist/fmu}"
GLIBC="${PATHSNAP_GLIBC:-2.17}"
MAX_BYTES="${PATHSNAP_FMU_MAX_BYTES:-5000000}"
TRIPLE=x86_64-unknown-linux-gnu

source scripts/build_venv.sh

packages=(-p pathsnap-fmus)
[ -n "${PATHSNAP_BIN:-}" ] || packages+=(-p pathsnap)
started=$(date +%s)
cargo zigbuild --locked --profile fmu --target "$TRIPLE.$GLIBC" "${packages[@]}"
built=$(date +%s)

target_dir="$(cargo metadata --locked --format-version 1 --no-deps |
    "$BUILD_VENV/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
bin="$target_dir/$TRIPLE/fmu"
lib="$bin/libpathsnap_fmus.so"
packer="${PATHSNAP_BIN:-$bin/pathsnap}"
checked=("$lib")
[ -n "${PATHSNAP_BIN:-}" ] || checked+=("$bin/pathsnap")
rm -rf "$OUT"
"$packer" fmu --out "$OUT" --lib "$lib"

fail=0
lib_bytes=$(stat -c %s "$lib")
for fmu in "$OUT"/*.fmu; do
    bytes=$(stat -c %s "$fmu")
    if [ "$bytes" -gt "$MAX_BYTES" ]; then
        echo "error: $fmu is $bytes bytes (at most $MAX_BYTES)"
        fail=1
    else
        echo "$fmu: $bytes bytes (limit $MAX_BYTES)"
    fi
done
for f in "${checked[@]}"; do
    need=$(objdump -T "$f" | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -V | tail -1)
    if [ "$(printf '%s\n%s\n' "$need" "$GLIBC" | sort -V | tail -1)" != "$GLIBC" ]; then
        echo "error: $f needs glibc $need (baseline $GLIBC)"
        fail=1
    else
        echo "$f: needs glibc $need (baseline $GLIBC)"
    fi
done
echo "library: $lib_bytes bytes; build $((built - started)) s"
exit $fail
