#!/usr/bin/env bash
# Build and time the plain C baseline of the lattice model (lattice.c).
# Used for docs/performance.md; not part of the Cargo build or the tests.
#
# 1. builds lattice.c with `gcc -O2` into a temporary directory,
# 2. runs the reference vector (L=200, max_height=900) and checks its line,
# 3. times `lattice 2000 9000` as a whole process, 3 times.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

gcc -O2 -o "$tmp/lattice" "$here/lattice.c"

expected="steps=3694 static_small=36881 static_large=36592 rolling_small=59 rolling_large=348"
got="$("$tmp/lattice" 200 900 "$tmp/x.npy")"
echo "reference: $got"
if [ "$got" != "$expected" ]; then
    echo "MISMATCH, expected: $expected" >&2
    exit 1
fi
echo "reference vector OK"

big_expected="steps=344109 static_small=3440978 static_large=3440824 rolling_small=112 rolling_large=266"
for run in 1 2 3; do
    if [ -x /usr/bin/time ]; then
        # /usr/bin/time writes the elapsed seconds to stderr; capture it alone.
        out="$(/usr/bin/time -f %e -o "$tmp/time" "$tmp/lattice" 2000 9000 "$tmp/y.npy")"
        t="$(cat "$tmp/time")"
    else
        TIMEFORMAT=%R
        { t="$( { time "$tmp/lattice" 2000 9000 "$tmp/y.npy" > "$tmp/out"; } 2>&1 )"; }
        out="$(cat "$tmp/out")"
    fi
    if [ "$out" != "$big_expected" ]; then
        echo "run $run: $out" >&2
        echo "MISMATCH, expected: $big_expected" >&2
        exit 1
    fi
    echo "run $run: lattice 2000 9000: ${t} s wall"
done
echo "last: $out"
