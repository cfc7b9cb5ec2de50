//! The impact pair of `fixtures/ip_b1mm.json` written for diffsol: the same equations as the
//! engine's (seed eqs. 8-9, the mesh damping gated to contact, the shaft to ground, the constant
//! torque) in first-order form `y = [u1, u2, v1, v2]`, with the two flanks as root functions
//! `[delta - b, -delta - b]`. At each root the run moves back to it, switches the contact state
//! and restarts the method from the new state's rate (the force law is discontinuous there: the
//! damping acts in contact only), as the engine restarts its acceleration.
//!
//! [`clunk_run`] runs the engine's located adaptive or fixed step on the same file;
//! [`max_delta_error`] compares either with the reference (`crates/reference`, DOP853 at
//! rtol 1e-12, as the convergence study does) on the run's own time points.
//!
//! [`driveline`] does the same for a driveline with clutch hysteresis and friction
//! (`fixtures/driveline_tip_in.json`), which the reference crate does not model.

/// Builds `method`'s solver from `problem` and evaluates `body` with it bound to `solver`:
/// each method's solver is a type of its own, so the dispatch is written once here.
macro_rules! with_method {
    ($method:expr, $problem:expr, |$solver:ident| $body:expr) => {
        match $method {
            Method::Tsit45 => {
                let $solver = $problem.tsit45().expect("tsit45");
                $body
            }
            Method::TrBdf2 => {
                let $solver = $problem.tr_bdf2::<NalgebraLU<f64>>().expect("tr_bdf2");
                $body
            }
            Method::Esdirk34 => {
                let $solver = $problem.esdirk34::<NalgebraLU<f64>>().expect("esdirk34");
                $body
            }
            Method::Bdf => {
                let $solver = $problem.bdf::<NalgebraLU<f64>>().expect("bdf");
                $body
            }
        }
    };
}

pub mod driveline;

use std::cell::Cell;
use std::path::Path;

use baseline::ImpactPair;
use diffsol::{
    NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use drivetrain::{AdaptiveOptions, Model, Outputs, Simulation};
use integrator::History;
use reference::{Equations, Options};

/// The loosest tolerance of each solver in the work-precision sweep (`work_precision`) that
/// reaches max |delta - delta_ref| <= 5e-7 m on ip_b1mm: clunk's (`None`) and each of
/// diffsol's methods.
pub const SETTINGS: [(Option<Method>, f64); 5] = [
    (None, 3e-8),
    (Some(Method::Tsit45), 3e-5),
    (Some(Method::TrBdf2), 1e-5),
    (Some(Method::Esdirk34), 1e-6),
    (Some(Method::Bdf), 1e-6),
];

/// The accuracy of the comparison (m): 1e-3 of ip_b1mm's half-clearance.
pub const TARGET: f64 = 5e-7;

/// diffsol's methods compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Tsitouras' explicit 5(4) pair.
    Tsit45,
    /// The TR-BDF2 SDIRK pair (order 2).
    TrBdf2,
    /// The ESDIRK 3(4) pair.
    Esdirk34,
    /// Variable-order BDF (1-5).
    Bdf,
}

impl Method {
    /// All of them, in the order of the report.
    pub const ALL: [Self; 4] = [Self::Tsit45, Self::TrBdf2, Self::Esdirk34, Self::Bdf];

    /// The method's name in diffsol.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tsit45 => "tsit45",
            Self::TrBdf2 => "tr_bdf2",
            Self::Esdirk34 => "esdirk34",
            Self::Bdf => "bdf",
        }
    }
}

/// The pair's equations, its parameters read from the model file.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    p: ImpactPair,
    /// Initial angles (rad) and rates (rad/s).
    y0: [f64; 4],
    t_end: f64,
}

/// The contact state: `[drive flank, coast flank]` engaged.
type Regime = [bool; 2];

