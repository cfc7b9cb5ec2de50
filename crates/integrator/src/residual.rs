//! The interface between a mechanical system and the integrator.

use faer::Mat;

/// Which side of an instant a load is evaluated on: at a jump of `F(t)` a step that ends there
/// balances the value just before it, the next step starts from the value just after it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The left limit `F(t^-)`.
    Before,
    /// The value at `t`, the right limit at a jump.
    After,
}

/// What a force evaluation depends on besides the displacements and velocities: the time, the
/// active branch of each event function (the regime) and the committed history variables.
///
/// The stepper always passes a regime: the one a located step is frozen on, or, when events
/// are not located, the signs of the event functions at the state being evaluated.
#[derive(Clone, Copy, Debug)]
pub struct At<'a> {
    /// Time (s).
    pub t: f64,
    /// `regime[i]`: branch `i` is active ([`Residual::events`]), one flag per event function.
    pub regime: &'a [bool],
    /// History variables as of the last accepted step ([`Residual::commit_history`]).
    pub history: &'a [f64],
}

/// A second-order system `M u'' + P(u', u, t) = F(t)` (seed eq. 1), as the integrator sees it.
///
/// Every method writes into a buffer the caller owns and must not allocate: the stepper calls
/// them inside its step loop. Vectors have length [`Residual::dim`]; a wrong length is a
/// programmer error and may panic.
///
/// Systems with memory (a friction slider's anchor, a clutch's hysteresis) keep it in history
/// variables that the stepper stores with the committed state: a trial step evaluates the
/// forces from the last accepted history ([`At::history`]), an accepted step commits new values
/// ([`Residual::commit_history`]), and a rejected or halved step simply drops its trial, so the
/// history rolls back with the state (the material contract of OpenSees' `UniaxialMaterial`:
/// `setTrialStrain`, `commitState`, `revertToLastCommit`).
pub trait Residual {
    /// The number of degrees of freedom `n`.
    fn dim(&self) -> usize;

    /// The nonzero entries `(i, j, M_ij)` of the constant mass matrix, both triangles (repeats
    /// add up). Called once, at construction.
    fn mass_entries(&self) -> Vec<(usize, usize, f64)>;

    /// Writes the internal force `P(v, u, t)` on the regime and history of `at` into `p`.
    fn internal_force(&self, at: &At<'_>, u: &[f64], v: &[f64], p: &mut [f64]);

    /// Adds `cu K_t + cv C_t`, where `K_t = dP/du` and `C_t = dP/dv` at `(u, v)` on the regime
    /// of `at`, entry by entry: `add(i, j, value)` for every entry of both triangles (repeats
    /// add up). With `cu = 1`, `cv = a3` added onto `a4 M` this is the effective matrix of
    /// eq. 6.
    fn add_tangent(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    );

    /// Writes the external force `F(t)` into `f`, on `side` of a jump.
    fn external_force(&self, t: f64, side: Side, f: &mut [f64]);

    /// The first time strictly after `t` at which `F` jumps or has a kink, if any. The stepper
    /// lands a step on each such time and restarts from the force just after it, so that no
    /// step straddles a discontinuity. It depends on `t` and the system alone: the stepper
    /// keeps an answer until a step reaches it, and asks again after
    /// [`crate::Stepper::system_mut`] or [`crate::Stepper::replace_system`]. Defaults to none.
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }

    /// The DOFs whose motion the system prescribes (a speed source driving a shaft), in
    /// increasing order: they stay in the state, but their displacement, velocity and
    /// acceleration are [`Residual::prescribed_motion`]'s at every step, and their rows and
    /// columns of the Newton matrix are left out, so that the step's unknowns are the others'
    /// (their equations hold with the reaction the motion takes, which the system can
    /// evaluate from the state). Defaults to none.
    fn prescribed(&self) -> Vec<usize> {
        Vec::new()
    }

    /// Writes the prescribed motion at `t` into the entries of [`Residual::prescribed`] of
    /// `u`, `v` and `a`, leaving the others; on `side` of a breakpoint where the acceleration
    /// jumps (`Side::Before` for a step that ends on it, as for the loads). Defaults to
    /// nothing.
    fn prescribed_motion(&self, t: f64, side: Side, u: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        let _ = (t, side, u, v, a);
    }

    /// The number of event functions: functions of the state whose sign selects a branch of a
    /// piecewise force law, so that `P` has a kink or a jump where one changes sign (a backlash
    /// flank, say). Defaults to none.
    fn event_count(&self) -> usize {
        0
    }

    /// Writes the event functions `g_i(u, v, t)`, `i < event_count()`, into `g`; branch `i` is
    /// active where `g_i > 0`. `at.regime` is the branch the state is on (the step's), and
    /// `at.history` the committed history: an element with memory switches with hysteresis
    /// through them (a friction slider sticks until its bond force reaches the breakaway
    /// level, then slips until its relative velocity reverses; the function that watches each
    /// change is the one of the branch it leaves). Defaults to writing nothing.
    fn events(&self, at: &At<'_>, u: &[f64], v: &[f64], g: &mut [f64]) {
        let _ = (at, u, v, g);
    }

