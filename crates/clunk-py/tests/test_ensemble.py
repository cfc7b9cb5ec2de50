"""``clunk.ensemble`` against ``clunk sample``, against closed forms (the Ishigami function's
Sobol indices) and against itself across executors, chunks and a real Dask cluster."""

import concurrent.futures
import csv
import json
import math
import pathlib
import subprocess
import warnings

import numpy as np
import pytest

import clunk
from clunk._ensemble import Ensemble

from test_clunk import FIXTURES, IP_B1MM, cli

IP_TIP = FIXTURES / "ip_tip.json"


def short(path: pathlib.Path, t_end: float) -> dict:
    """A fixture as a dict, run to ``t_end`` (s) only."""
    model = json.loads(path.read_text())
    model["solver"]["t_end"] = t_end
    return model


TOLERANCES = {
    "meshes[0].backlash": clunk.TruncNormal(1e-3, 2e-4, 5e-4, 1.5e-3),
    "loads[0].signal.values[1]": clunk.Uniform(-0.45, 0.2),
}


def test_the_design_is_the_one_clunk_sample_writes(tmp_path):
    for method in ("lhs", "sobol", "random", "saltelli"):
        out = tmp_path / f"{method}.csv"
        args = ["sample", IP_TIP, "--n", "16", "--method", method, "--seed", "5", "--out", out]
        for path, dist in TOLERANCES.items():
            args += ["--param", f"{path}={dist}"]
        done = cli(*args)
        assert done.returncode == 0, done.stderr
        with open(out, newline="") as f:
            rows = list(csv.reader(f))
        assert rows[0] == ["sample", *TOLERANCES]
        values, _ = clunk._native.design(
            str(IP_TIP), [(p, str(d)) for p, d in TOLERANCES.items()], 16, method, 5, []
        )
        # Shortest round-trip text reads back to the very double.
        assert [[float(x) for x in r[1:]] for r in rows[1:]] == values, method


def ishigami(x: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_sobol_indices_of_the_ishigami_function_match_their_closed_forms():
    # The design of three numbers of a model, each uniform on [-pi, pi], evaluated through the
    # Ishigami function instead of a run: the design's row order against SALib's analysis.
    paths = ["loads[0].signal.value", "meshes[0].damping", "springs[0].stiffness"]
    pi = math.pi
    params = [(p, str(clunk.Uniform(-pi, pi))) for p in paths]
    values, notes = clunk._native.design(str(IP_B1MM), params, 4096, "saltelli", 0, [])
    assert notes == [] and len(values) == 4096 * 5
    y = ishigami(np.array(values))
    runs = [(None, {"y": float(v)}) for v in y]
    si = Ensemble(paths, "saltelli", 4096, 0, values, runs, None).sobol("y")
    # Closed forms (Ishigami & Homma 1990; Sobol' & Levitan 1999), a = 7, b = 0.1.
    a, b = 7.0, 0.1
    d = a**2 / 8 + b * pi**4 / 5 + b**2 * pi**8 / 18 + 0.5
    v1, v2, vt3 = 0.5 * (1 + b * pi**4 / 5) ** 2, a**2 / 8, 8 * b**2 * pi**8 / 225
    exact = {
        paths[0]: (v1 / d, (v1 + vt3) / d),
        paths[1]: (v2 / d, v2 / d),
        paths[2]: (0.0, vt3 / d),
    }
    for p, (s1, st) in exact.items():
        # SALib's bootstrap half-widths are 95 % intervals: twice that is about 4 sd.
        assert abs(si[p]["S1"] - s1) < 2 * si[p]["S1_conf"], (p, si[p], s1)
        assert abs(si[p]["ST"] - st) < 2 * si[p]["ST_conf"], (p, si[p], st)


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    )
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_results_are_the_same_to_the_bit_whatever_the_executor(dask_client):
    model = short(IP_TIP, 3.5)
    serial = clunk.ensemble(model, TOLERANCES, 24, seed=3).to_pandas()
    assert (serial["status"] == "completed").all()
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        threads = clunk.ensemble(model, TOLERANCES, 24, seed=3, executor=pool, chunk=5)
    on_dask = clunk.ensemble(model, TOLERANCES, 24, seed=3, executor=dask_client, chunk=7)
    for other in (threads.to_pandas(), on_dask.to_pandas()):
        assert other.columns.tolist() == serial.columns.tolist()
        for name in serial.columns:
            a, b = serial[name].tolist(), other[name].tolist()
            assert [str(x) for x in a] == [str(x) for x in b], name
    # And the samples are those of the design, in sample order.
    assert serial["sample"].tolist() == list(range(24))


