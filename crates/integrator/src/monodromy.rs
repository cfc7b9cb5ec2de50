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
//! with `K_t = dP/du` and `C_t = dP/dv` at the step's end. A step's ends may move too: its
//! length `h = t_1 - t_0` enters through the explicit terms `du~/dh = v_n + 2 h (1/2 - beta)
//! a_n`, `dv~/dh = (1 - gamma) a_n`, `da/dh = -2 a / h` and `dv/dh = gamma a` at fixed `u`, and
//! the end time through the load, `dF = F'(t_1) dt_1`. The chain carries the sensitivity of the
//! current time beside the state's:
//!
//! - a grid point's time is fixed, or, for the column of the period `T` (a load
//!   `F(t; T) = F(t / T)` of one period, as a harmonic load is), `t_n = n T / N` moves as
//!   `t_n / T`, and the load at each grid point stays what it was
//!   ([`Monodromy::period_column`], the derivative a continuation in frequency needs);
//! - a located event ends its step where the event function `g` crosses zero, so its time moves
//!   with the start: from `g_u du + g_v dv + g_t dt = 0` along the step,
//!   `dt_e = -(g_u X_u + g_v X_v) / (g_u Y_u + g_v Y_v + g_t)`, `X` the end's sensitivity at a
//!   fixed end time and `Y` its derivative by the end time (the denominator is `dg/dt` along
//!   the discrete step). The state goes on continuously; the acceleration restarts on the new
//!   regime, `M da = F' dt_e - K_t' du - C_t' dv` with the new branch's tangents, so that the
//!   jump of the force law is carried into the next step: the saltation matrix of the switch
//!   (Leine & Nijmeijer, Dynamics and Bifurcations of Non-Smooth Mechanical Systems, 2004,
//!   sec. 7.1), for the discrete map.
//!
//! The run starts on its equilibrium, `a_0 = M^-1 (F - P(u_0, v_0))`, so
//! `da_0 = -M^-1 (K_t du_0 + C_t dv_0)`, and the map is one of `(u, v)`: its `2 n` eigenvalues
//! are the Floquet multipliers of the discrete orbit (Seydel, Practical Bifurcation and
//! Stability Analysis, 3rd ed., 2010, sec. 7.4, for the monodromy of a shooting method). The
//! DOFs of prescribed motion are not in it: their motion does not depend on the start. The
//! Newmark family alone (`alpha_m = alpha_f = 0`).
//!
//! The event functions' gradients are read from their rates ([`Residual::event_rates`]),
//! which are affine in the velocities and accelerations: `g_t` at zero rates, `g_u e_j` and
//! `g_v e_j` from unit ones. Where the chain cannot follow an event (no rates, a drive, two
//! switches at once, a graze with `dg/dt = 0`), it says where ([`Monodromy::unresolved`]).

use std::ops::ControlFlow;

use faer::Mat;

use crate::lu::DenseLu;
use crate::{At, Event, Observer, Residual, Run, State, Substep};

/// The time derivative of the external force, `F'(t)`, written into its buffer.
pub type LoadRate = Box<dyn Fn(f64, &mut [f64])>;