    /// The event functions as a static solve reads them, at rest at `(at.t, u)`
    /// ([`crate::equilibrium`]): where a branch is left by a motion (a slider's slide, which
    /// ends where its velocity reverses), a system at rest cannot leave it that way, and the
    /// function that decides is the one that would start it (the slider's bond against its
    /// breakaway level, from the anchor it holds). Defaults to [`Residual::events`] with zero
    /// velocities.
    fn static_events(&self, at: &At<'_>, u: &[f64], g: &mut [f64]) {
        self.events(at, u, &vec![0.0; u.len()], g);
    }

    /// Writes the rates `dg_i/dt` of the event functions along a motion through `(at.t, u)` with
    /// velocities `v` and accelerations `a` into `g_rate`, and returns true. With them the
    /// stepper checks each step's cubic interpolant of `g_i` for a crossing that the step's ends
    /// do not show (a flank touched and left within one step). Defaults to false: the rates are
    /// unknown and only a sign change between a step's ends is found.
    fn event_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g_rate: &mut [f64],
    ) -> bool {
        let _ = (at, u, v, a, g_rate);
        false
    }

    /// [`Residual::events`] and [`Residual::event_rates`] at one state, in one pass where the
    /// system can (the stepper asks for both at the end of every step); returns whether the
    /// rates are known. Defaults to the two calls.
    fn events_and_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g: &mut [f64],
        g_rate: &mut [f64],
    ) -> bool {
        self.events(at, u, v, g);
        self.event_rates(at, u, v, a, g_rate)
    }

    /// The number of history variables. Defaults to none.
    fn history_len(&self) -> usize {
        0
    }

    /// Writes the history variables of the initial state into `h`. Defaults to nothing.
    fn initial_history(&self, u: &[f64], v: &[f64], h: &mut [f64]) {
        let _ = (u, v, h);
    }

    /// Updates the history variables `h` (the last accepted values on entry, as in
    /// `at.history`) for an accepted step that reached `(u, v)` at `at.t` on `at.regime`.
    /// Defaults to nothing.
    fn commit_history(&self, at: &At<'_>, u: &[f64], v: &[f64], h: &mut [f64]) {
        let _ = (at, u, v, h);
    }

    /// Whether `P` is linear in `(u, v)` within every regime and its tangents depend on the
    /// regime alone, not on the state, the time or the history (linear springs and dampers,
    /// backlash laws). The stepper then keeps the factorized effective matrix of each regime it
    /// meets and reuses it while the step and the regime stay the same. Defaults to false (the
    /// tangent is assembled at every iterate).
    fn linear_in_regime(&self) -> bool {
        false
    }

    /// For large systems: the entries `(i, j)` where `K_t` or `C_t` may be nonzero in any
    /// regime (either triangle, or both). A system that returns a pattern and has at least 64
    /// DOFs is solved by the sparse path: a fill-reducing ordering and symbolic Cholesky
    /// factorization once, numeric `L D L^T` refactorizations into storage allocated at
    /// construction. The effective matrices must then be symmetric. Defaults to none: the
    /// dense path.
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        None
    }

    /// For a system on the sparse path: the entries `(i, j)` (either triangle, each standing
    /// for itself and its mirror) that [`Residual::tangent_values`] writes, in its order, the
    /// same in every regime. Defaults to none: the sparse path then assembles entry by entry
    /// through [`Residual::add_tangent`].
    fn tangent_sequence(&self) -> Option<Vec<(usize, usize)>> {
        None
    }

    /// Writes `cu K_t + cv C_t` at `(u, v)` on the regime of `at` as one value per entry of
    /// [`Residual::tangent_sequence`], in its order, into `values` (an entry and its mirror
    /// once): what [`Residual::add_tangent`] adds, written where the sparse assembly reads it
    /// without a call per entry. Called only for a system that gives a sequence; defaults to
    /// writing nothing.
    fn tangent_values(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        values: &mut [f64],
    ) {
        let _ = (at, u, v, cu, cv, values);
    }
}

