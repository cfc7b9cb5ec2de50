//! `clunk orbits`: the branches of periodic orbits of a model under one harmonic load over a
//! frequency range, each from a settled orbit at its start frequency.

use drivetrain::{Signal, Valid};
use serde::Serialize;

use super::{Branch, Continuation, Shooting, follow};
use crate::Failure;
use crate::frf::{self, Direction, Start};

/// What `clunk orbits` follows.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The harmonic load whose frequency is the parameter: its index in `loads`.
    pub load: usize,
    /// The frequency range (Hz).
    pub range: (f64, f64),
    /// The grid frequencies (Hz) every branch also reports.
    pub grid: Vec<f64>,
    /// The start frequencies (Hz), one branch each.
    pub starts: Vec<f64>,
    /// The orbit's period in periods of the load.
    pub periods: u32,
    /// The fewest steps per period of the load (the step is also at most `solver.dt`).
    pub min_steps: u32,
    /// The shooting residual, relative to the state, below which an orbit is periodic.
    pub tol: f64,
    /// The most points of each branch's continuation.
    pub max_points: usize,
    /// The load periods the stepped sine at a start frequency may take to settle.
    pub settle_periods: u32,
}

/// The branches found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Orbits {
    /// The model's name.
    pub model: String,
    /// The load followed (`loads[K]`).
    pub load: usize,
    /// The orbit's period in periods of the load.
    pub periods: u32,
    /// One branch per start frequency.
    pub branches: Vec<Branch>,
}

/// Checks that `spec` applies to `model`.
///
/// # Errors
/// [`Failure::Flag`] or [`Failure::Field`] naming the flag or field and what it takes.
pub fn check(model: &Valid, source: &str, spec: &Spec) -> Result<(), Failure> {
    let field = |field: String, expected: &str| Failure::Field {
        model: source.to_owned(),
        field,
        expected: expected.to_owned(),
    };
    if spec.load >= model.loads.len() {
        return Err(Failure::flag(
            "--load",
            spec.load,
            format!(
                "the index of one of the {} loads of {source}",
                model.loads.len()
            ),
        ));
    }
    for (j, l) in model.loads.iter().enumerate() {
        if j != spec.load && !matches!(l.signal, Signal::Constant { .. }) {
            return Err(field(
                format!("loads[{j}].signal"),
                "a constant signal: an orbit follows one harmonic load, and any other load \
                 must not change with time",
            ));
        }
    }
    if !model.drives.is_empty() {
        return Err(field(
            "drives".into(),
            "no drives: the continuation follows the frequency of a load, and a prescribed \
             motion moves with time itself",
        ));
    }
    flags(spec)?;
    let shooting = shooting(spec, spec.range.0);
    super::check(model, source, &shooting)?;
    let sim = drivetrain::Simulation::of(model.clone(), source)?;
    super::without_histories(sim.system(), source)?;
    if let Some(dof) = free_rotation(sim.system()) {
        return Err(field(
            "springs".into(),
            &format!(
                "a model held to ground: {dof} turns freely with every mesh in contact, and a \
                 free rigid rotation's orbit needs a phase condition on its angle, which is not \
                 built"
            ),
        ));
    }
    Ok(())
}

/// The DOF with the largest share of a rigid-body motion of the model with every element on
/// its stiffest branch, if it has one: `K_t` singular against its largest entries.
fn free_rotation(system: &drivetrain::Drivetrain) -> Option<String> {
    let n = integrator::Residual::dim(system);
    let regime = system.stiffest_regime();
    let zero = vec![0.0; n];
    let history = vec![0.0; integrator::Residual::history_len(system)];
    let at = integrator::At {
        t: 0.0,
        regime: &regime,
        history: &history,
    };
    let k = integrator::dense_tangent(system, &at, &zero, &zero, 1.0, 0.0);
    let e = k.self_adjoint_eigen(faer::Side::Lower).ok()?;
    let values: Vec<f64> = (0..n).map(|i| e.S()[i].abs()).collect();
    let top = values.iter().fold(0.0f64, |m, x| m.max(*x));
    let (i, low) = values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    if *low > 1e-12 * top {
        return None;
    }
    let shape = e.U().col(i);
    let dof = (0..n).max_by(|a, b| shape[*a].abs().total_cmp(&shape[*b].abs()))?;
    Some(system.dof_names()[dof].clone())
}

