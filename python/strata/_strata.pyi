"""Type stubs of strata's native module (docstrings: ``help(strata.run)`` and so on)."""

import os
from typing import Any, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Optional[Mapping[str, Any]]

class ConfigError(ValueError):
    """A run configuration that is not valid; the message names the file, key and range."""

class Run:
    """A run: what ``strata run`` writes, as Python objects."""

    summary: dict[str, Any]
    pile: Optional[npt.NDArray[np.uint8]]
    deposit: Optional[npt.NDArray[np.float32]]
    profile: Optional[dict[str, npt.NDArray[np.float64]]]
    series: dict[str, npt.NDArray[np.float64]]
    folder: Optional[os.PathLike[str]]

def run(
    config: Config,
    set: Overrides = None,
    out: Union[str, "os.PathLike[str]", None] = None,
    force: bool = False,
) -> Run: ...
def load(folder: Union[str, "os.PathLike[str]"]) -> Run: ...
def analyze(
    pile: Union[str, "os.PathLike[str]", npt.NDArray[np.uint8], npt.NDArray[np.float32]],
) -> dict[str, Any]: ...
def check(config: Config, set: Overrides = None) -> dict[str, Any]: ...
def theory(
    config: Optional[Config] = None,
    set: Overrides = None,
    v_up: Optional[float] = None,
    theta0: Optional[float] = None,
) -> dict[str, Any]: ...

class Lattice:
    """The lattice model stepped from Python."""

    def __init__(self, config: Config, set: Overrides = None) -> None: ...
    def step(self, n: int = 1) -> int: ...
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
    def step(self, n: int = 1) -> float: ...
    @property
    def done(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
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
