//! The monodromy matrix of the Newmark map: the sensitivity of a run's state after a period to
//! the state it started from, chained step by step from each step's exact tangent at its
//! converged state.
//!
//! One step from `(u_n, v_n, a_n)` over `h` (seed eqs. 3-7) predicts
//! `u~ = u_n + h v_n + h^2 (1/2 - beta) a_n`, `v~ = v_n + h (1 - gamma) a_n`, and solves the
//! residual `M a + P(u, v) - F(t_{n+1}) = 0` (eq. 4) with `a = (u - u~) / (beta h^2)` and
//! `v = v~ + gamma h a` (eq. 7). Differentiating at the converged `u_{n+1}`:
//!
//! ```text
//! S du = M du~ / (beta h^2) + C_t (gamma du~ / (beta h) - dv~),
//! S = M / (beta h^2) + gamma C_t / (beta h) + K_t          (eq. 6)
//! da = (du - du~) / (beta h^2),   dv = dv~ + gamma h da,
//! ```
//!
//! with `K_t = dP/du` and `C_t = dP/dv` at the step's end. The same differentiation by the
//! step `h` at fixed loads gives the map's derivative by the period: the column of
//! [`Monodromy::step_column`], with the explicit terms `du~/dh = v_n + 2 h (1/2 - beta) a_n`,
//! `dv~/dh = (1 - gamma) a_n`, `da/dh = -2 a / h` and `dv/dh = gamma a` at fixed `u`, for the
//! continuation of an orbit in frequency. The run starts on its equilibrium,
//! `a_0 = M^-1 (F - P(u_0, v_0))`, so `da_0 = -M^-1 (K_t du_0 + C_t dv_0)`, and the map is one
//! of `(u, v)`: its `2 n` eigenvalues are the Floquet multipliers of the discrete orbit
//! (Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., 2010, sec. 7.4, for the
//! monodromy of a shooting method). The DOFs of prescribed motion are not in it: their motion
//! does not depend on the start. The Newmark family alone (`alpha_m = alpha_f = 0`).

use std::ops::ControlFlow;

use faer::Mat;
use faer::linalg::solvers::Solve;

use crate::{Event, Observer, Residual, Run, State, Substep, dense, dense_tangent};

/// The sensitivities of the current `u`, `v`, `a` to the start's free `(u_0, v_0)` and to the
/// grid's step `h`: each `n x (2 m + 1)`, `m` the free DOFs, as a run goes.
pub struct Monodromy {
    beta: f64,
    gamma: f64,
    m: Mat<f64>,
    /// Per DOF, its column in the start's free coordinates, or `None` if prescribed.
    free: Vec<Option<usize>>,
    du: Mat<f64>,
    dv: Mat<f64>,
    da: Mat<f64>,
    /// The time of the first event located on the way: the chain does not cross an event's
    /// switch (its saltation matrix is not in it), so the matrix is then not the map's.
    pub event: Option<f64>,
}

impl Monodromy {
    /// A chain for `system` stepped by Newmark's `beta` and `gamma`.
    #[must_use]
    pub fn new<R: Residual + ?Sized>(system: &R, beta: f64, gamma: f64) -> Self {
        let n = system.dim();
        let held = system.prescribed();
        let mut free = vec![None; n];
        let mut k = 0;
        for (i, f) in free.iter_mut().enumerate() {
            if !held.contains(&i) {
                *f = Some(k);
                k += 1;
            }
        }
        Self {
            beta,
            gamma,
            m: dense(n, system.mass_entries()),
            free,
            du: Mat::zeros(n, 2 * k + 1),
            dv: Mat::zeros(n, 2 * k + 1),
            da: Mat::zeros(n, 2 * k + 1),
            event: None,
        }
    }

    /// The number of free DOFs.
    #[must_use]
    pub fn free(&self) -> usize {
        (self.du.ncols() - 1) / 2
    }

    /// The monodromy so far: `[du; dv]` of the free DOFs against the start's free `(u, v)`,
    /// `2 m x 2 m`.
    #[must_use]
    pub fn matrix(&self) -> Mat<f64> {
        let m = self.free();
        let mut out = Mat::zeros(2 * m, 2 * m);
        for (i, f) in self.free.iter().enumerate() {
            if let Some(r) = f {
                for c in 0..2 * m {
                    out[(*r, c)] = self.du[(i, c)];
                    out[(m + r, c)] = self.dv[(i, c)];
                }
            }
        }
        out
    }

