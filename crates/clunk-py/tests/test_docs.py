"""The examples of docs/python.md run as written, in order, in one namespace (as a notebook
runs its cells), from a scratch folder that sees the repository's fixtures: a page whose code
no longer runs fails here. Blocks marked ``text`` (the cluster example) are not run."""

import os
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
PAGE = ROOT / "docs" / "python.md"


def blocks(page=PAGE):
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def test_the_python_page_runs(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    (tmp_path / "fixtures").symlink_to(ROOT / "fixtures")
    monkeypatch.chdir(tmp_path)
    code = blocks()
    assert len(code) >= 5, "the page lost its examples"
    namespace = {}
    for i, block in enumerate(code):
        exec(compile(block, f"{PAGE.name}, block {i + 1}", "exec"), namespace)
    assert (tmp_path / "ip_tip_python.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "back-flank impacts below" in printed
    # The figure the page shows is the one its code makes (regenerate by running the page's
    # blocks from the repository root's docs/figures).
    assert (ROOT / "docs" / "figures" / "ip_tip_python.png").is_file()


def test_a_sweep_function_runs_in_worker_processes():
    """The cluster example's pattern: a module-level function of a torque, run by worker
    processes that have nothing but the package."""
    import concurrent.futures

    from _sweep_worker import run

    torques = [-0.45, -0.2, 0.0]
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        rows = list(pool.map(run, torques))
    assert [r["torque"] for r in rows] == torques
    # A harder tip-out, more back-flank impacts (the sweep of docs/python.md: 4, 3, 1).
    assert rows[0]["back_impacts"] > rows[1]["back_impacts"] > rows[2]["back_impacts"]


def test_the_ensembles_page_runs(tmp_path, monkeypatch):
    """docs/ensembles.md's Python example, as written: a Saltelli design over the driveline's
    tolerances, its Sobol indices, a share with its interval and the figure."""
    pytest.importorskip("SALib")
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    page = ROOT / "docs" / "ensembles.md"
    (tmp_path / "fixtures").symlink_to(ROOT / "fixtures")
    monkeypatch.chdir(tmp_path)
    code = blocks(page)
    assert len(code) >= 1, "the page lost its example"
    namespace = {}
    for i, block in enumerate(code):
        exec(compile(block, f"{page.name}, block {i + 1}", "exec"), namespace)
    ens = namespace["ens"]
    assert len(ens.runs) == 16 * 5 and not ens.failed
    assert (tmp_path / "tolerances.png").stat().st_size > 10_000
