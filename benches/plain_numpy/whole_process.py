"""The continuum speed target as whole processes (docs/performance.md): `strata run
benches/continuum-fig6a.toml` (every output file written) against the NumPy baseline
continuum.py, with either deposit record, run alternately so that all see the same
machine load. Prints the medians and the ratios; checks first that both NumPy records
reproduce the Rust run's profile exactly.

    cargo build --release
    python3 benches/plain_numpy/whole_process.py [--strata target/release/strata] [--runs 7]

Run from the repository root.
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strata", default="target/release/strata")
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    out = tempfile.mkdtemp()
    strata = [args.strata, "run", "benches/continuum-fig6a.toml", "--out", out, "--force"]
    numpy = [sys.executable, "benches/plain_numpy/continuum.py", "--record"]
    commands = {
        "strata run": strata,
        "NumPy, layers": numpy + ["layers"],
        "NumPy, raster": numpy + ["raster"],
    }
    subprocess.run(strata, check=True, capture_output=True)
    for record in ["layers", "raster"]:
        check = subprocess.run(numpy + [record, "--compare", f"{out}/profile.csv"],
                               check=True, capture_output=True, text=True).stdout
        differences = [line for line in check.splitlines() if line.startswith("max |")]
        if len(differences) != 4 or not all(line.split(": ")[1].startswith("0.000e+00")
                                            for line in differences):
            sys.exit(f"NumPy ({record}) does not reproduce the Rust run:\n{check}")
    times = {name: [] for name in commands}
    for _ in range(args.runs):
        for name, command in commands.items():
            start = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            times[name].append(time.perf_counter() - start)
    medians = {name: statistics.median(t) for name, t in times.items()}
    for name, t in times.items():
        print(f"{name:14} median {medians[name]:7.3f} s  (runs: "
              + " ".join(f"{x:.3f}" for x in t) + ")")
    for name in ["NumPy, layers", "NumPy, raster"]:
        print(f"ratio {name} / strata run: {medians[name] / medians['strata run']:.1f}")


if __name__ == "__main__":
    main()
