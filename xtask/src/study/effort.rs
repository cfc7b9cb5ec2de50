//! Accuracy for cost: plain, located and adaptive runs of one model, each against the
//! reference on its own time points.

use crate::error::Error;
use drivetrain::{Model, Outputs, Scheme, Simulation};
use integrator::History;
use metrics::max_abs;
use serde::Serialize;

use reference::Equations;

use super::compare::{deltas, reference_deltas};
use super::{REFERENCE, assemble};

/// One run of the accuracy-for-cost comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Effort {
    /// How the run stepped: `plain`, `located` or `adaptive` (located too).
    pub method: &'static str,
    /// Its step (s), or for `adaptive` its tolerance.
    pub parameter: f64,
    /// Steps taken (landings on events included; accepted ones when adaptive).
    pub steps: u64,
    /// Adaptive steps rejected.
    pub rejected: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Largest |delta - delta_ref| over the run's own time points (m).
    pub max_delta_error: f64,
}

/// The accuracy demanded of ip_b1mm in the comparison: 1e-3 of its half-clearance (m).
pub const DELTA_TARGET: f64 = 5e-7;

/// Runs a model with average acceleration plain, located and adaptive over a range of steps
/// and tolerances, each compared with the reference on its own time points.
pub fn effort(model: &Model) -> Result<Vec<Effort>, Error> {
    let system = assemble(model)?;
    let eq = Equations::new(model)?;
    let (u0, v0) = eq.initial();
    let mut out = Vec::new();
    let mut measure = |method: &'static str, parameter: f64, m: &Model| -> Result<(), Error> {
        let mut sim = Simulation::new(m.clone())?;
        let mut history = History::new();
        sim.run(Outputs::default(), &mut history).result?;
        let sol = reference::solve(&eq, 0.0, u0, v0, &history.t, &REFERENCE)?;
        let mut worst = 0.0f64;
        for mesh in 0..system.mesh_names().len() {
            worst = worst.max(max_abs(
                &reference_deltas(&eq, &sol.history, mesh),
                &deltas(&system, &history, mesh),
            )?);
        }
        let stats = sim.stats();
        out.push(Effort {
            method,
            parameter,
            steps: stats.steps,
            rejected: stats.rejected,
            newton_iterations: stats.iterations,
            max_delta_error: worst,
        });
        Ok(())
    };
    let mut base = model.clone();
    base.solver.scheme = Scheme::AverageAcceleration;
    for dt in [1e-4, 5e-5, 2e-5, 1e-5, 5e-6] {
        let mut m = base.clone();
        m.solver.dt = dt;
        m.solver.locate_events = false;
        measure("plain", dt, &m)?;
    }
    for dt in [1e-3, 5e-4, 2.5e-4, 1e-4] {
        let mut m = base.clone();
        m.solver.dt = dt;
        measure("located", dt, &m)?;
    }
    for tol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let mut m = base.clone();
        m.solver.dt = 1e-4;
        m.solver.adaptive = Some(drivetrain::AdaptiveOptions {
            tol,
            dt_min: 1e-9,
            dt_max: 1e-2,
        });
        measure("adaptive", tol, &m)?;
    }
    Ok(out)
}
