//! The convergence study: every case, scheme and step against the independent reference.

use std::path::Path;

use drivetrain::{Drivetrain, MeshSummary, Model, Outputs, Scheme, Simulation};
use integrator::{History, Residual, Stats, TimeGrid};
use metrics::max_abs;
use reference::closed_form::Oscillator;
use reference::{Equations, Options, Solution};
use serde::Serialize;

use crate::error::Error;

mod compare;
mod effort;

use compare::{Comparison, compare, reference_events};
pub use effort::{DELTA_TARGET, Effort, effort};

/// The two schemes of the study: the seed's, then clunk's default.
pub const SCHEMES: [Scheme; 2] = [Scheme::LinearAcceleration, Scheme::AverageAcceleration];

/// The runs of each case and step: each scheme with contact switched at step ends (plain), then
/// with contact transitions located inside the steps. Models without contact events run plain
/// only, the two being the same there.
pub const VARIANTS: [(Scheme, bool); 4] = [
    (Scheme::LinearAcceleration, false),
    (Scheme::AverageAcceleration, false),
    (Scheme::LinearAcceleration, true),
    (Scheme::AverageAcceleration, true),
];

/// The variants a model runs with.
pub fn variants(model: &Model) -> &'static [(Scheme, bool)] {
    let has_events = Drivetrain::new(model).is_ok_and(|d| d.event_count() > 0);
    if has_events {
        &VARIANTS
    } else {
        &VARIANTS[..2]
    }
}

/// Reference tolerances: local error 1e-12 relative, 1e-14 absolute, steps of at most 0.1 ms so
/// that no contact episode of the impact pair (>= 10 ms) can be stepped over.
pub const REFERENCE: Options = Options {
    rtol: 1e-12,
    atol: 1e-14,
    h_max: 1e-4,
    max_steps: 100_000_000,
};

/// The step cap of the reference's self-check, as a multiple of [`REFERENCE`]'s.
pub const LOOSE_H_MAX: f64 = 1.7;

/// Errors below this fraction of the series' scale are round-off: no order is read from them.
pub const ROUND_OFF: f64 = 1e-11;

/// MPE leaves out samples where `|ref| < MPE_FLOOR max |ref|`.
pub const MPE_FLOOR: f64 = 1e-3;

/// One model of the study and the steps to run it at.
#[derive(Clone, Debug)]
pub struct CasePlan {
    /// Fixture name.
    pub name: String,
    /// The model (its own `solver.dt` and `scheme` are replaced per run).
    pub model: Model,
    /// Steps, coarse to fine (s).
    pub dts: Vec<f64>,
}

