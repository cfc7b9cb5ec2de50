"""Tolerance ensembles: a design of experiments over a model's numbers, drawn by the same
sampler as ``clunk sample`` and run on the local cores, any ``concurrent.futures`` executor or
a Dask cluster, with Sobol indices (SALib), the share of samples meeting a criterion and their
figures (matplotlib). See docs/ensembles.md."""

from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from . import _native

__all__ = ["Ensemble", "LogUniform", "Normal", "TruncNormal", "Uniform", "ensemble"]


def _num(x: float) -> str:
    # repr gives the shortest text that reads back as the same float, as Rust parses it.
    return repr(float(x))


@dataclass(frozen=True)
class Uniform:
    """Uniform on ``[lo, hi]``, in the unit of the number."""

    lo: float
    hi: float

    def __str__(self) -> str:
        return f"uniform({_num(self.lo)},{_num(self.hi)})"


@dataclass(frozen=True)
class LogUniform:
    """``ln x`` uniform on ``[ln lo, ln hi]``, ``0 < lo < hi``."""

    lo: float
    hi: float

    def __str__(self) -> str:
        return f"loguniform({_num(self.lo)},{_num(self.hi)})"


@dataclass(frozen=True)
class Normal:
    """Normal with ``mean`` and standard deviation ``sd > 0``."""

    mean: float
    sd: float

    def __str__(self) -> str:
        return f"normal({_num(self.mean)},{_num(self.sd)})"


@dataclass(frozen=True)
class TruncNormal:
    """The normal ``(mean, sd)`` conditioned on ``[lo, hi]``."""

    mean: float
    sd: float
    lo: float
    hi: float

    def __str__(self) -> str:
        return (
            f"truncnormal({_num(self.mean)},{_num(self.sd)},{_num(self.lo)},{_num(self.hi)})"
        )


Run = Tuple[Optional[str], Optional[Dict[str, Optional[float]]]]


def _run_chunk(
    model: Any, paths: Sequence[str], values: Sequence[Sequence[float]], jobs: Optional[int] = 1
) -> List[Run]:
    """Samples run in one call on ``jobs`` threads: one task of an executor on one thread
    (the executor spreads the chunks), or every sample on all cores (``jobs=None``). A
    module-level function, so that process pools and Dask workers can import it."""
    runs = _native.run_samples(model, list(paths), [list(v) for v in values], jobs=jobs)
    return [(error, None if outputs is None else dict(outputs)) for error, outputs in runs]


def _is_dask(executor: Any) -> bool:
    kind = type(executor)
    return kind.__name__ == "Client" and kind.__module__.split(".")[0] == "distributed"


def ensemble(
    model: Any,
    params: Mapping[str, Any],
    n: int,
    method: str = "lhs",
    seed: int = 0,
    outputs: Optional[Sequence[str]] = None,
    executor: Any = None,
    chunk: Optional[int] = None,
    correlate: Optional[Mapping[Tuple[str, str], float]] = None,
) -> "Ensemble":
    """Runs a design of ``n`` samples (``method`` ``lhs``, ``sobol`` or ``random``; the base
    size of ``saltelli``, ``n (D + 2)`` runs) over ``params`` (``{path: Uniform(...) |
    LogUniform(...) | Normal(...) | TruncNormal(...)}``, paths as ``clunk sweep`` takes them),
    the same values as ``clunk sample`` for the same ``method`` and ``seed``.

    ``outputs`` names what each run reports: a metric over all meshes (``impacts``,
    ``max_force``, ...) or on one (``<mesh>.<metric>``, ``<mesh>.first_contact_time``); by
    default every one. ``correlate`` maps a pair of paths to the correlation of their normal
    scores. ``executor``: ``None`` runs every sample inside the engine on all cores; a
    ``concurrent.futures.Executor`` or a ``dask.distributed.Client`` runs chunks of ``chunk``
    samples as its tasks, gathered in sample order. The results are the same to the bit
    whatever the executor, chunking and number of workers. A sample whose model is invalid
    or whose run fails is recorded ``failed`` with its error; the others complete."""
    if isinstance(model, Mapping):
        model = dict(model)
    elif isinstance(model, (str, os.PathLike)):
        model = os.fspath(model)
    paths = list(params)
    pairs = [(p, str(d)) for p, d in params.items()]
    links = [f"{a},{b}={_num(rho)}" for (a, b), rho in (correlate or {}).items()]
    values, notes = _native.design(model, pairs, int(n), method, int(seed), links)
    for note in notes:
        warnings.warn(note, UserWarning, stacklevel=2)
    if executor is None:
        runs = _run_chunk(model, paths, values, jobs=None)
    else:
        # A worker may not see the model's file: send the model itself.
        shipped = model
        if isinstance(model, str):
            with open(model, encoding="utf-8") as f:
                shipped = json.load(f)
        size = int(chunk) if chunk else max(64, math.ceil(len(values) / 256))
        chunks = [values[i : i + size] for i in range(0, len(values), size)]
        if _is_dask(executor):
            futures = executor.map(
                _run_chunk, [shipped] * len(chunks), [paths] * len(chunks), chunks, pure=False
            )
            parts = executor.gather(futures)
        else:
            parts = list(
                executor.map(_run_chunk, [shipped] * len(chunks), [paths] * len(chunks), chunks)
            )
        runs = [run for part in parts for run in part]
    return Ensemble(paths, method, int(n), int(seed), values, runs, outputs)


