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
# Everything after `--` goes to cargo-mutants as it is, including its own `--` before the
# arguments of `cargo test`. On a small machine, mutate in place (the tree's built target is
# reused instead of a copy built from scratch; do not edit the tree meanwhile) and judge the
# mutants by the fast tests:
#
#   scripts/mutants.sh control/src/observer.rs -- --in-place --timeout 60 -- --lib --test equations
#
# A fast first pass misses mutants that a slower test would catch. Judge what it missed again
# by every test of the packages, and count a mutant as caught if either pass catches it:
#
#   scripts/mutants.sh control/src/boundary.rs -- --in-place --output fast -- --lib --test equations
#   scripts/mutants.sh --recheck fast/mutants.out/missed.txt -- --in-place --output full
#
# Results land in mutants.out/ (caught.txt, missed.txt, unviable.txt, timeout.txt); the last
# line of the output is the score. Requires `cargo install cargo-mutants --locked`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "error: cargo-mutants is not installed; run: cargo install cargo-mutants --locked" >&2
    exit 2
fi

files=()
extra=()
recheck=()
while [ $# -gt 0 ]; do
    case "$1" in
        --) shift; extra=("$@"); break ;;
        --recheck)
            list="${2:-}"
            if [ ! -s "$list" ]; then
                echo "error: --recheck ${list:-(missing)}: give a non-empty missed.txt of an earlier run" >&2
                exit 2
            fi
            # Exactly these mutants: each line `file:line:col: description` as an anchored regex.
            re="$(python3 -c 'import re, sys; print("|".join("^" + re.escape(l.strip()) + "$" for l in open(sys.argv[1]) if l.strip()))' "$list")"
            recheck=(--re "$re")
            for f in $(cut -d: -f1 "$list" | sort -u); do files+=(--file "$f"); done
            shift 2 ;;
        *)
            if [ ! -f "$1" ]; then
                echo "error: $1: no such file (give source files under control/src or models/src)" >&2
                exit 2
            fi
            files+=(--file "$1"); shift ;;
    esac
done

# Mutants of the given files (all of control/ and models/ without files), judged by the tests
# of the packages they belong to; the workspace's end-to-end tests are left out to keep a
# mutant's test run short.
packages=()
if [ ${#files[@]} -eq 0 ]; then
    files=(--file 'control/src/**/*.rs' --file 'models/src/**/*.rs')
    packages=(pathsnap-control pathsnap-models)
else
    for ((i = 1; i < ${#files[@]}; i += 2)); do
        case "${files[$i]}" in
            control/src/*) packages+=(pathsnap-control) ;;
            models/src/*) packages+=(pathsnap-models) ;;
            *) echo "error: ${files[$i]}: not under control/src or models/src" >&2; exit 2 ;;
        esac
    done
fi
args=()
for p in $(printf '%s\n' "${packages[@]}" | sort -u); do
    args+=(--package "$p" --test-package "$p")
done
exec cargo mutants "${args[@]}" "${files[@]}" "${recheck[@]}" "${extra[@]}"
