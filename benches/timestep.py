#!/usr/bin/env python3
"""The continuum statistics against the time step (docs/numerics.md, "The time step").

Runs every continuum case through `strata run` at each grid and Courant number asked
for, reads each run's summary.json, and prints one markdown table per case: the kink's
period (the front's swing for the swinging silo, and where no kink climbs), the wavelength, the layer pairs, phi1 by
tenth of the slope, the verdict and the band. Below each table, the small-step limit:
the mean over the limit runs (courant 0.05625, 0.028, 0.014 on 400 and 800 cells), a
Richardson estimate of first order from the two smallest steps of each grid, and each
default run's deviation from the limit against the tolerances (period 3%, wavelength
10%, pairs 15%, phi1 0.03), and from the smallest step run on its own grid (the time
step's share alone, where the grid's own limit differs from that of 400 and 800 cells).
`--save` keeps the runs' numbers in a JSON file, and `--load` prints the tables from one
without running again (to hold other Courant numbers against the limit).

    python3 benches/timestep.py [--strata BINARY] [--jobs N] [--cases fig6a,...]
        [--courants 0.9,...] [--cells 200,...] [--default C,...]
        [--save FILE.json | --load FILE.json]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWINGING = ["continuum.theta11=0.7", "continuum.theta21=0.3", "continuum.theta22=0.5",
            "continuum.g12=0.1", "continuum.g21=0.1", "stop.time=3000"]
CASES = {
    "fig6a": ("fig6a.toml", []),
    "fig6b": ("fig6b.toml", []),
    "swinging": ("continuum-thin-segregated.toml", SWINGING),
    "thin-segregated": ("continuum-thin-segregated.toml", []),
    "thin-stratified": ("continuum-thin-stratified.toml", []),
}
LIMIT_COURANTS = [0.05625, 0.028, 0.014]
LIMIT_CELLS = [400, 800]


def run(binary, case, cells, courant):
    example, sets = CASES[case]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        cmd = [binary, "run", os.path.join(ROOT, "examples", example), "--out", out,
               "--set", f"continuum.cells={cells}", "--set", f"continuum.courant={courant}",
               "--set", "output.pictures=false"]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    kink = s["analysis"].get("kink") or {}
    period = kink.get("period")
    if case == "swinging" or period is None:
        period = (s.get("front") or {}).get("period")
    return {
        "period": period,
        "wavelength": s.get("wavelength"),
        "pairs": s.get("layer_pairs"),
        "phi1": s.get("phi1_by_tenth"),
        "verdict": s.get("verdict"),
        "band": s.get("layered_band"),
        "steps": s.get("steps"),
        "imbalance": s["conservation"]["relative_imbalance"],
        "time": s.get("simulation_time"),
    }


def fmt(x, digits=2):
    return "-" if x is None else f"{x:.{digits}f}"


def band(b):
    return "-" if not b else f"{b['from']:.1f}-{b['to']:.1f}"


def mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strata", default=os.path.join(ROOT, "target", "release", "strata"))
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--courants", default="0.9,0.45,0.225,0.1125")
    ap.add_argument("--cells", default="200,400,800,1600")
    ap.add_argument("--default", default=None,
                    help="Courant numbers held against the limit (the default first)")
    ap.add_argument("--save", help="write the runs' numbers to this JSON file")
    ap.add_argument("--load", help="read the runs' numbers from this JSON file, run nothing")
    args = ap.parse_args()
    defaults = [float(c) for c in args.default.split(",")] if args.default else []
    cases = args.cases.split(",")
    courants = [float(c) for c in args.courants.split(",")]
    cells = [int(n) for n in args.cells.split(",")]
    jobs = set()
    for case in cases:
        for n in cells:
            for c in courants:
                jobs.add((case, n, c))
        for n in LIMIT_CELLS:
            for c in LIMIT_COURANTS:
                jobs.add((case, n, c))
    jobs = sorted(jobs, key=lambda j: -(j[1] ** 2) / j[2])  # longest first
    if args.load:
        with open(args.load) as f:
            results = {(r["case"], r["cells"], r["courant"]): r for r in json.load(f)}
    else:
        with ThreadPoolExecutor(args.jobs) as pool:
            results = dict(zip(jobs, pool.map(lambda j: run(args.strata, *j), jobs)))
    if args.save:
        with open(args.save, "w") as f:
            json.dump([dict(r, case=k, cells=n, courant=c)
                       for (k, n, c), r in sorted(results.items())], f, indent=1)
    for case in cases:
        print(f"\n### {case}\n")
        print("| cells | courant | steps | period | wavelength | pairs | verdict | band | phi1 by tenth | imbalance |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        keys = sorted({(n, c) for (k, n, c) in results if k == case}, key=lambda x: (x[0], -x[1]))
        for n, c in keys:
            r = results[(case, n, c)]
            phi = " ".join(fmt(p) for p in r["phi1"] or [])
            print(f"| {n} | {c} | {r['steps']} | {fmt(r['period'], 1)} | {fmt(r['wavelength'])} | "
                  f"{fmt(r['pairs'], 1)} | {r['verdict']} | {band(r['band'])} | {phi} | {r['imbalance']:.0e} |")
        lim = [results[(case, n, c)] for n in LIMIT_CELLS for c in LIMIT_COURANTS]
        limit = {q: mean([r[q] for r in lim]) for q in ("period", "wavelength", "pairs")}
        phi_lim = [mean([r["phi1"][i] for r in lim if r["phi1"]]) for i in range(10)] \
            if all(r["phi1"] for r in lim) else None
        rich = []
        for n in LIMIT_CELLS:
            a, b = results[(case, n, LIMIT_COURANTS[1])], results[(case, n, LIMIT_COURANTS[2])]
            if a["period"] is not None and b["period"] is not None:
                # first order: P(c) = P0 + k c, from c and c / 2
                p0 = 2 * b["period"] - a["period"]
                rich.append(f"{n} cells: {p0:.1f} (error estimate {abs(b['period'] - p0):.1f})")
        print(f"\nlimit (mean of courant {LIMIT_COURANTS} on {LIMIT_CELLS} cells): period "
              f"{fmt(limit['period'], 1)}, wavelength {fmt(limit['wavelength'])}, pairs "
              f"{fmt(limit['pairs'], 1)}; verdicts {sorted({r['verdict'] for r in lim})}, bands "
              f"{sorted({band(r['band']) for r in lim})}")
        if rich:
            print("Richardson (period, first order, from 0.028 and 0.014): " + "; ".join(rich))
        for default in defaults:
            print(f"\ncourant {default} against the limit, and against the smallest step of "
                  "its own grid:")
            for n in cells:
                r = results.get((case, n, default))
                if r is None:
                    continue
                smallest = min(c for (k, m, c) in results if k == case and m == n)
                own = results[(case, n, smallest)]
                dev = []
                for q, tol in (("period", 0.03), ("wavelength", 0.10), ("pairs", 0.15)):
                    if r[q] is not None and limit[q]:
                        d = r[q] / limit[q] - 1
                        o = f", {r[q] / own[q] - 1:+.1%}" if own[q] else ""
                        dev.append(f"{q} {d:+.1%}{'' if abs(d) <= tol else ' (out)'}{o}")
                if phi_lim and r["phi1"]:
                    d = max(abs(a - b) for a, b in zip(r["phi1"], phi_lim))
                    dev.append(f"phi1 {d:.3f}{'' if d <= 0.03 else ' (out)'}")
                print(f"- {n} cells (own grid at {smallest}): " + ", ".join(dev)
                      + f"; {r['verdict']} {band(r['band'])}")

if __name__ == "__main__":
    sys.exit(main())