/// An `n x c` column-major block of sensitivities: `[du, dv, da]` by the start and period.
#[derive(Clone)]
struct Block {
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl Block {
    fn zeros(len: usize) -> Self {
        Self {
            u: vec![0.0; len],
            v: vec![0.0; len],
            a: vec![0.0; len],
        }
    }
}

/// The sensitivities of the current `u`, `v`, `a` and time to the start's free `(u_0, v_0)`
/// and to the period: each `n x (2 m + 1)` (the time `1 x (2 m + 1)`), `m` the free DOFs, as
/// a run goes. Its storage is sized once: a step allocates nothing.
pub struct Monodromy {
    beta: f64,
    gamma: f64,
    n: usize,
    /// Columns: `2 m + 1`.
    c: usize,
    m: Vec<f64>,
    mass: DenseLu,
    /// Per DOF, its column in the start's free coordinates, or `None` if prescribed.
    free: Vec<Option<usize>>,
    now: Block,
    dt: Vec<f64>,
    /// The last step's end at a fixed end time (`x`, `n x c`) and per unit of the end time
    /// (`y`, `n x 1`), until the next step: an event at that end moves it.
    x: Block,
    y: Block,
    pending: bool,
    /// The period of the loads, for the last column.
    period: Option<f64>,
    /// `F'(t)`; none: the loads are constant.
    rate: Option<LoadRate>,
    scratch: Scratch,
    /// The events crossed.
    pub events: usize,
    /// The first event the chain could not follow, with its time and why.
    pub unresolved: Option<(f64, &'static str)>,
}

/// Buffers a step fills.
struct Scratch {
    k: Vec<f64>,
    cm: Vec<f64>,
    s: DenseLu,
    up: Vec<f64>,
    vp: Vec<f64>,
    pu: Vec<f64>,
    pv: Vec<f64>,
    by_h: Vec<f64>,
    rate: Vec<f64>,
    grid: Vec<f64>,
    col: Vec<f64>,
    tmp: Vec<f64>,
}

/// `out[i, j] = sum_k a[i, k] b[k, j]`, `a` `n x n`, `b` and `out` `n x c`, column-major.
fn mul(n: usize, a: &[f64], b: &[f64], out: &mut [f64]) {
    for (bj, oj) in b.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
        oj.fill(0.0);
        for (k, &x) in bj.iter().enumerate() {
            if x != 0.0 {
                for (o, &aik) in oj.iter_mut().zip(&a[k * n..(k + 1) * n]) {
                    *o += aik * x;
                }
            }
        }
    }
}

impl Monodromy {
    /// A chain for `system` stepped by Newmark's `beta` and `gamma`, under constant loads.
    ///
    /// # Panics
    /// If the mass matrix is singular, which a valid system's is not.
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
        let c = 2 * k + 1;
        let mut m = vec![0.0; n * n];
        for (i, j, x) in system.mass_entries() {
            m[i + j * n] += x;
        }
        let mut mass = DenseLu::new(n);
        mass.set_scaled(1.0, &m);
        // A prescribed DOF's row is its own; its acceleration sensitivity is held at zero.
        for (i, f) in free.iter().enumerate() {
            if f.is_none() {
                let mut a = mass.matrix_mut();
                for j in 0..n {
                    a[(i, j)] = 0.0;
                    a[(j, i)] = 0.0;
                }
                a[(i, i)] = 1.0;
            }
        }
        mass.factor().expect("a positive definite mass matrix");
        Self {
            beta,
            gamma,
            n,
            c,
            m,
            mass,
            free,
            now: Block::zeros(n * c),
            dt: vec![0.0; c],
            x: Block::zeros(n * c),
            y: Block::zeros(n),
            pending: false,
            period: None,
            rate: None,
            scratch: Scratch {
                k: vec![0.0; n * n],
                cm: vec![0.0; n * n],
                s: DenseLu::new(n),
                up: vec![0.0; n * c],
                vp: vec![0.0; n * c],
                pu: vec![0.0; n],
                pv: vec![0.0; n],
                by_h: vec![0.0; n],
                rate: vec![0.0; n],
                grid: vec![0.0; c],
                col: vec![0.0; n * c],
                tmp: vec![0.0; n * c],
            },
            events: 0,
            unresolved: None,
        }
    }

    /// Loads of period `period` (s), `F(t) = F(t / T)`, whose time derivative is `rate`: the
    /// last column follows the period, and events move with the loads.
    #[must_use]
    pub fn with_loads(mut self, period: f64, rate: LoadRate) -> Self {
        self.period = Some(period);
        self.rate = Some(rate);
        self
    }

    /// The number of free DOFs.
    #[must_use]
    pub fn free(&self) -> usize {
        (self.c - 1) / 2
    }

    /// The monodromy so far: `[du; dv]` of the free DOFs against the start's free `(u, v)`,
    /// `2 m x 2 m`.
    #[must_use]
    pub fn matrix(&self) -> Mat<f64> {
        let (m, n) = (self.free(), self.n);
        let mut out = Mat::zeros(2 * m, 2 * m);
        for (i, f) in self.free.iter().enumerate() {
            if let Some(r) = f {
                for c in 0..2 * m {
                    out[(*r, c)] = self.now.u[i + c * n];
                    out[(m + r, c)] = self.now.v[i + c * n];
                }
            }
        }
        out
    }

