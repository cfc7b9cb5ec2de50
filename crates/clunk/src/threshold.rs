//! `clunk threshold`: the parameter value at which a criterion on the impact report starts or
//! stops holding, by bisection.

use serde::Serialize;

use crate::analysis::{Base, Totals, evaluate, select};
use crate::{Failure, ThresholdArgs};

/// One run of the search.
#[derive(Clone, Copy, Debug, Serialize)]
struct Probe {
    /// The parameter's value.
    value: f64,
    /// The criterion's metric there.
    metric: f64,
    /// Whether the criterion holds.
    holds: bool,
}

/// The result, as `--json` prints it.
#[derive(Serialize)]
struct Found<'a> {
    model: &'a str,
    param: String,
    criterion: String,
    mesh: Option<&'a str>,
    /// The midpoint of the final bracket.
    threshold: f64,
    /// The bracket: the criterion differs at its ends.
    bracket: [f64; 2],
    /// Whether the criterion holds at the bracket's upper end.
    holds_above: bool,
    runs: usize,
    probes: Vec<Probe>,
}

pub fn run(args: &ThresholdArgs) -> Result<(), Failure> {
    let base = Base::read(&args.model)?;
    let (lo, hi) = (args.range[0], args.range[1]);
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Failure::Input(format!(
            "--range {lo} {hi}: expected two finite numbers LO < HI"
        )));
    }
    let tol = args.tol.unwrap_or(1e-3 * (hi - lo));
    if !(tol.is_finite() && tol > 0.0) {
        return Err(Failure::Input(format!(
            "--tol {tol}: expected a finite number > 0"
        )));
    }
    let params = [args.param.clone()];
    let criterion = args.criterion;
    let mut probes = Vec::new();
    let mut probe = |x: f64| -> Result<bool, Failure> {
        let model = base.variant(&params, &[x]).map_err(Failure::Input)?;
        let meshes = evaluate(&model).map_err(|e| {
            Failure::Run(format!(
                "{}: the run at {} = {x} failed ({e}), so the criterion cannot be decided there",
                base.source, args.param
            ))
        })?;
        let chosen = select(&meshes, args.mesh.as_deref()).map_err(Failure::Input)?;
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
        return Err(Failure::Run(format!(
            "{}: {criterion} is {at_lo} at both ends of --range ({} = {lo}: {name} = {m_lo}; \
             {hi}: {name} = {m_hi}), so there is no threshold to bisect in it: widen the range \
             or change the criterion",
            base.source,
            args.param,
            name = criterion.metric.name()
        )));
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
    let found = Found {
        model: &base.source,
        param: args.param.to_string(),
        criterion: criterion.to_string(),
        mesh: args.mesh.as_deref(),
        threshold: 0.5 * (a + b),
        bracket: [a, b],
        holds_above: at_hi,
        runs: probes.len(),
        probes,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&found).map_err(|e| Failure::Run(e.to_string()))?
        );
    } else {
        let side = |holds: bool| if holds { "holds" } else { "does not hold" };
        println!(
            "{}: {criterion} {} above and {} below {} = {} (bracket [{a}, {b}], {} runs)",
            found.model,
            side(at_hi),
            side(!at_hi),
            found.param,
            found.threshold,
            found.runs
        );
    }
    Ok(())
}
