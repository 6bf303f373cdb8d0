#!/usr/bin/env bash
# The pictures of the README, from the examples with their default outputs (the animation
# every 40 steps): one picture of each model, annotated as `strata run` draws them.
#
#   cargo build --release && bash docs/images/make.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=target/release/strata
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for name in fig3a fig3b ternary; do
    "$BIN" run "examples/$name.toml" --out "$OUT/$name" > /dev/null
    cp "$OUT/$name/pile.png" "docs/images/$name.png"
done
for name in fig6a fig6b; do
    "$BIN" run "examples/$name.toml" --out "$OUT/$name" > /dev/null
    cp "$OUT/$name/deposit.png" "docs/images/$name.png"
done
"$BIN" run examples/fig3a.toml --out "$OUT/dynamics" --set output.frames_every=40 > /dev/null
cp "$OUT/dynamics/dynamics.gif" docs/images/fig3a-dynamics.gif
