//! The nonlinear Newmark stepper (seed eqs. 3-7): its state and buffers here, the Newton solve
//! of one step in `newton.rs`, event location in `events.rs` (the secant search and the cubic
//! Hermite interpolant it uses in `crossing.rs`), the drivers that chain steps (fixed grid,
//! adaptive, halving) in `drive.rs`, and the run options in `options.rs`.

mod crossing;
mod drive;
mod events;
mod ladder;
mod newton;
mod options;
mod snapshot;

pub use drive::Adapting;
pub use options::{Adaptive, Events, TimeGrid};
pub use snapshot::{OwnedState, StepperSnapshot};

use crate::linear::{Factor, Matrices, SPARSE_FROM};
use crate::residual::{At, Side, classify, dense};
use crate::tangent_cache::TangentCache;
use crate::{Error, Newmark, Newton, Residual, Stats};

/// A view of the integrated state at time `t`: displacements `u`, velocities `v = u'` and
/// accelerations `a = u''`, in the system's units, with the discrete part of the state.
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
    /// The active branch of each event function ([`Residual::events`]) that the forces at this
    /// state follow.
    pub regime: &'a [bool],
    /// The committed history variables ([`Residual::commit_history`]).
    pub history: &'a [f64],
}

impl<'a> State<'a> {
    /// What a force evaluation at this state depends on besides `u` and `v`.
    #[must_use]
    pub fn at(&self) -> At<'a> {
        At {
            t: self.t,
            regime: self.regime,
            history: self.history,
        }
    }
}

/// Factorizations a piecewise-linear system keeps: a mesh's three contact states at the usual
/// step, and room for the halved and event-landing steps.
const CACHE_ENTRIES: usize = 8;

/// Integrates a [`Residual`] system by the nonlinear Newmark method with Newton-Raphson
/// iterations, owning every buffer it uses: after [`Stepper::new`] no step allocates.
///
/// Each step (seed eqs. 3-7; Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 7.3.2):
/// 1. predictor (eq. 3): `a* = 0`, `v* = v_n + (1 - gamma) dt a_n`,
///    `u* = u_n + dt v_n + (1/2 - beta) dt^2 a_n`;
/// 2. residual (eq. 4): `psi = M a + P(v, u, t) - F(t_{n+1})`;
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
/// it. With [`Events::locate`], the force law is that of the current regime throughout a step;
/// when the step's end disagrees with the regime (or, for a system that gives
/// [`Residual::event_rates`], when the cubic Hermite interpolant of a `g_i` over the step crosses
/// zero and comes back, and a shorter step to its turning point confirms it), the crossing
/// `g_i = 0` is found by a secant search on the step length (aimed first at the crossing of
/// the step's cubic Hermite interpolant), each trial a Newton solve of the frozen regime, the
/// step is taken to it, the regime switched, the acceleration restarted, and observers told
/// ([`crate::Observer::event`]). Every step then integrates a smooth law, which keeps the
/// scheme's order through impacts. Without location, every force evaluation follows the signs
/// of the event functions at the state evaluated.
///
/// **Failures.** A step is tried on separate trial vectors and committed only when it
/// converges. A step that fails (Newton does not converge, the state is not finite, the tangent
/// is singular) is retried as two half steps, recursively, up to [`Newton::max_halvings`]
/// levels; if that fails too, the state (history variables included) is restored to where the
/// step began.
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
    /// Whether the system's tangents depend on the regime alone
    /// ([`Residual::linear_in_regime`]).
    linear_in_regime: bool,
    /// The committed state.
    now: Committed,
    trial: Trial,
    /// The state before a step that needed halving, restored if the halving fails too.
    backup: Committed,
    /// The regime of the committed state before the last commit (the one the step started on).
    regime_before: Vec<bool>,
    /// Event functions at the start and at the end of a step, and their rates there.
    g_start: Vec<f64>,
    g_end: Vec<f64>,
    /// The event functions at the end of the earliest crossing's bracket found so far, and
    /// the trial step there.
    g_first: Vec<f64>,
    kept: events::Kept,
    rate_start: Vec<f64>,
    rate_end: Vec<f64>,
    /// Whether `g_start` and `rate_start` hold the values at the committed state: carried
    /// over from the end of the step just committed whole, cleared by anything that moves the
    /// state or changes its acceleration.
    start_known: Known,
    /// Whether `rate_end` holds the rates at the end of the current trial.
    rate_end_known: bool,
    /// The events switched at the last landing.
    switched: Vec<usize>,
    /// The committed step's share of the alpha-weighted residual,
    /// `alpha_m M a_n + alpha_f (P_n - F_n)` (zero for plain Newmark).
    alpha_history: Vec<f64>,
    /// An observer asked to stop at an event.
    stop: bool,
    stats: Stats,
    /// The DOFs of prescribed motion ([`Residual::prescribed`]), and per DOF whether it is
    /// one (empty when none is).
    prescribed: Vec<usize>,
    held: Vec<bool>,
    /// The system's first load breakpoint after the time `asked` it was last asked at,
    /// `(asked, answer)`: the answer at any time in `[asked, answer)` too (at any time from
    /// `asked` on when there is none), so that a step between breakpoints does not ask again.
    /// Cleared wherever the system may change.
    breakpoint: Option<(f64, Option<f64>)>,
}