/// The study's cases: the 12 fixtures at the issue's steps.
pub fn full_plan(root: &Path) -> Result<Vec<CasePlan>, Error> {
    let mut plan = Vec::new();
    for force in ["force1", "force2", "force3"] {
        for alpha in ["neg", "lin", "pos"] {
            plan.push(format!("sdof_{force}_{alpha}"));
        }
    }
    plan.extend(["ip_b0", "ip_b1mm", "ip_tip"].map(String::from));
    plan.into_iter()
        .map(|name| {
            let path = root.join("fixtures").join(format!("{name}.json"));
            let model = Model::from_path(&path)?;
            let dts = if name.starts_with("sdof") {
                vec![0.1, 0.01, 0.001, 0.0001]
            } else {
                vec![1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
            };
            Ok(CasePlan { name, model, dts })
        })
        .collect()
}

/// Errors of one series against its reference.
#[derive(Clone, Debug, Serialize)]
pub struct SeriesErrors {
    /// Column name, e.g. `gear_in.u` or `mesh.delta`.
    pub name: String,
    /// Mean absolute error (series unit).
    pub mae: f64,
    /// Mean percentage error (%), over samples with |ref| >= MPE_FLOOR max|ref|.
    pub mpe: Option<f64>,
    /// Samples MPE left out.
    pub mpe_skipped: usize,
    /// Root-mean-square error (series unit).
    pub rmse: f64,
    /// Largest absolute error (series unit).
    pub max: f64,
    /// RMSE over the reference's range (-).
    pub nrmse: Option<f64>,
    /// Largest |ref| (series unit), the scale of the errors.
    pub scale: f64,
}

impl SeriesErrors {
    fn new(name: String, reference: &[f64], simulated: &[f64]) -> Result<Self, Error> {
        let e = |r: Result<f64, metrics::MetricsError>| {
            r.map_err(|source| Error::Metric {
                name: Some(name.clone()),
                source,
            })
        };
        let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mpe = metrics::mpe(reference, simulated, MPE_FLOOR * scale)?;
        Ok(Self {
            mae: e(metrics::mae(reference, simulated))?,
            mpe: mpe.percent,
            mpe_skipped: mpe.skipped,
            rmse: e(metrics::rmse(reference, simulated))?,
            max: e(max_abs(reference, simulated))?,
            nrmse: metrics::nrmse(reference, simulated)?,
            scale,
            name,
        })
    }

    /// Whether the error is above round-off.
    pub fn resolved(&self) -> bool {
        self.max > ROUND_OFF * self.scale
    }
}

/// Contact timing of one mesh against the reference.
#[derive(Clone, Debug, Serialize)]
pub struct MeshEvents {
    /// Mesh name.
    pub name: String,
    /// First grid point in contact (s).
    pub first_contact: Option<f64>,
    /// The reference's first contact (s): the located crossing for a mesh with a clearance.
    pub first_contact_reference: Option<f64>,
    /// Newmark's first contact less the reference's (s).
    pub first_contact_error: Option<f64>,
    /// Impacts Newmark saw on its grid.
    pub impacts: u64,
    /// Entries into contact of the reference (located crossings, or grid states without a
    /// clearance).
    pub impacts_reference: u64,
    /// Newmark's first impact: (t (s), delta' (m/s)).
    pub first_impact: Option<(f64, f64)>,
    /// Newmark's slowest impact, the least |delta'| on entering contact: (t (s), delta' (m/s)).
    pub slowest_impact: Option<(f64, f64)>,
}

/// One Newmark run against the reference.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// `linear_acceleration` or `average_acceleration`.
    pub scheme: &'static str,
    /// Whether contact transitions were located inside the steps.
    pub located: bool,
    /// Step (s).
    pub dt: f64,
    /// Grid steps.
    pub steps: u64,
    /// Newton iterations over the run.
    pub newton_iterations: u64,
    /// Steps that failed and were retried as two halves.
    pub retries: u64,
    /// Why Newmark failed, if it did; the metrics are then absent.
    pub failure: Option<String>,
    /// Whether the scheme is past its stability limit at this step: the run is let go ahead
    /// ([`drivetrain::Simulation::allow_unstable`]) and marked.
    pub unstable: bool,
    /// The largest stored energy over what was supplied, as a share of the ratio that stops a
    /// run as unstable ([`drivetrain::EnergyBalance::peak_stored_ratio`] over
    /// `runaway_limit`): the check fires at 1.
    pub runaway_share: f64,
    /// u of each DOF.
    pub u: Vec<SeriesErrors>,
    /// delta of each mesh.
    pub delta: Vec<SeriesErrors>,
    /// Contact events of each mesh.
    pub events: Vec<MeshEvents>,
}

impl RunResult {
    /// The largest u error over the DOFs, relative to the largest |u| of the reference.
    pub fn u_error(&self) -> Option<(f64, bool)> {
        let max = self
            .u
            .iter()
            .map(|s| s.max)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))?;
        Some((max, self.u.iter().any(SeriesErrors::resolved)))
    }

    /// The largest delta error over the meshes.
    pub fn delta_error(&self) -> Option<(f64, bool)> {
        let max = self
            .delta
            .iter()
            .map(|s| s.max)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))?;
        Some((max, self.delta.iter().any(SeriesErrors::resolved)))
    }
}

/// The observed order between two consecutive steps, `ln(e1/e2) / ln(dt1/dt2)`.
#[derive(Clone, Debug, Serialize)]
pub struct Order {
    /// Scheme.
    pub scheme: &'static str,
    /// Whether contact transitions were located.
    pub located: bool,
    /// Coarser step (s).
    pub dt_coarse: f64,
    /// Finer step (s).
    pub dt_fine: f64,
    /// From the largest u error; `None` where the finer error is round-off.
    pub u: Option<f64>,
    /// From the largest delta error (meshes only).
    pub delta: Option<f64>,
}

/// The reference itself against a closed form, where there is one.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceCheck {
    /// What was compared.
    pub what: String,
    /// The largest difference relative to the scale (-), or the absolute time error (s).
    pub difference: f64,
}

/// Everything the study found for one case.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// Fixture name.
    pub name: String,
    /// Whether the force law or the load has kinks (backlash, steps).
    pub kinked: bool,
    /// Every run, by scheme then step.
    pub runs: Vec<RunResult>,
    /// Observed orders, by scheme, between consecutive steps.
    pub orders: Vec<Order>,
    /// Reference checks against closed forms.
    pub reference_checks: Vec<ReferenceCheck>,
    /// Reference work at the finest step: accepted steps, rejected steps.
    pub reference_steps: (u64, u64),
}

/// A Newmark run of the study.
pub struct NewmarkRun {
    /// Its history on the grid (and at located events).
    pub history: History,
    /// Its mesh events.
    pub report: Vec<MeshSummary>,
    /// Its work.
    pub stats: Stats,
    /// Whether the scheme is past its stability limit at the step (the run goes ahead).
    pub unstable: bool,
    /// The largest stored-to-supplied energy ratio over the one that stops a run.
    pub runaway_share: f64,
}

