"""FMUs made by ``clunk fmu``, imported by a real importer (fmpy), against ``clunk simulate``.

The FMU runs the same engine with the model's own steps inside each communication step, so
at communication points that are grid points its outputs are the program's, which the tests
hold to 1e-9 m (the acceptance's figure; the two agree to the bit). ``CLUNK_BIN`` names the
program (default: the workspace's release build); the FMU library is the ``libclunk_fmi.so``
next to it.
"""

import copy
import csv
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[3]
IP_B1MM = ROOT / "fixtures" / "ip_b1mm.json"
TOL = 1e-9


def clunk_bin() -> str:
    path = os.environ.get("CLUNK_BIN", str(ROOT / "target" / "release" / "clunk"))
    if not pathlib.Path(path).is_file():
        pytest.fail(f"the clunk program is not at {path}: build it or set CLUNK_BIN")
    return path


def cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [clunk_bin(), *map(str, args)], cwd=ROOT, capture_output=True, text=True
    )


def package(model: pathlib.Path, out: pathlib.Path, *flags) -> pathlib.Path:
    done = cli("fmu", model, "--out", out, *flags)
    assert done.returncode == 0, done.stderr
    return out


def simulated(model: pathlib.Path, tmp: pathlib.Path) -> dict:
    """The program's time history of ``model``, by column."""
    out = tmp / f"{model.stem}.csv"
    done = cli("simulate", model, "--out", out)
    assert done.returncode == 0, done.stderr
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, j] for j, name in enumerate(rows[0])}


def at_points(history: dict, column: str, times: np.ndarray) -> np.ndarray:
    """``column`` of the program's history at ``times`` (grid rows; event rows skipped)."""
    t = history["t"]
    out = []
    for ti in times:
        (rows,) = np.nonzero(np.abs(t - ti) <= 1e-12 * max(1.0, ti))
        assert len(rows) >= 1, f"no row at t = {ti}"
        out.append(history[column][rows[0]])
    return np.array(out)


def write(tmp: pathlib.Path, name: str, model: dict) -> pathlib.Path:
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(model))
    return path


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_the_model_description_has_no_problem(tmp_path, fmi):
    fmu = package(IP_B1MM, tmp_path / "ip_b1mm.fmu", "--fmi", fmi)
    assert validate_fmu(str(fmu)) == []
    description = fmpy.read_model_description(str(fmu))
    names = {v.name: v for v in description.modelVariables}
    for name, unit in [("gear_in.u", "rad"), ("mesh.delta", "m"), ("mesh.force", "N")]:
        assert names[name].causality == "output"
        assert names[name].unit == unit
    assert names["mesh.contact"].type.startswith("Int")
    assert names["meshes[0].backlash"].causality == "parameter"
    assert float(names["meshes[0].backlash"].start) == 1e-3
    fmpy.dump(str(fmu))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_1_ms_communication_step_gives_the_programs_run(tmp_path, fmi):
    fmu = package(IP_B1MM, tmp_path / "ip_b1mm.fmu", "--fmi", fmi)
    result = simulate_fmu(str(fmu), output_interval=1e-3)
    history = simulated(IP_B1MM, tmp_path)
    t = result["time"]
    assert t[-1] == pytest.approx(5.0)
    for column in ["mesh.delta", "gear_in.u", "gear_out.v", "mesh.force"]:
        expected = at_points(history, column, t)
        scale = 1.0 if column == "mesh.delta" else max(1.0, np.abs(expected).max())
        assert np.abs(result[column] - expected).max() <= TOL * scale, column
    # The impact count at the end is the summary's.
    assert result["mesh.impacts"][-1] == 18
    assert set(np.unique(result["mesh.contact"])) <= {-1, 0, 1}


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_load_fed_as_an_input_signal_is_the_load_in_the_file(tmp_path, fmi):
    model = json.loads(IP_B1MM.read_text())
    (load,) = [l for l in model["loads"] if l["dof"] == "gear_in"]
    torque = load["signal"]["value"]
    without = copy.deepcopy(model)
    without["loads"] = [l for l in without["loads"] if l["dof"] != "gear_in"]
    source = write(tmp_path, "ip_b1mm_input", without)
    fmu = package(source, tmp_path / "input.fmu", "--fmi", fmi, "--input", "gear_in")
    signal = np.array(
        [(0.0, torque), (5.0, torque)], dtype=[("time", float), ("gear_in.load", float)]
    )
    result = simulate_fmu(str(fmu), output_interval=1e-3, input=signal)
    history = simulated(IP_B1MM, tmp_path)
    expected = at_points(history, "mesh.delta", result["time"])
    assert np.abs(result["mesh.delta"] - expected).max() <= TOL


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_parameter_set_at_initialisation_is_the_number_in_the_file(tmp_path, fmi):
    fmu = package(IP_B1MM, tmp_path / "ip_b1mm.fmu", "--fmi", fmi)
    result = simulate_fmu(
        str(fmu), output_interval=1e-3, start_values={"meshes[0].backlash": 5e-4}
    )
    model = json.loads(IP_B1MM.read_text())
    model["meshes"][0]["backlash"] = 5e-4
    history = simulated(write(tmp_path, "ip_b05mm", model), tmp_path)
    expected = at_points(history, "mesh.delta", result["time"])
    assert np.abs(result["mesh.delta"] - expected).max() <= TOL
    # and it is not the file's run
    default = simulated(IP_B1MM, tmp_path)
    assert np.abs(result["mesh.delta"] - at_points(default, "mesh.delta", result["time"])).max() > 1e-5


