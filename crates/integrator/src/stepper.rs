//! The nonlinear Newmark stepper (seed eqs. 3-7).

use faer::Mat;

use crate::linear::{Factor, Matrices, SPARSE_FROM};
use crate::tangent_cache::TangentCache;
use crate::{Error, Event, Newmark, Newton, Observer, Residual, RunEnd, Stats, Substep};

/// A view of the integrated state at time `t`: displacements `u`, velocities `v = u'` and
/// accelerations `a = u''`, in the system's units.
#[derive(Clone, Copy, Debug)]
pub struct State<'a> {
    /// Time.
    pub t: f64,
    /// Displacements.
    pub u: &'a [f64],
    /// Velocities.
    pub v: &'a [f64],
    /// Accelerations.
    pub a: &'a [f64],
    /// The active branch of each event function ([`Residual::events`]).
    pub regime: &'a [bool],
}

/// A uniform time grid `t_k = t0 + k dt`, `k = 0..=steps`, whose last point is `t_end` exactly.
///
/// When `(t_end - t0) / dt` is an integer to within `1e-9` relative it is the step count;
/// otherwise the count rounds up and the last step is shorter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    t0: f64,
    t_end: f64,
    dt: f64,
    steps: u64,
}

impl TimeGrid {
    /// The grid from `t0` to `t_end` with step `dt`.
    ///
    /// # Errors
    /// [`Error::TimeStep`] unless `dt` is positive and finite and `t_end > t0`, both finite.
    pub fn new(t0: f64, t_end: f64, dt: f64) -> Result<Self, Error> {
        if !(dt.is_finite() && dt > 0.0 && t0.is_finite() && t_end.is_finite() && t_end > t0) {
            return Err(Error::TimeStep { dt });
        }
        let n = (t_end - t0) / dt;
        let rounded = n.round();
        let steps = if (n - rounded).abs() <= 1e-9 * rounded.max(1.0) {
            rounded
        } else {
            n.ceil()
        };
        Ok(Self {
            t0,
            t_end,
            dt,
            steps: (steps as u64).max(1),
        })
    }

    /// The number of steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The nominal step.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The time of grid point `k` (`t_end` for `k = steps`).
    #[must_use]
    pub fn time(&self, k: u64) -> f64 {
        if k >= self.steps {
            self.t_end
        } else {
            self.t0 + k as f64 * self.dt
        }
    }
}

/// How the stepper treats the kinks that event functions mark ([`Residual::events`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Events {
    /// Locate each sign change inside its step, land a step on it and switch the regime there
    /// (default: true). Off, the force law follows the sign of each `g_i` at every Newton
    /// iterate, and a change of regime is seen only at the end of a step.
    pub locate: bool,
    /// How closely a located event is bracketed in time, as a fraction of the step (default:
    /// 1e-10).
    pub tol: f64,
}

impl Default for Events {
    fn default() -> Self {
        Self {
            locate: true,
            tol: 1e-10,
        }
    }
}

/// Adaptive time stepping: the step follows a local error estimate instead of a grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    /// Local error allowed per step, relative to the largest |u| (-).
    pub tol: f64,
    /// The smallest step (s); a step that would need less fails.
    pub dt_min: f64,
    /// The largest step (s).
    pub dt_max: f64,
}

impl Adaptive {
    /// Checks the options against a scheme.
    ///
    /// # Errors
    /// [`Error::Adaptive`] unless `0 < tol < 1`, `0 < dt_min <= dt_max` (finite), and the scheme's
    /// `beta` differs from 1/6 (where the estimate vanishes).
    pub fn validate(self, scheme: Newmark) -> Result<Self, Error> {
        let ok = self.tol > 0.0
            && self.tol < 1.0
            && self.dt_min > 0.0
            && self.dt_max.is_finite()
            && self.dt_min <= self.dt_max
            && (scheme.beta - 1.0 / 6.0).abs() > 1e-3;
        if ok {
            Ok(self)
        } else {
            Err(Error::Adaptive {
                tol: self.tol,
                dt_min: self.dt_min,
                dt_max: self.dt_max,
                beta: scheme.beta,
            })
        }
    }
}

/// Factorizations a piecewise-linear system keeps: a mesh's three contact states at the usual
/// step, and room for the halved and event-landing steps.
const CACHE_ENTRIES: usize = 8;

/// Regime switches allowed at one instant before the stepper stops locating there and lets
/// the state's signs decide (a grazing contact that would otherwise chatter).
const MAX_SWITCHES_AT_ONCE: u32 = 4;

/// A linear step is accepted after its first Newton iteration when no diagonal entry of the
/// effective matrix outweighs the inertia's by more than this: the solve's round-off grows with
/// that ratio (about `beta Omega^2` for a mode with `Omega = omega dt`), and beyond it a second
/// iteration refines the solution (iterative refinement; Golub & Van Loan, Matrix
/// Computations, 4th ed., sec. 3.5.3).
const ONE_ITERATION_RATIO: f64 = 16.0;

