//! `clunk._native`: the Python package's extension module, a thin layer over
//! [`drivetrain::Simulation`] and the `clunk` library's studies. Every number comes from the
//! same code as the command line's; this module only converts: models from paths or dicts in,
//! numpy arrays and dicts out, errors as `clunk.ModelError` and `clunk.SimulationError`.
//!
//! The Python package (`python/clunk/__init__.py`) wraps these functions in its `Result` and
//! documents them; the integration itself always runs with the GIL released.

use std::path::PathBuf;
use std::time::Instant;

use analysis::settings::Overrides;
use analysis::study::{Base, Criterion, ParamPath};
use analysis::summary::{Status, Summary};
use analysis::sweep::{Axis, Points, Sweep};
use drivetrain::{Columns, Model, Outputs, RunError, Scheme, Simulation, Sink};
use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

mod ensemble;
mod error;
mod orbits;
mod runup;
mod simulation;

use error::Error;

use simulation::{_unpickle_simulation, PySimulation, PySnapshot};

create_exception!(
    clunk,
    ModelError,
    PyValueError,
    "A model, a setting or an argument that breaks the model format's rules: `path` is the \
     field path (`meshes[0].backlash`, or the keyword argument), `expected` what it must be, \
     `found` what it is, `issues` every problem found as (path, expected, found)."
);
create_exception!(
    clunk,
    SimulationError,
    PyRuntimeError,
    "A run that failed part way: the message says where and why; `partial` holds what was \
     recorded up to there (the package's `simulate` attaches it as `result`)."
);
create_exception!(
    clunk,
    PlausibilityWarning,
    PyUserWarning,
    "A number the model format accepts that looks like a slip (a backlash in mm, a DOF joined \
     to nothing, a free body under load, a step too coarse or past the scheme's limit): the \
     message starts with its code (`backlash_units`, `unjoined_dof`, `free_body`, \
     `coarse_step`, `unstable_scheme`), as the summary's `warnings` list it."
);

/// The model of `model`: a path (str or `os.PathLike`) to a model file, or a dict in the
/// model format; with the name its errors give it.
pub(crate) fn read_model(model: &Bound<'_, PyAny>) -> PyResult<(Model, String)> {
    let py = model.py();
    if let Ok(dict) = model.cast::<PyDict>() {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (dict,))?
            .extract()?;
        let source = "<dict>".to_owned();
        let parsed = Model::from_json(&text, &source).map_err(Error::Load)?;
        return Ok((parsed, source));
    }
    let path: PathBuf = model.extract().map_err(|_| {
        Error::argument(
            "model",
            "a path to a model file (str, os.PathLike) or a dict in the model format",
            model
                .get_type()
                .name()
                .map_or_else(|_| "?".to_owned(), |n| n.to_string()),
        )
    })?;
    let parsed = Model::read(&path).map_err(Error::Load)?;
    Ok((parsed, path.display().to_string()))
}

/// The keyword settings over the file's, checked and named as Python spells them.
pub(crate) fn overrides(
    dt: Option<f64>,
    t_end: Option<f64>,
    scheme: Option<&str>,
    locate: Option<bool>,
    every: Option<u64>,
) -> PyResult<Overrides> {
    let scheme = scheme
        .map(|name| {
            Scheme::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = Scheme::ALL.iter().map(|s| s.name()).collect();
                Error::argument(
                    "scheme",
                    format!("one of {}", names.join(", ")),
                    format!("{name:?}"),
                )
            })
        })
        .transpose()?;
    Ok(Overrides {
        dt,
        t_end,
        scheme,
        locate,
        every,
        ..Overrides::default()
    })
}

/// The model of `model` with the keyword settings, validated and assembled.
pub(crate) fn simulation(
    model: &Bound<'_, PyAny>,
    settings: &Overrides,
) -> PyResult<(Simulation, String)> {
    let (mut parsed, source) = read_model(model)?;
    settings
        .apply(&mut parsed, str::to_owned)
        .map_err(Error::Argument)?;
    let mut sim = Simulation::with_source(parsed, &source).map_err(Error::Setup)?;
    let py = model.py();
    let category = py.get_type::<PlausibilityWarning>();
    for w in drivetrain::plausibility::warnings(&mut sim) {
        let message = std::ffi::CString::new(format!("{}: {}", w.code, w.message))
            .expect("warnings hold no NUL");
        PyErr::warn(py, &category, &message, 1)?;
    }
    Ok((sim, source))
}

/// A JSON-serializable value as the Python object `json.loads` makes of it.
pub(crate) fn to_python<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).expect("results are plain JSON");
    py.import("json")?.call_method1("loads", (text,))
}