    /// The derivative of the free DOFs' `[u; v]` by the loads' period `T`, the grid's `N`
    /// steps stretched with it (`t_n = n T / N`, the load at each the same): the period map's
    /// derivative by its period. `None` without [`Monodromy::with_loads`] or with a prescribed
    /// motion, which moves with time itself.
    #[must_use]
    pub fn period_column(&self) -> Option<Vec<f64>> {
        if self.period.is_none() || self.free.iter().any(Option::is_none) {
            return None;
        }
        let (m, n, last) = (self.free(), self.n, self.c - 1);
        let mut out = vec![0.0; 2 * m];
        for (i, f) in self.free.iter().enumerate() {
            if let Some(r) = f {
                out[*r] = self.now.u[i + last * n];
                out[m + r] = self.now.v[i + last * n];
            }
        }
        Some(out)
    }

    /// `K_t` and `C_t` at `state` on its regime, into the scratch.
    fn tangents<R: Residual + ?Sized>(system: &R, state: &State<'_>, s: &mut Scratch, n: usize) {
        let at = state.at();
        s.k.fill(0.0);
        s.cm.fill(0.0);
        let k = &mut s.k;
        system.add_tangent(&at, state.u, state.v, 1.0, 0.0, &mut |i, j, x| {
            k[i + j * n] += x;
        });
        let c = &mut s.cm;
        system.add_tangent(&at, state.u, state.v, 0.0, 1.0, &mut |i, j, x| {
            c[i + j * n] += x;
        });
    }

    /// `F'(t)` into the scratch (zero for constant loads), and the sensitivity of a fixed time
    /// `t`: zero, or `t / T` in the period's column.
    fn at_time(&mut self, t: f64) {
        let s = &mut self.scratch;
        s.rate.fill(0.0);
        if let Some(rate) = &self.rate {
            rate(t, &mut s.rate);
        }
        s.grid.fill(0.0);
        if let Some(p) = self.period {
            s.grid[self.c - 1] = t / p;
        }
    }

    /// Zeroes the rows of the prescribed DOFs: their motion does not move with the start.
    fn hold_rows(free: &[Option<usize>], n: usize, x: &mut [f64]) {
        for (i, f) in free.iter().enumerate() {
            if f.is_none() {
                for col in x.chunks_exact_mut(n) {
                    col[i] = 0.0;
                }
            }
        }
    }

    /// The acceleration's sensitivity restarted on the regime of `state`:
    /// `M da = F' (dt - dt_grid) - K_t du - C_t dv` (the load moves with the time, and at a
    /// fixed time with the period, `dF/dT = -(t / T) F'(t)`).
    fn restart<R: Residual + ?Sized>(&mut self, system: &R, state: &State<'_>) {
        let n = self.n;
        self.at_time(state.t);
        Self::tangents(system, state, &mut self.scratch, n);
        let s = &mut self.scratch;
        mul(n, &s.k, &self.now.u, &mut s.col);
        mul(n, &s.cm, &self.now.v, &mut s.tmp);
        for (j, (cj, tj)) in s.col.chunks_exact(n).zip(s.tmp.chunks_exact(n)).enumerate() {
            let moved = self.dt[j] - s.grid[j];
            let aj = &mut self.now.a[j * n..(j + 1) * n];
            for i in 0..n {
                aj[i] = s.rate[i] * moved - cj[i] - tj[i];
            }
            Self::hold_rows(&self.free, n, aj);
            self.mass.solve_in_place(aj);
        }
    }

