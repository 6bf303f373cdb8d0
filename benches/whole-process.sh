#!/usr/bin/env bash
# The lattice speed target as a whole process (docs/performance.md): `strata run` on
# benches/lattice-2000.toml (6.9 million grains, all output files written) against the plain
# C baseline benches/plain_c/lattice.c (gcc -O2, which also writes its pile.npy), run
# alternately so both see the same machine load. Prints every time, the medians and the
# ratio. Usage: bash benches/whole-process.sh [repetitions, default 7]
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
reps="${1:-7}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

cargo build --release --quiet --manifest-path "$root/Cargo.toml"
gcc -O2 -o "$tmp/lattice" "$here/plain_c/lattice.c"

expected="steps=3694 static_small=36881 static_large=36592 rolling_small=59 rolling_large=348"
got="$("$tmp/lattice" 200 900 "$tmp/x.npy")"
if [ "$got" != "$expected" ]; then
    echo "plain C baseline fails the reference vector: $got" >&2
    exit 1
fi

seconds() { # command... -> wall seconds
    local start end
    start=$(date +%s.%N)
    "$@" > /dev/null
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" 'BEGIN { printf "%.4f\n", b - a }'
}

: > "$tmp/strata"
: > "$tmp/c"
for _ in $(seq "$reps"); do
    seconds "$root/target/release/strata" run "$here/lattice-2000.toml" --out "$tmp/run" --force >> "$tmp/strata"
    seconds "$tmp/lattice" 2000 9000 "$tmp/y.npy" >> "$tmp/c"
done
cmp "$tmp/y.npy" "$tmp/run/pile.npy" && echo "pile.npy identical to the plain C pile"

median() { sort -g "$1" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
ms=$(median "$tmp/strata")
mc=$(median "$tmp/c")
echo "strata run (whole process): $(tr '\n' ' ' < "$tmp/strata")"
echo "plain C    (whole process): $(tr '\n' ' ' < "$tmp/c")"
awk -v s="$ms" -v c="$mc" 'BEGIN { printf "median: strata %.3f s, plain C %.3f s, ratio %.1f\n", s, c, c / s }'