def test_fmi_3_and_fmi_2_give_the_same_run(tmp_path):
    runs = [
        simulate_fmu(str(package(IP_B1MM, tmp_path / f"v{v}.fmu", "--fmi", v)),
                     output_interval=1e-3, stop_time=1.0)
        for v in ("2", "3")
    ]
    for name in runs[0].dtype.names:
        assert np.array_equal(runs[0][name], runs[1][name]), name


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_errors_reach_the_importer_as_statuses_and_messages(tmp_path, fmi):
    fmu = package(IP_B1MM, tmp_path / "ip_b1mm.fmu", "--fmi", fmi)
    messages = []

    def logger(*args):
        # FMI 2: (environment, instance, status, category, message);
        # FMI 3: (environment, status, category, message).
        status, message = args[-3], args[-1]
        messages.append((status, message.decode()))

    # A parameter that breaks the model's rules: initialisation fails, naming the field.
    with pytest.raises(Exception):
        simulate_fmu(
            str(fmu), start_values={"meshes[0].backlash": -1.0}, logger=logger
        )
    assert (3, "ip_b1mm (FMU): invalid model:\n  meshes[0].backlash: expected a finite "
            "number >= 0, found -1") in messages, messages
    # A run past the model's end: the step fails with the times in the message.
    messages.clear()
    with pytest.raises(Exception):
        simulate_fmu(str(fmu), stop_time=6.0, set_stop_time=False, logger=logger,
                     output_interval=0.5)
    assert (3, "ip_b1mm: cannot advance to t = 5.5 s from t = 5 s (the run ends at 5 s)") \
        in messages, messages


def test_bad_packaging_requests_are_refused(tmp_path):
    adaptive = json.loads(IP_B1MM.read_text())
    adaptive["solver"]["adaptive"] = {"tol": 1e-6, "dt_min": 1e-8, "dt_max": 1e-3}
    done = cli("fmu", write(tmp_path, "adaptive", adaptive), "--out", tmp_path / "a.fmu")
    assert done.returncode == 2 and "solver.adaptive: expected none" in done.stderr, done.stderr
    for flags, needle in [
        (["--input", "flywheel"], "--input flywheel: expected one of the model's DOFs"),
        (["--output", "mesh.torque"], "--output mesh.torque: expected one of"),
        (["--library", str(tmp_path / "none.so")], "cannot read the FMU library"),
    ]:
        done = cli("fmu", IP_B1MM, "--out", tmp_path / "x.fmu", *flags)
        assert done.returncode == 2, (flags, done.stderr)
        assert needle in done.stderr, done.stderr
        assert not (tmp_path / "x.fmu").exists()


