//! `clunk.orbits`'s native: the branches of `analysis::orbits`, as `clunk orbits`'s CSV and
//! JSON.

use pyo3::prelude::*;

use crate::error::{Error, keyword};
use crate::{read_model, to_python};

/// A CSV's header and rows of text, with its JSON document.
type Table<'py> = (Vec<String>, Vec<Vec<String>>, Bound<'py, PyAny>);

/// The branches of periodic orbits of `model` under its harmonic `loads[load]` from `lo` to
/// `hi` (Hz), landing on `n` grid frequencies if given, one branch per start frequency
/// (default: `lo`): `(header, rows, json)`, the command line's `clunk orbits` CSV and its
/// `--json` document. A bad argument raises `ModelError` naming the keyword.
#[pyfunction]
#[pyo3(signature = (model, load, lo, hi, n=None, *, start=None, period_multiple=1, min_steps=64, tol=1e-10, max_points=400, settle_periods=1000))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn orbits<'py>(
    model: &Bound<'py, PyAny>,
    load: usize,
    lo: f64,
    hi: f64,
    n: Option<usize>,
    start: Option<Vec<f64>>,
    period_multiple: u32,
    min_steps: u32,
    tol: f64,
    max_points: usize,
    settle_periods: u32,
) -> PyResult<Table<'py>> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let grid = match n {
        Some(n) => analysis::frf::frequencies(lo, hi, n, false).map_err(keyword)?,
        None => Vec::new(),
    };
    let spec = analysis::orbits::Spec {
        load,
        range: (lo, hi),
        grid,
        starts: start.unwrap_or_else(|| vec![lo]),
        periods: period_multiple,
        min_steps,
        tol,
        max_points,
        settle_periods,
    };
    let valid = drivetrain::Valid::new(parsed, &source).map_err(Error::Load)?;
    let result = py
        .detach(|| analysis::orbits::run(&valid, &source, &spec, &|| {}))
        .map_err(keyword)?;
    Ok((
        result.header(),
        result.rows(),
        to_python(py, &result.json())?,
    ))
}