/// Integrates a [`Residual`] system by the nonlinear Newmark method with Newton-Raphson
/// iterations, owning every buffer it uses: after [`Stepper::new`] no step allocates.
///
/// Each step (seed eqs. 3-7; Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 7.3.2):
/// 1. predictor (eq. 3): `a* = 0`, `v* = v_n + (1 - gamma) dt a_n`,
///    `u* = u_n + dt v_n + (1/2 - beta) dt^2 a_n`;
/// 2. residual (eq. 4): `psi = M a + P(v, u) - F(t_{n+1})`;
/// 3. increment (eq. 5): `S du = -psi` with `S = a4 M + a3 C_t + K_t` (eq. 6);
/// 4. corrector (eq. 7): `u += du`, `v += a3 du`, `a += a4 du`; back to 2 until converged
///    (see [`Newton`]).
///
/// The increment is solved in acceleration form, `(beta dt^2 S) da = -psi` with
/// `du = beta dt^2 da`: the same iterates as eqs. 5-7, but the matrix `M + gamma dt C_t +
/// beta dt^2 K_t` stays of order `M` as `dt -> 0` instead of growing like `dt^-2`, so the
/// acceleration is not recovered from a difference of nearly equal displacements.
///
/// **Kinks.** A load breakpoint ([`Residual::next_breakpoint`]) is landed on: the step ends
/// there with the load just before it and the acceleration restarts from the load just after
/// it. With [`Events::locate`], the force law is that of the current regime throughout a step
/// ([`Residual::internal_force_in`]); when the step's end disagrees with the regime, the
/// crossing `g_i = 0` is found by regula falsi (Illinois) on the step length, each trial a
/// Newton solve of the frozen regime, the step is taken to it, the regime switched, the
/// acceleration restarted, and observers told ([`Observer::event`]). Every step then integrates
/// a smooth law, which keeps the scheme's order through impacts.
///
/// **Failures.** A step is tried on separate trial vectors and committed only when it
/// converges. A step that fails (Newton does not converge, the state is not finite, the tangent
/// is singular) is retried as two half steps, recursively, up to [`Newton::max_halvings`]
/// levels; if that fails too, the state is restored to where the step began.
pub struct Stepper<R> {
    system: R,
    scheme: Newmark,
    newton: Newton,
    events: Events,
    /// `M` and the room to assemble effective matrices: dense, or sparse for large systems
    /// that declare their pattern.
    matrices: Matrices,
    /// Factors of `M`, for accelerations consistent with the forces.
    mass_factor: Factor,
    /// Factors of the effective matrix, when the cache does not hold them, and how much its
    /// diagonal outweighs the inertia's.
    lu: Factor,
    lu_note: f64,
    /// Factorizations per regime, for piecewise-linear systems on a frozen regime.
    cache: Option<TangentCache>,
    /// Whether the system is linear within each regime ([`Residual::piecewise_linear`]).
    piecewise_linear: bool,
    /// The committed state.
    now: Committed,
    trial: Trial,
    /// The state before a step that needed halving, restored if the halving fails too.
    backup: Committed,
    /// Event functions at the start and at the end of a step.
    g_start: Vec<f64>,
    g_end: Vec<f64>,
    /// The events switched at the last landing.
    switched: Vec<usize>,
    /// The committed step's share of the alpha-weighted residual,
    /// `alpha_m M a_n + alpha_f (P_n - F_n)` (zero for plain Newmark).
    history: Vec<f64>,
    /// An observer asked to stop at an event.
    stop: bool,
    stats: Stats,
}

/// A committed state: time, step count, displacements, velocities, accelerations and the active
/// branch of each event function.
struct Committed {
    t: f64,
    step: u64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    regime: Vec<bool>,
}

impl Committed {
    /// Copies `other` into this state's buffers (of the same lengths), allocating nothing.
    fn copy_from(&mut self, other: &Self) {
        self.t = other.t;
        self.step = other.step;
        self.u.copy_from_slice(&other.u);
        self.v.copy_from_slice(&other.v);
        self.a.copy_from_slice(&other.a);
        self.regime.copy_from_slice(&other.regime);
    }
}

/// Scratch of one step attempt.
struct Trial {
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Internal force `P`.
    p: Vec<f64>,
    /// External force `F(t_{n+1})`.
    f: Vec<f64>,
    /// `M a`.
    ma: Vec<f64>,
    /// Residual, then the acceleration increment solved from it.
    x: Vec<f64>,
}

impl Trial {
    fn new(n: usize) -> Self {
        Self {
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            p: vec![0.0; n],
            f: vec![0.0; n],
            ma: vec![0.0; n],
            x: vec![0.0; n],
        }
    }
}

fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, xi| m.max(xi.abs()))
}

fn first_non_finite(xs: &[&[f64]]) -> Option<usize> {
    xs.iter()
        .find_map(|x| x.iter().position(|xi| !xi.is_finite()))
}