class Slave:
    """An FMU instance driven step by step through fmpy's low-level classes."""

    def __init__(self, fmu: pathlib.Path, fmi: str, name: str = "a"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        md = read_model_description(str(fmu))
        self.fmi = fmi
        # Messages are kept here, through callbacks of the instance's own: fmpy's default
        # logger forwards to the last logger any simulate_fmu was given, gone by now.
        self.messages = []
        self.refs = {v.name: v.valueReference for v in md.modelVariables
                     if v.causality == "output" and v.type in ("Real", "Float64")}
        common = dict(unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        if fmi == "2":
            from fmpy import calloc, free
            from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                                   fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, name, status, category, message: self.messages.append(message))
            self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu = FMU2Slave(guid=md.guid, **common)
            self.fmu.instantiate(callbacks=self.callbacks)
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            # fmpy takes the instantiation token as `guid` for every version.
            self.fmu = FMU3Slave(guid=md.instantiationToken, **common)
            self.fmu.instantiate(logMessage=lambda env, status, category, message:
                                 self.messages.append(message))
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def outputs(self) -> list:
        refs = list(self.refs.values())
        get = self.fmu.getReal if self.fmi == "2" else self.fmu.getFloat64
        return list(get(refs))

    def steps(self, k0: int, k1: int, h: float) -> list:
        """Communication steps k0..k1 of h seconds, the outputs after each."""
        rows = []
        for k in range(k0, k1):
            self.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(self.outputs())
        return rows

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_state_set_back_or_serialised_steps_on_as_the_first_pass_to_the_bit(tmp_path, fmi):
    """A master's rollback: the driveline (clutch hysteresis and friction carry history)
    saved at 0.9 s, stepped through its tip-in, set back and stepped again; then its state
    serialised and loaded into a fresh instance. Every output at every communication point is
    the first pass's, bit for bit."""
    model = ROOT / "fixtures" / "driveline_tip_in.json"
    fmu = package(model, tmp_path / "driveline.fmu", "--fmi", fmi)
    h, k_save, k_end = 1e-3, 900, 1300
    a = Slave(fmu, fmi)
    a.steps(0, k_save, h)
    state = a.fmu.getFMUState()
    first = a.steps(k_save, k_end, h)
    assert first[-1] != first[0]
    a.fmu.setFMUState(state)
    assert a.outputs() != first[-1]
    again = a.steps(k_save, k_end, h)
    assert again == first
    # Taking a state into the handle of an earlier one overwrites it.
    a.fmu.setFMUState(state)
    serialised = a.fmu.serializeFMUState(state)
    a.fmu.freeFMUState(state)
    a.close()

    b = Slave(fmu, fmi, "b")
    loaded = b.fmu.deserializeFMUState(serialised) if fmi == "3" \
        else b.fmu.deSerializeFMUstate(serialised)
    b.fmu.setFMUState(loaded)
    moved = b.steps(k_save, k_end, h)
    assert moved == first
    b.fmu.freeFMUState(loaded)
    b.close()


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_foreign_state_is_refused_with_a_message(tmp_path, fmi):
    ours = package(IP_B1MM, tmp_path / "ip.fmu", "--fmi", fmi)
    other = package(ROOT / "fixtures" / "ip_b0.json", tmp_path / "b0.fmu", "--fmi", fmi)
    a = Slave(other, fmi)
    a.steps(0, 10, 1e-3)
    serialised = a.fmu.serializeFMUState(a.fmu.getFMUState())
    a.close()
    b = Slave(ours, fmi, "b")
    with pytest.raises(Exception):
        loaded = b.fmu.deserializeFMUState(serialised) if fmi == "3" \
            else b.fmu.deSerializeFMUstate(serialised)
        b.fmu.setFMUState(loaded)
    assert any(b"the state is of another FMU" in m for m in b.messages), b.messages
    with pytest.raises(Exception):
        b.fmu.deserializeFMUState(b"not a state") if fmi == "3" \
            else b.fmu.deSerializeFMUstate(b"not a state")
    assert any(b"not a saved state of a clunk FMU" in m for m in b.messages), b.messages
    # The instance steps on from where it was.
    b.steps(0, 5, 1e-3)
    b.close()


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_every_element_kinds_numbers_are_parameters_and_the_report_totals_outputs(tmp_path, fmi):
    """The driveline's clutch stages and hysteresis, its rolling resistance, its tip-in's level
    and its initial state are parameters by path; set at initialisation, they give the run of
    the file with those numbers, and the report's totals at the end are its summary's."""
    model = ROOT / "fixtures" / "driveline_tip_in.json"
    fmu = package(model, tmp_path / "driveline.fmu", "--fmi", fmi)
    description = fmpy.read_model_description(str(fmu))
    names = {v.name: v for v in description.modelVariables}
    for name, unit in [("clutches[0].stages[1].stiffness", "N.m/rad"),
                       ("clutches[0].coast_stages[0].until", "rad"),
                       ("clutches[0].hysteresis", "N.m"), ("frictions[0].torque", "N.m"),
                       ("frictions[0].viscous", "N.m.s/rad"),
                       ("loads[0].signal.values[2]", "N.m"), ("loads[0].signal.times[2]", "s"),
                       ("initial[0].v", "rad/s")]:
        assert names[name].causality == "parameter", name
        assert names[name].unit == unit, name
    for mesh in ("gear2", "final_drive"):
        assert names[f"{mesh}.back_impacts"].type.startswith("Int")
        assert names[f"{mesh}.impact_energy"].unit == "J"
        assert names[f"{mesh}.last_impact_velocity"].unit == "m/s"
    changed = {"clutches[0].hysteresis": 4.0, "frictions[0].torque": 70.0,
               "loads[0].signal.values[2]": 120.0, "loads[0].signal.values[3]": 120.0}
    # Communication points every 200 steps of 15 us, where the history has rows (every 20th).
    result = simulate_fmu(str(fmu), output_interval=3e-3, stop_time=2.1, start_values=changed)
    variant = json.loads(model.read_text())
    variant["clutches"][0]["hysteresis"] = 4.0
    variant["frictions"][0]["torque"] = 70.0
    variant["loads"][0]["signal"]["values"][2:] = [120.0, 120.0]
    variant["solver"]["t_end"] = 2.1
    source = write(tmp_path, "variant", variant)
    done = cli("simulate", source, "--out", tmp_path / "v.csv", "--summary", tmp_path / "v.json")
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "v.json").read_text())
    history = simulated(source, tmp_path)
    expected = at_points(history, "final_drive.delta", result["time"])
    assert np.abs(result["final_drive.delta"] - expected).max() <= TOL
    for m in summary["meshes"]:
        assert result[f"{m['name']}.back_impacts"][-1] == m["back_impacts"]
        assert result[f"{m['name']}.impacts"][-1] == m["impacts"]
        assert result[f"{m['name']}.impact_energy"][-1] == pytest.approx(m["impact_energy"], rel=1e-12)
        assert result[f"{m['name']}.last_impact_velocity"][-1] == pytest.approx(
            m["last_impact_velocity"], rel=1e-12)
    assert summary["meshes"][1]["back_impacts"] > 0


