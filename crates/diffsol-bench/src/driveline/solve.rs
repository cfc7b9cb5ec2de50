//! diffsol's runs of the driveline, its reference and the error of a run against it.

use std::cell::RefCell;

use diffsol::{
    NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};

use super::{Driveline, Regime};
use crate::{Method, Run, restart_with_rate};

fn state(v: &NalgebraVec<f64>) -> Vec<f64> {
    (0..v.len()).map(|i| v.get_index(i)).collect()
}

/// Runs the driveline with diffsol's `method` at `rtol` (and `atol = 1e-3 rtol`), recording
/// every step end when `record`.
#[must_use]
pub fn driveline_run(line: &Driveline, method: Method, rtol: f64, record: bool) -> Run {
    let regime = RefCell::new(line.initial());
    let n = 2 * line.n();
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(rtol)
        .atol([1e-3 * rtol])
        .h0(1e-5)
        .rhs_implicit(
            |x, _p, t, dy| line.rhs(&regime.borrow(), t, x, dy),
            // Affine on a contact state: J w = f(w) - f(0) at a fixed t.
            |_x, _p, t, w, jw| {
                let s = regime.borrow();
                let mut f0 = vec![0.0; w.len()];
                line.rhs(&s, t, &vec![0.0; w.len()], &mut f0);
                line.rhs(&s, t, w, jw);
                for (j, f) in jw.iter_mut().zip(f0) {
                    *j -= f;
                }
            },
        )
        .init(|_p, _t, y| y.copy_from_slice(&line.y0), n)
        .root(
            |x, _p, t, g| line.roots(&regime.borrow(), t, x, g),
            line.root_count(),
        )
        .build()
        .expect("the problem");
    with_method!(method, problem, |solver| march(
        line, &regime, solver, record
    ))
}

/// Moves the solver back to the root at `t`, switches the contact state and restarts the
/// method from the new state's rate (the forces jump there: a flank's damping, a slider's
/// level).
fn restart<'a, Eqn, S>(
    line: &Driveline,
    regime: &RefCell<Regime>,
    solver: &mut S,
    t: f64,
    index: usize,
) where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    solver.state_mut_back(t).expect("the root's state");
    let y = state(solver.state().y);
    line.switch(&mut regime.borrow_mut(), index, &y);
    let mut dy = vec![0.0; y.len()];
    line.rhs(&regime.borrow(), t, &y, &mut dy);
    restart_with_rate(solver, &dy);
}

/// Steps a solver to the end, switching the contact state at each root.
fn march<'a, Eqn, S>(line: &Driveline, regime: &RefCell<Regime>, mut solver: S, record: bool) -> Run
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let mut run = Run::default();
    let keep = |run: &mut Run, t: f64, y: &[f64]| {
        if record {
            run.t.push(t);
            run.delta.extend(line.deltas(y));
        }
    };
    keep(&mut run, 0.0, &line.y0);
    solver.set_stop_time(line.t_end).expect("stop time");
    loop {
        let stop = match solver.step() {
            Ok(stop) => stop,
            Err(e) => {
                run.failed = Some(format!("at t = {} s: {e}", solver.state().t));
                return run;
            }
        };
        run.steps += 1;
        if let OdeSolverStopReason::RootFound(t, index) = stop {
            restart(line, regime, &mut solver, t, index);
            run.roots += 1;
        }
        let now = solver.state();
        keep(&mut run, now.t, &state(now.y));
        if matches!(stop, OdeSolverStopReason::TstopReached) {
            return run;
        }
    }
}

/// The reference: diffsol's explicit 5(4) pair at rtol 1e-11 on the same equations, the
/// meshes' deflections at `times` (sorted; m, the meshes' in order at each time) from its
/// dense output within each step.
#[must_use]
pub fn reference_deltas(line: &Driveline, times: &[f64]) -> Vec<f64> {
    let regime = RefCell::new(line.initial());
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(1e-11)
        .atol([1e-14])
        .h0(1e-6)
        .rhs(|x, _p, t, dy| line.rhs(&regime.borrow(), t, x, dy))
        .init(|_p, _t, y| y.copy_from_slice(&line.y0), 2 * line.n())
        .root(
            |x, _p, t, g| line.roots(&regime.borrow(), t, x, g),
            line.root_count(),
        )
        .build()
        .expect("the reference problem");
    let mut solver = problem.tsit45().expect("tsit45");
    solver.set_stop_time(line.t_end).expect("stop time");
    let mut out = Vec::with_capacity(times.len() * line.gears.len());
    let mut next = times.partition_point(|t| *t <= 0.0);
    for _ in 0..next {
        out.extend(line.deltas(&line.y0));
    }
    while next < times.len() {
        let stop = solver.step().expect("a reference step");
        let reached = match stop {
            OdeSolverStopReason::RootFound(t, _) => t,
            OdeSolverStopReason::TstopReached => f64::INFINITY,
            OdeSolverStopReason::InternalTimestep => solver.state().t,
        };
        while next < times.len() && times[next] <= reached {
            // A run's last point may pass the end by the round-off of its last step.
            let t = times[next].min(solver.state().t);
            let y = solver.interpolate(t).expect("within the step");
            out.extend(line.deltas(&state(&y)));
            next += 1;
        }
        match stop {
            OdeSolverStopReason::RootFound(t, index) => {
                restart(line, &regime, &mut solver, t, index);
            }
            OdeSolverStopReason::TstopReached => break,
            OdeSolverStopReason::InternalTimestep => {}
        }
    }
    out
}

/// The largest `|delta - delta_ref|` (m) of any mesh over a run's own time points; infinite
/// for a run that stopped early.
#[must_use]
pub fn max_delta_error(line: &Driveline, run: &Run) -> f64 {
    if run.failed.is_some() {
        return f64::INFINITY;
    }
    let reference = reference_deltas(line, &run.t);
    assert_eq!(
        reference.len(),
        run.delta.len(),
        "the reference covers the run"
    );
    reference
        .iter()
        .zip(&run.delta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}
