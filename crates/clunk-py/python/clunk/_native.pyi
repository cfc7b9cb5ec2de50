"""Type stubs of clunk's extension module (the package wraps these; see ``clunk``)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union
import os

import numpy as np
import numpy.typing as npt

_Model = Union[str, Dict[str, Any]]

__version__: str

class ModelError(ValueError):
    """Bad input: ``path`` is the field path, ``expected`` what it must be, ``found`` what it
    is; ``issues`` every problem found as ``(path, expected, found)``."""

    path: Optional[str]
    expected: Optional[str]
    found: Optional[str]
    issues: List[Tuple[str, str, str]]

class PlausibilityWarning(UserWarning):
    """A number that looks like a slip; the message starts with its code."""

class SimulationError(RuntimeError):
    """A run that failed part way; ``partial`` (and, from ``clunk.simulate``, ``result``)
    holds what was recorded up to there."""

    partial: Optional[Dict[str, Any]]
    result: Any

def simulate(
    model: _Model,
    *,
    dt: Optional[float] = None,
    t_end: Optional[float] = None,
    scheme: Optional[str] = None,
    locate: Optional[bool] = None,
    every: Optional[int] = None,
    energy: bool = False,
    allow_unstable: bool = False,
) -> Dict[str, Any]: ...
def threshold(
    model: _Model,
    param: str,
    lo: float,
    hi: float,
    criterion: str,
    *,
    mesh: Optional[str] = None,
    tol: Optional[float] = None,
) -> Dict[str, Any]: ...
def sweep(
    model: _Model,
    params: Sequence[Tuple[str, Sequence[float]]],
    *,
    jobs: Optional[int] = None,
    mesh: Optional[str] = None,
) -> Tuple[List[str], List[List[str]]]: ...

def design(
    model: _Model,
    params: Sequence[Tuple[str, str]],
    n: int,
    method: str,
    seed: int,
    correlate: Sequence[str],
) -> Tuple[List[List[float]], List[str]]:
    """A design's values (one row per sample) and the warnings on its size."""

def run_samples(
    model: _Model,
    paths: Sequence[str],
    values: Sequence[Sequence[float]],
    *,
    jobs: Optional[int] = None,
) -> List[Tuple[Optional[str], Optional[List[Tuple[str, Optional[float]]]]]]:
    """Each sample's ``(error, None)`` or ``(None, [(output, value)])``, in sample order."""

def condition(criterion: str) -> str:
    """The output a criterion compares."""

def share(criterion: str, values: Sequence[Optional[float]], failed: int) -> Dict[str, float]:
    """The share of ``values`` meeting ``criterion`` with its Wilson 95 % interval."""

def modes(
    model: _Model, *, regimes: Optional[Sequence[Dict[str, int]]] = None
) -> Dict[str, Any]: ...
def frf(
    model: _Model,
    load: int,
    frequencies: Sequence[float],
    *,
    directions: str = "both",
    tol: float = 1e-4,
    max_periods: int = 1000,
    min_steps: int = 64,
) -> Tuple[List[str], List[List[str]], Dict[str, Any]]: ...
def orbits(
    model: _Model,
    load: int,
    lo: float,
    hi: float,
    n: Optional[int] = None,
    *,
    start: Optional[Sequence[float]] = None,
    period_multiple: int = 1,
    min_steps: int = 64,
    tol: float = 1e-10,
    max_points: int = 400,
    settle_periods: int = 1000,
) -> Tuple[List[str], List[List[str]], Dict[str, Any]]: ...
def runup(
    model: _Model,
    orders: Sequence[float],
    *,
    rpm: Optional[Sequence[float]] = None,
    rpm_grid: Optional[Tuple[float, float, int]] = None,
    mode: str = "steps",
    bins: int = 40,
    drive: Optional[str] = None,
    reference: Optional[str] = None,
    settle_tol: float = 1e-4,
    settle_max: float = 30.0,
    measure_cycles: int = 10,
    measure_min: float = 1.0,
) -> Tuple[List[str], List[List[str]], Dict[str, Any]]: ...

class Simulation:
    """A model simulated piece by piece: ``advance_to(t)``, read ``state``, ``set_load``."""

    def __init__(
        self,
        model: Union[str, "os.PathLike[str]", Dict[str, Any]],
        *,
        dt: Optional[float] = None,
        t_end: Optional[float] = None,
        scheme: Optional[str] = None,
        locate: Optional[bool] = None,
        allow_unstable: bool = False,
    ) -> None: ...
    def advance_to(self, t: float) -> None:
        """Advances to time ``t`` (s), the model's own steps and located events inside."""
    def set_load(self, dof: str, value: float, *, replace: bool = False) -> None:
        """Sets the external load on ``dof`` (N m or N), held until set again: added to the
        file's loads on it, or with ``replace`` in their place (they are dropped for good)."""
    @property
    def t(self) -> float:
        """The state's time (s)."""
    @property
    def dofs(self) -> List[str]:
        """The DOF names, in the order of the state's arrays."""
    @property
    def state(self) -> Dict[str, Union[float, npt.NDArray[np.float64]]]:
        """``{"t": s, "u": array, "v": array, "a": array}`` in DOF order."""
    def values(self) -> Dict[str, float]:
        """Every element's quantity now by column name (``mesh.delta``, ...)."""
    @property
    def report(self) -> List[Dict[str, Any]]:
        """The impact report so far, one dict per mesh."""
    def snapshot(self) -> "Snapshot":
        """The whole state of the run now: ``restore`` goes back to it, here or in another
        ``Simulation`` of the same model, and stepping on gives the same numbers to the bit."""
    def restore(self, snapshot: "Snapshot") -> None:
        """Goes back to ``snapshot``; ``ModelError`` for one of another model."""

class Snapshot:
    """A run's whole state at one point; ``bytes(snapshot)`` and ``Snapshot.from_bytes``,
    pickled as those bytes."""

    @staticmethod
    def from_bytes(data: bytes) -> "Snapshot": ...
    @property
    def t(self) -> float:
        """The model time of the snapshot (s)."""
    @property
    def model(self) -> str:
        """The name of the model it was taken from."""
    def __bytes__(self) -> bytes: ...
