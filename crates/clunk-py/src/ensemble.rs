//! The natives of `clunk.ensemble`: a design drawn by the same sampler as `clunk sample`, its
//! samples run with the GIL released, and the share of them that meets a criterion.

use analysis::design::{Design, Method, Param};
use analysis::ensemble::{self, Condition, Share};
use analysis::study::{Base, ParamPath};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::error::{Error, keyword};
use crate::{read_model, to_python};

/// The values of a design over `params` (`[(path, dist)]`, each dist as `clunk sample` takes
/// it), one row per sample, and the warnings on its size.
#[pyfunction]
#[pyo3(signature = (model, params, n, method, seed, correlate))]
pub fn design(
    model: &Bound<'_, PyAny>,
    params: Vec<(String, String)>,
    n: usize,
    method: &str,
    seed: u64,
    correlate: Vec<String>,
) -> PyResult<(Vec<Vec<f64>>, Vec<String>)> {
    let (parsed, source) = read_model(model)?;
    let params = params
        .iter()
        .map(|(path, dist)| format!("{path}={dist}").parse::<Param>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(keyword)?;
    let method: Method = method.parse().map_err(keyword)?;
    let design = Design::new(params, method, n, seed, &correlate).map_err(keyword)?;
    design
        .check_paths(&Base::new(&parsed, &source))
        .map_err(keyword)?;
    let warnings = design.warnings().into_iter();
    let warnings = warnings.map(|w| format!("n = {n}: {w}")).collect();
    Ok((design.draw(), warnings))
}

/// Each sample's run: `(None, outputs)` with every output by name, or `(error, None)`.
pub type Run = (Option<String>, Option<Vec<(String, Option<f64>)>>);

/// Runs the samples `values` (one value per path of `paths`) on `jobs` threads (default:
/// every core), in sample order.
#[pyfunction]
#[pyo3(signature = (model, paths, values, *, jobs=None))]
pub fn run_samples(
    model: &Bound<'_, PyAny>,
    paths: Vec<String>,
    values: Vec<Vec<f64>>,
    jobs: Option<usize>,
) -> PyResult<Vec<Run>> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let base = Base::new(&parsed, &source);
    let params = paths
        .iter()
        .map(|p| p.parse::<ParamPath>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(Error::Analysis)?;
    let outcomes = py
        .detach(|| ensemble::run(&base, &params, &values, jobs, &|| {}))
        .map_err(Error::Analysis)?;
    Ok(outcomes
        .into_iter()
        .map(|o| match o {
            Ok(meshes) => (None, Some(ensemble::outputs(&meshes))),
            Err(e) => (Some(e), None),
        })
        .collect())
}

/// The output a criterion (`[MESH.]METRIC OP VALUE`) compares.
#[pyfunction]
pub fn condition(criterion: &str) -> PyResult<String> {
    let c: Condition = criterion.parse().map_err(Error::Analysis)?;
    Ok(c.output)
}

/// The share of the completed samples whose output `values` meet `criterion`, with its
/// Wilson 95 % interval, `failed` samples beside: a dict of `Share`'s fields; `ValueError`
/// when no sample completed.
#[pyfunction]
pub fn share<'py>(
    py: Python<'py>,
    criterion: &str,
    values: Vec<Option<f64>>,
    failed: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let c: Condition = criterion.parse().map_err(Error::Analysis)?;
    let share = Share::count(&c, &values, failed).ok_or_else(|| {
        PyValueError::new_err(format!(
            "criterion {criterion:?}: no sample completed ({failed} failed), so there is no share"
        ))
    })?;
    to_python(py, &share)
}
