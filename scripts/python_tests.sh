#!/usr/bin/env bash
# The Python (fmpy) tests of the FMUs, in tests/python:
#   1. creates the venv if needed and installs tests/python/requirements.txt (pinned) into it,
#      again only when that file changed (a hash is kept in the venv);
#   2. builds libpathsnap_fmus.so, the `pathsnap` binary and the `native_*_run` examples in
#      the dev profile -- the profile `cargo test` uses, so after scripts/test.sh's cargo steps
#      this is a no-op -- and packs the FMUs with `pathsnap fmu`;
#   3. runs pytest.
#
# Environment: VENV (default .venv in the repo root, git-ignored), PYTHON (python3, to create
# the venv), CARGO_TARGET_DIR (respected), PATHSNAP_FMU_OUT (default <target dir>/fmu-tests).
# Extra arguments go to pytest, e.g. `bash scripts/python_tests.sh -k state -s`.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV="${VENV:-.venv}"
PYTHON="${PYTHON:-python3}"
REQUIREMENTS=tests/python/requirements.txt

if [ ! -x "$VENV/bin/python" ]; then
    echo "creating the venv $VENV"
    "$PYTHON" -m venv "$VENV"
fi
stamp="$VENV/.pathsnap-requirements.sha256"
want="$(sha256sum "$REQUIREMENTS" | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
    echo "installing $REQUIREMENTS into $VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQUIREMENTS"
    echo "$want" >"$stamp"
fi

# `cargo test --workspace --no-run` (not `cargo build`): it builds the cdylib, the examples and the binary
# with the same feature resolution as scripts/test.sh's `cargo test`, so nothing is compiled
# twice (a plain `cargo build` resolves dependency features without the dev-dependencies and
# rebuilds most of the tree).
cargo test --workspace --locked --no-run
target_dir="$(cargo metadata --locked --format-version 1 --no-deps |
    "$VENV/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
bin="$target_dir/debug"
out="${PATHSNAP_FMU_OUT:-$target_dir/fmu-tests}"
rm -rf "$out"
"$bin/pathsnap" fmu --out "$out"

PATHSNAP_FMU_DIR="$out" PATHSNAP_NATIVE_RUN="$bin/examples/native_plant_run" \
    PATHSNAP_NATIVE_COSIM="$bin/examples/native_cosim_run" \
    PATHSNAP_NATIVE_CELL="$bin/examples/native_cell_run" \
    PATHSNAP_RECORD_SCENARIO="$bin/examples/record_scenario" \
    PATHSNAP_BIN="$bin/pathsnap" \
    "$VENV/bin/python" -m pytest -p no:cacheprovider tests/python "$@"
