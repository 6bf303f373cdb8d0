#!/usr/bin/env bash
# Seed inputs for the fuzz targets, from the repository's own files: run with `bash seed.sh`
# from fuzz/ (it builds strata in release mode for the two .npy seeds).
set -euo pipefail
cd "$(dirname "$0")"
root=..
mkdir -p corpus/run_file corpus/sweep_file corpus/analyze_npy corpus/models corpus/checkpoint \
    corpus/table corpus/summary
cp "$root"/examples/*.toml "$root"/tests/inputs/bad/*.toml "$root"/tests/inputs/too-big/*.toml corpus/run_file/
cp "$root"/examples/sweeps/*.toml "$root"/tests/inputs/bad-sweeps/*.toml corpus/sweep_file/
(cd "$root" && cargo build --release --quiet)
tmp=$(mktemp -d)
"$root"/target/release/strata run "$root"/examples/fig3b.toml --out "$tmp/l" \
    --set stop.steps=200 --set output.pictures=false > /dev/null
"$root"/target/release/strata run "$root"/examples/fig6a.toml --out "$tmp/c" \
    --set continuum.cells=40 --set stop.time=20 --set output.pictures=false > /dev/null
cp "$tmp/l/pile.npy" corpus/analyze_npy/pile.npy
cp "$tmp/c/deposit.npy" corpus/analyze_npy/deposit.npy
# Checkpoints whole, and their middles (without magic, format and checksum), which the
# target seals.
for m in l c; do
    cp "$tmp/$m/checkpoint.strata" "corpus/checkpoint/$m.strata"
    python3 -c "import sys; d = open(sys.argv[1], 'rb').read(); sys.stdout.buffer.write(d[12:-4])" \
        "$tmp/$m/checkpoint.strata" > "corpus/checkpoint/$m.middle"
done
# The runs' tables and summaries.
for m in l c; do
    cp "$tmp/$m/series.csv" "corpus/table/$m-series.csv"
    cp "$tmp/$m/summary.json" "corpus/summary/$m.json"
done
cp "$tmp/c/profile.csv" corpus/table/c-profile.csv
rm -rf "$tmp"
# The models target reads numbers from any bytes (up to 18 a number): zeros, a ramp, and
# bytes that read as small values.
head -c 640 /dev/zero > corpus/models/zeros
python3 -c "import sys; sys.stdout.buffer.write(bytes(range(256)) * 2 + bytes([5] * 128))" > corpus/models/ramp
python3 -c "import sys; sys.stdout.buffer.write(bytes([5, 5, 5] + [5, 4, 0, 0, 0, 0, 0, 0, 0] * 70))" > corpus/models/small-values
