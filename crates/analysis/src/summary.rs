//! The summary of one run, as `clunk simulate --summary` writes it and the Python package
//! returns it: the settings, the work done, the impact report, the energy balance.

use drivetrain::plausibility::Warning;
use drivetrain::{EnergyBalance, MeshSummary, Simulation};
use serde::Serialize;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It reached its end time and everything was written.
    Completed,
    /// It failed ([`Summary::error`] says why).
    Failed,
    /// Its reader left (a closed pipe) before the end: what was asked for was delivered.
    Stopped,
}

/// Newton's work over a run.
#[derive(Clone, Debug, Serialize)]
pub struct NewtonSummary {
    /// Iterations in all.
    pub total: u64,
    /// Most iterations in one step.
    pub max_per_step: usize,
}

/// The summary of a run (docs/model-format.md, "The summary").
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// How it ended.
    pub status: Status,
    /// Why it failed, when it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The model's name.
    pub model: String,
    /// The scheme's name, as the file writes it.
    pub scheme: &'static str,
    /// Newmark's gamma of the scheme.
    pub gamma: f64,
    /// Newmark's beta of the scheme.
    pub beta: f64,
    /// Grid step (s).
    pub dt: f64,
    /// End time asked for (s).
    pub t_end: f64,
    /// Time reached (s).
    pub t_reached: f64,
    /// Grid steps in the run (accepted steps when adaptive).
    pub steps: u64,
    /// Steps taken, counting the extra ones that land on load breakpoints and events.
    pub integrator_steps: u64,
    /// Whether the steps were adaptive.
    pub adaptive: bool,
    /// Adaptive steps rejected by the error estimate.
    pub rejected_steps: u64,
    /// Of those, the ones tried first after a located event (a step size that suited the
    /// regime before the switch).
    pub rejected_after_event: u64,
    /// Newton's work.
    pub newton_iterations: NewtonSummary,
    /// Steps that failed and were retried as two half steps.
    pub retries: u64,
    /// Steps whose interpolant touched a flank that neither end reached, probed with a
    /// shorter step.
    pub probes: u64,
    /// Wall-clock time of the integration (s).
    pub wall_time_s: f64,
    /// Time-history rows written.
    pub rows_written: u64,
    /// The impact report, one summary per mesh.
    pub meshes: Vec<MeshSummary>,
    /// The energy balance's largest residual ([`drivetrain::EnergyLedger`]).
    pub energy: EnergyBalance,
    /// The highest natural frequency with every mesh in contact (rad/s), when asked for.
    pub omega_max: Option<f64>,
    /// The model's plausibility warnings, each with its code
    /// ([`drivetrain::plausibility::warnings`]).
    pub warnings: Vec<Warning>,
}

impl Summary {
    /// The summary of `sim` as it stands after a run that ended with `status` (and `error`),
    /// took `wall_time_s` and wrote `rows_written` rows; `omega_max` when the front end asked
    /// for it (an eigenproblem).
    #[must_use]
    pub fn of(
        sim: &mut Simulation,
        status: Status,
        error: Option<String>,
        wall_time_s: f64,
        rows_written: u64,
        omega_max: Option<f64>,
    ) -> Self {
        let warnings = drivetrain::plausibility::warnings(sim);
        let model = sim.model();
        let solver = &model.solver;
        let newmark = solver.newmark();
        let stats = sim.stats();
        Self {
            status,
            error,
            model: model.name.clone(),
            scheme: solver.scheme.name(),
            gamma: newmark.gamma,
            beta: newmark.beta,
            dt: solver.dt,
            t_end: solver.t_end,
            t_reached: sim.state().t,
            steps: sim.grid().map_or(stats.steps, |g| g.steps()),
            integrator_steps: stats.steps,
            adaptive: solver.adaptive.is_some(),
            rejected_steps: stats.rejected,
            rejected_after_event: stats.rejected_after_event,
            newton_iterations: NewtonSummary {
                total: stats.iterations,
                max_per_step: stats.max_iterations,
            },
            retries: stats.retries,
            probes: stats.probes,
            wall_time_s,
            rows_written,
            meshes: sim.report().to_vec(),
            energy: sim.energy().balance(),
            omega_max,
            warnings,
        }
    }
}