class Ensemble:
    """The samples of a design and their runs: ``to_pandas()``, ``sobol(output)``,
    ``probability(criterion)``, ``plot(output)``."""

    def __init__(
        self,
        paths: List[str],
        method: str,
        n: int,
        seed: int,
        values: List[List[float]],
        runs: List[Run],
        outputs: Optional[Sequence[str]],
    ) -> None:
        self.paths = paths
        self.method = method
        self.n = n
        self.seed = seed
        self.values = values
        self.runs = runs
        known = next((o for _, o in runs if o is not None), None)
        if outputs is None:
            outputs = list(known) if known is not None else []
        elif known is not None:
            missing = [o for o in outputs if o not in known]
            if missing:
                raise ValueError(f"outputs {missing}: expected some of {sorted(known)}")
        self.outputs = list(outputs)

    @property
    def failed(self) -> List[int]:
        """The samples whose run failed."""
        return [k for k, (error, _) in enumerate(self.runs) if error is not None]

    def column(self, output: str) -> List[Optional[float]]:
        """``output`` of every sample (``None`` where its run failed or has no such value)."""
        return [None if o is None else o.get(output) for _, o in self.runs]

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame``: ``sample``, one column per path, one per output (NaN where
        a run failed), ``status`` and ``error``."""
        import pandas as pd

        data: Dict[str, Any] = {"sample": list(range(len(self.values)))}
        for j, p in enumerate(self.paths):
            data[p] = [row[j] for row in self.values]
        for name in self.outputs:
            data[name] = [math.nan if v is None else v for v in self.column(name)]
        data["status"] = ["failed" if e is not None else "completed" for e, _ in self.runs]
        data["error"] = [e or "" for e, _ in self.runs]
        return pd.DataFrame(data)

    def sobol(self, output: str) -> Dict[str, Dict[str, float]]:
        """First-order and total Sobol indices of ``output`` with their 95 % confidence
        half-widths, ``{path: {"S1", "ST", "S1_conf", "ST_conf"}}``, from SALib on a
        ``saltelli`` design (every sample of which must have completed)."""
        if self.method != "saltelli":
            raise ValueError(f"sobol({output!r}): expected an ensemble of method 'saltelli', found {self.method!r}")
        if self.failed:
            raise ValueError(f"sobol({output!r}): the samples {self.failed} failed; Sobol indices need every sample of the design")
        y = self.column(output)
        missing = [k for k, v in enumerate(y) if v is None]
        if missing:
            raise ValueError(f"sobol({output!r}): no value in the samples {missing[:10]}")
        import numpy as np
        from SALib.analyze import sobol

        problem = {"num_vars": len(self.paths), "names": self.paths, "bounds": [[0.0, 1.0]] * len(self.paths)}
        si = sobol.analyze(problem, np.array(y, dtype=float), calc_second_order=False, seed=self.seed)
        return {
            p: {key: float(si[key][j]) for key in ("S1", "ST", "S1_conf", "ST_conf")}
            for j, p in enumerate(self.paths)
        }

    def probability(self, criterion: str) -> Dict[str, float]:
        """The share of the completed samples that meet ``criterion`` (``back_impacts>=1``,
        ``final_drive.max_force>2e4``: the syntax of ``clunk threshold``, with a mesh prefix
        for one mesh), with its Wilson 95 % interval: ``{"share", "low", "high", "meeting",
        "samples", "failed"}``."""
        output = _native.condition(criterion)
        completed = [o for _, o in self.runs if o is not None]
        if completed and output not in completed[0]:
            raise ValueError(f"criterion {criterion!r}: no output {output!r}; expected one of {sorted(completed[0])}")
        values = [o.get(output) for o in completed]
        return dict(_native.share(criterion, values, len(self.runs) - len(completed)))

    def plot(self, output: str, path: Optional[str] = None) -> Any:
        """A matplotlib figure: ``output`` against each parameter (the completed samples), and
        the Sobol indices as bars for a ``saltelli`` design; saved to ``path`` if given."""
        import matplotlib.pyplot as plt

        bars = self.method == "saltelli" and not self.failed
        panels = len(self.paths) + (1 if bars else 0)
        columns = min(panels, 3)
        rows = math.ceil(panels / columns)
        fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.4 * rows), squeeze=False)
        flat = [ax for row in axes for ax in row]
        y = self.column(output)
        for j, p in enumerate(self.paths):
            points = [(row[j], v) for row, v in zip(self.values, y) if v is not None]
            ax = flat[j]
            ax.scatter([x for x, _ in points], [v for _, v in points], s=6)
            ax.ticklabel_format(style="sci", axis="both", scilimits=(-3, 4))
            ax.set_xlabel(p)
            ax.set_ylabel(output)
            ax.set_title(f"{len(points)} runs", fontsize=8)
        if bars:
            si = self.sobol(output)
            ax = flat[len(self.paths)]
            xs = range(len(self.paths))
            for shift, key in ((-0.2, "S1"), (0.2, "ST")):
                ax.bar(
                    [x + shift for x in xs],
                    [si[p][key] for p in self.paths],
                    0.4,
                    yerr=[si[p][key + "_conf"] for p in self.paths],
                    capsize=3,
                    label=key,
                )
            ax.set_xticks(list(xs))
            ax.set_xticklabels(self.paths, rotation=20, fontsize=6, ha="right")
            ax.set_title(f"Sobol indices of {output} (95 % intervals)", fontsize=9)
            ax.legend()
        for ax in flat[panels:]:
            ax.set_visible(False)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path)
        return fig
