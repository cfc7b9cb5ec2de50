//! The adaptive DOP853 driver with output landing, event location and load breakpoints.

use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use integrator::{At, History, Residual, Side, classify, dense};

use crate::dop853::{A, B, C, E3, E5, STAGES};

/// Tolerances and limits of a reference solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance of the local error (-) (default: 1e-12).
    pub rtol: f64,
    /// Absolute tolerance of the local error, in the state's units (default: 1e-14).
    pub atol: f64,
    /// The largest step (s) (default: infinite). Cap it below the shortest contact episode so
    /// that no step can enter and leave a contact unseen.
    pub h_max: f64,
    /// Steps allowed before giving up (default: 100 million).
    pub max_steps: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-12,
            atol: 1e-14,
            h_max: f64::INFINITY,
            max_steps: 100_000_000,
        }
    }
}

/// A sign change of an event function, located to round-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Time of the crossing (s): the first representable step end past it.
    pub t: f64,
    /// Which event function.
    pub event: usize,
    /// Whether the branch became active (`g` turned positive).
    pub rising: bool,
}

/// A reference trajectory at the requested times, with every event crossing.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The state at each requested time; the acceleration is that of the equation of motion,
    /// with the load just after a breakpoint that falls on a requested time.
    pub history: History,
    /// Every event crossing, in time order.
    pub crossings: Vec<Crossing>,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// Why a reference solution could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// The requested times are not sorted, or start before the initial time.
    #[error("requested times must be sorted and >= t0 = {t0}; time {index} is {t}")]
    Times {
        /// The initial time.
        t0: f64,
        /// The offending index.
        index: usize,
        /// Its value.
        t: f64,
    },
    /// The mass matrix is singular or not finite.
    #[error("mass matrix cannot be inverted")]
    Mass,
    /// The step size fell below round-off.
    #[error("step size underflow at t = {t} (h = {h:e})")]
    StepUnderflow {
        /// Where.
        t: f64,
        /// The step.
        h: f64,
    },
    /// The state became NaN or infinite.
    #[error("state not finite at t = {t}")]
    NonFinite {
        /// Where.
        t: f64,
    },
    /// More than `max_steps` steps.
    #[error("more than {max_steps} steps before t = {t}")]
    TooManySteps {
        /// The limit.
        max_steps: u64,
        /// Where.
        t: f64,
    },
    /// The model does not validate.
    #[error("{model}: invalid model: {}", list(issues))]
    Invalid {
        /// The model's name.
        model: String,
        /// Its validation issues.
        issues: Vec<drivetrain::Issue>,
    },
    /// The model has elements whose laws the reference does not write out.
    #[error("{model}: the reference has no equations for {}", refused.iter().map(|(name, why)| format!("{name} ({why})")).collect::<Vec<_>>().join(", "))]
    Unsupported {
        /// The model's name.
        model: String,
        /// Each element refused, with the property that refuses it.
        refused: Vec<(String, &'static str)>,
    },
}

/// Issues joined by "; ".
fn list(issues: &[drivetrain::Issue]) -> String {
    let issues: Vec<String> = issues.iter().map(ToString::to_string).collect();
    issues.join("; ")
}

/// The first-order form `y' = f(t, y)`, `y = (u, v)`, `f = (v, M^-1 (F(t) - P(v, u)))`.
struct FirstOrder<'a, R: ?Sized> {
    system: &'a R,
    n: usize,
    m_inv: Mat<f64>,
    p: Vec<f64>,
    f: Vec<f64>,
    /// The event functions and their signs at the state last evaluated: the force law there.
    g: Vec<f64>,
    regime: Vec<bool>,
    /// The initial history variables (the reference integrates systems without memory).
    history: Vec<f64>,
    evaluations: u64,
}