    /// The gradient `(g_u, g_v, g_t)` of event `i` at `state` on `regime`, from its rates.
    fn gradient<R: Residual + ?Sized>(
        system: &R,
        state: &State<'_>,
        regime: &[bool],
        i: usize,
    ) -> Option<(Vec<f64>, Vec<f64>, f64)> {
        let n = state.u.len();
        let at = At {
            t: state.t,
            regime,
            history: state.history,
        };
        let mut g = vec![0.0; system.event_count()];
        let (zero, mut unit) = (vec![0.0; n], vec![0.0; n]);
        let mut rate = |v: &[f64], a: &[f64]| {
            system
                .event_rates(&at, state.u, v, a, &mut g)
                .then_some(g[i])
        };
        let gt = rate(&zero, &zero)?;
        let (mut gu, mut gv) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            unit[j] = 1.0;
            gu[j] = rate(&unit, &zero)? - gt;
            gv[j] = rate(&zero, &unit)? - gt;
            unit[j] = 0.0;
        }
        Some((gu, gv, gt))
    }

    /// Moves the last step's end to where event `event` crosses, then restarts on the new
    /// regime; `Err` with why it cannot.
    fn cross<R: Residual + ?Sized>(
        &mut self,
        system: &R,
        event: &Event,
        state: &State<'_>,
    ) -> Result<(), &'static str> {
        if self.free.iter().any(Option::is_none) {
            return Err("an event on a model with a prescribed motion");
        }
        if !std::mem::take(&mut self.pending) {
            return Err("two switches at one instant (a graze right after a switch)");
        }
        let mut left = state.regime.to_vec();
        left[event.index] = !left[event.index];
        let (gu, gv, gt) = Self::gradient(system, state, &left, event.index)
            .ok_or("an event function without rates")?;
        let n = self.n;
        let dot = |g: &[f64], x: &[f64]| g.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let rate = dot(&gu, &self.y.u) + dot(&gv, &self.y.v) + gt;
        let scale = (0..n)
            .map(|r| gu[r].abs() * state.v[r].abs() + gv[r].abs() * state.a[r].abs())
            .sum::<f64>();
        if rate.is_nan() || rate.abs() <= 1e-9 * scale {
            return Err("a graze (the event function crosses with zero rate)");
        }
        for j in 0..self.c {
            let (xu, xv) = (&self.x.u[j * n..(j + 1) * n], &self.x.v[j * n..(j + 1) * n]);
            self.dt[j] = -(dot(&gu, xu) + dot(&gv, xv)) / rate;
        }
        self.along();
        self.restart(system, state);
        Ok(())
    }

    /// The predictor (eq. 3) and its derivative by the step's length, from `start`; at a
    /// fixed end time `h` moves against the start's time.
    fn predict(&mut self, h: f64, start: &State<'_>) {
        let (beta, gamma, n) = (self.beta, self.gamma, self.n);
        let sc = &mut self.scratch;
        for i in 0..n {
            sc.pu[i] = start.v[i] + 2.0 * h * (0.5 - beta) * start.a[i];
            sc.pv[i] = (1.0 - gamma) * start.a[i];
        }
        for j in 0..self.c {
            let dh = -self.dt[j];
            for i in 0..n {
                let k = i + j * n;
                let now = &self.now;
                sc.up[k] =
                    now.u[k] + h * now.v[k] + h * h * (0.5 - beta) * now.a[k] + sc.pu[i] * dh;
                sc.vp[k] = now.v[k] + h * (1.0 - gamma) * now.a[k] + sc.pv[i] * dh;
            }
        }
    }

    /// `S` of the step into its factors: `false` if it is singular.
    fn factor_step(&mut self, a4: f64, a3: f64) -> bool {
        let (n, sc) = (self.n, &mut self.scratch);
        // S = M / (beta h^2) + gamma C_t / (beta h) + K_t (eq. 6).
        {
            let mut s = sc.s.matrix_mut();
            for j in 0..n {
                for i in 0..n {
                    let k = i + j * n;
                    s[(i, j)] = a4 * self.m[k] + a3 * sc.cm[k] + sc.k[k];
                }
            }
            for (i, f) in self.free.iter().enumerate() {
                if f.is_none() {
                    for j in 0..n {
                        s[(i, j)] = 0.0;
                        s[(j, i)] = 0.0;
                    }
                    s[(i, i)] = 1.0;
                }
            }
        }
        sc.s.factor().is_ok()
    }

    /// The step's end per unit of its end time (`y`), with `S` factorized: `dh = 1`,
    /// `dF = F'(t)`.
    fn per_end_time(&mut self, h: f64, a4: f64, a3: f64, a1: &[f64]) {
        let (n, gamma, sc) = (self.n, self.gamma, &mut self.scratch);
        for i in 0..n {
            sc.tmp[i] = a3 * sc.pu[i] - sc.pv[i];
        }
        mul(n, &self.m, &sc.pu, &mut self.y.u);
        mul(n, &sc.cm, &sc.tmp[..n], &mut sc.col[..n]);
        for i in 0..n {
            self.y.u[i] = a4 * self.y.u[i] + sc.col[i] + sc.by_h[i] + sc.rate[i];
        }
        Self::hold_rows(&self.free, n, &mut self.y.u);
        sc.s.solve_in_place(&mut self.y.u);
        for i in 0..n {
            let a1 = a1[i];
            self.y.a[i] = a4 * (self.y.u[i] - sc.pu[i]) - 2.0 / h * a1;
            self.y.v[i] = sc.pv[i] + gamma * h * self.y.a[i] + gamma * a1;
        }
    }

    /// The state's sensitivities `x + y dt`.
    fn along(&mut self) {
        let n = self.n;
        for (j, &dt) in self.dt.iter().enumerate() {
            for i in 0..n {
                let k = i + j * n;
                self.now.u[k] = self.x.u[k] + self.y.u[i] * dt;
                self.now.v[k] = self.x.v[k] + self.y.v[i] * dt;
                self.now.a[k] = self.x.a[k] + self.y.a[i] * dt;
            }
        }
    }
}

