"""What the wall rule of docs/model.md ("The wall") is judged by, on filled silos: for each
case, the pile run to a height at which its toe has not reached the wall, then on past the
point where it fills the silo, and the same height in a silo wide enough that the toe never
reaches its wall. Prints, per run: rows of pile.npy, the heights of the last four columns
against the median column, the most any column stands above both of its neighbours, the
wavelength and the kink speed, and (last column) each against the run before the toe reached
the wall. Usage, from the repository's root:

    python3 benches/wall_rule.py [STRATA_BINARY]

(default target/release/strata). Needs numpy; writes only under a temporary folder. Another
binary (say one built from an earlier commit in a worktree) gives its own rule's numbers."""
import json, os, subprocess, sys, tempfile
import numpy as np

# (run file, the height before the toe reaches the wall, heights past it, a wide silo's L)
CASES = [
    ("examples/fig3a.toml", 900, [1200, 2400], 600),
    ("examples/ternary.toml", 1100, [1800, 3000], 600),
    ("examples/fig3a-random.toml", 900, [2400], 600),
    ("examples/lattice-thin-stratified.toml", 900, [2400], 600),
    ("examples/fig3b.toml", 900, [2400], 600),
]


def run(binary, toml, height, columns=None):
    out = tempfile.mkdtemp(prefix="wall-")
    cmd = [binary, "run", toml, "--out", out, "--force", "--set", f"stop.max_height={height}",
           "--set", "output.pictures=false"]
    if columns:
        cmd += ["--set", f"lattice.columns={columns}"]
    subprocess.run(cmd, check=True, capture_output=True)
    summary = json.load(open(os.path.join(out, "summary.json")))
    pile = np.load(os.path.join(out, "pile.npy"))
    h = (pile != 0).sum(axis=0).astype(np.int64)
    # Each column's neighbours; the edge columns have one, taken for both.
    left = np.concatenate(([h[1]], h[:-1]))
    right = np.concatenate((h[1:], [h[-2]]))
    above = int((h - np.maximum(left, right)).max())
    return dict(rows=pile.shape[0], wall=[int(x) for x in h[-4:]], median=int(np.median(h)),
                above=above, wavelength=summary.get("wavelength"),
                kink=summary.get("kink_speed"), verdict=summary.get("verdict"))


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/strata"
    print("| run | max_height | L | rows | last 4 columns / median | most above both neighbours "
          "| verdict | wavelength | kink speed | change from before the wall |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for toml, before, after, wide in CASES:
        base = run(binary, toml, before)
        runs = [(before, None, base)] + [(h, None, run(binary, toml, h)) for h in after]
        runs.append((after[-1], wide, run(binary, toml, after[-1], wide)))
        for height, columns, r in runs:
            change = "-"
            if r is not base and r["wavelength"] and base["wavelength"]:
                dw = r["wavelength"] / base["wavelength"] - 1
                dk = (r["kink"] / base["kink"] - 1) if r["kink"] and base["kink"] else None
                change = f"{dw:+.1%} / {fmt(dk, '+.1%')}"
            print(f"| {os.path.basename(toml)} | {height} | {columns or 'as file'} | {r['rows']} "
                  f"| {r['wall']} / {r['median']} | {r['above']} | {r['verdict']} "
                  f"| {fmt(r['wavelength'], '.1f')} | {fmt(r['kink'], '.3f')} | {change} |")


if __name__ == "__main__":
    main()
