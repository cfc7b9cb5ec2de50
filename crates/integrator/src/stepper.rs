//! The nonlinear Newmark stepper (seed eqs. 3-7).

use std::ops::ControlFlow;

use faer::Mat;

use crate::lu::DenseLu;
use crate::{Error, Newmark, Newton, Observer, Residual, RunEnd, Stats};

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
/// A step is tried on separate trial vectors and committed only when it converges. A step that
/// fails (Newton does not converge, the state is not finite, the tangent is singular) is retried
/// as two half steps, recursively, up to [`Newton::max_halvings`] levels; if that fails too, the
/// state is left as it was before the step.
pub struct Stepper<R> {
    system: R,
    scheme: Newmark,
    newton: Newton,
    mass: Mat<f64>,
    /// Factors of `M`, for accelerations consistent with the forces.
    mass_lu: DenseLu,
    /// Factors of the effective matrix.
    lu: DenseLu,
    t: f64,
    step: u64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    trial: Trial,
    /// The state before a step that needed halving, restored if the halving fails too.
    backup: Backup,
    stats: Stats,
}

/// A copy of the committed state.
struct Backup {
    t: f64,
    step: u64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl Backup {
    fn save(&mut self, t: f64, step: u64, u: &[f64], v: &[f64], a: &[f64]) {
        self.t = t;
        self.step = step;
        self.u.copy_from_slice(u);
        self.v.copy_from_slice(v);
        self.a.copy_from_slice(a);
    }

    fn restore(&self, t: &mut f64, step: &mut u64, u: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        *t = self.t;
        *step = self.step;
        u.copy_from_slice(&self.u);
        v.copy_from_slice(&self.v);
        a.copy_from_slice(&self.a);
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

fn mat_vec(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    y.fill(0.0);
    for (j, &xj) in x.iter().enumerate() {
        if xj != 0.0 {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi += m[(i, j)] * xj;
            }
        }
    }
}

impl<R: Residual> Stepper<R> {
    /// A stepper at time `t0` with displacements `u0` and velocities `v0`; the initial
    /// acceleration solves `M a0 = F(t0) - P(v0, u0)`.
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
        let mut mass = Mat::zeros(n, n);
        system.mass(mass.as_mut());
        let mut mass_lu = DenseLu::new(n);
        mass_lu.matrix_mut().copy_from(&mass);
        mass_lu.factor().map_err(|z| Error::SingularMass {
            pivot: z.index,
            value: z.value,
        })?;
        let mut stepper = Self {
            system,
            scheme,
            newton,
            mass,
            mass_lu,
            lu: DenseLu::new(n),
            t: t0,
            step: 0,
            u: u0.to_vec(),
            v: v0.to_vec(),
            a: vec![0.0; n],
            trial: Trial::new(n),
            backup: Backup {
                t: t0,
                step: 0,
                u: vec![0.0; n],
                v: vec![0.0; n],
                a: vec![0.0; n],
            },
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

    /// Sets the acceleration consistent with the forces at the current state, solving
    /// `M a = F(t) - P(v, u)` (the initial condition of seed eq. 1); on a non-finite result,
    /// the offending DOF.
    fn restart_acceleration(&mut self) -> Result<(), usize> {
        let tr = &mut self.trial;
        self.system.internal_force(&self.u, &self.v, &mut tr.p);
        self.stats.residual_evals += 1;
        self.system.external_force(self.t, &mut tr.f);
        for ((ai, fi), pi) in self.a.iter_mut().zip(&tr.f).zip(&tr.p) {
            *ai = fi - pi;
        }
        self.mass_lu.solve_in_place(&mut self.a);
        first_non_finite(&[&self.a]).map_or(Ok(()), Err)
    }

    /// The system being integrated.
    pub fn system(&self) -> &R {
        &self.system
    }

    /// The committed state.
    pub fn state(&self) -> State<'_> {
        State {
            t: self.t,
            u: &self.u,
            v: &self.v,
            a: &self.a,
        }
    }

    /// The number of steps taken.
    pub fn step_index(&self) -> u64 {
        self.step
    }

    /// The scheme in use.
    pub fn scheme(&self) -> Newmark {
        self.scheme
    }

    /// The work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Advances the state by `dt`, returning the Newton iterations the step took (all its
    /// halves, when it needed halving).
    ///
    /// A breakpoint of the load ([`Residual::next_breakpoint`]) inside the step splits it:
    /// the stepper lands on the breakpoint with the force just before it, restarts the
    /// acceleration from the force just after it, and goes on. A breakpoint within `1e-9 dt`
    /// of the step's end replaces that end.
    ///
    /// # Errors
    /// [`Error::TimeStep`] for a `dt` that is not positive and finite; otherwise the step's
    /// failure ([`Error::NotConverged`], [`Error::NonFinite`], [`Error::SingularTangent`]), in
    /// which case the state is left unchanged.
    pub fn step(&mut self, dt: f64) -> Result<usize, Error> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::TimeStep { dt });
        }
        self.step_to(self.t + dt)
    }

    /// Steps from the current time over `grid` (whose `t0` should be the current time), calling
    /// `observer` on the current state and at every grid point `k = 1..=steps`.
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
        for k in 1..=grid.steps() {
            self.step_to(grid.time(k))?;
            let state = State {
                t: self.t,
                u: &self.u,
                v: &self.v,
                a: &self.a,
            };
            if let ControlFlow::Break(()) = observer.step(&self.system, k, &state) {
                return Ok(RunEnd::Stopped { step: k });
            }
        }
        Ok(RunEnd::Finished)
    }

    /// Advances to `t1`, landing on every load breakpoint on the way; returns the Newton
    /// iterations spent.
    fn step_to(&mut self, t1: f64) -> Result<usize, Error> {
        let snap = 1e-9 * (t1 - self.t);
        let mut iterations = 0;
        loop {
            let (target, at_break) = match self.system.next_breakpoint(self.t) {
                Some(b) if b <= t1 + snap => (b, true),
                _ => (t1, false),
            };
            iterations += self.advance(target, at_break)?;
            if at_break {
                self.restart_acceleration()
                    .map_err(|dof| Error::NonFinite {
                        t: target,
                        step: self.step,
                        iter: 0,
                        dof,
                    })?;
            }
            if target >= t1 - snap {
                return Ok(iterations);
            }
        }
    }

    /// Steps to `t1`; when the step fails, retries it as two half steps, each of which may be
    /// halved again, down to `Newton::max_halvings` levels (counted in [`Stats::retries`]).
    /// On a failure at the deepest level the state is restored to where this call started.
    fn advance(&mut self, t1: f64, at_break: bool) -> Result<usize, Error> {
        match self.commit_step(t1, at_break) {
            Ok(iterations) => Ok(iterations),
            Err(e) if self.newton.max_halvings == 0 || !e.is_step_failure() => Err(e),
            Err(_) => {
                self.backup
                    .save(self.t, self.step, &self.u, &self.v, &self.a);
                let result = self.halve(t1, at_break, 1);
                if result.is_err() {
                    self.backup.restore(
                        &mut self.t,
                        &mut self.step,
                        &mut self.u,
                        &mut self.v,
                        &mut self.a,
                    );
                }
                result
            }
        }
    }

    /// Covers `[self.t, t1]` in two halves at halving level `level`.
    fn halve(&mut self, t1: f64, at_break: bool, level: u32) -> Result<usize, Error> {
        self.stats.retries += 1;
        let mid = 0.5 * (self.t + t1);
        let mut iterations = 0;
        for (target, brk) in [(mid, false), (t1, at_break)] {
            iterations += match self.commit_step(target, brk) {
                Ok(i) => i,
                Err(e) if level >= self.newton.max_halvings || !e.is_step_failure() => {
                    return Err(e);
                }
                Err(_) => self.halve(target, brk, level + 1)?,
            };
        }
        Ok(iterations)
    }

    /// Tries one step to `t1` and commits it on convergence.
    fn commit_step(&mut self, t1: f64, at_break: bool) -> Result<usize, Error> {
        let iterations = self.try_step(t1, at_break)?;
        std::mem::swap(&mut self.u, &mut self.trial.u);
        std::mem::swap(&mut self.v, &mut self.trial.v);
        std::mem::swap(&mut self.a, &mut self.trial.a);
        self.t = t1;
        self.step += 1;
        self.stats.steps += 1;
        self.stats.iterations += iterations as u64;
        self.stats.max_iterations = self.stats.max_iterations.max(iterations);
        Ok(iterations)
    }

    /// Solves the step to `t1` into the trial vectors, leaving the committed state untouched;
    /// `at_break`: `t1` is a load breakpoint, balanced with the force just before it.
    fn try_step(&mut self, t1: f64, at_break: bool) -> Result<usize, Error> {
        let Newmark { gamma, beta } = self.scheme;
        let dt = t1 - self.t;
        let step = self.step + 1;
        let tol = self.newton.tol;
        // Displacement and velocity change per unit acceleration change (eq. 7 times beta dt^2).
        let cu = beta * dt * dt;
        let cv = gamma * dt;
        let tr = &mut self.trial;
        // Predictor, eq. 3.
        for i in 0..self.u.len() {
            tr.a[i] = 0.0;
            tr.v[i] = self.v[i] + (1.0 - gamma) * dt * self.a[i];
            tr.u[i] = self.u[i] + dt * self.v[i] + (0.5 - beta) * dt * dt * self.a[i];
        }
        if at_break {
            self.system.external_force_before(t1, &mut tr.f);
        } else {
            self.system.external_force(t1, &mut tr.f);
        }
        let mut rel_residual = f64::INFINITY;
        let mut rel_increment = f64::INFINITY;
        let mut residual = f64::INFINITY;
        for iter in 1..=self.newton.max_iter {
            // Residual, eq. 4.
            self.system.internal_force(&tr.u, &tr.v, &mut tr.p);
            self.stats.residual_evals += 1;
            mat_vec(&self.mass, &tr.a, &mut tr.ma);
            for i in 0..tr.x.len() {
                tr.x[i] = -(tr.ma[i] + tr.p[i] - tr.f[i]);
            }
            if let Some(dof) = first_non_finite(&[&tr.x]) {
                return Err(Error::NonFinite {
                    t: t1,
                    step,
                    iter,
                    dof,
                });
            }
            residual = norm_inf(&tr.x);
            let force_scale = norm_inf(&tr.f).max(norm_inf(&tr.p)).max(norm_inf(&tr.ma));
            rel_residual = residual / force_scale;
            let residual_ok = residual <= tol * force_scale;
            // Effective matrix, eq. 6 (times beta dt^2), and increment, eq. 5.
            self.lu.matrix_mut().copy_from(&self.mass);
            self.system
                .add_tangent(&tr.u, &tr.v, cu, cv, self.lu.matrix_mut());
            self.stats.tangent_evals += 1;
            self.stats.factorizations += 1;
            self.lu.factor().map_err(|z| Error::SingularTangent {
                t: t1,
                step,
                iter,
                pivot: z.index,
                value: z.value,
            })?;
            self.lu.solve_in_place(&mut tr.x);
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
            let increment = cu * norm_inf(&tr.x);
            let disp_scale = tr.u.iter().zip(&self.u).fold(0.0f64, |m, (un1, un)| {
                m.max(un1.abs()).max((un1 - un).abs())
            });
            rel_increment = increment / disp_scale;
            if residual_ok && increment <= tol * disp_scale {
                return Ok(iter);
            }
        }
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
