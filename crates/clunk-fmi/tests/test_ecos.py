"""FMUs made by ``clunk fmu`` in a second importer, ecospy (the Ecos co-simulation engine,
whose FMI layer is fmi4c): FMI 2.0 import, a parameter set at initialisation and stepping,
against ``clunk simulate``; FMI 3.0 as far as ecospy goes (import and stepping). Its library
needs Debian's ``libtbb12``."""

import pathlib

import numpy as np
import pytest

ecospy = pytest.importorskip("ecospy")

from test_fmu import IP_B1MM, TOL, at_points, package, simulated, write  # noqa: E402


def run(fmu: pathlib.Path, parameters: dict, steps: int, h: float = 1e-3):
    """The FMU as the one model of an Ecos simulation, stepped ``steps`` times by ``h``: the
    time, ``mesh.delta`` and ``mesh.impacts`` after each step."""
    from ecospy import EcosSimulation, EcosSimulationStructure

    rows = []
    with EcosSimulationStructure() as structure:
        structure.add_model("ip", str(fmu))
        if parameters:
            structure.add_parameter_set("set", {f"ip::{k}": v for k, v in parameters.items()})
        with EcosSimulation(structure=structure, step_size=h) as sim:
            sim.init(parameter_set="set" if parameters else None)
            for _ in range(steps):
                sim.step()
                rows.append((sim.get_time(), sim.get_real("ip::mesh.delta"),
                             sim.get_integer("ip::mesh.impacts")))
            sim.terminate()
    return np.array(rows)


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_ecos_steps_the_fmu_as_the_program_runs_the_file(tmp_path, fmi):
    fmu = package(IP_B1MM, tmp_path / "ip.fmu", "--fmi", fmi)
    rows = run(fmu, {}, 2000)
    history = simulated(IP_B1MM, tmp_path)
    # Ecos accumulates its time by additions of h: each point is within round-off of a grid
    # point of the model's, which the FMU lands on.
    times = np.round(rows[:, 0] / 1e-4) * 1e-4
    assert np.abs(rows[:, 0] - times).max() < 1e-9
    expected = at_points(history, "mesh.delta", times)
    assert np.abs(rows[:, 1] - expected).max() <= TOL
    # The impacts so far: entries into a flank in the history's contact column (its rows
    # include the located events').
    contact = history["mesh.contact"][history["t"] <= times[-1] * (1 + 1e-12)]
    entries = np.count_nonzero((contact[1:] != 0) & (contact[1:] != contact[:-1]))
    assert rows[-1, 2] == entries >= 1


def test_ecos_sets_a_parameter_as_the_number_in_the_file(tmp_path):
    fmu = package(IP_B1MM, tmp_path / "ip.fmu")
    rows = run(fmu, {"meshes[0].backlash": 5e-4}, 1000)
    import json

    model = json.loads(IP_B1MM.read_text())
    model["meshes"][0]["backlash"] = 5e-4
    history = simulated(write(tmp_path, "ip_b05mm", model), tmp_path)
    times = np.round(rows[:, 0] / 1e-4) * 1e-4
    assert np.abs(rows[:, 1] - at_points(history, "mesh.delta", times)).max() <= TOL
    default = simulated(IP_B1MM, tmp_path)
    assert np.abs(rows[:, 1] - at_points(default, "mesh.delta", times)).max() > 1e-5