/// The internal force on the regime (locating) or on the state's own signs.
fn internal<R: Residual>(
    system: &R,
    locate: bool,
    regime: &[bool],
    u: &[f64],
    v: &[f64],
    p: &mut [f64],
) {
    if locate {
        system.internal_force_in(regime, u, v, p);
    } else {
        system.internal_force(u, v, p);
    }
}

fn classify(g: &[f64], regime: &mut [bool]) {
    for (r, gi) in regime.iter_mut().zip(g) {
        *r = *gi > 0.0;
    }
}

impl<R: Residual> Stepper<R> {
    /// A stepper at time `t0` with displacements `u0` and velocities `v0`; the initial
    /// acceleration solves `M a0 = F(t0) - P(v0, u0)`, the initial regime is the signs of the
    /// event functions there. Events are located (see [`Stepper::set_events`]).
    ///
    /// # Errors
    /// [`Error::Scheme`] or [`Error::Newton`] for invalid options, [`Error::InitialState`] for a
    /// non-finite start, [`Error::SingularMass`] when `M` cannot be factorized.
    ///
    /// # Panics
    /// If `u0` or `v0` is not of length `system.dim()`.
    #[track_caller]
    pub fn new(
        system: R,
        scheme: Newmark,
        newton: Newton,
        t0: f64,
        u0: &[f64],
        v0: &[f64],
    ) -> Result<Self, Error> {
        let scheme = scheme.validate()?;
        let newton = newton.validate()?;
        let n = system.dim();
        assert_eq!(u0.len(), n, "u0 has {} entries for {n} DOFs", u0.len());
        assert_eq!(v0.len(), n, "v0 has {} entries for {n} DOFs", v0.len());
        if let Some(dof) = first_non_finite(&[u0, v0]).or((!t0.is_finite()).then_some(0)) {
            return Err(Error::InitialState { t: t0, dof });
        }
        let pattern = if n >= SPARSE_FROM {
            system.tangent_pattern()
        } else {
            None
        };
        let mut matrices = match pattern {
            Some(pattern) => Matrices::sparse(n, &system.mass_entries(), &pattern).ok_or(
                Error::SingularMass {
                    pivot: 0,
                    value: f64::NAN,
                },
            )?,
            None => {
                let mut mass = Mat::zeros(n, n);
                system.mass(mass.as_mut());
                Matrices::dense(&mass)
            }
        };
        let mut mass_factor = matrices.new_factor();
        matrices
            .factor(&mut mass_factor, 1.0, |_| {}, |_| {})
            .map_err(|z| Error::SingularMass {
                pivot: z.index,
                value: z.value,
            })?;
        let ne = system.event_count();
        let system_is_cacheable = system.piecewise_linear();
        let mut g_start = vec![0.0; ne];
        let mut regime = vec![false; ne];
        system.events(u0, v0, &mut g_start);
        classify(&g_start, &mut regime);
        let mut stepper = Self {
            system,
            scheme,
            newton,
            events: Events::default(),
            lu: matrices.new_factor(),
            lu_note: f64::INFINITY,
            cache: system_is_cacheable
                .then(|| TangentCache::new(ne, CACHE_ENTRIES, || matrices.new_factor())),
            matrices,
            mass_factor,
            piecewise_linear: system_is_cacheable,
            backup: Committed {
                t: t0,
                step: 0,
                u: vec![0.0; n],
                v: vec![0.0; n],
                a: vec![0.0; n],
                regime: regime.clone(),
            },
            now: Committed {
                t: t0,
                step: 0,
                u: u0.to_vec(),
                v: v0.to_vec(),
                a: vec![0.0; n],
                regime,
            },
            trial: Trial::new(n),
            g_start,
            g_end: vec![0.0; ne],
            switched: Vec::with_capacity(ne),
            history: vec![0.0; n],
            stop: false,
            stats: Stats {
                factorizations: 1,
                ..Stats::default()
            },
        };
        stepper
            .restart_acceleration()
            .map_err(|dof| Error::InitialState { t: t0, dof })?;
        Ok(stepper)
    }

    /// Keeps (`true`, the default for piecewise-linear systems) or drops the factorized
    /// effective matrix of each regime between steps. Without it every iteration factorizes
    /// anew; for comparisons and measurements.
    pub fn set_tangent_cache(&mut self, on: bool) {
        let ne = self.now.regime.len();
        let matrices = &self.matrices;
        self.cache = (on && self.piecewise_linear)
            .then(|| TangentCache::new(ne, CACHE_ENTRIES, || matrices.new_factor()));
    }

    /// Whether the linear algebra takes the sparse path ([`Residual::tangent_pattern`]).
    pub fn is_sparse(&self) -> bool {
        self.matrices.is_sparse()
    }