impl<R: Residual + ?Sized> Observer<R> for Monodromy {
    fn initial(&mut self, system: &R, _run: &Run, state: &State<'_>) -> ControlFlow<()> {
        let (m, n) = (self.free(), self.n);
        for (i, f) in self.free.iter().enumerate() {
            if let Some(k) = f {
                self.now.u[i + k * n] = 1.0;
                self.now.v[i + (m + k) * n] = 1.0;
            }
        }
        // The start on its equilibrium: M da_0 = -(K_t du_0 + C_t dv_0).
        self.at_time(state.t);
        self.dt.copy_from_slice(&self.scratch.grid);
        self.restart(system, state);
        ControlFlow::Continue(())
    }

    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        let h = step.end.t - step.start.t;
        if h <= 0.0 {
            return;
        }
        let (beta, gamma, n) = (self.beta, self.gamma, self.n);
        let (start, end) = (&step.start, &step.end);
        let (a4, a3) = (1.0 / (beta * h * h), gamma / (beta * h));
        self.at_time(end.t);
        Self::tangents(system, end, &mut self.scratch, n);
        self.predict(h, start);
        if !self.factor_step(a4, a3) {
            self.unresolved
                .get_or_insert((end.t, "a singular step matrix"));
            return;
        }
        let sc = &mut self.scratch;
        // The terms of h at fixed u: a = (u - u~) / (beta h^2), v = v~ + gamma h a.
        for i in 0..n {
            let (mut ma, mut ca) = (0.0, 0.0);
            for k in 0..n {
                ma += self.m[i + k * n] * end.a[k];
                ca += sc.cm[i + k * n] * end.a[k];
            }
            sc.by_h[i] = 2.0 / h * ma + gamma * ca;
        }
        // S du = M du~ / (beta h^2) + C_t (gamma du~ / (beta h) - dv~) (eqs. 4-7), at a fixed
        // end time, where the load moves with the period: dF/dT = -(t / T) F'(t).
        for k in 0..n * self.c {
            sc.tmp[k] = a3 * sc.up[k] - sc.vp[k];
        }
        mul(n, &self.m, &sc.up, &mut self.x.u);
        mul(n, &sc.cm, &sc.tmp, &mut sc.col);
        for j in 0..self.c {
            let dh = -self.dt[j];
            let col = &mut self.x.u[j * n..(j + 1) * n];
            for i in 0..n {
                col[i] =
                    a4 * col[i] + sc.col[i + j * n] + sc.by_h[i] * dh - sc.rate[i] * sc.grid[j];
            }
            Self::hold_rows(&self.free, n, col);
            sc.s.solve_in_place(col);
            for i in 0..n {
                let k = i + j * n;
                let a1 = end.a[i];
                self.x.a[k] = a4 * (col[i] - sc.up[k]) - 2.0 / h * a1 * dh;
                self.x.v[k] = sc.vp[k] + gamma * h * self.x.a[k] + gamma * a1 * dh;
            }
        }
        self.per_end_time(h, a4, a3, end.a);
        for b in [&mut self.x, &mut self.y] {
            Self::hold_rows(&self.free, n, &mut b.v);
            Self::hold_rows(&self.free, n, &mut b.a);
        }
        self.dt.copy_from_slice(&self.scratch.grid);
        self.along();
        self.pending = true;
    }

    fn event(&mut self, system: &R, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.events += 1;
        if self.unresolved.is_none()
            && let Err(why) = self.cross(system, event, state)
        {
            self.unresolved = Some((state.t, why));
        }
        ControlFlow::Continue(())
    }
}
