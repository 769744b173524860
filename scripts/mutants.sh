#!/usr/bin/env bash
# Mutation testing of the control law and the robot model with cargo-mutants: every mutant
# (an operator flipped, a return value replaced, a statement deleted) that the tests do not
# catch is either killed by a new test or listed in docs/mutants.md with the reason it is
# equivalent. Not part of scripts/test.sh: a full run builds and tests every mutant of
# control/ and models/, hours on a small machine.
#
#   scripts/mutants.sh                      # control/ and models/, all their tests
#   scripts/mutants.sh control/src/transition.rs control/src/nullspace.rs
#                                           # only the mutants of these files
#
# Extra cargo-mutants options go after `--` (e.g. `-- --jobs 2 --timeout 120`). Results land
# in mutants.out/ (caught.txt, missed.txt, unviable.txt, timeout.txt); the summary line is the
# score. Requires `cargo install cargo-mutants --locked`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "error: cargo-mutants is not installed; run: cargo install cargo-mutants --locked" >&2
    exit 2
fi

files=()
extra=()
while [ $# -gt 0 ]; do
    case "$1" in
        --) shift; extra=("$@"); break ;;
        *)
            if [ ! -f "$1" ]; then
                echo "error: $1: no such file (give source files under control/src or models/src)" >&2
                exit 2
            fi
            files+=(--file "$1"); shift ;;
    esac
done

# The packages' own tests (unit, integration, property) judge each mutant; the workspace's
# end-to-end tests are left out to keep a mutant's test run in seconds.
args=(--package pathsnap-control --package pathsnap-models --test-package pathsnap-control
      --test-package pathsnap-models)
if [ ${#files[@]} -eq 0 ]; then
    files=(--file 'control/src/**/*.rs' --file 'models/src/**/*.rs')
fi
exec cargo mutants "${args[@]}" "${files[@]}" "${extra[@]}"