impl Pair {
    /// The pair of a model file (`fixtures/ip_b1mm.json`'s fields): its two DOFs' initial
    /// angles and rates from the `initial` entries that name them (0 where none does).
    pub fn from_path(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).expect("the model file");
        let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        let initial = |dof: usize, field: &str| {
            let name = &json["dofs"][dof]["name"];
            json["initial"]
                .as_array()
                .into_iter()
                .flatten()
                .find(|i| &i["dof"] == name)
                .and_then(|i| i[field].as_f64())
                .unwrap_or(0.0)
        };
        Self {
            p: ImpactPair::from_model(&json),
            y0: [
                initial(0, "u"),
                initial(1, "u"),
                initial(0, "v"),
                initial(1, "v"),
            ],
            t_end: json["solver"]["t_end"].as_f64().expect("solver.t_end"),
        }
    }

    /// The end time (s).
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// `delta = r1 u1 - r2 u2` (eq. 8).
    fn delta(&self, a: f64, b: f64) -> f64 {
        self.p.radius[0] * a - self.p.radius[1] * b
    }

    /// The flanks engaged at angles `u1`, `u2`.
    fn regime(&self, y: &[f64; 4]) -> Regime {
        let d = self.delta(y[0], y[1]);
        [d > self.p.half_clearance, -d > self.p.half_clearance]
    }

    /// The mesh force's stiffness slope and damping on a contact state, and its offset
    /// (eq. 9 times the stiffness: `k (delta -+ (1 - alpha) b)` in contact, `alpha k delta`
    /// in the clearance).
    fn law(&self, regime: Regime) -> (f64, f64, f64) {
        let (k, c, b, al) = (
            self.p.mesh_stiffness,
            self.p.mesh_damping,
            self.p.half_clearance,
            self.p.alpha,
        );
        match regime {
            [true, _] => (k, c, -k * (1.0 - al) * b),
            [false, true] => (k, c, k * (1.0 - al) * b),
            [false, false] => (al * k, al * c, 0.0),
        }
    }

    /// `dy/dt` on a contact state: `J1 a1 = T - r1 f`, `J2 a2 = r2 f - k_s u2 - c_s v2`.
    fn rhs(&self, regime: Regime, y: [f64; 4]) -> [f64; 4] {
        let (ks, cs, offset) = self.law(regime);
        let f = ks * self.delta(y[0], y[1]) + cs * self.delta(y[2], y[3]) + offset;
        let [k_s, c_s] = self.p.shaft;
        [
            y[2],
            y[3],
            (self.p.torque - self.p.radius[0] * f) / self.p.inertia[0],
            (self.p.radius[1] * f - k_s * y[1] - c_s * y[3]) / self.p.inertia[1],
        ]
    }

    /// The Jacobian of [`Self::rhs`] times `w` (exact: the law is linear on a contact state).
    fn jac(&self, regime: Regime, w: [f64; 4]) -> [f64; 4] {
        let (ks, cs, _) = self.law(regime);
        let df = ks * self.delta(w[0], w[1]) + cs * self.delta(w[2], w[3]);
        let [k_s, c_s] = self.p.shaft;
        [
            w[2],
            w[3],
            -self.p.radius[0] * df / self.p.inertia[0],
            (self.p.radius[1] * df - k_s * w[1] - c_s * w[3]) / self.p.inertia[1],
        ]
    }
}

/// A run: its time points, the mesh deflection at each, and its work.
#[derive(Clone, Debug, Default)]
pub struct Run {
    /// Step ends (s), the located contact switches among them.
    pub t: Vec<f64>,
    /// `delta` at each (m), the meshes' in order.
    pub delta: Vec<f64>,
    /// Accepted steps.
    pub steps: u64,
    /// Contact switches located.
    pub roots: u64,
    /// Why the run stopped before its end, if it did (the solver's error and its time).
    pub failed: Option<String>,
}

fn four(v: &NalgebraVec<f64>) -> [f64; 4] {
    std::array::from_fn(|i| v.get_index(i))
}

/// Runs the pair with diffsol's `method` at `rtol` (and `atol = 1e-3 rtol` of the angles'
/// scale, 1e-3 rad), recording every step end when `record`.
pub fn diffsol_run(pair: &Pair, method: Method, rtol: f64, record: bool) -> Run {
    let regime = Cell::new(pair.regime(&pair.y0));
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(rtol)
        .atol([1e-3 * rtol])
        .h0(1e-4)
        .rhs_implicit(
            |x, _p, _t, y| {
                let dy = pair.rhs(regime.get(), [x[0], x[1], x[2], x[3]]);
                y.copy_from_slice(&dy);
            },
            |_x, _p, _t, w, y| {
                let dy = pair.jac(regime.get(), [w[0], w[1], w[2], w[3]]);
                y.copy_from_slice(&dy);
            },
        )
        .init(|_p, _t, y| y.copy_from_slice(&pair.y0), 4)
        .root(
            |x, _p, _t, g| {
                let d = pair.delta(x[0], x[1]);
                g[0] = d - pair.p.half_clearance;
                g[1] = -d - pair.p.half_clearance;
            },
            2,
        )
        .build()
        .expect("the problem");
    with_method!(method, problem, |solver| march(
        pair, &regime, solver, record
    ))
}

/// Restarts `solver` at its current state with the rate `dy` of the state switched to: the
/// method's stored rate is the old state's, and so is the implicit methods' Jacobian, which a
/// checkpoint renews.
fn restart_with_rate<'a, Eqn, S>(solver: &mut S, dy: &[f64])
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let state = solver.state_mut();
    for (i, &x) in dy.iter().enumerate() {
        state.dy.set_index(i, x);
    }
    solver.checkpoint();
}

