"""clunk: torsional dynamics of geared transmissions with backlash, from Python.

The same engine as the ``clunk`` command line (one Rust library, called directly, not a
second implementation): the nonlinear Newmark method with located contact events (Comparin
1988, eqs. 3-9), its impact report and energy balance.

    >>> import clunk
    >>> result = clunk.simulate("fixtures/ip_b1mm.json")
    >>> result["mesh.delta"]            # numpy array, m
    >>> result.summary["meshes"][0]["impacts"]
    >>> result.to_pandas()              # pandas.DataFrame (pandas imported only here)

Models are a path to a model file or a dict in the model format (docs/model-format.md).
Bad input raises :class:`ModelError` (a ``ValueError``) with the field path; a run that fails
part way raises :class:`SimulationError` with what was recorded up to there as ``result``.
The integration runs with the GIL released: runs in threads proceed in parallel.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._ensemble import Ensemble, LogUniform, Normal, TruncNormal, Uniform, ensemble
from ._native import ModelError, PlausibilityWarning, Simulation, SimulationError, Snapshot

#: The version of clunk, as ``clunk --version`` prints it.
__version__: str = _native.__version__

__all__ = [
    "Ensemble",
    "Frf",
    "LogUniform",
    "ModelError",
    "Normal",
    "PlausibilityWarning",
    "Result",
    "Orbits",
    "Runup",
    "Simulation",
    "SimulationError",
    "Snapshot",
    "TruncNormal",
    "Uniform",
    "ensemble",
    "frf",
    "modes",
    "orbits",
    "runup",
    "simulate",
    "sweep",
    "threshold",
]

Model = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _model(model: Model) -> Any:
    """A dict as it is; a path as ``str``: what the extension module reads (and refuses with
    a ModelError when it is neither)."""
    if isinstance(model, Mapping):
        return dict(model)
    if isinstance(model, (str, os.PathLike)):
        return os.fspath(model)
    return model


class Result(Mapping[str, np.ndarray]):
    """One run: the time history's columns by name (as the CSV names them: ``t``,
    ``<dof>.u``, ``<dof>.v``, ``<dof>.a``, ``<mesh>.delta``, ``<mesh>.contact``,
    ``<mesh>.force``), the summary, and the energy account when asked for.

    Rows are those of ``clunk simulate``'s CSV: every ``output.every``-th grid step and every
    located contact event, with the same numbers to the last bit.
    """

    def __init__(self, raw: Dict[str, Any]) -> None:
        history = raw["history"]
        self._columns: Dict[str, np.ndarray] = dict(zip(history["names"], history["data"]))
        self.summary: Dict[str, Any] = raw["summary"]
        """The summary (as ``clunk simulate --summary`` writes it), impact report included."""
        energy = raw.get("energy")
        self.energy: Optional[Dict[str, np.ndarray]] = (
            None if energy is None else dict(zip(energy["names"], energy["data"]))
        )
        """The energy account (J) by column, with ``energy=True``; otherwise ``None``."""

    @property
    def columns(self) -> List[str]:
        """The column names, ``t`` first."""
        return list(self._columns)

    @property
    def meshes(self) -> List[Dict[str, Any]]:
        """The impact report: one dict per mesh (impacts, forces, episodes, ...)."""
        return self.summary["meshes"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(
                f"{name!r}: expected one of the columns {', '.join(self._columns)}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def __repr__(self) -> str:
        rows = len(self._columns.get("t", ()))
        return (
            f"Result({self.summary['model']!r}, {self.summary['status']}, "
            f"{rows} rows, columns={self.columns})"
        )

    def to_pandas(self) -> Any:
        """The time history as a ``pandas.DataFrame`` indexed by ``t`` (needs pandas)."""
        import pandas as pd

        frame = pd.DataFrame(self._columns)
        return frame.set_index("t")

    def episodes(self) -> Any:
        """Every contact episode of every mesh as a ``pandas.DataFrame`` (needs pandas): the
        impact report's table, one row per episode with its mesh's name."""
        import pandas as pd

        rows = [
            {"mesh": mesh["name"], **episode}
            for mesh in self.meshes
            for episode in mesh["episodes"]
        ]
        return pd.DataFrame(rows)


def simulate(
    model: Model,
    *,
    dt: Optional[float] = None,
    t_end: Optional[float] = None,
    scheme: Optional[str] = None,
    locate: Optional[bool] = None,
    every: Optional[int] = None,
    energy: bool = False,
    allow_unstable: bool = False,
) -> Result:
    """Runs ``model`` (a path or a dict) to its end, as ``clunk simulate`` does.

    Keywords replace the file's settings: ``dt`` and ``t_end`` (s), ``scheme``
    (``average_acceleration``, ``linear_acceleration``, ``newmark``, ``generalized_alpha``,
    ``hht``; dashes accepted), ``locate`` (event location), ``every`` (grid steps between
    rows; 0 records no time history). ``energy=True`` records the energy account too.
    A fixed step past the scheme's stability limit (linear acceleration beyond
    ``omega_max dt = 2 sqrt(3)``) is refused before the first step unless ``allow_unstable``.

    The model's plausibility warnings (a backlash in mm, a free body under load, a coarse
    step, ...) are issued as :class:`PlausibilityWarning` through :mod:`warnings`, and listed
    with their codes in the summary's ``warnings``.

    Raises :class:`ModelError` for bad input and :class:`SimulationError` for a run that
    failed, with the partial :class:`Result` as its ``result``.
    """
    try:
        raw = _native.simulate(
            _model(model),
            dt=dt,
            t_end=t_end,
            scheme=scheme,
            locate=locate,
            every=every,
            energy=energy,
            allow_unstable=allow_unstable,
        )
    except SimulationError as e:
        _attach_partial(e, Result)
        raise
    return Result(raw)


def threshold(
    model: Model,
    param: str,
    lo: float,
    hi: float,
    criterion: str,
    *,
    mesh: Optional[str] = None,
    tol: Optional[float] = None,
) -> Dict[str, Any]:
    """The value of the number at ``param`` (a path such as ``loads[1].signal.value``) in
    ``[lo, hi]`` where ``criterion`` (``back_impacts>=1``, ``max_force>1e3``, ...) on the impact
    report starts or stops holding, by bisection to ``tol`` (default: 1e-3 of the range), as
    ``clunk threshold --json``: ``threshold``, ``bracket``, ``holds_above``, ``runs`` and every
    ``probe``."""
    return _native.threshold(_model(model), param, lo, hi, criterion, mesh=mesh, tol=tol)


def sweep(
    model: Model,
    params: Mapping[str, Sequence[float]],
    *,
    jobs: Optional[int] = None,
    mesh: Optional[str] = None,
) -> Dict[str, Union[np.ndarray, List[str]]]:
    """The impact-report totals over the grid of ``params`` (``{path: values}``, the first
    varying slowest), run in parallel inside the engine on ``jobs`` threads (default: every
    core), as ``clunk sweep``'s file: a dict of columns (``run``, the parameters, ``status``,
    the metrics, ``first_contact_time``, ``error``), ready for ``pandas.DataFrame``. Counts
    are integer arrays, other numbers float arrays (NaN where a run failed, which makes a
    count column float too); ``status`` and ``error`` are lists of strings."""
    axes = [(path, [float(x) for x in values]) for path, values in params.items()]
    header, rows = _native.sweep(_model(model), axes, jobs=jobs, mesh=mesh)
    return _columns(header, rows, text=("status", "error"))


def _columns(
    header: Sequence[str], rows: Sequence[Sequence[str]], text: Sequence[str]
) -> Dict[str, Any]:
    """A CSV's rows of text as columns: the ``text`` ones (and ``<owner>.<name>`` for a name
    in ``text``) as lists of strings, integer columns as int arrays, the others as float
    arrays (NaN where a cell is empty or not a number)."""
    out: Dict[str, Any] = {}
    for j, name in enumerate(header):
        column = [row[j] for row in rows]
        if name in text or name.rsplit(".", 1)[-1] in text:
            out[name] = column
        elif column and all(x.lstrip("-").isdigit() for x in column):
            # Counts (and run indices) are written as integers.
            out[name] = np.array([int(x) for x in column], dtype=np.int64)
        else:
            out[name] = np.array([_number(x) for x in column])
    return out


def _number(cell: str) -> float:
    try:
        return float(cell)
    except ValueError:
        return float("nan")


def modes(
    model: Model, *, regimes: Optional[Sequence[Mapping[str, int]]] = None
) -> Dict[str, Any]:
    """The natural frequencies (Hz), damping ratios and mode shapes of ``model`` linearised in
    each contact regime, as ``clunk modes --json``: ``regimes``, each with its ``kind``
    (``static``, ``engaged``, ``free``, ``combination``, ``given``), ``contacts``
    (``{mesh: 1 | 0 | -1}``), the point ``at`` which it is linearised, ``modes`` (each with
    ``frequency_hz``, ``damping_ratio``, ``damped_frequency_hz`` and ``shape`` by DOF) and
    ``overdamped`` decays. By default the static operating point's regime and every
    combination of engaged and free meshes; ``regimes=[{"mesh": 0}]`` asks for given ones
    (meshes not named engaged)."""
    given = None if regimes is None else [dict(r) for r in regimes]
    return _native.modes(_model(model), regimes=given)


class _Table(Mapping[str, Any]):
    """Columns by name: a CSV of the program's read into arrays."""

    _columns: Dict[str, Any]

    @property
    def columns(self) -> List[str]:
        """The column names, in the CSV's order."""
        return list(self._columns)

    def __getitem__(self, name: str) -> Any:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(f"{name!r}: expected one of {self.columns}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def to_pandas(self) -> Any:
        """The columns as a ``pandas.DataFrame`` (pandas is imported here, only when asked)."""
        import pandas as pd

        return pd.DataFrame(dict(self._columns))


class Frf(_Table):
    """A frequency response: ``clunk frf``'s CSV columns by name (``direction``,
    ``frequency_hz``, ``regime``, ``period`` (NaN where ``aperiodic``), ``periods_to_settle``,
    ``steps_per_period``, ``<dof>.u_amplitude``, ``<mesh>.regime``, ``<mesh>.delta_min`` ...
    ``<mesh>.delta_h1_phase``; ``<mesh>.poincare_delta`` as a list of arrays), every point
    with its Poincaré states (``points``) and the ``hysteresis`` bands where the up and down
    sweeps differ."""

    def __init__(self, header: List[str], rows: List[List[str]], document: Dict[str, Any]) -> None:
        self._columns = _columns(header, rows, text=("direction", "regime"))
        for name in header:
            if name.endswith(".poincare_delta"):
                self._columns[name] = [
                    np.array([float(x) for x in row[header.index(name)].split()]) for row in rows
                ]
        self.points: List[Dict[str, Any]] = document["points"]
        self.hysteresis: List[Dict[str, Any]] = document["hysteresis"]
        self.document = document

    def __repr__(self) -> str:
        return (
            f"<clunk.Frf {self.document['model']}: {len(self.points)} points, "
            f"{len(self.hysteresis)} hysteresis band(s)>"
        )


def frf(
    model: Model,
    load: int,
    frequencies: Sequence[float],
    *,
    directions: str = "both",
    tol: float = 1e-4,
    max_periods: int = 1000,
    min_steps: int = 64,
) -> Frf:
    """The steady-state response to the harmonic ``loads[load]`` stepped through
    ``frequencies`` (Hz, increasing) ``"up"``, ``"down"`` or ``"both"`` (in parallel), with
    continuation, periodicity found on the Poincaré map to ``tol``, and the rattle regimes
    (``NI``, ``SSI``, ``DSI``), as ``clunk frf`` (docs/frequency.md). A sweep that fails part
    way raises :class:`SimulationError` with the points computed as ``result``."""
    try:
        header, rows, document = _native.frf(
            _model(model),
            load,
            [float(f) for f in frequencies],
            directions=directions,
            tol=tol,
            max_periods=max_periods,
            min_steps=min_steps,
        )
    except SimulationError as e:
        _attach_partial(e, lambda partial: Frf(*partial))
        raise
    return Frf(header, rows, document)


class Runup(_Table):
    """A run-up: ``clunk runup``'s CSV columns by name (``rpm``, ``settled`` (bool),
    ``settled_by``, ``cycles_to_settle``, ``<signal>_order<k>`` for every torque, force,
    velocity and acceleration and every order (``0_5`` for 0.5), ``<mesh>.impacts_per_s``,
    ``<mesh>.impact_energy_per_s``, ``<mesh>.contact_fraction``, ``<mesh>.force_rms``,
    ``<mesh>.force_std``, ``<mesh>.rattle_index``, ``<dof>.a_rms``, ``failure``), with every
    row's order spectra in ``document`` (docs/runup.md)."""

    def __init__(self, header: List[str], rows: List[List[str]], document: Dict[str, Any]) -> None:
        self._columns = _columns(header, rows, text=("settled", "settled_by", "failure"))
        self._columns["settled"] = np.array([x == "true" for x in self._columns["settled"]])
        self.document = document
        self.signals: List[str] = document["signals"]
        self.spectrum_orders = np.array(document["spectrum_orders"])

    def spectrum(self, signal: str) -> np.ndarray:
        """The order spectrum of ``signal`` (``"shaft.torque"``) at every row: an array of
        rows by :attr:`spectrum_orders`, NaN where a row has none (its run failed)."""
        try:
            k = self.signals.index(signal)
        except ValueError:
            raise KeyError(f"{signal!r}: expected one of {self.signals}") from None
        width = len(self.spectrum_orders)
        return np.array(
            [r["spectra"][k] if r.get("spectra") else [np.nan] * width for r in self.document["rows"]]
        )

    def __repr__(self) -> str:
        d = self.document
        return f"<clunk.Runup {d['model']}: {d['mode']}, {len(d['rows'])} rows, orders {d['orders']}>"


def runup(
    model: Model,
    *,
    orders: Sequence[float],
    rpm: Optional[Union[Sequence[float], tuple]] = None,
    mode: str = "steps",
    bins: int = 40,
    drive: Optional[str] = None,
    reference: Optional[str] = None,
    settle_tol: float = 1e-4,
    settle_max: float = 30.0,
    measure_cycles: int = 10,
    measure_min: float = 1.0,
) -> Runup:
    """A driveline across its speed range, as ``clunk runup`` (docs/runup.md): with
    ``mode="steps"``, one run at each reference speed of ``rpm`` (``(LO, HI, N)`` or a list of
    speeds, rpm), each from the steady rigid rotation, settled (``settle_tol``, at most
    ``settle_max`` s) and measured over ``measure_cycles`` cycles (at least ``measure_min`` s),
    the speeds in parallel; with ``mode="ramp"``, one run along the drive's ramp, order-tracked
    in ``bins`` speed bins. ``orders`` are per revolution of ``reference`` (default: the
    drive's DOF). A bad argument raises :class:`ModelError` naming it."""
    grid = None
    speeds: Optional[List[float]] = None
    if isinstance(rpm, tuple) and len(rpm) == 3 and isinstance(rpm[2], int):
        grid = (float(rpm[0]), float(rpm[1]), rpm[2])
    elif rpm is not None:
        speeds = [float(x) for x in rpm]
    header, rows, document = _native.runup(
        _model(model),
        [float(k) for k in orders],
        rpm=speeds,
        rpm_grid=grid,
        mode=mode,
        bins=bins,
        drive=drive,
        reference=reference,
        settle_tol=settle_tol,
        settle_max=settle_max,
        measure_cycles=measure_cycles,
        measure_min=measure_min,
    )
    return Runup(header, rows, document)


class Orbits(_Table):
    """Branches of periodic orbits: ``clunk orbits``'s CSV columns by name (``branch``,
    ``point``, ``frequency_hz``, ``grid`` and ``stable`` (bool), ``spectral_radius``,
    ``bifurcation`` (``""`` or ``fold``, ``period_doubling``, ``neimark_sacker``,
    ``grazing``), ``bifurcation_hz``, ``regime``, ``<dof>.u_amplitude``, ``<mesh>.regime``,
    ``<mesh>.delta_min`` ... as ``clunk frf`` names them), one row per point in the order of
    the arclength, and the branches with every point's multipliers and state in
    ``branches`` (docs/orbits.md)."""

    def __init__(self, header: List[str], rows: List[List[str]], document: Dict[str, Any]) -> None:
        text = ("grid", "stable", "bifurcation", "regime", "poincare_delta")
        self._columns = _columns(header, rows, text=text)
        for name in ("grid", "stable"):
            self._columns[name] = np.array([x == "true" for x in self._columns[name]])
        self.branches: List[Dict[str, Any]] = document["branches"]
        self.document = document

    def multipliers(self, branch: int = 0) -> List[np.ndarray]:
        """The Floquet multipliers of every point of ``branch``, each a complex array."""
        return [
            np.array([complex(re, im) for re, im in p["multipliers"]])
            for p in self.branches[branch]["points"]
        ]

    def __repr__(self) -> str:
        points = sum(len(b["points"]) for b in self.branches)
        return f"<clunk.Orbits {self.document['model']}: {len(self.branches)} branch(es), {points} points>"


def orbits(
    model: Model,
    load: int,
    freq: Sequence[float],
    *,
    start: Optional[Union[float, Sequence[float]]] = None,
    period_multiple: int = 1,
    min_steps: int = 64,
    tol: float = 1e-10,
    max_points: int = 400,
    settle_periods: int = 1000,
) -> Orbits:
    """The branches of periodic orbits under the harmonic ``loads[load]`` over
    ``freq = (LO, HI)`` (Hz), or ``(LO, HI, N)`` to also land on N evenly spaced frequencies,
    stable and unstable, with their Floquet multipliers and bifurcations, as ``clunk orbits``
    (docs/orbits.md): one branch per ``start`` frequency (default: LO), each from the stepped
    sine settled there. A bad argument raises :class:`ModelError` naming it."""
    if len(freq) not in (2, 3):
        raise ModelError(f"freq: expected (LO, HI) or (LO, HI, N), got {freq!r}")
    n = int(freq[2]) if len(freq) == 3 else None
    starts = None
    if start is not None:
        starts = [float(start)] if isinstance(start, (int, float)) else [float(f) for f in start]
    header, rows, document = _native.orbits(
        _model(model),
        load,
        float(freq[0]),
        float(freq[1]),
        n,
        start=starts,
        period_multiple=period_multiple,
        min_steps=min_steps,
        tol=tol,
        max_points=max_points,
        settle_periods=settle_periods,
    )
    return Orbits(header, rows, document)


def _attach_partial(error: SimulationError, wrap: Any) -> None:
    """Sets ``error.result`` to what the engine computed before it failed (its ``partial``),
    wrapped as the call's result type, or None."""
    partial = getattr(error, "partial", None)
    error.result = None if partial is None else wrap(partial)