def test_failed_samples_are_recorded_and_the_others_complete():
    model = short(IP_TIP, 3.5)
    params = {"meshes[0].backlash": clunk.Uniform(-3e-4, 1.5e-3)}
    ens = clunk.ensemble(model, params, 20, method="random", seed=1)
    df = ens.to_pandas()
    negative = df["meshes[0].backlash"] < 0
    assert 0 < negative.sum() < 20
    assert (df["status"][negative] == "failed").all()
    assert (df["status"][~negative] == "completed").all()
    assert all("meshes[0].backlash" in e for e in df["error"][negative])
    assert ens.failed == [int(k) for k in df["sample"][negative]]
    assert df["impacts"][negative].isna().all()
    # The share of drivelines that clunk, among those that ran.
    share = ens.probability("back_impacts>=1")
    completed = df[~negative]
    meeting = int((completed["back_impacts"] >= 1).sum())
    assert (share["meeting"], share["samples"], share["failed"]) == (
        meeting, len(completed), int(negative.sum()),
    )
    assert share["low"] <= share["share"] <= share["high"]
    assert share["share"] == meeting / len(completed)
    per_mesh = ens.probability("mesh.back_impacts>=1")
    assert per_mesh["meeting"] == meeting
    with pytest.raises(ValueError, match="no output"):
        ens.probability("gear.back_impacts>=1")
    with pytest.raises(ValueError, match="saltelli"):
        ens.sobol("impacts")
    # Every sample invalid: no share to give.
    none = clunk.ensemble(model, {"meshes[0].backlash": clunk.Uniform(-2e-3, -1e-3)}, 4)
    assert none.failed == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="no sample completed"):
        none.probability("back_impacts>=1")


def test_bad_designs_raise_naming_what_is_wrong():
    for params, n, says in [
        ({"meshes[0].backlash": clunk.Uniform(2e-3, 1e-3)}, 8, "params: expected lo < hi"),
        ({"meshes[0].backlash": clunk.LogUniform(0.0, 1e-3)}, 8, "params: expected lo > 0"),
        ({"meshes[0].backlash": clunk.Normal(1e-3, 0.0)}, 8, "params: expected sd > 0"),
        ({"meshes[9].backlash": clunk.Normal(1e-3, 1e-4)}, 8, "params: expected"),
        ({"meshes[0].backlash": clunk.Normal(1e-3, 1e-4)}, 0, "n: expected 1 to"),
    ]:
        # Named as the keyword arguments of clunk.ensemble, not the flags of clunk sample.
        with pytest.raises(clunk.ModelError, match=re_escape(says)) as raised:
            clunk.ensemble(str(IP_TIP), params, n)
        assert "--" not in str(raised.value)
        assert raised.value.path == says.split(":")[0]
    with pytest.raises(clunk.ModelError, match="correlate: expected"):
        clunk.ensemble(
            str(IP_TIP), TOLERANCES, 8,
            correlate={("meshes[0].backlash", "loads[0].signal.values[1]"): 1.5},
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        clunk.ensemble(short(IP_TIP, 0.5), TOLERANCES, 3, method="sobol")
    assert any("power of 2" in str(w.message) for w in caught)


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_the_figure_has_a_panel_per_parameter_and_the_sobol_bars(tmp_path):
    pytest.importorskip("matplotlib")
    model = short(IP_TIP, 3.0)
    ens = clunk.ensemble(model, TOLERANCES, 8, method="saltelli", seed=2)
    assert len(ens.runs) == 8 * 4
    fig = ens.plot("max_force", path=str(tmp_path / "f.png"))
    assert len([a for a in fig.axes if a.get_visible()]) == len(TOLERANCES) + 1
    assert (tmp_path / "f.png").stat().st_size > 1000
