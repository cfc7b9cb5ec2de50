"""clunk.orbits: the command line's branches, value for value, the multipliers as complex
arrays, and its arguments checked by name."""

import csv
import json

import numpy as np
import pytest

import clunk
from test_clunk import FIXTURES, IP_B1MM, cli

IP_FRF = FIXTURES / "ip_frf.json"


def test_orbits_are_the_command_lines(tmp_path):
    out, doc = tmp_path / "orbits.csv", tmp_path / "orbits.json"
    done = cli("orbits", IP_FRF, "--load", "0", "--freq", "10:32:12", "--out", out, "--json", doc)
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    got = clunk.orbits(IP_FRF, 0, (10, 32, 12))
    assert got.columns == list(rows[0])
    for name in rows[0]:
        for j, row in enumerate(rows):
            if name in ("grid", "stable"):
                assert bool(got[name][j]) == (row[name] == "true"), (name, j)
            elif name in ("bifurcation", "regime", "mesh.regime", "mesh.poincare_delta"):
                assert got[name][j] == row[name], (name, j)
            elif row[name] == "":
                assert np.isnan(got[name][j]), (name, j)
            else:
                assert got[name][j] == float(row[name]), (name, j)
    assert got.document == json.loads(doc.read_text())
    # An orbit is stable when all its multipliers lie inside the unit circle.
    for mu, stable in zip(got.multipliers(), got["stable"]):
        assert len(mu) == 4
        assert (np.abs(mu).max() < 1.0) == stable
    folds = [f for f, b in zip(got["bifurcation_hz"], got["bifurcation"]) if b == "fold"]
    assert len(folds) == 2
    frame = got.to_pandas()
    assert list(frame.columns) == got.columns


def test_orbits_refuse_bad_arguments_by_name():
    cases = [
        (dict(load=3, freq=(4, 34)), "load"),
        (dict(load=0, freq=(34, 4)), "freq"),
        (dict(load=0, freq=(4, 34), start=40.0), "start"),
        (dict(load=0, freq=(4, 34), period_multiple=0), "period_multiple"),
        (dict(load=0, freq=(4, 34), tol=0.5), "tol"),
    ]
    for kwargs, path in cases:
        with pytest.raises(clunk.ModelError) as e:
            clunk.orbits(IP_FRF, **kwargs)
        assert e.value.path == path, (kwargs, str(e.value))
    with pytest.raises(clunk.ModelError, match=r"loads\[0\].signal: expected a harmonic"):
        clunk.orbits(IP_B1MM, 0, (4, 34))
