#!/usr/bin/env bash
# Checks FMUs as shipped: each DIR/*.fmu is at most PATHSNAP_FMU_MAX_BYTES (default 5 MB) and
# every given ELF file (the FMU library, binaries) needs no GLIBC symbol version above the
# baseline PATHSNAP_GLIBC (default 2.17), by `objdump -T`.
# Usage: bash scripts/check_fmus.sh DIR ELF...
set -euo pipefail
dir="$1"
shift
GLIBC="${PATHSNAP_GLIBC:-2.17}"
MAX_BYTES="${PATHSNAP_FMU_MAX_BYTES:-5000000}"
fail=0
n=0
for fmu in "$dir"/*.fmu; do
    n=$((n + 1))
    bytes=$(stat -c %s "$fmu")
    if [ "$bytes" -gt "$MAX_BYTES" ]; then
        echo "error: $fmu is $bytes bytes (at most $MAX_BYTES)"
        fail=1
    else
        echo "$fmu: $bytes bytes (limit $MAX_BYTES)"
    fi
done
if [ "$n" -ne 3 ]; then
    echo "error: expected 3 FMUs in $dir, found $n"
    fail=1
fi
for f in "$@"; do
    need=$(objdump -T "$f" | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -V | tail -1)
    if [ -z "$need" ] || [ "$(printf '%s\n%s\n' "$need" "$GLIBC" | sort -V | tail -1)" != "$GLIBC" ]; then
        echo "error: $f needs glibc ${need:-?} (baseline $GLIBC)"
        fail=1
    else
        echo "$f: $(stat -c %s "$f") bytes, needs glibc $need (baseline $GLIBC)"
    fi
done
exit $fail