def set_real(slave: Slave, name: str, value: float, description) -> None:
    ref = next(v.valueReference for v in description.modelVariables if v.name == name)
    setter = slave.fmu.setReal if slave.fmi == "2" else slave.fmu.setFloat64
    setter([ref], [value])


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_load_level_tuned_mid_run_is_the_step_of_a_steps_load(tmp_path, fmi):
    """ip_b1mm's constant 0.45 N m reversed by the master at 1 s, between two communication
    steps, against the program's run of the same model with a `steps` load that reverses at
    1 s: the same tip-out at every communication point before and after (to 1e-9)."""
    model = json.loads(IP_B1MM.read_text())
    model["solver"]["t_end"] = 2.0
    tuned = write(tmp_path, "tuned", model)
    stepped = copy.deepcopy(model)
    stepped["loads"][0]["signal"] = {"kind": "steps", "times": [0.0, 1.0],
                                     "values": [0.45, -0.45]}
    history = simulated(write(tmp_path, "stepped", stepped), tmp_path)
    fmu = package(tuned, tmp_path / "tuned.fmu", "--fmi", fmi)
    description = fmpy.read_model_description(str(fmu))
    variability = {v.name: v.variability for v in description.modelVariables}
    assert variability["loads[0].signal.value"] == "tunable"
    assert variability["meshes[0].backlash"] == "fixed"
    h = 1e-3
    a = Slave(fmu, fmi)
    rows = a.steps(0, 1000, h)
    set_real(a, "loads[0].signal.value", -0.45, description)
    rows += a.steps(1000, 2000, h)
    a.close()
    times = h * np.arange(1, 2001)
    names = list(a.refs)
    for column in ("gear_in.u", "gear_out.v", "mesh.delta"):
        got = np.array([r[names.index(column)] for r in rows])
        want = at_points(history, column, times)
        assert np.max(np.abs(got - want)) <= TOL * max(1.0, np.max(np.abs(want))), column
    # The reversal happened: the mesh left the drive flank after it.
    delta = np.array([r[names.index("mesh.delta")] for r in rows])
    assert delta[999] > 0 > delta[-1]