/// A Newmark run of `model` with `scheme`, event location as `locate` says, at step `dt`;
/// let go ahead past the scheme's stability limit, where it is marked.
pub fn newmark(model: &Model, scheme: Scheme, locate: bool, dt: f64) -> Result<NewmarkRun, Error> {
    let mut model = model.clone();
    model.solver.dt = dt;
    model.solver.scheme = scheme;
    model.solver.locate_events = locate;
    let mut sim = Simulation::new(model)?;
    sim.allow_unstable(true);
    let mut history = History::new();
    sim.run(Outputs::default(), &mut history).result?;
    let balance = sim.energy().balance();
    Ok(NewmarkRun {
        history,
        report: sim.report().to_vec(),
        stats: sim.stats(),
        unstable: sim.instability_warning().is_some(),
        runaway_share: balance.peak_stored_ratio / balance.runaway_limit,
    })
}

/// The grid of a model at step `dt`, as Newmark steps it.
pub fn grid_times(model: &Model, dt: f64) -> Result<Vec<f64>, Error> {
    let grid = TimeGrid::new(0.0, model.solver.t_end, dt)?;
    Ok((0..=grid.steps()).map(|k| grid.time(k)).collect())
}

/// The reference on the grid of step `dt`.
pub fn reference(model: &Model, dt: f64) -> Result<Solution, Error> {
    let eq = Equations::new(model)?;
    let (u0, v0) = eq.initial();
    Ok(reference::solve(
        &eq,
        0.0,
        u0,
        v0,
        &grid_times(model, dt)?,
        &REFERENCE,
    )?)
}

/// The model assembled, or its validation issues as a message.
fn assemble(model: &Model) -> Result<Drivetrain, Error> {
    Drivetrain::new(model).map_err(|issues| {
        Error::Load(drivetrain::LoadError::Invalid {
            source_name: model.name.clone(),
            issues,
        })
    })
}

/// A column of a history: DOF `i`'s displacements.
fn order(coarse: Option<(f64, bool)>, fine: Option<(f64, bool)>, ratio: f64) -> Option<f64> {
    let ((e1, _), (e2, resolved)) = (coarse?, fine?);
    (resolved && e2 > 0.0).then(|| (e1 / e2).ln() / ratio.ln())
}

/// Whether a model has kinks: a mesh with a clearance or a `steps` load.
pub fn kinked(model: &Model) -> bool {
    model
        .meshes
        .iter()
        .any(|m| m.backlash > 0.0 && m.alpha < 1.0)
        || model
            .loads
            .iter()
            .any(|l| matches!(l.signal, drivetrain::Signal::Steps { .. }))
}

/// The closed form of a linear SDOF fixture, if it is one.
fn closed_form(model: &Model) -> Option<impl Fn(f64) -> f64> {
    let [dof] = model.dofs.as_slice() else {
        return None;
    };
    let [spring] = model.springs.as_slice() else {
        return None;
    };
    let [load] = model.loads.as_slice() else {
        return None;
    };
    if spring.cubic != 0.0
        || !model.meshes.is_empty()
        || !model.initial.iter().all(|i| i.u == 0.0 && i.v == 0.0)
    {
        return None;
    }
    let osc = Oscillator {
        m: dof.inertia,
        c: spring.damping,
        k: spring.stiffness,
    };
    let signal = load.signal.clone();
    Some(move |t: f64| match &signal {
        drivetrain::Signal::Constant { value } => value * osc.unit_step(t),
        drivetrain::Signal::Harmonic {
            amplitude,
            omega,
            phase,
            offset,
        } if *phase == 0.0 && *offset == 0.0 => osc.harmonic(*amplitude, *omega, t),
        drivetrain::Signal::Steps { times, values } => osc.steps(times, values, t),
        _ => f64::NAN,
    })
}