impl<T: Residual + ?Sized> Residual for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        (**self).mass_entries()
    }
    fn internal_force(&self, at: &At<'_>, u: &[f64], v: &[f64], p: &mut [f64]) {
        (**self).internal_force(at, u, v, p);
    }
    fn add_tangent(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        (**self).add_tangent(at, u, v, cu, cv, add);
    }
    fn external_force(&self, t: f64, side: Side, f: &mut [f64]) {
        (**self).external_force(t, side, f);
    }
    fn prescribed(&self) -> Vec<usize> {
        (**self).prescribed()
    }
    fn prescribed_motion(&self, t: f64, side: Side, u: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        (**self).prescribed_motion(t, side, u, v, a);
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        (**self).next_breakpoint(t)
    }
    fn event_count(&self) -> usize {
        (**self).event_count()
    }
    fn events(&self, at: &At<'_>, u: &[f64], v: &[f64], g: &mut [f64]) {
        (**self).events(at, u, v, g);
    }
    fn event_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g_rate: &mut [f64],
    ) -> bool {
        (**self).event_rates(at, u, v, a, g_rate)
    }
    fn events_and_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g: &mut [f64],
        g_rate: &mut [f64],
    ) -> bool {
        (**self).events_and_rates(at, u, v, a, g, g_rate)
    }
    fn history_len(&self) -> usize {
        (**self).history_len()
    }
    fn initial_history(&self, u: &[f64], v: &[f64], h: &mut [f64]) {
        (**self).initial_history(u, v, h);
    }
    fn commit_history(&self, at: &At<'_>, u: &[f64], v: &[f64], h: &mut [f64]) {
        (**self).commit_history(at, u, v, h);
    }
    fn linear_in_regime(&self) -> bool {
        (**self).linear_in_regime()
    }
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        (**self).tangent_pattern()
    }
    fn tangent_sequence(&self) -> Option<Vec<(usize, usize)>> {
        (**self).tangent_sequence()
    }
    fn tangent_values(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        values: &mut [f64],
    ) {
        (**self).tangent_values(at, u, v, cu, cv, values);
    }
}

/// Writes into `regime` the branches that the event functions `g` select: `g_i > 0` active.
pub fn classify(g: &[f64], regime: &mut [bool]) {
    for (r, gi) in regime.iter_mut().zip(g) {
        *r = *gi > 0.0;
    }
}

/// Whether two regimes are equal: a plain loop, cheaper than a call to `memcmp` for the few
/// flags of a small model.
#[inline]
#[must_use]
pub fn same_regime(a: &[bool], b: &[bool]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// The dense matrix of a system's entries, for small systems, tests and eigenproblems.
#[must_use]
pub fn dense(n: usize, entries: impl IntoIterator<Item = (usize, usize, f64)>) -> Mat<f64> {
    let mut m = Mat::zeros(n, n);
    for (i, j, x) in entries {
        m[(i, j)] += x;
    }
    m
}

/// The tangent `cu K_t + cv C_t` of `system` at `(u, v)` on `at`, as a dense matrix.
#[must_use]
pub fn dense_tangent<R: Residual + ?Sized>(
    system: &R,
    at: &At<'_>,
    u: &[f64],
    v: &[f64],
    cu: f64,
    cv: f64,
) -> Mat<f64> {
    let n = system.dim();
    let mut m = Mat::zeros(n, n);
    system.add_tangent(at, u, v, cu, cv, &mut |i, j, x| m[(i, j)] += x);
    m
}

/// A linear system `M u'' + C u' + K u = F(t)` with dense matrices and a load function
/// `force(t, f)` that writes `F(t)` into `f`.
pub struct LinearSystem<F> {
    m: Mat<f64>,
    c: Mat<f64>,
    k: Mat<f64>,
    force: F,
}

impl<F: Fn(f64, &mut [f64])> LinearSystem<F> {
    /// A linear system from its matrices and load.
    ///
    /// # Panics
    /// If the matrices are not square and of one size.
    #[track_caller]
    pub fn new(m: Mat<f64>, c: Mat<f64>, k: Mat<f64>, force: F) -> Self {
        let n = m.nrows();
        assert!(
            [m.ncols(), c.nrows(), c.ncols(), k.nrows(), k.ncols()]
                .iter()
                .all(|&d| d == n),
            "M, C and K must all be {n} x {n}"
        );
        Self { m, c, k, force }
    }
}

impl<F: Fn(f64, &mut [f64])> Residual for LinearSystem<F> {
    fn dim(&self) -> usize {
        self.m.nrows()
    }

    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        let n = self.dim();
        let mut entries = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if self.m[(i, j)] != 0.0 {
                    entries.push((i, j, self.m[(i, j)]));
                }
            }
        }
        entries
    }

    fn internal_force(&self, _at: &At<'_>, u: &[f64], v: &[f64], p: &mut [f64]) {
        let n = self.dim();
        for (i, pi) in p.iter_mut().enumerate().take(n) {
            let mut s = 0.0;
            for j in 0..n {
                s += self.k[(i, j)] * u[j] + self.c[(i, j)] * v[j];
            }
            *pi = s;
        }
    }

    fn add_tangent(
        &self,
        _at: &At<'_>,
        _u: &[f64],
        _v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        let n = self.dim();
        for j in 0..n {
            for i in 0..n {
                add(i, j, cu * self.k[(i, j)] + cv * self.c[(i, j)]);
            }
        }
    }

    fn external_force(&self, t: f64, _side: Side, f: &mut [f64]) {
        (self.force)(t, f);
    }

    fn linear_in_regime(&self) -> bool {
        true
    }
}
