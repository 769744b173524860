#!/usr/bin/env bash
# The Python package's tests (tests/python_pkg) against the built wheel, as a user installs it:
#   1. builds the wheel (scripts/wheel.sh) unless WHEEL names one;
#   2. creates a fresh venv (PKG_VENV, default <target dir>/python-pkg-venv, removed first) and
#      pip-installs tests/python_pkg/requirements.txt (pinned) and the wheel into it;
#   3. runs pytest from a scratch directory, so `import pathsnap` finds the installed package and
#      not the source tree (a test checks that).
# PATHSNAP_BIN (default: the dev build's target/debug/pathsnap, if present) is the command line
# the tests compare against. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"

target_dir="$(cargo metadata --locked --format-version 1 --no-deps |
    "${PYTHON:-python3}" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
if [ -z "${WHEEL:-}" ]; then
    bash scripts/wheel.sh "$target_dir/wheel"
    WHEEL="$(ls "$target_dir"/wheel/pathsnap-*.whl)"
fi
venv="${PKG_VENV:-$target_dir/python-pkg-venv}"
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python_pkg/requirements.txt
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps "$WHEEL"

bin="${PATHSNAP_BIN:-$target_dir/debug/pathsnap}"
[ -x "$bin" ] || bin=""
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cd "$scratch"
PATHSNAP_REPO="$repo" PATHSNAP_BIN="$bin" "$venv/bin/python" -m pytest -p no:cacheprovider \
    --rootdir "$scratch" "$repo/tests/python_pkg" "$@"