impl<R: Residual + ?Sized> FirstOrder<'_, R> {
    /// `dy = f(t, y)` inside a step that starts at `t_start`: the load is right-continuous at
    /// the start and left-continuous after it, so that a step ending on a breakpoint sees the
    /// load before it.
    fn eval(&mut self, t_start: f64, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        let (u, v) = y.split_at(n);
        self.internal(t, u, v);
        if t <= t_start {
            self.system
                .external_force(t_start, Side::After, &mut self.f);
        } else {
            self.system.external_force(t, Side::Before, &mut self.f);
        }
        dy[..n].copy_from_slice(v);
        self.accel(&mut dy[n..]);
        self.evaluations += 1;
    }

    /// `P(v, u, t)` on the branches the signs of the event functions at `(u, v)` select.
    fn internal(&mut self, t: f64, u: &[f64], v: &[f64]) {
        let seen_from = At {
            t,
            regime: &self.regime,
            history: &self.history,
        };
        self.system.events(&seen_from, u, v, &mut self.g);
        classify(&self.g, &mut self.regime);
        let at = At {
            t,
            regime: &self.regime,
            history: &self.history,
        };
        self.system.internal_force(&at, u, v, &mut self.p);
    }

    /// `a = M^-1 (f - p)` from the forces last evaluated.
    fn accel(&self, a: &mut [f64]) {
        for (i, ai) in a.iter_mut().enumerate() {
            *ai = (0..self.n)
                .map(|j| self.m_inv[(i, j)] * (self.f[j] - self.p[j]))
                .sum();
        }
    }
}

/// The scratch of one Runge-Kutta step.
struct Step {
    k: Vec<Vec<f64>>,
    stage: Vec<f64>,
    y_new: Vec<f64>,
}

impl Step {
    /// One DOP853 step of size `h` from `(t, y)` into `self.y_new`; returns the scaled error
    /// norm of Hairer's code (accept when <= 1).
    fn take<R: Residual + ?Sized>(
        &mut self,
        rhs: &mut FirstOrder<'_, R>,
        t: f64,
        y: &[f64],
        h: f64,
        opts: &Options,
    ) -> f64 {
        for s in 0..STAGES {
            self.stage.copy_from_slice(y);
            for (j, kj) in self.k.iter().enumerate().take(s) {
                let a = A[s][j];
                if a != 0.0 {
                    for (x, kx) in self.stage.iter_mut().zip(kj) {
                        *x += h * a * kx;
                    }
                }
            }
            let (done, rest) = self.k.split_at_mut(s);
            let _ = done;
            rhs.eval(t, t + C[s] * h, &self.stage, &mut rest[0]);
        }
        self.y_new.copy_from_slice(y);
        for (s, ks) in self.k.iter().enumerate() {
            if B[s] != 0.0 {
                for (x, kx) in self.y_new.iter_mut().zip(ks) {
                    *x += h * B[s] * kx;
                }
            }
        }
        // Hairer's combined estimate: err5^2 / sqrt(err5^2 + 0.01 err3^2), per component scale
        // atol + rtol max(|y|, |y_new|), root mean square.
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..y.len() {
            let scale = opts.atol + opts.rtol * y[i].abs().max(self.y_new[i].abs());
            let (mut s5, mut s3) = (0.0, 0.0);
            for s in 0..STAGES {
                s5 += E5[s] * self.k[s][i];
                s3 += E3[s] * self.k[s][i];
            }
            e5 += (s5 / scale).powi(2);
            e3 += (s3 / scale).powi(2);
        }
        if e5 == 0.0 && e3 == 0.0 {
            return 0.0;
        }
        h.abs() * e5 / ((e5 + 0.01 * e3) * y.len() as f64).sqrt()
    }
}

fn active(g: &[f64], flags: &mut [bool]) {
    for (f, gi) in flags.iter_mut().zip(g) {
        *f = *gi > 0.0;
    }
}

/// The step-size control with exponent 1/8 (Hairer, sec. II.4): the factor on the step for an
/// error `err` of the tolerance, in [0.2, 10].
fn step_factor(err: f64) -> f64 {
    if err == 0.0 {
        10.0
    } else {
        (0.9 * err.powf(-0.125)).clamp(0.2, 10.0)
    }
}

impl Step {
    /// The scratch of a step of a system of `n` DOFs.
    fn new(n: usize) -> Self {
        Self {
            k: vec![vec![0.0; 2 * n]; STAGES],
            stage: vec![0.0; 2 * n],
            y_new: vec![0.0; 2 * n],
        }
    }
}

