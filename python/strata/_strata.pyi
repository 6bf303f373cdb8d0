"""Type stubs of strata's native module (docstrings: ``help(strata.run)`` and so on)."""

import os
import pathlib
from typing import Any, Callable, Iterable, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

from ._progress import Progress

__version__: str

Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]
# A dict {"lattice.N1": 5}, or "key=value" strings as --set takes them.
Overrides = Optional[Union[Mapping[str, Any], str, Iterable[str]]]

class ConfigError(ValueError):
    """A run configuration that is not valid; the message names the file, key and range."""

class Run:
    """A run: what ``strata run`` writes, as Python objects."""

    summary: dict[str, Any]
    pile: Optional[npt.NDArray[np.uint8]]
    deposit: Optional[npt.NDArray[np.float32]]
    profile: Optional[dict[str, npt.NDArray[np.float64]]]
    # The lattice's step and front as int64, the continuum's columns as float64.
    series: dict[str, Union[npt.NDArray[np.int64], npt.NDArray[np.float64]]]
    folder: Optional[pathlib.Path]

def run(
    config: Config,
    set: Overrides = None,
    out: Union[str, "os.PathLike[str]", None] = None,
    force: bool = False,
    progress: Union[None, bool, Callable[[Progress], Any]] = None,
) -> Run:
    """Raises FileExistsError for a non-empty ``out`` without ``force=True``. ``progress``:
    None, a display for runs over a second (main thread only); True, one from any thread;
    False, none; a callable, given a ``Progress`` while the run goes on and at its stop."""
def load(folder: Union[str, "os.PathLike[str]"]) -> Run: ...
def analyze(
    pile: Union[str, "os.PathLike[str]", npt.NDArray[np.uint8], npt.NDArray[np.float32]],
) -> dict[str, Any]:
    """Arrays in any layout (Fortran order, strided views, big-endian) give the C-ordered
    array's answer; ValueError for one that holds no pile or deposit."""
def check(config: Config, set: Overrides = None) -> dict[str, Any]: ...
def colours(species: int = 2) -> npt.NDArray[np.uint8]: ...
def theory(
    config: Optional[Config] = None,
    set: Overrides = None,
    v_up: Optional[float] = None,
    theta0: Optional[float] = None,
) -> dict[str, Any]: ...

class Lattice:
    """The lattice model stepped from Python."""

    def __init__(self, config: Config, set: Overrides = None) -> None: ...
    def step(self, n: int = 1) -> int:
        """Up to ``n >= 0`` steps, none past the stop (checked before each step, as
        ``strata.run`` does); returns the steps taken since the start."""
    @property
    def done(self) -> bool: ...
    @property
    def steps(self) -> int: ...
    @property
    def heights(self) -> npt.NDArray[np.uint32]: ...
    @property
    def pile(self) -> npt.NDArray[np.uint8]: ...
    @property
    def rolling(self) -> npt.NDArray[np.uint32]: ...

class Continuum:
    """The continuum model stepped from Python."""

    def __init__(self, config: Config, set: Overrides = None) -> None: ...
    def step(self, n: int = 1) -> float:
        """Up to ``n >= 0`` time steps, none past ``stop.time``; returns the time reached."""
    @property
    def done(self) -> bool: ...
    @property
    def time(self) -> float:
        """The simulated time reached (``stop.time`` at the stop)."""
    @property
    def steps(self) -> int:
        """Time steps taken (their length adapts to the flow)."""
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @property
    def h(self) -> npt.NDArray[np.float64]: ...
    @property
    def R1(self) -> npt.NDArray[np.float64]: ...
    @property
    def R2(self) -> npt.NDArray[np.float64]: ...
    @property
    def phi1(self) -> npt.NDArray[np.float64]: ...
    @property
    def deposit(self) -> npt.NDArray[np.float32]: ...