    /// Sets how events are treated.
    ///
    /// # Errors
    /// [`Error::Newton`] unless `0 < tol < 1` (reported with the Newton options' shape).
    pub fn set_events(&mut self, events: Events) -> Result<(), Error> {
        if !(events.tol > 0.0 && events.tol < 1.0) {
            return Err(Error::Newton {
                tol: events.tol,
                max_iter: self.newton.max_iter,
            });
        }
        self.events = events;
        Ok(())
    }

    /// Evaluates `P` and `F` at the committed state into the trial's force buffers.
    fn committed_forces(&mut self) {
        let tr = &mut self.trial;
        internal(
            &self.system,
            self.events.locate,
            &self.now.regime,
            &self.now.u,
            &self.now.v,
            &mut tr.p,
        );
        self.stats.residual_evals += 1;
        self.system.external_force(self.now.t, &mut tr.f);
    }

    /// Sets the acceleration consistent with the forces at the current state and regime,
    /// solving `M a = F(t) - P(v, u)` (the initial condition of seed eq. 1); on a non-finite
    /// result, the offending DOF.
    fn restart_acceleration(&mut self) -> Result<(), usize> {
        self.committed_forces();
        for ((ai, fi), pi) in self.now.a.iter_mut().zip(&self.trial.f).zip(&self.trial.p) {
            *ai = fi - pi;
        }
        self.matrices.solve(&mut self.mass_factor, &mut self.now.a);
        first_non_finite(&[&self.now.a]).map_or(Ok(()), Err)?;
        self.update_history();
        Ok(())
    }

    /// Recomputes the alpha-weighted residual's history at a newly committed state (nothing to
    /// do for plain Newmark).
    fn refresh_history(&mut self) {
        if self.scheme.alpha_m != 0.0 || self.scheme.alpha_f != 0.0 {
            self.committed_forces();
            self.update_history();
        }
    }

    /// `alpha_m M a_n + alpha_f (P_n - F_n)` from the forces just evaluated at the committed
    /// state.
    fn update_history(&mut self) {
        let Newmark {
            alpha_m, alpha_f, ..
        } = self.scheme;
        if alpha_m == 0.0 && alpha_f == 0.0 {
            return;
        }
        let tr = &mut self.trial;
        self.matrices.mass_product(&self.now.a, &mut tr.ma);
        for i in 0..self.history.len() {
            self.history[i] = alpha_m * tr.ma[i] + alpha_f * (tr.p[i] - tr.f[i]);
        }
    }

    /// The system being integrated.
    pub fn system(&self) -> &R {
        &self.system
    }