/// Which event values at the committed state are known without evaluating them again.
#[derive(Clone, Copy, Debug, Default)]
struct Known {
    g: bool,
    rates: bool,
}

/// A committed state: time, step count, displacements, velocities, accelerations, the active
/// branch of each event function and the history variables.
struct Committed {
    t: f64,
    step: u64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    regime: Vec<bool>,
    history: Vec<f64>,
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
        self.history.copy_from_slice(&other.history);
    }

    /// The time, regime and history of this state.
    fn at(&self) -> At<'_> {
        self.at_time(self.t)
    }

    /// This state's regime and history at time `t`: what a trial from it is evaluated on.
    fn at_time(&self, t: f64) -> At<'_> {
        At {
            t,
            regime: &self.regime,
            history: &self.history,
        }
    }

    fn view(&self) -> State<'_> {
        State {
            t: self.t,
            u: &self.u,
            v: &self.v,
            a: &self.a,
            regime: &self.regime,
            history: &self.history,
        }
    }
}

/// Per DOF whether it is `prescribed` (empty when none is), and the initial state `(u0, v0)`
/// with those DOFs on their motion at `t0`.
fn on_motion<R: Residual>(
    system: &R,
    prescribed: &[usize],
    t0: f64,
    (u0, v0): (&[f64], &[f64]),
) -> (Vec<bool>, Vec<f64>, Vec<f64>) {
    let n = u0.len();
    let (mut u0, mut v0) = (u0.to_vec(), v0.to_vec());
    if prescribed.is_empty() {
        return (Vec::new(), u0, v0);
    }
    let mut held = vec![false; n];
    for &i in prescribed {
        held[i] = true;
    }
    system.prescribed_motion(t0, Side::After, &mut u0, &mut v0, &mut vec![0.0; n]);
    (held, u0, v0)
}

/// The system's mass matrix, on the dense path or (with a declared pattern, from
/// [`SPARSE_FROM`] DOFs) the sparse one, with its factorization; the sparse path assembles by
/// value where the system gives a sequence of tangent entries (the DOFs `held` left out).
fn mass_matrices<R: Residual>(system: &R, held: &[bool]) -> Result<(Matrices, Factor), Error> {
    let n = system.dim();
    let pattern = if n >= SPARSE_FROM {
        system.tangent_pattern()
    } else {
        None
    };
    let mass = system.mass_entries();
    let mut matrices = match pattern {
        Some(pattern) => Matrices::sparse(n, &mass, &pattern).ok_or(Error::SingularMass {
            pivot: 0,
            value: f64::NAN,
        })?,
        None => Matrices::dense(&dense(n, mass)),
    };
    if matrices.is_sparse()
        && let Some(sequence) = system.tangent_sequence()
    {
        matrices.take_sequence(&sequence, held);
    }
    let mut mass_factor = matrices.new_factor();
    matrices
        .factor(&mut mass_factor, 1.0, |_| {})
        .map_err(|z| Error::SingularMass {
            pivot: z.index,
            value: z.value,
        })?;
    Ok((matrices, mass_factor))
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
    /// History variables committed at the trial's end.
    history: Vec<f64>,
    /// Without event location: the event functions and their signs at the iterate.
    g: Vec<f64>,
    regime: Vec<bool>,
    /// Without event location: the signs at the iterate a Newton increment reached, against
    /// `regime`.
    check: Vec<bool>,
    /// Whether `g` and `check` are the event functions and their signs at the trial's end (as
    /// the committed state sees them): the step was accepted on them.
    signs_at_end: bool,
    /// Whether `check` holds the signs at the current iterate.
    checked: bool,
}

