//! Periodic orbits of a drivetrain under a harmonic load, by shooting: the state at the start
//! of a period that one period of the run returns to, found by Newton's method on the
//! shooting residual with the monodromy matrix of the discrete Newmark map as its Jacobian
//! ([`integrator::Monodromy`]), and the orbit's Floquet multipliers, that matrix's eigenvalues.
//!
//! The chain crosses located events (contact switches) with their saltation, so impacting
//! orbits are shot as smooth ones are. Models with element histories (sliders) are not
//! covered: their state would have to carry the anchors. [`follow`] continues an orbit in
//! frequency by pseudo-arclength ([`branch`]), with its bifurcations ([`detect`]).

use drivetrain::{Initial, Model, Signal, Simulation, Valid};
use faer::Mat;
use faer::linalg::solvers::Solve;
use serde::Serialize;

use crate::Failure;

use integrator::Monodromy;

mod branch;
mod detect;
mod landing;
mod measure;
mod output;
mod run;
pub use branch::{Bifurcation, Branch, Continuation, Point, follow};
pub use run::{Orbits, Spec, check as check_spec, run};

/// What a shooting solve looks for.
#[derive(Clone, Debug)]
pub struct Shooting {
    /// The index of the harmonic load in `loads`.
    pub load: usize,
    /// The load's frequency (Hz).
    pub frequency_hz: f64,
    /// Grid steps per period of the load (the step is also at most `solver.dt`).
    pub min_steps: u32,
    /// The orbit's period in periods of the load (1; 2 for a period-doubled orbit).
    pub periods: u32,
    /// The shooting residual's size, relative to the orbit's state, below which it is
    /// periodic.
    pub tol: f64,
    /// Newton iterations at most.
    pub max_iter: u32,
}

/// A periodic orbit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Orbit {
    /// The frequency (Hz).
    pub frequency_hz: f64,
    /// The free DOFs, in the order of the state.
    pub dofs: Vec<String>,
    /// The state at the start of the period: displacements (rad or m).
    pub u: Vec<f64>,
    /// Velocities (rad/s or m/s).
    pub v: Vec<f64>,
    /// The Floquet multipliers `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Whether every multiplier lies inside the unit circle.
    pub stable: bool,
    /// The Newton iterations taken.
    pub iterations: u32,
    /// The shooting residual at the end, relative to the state.
    pub residual: f64,
    /// How the orbit's start moves with the frequency, `d(u, v)/df` (rad/Hz, rad/s/Hz): from
    /// `(M - I) dy + (dPhi/df) df = 0`, the branch's tangent in frequency; none with a
    /// prescribed motion, and not finite at a fold (a multiplier at 1), where `M - I` is
    /// singular and the branch turns.
    pub slope: Option<Vec<f64>>,
    /// The events located over the period (contact switches).
    pub events: usize,
    /// Half the peak-to-peak over the period of each coordinate of `[u; v]`, at the steps.
    pub amplitudes: Vec<f64>,
}

/// The model at `spec`'s frequency over one period on a grid of at least `min_steps` steps,
/// starting from `(u, v)` on its free DOFs.
fn one_period(model: &Model, spec: &Shooting, free: &[String], y: &[f64]) -> Model {
    let (mut m, _) = crate::frf::on_grid(
        model,
        spec.load,
        spec.frequency_hz,
        spec.min_steps,
        spec.periods.max(1),
    );
    let k = free.len();
    m.initial = free
        .iter()
        .enumerate()
        .map(|(i, dof)| Initial {
            dof: dof.clone(),
            u: y[i],
            v: y[k + i],
        })
        .collect();
    m
}

/// One period from `y`: the end state and its derivatives.
fn shoot_once(
    model: &Model,
    source: &str,
    spec: &Shooting,
    free: &[String],
    y: &[f64],
) -> Result<Period, Failure> {
    let m = one_period(model, spec, free, y);
    let scheme = m.solver.newmark();
    let mut sim = Simulation::with_source(m, source)?;
    let period = 1.0 / spec.frequency_hz;
    let rate = load_rate(sim.model(), sim.system(), spec.load);
    let chain = Monodromy::new(sim.system(), scheme.beta, scheme.gamma).with_loads(period, rate);
    let index: Vec<usize> = free
        .iter()
        .map(|d| sim.system().dof_index(d).unwrap_or(0))
        .collect();
    let mut watch = (chain, Span::new(index.clone()));
    sim.integrate(&mut watch).map_err(Failure::Step)?;
    let (chain, span) = watch;
    if let Some((t, why)) = chain.unresolved {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: format!("loads[{}]", spec.load),
            expected: format!(
                "an orbit whose events the monodromy can follow (at t = {t} s of the period: \
                 {why})"
            ),
        });
    }
    let s = sim.state();
    let mut end: Vec<f64> = index.iter().map(|&i| s.u[i]).collect();
    end.extend(index.iter().map(|&i| s.v[i]));
    let by_period = chain.period_column();
    Ok(Period {
        amplitudes: span.amplitudes(),
        events: chain.events,
        end,
        monodromy: chain.matrix(),
        by_period,
    })
}