    /// The committed state.
    pub fn state(&self) -> State<'_> {
        State {
            t: self.now.t,
            u: &self.now.u,
            v: &self.now.v,
            a: &self.now.a,
            regime: &self.now.regime,
        }
    }

    /// The number of steps taken.
    pub fn step_index(&self) -> u64 {
        self.now.step
    }

    /// The scheme in use.
    pub fn scheme(&self) -> Newmark {
        self.scheme
    }

    /// The work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Advances the state by `dt`, returning the Newton iterations spent (on every part of the
    /// step: halves, landings on breakpoints and events).
    ///
    /// A breakpoint of the load within `1e-9 dt` of the step's end replaces that end.
    ///
    /// # Errors
    /// [`Error::TimeStep`] for a `dt` that is not positive and finite; otherwise the step's
    /// failure ([`Error::NotConverged`], [`Error::NonFinite`], [`Error::SingularTangent`]) once
    /// halving could not cure it, in which case the state is left where the failing part began.
    pub fn step(&mut self, dt: f64) -> Result<usize, Error> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::TimeStep { dt });
        }
        self.step_to(self.now.t + dt, &mut ())
    }

    /// Steps from the current time over `grid` (whose `t0` should be the current time), calling
    /// `observer` on the current state, at every located event and at every grid point
    /// `k = 1..=steps`.
    ///
    /// # Errors
    /// The first step failure; the steps before it stay committed and observed.
    pub fn run<O: Observer<R>>(
        &mut self,
        grid: &TimeGrid,
        mut observer: O,
    ) -> Result<RunEnd, Error> {
        if observer.initial(&self.system, &self.state()).is_break() {
            return Ok(RunEnd::Stopped { step: 0 });
        }
        self.stop = false;
        for k in 1..=grid.steps() {
            self.step_to(grid.time(k), &mut observer)?;
            if self.observe_step(&mut observer, k) {
                return Ok(RunEnd::Stopped { step: k });
            }
        }
        Ok(RunEnd::Finished)
    }

    /// Steps from the current time to `t_end` with steps chosen by the local error estimate of
    /// Zienkiewicz & Xie (Earthquake Eng. Struct. Dyn. 20, 1991),
    /// `e = (beta - 1/6) dt^2 (a_{n+1} - a_n)`: a step is accepted when
    /// `|e|_inf <= tol max(|u_n|_inf, |u_{n+1}|_inf)`, and the next is
    /// `dt (tol / err)^(1/3)` times 0.9, at most 5 times and at least a fifth of the last,
    /// within `[dt_min, dt_max]`. Load breakpoints and (with [`Events::locate`]) events are
    /// landed on as on a grid. `observer.step` sees every accepted step, numbered from 1; `dt0` is
    /// the first step tried.
    ///
    /// # Errors
    /// [`Error::Adaptive`] for invalid options; a step failure that persists at `dt_min`.
    pub fn run_adaptive<O: Observer<R>>(
        &mut self,
        t_end: f64,
        dt0: f64,
        adaptive: &Adaptive,
        mut observer: O,
    ) -> Result<RunEnd, Error> {
        let adaptive = adaptive.validate(self.scheme)?;
        if !(t_end.is_finite() && t_end > self.now.t && dt0.is_finite() && dt0 > 0.0) {
            return Err(Error::TimeStep { dt: dt0 });
        }
        if observer.initial(&self.system, &self.state()).is_break() {
            return Ok(RunEnd::Stopped { step: 0 });
        }
        self.stop = false;
        let weight = (self.scheme.beta - 1.0 / 6.0).abs();
        let mut h = dt0.clamp(adaptive.dt_min, adaptive.dt_max);
        let mut k = 0u64;
        let mut switches_here = 0;
        let snap = 1e-12 * (t_end - self.now.t);
        while self.now.t < t_end - snap {
            let mut t1 = (self.now.t + h).min(t_end);
            if t_end - t1 < adaptive.dt_min.min(snap.max(f64::MIN_POSITIVE)) {
                t1 = t_end;
            }
            let mut at_break = false;
            if let Some(b) = self.system.next_breakpoint(self.now.t)
                && b <= t1 + 1e-9 * (t1 - self.now.t)
            {
                t1 = b;
                at_break = true;
            }
            let h_try = t1 - self.now.t;
            match self.try_step(t1, at_break, true) {
                Err(e) if e.is_step_failure() && h_try > adaptive.dt_min => {
                    self.stats.retries += 1;
                    h = (0.5 * h_try).max(adaptive.dt_min);
                    continue;
                }
                Err(e) => return Err(e),
                Ok(_) => {}
            }
            // Local error estimate against the displacement scale.
            let scale = norm_inf(&self.now.u)
                .max(norm_inf(&self.trial.u))
                .max(f64::MIN_POSITIVE);
            let estimate = self
                .trial
                .a
                .iter()
                .zip(&self.now.a)
                .fold(0.0f64, |m, (a1, a0)| m.max((a1 - a0).abs()))
                * weight
                * h_try
                * h_try;
            let err = estimate / (adaptive.tol * scale);
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 5.0)
            };
            if err > 1.0 && h_try > adaptive.dt_min {
                self.stats.rejected += 1;
                h = (h_try * factor.min(0.9)).max(adaptive.dt_min);
                continue;
            }
            // A step that leaves its regime ends at the crossing instead, which the observer
            // sees as an event; the next step starts from there.
            let locate = self.events.locate && !self.now.regime.is_empty();
            if locate && switches_here < MAX_SWITCHES_AT_ONCE {
                let t_before = self.now.t;
                if self.land_on_event(t1, &mut observer)?.is_some() {
                    switches_here = if self.now.t == t_before {
                        switches_here + 1
                    } else {
                        0
                    };
                    if self.stop {
                        return Ok(RunEnd::Stopped { step: k });
                    }
                    continue;
                }
            }
            self.commit(t1, at_break, &mut observer);
            if locate && switches_here >= MAX_SWITCHES_AT_ONCE {
                // A chattering graze: let the state's signs decide the regime.
                self.system
                    .events(&self.now.u, &self.now.v, &mut self.g_end);
                classify(&self.g_end, &mut self.now.regime);
            }
            switches_here = 0;
            if at_break {
                self.restart_acceleration()
                    .map_err(|dof| Error::NonFinite {
                        t: t1,
                        step: self.now.step,
                        iter: 0,
                        dof,
                    })?;
            }
            k += 1;
            if self.observe_step(&mut observer, k) {
                return Ok(RunEnd::Stopped { step: k });
            }
            h = (h_try * factor).clamp(adaptive.dt_min, adaptive.dt_max);
        }
        Ok(RunEnd::Finished)
    }

    /// Shows the committed state to the observer as step `k`; whether the run should stop.
    fn observe_step<O: Observer<R>>(&mut self, observer: &mut O, k: u64) -> bool {
        let state = State {
            t: self.now.t,
            u: &self.now.u,
            v: &self.now.v,
            a: &self.now.a,
            regime: &self.now.regime,
        };
        observer.step(&self.system, k, &state).is_break() || self.stop
    }

    /// Advances to `t1`, landing on every load breakpoint on the way; returns the Newton
    /// iterations spent.
    fn step_to<O: Observer<R>>(&mut self, t1: f64, observer: &mut O) -> Result<usize, Error> {
        let snap = 1e-9 * (t1 - self.now.t);
        let mut iterations = 0;
        loop {
            let (target, at_break) = match self.system.next_breakpoint(self.now.t) {
                Some(b) if b <= t1 + snap => (b, true),
                _ => (t1, false),
            };
            iterations += self.advance(target, at_break, 0, observer)?;
            if at_break {
                self.restart_acceleration()
                    .map_err(|dof| Error::NonFinite {
                        t: target,
                        step: self.now.step,
                        iter: 0,
                        dof,
                    })?;
            }
            if target >= t1 - snap {
                return Ok(iterations);
            }
        }
    }

    /// Steps to `t1` (a load breakpoint if `at_break`), landing on each located event on the
    /// way; a failed step is retried as two halves down to `max_halvings` levels (`level`
    /// counts them), and if that fails the state is restored to where the failing part began.
    fn advance<O: Observer<R>>(
        &mut self,
        t1: f64,
        at_break: bool,
        level: u32,
        observer: &mut O,
    ) -> Result<usize, Error> {
        let mut iterations = 0;
        let mut switches_here = 0;
        loop {
            match self.try_step(t1, at_break, true) {
                Ok(it) => {
                    iterations += it;
                    let locate = self.events.locate
                        && !self.now.regime.is_empty()
                        && switches_here < MAX_SWITCHES_AT_ONCE;
                    if locate {
                        let t_before = self.now.t;
                        if let Some(extra) = self.land_on_event(t1, observer)? {
                            iterations += extra;
                            switches_here = if self.now.t == t_before {
                                switches_here + 1
                            } else {
                                0
                            };
                            continue;
                        }
                    }
                    self.commit(t1, at_break, observer);
                    if self.events.locate && switches_here >= MAX_SWITCHES_AT_ONCE {
                        // A chattering graze: let the state's signs decide the regime.
                        self.system
                            .events(&self.now.u, &self.now.v, &mut self.g_end);
                        classify(&self.g_end, &mut self.now.regime);
                    }
                    return Ok(iterations);
                }
                Err(e) if e.is_step_failure() && level < self.newton.max_halvings => {
                    if level == 0 {
                        self.backup.copy_from(&self.now);
                    }
                    self.stats.retries += 1;
                    let mid = 0.5 * (self.now.t + t1);
                    let halves = self
                        .advance(mid, false, level + 1, observer)
                        .and_then(|first| {
                            Ok(first + self.advance(t1, at_break, level + 1, observer)?)
                        });
                    match halves {
                        Ok(it) => return Ok(iterations + it),
                        Err(e) => {
                            if level == 0 {
                                self.now.copy_from(&self.backup);
                            }
                            return Err(e);
                        }
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// With a converged trial step to `t1` in hand: if its end leaves the regime, finds the first
    /// crossing, commits a step to it, switches the regime there, restarts the acceleration and
    /// tells the observer. Returns the Newton iterations spent, or `None` when the trial stays
    /// in its regime.
    fn land_on_event<O: Observer<R>>(
        &mut self,
        t1: f64,
        observer: &mut O,
    ) -> Result<Option<usize>, Error> {
        self.system
            .events(&self.trial.u, &self.trial.v, &mut self.g_end);
        let mismatch =
            |g: &[f64], regime: &[bool]| g.iter().zip(regime).any(|(gi, r)| (*gi > 0.0) != *r);
        if !mismatch(&self.g_end, &self.now.regime) {
            return Ok(None);
        }
        self.system
            .events(&self.now.u, &self.now.v, &mut self.g_start);
        let span = t1 - self.now.t;
        let width = (self.events.tol * span).max(4.0 * f64::EPSILON * self.now.t.abs());
        let mut iterations = 0;
        // The earliest crossing over the events that left their regime.
        let mut first = span;
        for i in 0..self.now.regime.len() {
            let (g0, g1) = (self.g_start[i], self.g_end[i]);
            if (g1 > 0.0) == self.now.regime[i] {
                continue;
            }
            if (g0 > 0.0) == (g1 > 0.0) {
                // Already past the flank at the start (a graze right after a switch).
                first = 0.0;
                continue;
            }
            let (h, it) = self.crossing(i, span.min(first), g0, g1, width)?;
            iterations += it;
            first = first.min(h);
        }
        if first > 0.0 {
            iterations += self.try_step(self.now.t + first, false, true)?;
            self.commit(self.now.t + first, false, observer);
            self.system
                .events(&self.now.u, &self.now.v, &mut self.g_end);
        } else {
            self.g_end.copy_from_slice(&self.g_start);
        }
        // Switch every event whose sign now disagrees with its regime: the one located and any
        // that crossed within the same bracket.
        self.switched.clear();
        for i in 0..self.now.regime.len() {
            if (self.g_end[i] > 0.0) != self.now.regime[i] {
                self.now.regime[i] = !self.now.regime[i];
                self.switched.push(i);
            }
        }
        self.stats.events += self.switched.len() as u64;
        self.restart_acceleration()
            .map_err(|dof| Error::NonFinite {
                t: self.now.t,
                step: self.now.step,
                iter: 0,
                dof,
            })?;
        let state = State {
            t: self.now.t,
            u: &self.now.u,
            v: &self.now.v,
            a: &self.now.a,
            regime: &self.now.regime,
        };
        for &index in &self.switched {
            let event = Event {
                index,
                rising: self.now.regime[index],
            };
            if observer.event(&self.system, &event, &state).is_break() {
                self.stop = true;
            }
        }
        Ok(Some(iterations))
    }

    /// The step length `h` in `(0, hi]` at which event `i` changes sign along the frozen
    /// regime, by regula falsi with the Illinois modification (Dahlquist & Bjorck, Numerical
    /// Methods, sec. 6.2), bracketed to `width`; returns the end of the bracket past the
    /// crossing and the Newton iterations spent.
    fn crossing(
        &mut self,
        i: usize,
        hi: f64,
        g_lo: f64,
        g_hi: f64,
        width: f64,
    ) -> Result<(f64, usize), Error> {
        let (mut lo, mut hi, mut g_lo, mut g_hi) = (0.0, hi, g_lo, g_hi);
        let mut iterations = 0;
        let mut side = 0i8;
        for _ in 0..200 {
            if hi - lo <= width {
                break;
            }
            let mut h = lo + (hi - lo) * g_lo / (g_lo - g_hi);
            // Stay inside the bracket by a fraction of it, or bisect.
            let margin = 0.01 * (hi - lo);
            if !(h > lo + margin && h < hi - margin) {
                h = 0.5 * (lo + hi);
            }
            // A trial length of its own: not worth a cache entry.
            iterations += self.try_step(self.now.t + h, false, false)?;
            self.system
                .events(&self.trial.u, &self.trial.v, &mut self.g_end);
            let g = self.g_end[i];
            if (g > 0.0) == (g_lo > 0.0) {
                lo = h;
                g_lo = g;
                if side == -1 {
                    g_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = h;
                g_hi = g;
                if side == 1 {
                    g_lo *= 0.5;
                }
                side = 1;
            }
        }
        Ok((hi, iterations))
    }

    /// Makes the trial step to `t1` (a load breakpoint if `at_break`) the committed state and
    /// shows it to the observer ([`Observer::substep`]).
    fn commit<O: Observer<R>>(&mut self, t1: f64, at_break: bool, observer: &mut O) {
        std::mem::swap(&mut self.now.u, &mut self.trial.u);
        std::mem::swap(&mut self.now.v, &mut self.trial.v);
        std::mem::swap(&mut self.now.a, &mut self.trial.a);
        let t0 = std::mem::replace(&mut self.now.t, t1);
        self.now.step += 1;
        self.stats.steps += 1;
        observer.substep(
            &self.system,
            &Substep {
                t0,
                at_break,
                end: State {
                    t: t1,
                    u: &self.now.u,
                    v: &self.now.v,
                    a: &self.now.a,
                    regime: &self.now.regime,
                },
            },
        );
        if !self.events.locate && !self.now.regime.is_empty() {
            self.system
                .events(&self.now.u, &self.now.v, &mut self.g_end);
            classify(&self.g_end, &mut self.now.regime);
        }
        self.refresh_history();
    }

    /// Solves the step to `t1` into the trial vectors, leaving the committed state untouched;
    /// `at_break`: `t1` is a load breakpoint, balanced with the force just before it; `reuse`:
    /// the step may take and leave a factorization in the tangent cache.
    ///
    /// On a frozen regime of a piecewise-linear system the residual is linear in the
    /// acceleration and the tangent exact, so the first Newton increment solves the step to
    /// round-off: the step is accepted after it, without a confirming iteration, unless the
    /// effective matrix is stiff enough against the inertia (`ONE_ITERATION_RATIO`) for the
    /// round-off to matter.
    fn try_step(&mut self, t1: f64, at_break: bool, reuse: bool) -> Result<usize, Error> {
        let Newmark {
            gamma,
            beta,
            alpha_m,
            alpha_f,
        } = self.scheme;
        let dt = t1 - self.now.t;
        let step = self.now.step + 1;
        let tol = self.newton.tol;
        // Displacement and velocity change per unit acceleration change (eq. 7 times beta dt^2).
        let cu = beta * dt * dt;
        let cv = gamma * dt;
        let frozen = self.events.locate || self.now.regime.is_empty();
        let linear = frozen && self.piecewise_linear;
        let tr = &mut self.trial;
        // Predictor, eq. 3.
        for i in 0..self.now.u.len() {
            tr.a[i] = 0.0;
            tr.v[i] = self.now.v[i] + (1.0 - gamma) * dt * self.now.a[i];
            tr.u[i] = self.now.u[i] + dt * self.now.v[i] + (0.5 - beta) * dt * dt * self.now.a[i];
        }
        if at_break {
            self.system.external_force_before(t1, &mut tr.f);
        } else {
            self.system.external_force(t1, &mut tr.f);
        }
        let (wm, wf) = (1.0 - alpha_m, 1.0 - alpha_f);
        let mut rel_residual = f64::INFINITY;
        let mut rel_increment = f64::INFINITY;
        let mut residual = f64::INFINITY;
        for iter in 1..=self.newton.max_iter {
            // Residual, eq. 4.
            internal(
                &self.system,
                self.events.locate,
                &self.now.regime,
                &tr.u,
                &tr.v,
                &mut tr.p,
            );
            self.stats.residual_evals += 1;
            // With the alpha weights: (1 - alpha_m) M a + (1 - alpha_f) (P - F) + history. The
            // predictor's acceleration is zero, so is its inertia force. A non-finite residual
            // carries through the solve into the state, where it is caught.
            if iter == 1 {
                tr.ma.fill(0.0);
                for i in 0..tr.x.len() {
                    tr.x[i] = -(wf * (tr.p[i] - tr.f[i]) + self.history[i]);
                }
            } else {
                self.matrices.mass_product(&tr.a, &mut tr.ma);
                for i in 0..tr.x.len() {
                    tr.x[i] = -(wm * tr.ma[i] + wf * (tr.p[i] - tr.f[i]) + self.history[i]);
                }
            }
            // Effective matrix, eq. 6 (times beta dt^2, with the alpha weights), and increment,
            // eq. 5. On a frozen regime a piecewise-linear system's matrix depends on the regime
            // and the step alone: factorized once, then reused. Modified Newton keeps the
            // first iteration's matrix for the rest of the step.
            let coeffs = [wm, wf * cu, wf * cv];
            let cache = self.cache.as_mut().filter(|_| frozen && reuse);
            let (factor, note, fresh, slot) = match cache {
                Some(cache) => match cache.find(&self.now.regime, &coeffs) {
                    Some(i) => {
                        self.stats.cache_hits += 1;
                        let (f, note) = cache.entry(i);
                        (f, note, false, Some((i, coeffs)))
                    }
                    None => {
                        let i = cache.slot(&self.now.regime);
                        let (f, note) = cache.entry(i);
                        (f, note, true, Some((i, coeffs)))
                    }
                },
                None => (
                    &mut self.lu,
                    &mut self.lu_note,
                    iter == 1 || !self.newton.modified,
                    None,
                ),
            };
            if fresh {
                let system = &self.system;
                let (u, v) = (&tr.u, &tr.v);
                let regime: &[bool] = if self.events.locate {
                    &self.now.regime
                } else {
                    &[]
                };
                *note = self
                    .matrices
                    .factor(
                        factor,
                        wm,
                        |add| system.add_tangent_entries_in(regime, u, v, wf * cu, wf * cv, add),
                        |s| {
                            if regime.is_empty() {
                                system.add_tangent(u, v, wf * cu, wf * cv, s);
                            } else {
                                system.add_tangent_in(regime, u, v, wf * cu, wf * cv, s);
                            }
                        },
                    )
                    .map_err(|z| Error::SingularTangent {
                        t: t1,
                        step,
                        iter,
                        pivot: z.index,
                        value: z.value,
                    })?;
                self.stats.tangent_evals += 1;
                self.stats.factorizations += 1;
            }
            let exact = linear && *note <= ONE_ITERATION_RATIO;
            let mut residual_ok = true;
            if !exact {
                residual = norm_inf(&tr.x);
                let force_scale = norm_inf(&tr.f).max(norm_inf(&tr.p)).max(norm_inf(&tr.ma));
                rel_residual = residual / force_scale;
                residual_ok = residual <= tol * force_scale;
            }
            self.matrices.solve(factor, &mut tr.x);
            if fresh && let (Some((i, coeffs)), Some(cache)) = (slot, self.cache.as_mut()) {
                cache.commit(i, coeffs);
            }
            // Corrector, eq. 7.
            for i in 0..tr.x.len() {
                let da = tr.x[i];
                tr.a[i] += da;
                tr.v[i] += cv * da;
                tr.u[i] += cu * da;
            }
            if let Some(dof) = first_non_finite(&[&tr.u, &tr.v, &tr.a]) {
                return Err(Error::NonFinite {
                    t: t1,
                    step,
                    iter,
                    dof,
                });
            }
            let converged = exact || {
                let increment = cu * norm_inf(&tr.x);
                let disp_scale = tr.u.iter().zip(&self.now.u).fold(0.0f64, |m, (un1, un)| {
                    m.max(un1.abs()).max((un1 - un).abs())
                });
                rel_increment = increment / disp_scale;
                residual_ok && increment <= tol * disp_scale
            };
            if converged {
                self.stats.iterations += iter as u64;
                self.stats.max_iterations = self.stats.max_iterations.max(iter);
                return Ok(iter);
            }
        }
        self.stats.iterations += self.newton.max_iter as u64;
        Err(Error::NotConverged {
            t: t1,
            step,
            iter: self.newton.max_iter,
            residual,
            rel_residual,
            rel_increment,
            tol,
        })
    }
}
