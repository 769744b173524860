#!/usr/bin/env bash
# Fails when a document a user reads points outside the repository: the Markdown docs, the
# scenarios, the examples, the scripts, the Python package, the help and error texts and doc
# comments of the Rust code (a clone of the repository has none of these files). The thesis's
# equations are cited by number; how pathsnap reads them is in docs/thesis.md.
set -euo pipefail
cd "$(dirname "$0")/.."

pattern='shared/|design\.md|ERRATA|drilling_cell\.md|iiwa14\.md|pritzi-2022|/work/'
self=scripts/check_docs.sh

mapfile -t files < <(git ls-files --cached --others --exclude-standard |
    grep -v -x "$self" | grep -v -E '\.(png|mcap|fmu|whl|so)$')
hits=$(grep -n -I -E "$pattern" -- "${files[@]}" 2>/dev/null || true)
if [ -n "$hits" ]; then
    echo "error: these lines refer to files outside the repository (describe the fact in docs/ instead):"
    echo "$hits"
    exit 1
fi
echo "docs: ${#files[@]} files refer only to the repository"