/// The lowest and highest value of each free coordinate over a run, at its steps.
struct Span {
    index: Vec<usize>,
    low: Vec<f64>,
    high: Vec<f64>,
}

impl Span {
    fn new(index: Vec<usize>) -> Self {
        let n = 2 * index.len();
        Self {
            index,
            low: vec![f64::INFINITY; n],
            high: vec![f64::NEG_INFINITY; n],
        }
    }

    fn add(&mut self, state: &integrator::State<'_>) {
        let k = self.index.len();
        for (j, &i) in self.index.iter().enumerate() {
            for (c, x) in [(j, state.u[i]), (k + j, state.v[i])] {
                self.low[c] = self.low[c].min(x);
                self.high[c] = self.high[c].max(x);
            }
        }
    }

    fn amplitudes(&self) -> Vec<f64> {
        self.high
            .iter()
            .zip(&self.low)
            .map(|(h, l)| 0.5 * (h - l))
            .collect()
    }
}

impl integrator::Observer<drivetrain::Drivetrain> for Span {
    fn initial(
        &mut self,
        _system: &drivetrain::Drivetrain,
        _run: &integrator::Run,
        state: &integrator::State<'_>,
    ) -> std::ops::ControlFlow<()> {
        self.add(state);
        std::ops::ControlFlow::Continue(())
    }

    fn substep(&mut self, _system: &drivetrain::Drivetrain, step: &integrator::Substep<'_>) {
        self.add(&step.end);
    }
}

/// `F'(t)` of the harmonic `loads[load]` of `model` (the others constant, as [`check`] asks):
/// `A omega cos(omega t + phase)` on its DOF.
fn load_rate(model: &Model, system: &drivetrain::Drivetrain, load: usize) -> integrator::LoadRate {
    let l = &model.loads[load];
    let dof = system.dof_index(&l.dof).unwrap_or(0);
    let Signal::Harmonic {
        amplitude,
        omega,
        phase,
        ..
    } = l.signal
    else {
        return Box::new(|_, _| {});
    };
    Box::new(move |t, f| f[dof] += amplitude * omega * (omega * t + phase).cos())
}

/// One period of the run from a start: where it ends, and the derivatives of the end by the
/// start and by the period.
pub(crate) struct Period {
    /// Half the peak-to-peak of each coordinate over the period.
    amplitudes: Vec<f64>,
    /// The events crossed.
    events: usize,
    /// The free DOFs' `[u; v]` at the period's end.
    end: Vec<f64>,
    /// `d end / d start`.
    monodromy: Mat<f64>,
    /// `d end / dT` at the same start and grid of steps (none with a prescribed motion): with
    /// `T = 1 / f`, the continuation's derivative by frequency is `-by_period / f^2`.
    by_period: Option<Vec<f64>>,
}

/// The periodic orbit of `model` under its harmonic `loads[spec.load]` at
/// `spec.frequency_hz`, by Newton's method on `R(y) = Phi_T(y) - y` from `start` (default:
/// the model's initial state), with `dR/dy = M - I`, `M` the monodromy.
///
/// # Errors
/// [`Failure::Field`] for a load that is not harmonic, an alpha scheme, a model with element
/// histories, a start of the wrong length, or an orbit that meets an event; [`Failure::Step`] for a run that fails; [`Failure::Undecided`]
/// when Newton does not converge.
pub fn shoot(
    model: &Valid,
    source: &str,
    spec: &Shooting,
    start: Option<(&[f64], &[f64])>,
) -> Result<Orbit, Failure> {
    check(model, source, spec)?;
    let field = |field: String, expected: &str| Failure::Field {
        model: source.to_owned(),
        field,
        expected: expected.to_owned(),
    };
    let sim = Simulation::of(model.clone(), source)?;
    let system = sim.system();
    without_histories(system, source)?;
    let (free, mut y) = free_start(model, system, start);
    let k = free.len();
    if y.len() != 2 * k {
        return Err(field(
            "start".into(),
            "one displacement and one velocity per DOF without a prescribed motion",
        ));
    }
    let mut iterations = 0;
    loop {
        let period = shoot_once(model, source, spec, &free, &y)?;
        let r: Vec<f64> = period.end.iter().zip(&y).map(|(a, b)| a - b).collect();
        let size = relative(&r, &y, &period.end);
        if size <= spec.tol || iterations >= spec.max_iter {
            if size > spec.tol {
                return Err(Failure::NoOrbit {
                    frequency_hz: spec.frequency_hz,
                    residual: size,
                    iterations,
                });
            }
            return Ok(orbit(spec, free, y, period, iterations, size));
        }
        let mut j = period.monodromy;
        for i in 0..2 * k {
            j[(i, i)] -= 1.0;
        }
        let rhs = Mat::from_fn(2 * k, 1, |i, _| -r[i]);
        let dy = j.partial_piv_lu().solve(&rhs);
        for i in 0..2 * k {
            y[i] += dy[(i, 0)];
        }
        iterations += 1;
    }
}

