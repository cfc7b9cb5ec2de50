"""The Python package against the command line and against itself.

The command line's results are the reference: both front ends run the same engine, so every
number must agree to the last bit (floats written in shortest round-trip form read back to
the same double). ``CLUNK_BIN`` names the ``clunk`` program; by default the workspace's
release build, ``target/release/clunk``.
"""

import concurrent.futures
import copy
import csv
import json
import math
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import clunk

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
IP_B1MM = FIXTURES / "ip_b1mm.json"
IP_TIP = FIXTURES / "ip_tip.json"
DRIVELINE = FIXTURES / "driveline_tip_in.json"


def clunk_bin() -> str:
    path = os.environ.get("CLUNK_BIN", str(ROOT / "target" / "release" / "clunk"))
    if not pathlib.Path(path).is_file():
        pytest.fail(
            f"the clunk program is not at {path}: build it (cargo build --release) "
            "or set CLUNK_BIN"
        )
    return path


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [clunk_bin(), *map(str, args)], cwd=ROOT, capture_output=True, text=True
    )


def read_csv(path: pathlib.Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return header, {name: data[:, j] for j, name in enumerate(header)}


def load(path: pathlib.Path) -> dict:
    return json.loads(path.read_text())


def test_the_version_is_the_programs():
    done = cli("--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["clunk", clunk.__version__]
    assert clunk.__version__.count(".") == 2


def test_a_run_equals_the_command_lines_csv_to_the_last_bit(tmp_path):
    out, summary = tmp_path / "ip_b1mm.csv", tmp_path / "summary.json"
    done = cli("simulate", IP_B1MM, "--out", out, "--summary", summary)
    assert done.returncode == 0, done.stderr
    header, columns = read_csv(out)
    result = clunk.simulate(IP_B1MM)
    assert result.columns == header
    for name in header:
        assert np.array_equal(result[name], columns[name]), name
    assert result["mesh.delta"].dtype == np.float64
    expected = load(summary)
    got = dict(result.summary)
    for s in (expected, got):
        s.pop("wall_time_s")
    assert got == expected


def test_the_driveline_elements_columns_equal_the_command_lines(tmp_path):
    out = tmp_path / "driveline.csv"
    done = cli("simulate", DRIVELINE, "--out", out)
    assert done.returncode == 0, done.stderr
    header, columns = read_csv(out)
    result = clunk.simulate(DRIVELINE)
    assert result.columns == header
    for name in ("clutch_damper.angle", "clutch_damper.torque", "clutch_damper.stage",
                 "clutch_damper.slip", "rolling_resistance.torque", "rolling_resistance.slip"):
        assert name in header, name
        assert np.array_equal(result[name], columns[name]), name
    # The car rolls throughout: its friction slides forward at its level.
    assert set(result["rolling_resistance.slip"][1:]) == {1.0}
    assert np.allclose(result["rolling_resistance.torque"][1:], 55.0)
    # The clutch visits both sides of its curve: coast in overrun, drive after the tip-in.
    assert result["clutch_damper.stage"].min() < 0 < result["clutch_damper.stage"].max()


def test_keyword_settings_are_the_command_lines_flags(tmp_path):
    out = tmp_path / "la.csv"
    done = cli(
        "simulate", IP_TIP, "--out", out, "--dt", "2e-4", "--t-end", "3",
        "--scheme", "linear-acceleration",
    )
    assert done.returncode == 0, done.stderr
    header, columns = read_csv(out)
    result = clunk.simulate(IP_TIP, dt=2e-4, t_end=3.0, scheme="linear_acceleration")
    assert result.summary["scheme"] == "linear_acceleration"
    assert result.summary["beta"] == pytest.approx(1.0 / 6.0, rel=1e-15)
    for name in header:
        assert np.array_equal(result[name], columns[name]), name


def test_a_dict_model_runs_as_its_file():
    from_file = clunk.simulate(IP_TIP)
    model = load(IP_TIP)
    from_dict = clunk.simulate(model)
    assert from_dict.columns == from_file.columns
    for name in from_file:
        assert np.array_equal(from_dict[name], from_file[name]), name
    assert from_dict.meshes == from_file.meshes


def test_every_and_the_energy_account():
    result = clunk.simulate(IP_TIP, every=100, energy=True)
    steps = result.summary["steps"]
    grid = [t for t in result["t"] if abs(t / 1e-4 - round(t / 1e-4)) < 1e-6]
    # every 100th grid step and the last, plus the located events between them
    assert len(grid) >= steps // 100
    assert result.energy is not None
    residual = np.abs(result.energy["residual"]).max()
    assert residual <= 1e-9 * max(np.abs(result.energy["external_work"]).max(), 1.0)
    assert clunk.simulate(IP_TIP, every=0).columns == []


def test_to_pandas_and_the_episode_table():
    pd = pytest.importorskip("pandas")
    result = clunk.simulate(IP_TIP)
    frame = result.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert frame.index.name == "t"
    assert np.array_equal(frame["mesh.force"].to_numpy(), result["mesh.force"])
    episodes = result.episodes()
    assert len(episodes) == sum(len(m["episodes"]) for m in result.meshes)
    assert set(episodes["mesh"]) == {"mesh"}


def invalid_fixtures():
    return sorted((FIXTURES / "invalid").glob("*.json"))


def test_a_bad_field_raises_model_error_with_its_path():
    model = load(IP_B1MM)
    model["meshes"][0]["backlash"] = -1e-3
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(model)
    e = caught.value
    assert isinstance(e, ValueError)
    assert e.path == "meshes[0].backlash"
    assert "backlash" in str(e) and e.expected
    assert e.found == "-0.001"
    assert (e.path, e.expected, e.found) in e.issues


@pytest.mark.parametrize("path", invalid_fixtures(), ids=lambda p: p.stem)
def test_every_invalid_fixture_names_what_the_command_line_names(path):
    """Each invalid model is refused with the field path the command line gives it."""
    done = cli("simulate", path, "--out", os.devnull)
    assert done.returncode == 2, done.stderr
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(path)
    e = caught.value
    # Both messages come from the same error: the library's is the program's last line.
    assert str(e).strip() in done.stderr, (str(e), done.stderr)
    if e.path:
        assert e.path in done.stderr


def test_settings_and_arguments_are_checked_by_name(tmp_path):
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(IP_B1MM, dt=0.0)
    assert (caught.value.path, caught.value.found) == ("dt", "0")
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(IP_B1MM, scheme="central_difference")
    assert caught.value.path == "scheme"
    assert "linear_acceleration" in caught.value.expected
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(tmp_path / "missing.json")
    assert "missing.json" in str(caught.value)
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(42)
    assert caught.value.path == "model"
    sim = clunk.Simulation(IP_B1MM)
    with pytest.raises(clunk.ModelError) as caught:
        sim.set_load("flywheel", 1.0)
    assert caught.value.path == "dof" and "gear_in" in caught.value.expected
    with pytest.raises(clunk.ModelError) as caught:
        sim.advance_to(-1.0)
    assert caught.value.path == "t"


def test_a_run_known_unstable_is_refused_unless_allowed_with_its_warning():
    """Linear acceleration is stable only for omega dt <= 2 sqrt(3) (Geradin & Rixen 7.3):
    past it the run is refused before its first step, the stable dt named, and the
    plausibility warnings come through Python's warnings module with their codes."""
    omega = clunk.simulate(IP_B1MM, t_end=1e-3).summary["omega_max"]
    dt = 1.01 * 2.0 * np.sqrt(3.0) / omega
    with pytest.warns(clunk.PlausibilityWarning) as warned:
        with pytest.raises(clunk.SimulationError) as caught:
            clunk.simulate(IP_B1MM, scheme="linear_acceleration", dt=dt)
    codes = [str(w.message).split(":")[0] for w in warned]
    assert codes == ["coarse_step", "unstable_scheme"]
    assert issubclass(clunk.PlausibilityWarning, UserWarning)
    message = str(caught.value)
    assert "run refused before its first step" in message
    stable = float(message.split("dt below ")[1].split(" s")[0])
    assert stable == pytest.approx(2.0 * np.sqrt(3.0) / omega, rel=1e-3)
    assert "allow_unstable=True" in message
    summary = caught.value.result.summary
    assert summary["integrator_steps"] == 0 and summary["t_reached"] == 0.0
    assert [w["code"] for w in summary["warnings"]] == codes
    with pytest.warns(clunk.PlausibilityWarning):
        allowed = clunk.simulate(
            IP_B1MM, scheme="linear_acceleration", dt=dt, t_end=0.5, allow_unstable=True
        )
    assert allowed.summary["status"] == "completed"
    with pytest.warns(clunk.PlausibilityWarning), pytest.raises(clunk.SimulationError):
        clunk.Simulation(IP_B1MM, scheme="linear_acceleration", dt=dt).advance_to(0.1)


def test_a_sound_model_warns_of_nothing():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = clunk.simulate(IP_B1MM, t_end=0.01)
    assert result.summary["warnings"] == []


def test_a_failed_run_raises_simulation_error_with_what_it_recorded():
    """Let go past the limit at five times it, the run grows without bound and is stopped,
    keeping its history."""
    omega = clunk.simulate(IP_B1MM, t_end=1e-3).summary["omega_max"]
    dt = 5.0 * 2.0 * np.sqrt(3.0) / omega
    with pytest.raises(clunk.SimulationError) as caught, pytest.warns(clunk.PlausibilityWarning):
        clunk.simulate(
            IP_B1MM, scheme="linear_acceleration", dt=dt, locate=False, allow_unstable=True
        )
    e = caught.value
    assert not isinstance(e, ValueError)
    assert "ip_b1mm" in str(e)
    partial = e.result
    assert partial.summary["status"] == "failed"
    assert partial.summary["error"] == str(e)
    t = partial["t"]
    assert 0 < len(t) and t[-1] < partial.summary["t_end"]
    assert np.all(np.isfinite(partial["mesh.delta"]))


def test_stepping_in_pieces_reproduces_a_whole_run():
    whole = clunk.simulate(IP_TIP)
    sim = clunk.Simulation(IP_TIP)
    assert sim.dofs == ["gear_in", "gear_out"]
    dt = whole.summary["dt"]
    # Pieces of whole grid steps: the same steps as the whole run, to the bit.
    n = whole.summary["steps"]
    for k in range(997, n, 997):
        sim.advance_to(k * dt)
    sim.advance_to(whole.summary["t_end"])
    state = sim.state
    assert state["t"] == whole["t"][-1]
    for i, dof in enumerate(sim.dofs):
        assert state["u"][i] == whole[f"{dof}.u"][-1]
        assert state["v"][i] == whole[f"{dof}.v"][-1]
        assert state["a"][i] == whole[f"{dof}.a"][-1]
    assert sim.values()["mesh.delta"] == whole["mesh.delta"][-1]
    assert sim.report == whole.meshes


def _stepped(sim, times):
    for t in times:
        sim.advance_to(t)
    return sim


def _same_run(a, b):
    """Two simulations at the same point with the same numbers, to the bit."""
    sa, sb = a.state, b.state
    assert sa["t"] == sb["t"]
    for q in ("u", "v", "a"):
        assert np.array_equal(sa[q], sb[q]), q
    assert a.values() == b.values()
    assert a.report == b.report


def test_a_snapshot_restored_and_a_pickled_simulation_step_on_to_the_bit():
    """The driveline, whose clutch and friction carry history: saved at 1.0 s into its
    tip-in, stepped on, set back and stepped again; pickled and unpickled; its snapshot
    pickled and restored into a fresh simulation. Every copy ends where stepping on without a
    stop ends."""
    import pickle

    times = [0.25 * k for k in range(1, 10)]
    straight = _stepped(clunk.Simulation(DRIVELINE), times)
    sim = _stepped(clunk.Simulation(DRIVELINE), times[:4])
    saved = sim.snapshot()
    assert saved.t == times[3] and saved.model == "driveline_tip_in"
    copied = pickle.loads(pickle.dumps(sim))
    _stepped(sim, times[4:7])
    sim.set_load("engine", 500.0)
    sim.restore(saved)
    _same_run(_stepped(sim, times[4:]), straight)
    _same_run(_stepped(copied, times[4:]), straight)
    fresh = clunk.Simulation(DRIVELINE)
    fresh.restore(pickle.loads(pickle.dumps(saved)))
    _stepped(fresh, times[4:])
    assert np.array_equal(fresh.state["u"], straight.state["u"])
    assert clunk.Snapshot.from_bytes(bytes(saved)).t == saved.t


def test_a_foreign_snapshot_raises_model_error():
    saved = _stepped(clunk.Simulation(IP_B1MM), [0.1]).snapshot()
    with pytest.raises(clunk.ModelError, match="ip_b1mm"):
        clunk.Simulation(IP_TIP).restore(saved)
    with pytest.raises(clunk.ModelError, match="not a clunk snapshot"):
        clunk.Snapshot.from_bytes(b"not a snapshot")


def test_a_load_set_from_python_equals_the_same_load_in_the_file():
    model = load(IP_B1MM)
    (in_file,) = [l for l in model["loads"] if l["dof"] == "gear_in"]
    assert in_file["signal"]["kind"] == "constant"
    torque = in_file["signal"]["value"]
    without = copy.deepcopy(model)
    without["loads"] = [l for l in model["loads"] if l is not in_file]
    whole = clunk.simulate(model)
    sim = clunk.Simulation(without)
    sim.set_load("gear_in", torque)
    sim.advance_to(model["solver"]["t_end"])
    state = sim.state
    for i, dof in enumerate(sim.dofs):
        assert state["u"][i] == whole[f"{dof}.u"][-1], dof
        assert state["v"][i] == whole[f"{dof}.v"][-1], dof
    assert sim.report[0]["impacts"] == whole.meshes[0]["impacts"]


def test_a_load_that_replaces_the_files_equals_that_load_in_the_file():
    """ip_tip's tip-in and tip-out on gear_in replaced from the start by a constant torque:
    the run is the one of a file with that constant torque (and ip_tip's steps, since the
    dropped signal's breakpoint at 2.5 s is still stepped on: a grid point)."""
    model = load(IP_TIP)
    constant = copy.deepcopy(model)
    (tip,) = [l for l in constant["loads"] if l["dof"] == "gear_in"]
    tip["signal"] = {"kind": "constant", "value": 0.2}
    whole = clunk.simulate(constant)
    sim = clunk.Simulation(model)
    sim.set_load("gear_in", 0.2, replace=True)
    sim.advance_to(model["solver"]["t_end"])
    for i, dof in enumerate(sim.dofs):
        assert sim.state["u"][i] == whole[f"{dof}.u"][-1], dof
        assert sim.state["v"][i] == whole[f"{dof}.v"][-1], dof
    assert sim.report == whole.meshes


def test_a_controller_closes_a_loop_around_the_drivetrain():
    """A proportional-derivative torque on the driver against its own speed: the loop runs
    in Python, the drivetrain in clunk, one communication step at a time."""
    sim = clunk.Simulation(IP_TIP, t_end=1.0)
    dt = 1e-3
    for k in range(1, 1001):
        v = sim.state["v"][0]
        sim.set_load("gear_in", -0.5 * v)
        sim.advance_to(k * dt)
    assert sim.t == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.isfinite(sim.state["u"]))


def test_threshold_is_the_command_lines():
    args = ("loads[0].signal.values[1]", 0.0, 0.45, "back_impacts>=1")
    done = cli(
        "threshold", IP_TIP, "--param", args[0], "--range", args[1], args[2],
        "--criterion", args[3], "--tol", "1e-3", "--json",
    )
    assert done.returncode == 0, done.stderr
    expected = json.loads(done.stdout)
    got = clunk.threshold(IP_TIP, *args, tol=1e-3)
    assert got["threshold"] == expected["threshold"]
    assert got["probes"] == expected["probes"]
    assert got["bracket"] == expected["bracket"]


def test_sweep_is_the_command_lines(tmp_path):
    out = tmp_path / "sweep.csv"
    done = cli(
        "sweep", IP_TIP, "--param", "loads[0].signal.values[1]=-0.45:-0.05:5",
        "--param", "meshes[0].backlash=5e-4:1e-3:2", "--out", out, "--jobs", "2",
    )
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    got = clunk.sweep(
        IP_TIP,
        {
            # the command line's LO:HI:N values: the decimals LO + (HI - LO) i / (N - 1),
            # each rounded once (a float formula gives -0.14999999999999997 for -0.15)
            "loads[0].signal.values[1]": [-0.45, -0.35, -0.25, -0.15, -0.05],
            "meshes[0].backlash": [5e-4, 1e-3],
        },
        jobs=2,
    )
    assert len(got["run"]) == len(rows) == 10
    for name in rows[0]:
        for j, row in enumerate(rows):
            if name in ("status", "error"):
                assert got[name][j] == row[name], name
            elif row[name]:
                assert got[name][j] == float(row[name]), (name, j)
            else:
                assert np.isnan(got[name][j]), (name, j)
    assert set(got["status"]) == {"completed"}


def test_runs_in_threads_release_the_gil_and_run_in_parallel():
    """While the engine integrates in one thread, Python code runs in another: a run that
    held the GIL would let no Python bytecode execute until it returned, so a thread that
    notes the time every millisecond would note nothing inside the run. Then two runs in two
    threads finish sooner than the same two one after the other, measured in the same test
    (a ratio, so that a loaded machine slows both alike)."""
    model = load(IP_B1MM)
    model["solver"]["dt"] = 2e-6
    model["output"] = {"every": 0}
    noted = []
    stop = threading.Event()

    def note():
        while not stop.is_set():
            noted.append(time.perf_counter())
            time.sleep(1e-3)

    noter = threading.Thread(target=note)
    noter.start()
    try:
        time.sleep(0.05)
        start = time.perf_counter()
        clunk.simulate(model)
        end = time.perf_counter()
    finally:
        stop.set()
        noter.join()
    assert end - start > 0.2, "the run is too short to tell"
    # A note in every quarter of the run, away from its ends (a switch interval is 5 ms).
    quarter = (end - start) / 4
    for k in range(4):
        lo, hi = start + k * quarter + 0.01, start + (k + 1) * quarter - 0.01
        inside = [t for t in noted if lo < t < hi]
        assert inside, f"no Python ran in quarter {k + 1} of the run: the GIL was held"

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if (cores or 1) < 2:
        return
    # The best of three attempts: a machine busy with other work can slow one attempt's
    # concurrent half more than its sequential half, but an engine that held the GIL would
    # show no speedup in any attempt.
    speedups = []
    for _ in range(3):
        t0 = time.perf_counter()
        sequential = [clunk.simulate(model), clunk.simulate(model)]
        t1 = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            concurrent_runs = list(pool.map(clunk.simulate, [model, model]))
        t2 = time.perf_counter()
        assert concurrent_runs[0].meshes == concurrent_runs[1].meshes == sequential[0].meshes
        speedups.append((t1 - t0) / (t2 - t1))
        if speedups[-1] > 1.25:
            break
    assert max(speedups) > 1.25, (
        f"two runs in two threads against the same two one after the other: speedups "
        f"{[round(x, 2) for x in speedups]} in three attempts: they did not run in parallel"
    )


IP_FRF = FIXTURES / "ip_frf.json"


def test_modes_are_the_command_lines():
    done = cli("modes", IP_B1MM, "--json")
    assert done.returncode == 0, done.stderr
    assert clunk.modes(IP_B1MM) == json.loads(done.stdout)
    given = clunk.modes(IP_B1MM, regimes=[{"mesh": 0}])
    assert [r["kind"] for r in given["regimes"]] == ["given"]
    assert given["regimes"][0]["contacts"] == {"mesh": 0}
    assert given["regimes"][0]["modes"][0]["frequency_hz"] == 0.0


def test_modes_refuse_an_unknown_mesh():
    with pytest.raises(clunk.ModelError, match="--regime"):
        clunk.modes(IP_B1MM, regimes=[{"wheel": 1}])


def test_frf_is_the_command_lines(tmp_path):
    out, doc = tmp_path / "frf.csv", tmp_path / "frf.json"
    done = cli(
        "frf", IP_FRF, "--load", "0", "--freq", "25:35:3", "--out", out, "--json", doc
    )
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    got = clunk.frf(IP_FRF, 0, [25.0, 30.0, 35.0])
    assert len(got["frequency_hz"]) == len(rows) == 6
    for name in rows[0]:
        for j, row in enumerate(rows):
            if name in ("direction", "regime") or name.endswith(".regime"):
                assert got[name][j] == row[name], name
            elif name.endswith(".poincare_delta"):
                expected = [float(x) for x in row[name].split()]
                assert got[name][j].tolist() == expected, (name, j)
            elif row[name] == "aperiodic":
                assert np.isnan(got[name][j])
            else:
                assert got[name][j] == float(row[name]), (name, j)
    assert got.hysteresis == load(doc)["hysteresis"]
    assert got.points == load(doc)["points"]
    frame = got.to_pandas()
    assert list(frame.columns) == got.columns


def test_frf_refuses_bad_arguments_by_name():
    with pytest.raises(clunk.ModelError) as e:
        clunk.frf(IP_FRF, 0, [10.0, 20.0], directions="sideways")
    assert e.value.path == "directions"
    with pytest.raises(clunk.ModelError) as e:
        clunk.frf(IP_FRF, 0, [20.0, 10.0])
    assert e.value.path == "frequencies"
    with pytest.raises(clunk.ModelError, match="loads\\[0\\].signal: expected a harmonic"):
        clunk.frf(IP_B1MM, 0, [10.0, 20.0])
    with pytest.raises(clunk.ModelError, match="--load 4"):
        clunk.frf(IP_FRF, 4, [10.0, 20.0])


def test_a_nan_in_a_dict_is_named_by_its_path_and_value():
    """JSON has no NaN: a dict's NaN is reported at its field, as NaN, with no line or column
    of the package's own JSON text."""
    model = json.loads(IP_B1MM.read_text())
    model["meshes"][0]["backlash"] = math.nan
    with pytest.raises(clunk.ModelError) as caught:
        clunk.simulate(model)
    e = caught.value
    assert e.path == "meshes[0].backlash"
    assert "found NaN: JSON has no NaN or infinity" in e.found
    assert "line" not in e.found and "line" not in str(e)
