"""Fig. 3a and 3b of the paper from Python, and a short scan: the wavelength against N.

    pip install ./python matplotlib
    python examples/python/fig3.py          # writes runs/python/fig3.png, wavelength.png

Fig. 3a (large grains rougher, s22 > s11) stratifies; Fig. 3b (small grains rougher)
segregates. The scan pours N small and N large grains a step into Fig. 3a's silo and
measures the layer-pair thickness, which grows linearly with N (paper section V,
`strata theory examples/fig3a.toml` for the prediction).
"""

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Patch

import strata

EXAMPLES = Path(__file__).resolve().parents[1]
# Where the figures go: runs/ of the folder it is run from, as the command line's runs do.
OUT = Path("runs") / "python"
# The command line's colours by cell code of pile.npy (empty, small, large, substrate, then
# rolling small and large), so that this figure and pile.png look alike.
COLOURS = strata.colours(2)
NAMES = {1: "small", 2: "large", 3: "substrate"}


def show(ax, run, title):
    """Draws a lattice pile, row 0 at the bottom, columns from 1, with a legend."""
    height, columns = run.pile.shape
    ax.imshow(COLOURS[run.pile], origin="lower", interpolation="nearest", aspect="auto",
              extent=(0.5, columns + 0.5, 0, height))
    ax.set_title(f"{title}: {run.summary['verdict']}")
    ax.set_xlabel("column")
    ax.set_ylabel("height (grains)")
    ax.legend(handles=[Patch(facecolor=COLOURS[code] / 255, edgecolor="black", label=name)
                       for code, name in NAMES.items()], loc="upper right")


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    fig3a = strata.run(EXAMPLES / "fig3a.toml")
    fig3b = strata.run(EXAMPLES / "fig3b.toml")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    show(axes[0], fig3a, "Fig. 3a")
    show(axes[1], fig3b, "Fig. 3b")
    fig.tight_layout()
    fig.savefig(OUT / "fig3.png", dpi=120)
    print(f"Fig. 3a: {fig3a.summary['verdict']}, wavelength {fig3a.summary['wavelength']:.1f}")
    print(f"Fig. 3b: {fig3b.summary['verdict']}")

    # The scan: runs release the GIL, so threads use every core.
    ns = [2, 4, 6, 8, 10, 12]

    def wavelength(n):
        run = strata.run(EXAMPLES / "fig3a.toml",
                         set={"lattice.N1": n, "lattice.N2": n, "output.pictures": False})
        return run.summary["wavelength"]

    with ThreadPoolExecutor() as pool:
        wavelengths = list(pool.map(wavelength, ns))
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(ns, wavelengths, "o-")
    ax.set_xlabel("N (small and large grains poured a step)")
    ax.set_ylabel("wavelength (cells)")
    fig.tight_layout()
    fig.savefig(OUT / "wavelength.png", dpi=120)
    print(f"-> {OUT / 'fig3.png'}, {OUT / 'wavelength.png'}")
    for n, w in zip(ns, wavelengths):
        print(f"N = {n:2d}: wavelength {w:.1f}")


if __name__ == "__main__":
    main()
