//! `clunk.Simulation`, a model stepped from Python, and `clunk.Snapshot`, its saved state:
//! advancing, loads set between steps, snapshots restored, pickling.

use drivetrain::{Checkpoint, Model, RunError, Simulation, Snapshot};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::error::Error;
use crate::{overrides, simulation, to_python};

/// A model being simulated piece by piece, for a controller in Python closing a loop around
/// the drivetrain: advance to a time, read the state, set a load, advance again.
#[pyclass(name = "Simulation", module = "clunk")]
pub(crate) struct PySimulation {
    sim: Simulation,
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (model, *, dt=None, t_end=None, scheme=None, locate=None, allow_unstable=false))]
    fn new(
        model: &Bound<'_, PyAny>,
        dt: Option<f64>,
        t_end: Option<f64>,
        scheme: Option<&str>,
        locate: Option<bool>,
        allow_unstable: bool,
    ) -> PyResult<Self> {
        let settings = overrides(dt, t_end, scheme, locate, None)?;
        let (mut sim, _) = simulation(model, &settings)?;
        sim.allow_unstable(allow_unstable);
        Ok(Self { sim })
    }

    /// Advances to time `t` (s) with the model's own steps inside (located events included).
    fn advance_to(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        let sim = &mut self.sim;
        let done = py.detach(|| sim.advance_to(t));
        done.map_err(|e| match e {
            RunError::Time { .. } => Error::argument(
                "t",
                format!(
                    "a time after the state's ({} s), within the model's end ({} s)",
                    self.sim.state().t,
                    self.sim.model().solver.t_end
                ),
                t.to_string(),
            ),
            source => Error::Run {
                model: self.sim.model().name.clone(),
                t: self.sim.state().t,
                source,
            },
        })?;
        Ok(())
    }

    /// Sets the external load on DOF `dof` (N m or N), held until set again: added to the
    /// file's loads on it, or with `replace` in their place (they are dropped for good).
    #[pyo3(signature = (dof, value, *, replace=false))]
    fn set_load(&mut self, dof: &str, value: f64, replace: bool) -> PyResult<()> {
        let Some(index) = self.sim.system().dof_names().iter().position(|d| d == dof) else {
            let names = self.sim.system().dof_names().join(", ");
            return Err(Error::argument(
                "dof",
                format!("one of the model's DOFs ({names})"),
                format!("{dof:?}"),
            )
            .into());
        };
        if !value.is_finite() {
            return Err(
                Error::argument("value", "a finite load (N m or N)", value.to_string()).into(),
            );
        }
        let set = if replace {
            self.sim.replace_loads(index, value)
        } else {
            self.sim.set_input(index, value)
        };
        Ok(set.map_err(Error::Input)?)
    }

    /// The time of the state (s).
    #[getter]
    fn t(&self) -> f64 {
        self.sim.state().t
    }

    /// The DOF names, in the order of the state's arrays.
    #[getter]
    fn dofs(&self) -> Vec<String> {
        self.sim.system().dof_names().to_vec()
    }

    /// The state: `{"t": s, "u": array, "v": array, "a": array}` in DOF order.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.sim.state();
        let out = PyDict::new(py);
        out.set_item("t", s.t)?;
        out.set_item("u", PyArray1::from_slice(py, s.u))?;
        out.set_item("v", PyArray1::from_slice(py, s.v))?;
        out.set_item("a", PyArray1::from_slice(py, s.a))?;
        Ok(out)
    }

    /// Every element's time-history quantity now, by column name (`mesh.delta`, ...).
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let system = self.sim.system();
        let mut values = Vec::new();
        system.element_values(&self.sim.state(), &mut |x| values.push(x));
        let out = PyDict::new(py);
        for ((name, _), x) in system.element_columns().into_iter().zip(values) {
            out.set_item(name, x)?;
        }
        Ok(out)
    }

    /// The impact report so far, one dict per mesh (as the summary's `meshes`).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.sim.report())
    }

    /// The whole state of the run now (`Snapshot`): `restore` goes back to it, in this
    /// simulation or another of the same model, and stepping on gives the same numbers to
    /// the bit.
    fn snapshot(&self) -> PySnapshot {
        PySnapshot(self.sim.snapshot())
    }

    /// Goes back to `snapshot`. Raises `ModelError` for a snapshot of another model (or of
    /// the same file with other numbers).
    fn restore(&mut self, snapshot: &PySnapshot) -> PyResult<()> {
        self.sim
            .restore(&snapshot.0)
            .map_err(|source| Error::Saved {
                what: "snapshot",
                source,
            })?;
        Ok(())
    }

    /// Pickling: the model as instantiated and a checkpoint of the run (the snapshot and the
    /// impact report's episodes), so that the unpickled simulation steps on to the bit.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let model = serde_json::to_string(self.sim.model()).expect("a model is always JSON");
        let checkpoint = PyBytes::new(py, &self.sim.checkpoint().to_bytes());
        let rebuild = py
            .import("clunk._native")?
            .getattr("_unpickle_simulation")?;
        (rebuild, (model, checkpoint)).into_pyobject(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, t={} s of {} s)",
            self.sim.model().name,
            self.sim.state().t,
            self.sim.model().solver.t_end
        )
    }
}

/// A `Simulation` from its pickled form ([`PySimulation::__reduce__`]).
#[pyfunction]
pub(crate) fn _unpickle_simulation(model: &str, checkpoint: &[u8]) -> PyResult<PySimulation> {
    let parsed = Model::from_json(model, "<pickle>").map_err(Error::Load)?;
    let mut sim = Simulation::new(parsed).map_err(Error::Setup)?;
    let pickle = |source| Error::Saved {
        what: "pickle",
        source,
    };
    let checkpoint = Checkpoint::from_bytes(checkpoint).map_err(pickle)?;
    sim.restore_checkpoint(&checkpoint).map_err(pickle)?;
    Ok(PySimulation { sim })
}

/// A run's whole state at one point, from `Simulation.snapshot()`: bytes with
/// `bytes(snapshot)` and `Snapshot.from_bytes(data)`, pickled as those bytes.
#[pyclass(name = "Snapshot", module = "clunk", frozen)]
pub(crate) struct PySnapshot(Snapshot);

#[pymethods]
impl PySnapshot {
    /// The snapshot of `data` (from `bytes(snapshot)`). Raises `ModelError` for bytes that
    /// are not a snapshot of this version of clunk.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Snapshot::from_bytes(data).map(Self).map_err(|source| {
            Error::Saved {
                what: "snapshot",
                source,
            }
            .into()
        })
    }

    /// The model time of the snapshot (s).
    #[getter]
    fn t(&self) -> f64 {
        self.0.time()
    }

    /// The name of the model it was taken from.
    #[getter]
    fn model(&self) -> &str {
        self.0.model_name()
    }

    fn __bytes__<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.0.to_bytes())
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let rebuild = py
            .import("clunk._native")?
            .getattr("Snapshot")?
            .getattr("from_bytes")?;
        (rebuild, (self.__bytes__(py),)).into_pyobject(py)
    }

    fn __repr__(&self) -> String {
        format!("Snapshot({:?}, t={} s)", self.0.model_name(), self.0.time())
    }
}
