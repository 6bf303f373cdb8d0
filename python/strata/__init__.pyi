from ._progress import Progress as Progress
from ._strata import (
    ConfigError as ConfigError,
    Continuum as Continuum,
    Lattice as Lattice,
    Run as Run,
    __version__ as __version__,
    analyze as analyze,
    check as check,
    colours as colours,
    load as load,
    run as run,
    theory as theory,
)
