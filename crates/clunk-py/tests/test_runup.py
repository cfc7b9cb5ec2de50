"""clunk.runup: the command line's run-up, value for value, and its arguments checked by
name."""

import csv
import json

import numpy as np
import pytest

import clunk
from test_clunk import FIXTURES, IP_B1MM, cli

BENCH = FIXTURES / "rattle_bench.json"


def test_runup_is_the_command_lines(tmp_path):
    out, doc = tmp_path / "runup.csv", tmp_path / "runup.json"
    done = cli(
        "runup", BENCH, "--rpm", "1000:2000:3", "--orders", "2,4", "--settle-max", "2",
        "--out", out, "--json", doc,
    )
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    got = clunk.runup(BENCH, orders=[2, 4], rpm=(1000, 2000, 3), settle_max=2)
    assert got.columns == list(rows[0])
    assert len(rows) == 3
    for name in rows[0]:
        for j, row in enumerate(rows):
            if name in ("settled_by", "failure"):
                assert got[name][j] == row[name], name
            elif name == "settled":
                assert bool(got[name][j]) == (row[name] == "true")
            else:
                assert got[name][j] == float(row[name]), (name, j)
    assert got.document == json.loads(doc.read_text())
    frame = got.to_pandas()
    assert list(frame.columns) == got.columns
    spectrum = got.spectrum("mesh.force")
    assert spectrum.shape == (3, len(got.spectrum_orders))
    # The spectrum holds the cut's orders: order 2 is its fourth line (orders of 1/2).
    k = list(got.spectrum_orders).index(2.0)
    assert np.allclose(spectrum[:, k], got["mesh.force_order2"], rtol=1e-12)


def test_runup_refuses_bad_arguments_by_name():
    cases = [
        (dict(orders=[2], rpm=[1000.0], settle_tol=2.0), "settle_tol"),
        (dict(orders=[2], rpm=[1000.0], mode="sideways"), "mode"),
        (dict(orders=[2]), "rpm"),
        (dict(orders=[0.0], rpm=[1000.0]), "orders"),
        (dict(orders=[2], rpm=(0, 1000, 3)), "rpm"),
        (dict(orders=[2], mode="ramp"), "drives[0].speed"),
    ]
    for kwargs, path in cases:
        with pytest.raises(clunk.ModelError) as e:
            clunk.runup(BENCH, **kwargs)
        assert e.value.path == path, (kwargs, str(e.value))
    with pytest.raises(clunk.ModelError, match="drives: expected a drive"):
        clunk.runup(IP_B1MM, orders=[2], rpm=[1000.0])
