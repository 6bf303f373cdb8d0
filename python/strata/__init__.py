"""strata: stratification and segregation of poured granular mixtures in a 2D silo.

The models of Cizeau, Makse & Stanley, Phys. Rev. E 59, 4408 (1999), on NumPy arrays:

    import strata
    run = strata.run("examples/fig3a.toml", set={"lattice.N1": 5})
    run.pile        # numpy.uint8 [height, L], as pile.npy
    run.summary     # dict, as summary.json

- ``run(config, set=None, out=None, force=False, progress=None)``: one run (a path, the
  text of a run file, or a dict shaped like one); returns a ``Run``. A progress display
  shows for runs over a second; ``progress=False`` hides it, a callable is given a
  ``Progress`` instead.
- ``load(folder)``: the ``Run`` of a run folder.
- ``analyze(pile)``: the analysis of a run folder, a .npy file or an array, as a dict.
- ``check(config, set=None)``: the resolved configuration, as a dict.
- ``theory(config=None, set=None, v_up=None, theta0=None)``: the predictions of section V.
- ``Lattice(config)``, ``Continuum(config)``: the models stepped from Python.
- ``colours(species=2)``: the command line's colours of a lattice pile by cell code, so
  that ``colours()[run.pile]`` draws it as ``pile.png`` does.
- ``ConfigError``: a bad configuration (a ``ValueError``), with the command line's message.

The same library as the ``strata`` command runs underneath: the same configuration gives
the same arrays and summary, byte for byte. Runs release the GIL (threads run several at
once) and stop on Ctrl-C with ``KeyboardInterrupt``.
"""

from ._progress import Progress
from ._strata import (
    ConfigError,
    Continuum,
    Lattice,
    Run,
    __version__,
    analyze,
    check,
    colours,
    load,
    run,
    theory,
)

__all__ = [
    "ConfigError",
    "Continuum",
    "Lattice",
    "Progress",
    "Run",
    "__version__",
    "analyze",
    "check",
    "colours",
    "load",
    "run",
    "theory",
]