/// Steps a solver to the end, switching the contact state at each root.
fn march<'a, Eqn, S>(pair: &Pair, regime: &Cell<Regime>, mut solver: S, record: bool) -> Run
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let mut run = Run::default();
    let keep = |run: &mut Run, t: f64, y: [f64; 4]| {
        if record {
            run.t.push(t);
            run.delta.push(pair.delta(y[0], y[1]));
        }
    };
    keep(&mut run, 0.0, pair.y0);
    solver.set_stop_time(pair.t_end).expect("stop time");
    loop {
        let stop = solver.step().expect("a step");
        run.steps += 1;
        match stop {
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::RootFound(t, flank) => {
                solver.state_mut_back(t).expect("the root's state");
                let y = four(solver.state().y);
                // The flank that switched is engaged if its function is rising: the root may
                // be `g = 0` exactly, where the signs do not tell.
                let mut now = pair.regime(&y);
                let rate = pair.delta(y[2], y[3]);
                now[flank] = if flank == 0 { rate > 0.0 } else { rate < 0.0 };
                regime.set(now);
                restart_with_rate(&mut solver, &pair.rhs(regime.get(), y));
                run.roots += 1;
            }
            OdeSolverStopReason::TstopReached => {
                let state = solver.state();
                keep(&mut run, state.t, four(state.y));
                return run;
            }
        }
        let state = solver.state();
        let y = four(state.y);
        keep(&mut run, state.t, y);
    }
}

/// How the engine steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stepping {
    /// Located adaptive steps at this error tolerance.
    Adaptive(f64),
    /// Located fixed steps of this length (s).
    Fixed(f64),
}

/// The engine's located run of the model, recording every step when `record`.
pub fn clunk_run(model: &Model, stepping: Stepping, record: bool) -> Run {
    let mut model = model.clone();
    match stepping {
        Stepping::Adaptive(tol) => {
            model.solver.adaptive = Some(AdaptiveOptions {
                tol,
                dt_min: 1e-9,
                dt_max: 1e-2,
            });
        }
        Stepping::Fixed(dt) => {
            model.solver.adaptive = None;
            model.solver.dt = dt;
        }
    }
    let mut sim = Simulation::new(model).expect("a valid model");
    let mut run = Run::default();
    if record {
        let mut history = History::new();
        sim.run(Outputs::default(), &mut history)
            .result
            .expect("the run");
        let system = drivetrain::Drivetrain::new(sim.model()).expect("valid");
        let meshes = sim.model().meshes.len();
        run.t.clone_from(&history.t);
        run.delta = (0..history.len())
            .flat_map(|k| (0..meshes).map(move |m| (k, m)))
            .map(|(k, m)| system.delta(m, history.state(k).u))
            .collect();
    } else {
        sim.integrate(()).expect("the run");
    }
    let stats = sim.stats();
    run.steps = stats.steps;
    run.roots = stats.events;
    run
}

/// The largest `|delta - delta_ref|` (m) over a run's own time points.
pub fn max_delta_error(model: &Model, run: &Run) -> f64 {
    let eq = Equations::new(model).expect("the reference's equations");
    let (u0, v0) = eq.initial();
    // The convergence study's reference: the solver's own tolerances, its step capped below
    // the shortest contact episode.
    let options = Options {
        h_max: 1e-4,
        ..Options::default()
    };
    let sol = reference::solve(&eq, 0.0, u0, v0, &run.t, &options).expect("the reference");
    (0..sol.history.len())
        .map(|k| (eq.delta(0, sol.history.state(k).u) - run.delta[k]).abs())
        .fold(0.0, f64::max)
}

/// Asserts that each benchmarked setting (`None` clunk's, else a diffsol method's), run by
/// `run`, reaches `target` by `error`, and that clunk at the looser tolerance `loose` does
/// not: the settings are the cheap end of what reaches it.
#[cfg(test)]
fn assert_settings_reach(
    settings: &[(Option<Method>, f64)],
    target: f64,
    loose: f64,
    run: impl Fn(Option<Method>, f64) -> Run,
    error: impl Fn(&Run) -> f64,
) {
    for &(solver, tol) in settings {
        let err = error(&run(solver, tol));
        assert!(err <= target, "{solver:?} at {tol:e}: {err:e} m");
    }
    let err = error(&run(None, loose));
    assert!(err > target, "clunk at {loose:e}: {err:e} m");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn ip_b1mm() -> (Model, Pair) {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
        (
            Model::from_path(&path).expect("fixture"),
            Pair::from_path(&path),
        )
    }

    /// diffsol's equations are the engine's: at a tight tolerance its explicit 5(4) pair
    /// agrees with the reference (DOP853, its own equations) to far below the comparison's
    /// accuracy, and switches contact as often as the engine's located run.
    #[test]
    fn the_diffsol_model_is_the_reference_model() {
        let (model, pair) = ip_b1mm();
        let run = diffsol_run(&pair, Method::Tsit45, 1e-9, true);
        let err = max_delta_error(&model, &run);
        assert!(err < 1e-9, "tsit45 at rtol 1e-9: {err:e} m");
        let clunk = clunk_run(&model, Stepping::Adaptive(1e-8), false);
        assert_eq!(run.roots, clunk.roots);
    }

    /// Each benchmarked setting reaches the accuracy, and a tenfold looser one of clunk's does
    /// not: the settings are the cheap end of what reaches it.
    #[test]
    fn each_setting_reaches_the_accuracy() {
        let (model, pair) = ip_b1mm();
        assert_settings_reach(
            &SETTINGS,
            TARGET,
            3e-7,
            |solver, tol| match solver {
                None => clunk_run(&model, Stepping::Adaptive(tol), true),
                Some(m) => diffsol_run(&pair, m, tol, true),
            },
            |run| max_delta_error(&model, run),
        );
    }
}