/// `{"names": [...], "data": [array, ...]}` of recorded columns.
fn columns_dict<'py>(py: Python<'py>, columns: Columns) -> PyResult<Bound<'py, PyDict>> {
    let (names, data) = columns.into_parts();
    let out = PyDict::new(py);
    out.set_item("names", names)?;
    let arrays = PyList::empty(py);
    for column in data {
        arrays.append(PyArray1::from_vec(py, column))?;
    }
    out.set_item("data", arrays)?;
    Ok(out)
}

/// Runs `model` to its end: the time history (every `output.every`-th step and every located
/// event, as the CSV has it) and, with `energy`, the energy account, as numpy columns, and the
/// summary as a dict. A failed run raises `SimulationError` with `partial` set to what was
/// recorded.
#[pyfunction]
#[pyo3(signature = (model, *, dt=None, t_end=None, scheme=None, locate=None, every=None, energy=false, allow_unstable=false))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    model: &Bound<'py, PyAny>,
    dt: Option<f64>,
    t_end: Option<f64>,
    scheme: Option<&str>,
    locate: Option<bool>,
    every: Option<u64>,
    energy: bool,
    allow_unstable: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let py = model.py();
    let settings = overrides(dt, t_end, scheme, locate, every)?;
    let (mut sim, _) = simulation(model, &settings)?;
    sim.allow_unstable(allow_unstable);
    let (mut history, mut account) = (Columns::new(), energy.then(Columns::new));
    let (outcome, wall, omega_max) = py.detach(|| {
        let started = Instant::now();
        let outputs = Outputs {
            history: Some(&mut history),
            energy: account.as_mut().map(|c| c as &mut dyn Sink),
            ..Outputs::default()
        };
        let outcome = sim.run(outputs, ());
        let wall = started.elapsed().as_secs_f64();
        (outcome, wall, sim.stability().map(|s| s.omega_max))
    });
    let error = outcome.result.as_ref().err().map(|e| run_failure(&sim, e));
    let status = if error.is_some() {
        Status::Failed
    } else {
        Status::Completed
    };
    let summary = Summary::of(
        &mut sim,
        status,
        error.clone(),
        wall,
        outcome.rows,
        omega_max,
    );
    let out = PyDict::new(py);
    out.set_item("history", columns_dict(py, history)?)?;
    out.set_item("energy", account.map(|c| columns_dict(py, c)).transpose()?)?;
    out.set_item("summary", to_python(py, &summary)?)?;
    match error {
        None => Ok(out),
        Some(message) => {
            let err = SimulationError::new_err(message);
            err.value(py).setattr("partial", out)?;
            Err(err)
        }
    }
}

/// What a failed run says in Python: the model, the error and where it stopped.
pub(crate) fn run_failure(sim: &Simulation, e: &RunError) -> String {
    let name = &sim.model().name;
    match e {
        RunError::UnstableScheme { .. } => {
            format!("{name}: {e}; allow_unstable=True runs it anyway")
        }
        _ => format!("{name}: {e} at t = {} s", sim.state().t),
    }
}

/// The parameter value at which `criterion` on the impact report starts or stops holding in
/// `[lo, hi]`, by bisection to `tol`: the command line's `clunk threshold --json` as a dict.
#[pyfunction]
#[pyo3(signature = (model, param, lo, hi, criterion, *, mesh=None, tol=None))]
fn threshold<'py>(
    model: &Bound<'py, PyAny>,
    param: &str,
    lo: f64,
    hi: f64,
    criterion: &str,
    mesh: Option<String>,
    tol: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let base = Base::new(&parsed, &source);
    let param: ParamPath = param.parse().map_err(Error::Analysis)?;
    let criterion: Criterion = criterion.parse().map_err(Error::Analysis)?;
    let search = analysis::threshold::Search {
        param,
        range: (lo, hi),
        criterion,
        mesh,
        tol,
    };
    let found = py
        .detach(|| analysis::threshold::search(&base, &search))
        .map_err(Error::Analysis)?;
    to_python(py, &found)
}

/// The impact-report totals of every point of the grid of `params` (`[(path, values)]`, the
/// first varying slowest) on `jobs` threads: the command line's `clunk sweep` file as
/// `(header, rows)` of strings, which the package turns into arrays.
#[pyfunction]
#[pyo3(signature = (model, params, *, jobs=None, mesh=None))]
fn sweep<'py>(
    model: &Bound<'py, PyAny>,
    params: Vec<(String, Vec<f64>)>,
    jobs: Option<usize>,
    mesh: Option<String>,
) -> PyResult<(Vec<String>, Vec<Vec<String>>)> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let base = Base::new(&parsed, &source);
    let mut axes = Vec::with_capacity(params.len());
    for (path, values) in params {
        if values.is_empty() || values.iter().any(|x| !x.is_finite()) {
            return Err(Error::argument(
                &format!("params[{path:?}]"),
                "one or more finite values",
                format!("{values:?}"),
            )
            .into());
        }
        let path: ParamPath = path.parse().map_err(Error::Analysis)?;
        axes.push(Axis { path, values });
    }
    if axes.is_empty() {
        return Err(Error::argument(
            "params",
            "at least one parameter path with its values",
            "none",
        )
        .into());
    }
    let sweep = Sweep {
        points: Points::Grid(axes),
        jobs,
        shard: None,
        mesh,
    };
    let table = py
        .detach(|| analysis::sweep::run(&base, &sweep, &|| {}))
        .map_err(Error::Analysis)?;
    Ok((table.header, table.rows))
}

