#!/usr/bin/env bash
# Checkpoint sizes: the checkpoint a run ends with, for every example with its default
# outputs and for Fig. 6a on 1600 cells without pictures, beside the files of its folder
# that a checkpoint could copy (the animation) and the largest data file. Prints a Markdown
# table for docs/performance.md, a column of checkpoint sizes for each binary given.
#
#   cargo build --release && bash benches/checkpoints.sh [BIN ...]
set -euo pipefail
cd "$(dirname "$0")/.."
BINS=()
for b in "${@:-target/release/strata}"; do BINS+=("$(realpath "$b")"); done
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
kb() { awk -v b="$1" 'BEGIN { if (b == 0) print "none"; else printf "%.0f kB", b / 1000 }'; }
size() { stat -c %s "$1" 2>/dev/null || echo 0; }
header="| run | dynamics.gif | largest data file |"
rule="| --- | --- | --- |"
for b in "${BINS[@]}"; do
    header="$header checkpoint.strata ($("$b" --version | awk '{print $2}'), $(basename "$b")) |"
    rule="$rule --- |"
done
echo "$header"
echo "$rule"
row() { # label, then the arguments of strata run
    local label=$1; shift
    local line="" gif=0 data=0 name=""
    for b in "${BINS[@]}"; do
        "$b" run "$@" --out "$OUT/run" --force > /dev/null 2>&1
        line="$line $(kb "$(size "$OUT/run/checkpoint.strata")") |"
        gif=$(size "$OUT/run/dynamics.gif")
        for f in pile.npy deposit.npy; do
            [ -f "$OUT/run/$f" ] && data=$(size "$OUT/run/$f") && name=$f
        done
    done
    echo "| $label | $(kb "$gif") | $name, $(kb "$data") |$line"
}
for f in examples/*.toml; do
    row "$(basename "$f" .toml)" "$f"
done
row "fig6a, 1600 cells, pictures = false" examples/fig6a.toml --set continuum.cells=1600 \
    --set output.pictures=false
