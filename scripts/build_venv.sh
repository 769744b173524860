# Sourced by scripts/build_fmus.sh and scripts/wheel.sh: creates the build-tool venv
# (BUILD_VENV, default .venv-build) and installs scripts/build-requirements.txt into it, again
# only when that file changed; puts the venv's bin/ (cargo-zigbuild, zig, maturin) on PATH.
BUILD_VENV="${BUILD_VENV:-.venv-build}"
if [ ! -x "$BUILD_VENV/bin/python" ]; then
    echo "creating the venv $BUILD_VENV"
    "${PYTHON:-python3}" -m venv "$BUILD_VENV"
fi
stamp="$BUILD_VENV/.pathsnap-requirements.sha256"
want="$(sha256sum scripts/build-requirements.txt | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
    echo "installing scripts/build-requirements.txt into $BUILD_VENV"
    "$BUILD_VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r scripts/build-requirements.txt
    echo "$want" >"$stamp"
fi
BUILD_VENV="$(cd "$BUILD_VENV" && pwd)"
export PATH="$BUILD_VENV/bin:$PATH"
