//! `clunk.runup`'s native: the run-up of `analysis::runup`, as `clunk runup`'s CSV and JSON.

use analysis::runup::{Mode, Spec};
use pyo3::prelude::*;

use crate::error::{Error, keyword};
use crate::{read_model, to_python};

/// A CSV's header and rows of text, with its JSON document.
type Table<'py> = (Vec<String>, Vec<Vec<String>>, Bound<'py, PyAny>);

/// The run-up of `model` at the reference speeds `rpm`, or the `(LO, HI, N)` of `rpm_grid`,
/// (`mode="steps"`) or along its drive's
/// ramp in `bins` bins (`mode="ramp"`), the orders `orders` cut: `(header, rows, json)`, the
/// command line's `clunk runup` CSV and its `--json` document. A bad argument raises
/// `ModelError` naming the keyword.
#[pyfunction]
#[pyo3(signature = (model, orders, *, rpm=None, rpm_grid=None, mode="steps", bins=40, drive=None, reference=None, settle_tol=1e-4, settle_max=30.0, measure_cycles=10, measure_min=1.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn runup<'py>(
    model: &Bound<'py, PyAny>,
    orders: Vec<f64>,
    rpm: Option<Vec<f64>>,
    rpm_grid: Option<(f64, f64, usize)>,
    mode: &str,
    bins: usize,
    drive: Option<String>,
    reference: Option<String>,
    settle_tol: f64,
    settle_max: f64,
    measure_cycles: u32,
    measure_min: f64,
) -> PyResult<Table<'py>> {
    let py = model.py();
    let (parsed, source) = read_model(model)?;
    let rpm = match rpm_grid {
        Some((lo, hi, n)) => Some(analysis::runup::speeds(lo, hi, n).map_err(keyword)?),
        None => rpm,
    };
    let mode = match (mode, rpm) {
        ("steps", Some(rpm)) => Mode::Steps(rpm),
        ("steps", None) => {
            return Err(Error::argument(
                "rpm",
                "the reference's speeds (rpm) for mode=\"steps\"",
                "None",
            )
            .into());
        }
        ("ramp", _) => Mode::Ramp(bins),
        (other, _) => {
            return Err(
                Error::argument("mode", "\"steps\" or \"ramp\"", format!("{other:?}")).into(),
            );
        }
    };
    let spec = Spec {
        mode,
        drive,
        reference,
        orders,
        settle_tol,
        settle_max,
        measure_cycles,
        measure_min,
    };
    let valid = drivetrain::Valid::new(parsed, &source).map_err(Error::Load)?;
    let result = py
        .detach(|| analysis::runup::run(&valid, &source, &spec, &|| {}))
        .map_err(keyword)?;
    Ok((result.header(), result.rows(), to_python(py, &result)?))
}