impl Trial {
    fn new(n: usize, events: usize, history: usize) -> Self {
        Self {
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            p: vec![0.0; n],
            f: vec![0.0; n],
            ma: vec![0.0; n],
            x: vec![0.0; n],
            history: vec![0.0; history],
            g: vec![0.0; events],
            regime: vec![false; events],
            check: vec![false; events],
            signs_at_end: false,
            checked: false,
        }
    }
}

/// `max |x_i|`, NaN entries ignored (a comparison with NaN is false).
#[inline]
fn norm_inf(x: &[f64]) -> f64 {
    x.iter()
        .fold(0.0, |m, xi| if xi.abs() > m { xi.abs() } else { m })
}

/// The index of the first entry that is not finite, over the slices in turn. `x * 0` is zero
/// for a finite `x` and NaN otherwise, so one branch-free sum answers whether there is any.
#[inline]
fn first_non_finite(xs: &[&[f64]]) -> Option<usize> {
    let any = xs
        .iter()
        .fold(0.0, |s, x| x.iter().fold(s, |s, xi| s + xi * 0.0));
    if any == 0.0 {
        return None;
    }
    xs.iter()
        .find_map(|x| x.iter().position(|xi| !xi.is_finite()))
}

impl<R: Residual> Stepper<R> {
    /// A stepper at time `t0` with displacements `u0` and velocities `v0`; the initial
    /// acceleration solves `M a0 = F(t0) - P(v0, u0, t0)`, the initial regime is the signs of
    /// the event functions there and the history is [`Residual::initial_history`]. Events are
    /// located (see [`Stepper::set_events`]).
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
        let prescribed = system.prescribed();
        let (held, u0, v0) = on_motion(&system, &prescribed, t0, (u0, v0));
        let (u0, v0) = (&u0[..], &v0[..]);
        if let Some(dof) = first_non_finite(&[u0, v0]).or((!t0.is_finite()).then_some(0)) {
            return Err(Error::InitialState { t: t0, dof });
        }
        let (matrices, mass_factor) = mass_matrices(&system, &held)?;
        let ne = system.event_count();
        let nh = system.history_len();
        let linear_in_regime = system.linear_in_regime();
        let mut g_start = vec![0.0; ne];
        let mut regime = vec![false; ne];
        let mut history = vec![0.0; nh];
        system.initial_history(u0, v0, &mut history);
        // The initial branches: the signs of the event functions seen from every branch off
        // (a slider starts stuck).
        let at = At {
            t: t0,
            regime: &vec![false; ne],
            history: &history,
        };
        system.events(&at, u0, v0, &mut g_start);
        classify(&g_start, &mut regime);
        let committed = |u: Vec<f64>, v: Vec<f64>| Committed {
            t: t0,
            step: 0,
            u,
            v,
            a: vec![0.0; n],
            regime: regime.clone(),
            history: history.clone(),
        };
        let mut stepper = Self {
            system,
            scheme,
            newton,
            events: Events::default(),
            lu: matrices.new_factor(),
            lu_note: f64::INFINITY,
            cache: linear_in_regime
                .then(|| TangentCache::new(ne, CACHE_ENTRIES, || matrices.new_factor())),
            matrices,
            mass_factor,
            linear_in_regime,
            backup: committed(vec![0.0; n], vec![0.0; n]),
            now: committed(u0.to_vec(), v0.to_vec()),
            trial: Trial::new(n, ne, nh),
            regime_before: regime.clone(),
            g_start,
            g_end: vec![0.0; ne],
            g_first: vec![0.0; ne],
            kept: events::Kept::new(n),
            rate_start: vec![0.0; ne],
            rate_end: vec![0.0; ne],
            start_known: Known::default(),
            rate_end_known: false,
            switched: Vec::with_capacity(ne),
            alpha_history: vec![0.0; n],
            stop: false,
            stats: Stats {
                factorizations: 1,
                ..Stats::default()
            },
            prescribed,
            held,
            breakpoint: None,
        };
        stepper
            .restart_acceleration()
            .map_err(|dof| Error::InitialState { t: t0, dof })?;
        Ok(stepper)
    }

    /// Keeps (`true`, the default for systems linear in each regime) or drops the factorized
    /// effective matrix of each regime between steps. Without it every iteration factorizes
    /// anew; for comparisons and measurements.
    pub fn set_tangent_cache(&mut self, on: bool) {
        let ne = self.now.regime.len();
        let matrices = &self.matrices;
        self.cache = (on && self.linear_in_regime)
            .then(|| TangentCache::new(ne, CACHE_ENTRIES, || matrices.new_factor()));
    }

    /// Whether the linear algebra takes the sparse path ([`Residual::tangent_pattern`]).
    pub fn is_sparse(&self) -> bool {
        self.matrices.is_sparse()
    }

    /// Sets how events are treated.
    ///
    /// # Errors
    /// [`Error::Events`] unless `0 < tol < 1`.
    pub fn set_events(&mut self, events: Events) -> Result<(), Error> {
        if !(events.tol > 0.0 && events.tol < 1.0) {
            return Err(Error::Events { tol: events.tol });
        }
        self.events = events;
        Ok(())
    }

    /// How events are treated.
    pub fn events(&self) -> Events {
        self.events
    }

    /// Evaluates `P` and `F` at the committed state into the trial's force buffers.
    fn committed_forces(&mut self) {
        let tr = &mut self.trial;
        self.system
            .internal_force(&self.now.view().at(), &self.now.u, &self.now.v, &mut tr.p);
        self.stats.residual_evals += 1;
        self.system
            .external_force(self.now.t, Side::After, &mut tr.f);
    }

    /// Sets the acceleration consistent with the forces at the current state and regime,
    /// solving `M a = F(t) - P(v, u, t)` (the initial condition of seed eq. 1); on a non-finite
    /// result, the offending DOF.
    fn restart_acceleration(&mut self) -> Result<(), usize> {
        // The rates of the event functions may depend on the acceleration.
        self.start_known.rates = false;
        self.committed_forces();
        for ((ai, fi), pi) in self.now.a.iter_mut().zip(&self.trial.f).zip(&self.trial.p) {
            *ai = fi - pi;
        }
        self.matrices.solve(&mut self.mass_factor, &mut self.now.a);
        if !self.prescribed.is_empty() {
            let now = &mut self.now;
            self.system
                .prescribed_motion(now.t, Side::After, &mut now.u, &mut now.v, &mut now.a);
        }
        first_non_finite(&[&self.now.a]).map_or(Ok(()), Err)?;
        self.update_alpha_history();
        Ok(())
    }

    /// Restarts from the current state after the loads changed at the current time (an input
    /// set between two communication points, say): the acceleration is made consistent with
    /// the new loads, as after a load breakpoint.
    ///
    /// # Errors
    /// [`Error::NonFinite`] when the new acceleration is not finite.
    pub fn restart(&mut self) -> Result<(), Error> {
        self.restart_acceleration().map_err(|dof| Error::NonFinite {
            t: self.now.t,
            step: self.now.step,
            iter: 0,
            dof,
        })
    }

    /// Recomputes the alpha-weighted residual's history at a newly committed state (nothing to
    /// do for plain Newmark).
    fn refresh_alpha_history(&mut self) {
        if self.scheme.alpha_m != 0.0 || self.scheme.alpha_f != 0.0 {
            self.committed_forces();
            self.update_alpha_history();
        }
    }

    /// `alpha_m M a_n + alpha_f (P_n - F_n)` from the forces just evaluated at the committed
    /// state.
    fn update_alpha_history(&mut self) {
        let Newmark {
            alpha_m, alpha_f, ..
        } = self.scheme;
        if alpha_m == 0.0 && alpha_f == 0.0 {
            return;
        }
        let tr = &mut self.trial;
        self.matrices.mass_product(&self.now.a, &mut tr.ma);
        for i in 0..self.alpha_history.len() {
            self.alpha_history[i] = alpha_m * tr.ma[i] + alpha_f * (tr.p[i] - tr.f[i]);
        }
    }

    /// The system being integrated.
    pub fn system(&self) -> &R {
        &self.system
    }

    /// The system being integrated, to change its loads between steps; call
    /// [`Stepper::restart`] afterwards. Changing anything that the mass matrix, the pattern,
    /// the event count or the history length depend on is a programmer error.
    pub fn system_mut(&mut self) -> &mut R {
        self.start_known = Known::default();
        self.breakpoint = None;
        &mut self.system
    }

    /// The system's first load breakpoint after the committed time
    /// ([`Residual::next_breakpoint`]), asked again only once the last answer is passed.
    fn next_breakpoint(&mut self) -> Option<f64> {
        let t = self.now.t;
        if let Some((asked, next)) = self.breakpoint
            && asked <= t
            && next.is_none_or(|b| t < b)
        {
            return next;
        }
        let next = self.system.next_breakpoint(t);
        self.breakpoint = Some((t, next));
        next
    }

    /// The committed state.
    pub fn state(&self) -> State<'_> {
        self.now.view()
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
}