def assert_slides_at(rows: list, names: list, level: float) -> None:
    """The rolling resistance's torque never exceeds `level` (N m) and equals it, to 1e-9,
    at most points: a Coulomb slider without drag slides at its level and holds below it."""
    torque = np.abs([r[names.index("rolling_resistance.torque")] for r in rows])
    assert np.max(torque) <= level * (1 + 1e-9)
    assert np.count_nonzero(np.abs(torque - level) <= 1e-9 * level) > len(rows) // 2


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_friction_level_tuned_mid_run_is_the_level_the_slider_slides_at(tmp_path, fmi):
    """The driveline's rolling resistance (a Coulomb slider, no drag) raised from 55 to 70 N m
    at 0.5 s while the vehicle rolls: from then on its torque column is +-70 N m wherever it
    slides, its history carried (no jump in the vehicle's speed); a fixed parameter and a level
    that breaks a rule are refused with their names while the run goes on."""
    model = ROOT / "fixtures" / "driveline_tip_in.json"
    fmu = package(model, tmp_path / "driveline.fmu", "--fmi", fmi)
    description = fmpy.read_model_description(str(fmu))
    variability = {v.name: v.variability for v in description.modelVariables}
    for name in ("frictions[0].torque", "clutches[0].hysteresis", "loads[0].signal.values[2]"):
        assert variability[name] == "tunable", name
    for name in ("clutches[0].stages[1].stiffness", "loads[0].signal.times[2]",
                 "frictions[0].stick_stiffness" if "frictions[0].stick_stiffness" in variability
                 else "dofs[0].inertia"):
        assert variability[name] == "fixed", name
    h = 1e-3
    a = Slave(fmu, fmi)
    names = list(a.refs)
    before = a.steps(0, 500, h)
    set_real(a, "frictions[0].torque", 70.0, description)
    after = a.steps(500, 1000, h)
    assert_slides_at(before, names, 55.0)
    assert_slides_at(after, names, 70.0)
    speed = [r[names.index("vehicle.v")] for r in before[-1:] + after[:1]]
    assert abs(speed[1] - speed[0]) < 1e-3 * max(1.0, abs(speed[0]))
    with pytest.raises(Exception):
        set_real(a, "meshes[0].backlash", 1e-4, description)
    assert any(b"meshes[0].backlash is a fixed parameter" in m for m in a.messages), a.messages
    with pytest.raises(Exception):
        set_real(a, "frictions[0].torque", -5.0, description)
    assert any(b"frictions[0].torque" in m for m in a.messages), a.messages
    # The run goes on at the level last taken, and a state saved after the change (the tuned
    # level in it) steps on to the bit, set back here or loaded into a fresh instance.
    state = a.fmu.getFMUState()
    first = a.steps(1000, 1100, h)
    assert_slides_at(first, names, 70.0)
    a.fmu.setFMUState(state)
    assert a.steps(1000, 1100, h) == first
    serialised = a.fmu.serializeFMUState(state)
    a.close()
    b = Slave(fmu, fmi, "b")
    loaded = b.fmu.deserializeFMUState(serialised) if fmi == "3" \
        else b.fmu.deSerializeFMUstate(serialised)
    b.fmu.setFMUState(loaded)
    assert b.steps(1000, 1100, h) == first
    b.close()


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_drives_reaction_torque_is_the_programs_column(tmp_path, fmi):
    """The rattle rig's motor, as an output in N m, equals ``motor.torque`` of the program's
    time history at every communication point on its grid."""
    bench = ROOT / "fixtures" / "rattle_bench.json"
    model = json.loads(bench.read_text())
    model["solver"]["t_end"] = 0.2
    model["output"]["every"] = 1
    path = write(tmp_path, "bench", model)
    fmu = package(path, tmp_path / "bench.fmu", "--fmi", fmi)
    description = fmpy.read_model_description(str(fmu))
    names = {v.name: v for v in description.modelVariables}
    assert names["motor.torque"].causality == "output"
    assert names["motor.torque"].unit == "N.m"
    result = simulate_fmu(str(fmu), output_interval=1e-3, stop_time=0.2)
    history = simulated(path, tmp_path)
    expected = at_points(history, "motor.torque", result["time"])
    assert np.abs(result["motor.torque"] - expected).max() <= TOL * max(1.0, np.abs(expected).max())