    /// The derivative of the free DOFs' `[u; v]` by the grid's step `h`, every step of the run
    /// a grid step of that `h` and the loads at each step the same whatever `h` (a harmonic
    /// load over a period of `N` steps is `A sin(2 pi n / N + p)` at step `n`): the period
    /// map's derivative by the period, `dh/dT = 1 / N`. `None` with a prescribed motion, which
    /// moves with time itself.
    #[must_use]
    pub fn step_column(&self) -> Option<Vec<f64>> {
        if self.free.iter().any(Option::is_none) {
            return None;
        }
        let (m, last) = (self.free(), 2 * self.free());
        let mut out = vec![0.0; 2 * m];
        for (i, f) in self.free.iter().enumerate() {
            if let Some(r) = f {
                out[*r] = self.du[(i, last)];
                out[m + r] = self.dv[(i, last)];
            }
        }
        Some(out)
    }

    /// `K_t` and `C_t` at `state` on its regime.
    fn tangents<R: Residual + ?Sized>(system: &R, state: &State<'_>) -> (Mat<f64>, Mat<f64>) {
        let at = state.at();
        (
            dense_tangent(system, &at, state.u, state.v, 1.0, 0.0),
            dense_tangent(system, &at, state.u, state.v, 0.0, 1.0),
        )
    }

    /// Zeroes the rows of the prescribed DOFs: their motion does not move with the start.
    fn hold_rows(&self, x: &mut Mat<f64>) {
        for (i, f) in self.free.iter().enumerate() {
            if f.is_none() {
                for c in 0..x.ncols() {
                    x[(i, c)] = 0.0;
                }
            }
        }
    }
}

impl<R: Residual + ?Sized> Observer<R> for Monodromy {
    fn initial(&mut self, system: &R, _run: &Run, state: &State<'_>) -> ControlFlow<()> {
        let m = self.free();
        for (i, f) in self.free.iter().enumerate() {
            if let Some(k) = f {
                self.du[(i, *k)] = 1.0;
                self.dv[(i, m + k)] = 1.0;
            }
        }
        // The start on its equilibrium: M da_0 = -(K_t du_0 + C_t dv_0).
        let (k, c) = Self::tangents(system, state);
        let rhs = -(&k * &self.du + &c * &self.dv);
        let mut da = self.m.partial_piv_lu().solve(&rhs);
        self.hold_rows(&mut da);
        self.da = da;
        ControlFlow::Continue(())
    }

    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        let h = step.end.t - step.start.t;
        if h <= 0.0 {
            return;
        }
        let (beta, gamma) = (self.beta, self.gamma);
        let last = 2 * self.free();
        let (start, end) = (&step.start, &step.end);
        let mut du_p = &self.du + h * &self.dv + (h * h * (0.5 - beta)) * &self.da;
        let mut dv_p = &self.dv + (h * (1.0 - gamma)) * &self.da;
        // The step's own dependence on h, in its column: the predictor's (eq. 3), then
        // a = (u - u~) / (beta h^2) and v = v~ + gamma h a (eq. 7) at fixed u.
        for i in 0..start.u.len() {
            du_p[(i, last)] += start.v[i] + 2.0 * h * (0.5 - beta) * start.a[i];
            dv_p[(i, last)] += (1.0 - gamma) * start.a[i];
        }
        let (k, c) = Self::tangents(system, end);
        let a4 = 1.0 / (beta * h * h);
        let a3 = gamma / (beta * h);
        let mut s = a4 * &self.m + a3 * &c + &k;
        let mut rhs = a4 * (&self.m * &du_p) + &c * (a3 * &du_p - &dv_p);
        let ma = &self.m * Mat::from_fn(end.a.len(), 1, |i, _| end.a[i]);
        let ca = &c * Mat::from_fn(end.a.len(), 1, |i, _| end.a[i]);
        for i in 0..end.a.len() {
            rhs[(i, last)] += 2.0 / h * ma[(i, 0)] + gamma * ca[(i, 0)];
        }
        // A prescribed DOF's row is its own: du = 0.
        for (i, f) in self.free.iter().enumerate() {
            if f.is_none() {
                for j in 0..s.ncols() {
                    (s[(i, j)], s[(j, i)]) = (0.0, 0.0);
                }
                s[(i, i)] = 1.0;
                for col in 0..rhs.ncols() {
                    rhs[(i, col)] = 0.0;
                }
            }
        }
        let du = s.partial_piv_lu().solve(&rhs);
        let mut da = a4 * (&du - &du_p);
        for i in 0..end.a.len() {
            da[(i, last)] -= 2.0 / h * end.a[i];
        }
        self.hold_rows(&mut da);
        let mut dv = &dv_p + (gamma * h) * &da;
        for i in 0..end.a.len() {
            dv[(i, last)] += gamma * end.a[i];
        }
        self.hold_rows(&mut dv);
        (self.du, self.dv, self.da) = (du, dv, da);
    }

    fn event(&mut self, _system: &R, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.event.get_or_insert(state.t);
        ControlFlow::Continue(())
    }
}