/// The flags' values in range.
fn flags(spec: &Spec) -> Result<(), Failure> {
    let (lo, hi) = spec.range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(Failure::flag(
            "--freq",
            format!("{lo}:{hi}"),
            "LO:HI[:N] with 0 < LO < HI (Hz)",
        ));
    }
    if let Some(f) = spec.starts.iter().find(|f| !(lo..=hi).contains(*f)) {
        return Err(Failure::flag(
            "--start",
            f,
            format!("a frequency in the range {lo} to {hi} Hz"),
        ));
    }
    // Each flag: whether it is in range, its value, what it takes.
    let flags = [
        (
            "--period-multiple",
            spec.periods >= 1,
            spec.periods.to_string(),
            "a whole number of load periods, at least 1",
        ),
        (
            "--min-steps",
            spec.min_steps >= 8,
            spec.min_steps.to_string(),
            "at least 8 steps per period",
        ),
        (
            "--tol",
            spec.tol > 0.0 && spec.tol < 1e-3,
            spec.tol.to_string(),
            "a relative tolerance in (0, 1e-3)",
        ),
        (
            "--max-points",
            spec.max_points >= 2,
            spec.max_points.to_string(),
            "at least 2 points",
        ),
        (
            "--settle-periods",
            spec.settle_periods >= 2,
            spec.settle_periods.to_string(),
            "at least 2 periods",
        ),
    ];
    if let Some((flag, _, value, expected)) = flags.into_iter().find(|(_, ok, _, _)| !ok) {
        return Err(Failure::flag(flag, value, expected));
    }
    Ok(())
}

fn shooting(spec: &Spec, f: f64) -> Shooting {
    Shooting {
        load: spec.load,
        frequency_hz: f,
        min_steps: spec.min_steps,
        periods: spec.periods,
        tol: spec.tol,
        max_iter: 30,
    }
}

/// Follows a branch from each start frequency: the stepped sine settles there from the
/// equilibrium under the load's mean (as `clunk frf` starts), shooting makes the settled
/// response an orbit, and the continuation follows it both ways over the range. `progress` is
/// called at each point of the continuation.
///
/// # Errors
/// The failures of [`check`]; a run that fails or does not settle at a start frequency
/// ([`Failure::Step`], [`Failure::NoOrbit`]). A branch that cannot be continued ends with the
/// reason in [`Branch::ended`] instead.
pub fn run(
    model: &Valid,
    source: &str,
    spec: &Spec,
    progress: &(dyn Fn() + Sync),
) -> Result<Orbits, Failure> {
    check(model, source, spec)?;
    let equilibrium = frf::mean_equilibrium(model, spec.load);
    let mut branches = Vec::with_capacity(spec.starts.len());
    for &f in &spec.starts {
        let stepped = frf::Spec {
            load: spec.load,
            frequencies: vec![f],
            directions: vec![Direction::Up],
            tol: 1e-6,
            max_periods: spec.settle_periods,
            min_steps: spec.min_steps,
        };
        let (point, _) = frf::settle(
            model,
            source,
            &stepped,
            Direction::Up,
            f,
            Start::At(equilibrium.as_ref()),
        )?;
        let section = &point.poincare[point.poincare.len() - 1];
        let continuation = Continuation {
            shooting: shooting(spec, f),
            range: spec.range,
            grid: spec.grid.clone(),
            max_points: spec.max_points,
        };
        branches.push(follow(
            model,
            source,
            &continuation,
            (&section.u, &section.v),
            progress,
        )?);
    }
    Ok(Orbits {
        model: model.name.clone(),
        load: spec.load,
        periods: spec.periods,
        branches,
    })
}
