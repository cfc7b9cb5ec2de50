//! The parameter value at which a criterion on the impact report starts or stops holding, by
//! bisection (`clunk threshold`).

use serde::Serialize;

use crate::Failure;
use crate::failure::NoSignChange;
use crate::study::{Base, Criterion, ParamPath, Totals, evaluate, select};

/// One run of the search.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Probe {
    /// The parameter's value.
    pub value: f64,
    /// The criterion's metric there.
    pub metric: f64,
    /// Whether the criterion holds.
    pub holds: bool,
}

/// The result of a search, as `--json` prints it.
#[derive(Clone, Debug, Serialize)]
pub struct Found {
    /// The model file.
    pub model: String,
    /// The number varied.
    pub param: String,
    /// The criterion.
    pub criterion: String,
    /// The mesh looked at (all when `None`).
    pub mesh: Option<String>,
    /// The midpoint of the final bracket.
    pub threshold: f64,
    /// The bracket: the criterion differs at its ends.
    pub bracket: [f64; 2],
    /// Whether the criterion holds at the bracket's upper end.
    pub holds_above: bool,
    /// Runs made.
    pub runs: usize,
    /// Every run, in the order made.
    pub probes: Vec<Probe>,
}

/// A threshold search: where in `range` the `criterion` on the impact report (of `mesh`, or
/// of all meshes) changes as `param` varies, to within `tol` (default: 1e-3 of the range).
#[derive(Clone, Debug)]
pub struct Search {
    /// The number varied.
    pub param: ParamPath,
    /// The interval searched, `(lo, hi)`: the criterion must differ at its ends.
    pub range: (f64, f64),
    /// What changes.
    pub criterion: Criterion,
    /// The mesh looked at.
    pub mesh: Option<String>,
    /// Width of the final bracket (the parameter's unit).
    pub tol: Option<f64>,
}

/// Bisects `search` over variants of `base`.
///
/// # Errors
/// [`Failure::Flag`] for a bad range, tolerance or mesh, [`Failure::Path`] for a bad path;
/// [`Failure::Undecided`] when a run fails; [`Failure::NoSignChange`] when the criterion is the
/// same at both ends.
pub fn search(base: &Base, search: &Search) -> Result<Found, Failure> {
    let args = search;
    let (lo, hi) = search.range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Failure::flag(
            "--range",
            format!("{lo} {hi}"),
            "two finite numbers LO < HI",
        ));
    }
    let tol = args.tol.unwrap_or(1e-3 * (hi - lo));
    if !(tol.is_finite() && tol > 0.0) {
        return Err(Failure::flag("--tol", tol, "a finite number > 0"));
    }
    let params = [args.param.clone()];
    let criterion = args.criterion;
    let mut probes = Vec::new();
    let mut probe = |x: f64| -> Result<bool, Failure> {
        let sim = base.variant(&params, &[x])?;
        let meshes = evaluate(sim).map_err(|source| Failure::Undecided {
            model: base.source.clone(),
            param: args.param.to_string(),
            value: x,
            source: Box::new(source),
        })?;
        let chosen = select(&meshes, args.mesh.as_deref())?;
        let metric = Totals::of(&chosen).get(criterion.metric);
        let holds = criterion.holds(metric);
        probes.push(Probe {
            value: x,
            metric,
            holds,
        });
        Ok(holds)
    };
    let (at_lo, at_hi) = (probe(lo)?, probe(hi)?);
    if at_lo == at_hi {
        let (m_lo, m_hi) = (probes[0].metric, probes[1].metric);
        return Err(Failure::NoSignChange(Box::new(NoSignChange {
            model: base.source.clone(),
            criterion: criterion.to_string(),
            holds: at_lo,
            param: args.param.to_string(),
            lo,
            hi,
            metric: criterion.metric.name(),
            at_lo: m_lo,
            at_hi: m_hi,
        })));
    }
    let (mut a, mut b) = (lo, hi);
    while b - a > tol {
        let mid = 0.5 * (a + b);
        if probe(mid)? == at_hi {
            b = mid;
        } else {
            a = mid;
        }
    }
    Ok(Found {
        model: base.source.clone(),
        param: args.param.to_string(),
        criterion: criterion.to_string(),
        mesh: args.mesh.clone(),
        threshold: 0.5 * (a + b),
        bracket: [a, b],
        holds_above: at_hi,
        runs: probes.len(),
        probes,
    })
}