/// `|r|_inf` relative to the larger of the start's and the end's `|.|_inf`.
fn relative(r: &[f64], start: &[f64], end: &[f64]) -> f64 {
    let scale = start
        .iter()
        .chain(end)
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    r.iter().fold(0.0f64, |m, x| m.max(x.abs())) / scale
}

/// The orbit starting at `y` on `free`, from its period's run.
fn orbit(
    spec: &Shooting,
    free: Vec<String>,
    y: Vec<f64>,
    period: Period,
    iterations: u32,
    residual: f64,
) -> Orbit {
    let k = free.len();
    let events = period.events;
    let amplitudes = period.amplitudes.clone();
    let multipliers = multipliers(&period.monodromy);
    let stable = multipliers.iter().all(|[re, im]| re.hypot(*im) < 1.0);
    let slope = period
        .by_period
        .map(|c| slope(&period.monodromy, &c, spec.frequency_hz));
    Orbit {
        frequency_hz: spec.frequency_hz,
        dofs: free,
        u: y[..k].to_vec(),
        v: y[k..].to_vec(),
        multipliers,
        stable,
        iterations,
        residual,
        slope,
        events,
        amplitudes,
    }
}

/// Refuses a model with element histories (sliders): the shooting state does not carry their
/// anchors.
fn without_histories(system: &drivetrain::Drivetrain, source: &str) -> Result<(), Failure> {
    if integrator::Residual::history_len(system) > 0 {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: "frictions".into(),
            expected: "a model without element histories (sliders): orbits with them are not \
                       computed yet"
                .into(),
        });
    }
    Ok(())
}

/// Checks that `spec` applies to `model`: its load is harmonic, its scheme of the Newmark
/// family.
fn check(model: &Model, source: &str, spec: &Shooting) -> Result<(), Failure> {
    let field = |field: String, expected: &str| Failure::Field {
        model: source.to_owned(),
        field,
        expected: expected.to_owned(),
    };
    if !matches!(
        model.loads.get(spec.load).map(|l| &l.signal),
        Some(Signal::Harmonic { .. })
    ) {
        return Err(field(
            format!("loads[{}].signal", spec.load),
            "a harmonic signal (kind \"harmonic\") whose frequency the orbit follows",
        ));
    }
    let scheme = model.solver.newmark();
    if scheme.alpha_m != 0.0 || scheme.alpha_f != 0.0 {
        return Err(field(
            "solver.scheme".into(),
            "a scheme of the Newmark family (average_acceleration, linear_acceleration, \
             newmark): the alpha schemes' map carries the last step's forces, which the \
             monodromy does not yet",
        ));
    }
    Ok(())
}

/// The free DOFs (those without a prescribed motion) and the start `(u, v)` on them: `start`,
/// or the model's initial state.
fn free_start(
    model: &Model,
    system: &drivetrain::Drivetrain,
    start: Option<(&[f64], &[f64])>,
) -> (Vec<String>, Vec<f64>) {
    let held = integrator::Residual::prescribed(system);
    let free: Vec<String> = system
        .dof_names()
        .iter()
        .enumerate()
        .filter(|(i, _)| !held.contains(i))
        .map(|(_, n)| n.clone())
        .collect();
    let y: Vec<f64> = match start {
        Some((u, v)) => u.iter().chain(v).copied().collect(),
        None => {
            let (u0, v0) = model.initial_state(system.dof_map());
            let index = |d: &String| system.dof_index(d).unwrap_or(0);
            free.iter()
                .map(|d| u0[index(d)])
                .chain(free.iter().map(|d| v0[index(d)]))
                .collect()
        }
    };
    (free, y)
}

/// `dy/df = -(M - I)^-1 dPhi/df` at an orbit of frequency `f`, with
/// `dPhi/df = -dPhi/dT / f^2` (non-finite where `M - I` is singular, at a fold).
fn slope(mono: &Mat<f64>, by_period: &[f64], f: f64) -> Vec<f64> {
    let n = by_period.len();
    let mut j = mono.clone();
    for i in 0..n {
        j[(i, i)] -= 1.0;
    }
    let rhs = Mat::from_fn(n, 1, |i, _| by_period[i] / (f * f));
    let dy = j.partial_piv_lu().solve(&rhs);
    (0..n).map(|i| dy[(i, 0)]).collect()
}

/// The eigenvalues of `m`, `[re, im]` by decreasing modulus.
fn multipliers(m: &Mat<f64>) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = m
        .eigen()
        .map(|e| (0..m.nrows()).map(|j| [e.S()[j].re, e.S()[j].im]).collect())
        .unwrap_or_default();
    out.sort_by(|a, b| b[0].hypot(b[1]).total_cmp(&a[0].hypot(a[1])));
    out
}

#[cfg(test)]
mod tests;
