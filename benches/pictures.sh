#!/usr/bin/env bash
# Pictures: cost against the run. Every example run as a user runs it (the whole process,
# wall and CPU seconds from /usr/bin/time): with its default outputs, with `--set
# output.annotate=false` (bare pictures, where the binary has the key), and with `--set
# output.pictures=false` (the data files alone). Prints a Markdown table for
# docs/performance.md.
#
#   cargo build --release && bash benches/pictures.sh [BIN] [REPEATS]
#
# Each figure is the fastest of REPEATS runs (default 3): this machine is shared and noisy.
set -euo pipefail
BIN=$(realpath "${1:-target/release/strata}")
REPEATS=${2:-3}
cd "$(dirname "$0")/.."
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
best() { # best wall and user seconds of REPEATS runs of: strata run FILE ARGS...
    local file=$1; shift
    local wall=999 user=999
    for _ in $(seq "$REPEATS"); do
        /usr/bin/time -f "%e %U" -o "$OUT/time" "$BIN" run "$file" --out "$OUT/run" --force \
            "$@" > /dev/null 2>&1
        read -r w u < "$OUT/time"
        wall=$(echo "$w $wall" | awk '{print ($1 < $2) ? $1 : $2}')
        user=$(echo "$u $user" | awk '{print ($1 < $2) ? $1 : $2}')
    done
    echo "$wall $user"
}
echo "| example | with pictures: wall, CPU (s) | annotate = false: wall, CPU (s) | pictures = false: wall, CPU (s) | ratio of wall times | dynamics.gif | checkpoint.strata |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
annotates=$("$BIN" check examples/fig3a.toml --set output.annotate=false > /dev/null 2>&1 && echo yes || echo no)
for f in examples/*.toml; do
    read -r w1 u1 < <(best "$f")
    gif=$(stat -c %s "$OUT/run/dynamics.gif" 2>/dev/null || echo 0)
    checkpoint=$(stat -c %s "$OUT/run/checkpoint.strata" 2>/dev/null || echo 0)
    if [ "$annotates" = yes ]; then
        read -r wb ub < <(best "$f" --set output.annotate=false)
        bare="$wb, $ub"
    else
        bare="no such key"
    fi
    read -r w0 u0 < <(best "$f" --set output.pictures=false)
    ratio=$(echo "$w1 $w0" | awk '{printf "%.1f", $1 / ($2 > 0.005 ? $2 : 0.005)}')
    kb() { echo "$1" | awk '{ if ($1 == 0) print "none"; else printf "%.0f kB", $1 / 1000 }'; }
    echo "| $(basename "$f" .toml) | $w1, $u1 | $bare | $w0, $u0 | $ratio | $(kb "$gif") | $(kb "$checkpoint") |"
done