impl Branches {
    /// The branches of `ne` event functions, none taken.
    fn new(ne: usize) -> Self {
        Self {
            g: vec![0.0; ne],
            flags: vec![false; ne],
            flags_new: vec![false; ne],
            none: vec![false; ne],
        }
    }
}

/// The requested times: sorted and not before `t0`.
fn check_times(t0: f64, times: &[f64]) -> Result<(), ReferenceError> {
    for (index, w) in std::iter::once(&[t0, times.first().copied().unwrap_or(t0)][..])
        .chain(times.windows(2))
        .enumerate()
    {
        if w[1].is_nan() || w[1] < w[0] {
            return Err(ReferenceError::Times { t0, index, t: w[1] });
        }
    }
    Ok(())
}

impl<'a, R: Residual + ?Sized> FirstOrder<'a, R> {
    /// Appends the state `y = (u, v)` at `t` to `history`, with its acceleration (into `a`).
    fn record(&mut self, t: f64, y: &[f64], a: &mut [f64], history: &mut History) {
        let (u, v) = y.split_at(self.n);
        self.internal(t, u, v);
        self.system.external_force(t, Side::After, &mut self.f);
        self.accel(a);
        history.t.push(t);
        history.u.extend_from_slice(u);
        history.v.extend_from_slice(v);
        history.a.extend_from_slice(a);
    }

    /// The first-order form of `system` from `(u0, v0)`, its mass matrix inverted once.
    fn new(system: &'a R, u0: &[f64], v0: &[f64]) -> Result<Self, ReferenceError> {
        let n = system.dim();
        let m = dense(n, system.mass_entries());
        let m_inv = m.partial_piv_lu().inverse();
        if (0..n).any(|i| (0..n).any(|j| !m_inv[(i, j)].is_finite())) {
            return Err(ReferenceError::Mass);
        }
        let mut history = vec![0.0; system.history_len()];
        system.initial_history(u0, v0, &mut history);
        Ok(Self {
            system,
            n,
            m_inv,
            p: vec![0.0; n],
            f: vec![0.0; n],
            g: vec![0.0; system.event_count()],
            regime: vec![false; system.event_count()],
            history,
            evaluations: 0,
        })
    }
}

/// The event functions' values and branches before and after a step (the branches are
/// memoryless here: each is the sign of its function).
struct Branches {
    g: Vec<f64>,
    flags: Vec<bool>,
    flags_new: Vec<bool>,
    /// No branch taken: what the event functions are evaluated with.
    none: Vec<bool>,
}

impl Branches {
    /// The step to take from `(t, y)` after an accepted trial of `h_try` in `step`: the whole
    /// trial when no branch changes; else the first change is bracketed by bisection on the
    /// step size (each trial a full step from the same start) to a few ulps, `step` holds the
    /// state at the bracket's far end, just on the new branch, each change there is recorded
    /// in `crossings`, and that end is the step.
    fn locate<R: Residual + ?Sized>(
        &mut self,
        step: &mut Step,
        rhs: &mut FirstOrder<'_, R>,
        (t, y): (f64, &[f64]),
        h_try: f64,
        opts: &Options,
        crossings: &mut Vec<Crossing>,
    ) -> f64 {
        let (system, n) = (rhs.system, rhs.n);
        let seen_from = At {
            t,
            regime: &self.none,
            history: &[],
        };
        let (u, v) = y.split_at(n);
        system.events(&seen_from, u, v, &mut self.g);
        active(&self.g, &mut self.flags);
        let (u, v) = step.y_new.split_at(n);
        system.events(&seen_from, u, v, &mut self.g);
        active(&self.g, &mut self.flags_new);
        if self.flags == self.flags_new {
            return h_try;
        }
        let (mut lo, mut hi) = (0.0, h_try);
        let mut y_hi = step.y_new.clone();
        while hi - lo > 2.0 * f64::EPSILON * (t + hi).abs().max(hi) {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            step.take(rhs, t, y, mid, opts);
            let (u, v) = step.y_new.split_at(n);
            system.events(&seen_from, u, v, &mut self.g);
            active(&self.g, &mut self.flags_new);
            if self.flags_new == self.flags {
                lo = mid;
            } else {
                hi = mid;
                y_hi.copy_from_slice(&step.y_new);
            }
        }
        step.y_new.copy_from_slice(&y_hi);
        let (u, v) = step.y_new.split_at(n);
        system.events(&seen_from, u, v, &mut self.g);
        active(&self.g, &mut self.flags_new);
        for (event, (&before, &after)) in self.flags.iter().zip(&self.flags_new).enumerate() {
            if before != after {
                crossings.push(Crossing {
                    t: t + hi,
                    event,
                    rising: after,
                });
            }
        }
        hi
    }
}