/// Runs one case: the reference at each step, both schemes at each step, their comparison.
/// `tick` is called after each Newmark run.
pub fn run_case(plan: &CasePlan, mut tick: impl FnMut()) -> Result<CaseResult, Error> {
    let system = assemble(&plan.model)?;
    let eq = Equations::new(&plan.model)?;
    let variants = variants(&plan.model);
    let mut runs: Vec<Vec<RunResult>> = vec![Vec::new(); variants.len()];
    let mut reference_checks = Vec::new();
    let mut reference_steps = (0, 0);
    for (k, &dt) in plan.dts.iter().enumerate() {
        let sol = reference(&plan.model, dt)?;
        if k + 1 == plan.dts.len() {
            reference_steps = (sol.steps, sol.rejected);
            reference_checks = check_reference(plan, &eq, &sol, dt)?;
        }
        for (s, &(scheme, located)) in variants.iter().enumerate() {
            runs[s].push(run_variant(
                plan,
                &system,
                &eq,
                &sol,
                (scheme, located),
                dt,
            )?);
            tick();
        }
    }
    let mut orders = Vec::new();
    for (s, scheme_runs) in runs.iter().enumerate() {
        for w in scheme_runs.windows(2) {
            let ratio = w[0].dt / w[1].dt;
            orders.push(Order {
                scheme: variants[s].0.name(),
                located: variants[s].1,
                dt_coarse: w[0].dt,
                dt_fine: w[1].dt,
                u: order(w[0].u_error(), w[1].u_error(), ratio),
                delta: order(w[0].delta_error(), w[1].delta_error(), ratio),
            });
        }
    }
    Ok(CaseResult {
        name: plan.name.clone(),
        kinked: kinked(&plan.model),
        runs: runs.into_iter().flatten().collect(),
        orders,
        reference_checks,
        reference_steps,
    })
}

/// The reference's own checks at the finest step `dt`: against the closed form where there is
/// one, against itself at a looser tolerance, and (ip_b1mm) its first contact against the
/// free-flight time.
fn check_reference(
    plan: &CasePlan,
    eq: &Equations,
    sol: &reference::Solution,
    dt: f64,
) -> Result<Vec<ReferenceCheck>, Error> {
    let mut checks = Vec::new();
    if let Some(exact) = closed_form(&plan.model) {
        let r = &sol.history;
        let scale = r.t.iter().map(|&t| exact(t).abs()).fold(0.0, f64::max);
        let diff =
            r.t.iter()
                .zip(r.displacement(0))
                .map(|(&t, u)| (u - exact(t)).abs())
                .fold(0.0, f64::max);
        checks.push(ReferenceCheck {
            what: format!("max |u_ref - u_exact| / max |u_exact| on the dt = {dt} grid"),
            difference: diff / scale,
        });
    }
    // The reference against itself at a 100 times looser tolerance and a step cap 1.7 times
    // larger, on every second point of the grid (so that neither the grid, the tolerance nor the
    // cap chooses the same steps): an upper estimate of its own error.
    let loose = Options {
        rtol: 100.0 * REFERENCE.rtol,
        atol: 100.0 * REFERENCE.atol,
        h_max: LOOSE_H_MAX * REFERENCE.h_max,
        ..REFERENCE
    };
    let (u0, v0) = eq.initial();
    let every_second: Vec<f64> = sol.history.t.iter().step_by(2).copied().collect();
    let other = reference::solve(eq, 0.0, u0, v0, &every_second, &loose)?;
    let scale = sol.history.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tight: Vec<f64> = (0..sol.history.len())
        .step_by(2)
        .flat_map(|k| sol.history.state(k).u.to_vec())
        .collect();
    let diff = max_abs(&tight, &other.history.u)?;
    checks.push(ReferenceCheck {
        what: format!(
            "max |u_ref - u_ref(100 x tolerance, {LOOSE_H_MAX} x step cap, every second point)| / max |u_ref| on the dt = {dt} grid"
        ),
        difference: diff / scale,
    });
    if plan.name == "ip_b1mm" {
        let (first, _) = reference_events(eq, sol, 0);
        if let Some(t) = first {
            checks.push(ReferenceCheck {
                what: "first contact t_ref - sqrt(2 I1 b / (R1 T)) (s)".into(),
                difference: t - 1.0 / 3.0,
            });
        }
    }
    Ok(checks)
}

/// One Newmark run of a case, compared with the reference `sol` on its grid; a run that fails
/// is a result with its failure, not an error.
fn run_variant(
    plan: &CasePlan,
    system: &drivetrain::Drivetrain,
    eq: &Equations,
    sol: &reference::Solution,
    (scheme, located): (Scheme, bool),
    dt: f64,
) -> Result<RunResult, Error> {
    let failed = |failure: Option<String>| RunResult {
        scheme: scheme.name(),
        located,
        dt,
        steps: 0,
        newton_iterations: 0,
        retries: 0,
        failure,
        unstable: false,
        runaway_share: 0.0,
        u: Vec::new(),
        delta: Vec::new(),
        events: Vec::new(),
    };
    Ok(match newmark(&plan.model, scheme, located, dt) {
        Ok(run) => {
            let Comparison { u, delta, events } =
                compare(system, eq, &run.history, &run.report, sol)?;
            RunResult {
                steps: (run.history.len() - 1) as u64,
                newton_iterations: run.stats.iterations,
                retries: run.stats.retries,
                unstable: run.unstable,
                runaway_share: run.runaway_share,
                u,
                delta,
                events,
                ..failed(None)
            }
        }
        Err(failure) => failed(Some(failure.to_string())),
    })
}

#[cfg(test)]
mod tests;
