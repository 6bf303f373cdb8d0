#!/usr/bin/env bash
# Every output of strata's commands, hashed, for a change that must leave outputs as they
# were: run it with the binary before the change and after, and compare the two lists.
#
#   cp target/release/strata /tmp/strata-before            # before the change
#   bash benches/snapshot.sh /tmp/strata-before /tmp/snap-before
#   cargo build --release                                    # after it
#   bash benches/snapshot.sh target/release/strata /tmp/snap-after
#   diff /tmp/snap-before.sha /tmp/snap-after.sha
#
# It runs every example with its default outputs, runs with checkpoints, profiles and frame
# PNGs, resumed and extended runs, several files at once, analyze, theory, check of every
# bad run file, two sweeps, the demo and the validation report (about 90 s on 2 cores), and
# writes OUT.sha: a hash a file, summary.json without its clock readings and provenance,
# sweep.csv without its wall_time, the log of the commands without times and progress.
set -uo pipefail
BIN=$(realpath "$1")
OUT=$(realpath -m "$2")
cd "$(dirname "$0")/.."
rm -rf "$OUT"
mkdir -p "$OUT"
S() { echo "+ $*" >> "$OUT/log"; "$BIN" "$@" >> "$OUT/log" 2>&1; echo "rc $?" >> "$OUT/log"; }
for f in examples/*.toml; do S run "$f" --out "$OUT/run/$(basename "$f" .toml)"; done
S run examples/fig3a.toml --out "$OUT/run/fig3a-every" --set output.checkpoint_every=500 \
    --set output.frame_pngs=true --set output.frames_every=200
S run examples/fig6a.toml --out "$OUT/run/fig6a-every" --set output.checkpoint_every=100 \
    --set output.profile_every=50 --set output.frame_pngs=true --set stop.time=600
S run examples/fig6a.toml --out "$OUT/run/fig6a-nopic" --set output.pictures=false
S run examples/fig3a.toml --out "$OUT/run/fig3a-nopic" --set output.pictures=false
cp -r "$OUT/run/fig3a" "$OUT/run/fig3a-ext"
S resume "$OUT/run/fig3a-ext" --set stop.max_height=1100
cp -r "$OUT/run/fig6a-every" "$OUT/run/fig6a-ext"
S resume "$OUT/run/fig6a-ext" --set stop.time=900
cp -r "$OUT/run/fig6b" "$OUT/run/fig6b-ext"
S resume "$OUT/run/fig6b-ext" --set stop.time=3000
S run examples/fig3a.toml examples/fig6b.toml examples/ternary.toml --out "$OUT/several"
for n in fig3a fig6a ternary; do S analyze "$OUT/run/$n" --json; done
S analyze "$OUT/run/fig3a/pile.npy" --json
for f in examples/fig6a.toml examples/fig3a.toml; do S theory "$f"; done
S theory --experiment
for f in examples/fig6b.toml tests/inputs/bad/*.toml; do S check "$f"; done
S sweep examples/sweeps/lattice-noise.toml --out "$OUT/sweep-noise"
S sweep examples/sweeps/continuum-thin-phase.toml --out "$OUT/sweep-thin"
S demo --out "$OUT/demo"
S validate --out "$OUT/validate"
cd "$OUT"
find . -type f | sort | while read -r f; do
    case "$f" in
        */summary.json)
            python3 - "$f" <<'PY'
import hashlib, json, sys
CLOCKS = {"wall_time", "simulation_time", "date", "command", "commit", "source_modified"}
def strip(d):
    if isinstance(d, dict):
        return {k: strip(v) for k, v in d.items() if k not in CLOCKS}
    if isinstance(d, list):
        return [strip(x) for x in d]
    return d
text = json.dumps(strip(json.load(open(sys.argv[1]))), sort_keys=True)
print(hashlib.sha256(text.encode()).hexdigest(), sys.argv[1])
PY
            ;;
        ./log)
            grep -v -E "% after|finished the run in|points, " log \
                | sed -E "s|$OUT|OUT|g; s/[0-9]+(\.[0-9]+)? ?(s|ms|µs)\b/T/g" \
                | sha256sum | sed "s|-|./log|"
            ;;
        */sweep.csv)
            python3 -c "
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
k = rows[0].index('wall_time')
print('\n'.join(','.join(c for i, c in enumerate(r) if i != k) for r in rows))" "$f" \
                | sha256sum | sed "s|-|$f|"
            ;;
        *) sha256sum "$f" ;;
    esac
done > "$OUT.sha"
echo "$OUT.sha: $(wc -l < "$OUT.sha") files"