/// Solves from `(t0, u0, v0)` and reports the state at each of `times` (sorted, `>= t0`).
///
/// Every step lands exactly on the next requested time and the next load breakpoint
/// ([`Residual::next_breakpoint`]). When an accepted step changes the sign of an event function
/// ([`Residual::events`]), the first crossing is bracketed by bisection on the step size, each
/// trial a full step from the same start, until the bracket is a few ulps wide; the step is then
/// taken to the bracket's far end, just on the new branch.
///
/// # Errors
/// [`ReferenceError`] for unsorted times, a singular mass matrix, a step size underflow, a
/// non-finite state, or too many steps.
///
/// # Panics
/// If `u0` or `v0` is not of the system's dimension.
pub fn solve<R: Residual + ?Sized>(
    system: &R,
    t0: f64,
    u0: &[f64],
    v0: &[f64],
    times: &[f64],
    opts: &Options,
) -> Result<Solution, ReferenceError> {
    let n = system.dim();
    assert!(
        u0.len() == n && v0.len() == n,
        "initial state of the wrong size"
    );
    check_times(t0, times)?;
    let mut rhs = FirstOrder::new(system, u0, v0)?;
    let mut step = Step::new(n);
    let ne = system.event_count();
    let mut branches = Branches::new(ne);

    let mut y: Vec<f64> = u0.iter().chain(v0).copied().collect();
    let mut t = t0;
    let mut history = History::new();
    let mut crossings = Vec::new();
    let mut a = vec![0.0; n];
    let (mut steps, mut rejected) = (0u64, 0u64);
    let span = times.last().map_or(0.0, |&te| te - t0);
    let mut h = (1e-3 * span).min(opts.h_max).max(f64::MIN_POSITIVE);

    for &target in times {
        while t < target {
            if steps >= opts.max_steps {
                return Err(ReferenceError::TooManySteps {
                    max_steps: opts.max_steps,
                    t,
                });
            }
            let end = system.next_breakpoint(t).map_or(target, |b| b.min(target));
            let clipped = h >= end - t;
            let h_try = if clipped { end - t } else { h.min(opts.h_max) };
            if h_try <= 4.0 * f64::EPSILON * t.abs() {
                // Within round-off of the end: the end is reached.
                if clipped {
                    t = end;
                    continue;
                }
                return Err(ReferenceError::StepUnderflow { t, h: h_try });
            }
            let err = step.take(&mut rhs, t, &y, h_try, opts);
            if !err.is_finite() || step.y_new.iter().any(|x| !x.is_finite()) {
                if h_try < 1e-300 {
                    return Err(ReferenceError::NonFinite { t });
                }
                h = 0.2 * h_try;
                rejected += 1;
                continue;
            }
            let factor = step_factor(err);
            if err > 1.0 {
                h = h_try * factor.min(1.0);
                rejected += 1;
                continue;
            }
            let h_taken = if ne > 0 {
                branches.locate(&mut step, &mut rhs, (t, &y), h_try, opts, &mut crossings)
            } else {
                h_try
            };
            let landed = clipped && h_taken == h_try;
            t = if landed { end } else { t + h_taken };
            y.copy_from_slice(&step.y_new);
            steps += 1;
            // A step clipped to land somewhere says nothing about the step the error allows.
            h = if clipped || h_taken < h_try {
                h.max(h_try * factor)
            } else {
                h_try * factor
            };
        }
        rhs.record(t, &y, &mut a, &mut history);
    }
    Ok(Solution {
        history,
        crossings,
        steps,
        rejected,
        evaluations: rhs.evaluations,
    })
}
