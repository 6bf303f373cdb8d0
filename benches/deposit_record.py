"""How far the continuum's deposit record compresses without loss: the layers of Fig. 6a
on 1600 cells at t = 800 (as a checkpoint holds them, two f64 a layer) encoded by deflate,
by deflate after splitting the numbers into byte planes, and by xz after it; with what the
numbers are like. Prints a Markdown table for docs/performance.md ("What a checkpoint
holds").

    pip install numpy && python3 benches/deposit_record.py
"""
import lzma
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main():
    out = Path(tempfile.mkdtemp()) / "layers.bin"
    subprocess.run(["cargo", "run", "--release", "--quiet", "--example", "deposit_layers", "--",
                    "examples/fig6a.toml", str(out), "--set", "continuum.cells=1600"],
                   cwd=ROOT, check=True)
    pairs = np.fromfile(out, dtype="<f8").reshape(-1, 2)
    thickness, phi1 = pairs[:, 0].copy(), pairs[:, 1].copy()
    n = len(pairs)

    def planes(x):
        return np.ascontiguousarray(x).view(np.uint8).reshape(-1, 8).T.copy().tobytes()

    def timed(encode, data):
        begun = time.perf_counter()
        size = len(encode(data))
        return size / n, time.perf_counter() - begun

    raw = pairs.tobytes()
    shuffled = planes(thickness) + planes(phi1)
    print(f"{n} layers, {len(raw)} bytes")
    print("| encoding | bytes a layer | to encode |")
    print("| --- | --- | --- |")
    print(f"| as held (two `f64`) | {len(raw) / n:.1f} | |")
    for name, encode, data in [
        ("deflate (zlib level 6)", lambda d: zlib.compress(d, 6), raw),
        ("byte planes, then deflate", lambda d: zlib.compress(d, 6), shuffled),
        ("byte planes, then xz", lzma.compress, shuffled),
    ]:
        per_layer, seconds = timed(encode, data)
        print(f"| {name} | {per_layer:.1f} | {seconds:.2f} s |")
    neither = np.mean((phi1 != 0) & (phi1 != 1))
    exact32 = np.mean(thickness.astype(np.float32).astype(np.float64) == thickness)
    print(f"\nthickness from {thickness.min():.3g} to {thickness.max():.3g}, median "
          f"{np.median(thickness):.3g}; {neither:.0%} of phi1 neither 0 nor 1, "
          f"{len(np.unique(phi1))} distinct; {exact32:.0%} of thicknesses exact in f32")


if __name__ == "__main__":
    sys.exit(main())