/// The natural frequencies, damping ratios and mode shapes in each contact regime (the
/// static point's and every engaged/free combination, or `regimes`, each `{mesh: +1 | 0 | -1}`):
/// the command line's `clunk modes --json` as a dict.
#[pyfunction]
#[pyo3(signature = (model, *, regimes=None))]
fn modes<'py>(
    model: &Bound<'py, PyAny>,
    regimes: Option<Vec<std::collections::HashMap<String, i8>>>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let meshes: Vec<String> = parsed.meshes.iter().map(|m| m.name.clone()).collect();
    let given = regimes
        .unwrap_or_default()
        .iter()
        .map(|r| {
            let text: Vec<String> = r.iter().map(|(m, c)| format!("{m}={c}")).collect();
            analysis::modes::parse_regime(&text.join(","), &meshes)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(Error::Analysis)?;
    let valid = drivetrain::Valid::new(parsed, &source).map_err(Error::Load)?;
    let report = py
        .detach(|| analysis::modes::analyse(&valid, &source, &given))
        .map_err(Error::Analysis)?;
    to_python(py, &report)
}

/// A CSV's header and rows of text, with its JSON document.
type Table<'py> = (Vec<String>, Vec<Vec<String>>, Bound<'py, PyAny>);

/// The frequency response to `loads[load]` stepped through `frequencies` (Hz, increasing) in
/// `directions` (`"up"`, `"down"` or `"both"`, in parallel): `(header, rows, json)`, the
/// command line's `clunk frf` CSV and its `--json` document, which the package turns into
/// columns and dicts. A sweep that failed raises `SimulationError` with `partial` set to what
/// was computed.
#[pyfunction]
#[pyo3(signature = (model, load, frequencies, *, directions="both", tol=1e-4, max_periods=1000, min_steps=64))]
fn frf<'py>(
    model: &Bound<'py, PyAny>,
    load: usize,
    frequencies: Vec<f64>,
    directions: &str,
    tol: f64,
    max_periods: u32,
    min_steps: u32,
) -> PyResult<Table<'py>> {
    use analysis::frf::{Direction, Spec};
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let bad = |path: &str, expected: &str, found: String| {
        PyErr::from(Error::argument(path, expected, found))
    };
    let directions = match directions {
        "up" => vec![Direction::Up],
        "down" => vec![Direction::Down],
        "both" => vec![Direction::Up, Direction::Down],
        other => {
            return Err(bad(
                "directions",
                "\"up\", \"down\" or \"both\"",
                format!("{other:?}"),
            ));
        }
    };
    let increasing = frequencies.windows(2).all(|w| w[1] > w[0]);
    if frequencies.is_empty()
        || !increasing
        || frequencies.iter().any(|f| !(f.is_finite() && *f > 0.0))
    {
        return Err(bad(
            "frequencies",
            "one or more positive frequencies (Hz), increasing",
            format!("{frequencies:?}"),
        ));
    }
    let spec = Spec {
        load,
        frequencies,
        directions,
        tol,
        max_periods,
        min_steps,
    };
    let valid = drivetrain::Valid::new(parsed, &source).map_err(Error::Load)?;
    let result = py
        .detach(|| analysis::frf::run(&valid, &source, &spec, &|| {}))
        .map_err(Error::Analysis)?;
    let out = (result.header(), result.rows(), to_python(py, &result)?);
    match &result.failure {
        None => Ok(out),
        Some(why) => {
            let err = SimulationError::new_err(why.clone());
            err.value(py).setattr("partial", out)?;
            Err(err)
        }
    }
}

/// clunk's extension module: simulations, threshold searches and sweeps of drivetrains with
/// backlash.
#[pymodule]
mod _native {
    #[pymodule_export]
    use super::ensemble::{condition, design, run_samples, share};
    #[pymodule_export]
    use super::orbits::orbits;
    #[pymodule_export]
    use super::runup::runup;
    #[pymodule_export]
    use super::{
        _unpickle_simulation, ModelError, PlausibilityWarning, PySimulation, PySnapshot,
        SimulationError, frf, modes, simulate, sweep, threshold,
    };

    use pyo3::prelude::*;

    /// The version of clunk, as `clunk --version` prints it.
    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", analysis::VERSION)
    }
}
